"""The design vector ``x = (c, d, z)`` of a :class:`~glidecore.design.problem.Problem`: the B-spline
coefficients of the corrections of CL (``c``) and CD (``d``), then the extra scalars ``z`` (angles of attack of
folds, branch ends and Hopf points, free fold pitches, a margin), with their bounds, first guesses and the
linear maps from ``x`` to the curves."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Extra:
    """One extra scalar of the design vector: a name, bounds and a first guess."""

    name: str
    lo: float
    hi: float
    guess: float
    unit: str = "rad"


class DesignVector:
    """The variables of the design problem (a part of :class:`~glidecore.design.problem.Problem`: it uses
    its ``n``, ``extras``, ``coef_bounds``, ``inner_bounds``, ``basis`` and ``base``)."""

    @property
    def size(self) -> int:
        return 2 * self.n + len(self.extras)

    def extra(self, name, lo, hi, guess, unit="rad") -> int:
        """Add an extra scalar; returns its index into z."""
        self.extras.append(Extra(name, float(lo), float(hi), float(min(max(guess, lo), hi)), unit))
        return len(self.extras) - 1

    def split(self, x):
        n = self.n
        return x[:n], x[n:2 * n], x[2 * n:]

    def bounds(self, inner: bool = False):
        """Bounds of the design vector: the coefficients' search box, or with ``inner`` the inner box (a
        sufficient condition for the change limits and cd_min, see :func:`glidecore.design.limit_rows.add_limits`), then the extras'."""
        lo, hi, _ = self.inner_bounds if inner and self.inner_bounds is not None else self.coef_bounds
        b = [(None if not np.isfinite(a) else float(a), None if not np.isfinite(c) else float(c))
             for a, c in zip(lo, hi)]
        return b + [(e.lo, e.hi) for e in self.extras]

    def bound_rows(self):
        """The coefficient bounds as rows (M x + b >= 0) with their groups, for the elastic problem."""
        lo, hi, groups = self.coef_bounds
        rows, b, g = [], [], []
        for j in range(2 * self.n):
            for val, sgn in ((lo[j], 1.0), (hi[j], -1.0)):
                if np.isfinite(val):
                    r = np.zeros(self.size)
                    r[j] = sgn
                    rows.append(r)
                    b.append(-sgn * val)
                    g.append(groups[j])
        return (np.array(rows).reshape(-1, self.size), np.array(b), g)

    def guess(self) -> np.ndarray:
        return np.r_[np.zeros(2 * self.n), [e.guess for e in self.extras]]

    def z_row(self, index: int, weight: float = 1.0) -> np.ndarray:
        r = np.zeros(len(self.extras))
        r[index] = weight
        return r

    def at(self, i: int, rows: int = 1, weight: float = 1.0) -> np.ndarray:
        """A (rows, extras so far) matrix selecting extra ``i`` (times ``weight``) in every row."""
        A = np.zeros((rows, len(self.extras)))
        A[:, i] = weight
        return A

    def curve_rows(self, alpha, which: str, nu: int = 0):
        """(M, b) with M x + b = CL^(nu)(alpha) (``which`` 'cl') or CD^(nu)(alpha)."""
        a = np.atleast_1d(np.asarray(alpha, float))
        B = self.basis.matrix(a, nu)
        M = np.zeros((a.size, self.size))
        if which == "cl":
            M[:, :self.n] = B
            b = self.base.cl(a, nu)
        else:
            M[:, self.n:2 * self.n] = B
            b = self.base.cd(a, nu)
        return M, np.asarray(b, float)
