"""Coefficient curves changed on purpose: scaled, shifted in angle of attack, or by a user function.

For designing lift and drag curves (the paper's closing suggestion) and for parameter sweeps
(:mod:`glidecore.analysis.sweep`):

* :class:`TransformedCoefficients`: CL_t(alpha) = s_L CL(alpha - delta), CD_t(alpha) = s_D CD(alpha - delta),
  exact with all derivatives (eq 2.10-2.12 need up to the third), valid range shifted by delta;
* :func:`user_transformed`: a Python function f(alpha, cl, cd, value) -> (cl, cd) applied on a grid of
  0.05 deg over the valid range and interpolated by cubic splines (s = 0), so that its derivatives exist.

Angles in radians.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np

from ..errors import DataFileError, ParameterError
from .coefficients import CoefficientModel, SplineCoefficients, SplineFit


class TransformedCoefficients(CoefficientModel):
    """``base`` with CL scaled by ``cl_scale``, CD by ``cd_scale`` and the curves moved by ``shift`` (rad)."""

    def __init__(self, base: CoefficientModel, cl_scale: float = 1.0, cd_scale: float = 1.0, shift: float = 0.0):
        for name, v in (("cl_scale", cl_scale), ("cd_scale", cd_scale), ("alpha shift", shift)):
            if not math.isfinite(v):
                raise ParameterError(f"{name} must be finite, got {v!r}")
        if not cd_scale > 0:
            raise ParameterError(f"cd_scale must be positive (drag stays positive), got {cd_scale!r}")
        self.base, self.cl_scale, self.cd_scale, self.shift = base, float(cl_scale), float(cd_scale), float(shift)
        self.alpha_min, self.alpha_max = base.alpha_min + self.shift, base.alpha_max + self.shift
        self.name = (f"{base.name or 'coefficients'} (CL x {cl_scale:g}, CD x {cd_scale:g}, alpha shifted "
                     f"{math.degrees(shift):g} deg)")

    def _eval(self, a, nu):
        cl, cd = self.base._eval(np.asarray(a, float) - self.shift, nu)
        return self.cl_scale * cl, self.cd_scale * cd


def load_function(spec: str):
    """``'path/to/file.py:name'`` -> the function ``name`` defined in that file."""
    if ":" not in str(spec):
        raise ParameterError(f"a user transform is 'file.py:function', got {spec!r}")
    path, name = str(spec).rsplit(":", 1)
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"user transform file {path!r} does not exist")
    mod_spec = importlib.util.spec_from_file_location(f"glide_user_{p.stem}", p)
    module = importlib.util.module_from_spec(mod_spec)
    try:
        mod_spec.loader.exec_module(module)
    except Exception as exc:  # noqa: BLE001  the user's file: say which and why
        raise ParameterError(f"user transform file {path!r} failed to load: {type(exc).__name__}: {exc}") from None
    fn = getattr(module, name, None)
    if not callable(fn):
        raise ParameterError(f"{path!r} defines no function {name!r}")
    return fn


def user_transformed(base: CoefficientModel, fn, value: float, step_deg: float = 0.05) -> SplineCoefficients:
    """``fn(alpha_rad, cl, cd, value) -> (cl, cd)`` on a 0.05-deg grid of ``base``'s range, as cubic splines."""
    from scipy.interpolate import UnivariateSpline

    lo, hi = base.alpha_range
    if not (math.isfinite(lo) and math.isfinite(hi)):
        lo, hi = math.radians(-30.0), math.radians(90.0)
    a = np.linspace(lo, hi, max(8, int(round(math.degrees(hi - lo) / step_deg)) + 1))
    cl, cd = base.clcd(a)
    try:
        out = fn(a.copy(), cl.copy(), cd.copy(), float(value))
        cl2, cd2 = (np.asarray(x, float) for x in out)
    except Exception as exc:  # noqa: BLE001  the user's function: say what went wrong
        raise ParameterError(f"user transform failed at value {value!r}: {type(exc).__name__}: {exc}") from None
    if cl2.shape != a.shape or cd2.shape != a.shape:
        raise ParameterError(f"user transform must return (cl, cd) arrays of shape {a.shape}, got {cl2.shape}, "
                             f"{cd2.shape}")
    if not (np.all(np.isfinite(cl2)) and np.all(np.isfinite(cd2))):
        raise ParameterError(f"user transform returned NaN or infinite coefficients at value {value!r}")
    if np.any(cd2 <= 0):
        raise ParameterError(f"user transform returned CD <= 0 at value {value!r}: drag must stay positive")
    fits = []
    for y in (cl2, cd2):
        try:
            fits.append(SplineFit(UnivariateSpline(a, y, k=3, s=0), a, y, 3, 0.0))
        except Exception as exc:  # noqa: BLE001
            raise DataFileError("user transform", f"spline of the transformed curve failed: {exc}") from None
    return SplineCoefficients(fits[0], fits[1], float(lo), float(hi), f"{base.name} (user transform {value:g})")
