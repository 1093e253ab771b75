"""A PI pitch controller of the glide angle: designed with python-control, built as an FMI 2.0 FMU.

Design (:func:`design_pi`): the glide system in the scenario's units is
linearised with python-control (``control.linearize`` of
:func:`glidecore.analysis.linearize.glide_iosys`, Richardson-extrapolated) at
the target equilibrium, giving x' = A x + B u, gamma = C x. The controller
is u = pitch_trim + kp e + ki integral(e) with e = gamma - gamma_ref, clipped to
the pitch limits, the integral held while u is beyond a limit and e pushes it
further (conditional integration, fmu_src/controller_fmi2.py). The
gains are the ones (on a grid, refined by Nelder-Mead) that make the
closed-loop poles decay fastest with a damping ratio of at least
``damping``; the design is then checked in discrete time as co-simulated:
the plant sampled with a zero-order hold at the communication step
(``control.c2d``), the controller integrating with the step, and the
measurement one step old (masters such as libcosim pass values between
FMUs once per step). A saddle, unstable at fixed pitch, becomes a stable
closed-loop equilibrium.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .. import __version__
from ..errors import ParameterError
from ..io.jsonfile import dumps
from ..io.output import output_folder

#: the controller's variables (name, causality, variability, unit, description), as in the glide FMU's spec
CONTROLLER_VARIABLES = (
    ("gamma", "input", "continuous", "rad", "measured glide angle"),
    ("kp", "parameter", "tunable", None, "proportional gain (rad of pitch per rad of glide-angle error)"),
    ("ki", "parameter", "tunable", None, "integral gain (rad of pitch per rad of glide-angle error per time unit)"),
    ("gamma_ref", "parameter", "tunable", "rad", "glide angle to hold"),
    ("pitch_trim", "parameter", "tunable", "rad", "pitch at the target equilibrium (feed-forward)"),
    ("pitch_min", "parameter", "tunable", "rad", "lower pitch limit"),
    ("pitch_max", "parameter", "tunable", "rad", "upper pitch limit"),
    ("pitch", "output", "continuous", "rad", "commanded pitch for the next step"),
)


@dataclass(frozen=True)
class PIDesign:
    """Gains and their check. Angles in rad; rates in 1/(time unit of ``units``)."""

    species: str
    units: str
    gamma_ref: float
    pitch_trim: float
    equilibrium_type: str
    kp: float
    ki: float
    step: float
    open_loop_poles: tuple
    closed_loop_poles: tuple
    discrete_poles_abs: tuple

    def as_dict(self) -> dict:
        d = asdict(self)
        for k in ("open_loop_poles", "closed_loop_poles"):
            d[k] = [[float(np.real(z)), float(np.imag(z))] for z in d[k]]
        d["gamma_ref_deg"], d["pitch_trim_deg"] = math.degrees(self.gamma_ref), math.degrees(self.pitch_trim)
        return d


def _plant(species, equilibrium, units):
    from ..analysis.linearize import glide_iosys, linearize_accurate
    from ..species import get_species
    from ..runtime.system import GlideSystem

    sp = get_species(species)
    c = sp.coefficients()
    if units == "physical":
        sc = sp.physical_defaults().scales()
        system, V = GlideSystem(c, "physical", sc), sc.velocity
    else:
        system, V = GlideSystem(c), 1.0
    lin = linearize_accurate(glide_iosys(system), [equilibrium.vx * V, equilibrium.vz * V], [equilibrium.pitch],
                             1e-5 * V)
    return np.asarray(lin.A), np.asarray(lin.B), np.asarray(lin.C)[:1]


def _closed(A, B, C, kp, ki):
    return np.block([[A + kp * B @ C, ki * B], [C, np.zeros((1, 1))]])


def _discrete(A, B, C, kp, ki, h):
    """Co-simulated loop: z = (x_k, xi_k, u_k); x_{k+1} = Ad x + Bd u; xi_{k+1} = xi + h e_k;
    u_{k+1} = kp e_k + ki xi_{k+1}, e_k = C x_k."""
    import control

    d = control.c2d(control.ss(A, B, C, 0), h, method="zoh")
    Ad, Bd = np.asarray(d.A), np.asarray(d.B)
    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n + 1:] = Ad, Bd
    M[n, :n], M[n, n] = h * C, 1.0
    M[n + 1, :n], M[n + 1, n] = (kp + ki * h) * C, ki
    return np.linalg.eigvals(M)


def design_pi(species, pitch: float, equilibrium: str = "saddle", units: str = "physical", step: float = 0.01,
              damping: float = 0.6) -> PIDesign:
    """PI gains holding the ``equilibrium`` ('saddle', 'stable', or an index) of ``species`` at ``pitch`` (rad)."""
    import control
    from scipy.optimize import minimize

    from ..analysis.equilibria import equilibria
    from ..species import get_species

    eqs = equilibria(get_species(species).coefficients(), pitch)
    if isinstance(equilibrium, int):
        pick = [eqs[equilibrium]] if 0 <= equilibrium < len(eqs) else []
    else:
        pick = [e for e in eqs if e.type.startswith(equilibrium)]
    if not pick:
        raise ParameterError(f"no {equilibrium} equilibrium of {species} at pitch {math.degrees(pitch):g} deg; "
                             f"there are: {[e.type for e in eqs]}")
    e = pick[0]
    A, B, C = _plant(species, e, units)

    def cost(k):
        p = np.linalg.eigvals(_closed(A, B, C, k[0], k[1]))
        zeta = -p.real / np.maximum(np.abs(p), 1e-12)
        return float(np.max(p.real) + 10.0 * np.sum(np.maximum(damping - zeta, 0.0)))

    scale = 1.0 / max(np.abs(B).max() * np.abs(C).max(), 1e-12)  # gains of order one in the loop
    grid = [(a * scale, b * scale) for a in np.linspace(-3, 3, 61) for b in np.linspace(-6, 6, 61)]
    k0 = min(grid, key=cost)
    k = minimize(cost, k0, method="Nelder-Mead", options={"xatol": 1e-8 * scale, "fatol": 1e-10}).x
    cl = np.linalg.eigvals(_closed(A, B, C, k[0], k[1]))
    dz = np.abs(_discrete(A, B, C, k[0], k[1], step))
    if np.max(cl.real) >= 0 or np.max(dz) >= 1:
        raise ParameterError(f"no stabilising PI gains found for the {e.type} of {species} at "
                             f"{math.degrees(pitch):g} deg (step {step:g})")
    return PIDesign(get_species(species).id, units, float(e.gamma), float(pitch), e.type, float(k[0]), float(k[1]),
                    float(step), tuple(complex(z) for z in control.poles(control.ss(A, B, C, 0))),
                    tuple(complex(z) for z in cl), tuple(float(z) for z in dz))


def build_controller(design: PIDesign | None = None, out_dir=".", *, kp=None, ki=None, gamma_ref=None,
                     pitch_trim=0.0, pitch_limits=(-math.pi / 4, math.pi / 4), step=0.01, stop_time=10.0) -> Path:
    """Write the PI controller FMU (FMI 2.0 CS) with the design's gains (or the given ones); returns its path."""
    from ..io.cache import content_hash as _hash
    from .builder_imports import installed_builder
    from .xml import complete_model_description

    if design is not None:
        kp, ki, gamma_ref, pitch_trim, step = design.kp, design.ki, design.gamma_ref, design.pitch_trim, design.step
    for name, v in (("kp", kp), ("ki", ki), ("gamma_ref", gamma_ref), ("pitch_trim", pitch_trim)):
        if v is None or not math.isfinite(v):
            raise ParameterError(f"the controller needs a finite {name}, got {v!r}")
    for name, v in (("step", step), ("stop_time", stop_time)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"the controller needs a finite {name} > 0, got {v!r}")
    if len(pitch_limits) != 2 or any(math.isnan(v) for v in pitch_limits) or not pitch_limits[0] < pitch_limits[1]:
        raise ParameterError(f"pitch_limits must be (lowest, highest) with lowest < highest (infinite for no "
                             f"limit), got {tuple(pitch_limits)!r}")
    defaults = {"kp": kp, "ki": ki, "gamma_ref": gamma_ref, "pitch_trim": pitch_trim,
                "pitch_min": pitch_limits[0], "pitch_max": pitch_limits[1]}
    spec = {"glide_version": __version__, "defaults": defaults, "step_size": step, "stop_time": stop_time,
            "design": design.as_dict() if design is not None else None,
            "variables": [{"name": n, "type": "Real", "causality": c, "variability": v, "unit": u,
                           "display_unit": "deg" if u == "rad" else None, "description": d,
                           "start": defaults.get(n, gamma_ref if n == "gamma" else pitch_trim)}
                          for n, c, v, u, d in CONTROLLER_VARIABLES],
            "units": [{"name": "rad", "base": {"rad": 1}, "display": {"deg": 180.0 / math.pi}}]}
    template = (Path(str(resources.files("glidecore.fmu_src"))) / "controller_fmi2.py").read_text(encoding="utf-8")
    spec_text = dumps(spec, indent=1, nonfinite="keep")  # infinite pitch limits: no limit
    model_id = f"glide_pi_controller_{_hash(__version__, template, spec_text)}"
    out = output_folder(out_dir)
    target = out / "glide_pi_controller.fmu"
    with tempfile.TemporaryDirectory(prefix="glide_ctl_") as tmp:
        tmp = Path(tmp)
        script = tmp / f"{model_id}.py"
        script.write_text(template.replace("GlideController", model_id), encoding="utf-8")
        (tmp / "glide_controller.json").write_text(spec_text, encoding="utf-8")
        built = tmp / "out" / f"{model_id}.fmu"
        built.parent.mkdir()
        # apart from the copies of pythonfmu and of this controller's slave module that a host left in this process
        with installed_builder(2, own_modules=(model_id,), build_dirs=(tmp,)) as FmuBuilder:
            FmuBuilder.build_FMU(script, dest=built, project_files=[tmp / "glide_controller.json"],
                                 canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                 canHandleVariableCommunicationStepSize=True)
        complete_model_description(built, spec, 2)
        # a fresh name of this build (mkstemp), never one a link could have been planted at (issue 30)
        fd, tmp_target = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.close(fd)
        shutil.move(str(built), tmp_target)  # onto a regular file of ours: replaced, nothing followed
        os.replace(tmp_target, target)
    return target
