"""glide's FMUs in fmu-manipulation-toolbox, a checker and assembler glide did not write (issue 19).

* ``fmutool -check`` (its XSD conformity check and its semantic checks of the FMI 2.0.5 / 3.0.2 rules) on
  every FMU kind glide builds, for a built-in species (the snake) and a user's species file (a CSV made
  here), and on the PI controller FMU: compliant, no semantic error, no warning.
* ``fmucontainer``: the glider and the PI controller of the closed-loop scenario
  (library/closed_loop_squirrel.toml) in one container FMU, FMI 2 and FMI 3, run in fmpy: the glide angle
  equals the scenario's own loop (:func:`glidecore.scenarios.closed_loop.run_fmpy_pair`, the computation of
  :func:`glidecore.scenarios.checks.check_closed_loop`) to 1e-9 at every step. The container steps its FMUs
  the same way (its default "parallel" mode: inputs of every FMU from the outputs of the last step, then
  every doStep), so the glide angles come out identical here.
"""

import json
import math
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("fmu_manipulation_toolbox",
                    reason="fmu-manipulation-toolbox (pip install fmu-manipulation-toolbox) checks and combines FMUs")

from glidecore.fmu.build import cached_fmu  # noqa: E402

CONTAINER_TOL = 1e-9
#: a user's species file: smooth plate-like polars, -10 to 60 deg
USER_CSV = "alpha_deg,cl,cd\n" + "".join(
    f"{a},{0.08 + 1.1 * math.sin(2 * math.radians(a)):.6f},{0.06 + 1.6 * math.sin(math.radians(a)) ** 2:.6f}\n"
    for a in range(-10, 61, 5))


def _have_cc() -> bool:
    return shutil.which("cc") is not None or shutil.which("gcc") is not None


