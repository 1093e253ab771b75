"""Periodic orbits born at Hopf points: shooting with Newton, continued along the branch.

An orbit around the focus with angle of attack alpha_e (the continuation
parameter; pitch theta(alpha_e) = alpha_e - gamma*(alpha_e) is monotonic
between Hopf points) is found on the section gamma = gamma*, v = v* + s
(s > 0). Unknowns (s, T); equations Phi_T(x0(s)) - x0(s) = 0, with the
state-transition matrix M from the variational equations (analytic Jacobian
:func:`glidecore.model.cartesian_jacobian`) and DOP853 at rtol 1e-11. The
branch is followed by pseudo-arclength continuation in (s, T, alpha_e),
so folds of the orbit branch are passed, until the amplitude returns to zero
(another Hopf point), the orbit leaves the data range, or the period grows
past ``t_max`` (approach to a homoclinic loop).

Floquet multipliers are the eigenvalues of M; one is 1 (up to the solver
tolerance), the other exp(int trace J dt); the orbit is stable when the other
has modulus < 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .coefficients import CoefficientModel
from .equilibria import equilibrium_state
from .errors import ParameterError
from .hopf import HopfPoint
from .model import angle_of_attack, cartesian_jacobian, cartesian_rhs, glide_angle

RTOL = 1e-11
ATOL = 1e-13


def _flow(coeffs, pitch, x0, T, stm=True, dense=False):
    def rhs(t, y):
        ax, az = cartesian_rhs(y[0], y[1], pitch, coeffs, outside="extend")
        if not stm:
            return [ax, az]
        J = cartesian_jacobian(y[0], y[1], pitch, coeffs, outside="extend")
        Phi = y[2:].reshape(2, 2)
        return np.concatenate([[ax, az], (J @ Phi).ravel()])

    y0 = np.concatenate([x0, np.eye(2).ravel()]) if stm else np.asarray(x0, float)
    return solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=RTOL, atol=ATOL, dense_output=dense)


def _section(coeffs, alpha_e):
    g, th, v, vx, vz = (float(x) for x in equilibrium_state(coeffs, alpha_e))
    u = np.array([np.cos(g), -np.sin(g)])  # unit vector from the origin through the equilibrium
    return th, v, u


def _residual(coeffs, s, T, alpha_e, with_jac=True):
    th, v, u = _section(coeffs, alpha_e)
    x0 = (v + s) * u
    sol = _flow(coeffs, th, x0, T, stm=with_jac)
    y = sol.y[:, -1]
    R = y[:2] - x0
    if not with_jac:
        return R, None, y
    M = y[2:].reshape(2, 2)
    f = np.array(cartesian_rhs(y[0], y[1], th, coeffs, outside="extend"), float)
    return R, np.column_stack([(M - np.eye(2)) @ u, f]), M


@dataclass
class PeriodicOrbit:
    """One periodic orbit (angles in rad, rescaled time).

    Attributes: pitch, alpha_e (angle of attack of the enclosed focus), s (offset from the focus on the
    section), period, gamma_min, gamma_max, alpha_min, alpha_max (along the orbit), multipliers (Floquet),
    stable, x0 (the orbit's point on the section, (vx, vz) rescaled).
    """

    pitch: float
    alpha_e: float
    s: float
    period: float
    gamma_min: float
    gamma_max: float
    alpha_min: float
    alpha_max: float
    multipliers: np.ndarray
    stable: bool
    x0: np.ndarray

    def as_dict(self) -> dict:
        return {"pitch_deg": float(np.rad2deg(self.pitch)), "period": self.period,
                "gamma_min_deg": float(np.rad2deg(self.gamma_min)),
                "gamma_max_deg": float(np.rad2deg(self.gamma_max)),
                "floquet_multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers],
                "stable": bool(self.stable)}


def _orbit(coeffs, s, T, alpha_e, n=400) -> PeriodicOrbit:
    th, v, u = _section(coeffs, alpha_e)
    sol = _flow(coeffs, th, (v + s) * u, T, stm=True, dense=True)
    tt = np.linspace(0, T, n)
    y = sol.sol(tt)
    g = glide_angle(y[0], y[1])
    a = angle_of_attack(y[0], y[1], th)
    M = sol.y[2:, -1].reshape(2, 2)
    mu = np.linalg.eigvals(M)
    other = mu[np.argmax(np.abs(mu - 1.0))]
    return PeriodicOrbit(float(th), float(alpha_e), float(s), float(T), float(g.min()), float(g.max()),
                         float(a.min()), float(a.max()), mu, bool(abs(other) < 1.0), (v + s) * u)


def shoot(coeffs: CoefficientModel, alpha_e: float, s0: float, T0: float, tol: float = 1e-10,
          max_iter: int = 12) -> PeriodicOrbit:
    """Newton shooting for the orbit around the focus at ``alpha_e`` from a guess (s0, T0)."""
    s, T = float(s0), float(T0)
    for _ in range(max_iter):
        R, J, _ = _residual(coeffs, s, T, alpha_e)
        step = np.linalg.solve(J, -R)
        s, T = s + step[0], T + step[1]
        if np.max(np.abs(R)) < tol and np.max(np.abs(step)) < 1e3 * tol:
            return _orbit(coeffs, s, T, alpha_e)
    raise ParameterError(f"shooting did not converge at alpha_e = {np.rad2deg(alpha_e):.4f} deg (|R| = {np.max(np.abs(R)):.2e})")


@dataclass
class OrbitBranch:
    """Periodic orbits continued from one Hopf point, in continuation order, and why it ended."""

    hopf: HopfPoint
    orbits: list[PeriodicOrbit] = field(default_factory=list)
    end: str = ""

    def as_dict(self) -> dict:
        return {"hopf_pitch_deg": float(np.rad2deg(self.hopf.pitch)), "end": self.end,
                "samples": [o.as_dict() for o in self.orbits]}


def continue_orbits(coeffs: CoefficientModel, hopf: HopfPoint, ds: float = 0.01, max_steps: int = 400,
                    t_max: float = 200.0, start_amplitude: float = np.deg2rad(0.2),
                    extrapolate: bool = False) -> OrbitBranch:
    """Continue the periodic orbits from a Hopf point by pseudo-arclength in (s, T, alpha_e).

    Parameters
    ----------
    coeffs : CoefficientModel
    hopf : HopfPoint
        Where the branch starts (:func:`glidecore.hopf.hopf_point`).
    ds : float
        Base arclength step in the weighted (s, T, alpha_e) norm; steps adapt between ds/64 and 2 ds.
    max_steps : int
        Hard limit on continuation steps (each is a few shooting integrations).
    t_max : float
        Stop when the period (rescaled time) exceeds this (approach to a homoclinic loop).
    start_amplitude : float
        Predicted glide-angle amplitude (rad, eq 6.43) of the first orbit shot.
    extrapolate : bool
        Keep following orbits that reach angles of attack outside the data range
        (the spline's end pieces are continued). Off by default; such orbits are
        flagged by ``end`` and are not backed by data.

    The first orbit is shot from the Hopf prediction (period 2 pi/omega, radius
    of eq 6.42) on the side where the cycle exists. The branch ends when the
    amplitude falls back below that of the first orbit (another Hopf point),
    when an orbit leaves the data range, when the period exceeds ``t_max``, or
    when Newton fails at the smallest step.
    """
    out = OrbitBranch(hopf)
    # which way in alpha is "towards the cycle side" in pitch: d theta / d alpha at the Hopf point
    h = 1e-7
    dth = (equilibrium_state(coeffs, hopf.alpha + h)[1] - equilibrium_state(coeffs, hopf.alpha - h)[1]) / (2 * h)
    sgn = np.sign(dth) * hopf.cycle_side
    if sgn == 0:
        out.end = "degenerate Hopf point"
        return out
    lo, hi = coeffs.alpha_range
    # eq 6.43: amplitude 2 CL sqrt(-d/a dtheta)  ->  dtheta for the requested starting amplitude
    dtheta_start = (start_amplitude / (2 * hopf.cl)) ** 2 * abs(hopf.lyapunov / hopf.d)
    start_offset = min(dtheta_start / abs(dth), 0.02)
    a1 = hopf.alpha + sgn * start_offset
    th1 = float(equilibrium_state(coeffs, a1)[1])
    s_guess = hopf.omega * float(np.sqrt(abs(-hopf.d / hopf.lyapunov * (th1 - hopf.pitch))))
    try:
        o = shoot(coeffs, a1, s_guess, 2 * np.pi / hopf.omega)
    except (ParameterError, np.linalg.LinAlgError):
        out.end = "no orbit found near the Hopf point"
        return out
    out.orbits.append(o)
    X = np.array([o.s, o.period, a1])
    tangent = np.array([s_guess, 0.0, sgn * start_offset])
    tangent /= np.linalg.norm(tangent)
    W = np.array([1.0, 0.05, 1.0])  # weights: period varies on a larger scale than s and alpha
    step = ds
    for _ in range(max_steps):
        Xp = X + step * tangent / W
        if not lo < Xp[2] < hi:
            out.end = "the enclosed equilibrium reached the end of the data range"
            return out
        ok = False
        for _it in range(10):
            s, T, a = Xp
            if not (lo < a < hi) or T <= 0 or T > t_max:
                break
            R, J, _ = _residual(coeffs, s, T, a)
            e = 1e-7
            Rp, _, _ = _residual(coeffs, s, T, a + e, with_jac=False)
            Rm, _, _ = _residual(coeffs, s, T, a - e, with_jac=False)
            Ja = (Rp - Rm) / (2 * e)
            F = np.concatenate([R, [np.dot(W * (Xp - X), tangent) - step]])
            JJ = np.vstack([np.column_stack([J, Ja]), W * tangent])
            try:
                dX = np.linalg.solve(JJ, -F)
            except np.linalg.LinAlgError:
                break
            Xp = Xp + dX
            if np.max(np.abs(R)) < 1e-10 and np.max(np.abs(dX)) < 1e-9:
                ok = True
                break
        if not ok:
            if step > ds / 64:
                step /= 2
                continue
            out.end = "continuation failed to converge"
            return out
        s, T, a = Xp
        if s < 1e-3 * out.orbits[0].s:
            # converged onto the trivial solution (the equilibrium, any T): the step jumped across
            # the end of the branch; retry smaller
            if step > ds / 64:
                step /= 2
                continue
            out.end = "amplitude returned to zero (another Hopf point)"
            return out
        if s < 0.5 * out.orbits[0].s:
            out.end = "amplitude returned to zero (another Hopf point)"
            return out
        o = _orbit(coeffs, s, T, a)
        if not extrapolate and (o.alpha_min < lo or o.alpha_max > hi):
            out.end = "orbit left the data range of the coefficients"
            return out
        new_t = (Xp - X) * W
        tangent = new_t / np.linalg.norm(new_t)
        X = Xp
        out.orbits.append(o)
        if T > t_max:
            out.end = "period exceeded t_max (homoclinic approach)"
            return out
        step = min(step * 1.5, 2 * ds)
    out.end = "step limit reached"
    return out
