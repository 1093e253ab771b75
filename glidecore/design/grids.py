"""Where the rows of a design problem hold: the grids of the design range (with the refinement's angles),
the pairs of neighbouring angles of the window conditions, the fractions of a branch segment, and the roots
of the base's pitch (the first guesses of the extras)."""

from __future__ import annotations

import math

import numpy as np

from .margins import DENSE_POINTS, DENSE_STEP_DEG, SEGMENT_POINTS, WINDOW_STEP_DEG


def _roots(theta_fn, lo, hi, pitch_rad, n=801):
    a = np.linspace(lo, hi, n)
    f = theta_fn(a) - pitch_rad
    idx = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    return [float(a[i] - f[i] * (a[i + 1] - a[i]) / (f[i + 1] - f[i])) for i in idx]


def _rad(deg):
    return math.radians(deg)


def _fractions(P, key: str) -> np.ndarray:
    """The fractions 0 .. 1 of a branch segment where its rows hold: SEGMENT_POINTS + 1 even ones and the
    refinement's (DENSE_POINTS + 1 in a probe)."""
    if P.refine.get("dense"):
        return np.linspace(0.0, 1.0, DENSE_POINTS + 1)
    s = np.r_[np.linspace(0.0, 1.0, SEGMENT_POINTS + 1), P.refine.get("s", {}).get(key, [])]
    return _unique(s, 1e-9)


def _unique(v, tol):
    v = np.sort(np.asarray(v, float))
    if v.size == 0:
        return v
    keep = np.r_[True, np.diff(v) > tol]
    return v[keep]


def _grid(P, step_deg):
    """A grid (rad) of the design range about ``step_deg`` apart, with the refinement's angles (DENSE_STEP_DEG
    apart in a probe)."""
    if P.refine.get("dense"):
        step_deg = min(step_deg, DENSE_STEP_DEG)
    n = max(8, int(round(math.degrees(P.hi - P.lo) / step_deg)) + 1)
    extra = [a for a in P.refine.get("alpha", []) if P.lo < a < P.hi]
    return _unique(np.r_[np.linspace(P.lo, P.hi, n), extra], 1e-9)


def _pairs(P):
    """Neighbouring angles (rad) of the window grid: every interval of WINDOW_STEP_DEG over the range, split
    at the refinement's angles."""
    g = _grid(P, WINDOW_STEP_DEG)
    return g[:-1], g[1:]
