"""theta(t): the pitch spline of a pitch history, and the parameterised pitches (spline, constant, zero) that the
fits drive the glide with (:class:`glidecore.integrate.rk4_sensitivity.SensitivityDrive` calls their ``values``
and ``basis``).

Time in s, angles in rad; part of :mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import math

import numpy as np

from ...checks import positive
from ...io.limits import check_size

DEG = 180.0 / math.pi
#: spacing of the pitch spline's knots (s): 8 knots per second resolve pitch oscillations of 2 Hz (issue 29: at
#: 0.25 s a 2 Hz sine of 3 deg came back with an RMS error of 2 deg); the roughness penalty keeps slower
#: histories as smooth as the data ask
KNOT_SPACING_S = 0.125
#: the spline's degree (cubic: continuous pitch rate and acceleration)
DEGREE = 3
#: limits of one fit (coefficients of the pitch spline)
MAX_COEFFICIENTS = 400


# --- the pitch spline -----------------------------------------------------------------------------------------
class PitchSpline:
    """theta(t) as a clamped B-spline over the glide (time in s from the first sample ``t0``; rad).

    Before the first and after the last sample the pitch holds its end values.
    """

    def __init__(self, knots, coefficients, t0: float = 0.0, degree: int = DEGREE):
        from scipy.interpolate import BSpline

        self.knots = np.asarray(knots, float)
        self.coefficients = np.asarray(coefficients, float)
        self.t0 = float(t0)
        self.degree = int(degree)
        self.span = (float(self.knots[self.degree]), float(self.knots[-self.degree - 1]))
        self._spl = BSpline(self.knots, self.coefficients, self.degree)
        self._dspl = self._spl.derivative()
        self._basis = BSpline(self.knots, np.eye(self.coefficients.size), self.degree)

    @classmethod
    def uniform(cls, duration: float, spacing: float = KNOT_SPACING_S, t0: float = 0.0, degree: int = DEGREE,
                coefficients=None):
        """Knots every ``spacing`` s (rounded so that a whole number of intervals spans ``duration``)."""
        positive("knot spacing", spacing, "s")
        # counted before anything is allocated (--knot-spacing 1e-9 once took 6 GB before the check)
        check_size(f"coefficients of the pitch spline (duration {duration:.4g} s / knot spacing {spacing:.3g} s)",
                   max(1.0, round(duration / spacing)) + degree, MAX_COEFFICIENTS, how=None)
        m = max(1, int(round(duration / spacing)))
        inner = np.linspace(0.0, duration, m + 1)
        knots = np.concatenate([[0.0] * degree, inner, [duration] * degree])
        nc = m + degree
        return cls(knots, np.zeros(nc) if coefficients is None else coefficients, t0, degree)

    @property
    def spacing(self) -> float:
        return float(self.knots[self.degree + 1] - self.knots[self.degree])

    def with_coefficients(self, c) -> "PitchSpline":
        return PitchSpline(self.knots, c, self.t0, self.degree)

    def _tau(self, t):
        return np.clip(np.asarray(t, float) - self.t0, *self.span)

    def __call__(self, t):
        """theta (rad) at times ``t`` (s, the trajectory's clock)."""
        return self._spl(self._tau(t))

    def rate(self, t):
        """d theta / dt (rad/s); zero outside the glide."""
        tt = np.asarray(t, float) - self.t0
        r = self._dspl(self._tau(t))
        return np.where((tt < self.span[0]) | (tt > self.span[1]), 0.0, r)

    def basis(self, t) -> np.ndarray:
        """d theta / d coefficients at times ``t``: shape t.shape + (n_coefficients,)."""
        return self._basis(self._tau(t))

    def as_dict(self) -> dict:
        return {"degree": self.degree, "t0_s": self.t0, "knots_s": self.knots.tolist(),
                "coefficients_deg": (self.coefficients * DEG).tolist()}


class _Pitch:
    """A parameterised pitch (rad): ``kind`` 'spline' (the B-spline's coefficients), 'constant' (one value) or
    'zero' (no parameter)."""

    def __init__(self, kind: str, spline: PitchSpline | None = None):
        self.kind = kind
        self.spline = spline
        self.n = spline.coefficients.size if kind == "spline" else (1 if kind == "constant" else 0)

    def values(self, c, tau) -> np.ndarray:
        if self.kind == "spline":
            return self.spline.with_coefficients(c)(tau)
        return np.full(np.shape(tau), float(c[0]) if self.kind == "constant" else 0.0)

    def basis(self, tau) -> np.ndarray:
        if self.kind == "spline":
            return self.spline.basis(tau)
        return np.ones(np.shape(tau) + (self.n,))