def _tool(module: str, *args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", f"fmu_manipulation_toolbox.cli.{module}", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=timeout)


@pytest.fixture(scope="module")
def user_species(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("species") / "my_glider.csv"
    path.write_text(USER_CSV, encoding="utf-8")
    return path


def _fmu(kind: str, species) -> Path:
    where, v = kind[:-1], int(kind[-1])
    if where == "py":
        return cached_fmu(species, v)
    if not _have_cc():
        pytest.skip("no C compiler (apt-get install gcc)")
    from glidecore.fmu.native import cached_native_fmu

    return cached_native_fmu(species, v)


def _assert_compliant(r, fmi: int, what):
    out = r.stdout + r.stderr
    assert r.returncode == 0, (what, out[-3000:])
    assert f"This FMU seems to be compliant with FMI-{fmi}.0." in out, (what, out[-3000:])
    assert f"No semantic error against the FMI-{fmi} standard." in out, (what, out[-3000:])
    flagged = [ln for ln in out.splitlines() if ln.startswith(("ERROR", "WARNING", "CRITICAL"))]
    assert flagged == [], (what, flagged)


@pytest.mark.parametrize("species", ["snake", "user"])
@pytest.mark.parametrize("kind", ["py2", "py3", "nat2", "nat3"])
@pytest.mark.slow
def test_fmutool_check_finds_every_fmu_compliant(kind, species, user_species):
    path = _fmu(kind, user_species if species == "user" else species)
    _assert_compliant(_tool("fmutool", "-input", path, "-check"), int(kind[-1]), (kind, species))


# --- the closed loop in one container FMU -----------------------------------------------------------------
CHILD = textwrap.dedent(r'''
    import json, sys
    import numpy as np
    from glidecore.fmu.host import FmuInstance
    from glidecore.fmu.process_exit import exit_process
    from glidecore.scenarios.closed_loop import run_fmpy_pair

    a = json.loads(sys.argv[1])
    ref = run_fmpy_pair(a["glider"], a["controller"], a["glider_values"], a["controller_values"], a["stop"],
                        a["step"])
    out = {"n_ref": int(ref["t"].size)}
    for fmi, path in a["containers"].items():
        gamma, status = [], 0
        with FmuInstance(path, name="container") as f:
            for k in range(int(round(a["stop"] / a["step"]))):
                status = f.step(a["step"])
                if status:
                    break
                gamma.append(f.get("gamma"))
            messages = [m for _, m in f.messages]
        gamma = np.array(gamma)
        n = min(gamma.size, ref["gamma"].size)
        out[fmi] = {"n": int(gamma.size), "status": status,
                    "max_abs_diff": float(np.max(np.abs(gamma[:n] - ref["gamma"][:n]))),
                    "final": float(gamma[-1]), "final_ref": float(ref["gamma"][-1]),
                    "parallel": any("PARALLEL mode with MONO thread" in m for m in messages)}
    print("RESULT " + json.dumps(out), flush=True)
    exit_process(0)
''')


@pytest.fixture(scope="module")
def closed_loop(tmp_path_factory):
    """The closed-loop scenario's glider and controller FMUs, start values, and both containers."""
    from glidecore.fmu.controller import build_controller, design_pi
    from glidecore.scenarios.hosts import start_values
    from glidecore.scenarios.spec import library

    sc = library()["closed_loop_squirrel"]
    design = design_pi(sc.species, sc.pitch.final_rad(), sc.expect["equilibrium"], sc.units, sc.step)
    work = tmp_path_factory.mktemp("container")
    controller = build_controller(design, work / "ctl", stop_time=sc.stop_time)
    glider = cached_fmu(sc.species, sc.fmi)
    shutil.copy(glider, work / "glider.fmu")
    shutil.copy(controller, work / "controller.fmu")
    gv = {k: v for k, v in start_values(sc, sc.initial).items() if k != "pitch"}
    cv = {"kp": design.kp, "ki": design.ki, "gamma_ref": design.gamma_ref, "pitch_trim": design.pitch_trim}
    description = {
        "step_size": sc.step, "auto_link": False, "auto_input": False, "auto_output": False,
        "auto_parameter": False, "fmu": ["glider.fmu", "controller.fmu"],
        "link": [["glider.fmu", "gamma", "controller.fmu", "gamma"],
                 ["controller.fmu", "pitch", "glider.fmu", "pitch"]],
        "output": [["glider.fmu", n, n] for n in ("gamma", "x", "z", "vx", "vz")],
        "start": [["glider.fmu", k, v] for k, v in gv.items()] + [["controller.fmu", k, v] for k, v in cv.items()],
    }
    containers, logs = {}, {}
    for fmi in (2, 3):
        name = f"closed_loop_fmi{fmi}"
        (work / f"{name}.json").write_text(json.dumps(dict(description, name=f"{name}.fmu"), indent=1))
        r = _tool("fmucontainer", "-container", f"{name}.json", "-fmi", fmi, "-fmu-directory", ".", cwd=work)
        logs[fmi] = r.stdout + r.stderr
        assert r.returncode == 0 and (work / f"{name}.fmu").is_file(), logs[fmi][-3000:]
        containers[fmi] = work / f"{name}.fmu"
    return {"scenario": sc, "design": design, "glider": work / "glider.fmu", "controller": work / "controller.fmu",
            "gv": gv, "cv": cv, "containers": containers, "logs": logs}


@pytest.mark.slow
def test_fmutool_check_finds_the_controller_and_the_containers_compliant(closed_loop):
    _assert_compliant(_tool("fmutool", "-input", closed_loop["controller"], "-check"), 2, "controller")
    for fmi, path in closed_loop["containers"].items():
        _assert_compliant(_tool("fmutool", "-input", path, "-check"), fmi, f"container FMI {fmi}")


@pytest.mark.slow
def test_container_of_glider_and_controller_equals_the_closed_loop_scenario(closed_loop):
    sc, design = closed_loop["scenario"], closed_loop["design"]
    arg = json.dumps({"glider": str(closed_loop["glider"]), "controller": str(closed_loop["controller"]),
                      "glider_values": closed_loop["gv"], "controller_values": closed_loop["cv"],
                      "stop": sc.stop_time, "step": sc.step,
                      "containers": {str(k): str(v) for k, v in closed_loop["containers"].items()}})
    r = subprocess.run([sys.executable, "-c", CHILD, arg], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (r.returncode, r.stdout[-2000:], r.stderr[-3000:])
    res = json.loads(next(ln for ln in r.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    n = int(round(sc.stop_time / sc.step))
    assert res["n_ref"] == n
    for fmi in ("2", "3"):
        c = res[fmi]
        assert c["status"] == 0 and c["n"] == n, c
        assert c["max_abs_diff"] <= CONTAINER_TOL, (fmi, c)
        # and the loop does what the scenario expects: the saddle's glide angle held
        assert abs(c["final"] - design.gamma_ref) <= sc.expect["tolerance"], c
    # the container says how it steps its FMUs (FMI 3: fmpy's FMI 2 logger cannot format its messages):
    # "parallel", every FMU's inputs from the others' outputs of the last step, as the scenario's masters
    assert res["3"]["parallel"]
