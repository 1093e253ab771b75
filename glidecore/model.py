"""The rescaled equations of motion (paper section 2.3).

State, all rescaled and dimensionless (see :mod:`glidecore.scaling`):

========  ===================================================  ==========
name      meaning                                              unit
========  ===================================================  ==========
vx        horizontal velocity (forward positive)               rescaled
vz        vertical velocity (z up, descending glider vz < 0)   rescaled
v         airspeed sqrt(vx^2 + vz^2)                           rescaled
gamma     glide angle -atan2(vz, vx), positive descending      rad
theta     pitch angle (input), positive nose up                rad
alpha     angle of attack gamma + theta                        rad
========  ===================================================  ==========

Cartesian form (eq 2.5-2.6)::

    vx' = -v (CL vz + CD vx)
    vz' =  v (CL vx - CD vz) - 1

Polar form (eq 2.7-2.8)::

    gamma' = -v CL + cos(gamma) / v
    v'     = -v^2 CD + sin(gamma)

Every function is vectorised: pass arrays of any (broadcastable) shape to
evaluate many states at once.
"""

from __future__ import annotations

import numpy as np

from .coefficients import CoefficientModel


def glide_angle(vx, vz):
    """Glide angle gamma = -atan2(vz, vx) in radians (positive when descending)."""
    return -np.arctan2(vz, vx) + 0.0  # + 0.0 turns -0.0 into 0.0


def angle_of_attack(vx, vz, pitch):
    """Angle of attack alpha = gamma + theta in radians (pitch in radians)."""
    return glide_angle(vx, vz) + pitch


def cartesian_rhs(vx, vz, pitch, coeffs: CoefficientModel, outside: str = "raise"):
    """Rescaled accelerations (vx', vz') of eq 2.5-2.6.

    Parameters
    ----------
    vx, vz : array_like
        Rescaled velocity components.
    pitch : float or array_like
        Pitch angle theta in radians.
    coeffs : CoefficientModel
        CL(alpha), CD(alpha).
    outside : str
        What to do where alpha leaves the valid range (see
        :mod:`glidecore.coefficients`).

    Returns
    -------
    ax, az : ndarray
        vx' and vz' in rescaled units (g).
    """
    vx = np.asarray(vx, dtype=float)
    vz = np.asarray(vz, dtype=float)
    v = np.hypot(vx, vz)
    cl, cd = coeffs.clcd(angle_of_attack(vx, vz, pitch), outside=outside)
    return -v * (cl * vz + cd * vx), v * (cl * vx - cd * vz) - 1.0


def polar_rhs(gamma, v, pitch, coeffs: CoefficientModel, outside: str = "raise"):
    """Rescaled (gamma', v') of eq 2.7-2.8; gamma and pitch in radians, v rescaled."""
    gamma = np.asarray(gamma, dtype=float)
    v = np.asarray(v, dtype=float)
    cl, cd = coeffs.clcd(gamma + pitch, outside=outside)
    return -v * cl + np.cos(gamma) / v, -v * v * cd + np.sin(gamma)


def acceleration_magnitude(vx, vz, pitch, coeffs: CoefficientModel, outside: str = "raise"):
    """|a| = sqrt(vx'^2 + vz'^2) in units of g (rescaled acceleration equals non-dimensional)."""
    ax, az = cartesian_rhs(vx, vz, pitch, coeffs, outside)
    return np.hypot(ax, az)


def to_polar(vx, vz):
    """(vx, vz) -> (gamma [rad], v)."""
    return glide_angle(vx, vz), np.hypot(vx, vz)


def to_cartesian(gamma, v):
    """(gamma [rad], v) -> (vx, vz) = (v cos gamma, -v sin gamma)."""
    return v * np.cos(gamma), -v * np.sin(gamma)


def cartesian_linearization(vx, vz, pitch, coeffs: CoefficientModel, outside: str = "raise"):
    """Right-hand side (eq 2.5-2.6), its Jacobian d(vx', vz')/d(vx, vz) and d(vx', vz')/d theta at once.

    One evaluation of CL, CD and their first derivatives serves all three (theta in radians; uses
    d alpha / d vx = vz / v^2 and d alpha / d vz = -vx / v^2).

    Returns
    -------
    f : ndarray, shape (2,) + broadcast shape
    J : ndarray, shape (2, 2) + broadcast shape
    f_theta : ndarray, shape (2,) + broadcast shape
    """
    vx = np.asarray(vx, dtype=float)
    vz = np.asarray(vz, dtype=float)
    v = np.hypot(vx, vz)
    cl, cd = coeffs.derivatives(angle_of_attack(vx, vz, pitch), order=1, outside=outside)
    L, D, Lp, Dp = cl[0], cd[0], cl[1], cd[1]
    p, q = L * vz + D * vx, L * vx - D * vz
    pp, qq = Lp * vz + Dp * vx, Lp * vx - Dp * vz  # d p / d alpha, d q / d alpha
    f = np.array([-v * p, v * q - 1.0])
    J = np.array([[-(vx / v) * p - pp * vz / v - v * D, -(vz / v) * p + pp * vx / v - v * L],
                  [(vx / v) * q + qq * vz / v + v * L, (vz / v) * q - qq * vx / v - v * D]])
    return f, J, np.array([-v * pp, v * qq])


def cartesian_jacobian(vx, vz, pitch, coeffs: CoefficientModel, outside: str = "raise"):
    """Jacobian d(vx', vz') / d(vx, vz) of eq 2.5-2.6, analytic (vectorised).

    Returns
    -------
    ndarray, shape (2, 2) + broadcast shape of the inputs
    """
    return cartesian_linearization(vx, vz, pitch, coeffs, outside)[1]


def cartesian_pitch_derivative(vx, vz, pitch, coeffs: CoefficientModel, outside: str = "raise"):
    """d(vx', vz') / d theta of eq 2.5-2.6 (theta in radians): the input column of the linearisation."""
    return cartesian_linearization(vx, vz, pitch, coeffs, outside)[2]
