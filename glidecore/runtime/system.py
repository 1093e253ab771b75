"""The glide system: equations of motion, pitch input, outputs, and the rules for stopping (paper section 2).

This module is the one place where the equations of motion live. The
library's integrators (:mod:`glidecore.simulation`, :mod:`glidecore.trajectories`),
the analyses (linearisation, periodic orbits, manifolds, basins) and the FMUs
all call it. It depends on numpy alone, so that an FMU carries a copy of it
and needs neither glidecore nor the data folder at run time.

States and units of :class:`GlideSystem`
----------------------------------------

========  ==================================================  ===============  ==========
state     meaning                                             rescaled         physical
========  ==================================================  ===============  ==========
x         horizontal position (forward positive)              L = c/eps        m
z         height (up positive)                                L                m
vx        horizontal velocity                                 V = sqrt(cg/eps) m/s
vz        vertical velocity (descending glider vz < 0)        V                m/s
========  ==================================================  ===============  ==========

Input: pitch theta (rad, positive nose up). Derived: glide angle
gamma = -atan2(vz, vx) (rad, positive descending), airspeed v, angle of
attack alpha = gamma + theta (rad). Time is rescaled (T = sqrt(c/(g eps)))
or in seconds.

Rescaled (eq 2.5-2.6)::

    vx' = -v (CL vz + CD vx)
    vz' =  v (CL vx - CD vz) - 1

Physical (eq 2.3-2.4), with k = rho S / (2 m) = eps / c::

    vx' = k v^2 (CL sin(gamma) - CD cos(gamma))
    vz' = k v^2 (CL cos(gamma) + CD sin(gamma)) - g

Polar form (eq 2.7-2.8)::

    gamma' = -v CL + cos(gamma) / v
    v'     = -v^2 CD + sin(gamma)

Every function is vectorised: pass arrays of any (broadcastable) shape to
evaluate many states at once. Plain Python floats take a scalar path (the
``math`` module instead of numpy, the same formulas), which is what an
FMU's integrator calls once per stage. A coefficient model is anything with
``alpha_range`` (radians) and ``clcd(alpha, outside=...)`` /
``derivatives(alpha, order, outside=...)`` (see :mod:`glidecore.aero.coefficients`).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError

#: the two unit systems of :class:`GlideSystem`
UNITS = ("rescaled", "physical")
#: largest pitch the model accepts, rad (+-90 deg: beyond it the glider is upside down)
PITCH_LIMIT = np.pi / 2
#: the state names of the 4-state system, in order
STATE_NAMES = ("x", "z", "vx", "vz")


# --- kinematics of the velocity --------------------------------------------------------------------------
def _floats(a, b) -> bool:
    """True when both arguments are plain Python floats: the scalar (math) path."""
    return type(a) is float and type(b) is float


def glide_angle(vx, vz):
    """Glide angle gamma = -atan2(vz, vx) in radians (positive when descending; paper section 2.1).

    Parameters
    ----------
    vx, vz : float or array_like
        Velocity components (rescaled, or m/s: the angle does not depend on the units); z up, so a
        descending glider has vz < 0.

    Returns
    -------
    float or ndarray
        gamma in radians, in (-pi, pi]; a float for two floats.
    """
    if _floats(vx, vz):
        return -math.atan2(vz, vx) + 0.0
    return -np.arctan2(vz, vx) + 0.0  # + 0.0 turns -0.0 into 0.0


def angle_of_attack(vx, vz, pitch):
    """Angle of attack alpha = gamma + theta in radians (pitch in radians), defined with eq 2.2.

    Parameters
    ----------
    vx, vz : float or array_like
        Velocity components (rescaled, or m/s: the angle does not depend on the units); z up, so a
        descending glider has vz < 0.
    pitch : float or array_like
        Pitch angle theta in radians.

    Returns
    -------
    float or ndarray
        alpha in radians.
    """
    return glide_angle(vx, vz) + pitch


def to_polar(vx, vz):
    """(vx, vz) -> (gamma [rad], v): the polar coordinates of eq 2.7-2.8.

    Parameters
    ----------
    vx, vz : float or array_like
        Velocity components (rescaled, or m/s: the angle does not depend on the units); z up, so a
        descending glider has vz < 0.

    Returns
    -------
    gamma : float or ndarray
        Glide angle in radians (:func:`glide_angle`).
    v : float or ndarray
        Speed sqrt(vx^2 + vz^2), in the units of the velocity.
    """
    return glide_angle(vx, vz), np.hypot(vx, vz)


def to_cartesian(gamma, v):
    """(gamma [rad], v) -> (vx, vz) = (v cos gamma, -v sin gamma) (paper section 2.3).

    Parameters
    ----------
    gamma : float or array_like
        Glide angle in radians (positive when descending).
    v : float or array_like
        Speed (rescaled, or m/s).

    Returns
    -------
    vx, vz : float or ndarray
        Velocity components in the units of ``v``.
    """
    return v * np.cos(gamma), -v * np.sin(gamma)


def range_margin(alpha, alpha_range):
    """Distance (rad) of the angle of attack inside the data range: min(alpha - lo, hi - alpha).

    The one rule for the data range: a state is inside when the margin is >= 0. Integrators stop where
    it crosses zero (an event function), the many-trajectory integrator freezes a trajectory when it is
    negative. Infinite limits give an infinite margin.
    """
    lo, hi = alpha_range
    if type(alpha) is float:
        return min(alpha - lo, hi - alpha)
    a = np.asarray(alpha, dtype=float)
    return np.minimum(a - lo, hi - a)


# --- equations of motion ---------------------------------------------------------------------------------
def cartesian_rhs(vx, vz, pitch, coeffs, outside: str = "raise"):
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
        What to do where alpha leaves the valid range (see :mod:`glidecore.aero.coefficients`).

    Returns
    -------
    ax, az : ndarray
        vx' and vz' in rescaled units (g).

    Raises
    ------
    OutOfRangeError
        With ``outside='raise'``, for an angle of attack outside the model's range.
    """
    if _floats(vx, vz):
        v = math.hypot(vx, vz)
    else:
        vx = np.asarray(vx, dtype=float)
        vz = np.asarray(vz, dtype=float)
        v = np.hypot(vx, vz)
    cl, cd = coeffs.clcd(angle_of_attack(vx, vz, pitch), outside=outside)
    return -v * (cl * vz + cd * vx), v * (cl * vx - cd * vz) - 1.0


