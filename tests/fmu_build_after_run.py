"""A child process for tests/test_fmu_build_isolation.py: FMUs run in this process first, then glide builds FMUs.

Run as ``python tests/fmu_build_after_run.py MODE ARGS_JSON`` in a fresh interpreter, so that the order is fixed:

- ``hosts-then-builds``: before any build, every prebuilt FMU kind runs here (Python FMI 2 CS, FMI 3 CS and ME,
  native FMI 2 and 3; in fmpy, and the FMI 2 ones in libcosim), some instances still alive and some freed, so
  that ``pythonfmu``, ``pythonfmu3`` and the controller's slave module are the copies those FMUs carry. Then it
  builds the same controller, a Python FMU of each FMI version, a native FMU and an SSP package, checks that
  each build left ``sys.modules`` and ``sys.path`` as it found them, and runs what it built.
- ``notebook``: what a user does in one Jupyter kernel: a Python glide FMU (from the cache, not built here) in
  libcosim, then in fmpy, then a controller built and the closed-loop scenario run in both hosts.

Prints one JSON line (what it saw) and exits 0; an exception exits 1 with its traceback.
"""

import json
import sys
from pathlib import Path


def _pythonfmu_files() -> dict:
    return {k: getattr(m, "__file__", None) for k, m in sorted(sys.modules.items())
            if k.split(".")[0] in ("pythonfmu", "pythonfmu3")}


def _fmi_state():
    return ({k: id(m) for k, m in sys.modules.items()}, list(sys.path))


def _unchanged(what, before) -> None:
    mods, path = _fmi_state()
    old_mods, old_path = before
    added = sorted(set(mods) - set(old_mods))
    changed = sorted(k for k in old_mods if mods.get(k) != old_mods[k])
    # a build may import a module of glidecore or of the standard library the first time it needs one; no
    # pythonfmu(3) module, slave module or runtime package stays behind
    added = [k for k in added if k.split(".")[0] in ("pythonfmu", "pythonfmu3") or k.startswith("glide_")]
    if added or changed or path != old_path:
        raise AssertionError(f"{what} changed the process: modules added {added}, replaced {changed}, "
                             f"sys.path {'changed' if path != old_path else 'kept'}")


def hosts_then_builds(a: dict) -> dict:
    from glidecore.fmu.host import FmuInstance
    from glidecore.scenarios.closed_loop import run_fmpy_pair, run_libcosim_pair

    out = Path(a["out"])
    seen = {"before": _pythonfmu_files()}
    alive = [FmuInstance(a["py2"], name="py2"), FmuInstance(a["py3"], name="py3cs"),
             FmuInstance(a["py3"], kind="me", name="py3me"), FmuInstance(a["native2"], name="n2"),
             FmuInstance(a["native3"], name="n3")]
    for inst in alive:
        if inst.kind == "cs":
            inst.step(0.01)
    with FmuInstance(a["py2"], name="freed") as freed:  # one instance freed again
        freed.step(0.01)
    # the controller in libcosim (freed at the end of the run) and in fmpy (with the glider, freed)
    gv, cv = a["glider_values"], a["controller_values"]
    lc = run_libcosim_pair(out / "libcosim_first", a["py2"], a["ctl"], gv, cv, 0.05, a["step"])
    fp = run_fmpy_pair(a["py2"], a["ctl"], gv, cv, 0.05, a["step"])
    alive.append(FmuInstance(a["ctl"], name="ctl_alive", start_values=cv))
    seen["after_hosts"] = _pythonfmu_files()
    seen["ctl_module_loaded"] = any(k.startswith("glide_pi_controller_") for k in sys.modules)

    from glidecore.fmu.build import build_fmu
    from glidecore.fmu.controller import build_controller
    from glidecore.fmu.native import build_native_fmu
    from glidecore.scenarios.spec import library
    from glidecore.ssp import build_ssp

    sc = library()[a["scenario"]]
    built = {}
    steps = [("controller", lambda: build_controller(None, out / "ctl", kp=cv["kp"], ki=cv["ki"],
                                                    gamma_ref=cv["gamma_ref"], pitch_trim=cv["pitch_trim"],
                                                    step=a["step"], stop_time=sc.stop_time)),
             ("python_fmi2", lambda: build_fmu(sc.species, 2, out / "py2")),
             ("python_fmi3", lambda: build_fmu(sc.species, 3, out / "py3")),
             ("native_fmi2", lambda: build_native_fmu(sc.species, 2, out / "n2", windows=False)),
             ("ssp", lambda: build_ssp(sc.species, out / "ssp", controller=True)),
             ("controller_again", lambda: build_controller(None, out / "ctl2", kp=cv["kp"], ki=cv["ki"],
                                                          gamma_ref=cv["gamma_ref"], pitch_trim=cv["pitch_trim"],
                                                          step=a["step"], stop_time=sc.stop_time))]
    for name, build in steps:
        before = _fmi_state()
        built[name] = str(build())
        _unchanged(f"building the {name}", before)
    # what was built runs, in both hosts, next to the instances still alive
    lc2 = run_libcosim_pair(out / "libcosim_after", built["python_fmi2"], built["controller"], gv, cv, 0.05, a["step"])
    fp2 = run_fmpy_pair(built["python_fmi2"], built["controller"], gv, cv, 0.05, a["step"])
    with FmuInstance(built["python_fmi3"], kind="me", name="new_me"):
        pass
    for inst in alive:
        inst.close()
    seen["runs"] = {"libcosim_first": lc["gamma"].tolist(), "fmpy_first": fp["gamma"].tolist(),
                    "libcosim_after": lc2["gamma"].tolist(), "fmpy_after": fp2["gamma"].tolist()}
    seen["built"] = sorted(built)
    return seen


def notebook(a: dict) -> dict:
    # cell 1: a glide FMU (cached: built by an earlier session) in libcosim, then in fmpy
    from glidecore.fmu.build import cached_fmu
    from glidecore.scenarios.hosts import run_fmpy, run_libcosim
    from glidecore.scenarios.run import run_scenario
    from glidecore.scenarios.spec import library

    sc = library()[a["scenario"]]
    fmu = cached_fmu(sc.species, 2, folder=a["fmu_folder"])
    seen = {"before": _pythonfmu_files()}
    r1 = run_libcosim(fmu, sc, sc.initial, stop_time=0.5)
    r2 = run_fmpy(fmu, sc, sc.initial, stop_time=0.5)
    seen["after_hosts"] = _pythonfmu_files()
    # cell 2: the closed loop (a controller built here) in both hosts
    res = {h: run_scenario(sc, h, out_dir=Path(a["out"]) / h, fmu_folder=a["fmu_folder"])
           for h in ("libcosim", "fmpy")}
    seen["passed"] = {h: r.passed for h, r in res.items()}
    seen["final_error_rad"] = {h: r.measured["final_error_rad"] for h, r in res.items()}
    seen["open_runs"] = [[r.t.tolist(), r["gamma"].tolist()] for r in (r1, r2)]
    return seen


if __name__ == "__main__":
    mode, args = sys.argv[1], json.loads(sys.argv[2])
    result = {"hosts-then-builds": hosts_then_builds, "notebook": notebook}[mode](args)
    print(json.dumps(result))
