"""FMI cross-check files of the glide FMUs (FMI Cross-Check rules 4.1, section 9.1).

For each library scenario of a species that an FMU alone can reproduce (FMI 2
co-simulation, one launch, a constant or stepped pitch: the settle, step and
landing scenarios), :func:`write_crosscheck` writes into
``fmus/2.0/cs/<platform>/glide/<version>/<Model>/``:

* ``<Model>.fmu`` -- the FMU with the scenario's launch, units and sizes as its
  start values (a cross-check FMU runs as it is, given only its inputs);
* ``<Model>_in.csv`` -- the pitch input (rad), linear interpolation, a step as a
  repeated time;
* ``<Model>_ref.csv`` -- the reference solution by ``glidecore.simulate`` (an
  independent integrator: solve_ivp on the library's model), at most 10
  outputs, time first, quoted header;
* ``<Model>_ref.opt`` -- StartTime, StopTime, StepSize, RelTol.

The comparison rule used by the tests (``fmpy simulate --input-file``): at
every reference time, ``|out - ref| <= RelTol * max(max |ref|, 1)`` for each
signal.
"""

from __future__ import annotations

import platform as _platform
from pathlib import Path

import numpy as np

from .. import __version__
from ..io.limits import MAX_POINTS
from ..io.output import output_folder, write_atomic

REF_OUTPUTS = ("x", "z", "vx", "vz", "gamma", "v")
REL_TOL = 1e-6


def _platform_name() -> str:
    bits = "64" if _platform.architecture()[0] == "64bit" else "32"
    return {"Linux": "linux", "Windows": "win", "Darwin": "darwin"}.get(_platform.system(), "linux") + bits


def fits(scenario) -> bool:
    """Whether a scenario can be reproduced by the FMU alone with an input file."""
    return (scenario.fmu == "fmi2-cs" and scenario.initial["kind"] == "velocity"
            and scenario.pitch.interpolation == "hold" and scenario.expect["kind"] in ("settle", "step", "landing"))


def _csv(header, rows) -> str:
    lines = [",".join(f'"{h}"' for h in header)]
    lines += [",".join(repr(float(v)) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def reference(scenario) -> dict:
    """glidecore.simulate of the scenario at its communication points, in the scenario's units."""
    from ..scaling import Scales
    from .checks import spec_defaults
    from ..simulation import simulate

    init = scenario.initial
    h = scenario.step
    pitch = scenario.pitch
    # the FMU holds the pitch of each communication point through the step; steps lie on communication points
    for t in pitch.times:
        if abs(t / h - round(t / h)) > 1e-9:
            raise ValueError(f"{scenario.name}: a pitch step at t = {t:g} is not on a communication point")
    kw = {}
    if scenario.units == "physical":
        p = dict(spec_defaults(scenario.species))
        p.update({k: v for k, v in scenario.parameters.items() if k != "strict"})
        kw = {"physical": True, "scales": Scales(p["rho"] * p["chord"] * p["area"] / (2 * p["mass"]), p["chord"],
                                                 p["g"])}
    if init.get("z", 0.0) > 0:
        kw["height"] = init["z"]
    res = simulate(scenario.species, (init["vx"], init["vz"]), lambda t: pitch.rad_at(t), t_max=scenario.stop_time,
                   dt=h, x0=init.get("x", 0.0), max_steps=MAX_POINTS, **kw)  # the largest bound simulate takes
    out = {"time": res.t, "x": res.x, "z": res.z, "vx": res.vx, "vz": res.vz, "gamma": res.gamma, "v": res.v}
    if res.status == "ground":  # the FMU's last output is at the communication point after touchdown
        keep = res.t < res.t[-1]
        out = {k: v[keep] for k, v in out.items()}
    return out


def write_crosscheck(species, out_dir, scenarios=None) -> list[Path]:
    """Write the cross-check folders of ``species`` (an id) for its fitting library scenarios; returns them."""
    from .hosts import pitch_signal, start_values
    from .spec import library
    from ..fmu.build import build_fmu

    chosen = scenarios or [s for s in library().values() if s.species == species and fits(s)]
    root = output_folder(out_dir)
    written = []
    for sc in chosen:
        if not fits(sc):
            raise ValueError(f"scenario {sc.name} cannot be a cross-check case (it needs {sc.fmu}, "
                             f"{sc.initial['kind']} launches, {sc.pitch.interpolation} pitch)")
        model = f"glide_{sc.name}"
        folder = output_folder(root / "fmus" / "2.0" / "cs" / _platform_name() / "glide" / __version__ / model)
        sv = start_values(sc, sc.initial)
        sv.pop("pitch")
        build_fmu(sc.species, 2, folder, overrides=sv, filename=f"{model}.fmu")
        sig = pitch_signal(sc)
        write_atomic(folder / f"{model}_in.csv", _csv(("time", "pitch"), zip(sig["time"], sig["pitch"])))
        ref = reference(sc)
        write_atomic(folder / f"{model}_ref.csv",
                     _csv(("time",) + REF_OUTPUTS, zip(ref["time"], *(ref[k] for k in REF_OUTPUTS))))
        write_atomic(folder / f"{model}_ref.opt",
                     f"StartTime, {sc.start_time!r}\nStopTime, {sc.stop_time!r}\nStepSize, {sc.step!r}\n"
                     f"RelTol, {REL_TOL!r}\n")
        write_atomic(folder / "ReadMe.txt",
                     f"{sc.description}\n\nglide {__version__} scenario '{sc.name}': species {sc.species}, "
                     f"{sc.units} units, communication step {sc.step:g}. The reference is glidecore.simulate "
                     f"(solve_ivp RK45, rtol 1e-10) at the communication points; compare each signal with "
                     f"|out - ref| <= RelTol * max(max |ref|, 1).\n")
        written.append(folder)
    return written


def compare(out_csv, ref_csv, rel_tol) -> float:
    """Largest |out - ref| / max(max |ref|, 1) over the reference's signals and times (after interpolation of
    the output at the reference times)."""
    out = np.genfromtxt(out_csv, delimiter=",", names=True)
    ref = np.genfromtxt(ref_csv, delimiter=",", names=True)
    t_out, t_ref = out[out.dtype.names[0]], ref[ref.dtype.names[0]]
    n = int(np.searchsorted(t_ref, t_out[-1] + 1e-12 * max(1.0, abs(t_out[-1]))))
    worst = 0.0
    for name in ref.dtype.names[1:]:
        r = ref[name][:n]
        o = np.interp(t_ref[:n], t_out, out[name])
        worst = max(worst, float(np.max(np.abs(o - r)) / max(np.max(np.abs(r)), 1.0)))
    return worst
