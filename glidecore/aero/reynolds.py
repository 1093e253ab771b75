"""Coefficients that depend on the Reynolds number: CL(alpha, Re), CD(alpha, Re) from a family of curves.

A family is one pair of fitted curves per Reynolds number Re_1 < ... < Re_n (a family of solver polars,
:func:`glidecore.io.polars.read_polar_family`, or measured curves at several speeds). Between the members
the coefficients are a natural cubic spline in x = ln Re through the members' values at the same angle:

    CL(alpha, Re) = sum_i w_i(ln Re) CL_i(alpha),

with w_i the natural cubic spline's cardinal functions over the knots ln Re_i (two members: linear in
ln Re). They are C^2 in ln Re (no kinks between members), exact at each member, and sum to one, so that
a family whose members are all the same is that member's curves (to rounding). Outside [Re_1, Re_n] the
family has no data: evaluating there raises OutOfRangeError, as an angle outside the data range does.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import OutOfRangeError, ParameterError
from .coefficients import RANGE_TOL, CoefficientModel


class ReynoldsFamily:
    """CL(alpha, Re), CD(alpha, Re) of a family of coefficient models, smooth in ln Re.

    Parameters
    ----------
    members : sequence of (float, CoefficientModel)
        (Reynolds number, its curves), at least two, Reynolds numbers positive and distinct.
    name : str

    Attributes
    ----------
    reynolds : ndarray
        The members' Reynolds numbers, increasing.
    alpha_min, alpha_max : float
        The angles (rad) every member covers.
    """

    def __init__(self, members, name: str = ""):
        members = sorted(((float(r), m) for r, m in members), key=lambda t: t[0])
        if len(members) < 2:
            raise ParameterError(f"a Reynolds family needs at least two members, got {len(members)}")
        re_ = np.array([r for r, _ in members])
        if not np.all(np.isfinite(re_)) or np.any(re_ <= 0) or np.any(np.diff(re_) <= 0):
            raise ParameterError(f"the members' Reynolds numbers must be positive and distinct, got {re_.tolist()}")
        self.reynolds = re_
        self.models = [m for _, m in members]
        self.name = name
        self.alpha_min = max(m.alpha_min for m in self.models)
        self.alpha_max = min(m.alpha_max for m in self.models)
        if not self.alpha_min < self.alpha_max:
            raise ParameterError("the members of a Reynolds family share no range of angles of attack")
        x = np.log(re_)
        self._x = x
        eye = np.eye(x.size)
        self._w = None if x.size == 2 else CubicSpline(x, eye, axis=0, bc_type="natural")

    def weights(self, reynolds, nu: int = 0) -> np.ndarray:
        """w_i (``nu`` = 0) or d^nu w_i / d(ln Re)^nu at ``reynolds`` (shape (n,) + reynolds.shape)."""
        x = np.log(np.asarray(reynolds, float))
        bad = ~((x >= self._x[0] - RANGE_TOL) & (x <= self._x[-1] + RANGE_TOL))
        if np.any(bad):
            r = np.asarray(reynolds, float)[bad].flat[0]
            raise OutOfRangeError(f"Reynolds number {r:.6g} is outside the family {self.name or ''} "
                                  f"[{self.reynolds[0]:.6g}, {self.reynolds[-1]:.6g}]")
        x = np.clip(x, self._x[0], self._x[-1])
        if self._w is None:  # two members: linear in ln Re
            t = (x - self._x[0]) / (self._x[1] - self._x[0])
            if nu == 0:
                return np.array([1.0 - t, t])
            if nu == 1:
                d = np.full_like(t, 1.0 / (self._x[1] - self._x[0]))
                return np.array([-d, d])
            return np.zeros((2,) + np.shape(t))
        return np.moveaxis(self._w(x, nu), -1, 0)

    def derivatives(self, alpha, reynolds, order_alpha: int = 1, order_re: int = 1):
        """CL, CD and their partial derivatives.

        Returns
        -------
        cl, cd : ndarray, shape (order_alpha + 1, order_re + 1) + broadcast shape
            ``cl[j, k]`` = d^(j+k) CL / d alpha^j d(ln Re)^k (alpha in radians).
        """
        a, r = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(reynolds, float))
        per = [m.derivatives(a, order=order_alpha) for m in self.models]  # each (cl, cd): (order+1,) + shape
        cls = np.array([p[0] for p in per])  # (n, order_alpha + 1) + shape
        cds = np.array([p[1] for p in per])
        out_l = np.empty((order_alpha + 1, order_re + 1) + a.shape)
        out_d = np.empty_like(out_l)
        for k in range(order_re + 1):
            w = self.weights(r, k)  # (n,) + shape
            out_l[:, k] = np.sum(w[:, None] * cls, axis=0)
            out_d[:, k] = np.sum(w[:, None] * cds, axis=0)
        return out_l, out_d

    def clcd(self, alpha, reynolds):
        """(CL, CD) at angles ``alpha`` (rad) and Reynolds numbers ``reynolds``."""
        cl, cd = self.derivatives(alpha, reynolds, 0, 0)
        return cl[0, 0], cd[0, 0]

    def at(self, reynolds) -> "FrozenReynolds":
        """The family's curves at one Reynolds number, as a coefficient model."""
        return FrozenReynolds(self, float(reynolds))


class FrozenReynolds(CoefficientModel):
    """A :class:`ReynoldsFamily` at one fixed Reynolds number: an ordinary coefficient model."""

    def __init__(self, family: ReynoldsFamily, reynolds: float):
        family.weights(reynolds)  # in range
        self.family, self.re = family, reynolds
        self.alpha_min, self.alpha_max = family.alpha_min, family.alpha_max
        self.name = f"{family.name} at Re {reynolds:.4g}"

    def _eval(self, a, nu):
        per = [m.derivatives(a, order=nu) for m in self.family.models]
        w = self.family.weights(self.re)
        return (sum(wi * p[0][nu] for wi, p in zip(w, per)), sum(wi * p[1][nu] for wi, p in zip(w, per)))
