"""Small validators shared by the modules that take user input."""

from __future__ import annotations

import numpy as np

from .errors import ParameterError


def positive(name: str, value, unit: str = "") -> float:
    """Return ``value`` as a float, or raise ParameterError if it is not finite and > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x) or x <= 0.0:
        u = f" {unit}" if unit else ""
        raise ParameterError(f"{name} must be finite and positive, got {value!r}{u}")
    return x


def finite(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, or raise ParameterError if any entry is NaN or infinite."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numeric, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return arr