def physical_rhs(vx, vz, pitch, coeffs, k: float, g: float, outside: str = "raise"):
    """Accelerations (m/s^2) of eq 2.3-2.4 from velocities in m/s; k = rho S / (2 m) = eps / c in 1/m.

    Written with the glide angle's sine and cosine as in the paper, an independent form of eq 2.5-2.6
    that the tests compare with the rescaled one.
    """
    if _floats(vx, vz):
        sin, cos = math.sin, math.cos
    else:
        vx = np.asarray(vx, dtype=float)
        vz = np.asarray(vz, dtype=float)
        sin, cos = np.sin, np.cos
    v2 = vx * vx + vz * vz
    gam = glide_angle(vx, vz)
    cl, cd = coeffs.clcd(gam + pitch, outside=outside)
    return (k * v2 * (cl * sin(gam) - cd * cos(gam)),
            k * v2 * (cl * cos(gam) + cd * sin(gam)) - g)


def polar_rhs(gamma, v, pitch, coeffs, outside: str = "raise"):
    """Rescaled (gamma', v') of eq 2.7-2.8; gamma and pitch in radians, v rescaled.

    Parameters
    ----------
    gamma : array_like
        Glide angle in radians.
    v : array_like
        Rescaled speed.
    pitch : float or array_like
        Pitch angle theta in radians.
    coeffs : CoefficientModel
        CL(alpha), CD(alpha), evaluated at alpha = gamma + pitch.
    outside : str
        What to do where alpha leaves the valid range (see :mod:`glidecore.aero.coefficients`).

    Returns
    -------
    dgamma, dv : ndarray
        gamma' (rad per rescaled time) and v' (rescaled acceleration).

    Raises
    ------
    OutOfRangeError
        With ``outside='raise'``, for an angle of attack outside the model's range.
    """
    gamma = np.asarray(gamma, dtype=float)
    v = np.asarray(v, dtype=float)
    cl, cd = coeffs.clcd(gamma + pitch, outside=outside)
    return -v * cl + np.cos(gamma) / v, -v * v * cd + np.sin(gamma)


