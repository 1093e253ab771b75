"""Small validators shared by the modules that take user input."""

from __future__ import annotations

import numpy as np

from .errors import ParameterError


def plain(value) -> str:
    """``value`` as a user reads it: numbers as plain numbers (``nan``, ``1e+12``), arrays as lists."""
    if isinstance(value, np.ndarray):
        return repr(value.tolist())
    if isinstance(value, (np.generic, float, int)) and not isinstance(value, bool):
        return f"{float(value):g}" if isinstance(value, (float, np.floating)) else str(value)
    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(plain(v) for v in value) + ")"
    return repr(value)


def positive(name: str, value, unit: str = "") -> float:
    """Return ``value`` as a float, or raise ParameterError if it is not finite and > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {plain(value)}") from None
    if not np.isfinite(x) or x <= 0.0:
        u = f" {unit}" if unit else ""
        raise ParameterError(f"{name} must be finite and positive, got {plain(value)}{u}")
    return x


def finite(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, or raise ParameterError if any entry is NaN or infinite."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numeric, got {plain(value)}") from None
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {plain(value)}")
    return arr
