"""A pitch history flown by the glide FMU: fmpy runs the FMU with the history's theta(t) as its pitch input
table, and the result is compared with the library's glide (:func:`drive_fmu`; the check of
:mod:`glidecore.analysis.pitch_history` that its fitted pitch drives the packaged model to the same glide).

SI units (s, m, m/s), pitch in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.pitch_history import PitchHistory
from ..errors import ParameterError
from ..species import coefficients_of


@dataclass
class FmuCheck:
    """The glide FMU driven by a pitch history (fmpy, pitch as an input table) against the library's glide.

    ``max_abs``: largest |FMU - library| of x, z (m), vx, vz (m/s); ``max_rel``: the same divided by each
    variable's largest magnitude over the glide; ``n``: compared communication points; ``step`` (s).
    ``library_vs_fit``: largest difference (m, m/s) between the library's adaptive glide and the fit's RK4 glide
    at the film's samples.
    """

    fmu: str
    step: float
    n: int
    max_abs: dict
    max_rel: float
    library_vs_fit: float

    def as_dict(self) -> dict:
        return {"fmu": self.fmu, "step_s": self.step, "n": self.n, "max_abs": self.max_abs, "max_rel": self.max_rel,
                "library_vs_fit": self.library_vs_fit}


def library_glide(history: PitchHistory, dt: float | None = None, species=None, data_dir=None):
    """The library's glide (:func:`glidecore.simulate`, physical units, adaptive RK45 at rtol 1e-10) from the
    history's launch state driven by its pitch; times from 0 at the first sample. z is shifted by the launch
    height (simulate starts at z = 0 when no ground is given)."""
    from ..simulation import simulate

    model = coefficients_of(species if species is not None else history.species_model, data_dir)
    tr = history.trajectory
    x0, z0, vx0, vz0 = (float(v) for v in history.launch)
    r = simulate(model, (vx0, vz0), history.pitch_function(), physical=True, scales=tr.scales(),
                 t_max=history.duration, dt=dt, x0=x0)
    r.z = r.z + z0
    return r


def drive_fmu(history: PitchHistory, fmu_path, step: float = 1e-3, fmi_type: str = "CoSimulation",
              data_dir=None) -> FmuCheck:
    """Run the glide FMU at ``fmu_path`` (any glide FMU of the history's species: Python or native, FMI 2 or
    3) in fmpy with the history as its pitch input table (:meth:`PitchHistory.fmu_input`), the launch state
    and the animal's sizes as start values, and compare its x, z, vx, vz with the library's glide
    (:func:`library_glide`) at every communication point."""
    from fmpy import simulate_fmu

    tr = history.trajectory
    x0, z0, vx0, vz0 = (float(v) for v in history.launch)
    start = {"x0": x0, "z0": z0, "vx0": vx0, "vz0": vz0, "mass": tr.mass, "area": tr.area, "chord": tr.chord,
             "rho": tr.rho, "g": tr.g, "rescaled": False}
    stop = step * math.floor(history.duration / step + 1e-9)
    res = simulate_fmu(str(fmu_path), fmi_type=fmi_type, start_time=0.0, stop_time=stop, output_interval=step,
                       input=history.fmu_input(step), start_values=start, output=["x", "z", "vx", "vz"])
    lib = library_glide(history, dt=step, data_dir=data_dir)
    n = min(res["time"].size, lib.t.size)
    if not np.allclose(res["time"][:n], lib.t[:n], rtol=0, atol=1e-9):
        raise ParameterError("the FMU's communication points do not match the library's output times")
    max_abs, rel = {}, 0.0
    for k in ("x", "z", "vx", "vz"):
        a, b = res[k][:n], getattr(lib, k)[:n]
        d = float(np.max(np.abs(a - b)))
        max_abs[k] = d
        rel = max(rel, d / max(float(np.max(np.abs(b))), 1e-12))
    # the library against the fit's own RK4 glide at the samples
    tau = history.t - history.t0
    from ..simulation import simulate as _sim

    model = coefficients_of(history.species_model, data_dir)
    li = _sim(model, (vx0, vz0), history.pitch_function(), physical=True, scales=tr.scales(),
              t_max=history.duration, x0=x0, dt=float(np.median(np.diff(tau))))
    m = min(li.t.size, tau.size)
    lvf = 0.0
    if np.allclose(li.t[:m], tau[:m], atol=1e-9):
        lib4 = np.column_stack([li.x[:m], li.z[:m] + z0, li.vx[:m], li.vz[:m]])
        lvf = float(np.max(np.abs(lib4 - history.model[:m])))
    else:
        lvf = float("nan")
    return FmuCheck(str(fmu_path), step, int(n), max_abs, rel, lvf)