def acceleration_magnitude(vx, vz, pitch, coeffs, outside: str = "raise"):
    """|a| = sqrt(vx'^2 + vz'^2) in units of g (rescaled acceleration equals non-dimensional, SI eq 2.3).

    The paper's low-acceleration regions are where it is at most 0.1 (section 3.1).

    Parameters
    ----------
    vx, vz : array_like
        Rescaled velocity components.
    pitch : float or array_like
        Pitch angle theta in radians.
    coeffs : CoefficientModel
        CL(alpha), CD(alpha).
    outside : str
        What to do where alpha leaves the valid range (see :mod:`glidecore.aero.coefficients`).

    Returns
    -------
    ndarray
        The magnitude of the accelerations of eq 2.5-2.6, in g.

    Raises
    ------
    OutOfRangeError
        With ``outside='raise'``, for an angle of attack outside the model's range.
    """
    ax, az = cartesian_rhs(vx, vz, pitch, coeffs, outside)
    return np.hypot(ax, az)


def cartesian_linearization(vx, vz, pitch, coeffs, outside: str = "raise"):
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


def cartesian_jacobian(vx, vz, pitch, coeffs, outside: str = "raise"):
    """Jacobian d(vx', vz') / d(vx, vz) of eq 2.5-2.6, analytic (vectorised); shape (2, 2) + input shape."""
    return cartesian_linearization(vx, vz, pitch, coeffs, outside)[1]


def cartesian_pitch_derivative(vx, vz, pitch, coeffs, outside: str = "raise"):
    """d(vx', vz') / d theta of eq 2.5-2.6 (theta in radians): the input column of the linearisation."""
    return cartesian_linearization(vx, vz, pitch, coeffs, outside)[2]


def _finite_float(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x):
        raise ParameterError(f"{name} must be finite, got {x:g}")
    return x


def check_pitch(pitch, where: str = "pitch") -> float:
    """``pitch`` (rad) as a float, or ParameterError if it is not finite or beyond +-90 deg."""
    p = _finite_float(where, pitch)
    if abs(p) > PITCH_LIMIT:
        raise ParameterError(f"{where} = {np.rad2deg(p):g} deg is beyond +-90 deg: give a pitch angle in "
                             "[-90, 90] deg (radians inside the library)")
    return p


