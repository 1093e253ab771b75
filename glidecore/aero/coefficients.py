"""Lift and drag coefficient models CL(alpha), CD(alpha).

All angles are in **radians** and all derivatives are with respect to alpha in
radians. A model knows the angle-of-attack range over which its data are
valid; evaluating outside it is an explicit choice of the caller:

``outside="raise"`` (default)
    raise :class:`~glidecore.errors.OutOfRangeError` naming the angle;
``outside="nan"``
    return NaN at those angles;
``outside="extend"``
    continue the end polynomial pieces of the spline. This exists for the
    integrators only: they evaluate trial stages a little past the edge inside
    the one step in which an event locates the edge, and return nothing past
    it. No result the package reports is computed outside the range.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import OutOfRangeError, ParameterError

OUTSIDE_MODES = ("raise", "nan", "extend")
#: angles within this many radians past an edge count as inside (floating-point rounding of gamma + theta)
RANGE_TOL = 1e-12


class CoefficientModel:
    """Base class of the lift and drag models CL(alpha), CD(alpha): subclasses implement :meth:`_eval` (CL and
    CD derivative ``nu``).

    The coefficients enter the equations of motion through the forces of eq 2.2; every method takes alpha
    in radians and an ``outside`` mode ('raise', 'nan' or 'extend', see the module docstring) and raises
    :class:`~glidecore.errors.OutOfRangeError` for an angle outside the range when ``outside='raise'``,
    :class:`~glidecore.errors.ParameterError` for an unknown mode.

    Attributes
    ----------
    alpha_min, alpha_max : float
        The valid angle-of-attack range in radians (infinite for a model valid everywhere).
    name : str
        The model's name, used in error messages.
    """

    #: valid angle-of-attack range (radians)
    alpha_min: float = -np.inf
    alpha_max: float = np.inf
    name: str = ""

    @property
    def alpha_range(self) -> tuple[float, float]:
        """Valid angle-of-attack range (alpha_min, alpha_max) in radians."""
        return (self.alpha_min, self.alpha_max)

    def __getstate__(self):
        """Pickled without the system the model keeps for the analyses (:func:`glidecore.species.system_of`):
        its kept results are rebuilt where they are needed, not shipped to another process."""
        state = dict(self.__dict__)
        state.pop("_glide_system", None)
        return state

    @property
    def alpha_range_deg(self) -> tuple[float, float]:
        """Valid angle-of-attack range in degrees (for display)."""
        return (float(np.rad2deg(self.alpha_min)), float(np.rad2deg(self.alpha_max)))

    def _prepare(self, alpha, outside: str):
        if outside not in OUTSIDE_MODES:
            raise ParameterError(f"outside must be one of {OUTSIDE_MODES}, got {outside!r}")
        a = np.asarray(alpha, dtype=float)
        bad = ~((a >= self.alpha_min - RANGE_TOL) & (a <= self.alpha_max + RANGE_TOL))  # NaN is outside
        if outside == "raise" and bad.any():
            worst = a[bad].flat[0]
            lo, hi = self.alpha_range_deg
            what = "NaN" if np.isnan(worst) else f"{np.rad2deg(worst):.6g} deg"
            raise OutOfRangeError(
                f"angle of attack {what} is outside the valid range [{lo:.6g}, {hi:.6g}] deg of "
                f"{self.name or 'this coefficient model'}; pass outside='nan' to get NaN there"
            )
        return a, bad

    def _finish(self, value, bad, outside):
        if outside == "nan" and np.any(bad):
            value = np.where(bad, np.nan, value)
        return value

    def cl(self, alpha, nu: int = 0, outside: str = "raise"):
        """Lift coefficient (``nu=0``) or its ``nu``-th derivative d^nu CL / d alpha^nu (per rad^nu)."""
        a, bad = self._prepare(alpha, outside)
        return self._finish(self._eval(a, nu)[0], bad, outside)

    def cd(self, alpha, nu: int = 0, outside: str = "raise"):
        """Drag coefficient (``nu=0``) or its ``nu``-th derivative d^nu CD / d alpha^nu (per rad^nu)."""
        a, bad = self._prepare(alpha, outside)
        return self._finish(self._eval(a, nu)[1], bad, outside)

    def clcd(self, alpha, outside: str = "raise"):
        """Both coefficients at once: (CL, CD)."""
        a, bad = self._prepare(alpha, outside)
        cl, cd = self._eval(a, 0)
        return self._finish(cl, bad, outside), self._finish(cd, bad, outside)

    def derivatives(self, alpha, order: int = 3, outside: str = "raise"):
        """CL and CD with their derivatives up to ``order``.

        Returns
        -------
        cl, cd : ndarray, shape (order + 1,) + alpha.shape
            ``cl[n]`` is d^n CL / d alpha^n with alpha in radians.
        """
        a, bad = self._prepare(alpha, outside)
        pairs = [self._eval(a, n) for n in range(order + 1)]
        cl = np.array([self._finish(p[0], bad, outside) for p in pairs])
        cd = np.array([self._finish(p[1], bad, outside) for p in pairs])
        return cl, cd

    def _eval(self, a: np.ndarray, nu: int):  # pragma: no cover - abstract
        raise NotImplementedError


class ConstantCoefficients(CoefficientModel):
    """Constant CL and CD, valid at every angle of attack; all derivatives are zero.

    Parameters
    ----------
    cl, cd : float
        The lift and drag coefficients (dimensionless); both finite, CD positive.
    name : str
        The model's name, used in error messages.

    Raises
    ------
    ParameterError
        A coefficient that is not finite, or CD <= 0.
    """

    def __init__(self, cl: float, cd: float, name: str = "constant coefficients"):
        if not (np.isfinite(cl) and np.isfinite(cd)):
            raise ParameterError(f"constant coefficients must be finite, got CL={cl!r}, CD={cd!r}")
        if cd <= 0:
            raise ParameterError(f"drag coefficient must be positive, got CD={cd!r}")
        self.cl0, self.cd0 = float(cl), float(cd)
        self.name = name
        self.alpha_min, self.alpha_max = -np.inf, np.inf  # valid at every angle

    def _eval(self, a, nu):
        if nu == 0:
            return np.full_like(a, self.cl0), np.full_like(a, self.cd0)
        z = np.zeros_like(a)
        return z, z.copy()


@dataclass
class SplineFit:
    """One smoothing spline and the points it was fitted to (alpha in radians)."""

    spline: object  # scipy.interpolate.UnivariateSpline
    alpha: np.ndarray
    values: np.ndarray
    degree: int
    smoothing: float

    def residual(self) -> float:
        """Sum of squared residuals at the fitted points, recomputed from the spline."""
        return float(np.sum((self.spline(self.alpha) - self.values) ** 2))


@dataclass
class SplineCoefficients(CoefficientModel):
    """Smoothing-spline CL(alpha), CD(alpha) fitted to measured data.

    Made by the species' recipe (:class:`~glidecore.Recipe`, :func:`~glidecore.coefficients_of`); the
    derivatives the stability formulas need (eq 2.11-2.12) are the splines' own, per radian.

    Parameters
    ----------
    lift, drag : SplineFit
        The two fits, with their data (alpha in radians).
    alpha_min, alpha_max : float
        Valid range in radians.
    name : str
        The model's name, used in error messages.
    """

    lift: SplineFit
    drag: SplineFit
    alpha_min: float
    alpha_max: float
    name: str = ""
    _derivs: dict = field(default_factory=dict, repr=False)

    def _spl(self, which: int, nu: int):
        key = (which, nu)
        if key not in self._derivs:
            fit = (self.lift, self.drag)[which]
            self._derivs[key] = fit.spline.derivative(nu) if 0 < nu <= fit.degree else None
        return self._derivs[key]

    def _eval(self, a, nu):
        out = []
        for which, fit in enumerate((self.lift, self.drag)):
            if nu == 0:
                out.append(fit.spline(a.ravel()).reshape(a.shape))
            elif nu > fit.degree:
                out.append(np.zeros_like(a))  # a degree-k spline has zero (k+1)-th derivative between knots
            else:
                out.append(self._spl(which, nu)(a.ravel()).reshape(a.shape))
        return out[0], out[1]
