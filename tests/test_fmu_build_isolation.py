"""Building an FMU does not depend on what the process ran before (issue 37).

Every Python FMU that runs in a process carries its own copy of pythonfmu (or pythonfmu3) and its slave module,
and pythonfmu's C++ wrapper imports them into the host's interpreter: ``sys.modules`` then holds the FMU's copies
(from a folder the host may already have deleted), and ``sys.path`` the FMU's resources folders. pythonfmu's
builder finds the slave class by ``importlib.import_module(script stem)`` and ``Fmi2Slave in mro``: a slave
module of the same name left in ``sys.modules`` by a host, bound to another copy's ``Fmi2Slave``, made it fail
with "No child class of Fmi2Slave found". The builds now run with every pythonfmu / pythonfmu3 module, the
slave module and the runtime package set aside, and put back as they were afterwards.

Each case runs in a fresh interpreter (tests/fmu_build_after_run.py), so the order of what ran is fixed, whatever
the order of the tests or the worker they run in.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from glidecore.fmu.build import cached_fmu
from glidecore.fmu.controller import build_controller, design_pi
from glidecore.fmu.native import cached_native_fmu
from glidecore.scenarios.hosts import start_values
from glidecore.scenarios.spec import library

CHILD = Path(__file__).with_name("fmu_build_after_run.py")
SCENARIO = "closed_loop_squirrel"


def _child(mode: str, args: dict, tmp_path) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).parents[1]), os.environ.get("PYTHONPATH", "")]))
    p = subprocess.run([sys.executable, str(CHILD), mode, json.dumps(args)], capture_output=True, text=True,
                       timeout=600, cwd=tmp_path, env=env)
    assert p.returncode == 0, p.stderr[-4000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def _copies(files: dict) -> list:
    """The pythonfmu / pythonfmu3 modules loaded from somewhere else than the installed packages."""
    return [k for k, f in files.items() if f is None or "site-packages" not in f]


@pytest.mark.slow
def test_fmus_build_after_every_fmu_kind_ran_in_the_process(tmp_path):
    sc = library()[SCENARIO]
    folder = tmp_path / "fmus"
    design = design_pi(sc.species, sc.pitch.final_rad(), sc.expect["equilibrium"], sc.units, sc.step)
    gv = {k: v for k, v in start_values(sc, sc.initial).items() if k != "pitch"}
    cv = {"kp": design.kp, "ki": design.ki, "gamma_ref": design.gamma_ref, "pitch_trim": design.pitch_trim}
    # the child builds this controller again: the same gains, so the same model identifier and slave module name
    ctl = build_controller(None, tmp_path / "prebuilt_ctl", **cv, step=sc.step, stop_time=sc.stop_time)
    args = {"out": str(tmp_path / "child"), "scenario": SCENARIO, "step": sc.step, "ctl": str(ctl),
            "py2": str(cached_fmu(sc.species, 2, folder=folder)), "py3": str(cached_fmu(sc.species, 3, folder=folder)),
            "native2": str(cached_native_fmu(sc.species, 2, folder=folder, windows=False)),
            "native3": str(cached_native_fmu(sc.species, 3, folder=folder, windows=False)),
            "glider_values": gv, "controller_values": cv}
    seen = _child("hosts-then-builds", args, tmp_path)
    # the precondition of the failure: the hosts left the FMUs' own copies and the controller's slave module
    assert seen["before"] == {}
    assert "pythonfmu" in _copies(seen["after_hosts"]) and "pythonfmu3" in _copies(seen["after_hosts"])
    assert seen["ctl_module_loaded"]
    assert seen["built"] == sorted(["controller", "python_fmi2", "python_fmi3", "native_fmi2", "ssp",
                                    "controller_again"])
    # the FMUs built afterwards compute what the prebuilt ones did (the same Jacobi loop, 5 steps)
    runs = seen["runs"]
    assert len(runs["libcosim_first"]) == 5
    for k in ("fmpy_first", "libcosim_after", "fmpy_after"):
        assert runs[k] == runs["libcosim_first"], k


@pytest.mark.slow
def test_a_notebook_runs_a_cached_fmu_in_both_hosts_then_the_closed_loop(tmp_path):
    sc = library()[SCENARIO]
    folder = tmp_path / "fmus"
    cached_fmu(sc.species, 2, folder=folder)  # an earlier session's cache: the notebook does not build it
    seen = _child("notebook", {"out": str(tmp_path / "runs"), "scenario": SCENARIO, "fmu_folder": str(folder)},
                  tmp_path)
    assert seen["before"] == {}
    assert "pythonfmu" in _copies(seen["after_hosts"])  # the hosts loaded the FMU's copy first
    assert seen["passed"] == {"libcosim": True, "fmpy": True}
    tol = sc.expect["tolerance"]
    assert all(e <= tol for e in seen["final_error_rad"].values())
    (ta, a), (tb, b) = seen["open_runs"]  # the cached FMU, open loop, in libcosim and fmpy: the same glide
    common = sorted(set(ta) & set(tb))
    assert len(common) >= 50 and common[-1] == pytest.approx(0.5)
    ga, gb = dict(zip(ta, a)), dict(zip(tb, b))
    assert max(abs(ga[t] - gb[t]) for t in common) < 1e-12
    assert all(math.isfinite(x) for x in a + b)