class GlideSystem:
    """The glider of the paper with pitch as input, in rescaled or physical units.

    States (see the module table): ``x``, ``z`` (position; rescaled length or m), ``vx``, ``vz``
    (velocity; rescaled or m/s), in that order. Methods take either all four or just the velocity
    ``(vx, vz)``; a state array's first axis is the state, further axes are many states at once.

    Parameters
    ----------
    coefficients : CoefficientModel
        CL(alpha), CD(alpha) with their valid range (alpha in rad).
    units : {'rescaled', 'physical'}
        Rescaled (eq 2.5-2.6; time in T, lengths in L, velocities in V) or SI (eq 2.3-2.4; s, m, m/s).
    scales : Scales, optional
        Needed for physical units: ``epsilon``, ``chord`` (m) and ``g`` (m/s^2).
    mass : float, optional
        Mass in kg; with it, lift and drag outputs are in newtons (physical units).
    pitch : float or callable
        The pitch input theta (rad): a constant, or a function of time (in the system's units). Change
        it between steps with :meth:`set_pitch`.

    Attributes
    ----------
    alpha_range : (float, float)
        The model's valid angle-of-attack range in radians.
    k, g : float
        rho S / (2 m) = epsilon / c in 1/m and g in m/s^2 (physical units); both 1 in rescaled units.

    Raises
    ------
    ParameterError
        Unknown units, physical units without scales, a mass that is not finite and positive, or a
        constant pitch beyond +-90 deg.

    Notes
    -----
    **Outside the data range** every method and every function of this module follows one default,
    ``outside='raise'`` (that of :mod:`glidecore.aero.coefficients`): an angle of attack beyond the
    data range is an error that names it. An integrator, whose trial stages may step just past an edge
    before its event stops the glide there, asks for ``outside='extend'`` (the continued end pieces)
    explicitly, and so does every integrator of glide (:mod:`glidecore.integrate`); the FMUs ask for
    ``'hold'`` (the coefficients held at the nearest end).

    **Analyses take the system.** Every analysis resolves what it is given (a species id, file,
    :class:`~glidecore.species.Species`, coefficient model or system) into one rescaled system at its
    edge (:func:`glidecore.species.system_of`) and passes that system inside. Results that depend on
    the coefficients alone (the branch's intervals, the critical points, the orbit branches) are kept
    on the system (:meth:`memo`) and computed once, however many analyses ask.
    """

    def __init__(self, coefficients, units: str = "rescaled", scales=None, mass: float | None = None,
                 pitch=0.0):
        if units not in UNITS:
            raise ParameterError(f"units must be one of {UNITS}, got {units!r}")
        if units == "physical" and scales is None:
            raise ParameterError("physical units need scales (epsilon, chord, g) of the glider")
        self.coefficients = coefficients
        self.units = units
        self.scales = scales
        if units == "physical":
            self.k = float(scales.epsilon) / float(scales.chord)  # rho S / (2 m), 1/m
            self.g = float(scales.g)
        else:
            self.k, self.g = 1.0, 1.0
        if mass is not None and not (np.isfinite(mass) and mass > 0):
            raise ParameterError(f"mass must be finite and positive, got {mass!r} kg")
        self.mass = None if mass is None else float(mass)
        self.alpha_range = tuple(float(a) for a in coefficients.alpha_range)
        self._memo = {}
        self.set_pitch(pitch)

    def __repr__(self):
        return f"GlideSystem({getattr(self.coefficients, 'name', '') or 'coefficients'!r}, units={self.units!r})"

    def memo(self, key, make):
        """``make()``, computed once per system and ``key`` and kept: for results that depend on the
        coefficients alone (the branch's intervals, the critical points, the orbit branches). The
        coefficient model is taken as fixed once it is in a system."""
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    # --- the pitch input ---------------------------------------------------------------------------------
    def set_pitch(self, pitch) -> None:
        """Set the pitch input (rad): a constant, or a function of time checked at every call."""
        if callable(pitch):
            self._pitch_fn, self._pitch = pitch, None
        else:
            self._pitch_fn, self._pitch = None, check_pitch(pitch)

    def pitch_at(self, t: float) -> float:
        """The pitch input at time ``t`` (rad)."""
        if self._pitch_fn is None:
            return self._pitch
        return check_pitch(self._pitch_fn(t), f"the pitch function's value at t = {float(t):g}")

    # --- equations of motion -----------------------------------------------------------------------------
    def accelerations(self, vx, vz, pitch, outside: str = "raise"):
        """(vx', vz') in the system's units: eq 2.5-2.6 (rescaled) or eq 2.3-2.4 (m/s^2)."""
        if self.units == "rescaled":
            return cartesian_rhs(vx, vz, pitch, self.coefficients, outside)
        return physical_rhs(vx, vz, pitch, self.coefficients, self.k, self.g, outside)

    def rhs(self, t, state, pitch=None, outside: str = "raise") -> np.ndarray:
        """Time derivative of ``state`` ((x, z, vx, vz) or (vx, vz) along the first axis).

        ``pitch`` (rad) overrides the input for this call. Outside the data range: ``outside`` (the one
        default 'raise'; an integrator passes 'extend' so that its trial stages just past an edge are
        defined, and stops at the edge with :meth:`range_margin`, see :meth:`integrand`).
        """
        y = np.asarray(state, dtype=float)
        th = self.pitch_at(t) if pitch is None else pitch
        if y.shape[0] == 2:
            return np.array(self.accelerations(y[0], y[1], th, outside))
        ax, az = self.accelerations(y[2], y[3], th, outside)
        return np.array([y[2], y[3], ax, az])

    def integrand(self, pitch=None):
        """``rhs`` as an integrator calls it, ``f(t, state)``, with the end pieces continued past the data
        range (``outside='extend'``); the integrator's events stop the glide on the edge."""
        def f(t, state):
            return self.rhs(t, state, pitch, outside="extend")
        return f

    def linearization(self, vx, vz, pitch, outside: str = "raise"):
        """(f, J, f_theta): velocity derivative, its Jacobian d f/d(vx, vz), and d f/d theta (per rad).

        Analytic, from one evaluation of CL, CD and their slopes; shapes (2,), (2, 2), (2,) plus the
        broadcast shape of the inputs. In physical units f, J and f_theta are k times the rescaled
        expressions (eq 2.3-2.4 is eq 2.5-2.6 with k and g).
        """
        f, J, f_th = cartesian_linearization(vx, vz, pitch, self.coefficients, outside)
        if self.units == "rescaled":
            return f, J, f_th
        f = self.k * (f + np.array([0.0, 1.0]).reshape((2,) + (1,) * (f.ndim - 1))) \
            - np.array([0.0, self.g]).reshape((2,) + (1,) * (f.ndim - 1))
        return f, self.k * J, self.k * f_th

    def jacobian(self, t, state, pitch=None, outside: str = "raise") -> np.ndarray:
        """d(state')/d(state): 2x2 for (vx, vz), 4x4 for (x, z, vx, vz)."""
        y = np.asarray(state, dtype=float)
        th = self.pitch_at(t) if pitch is None else pitch
        J2 = self.linearization(y[-2], y[-1], th, outside)[1]
        if y.shape[0] == 2:
            return J2
        J = np.zeros((4, 4) + J2.shape[2:])
        J[0, 2] = J[1, 3] = 1.0
        J[2:, 2:] = J2
        return J

    # --- the rules for stopping --------------------------------------------------------------------------
    def range_margin(self, vx, vz, pitch):
        """min(alpha - alpha_min, alpha_max - alpha) in rad: >= 0 inside the data range (:func:`range_margin`)."""
        return range_margin(angle_of_attack(vx, vz, pitch), self.alpha_range)

    def in_range(self, vx, vz, pitch):
        """True where the angle of attack lies inside the data range of the coefficients."""
        return self.range_margin(vx, vz, pitch) >= 0.0

    @staticmethod
    def ground_margin(state):
        """Height z of a 4-state (the ground is z = 0; a glide launched from a height stops there)."""
        return np.asarray(state, dtype=float)[1]

    # --- outputs -----------------------------------------------------------------------------------------
    def outputs(self, state, pitch, outside: str = "raise") -> dict:
        """Everything derived from a state at pitch ``pitch`` (rad); arrays if ``state`` holds many.

        Keys: ``gamma``, ``alpha`` (rad), ``v`` (speed), ``ax``, ``az`` (accelerations), ``cl``, ``cd``,
        ``lift``, ``drag`` (forces: N in physical units with a mass; otherwise in units of the weight
        m g), ``in_range`` (bool). Outside the data range the coefficients follow ``outside`` (an error
        by default, as :meth:`rhs`; 'extend' or 'hold' to evaluate there); ``in_range`` says so.
        """
        y = np.asarray(state, dtype=float)
        vx, vz = y[-2], y[-1]
        gam = glide_angle(vx, vz)
        alpha = gam + pitch
        cl, cd = self.coefficients.clcd(alpha, outside=outside)
        v = np.hypot(vx, vz)
        ax, az = self.accelerations(vx, vz, pitch, outside)
        q = self.k * v * v  # force per unit mass per unit coefficient (units of g when rescaled)
        if self.units == "physical" and self.mass is not None:
            lift, drag = self.mass * q * cl, self.mass * q * cd
        else:
            lift, drag = q * cl / self.g, q * cd / self.g
        return {"gamma": gam, "alpha": alpha, "v": v, "ax": ax, "az": az, "cl": cl, "cd": cd,
                "lift": lift, "drag": drag, "in_range": range_margin(alpha, self.alpha_range) >= 0.0}
