"""Derivatives of sampled signals by moving-window first-degree polynomial fits (paper SI section 4)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError


def moving_window_slope(t, y, window: int = 81) -> np.ndarray:
    """dy/dt by least-squares lines over a moving window.

    At sample i the line is fitted to samples ``max(0, i - h) .. min(n - 1, i + h)``
    with ``h = (window - 1) // 2``: a centred window of ``window`` points in
    the interior, and at each end a window that starts as the half-window
    (h + 1 points) and grows one point per sample until it is whole. The slope
    of the fitted line is the derivative at sample i.

    Exact for polynomials of degree <= 1 everywhere; for degree 2 exact where
    the window is centred (the slope of a line fitted to a parabola equals
    the parabola's derivative at the window's mean time).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, strictly increasing (any spacing).
    y : array_like, shape (n,) or (n, m)
        Samples; columns are differentiated independently.
    window : int
        Odd window length >= 3 (81 points = 0.64 s at 125 Hz by default).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if not (isinstance(window, (int, np.integer)) and window >= 3 and window % 2 == 1):
        raise ParameterError(f"window must be an odd integer >= 3, got {window!r}")
    n = t.size
    if t.ndim != 1 or y.shape[0] != n:
        raise ParameterError(f"t and y must have the same length, got {t.shape} and {y.shape}")
    if n < window:
        raise ParameterError(f"{n} samples are fewer than the window of {window}")
    if not np.all(np.isfinite(t)) or not np.all(np.isfinite(y)):
        raise ParameterError("t and y must be finite")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    h = (window - 1) // 2
    out = np.empty_like(y)
    for i in range(n):
        lo, hi = max(0, i - h), min(n, i + h + 1)
        tw = t[lo:hi] - t[lo:hi].mean()
        yw = y[lo:hi] - y[lo:hi].mean(axis=0)
        out[i] = np.tensordot(tw, yw, axes=(0, 0)) / np.dot(tw, tw)
    return out
