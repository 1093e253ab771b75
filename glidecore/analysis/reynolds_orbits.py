"""Periodic orbits of a Reynolds family near a Hopf point: shooting on a Poincare section (issue 33).

At a fixed pitch theta near a Hopf point (:class:`~glidecore.analysis.reynolds_bifurcation.ReynoldsHopf`), the
orbit around the focus (gamma*, v*) is looked for on the section gamma = gamma*, v = v* + s (s > 0), in the
(gamma, v) right-hand side of :func:`glidecore.analysis.reynolds.rhs` (CL, CD at Re = Re* v). Unknowns (s, T);
equations R = Phi_T(x0(s)) - x0(s) = 0, solved by Newton with dR/ds = (M - I) e_v and dR/dT = F(Phi_T(x0)),
M the state-transition matrix from the variational equations M' = J M (J the generalised Jacobian,
:func:`glidecore.analysis.reynolds.jacobian`), integrated by DOP853 at rtol 1e-11.

The start is the Hopf prediction (SI eq 6.42 in the basis P = [[-J12, 0], [J11, omega]] of
:mod:`glidecore.analysis.reynolds_hopf`): radius rho = sqrt(-d / a (theta - theta_H)), so on the section
s0 = omega rho, and period 2 pi / omega. The orbit exists where -d / a (theta - theta_H) > 0 (the Hopf point's
``cycle_side``); elsewhere no small orbit is predicted and none is looked for.

The Floquet multipliers are the eigenvalues of M(T): one is 1 (to the solver's tolerance), the other
exp(integral of trace J along the orbit) (Liouville); the orbit is stable when that one has modulus < 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import GlideError, ParameterError
from ..integrate import TOLERANCES, solve_one
from .reynolds import jacobian, reynolds_equilibria

RTOL, ATOL = TOLERANCES["orbits"]  # as the fixed-curve orbits' (glidecore.analysis.orbits)


@dataclass(frozen=True)
class FamilyOrbit:
    """A periodic orbit of a Reynolds family (angles in rad, rescaled speed and time).

    Attributes
    ----------
    pitch : float
        Pitch theta (rad).
    gamma_e, v_e : float
        The enclosed focus (rad, rescaled).
    s : float
        The orbit's offset above the focus on the section gamma = gamma_e (rescaled speed).
    period : float
        Its period (rescaled time).
    residual : float
        max |Phi_T(x0) - x0| at the converged (s, T).
    multipliers : tuple of complex
        Both Floquet multipliers (eigenvalues of M(T)).
    multiplier : complex
        The nontrivial one (the farther from 1).
    stable : bool
        |multiplier| < 1.
    gamma_range, v_range : (float, float)
        Smallest and largest glide angle (rad) and speed along the orbit.
    """

    pitch: float
    gamma_e: float
    v_e: float
    s: float
    period: float
    residual: float
    multipliers: tuple
    multiplier: complex
    stable: bool
    gamma_range: tuple
    v_range: tuple

    @property
    def x0(self) -> np.ndarray:
        """The orbit's point (gamma, v) on the section."""
        return np.array([self.gamma_e, self.v_e + self.s])

    def as_dict(self) -> dict:
        return {"pitch_deg": float(np.rad2deg(self.pitch)), "period": self.period, "s": self.s,
                "residual": self.residual, "floquet_multiplier": [self.multiplier.real, self.multiplier.imag],
                "stable": self.stable, "gamma_range_deg": [float(np.rad2deg(x)) for x in self.gamma_range],
                "v_range": list(self.v_range)}


def _field(family, re_star, pitch):
    def f(t, y):
        g, v = y[0], y[1]
        cl, cd = family.derivatives(g + pitch, re_star * v, 1, 1)
        L, La, Lx = cl[0, 0], cl[1, 0], cl[0, 1]
        D, Da, Dx = cd[0, 0], cd[1, 0], cd[0, 1]
        sg, cg = np.sin(g), np.cos(g)
        J = np.array([[-v * La - sg / v, -L - Lx - cg / v ** 2], [-v * v * Da + cg, -2 * v * D - v * Dx]])
        M = y[2:6].reshape(2, 2)
        return np.concatenate([[-v * L + cg / v, -v * v * D + sg], (J @ M).ravel()])
    return f


def flow(family, re_star: float, pitch: float, x0, T: float, dense: bool = False):
    """solve_ivp's solution (through :func:`glidecore.integrate.solve_one`) of the state (gamma, v) and its
    state-transition matrix from ``x0`` over [0, T] (DOP853 at the orbits' tolerances, rtol 1e-11, atol 1e-13);
    a ParameterError if it leaves the family's data or fails."""
    y0 = np.concatenate([np.asarray(x0, float), np.eye(2).ravel()])
    try:
        one = solve_one(_field(family, re_star, pitch), (0.0, T), y0, method="DOP853", rtol=RTOL, atol=ATOL,
                        dense_output=dense)
    except ParameterError as exc:  # the integrator failed
        raise ParameterError(f"the orbit's integration failed: {exc}") from None
    except GlideError as exc:  # CL, CD asked outside the family's Reynolds or angle range
        raise ParameterError(f"the trial orbit leaves the family's data: {exc}") from None
    return one.sol


def focus_at(family, re_star: float, pitch: float, hopf):
    """(gamma, v) of the equilibrium at ``pitch`` (rad) nearest in alpha to the Hopf point ``hopf``."""
    eqs = reynolds_equilibria(family, pitch, re_star)
    if not eqs:
        raise ParameterError(f"no equilibrium at pitch {np.rad2deg(pitch):.6g} deg: no orbit around one")
    e = min(eqs, key=lambda e: abs(e.alpha_deg - hopf.alpha_deg))
    return np.deg2rad(e.gamma_deg), e.v


def hopf_guess(hopf, pitch: float) -> tuple[float, float]:
    """(s0, T0): the Hopf prediction on the section (module docstring), for ``pitch`` in rad."""
    if hopf.lyapunov is None or hopf.d is None or hopf.lyapunov == 0:
        raise ParameterError("the Hopf point has no first Lyapunov coefficient: no orbit predicted")
    arg = -hopf.d / hopf.lyapunov * (pitch - np.deg2rad(hopf.pitch_deg))
    if not arg > 0:
        side = "above" if hopf.cycle_side == 1 else "below"
        raise ParameterError(f"pitch {np.rad2deg(pitch):.6g} deg is on the side of the Hopf point at "
                             f"{hopf.pitch_deg:.6g} deg where no small orbit is predicted (it is {side} it)")
    return hopf.omega * float(np.sqrt(arg)), 2 * np.pi / hopf.omega


def family_orbit(family, re_star: float, hopf, pitch: float, tol: float = 1e-10, max_iter: int = 15) -> FamilyOrbit:
    """The periodic orbit of ``family`` at Re* ``re_star`` and pitch ``pitch`` (rad) near the Hopf point
    ``hopf`` (a :class:`~glidecore.analysis.reynolds_bifurcation.ReynoldsHopf` of the same Re*), by Newton
    shooting from the Hopf prediction (module docstring).

    Converged when max |R| < ``tol`` and the last Newton step is below 1e3 ``tol``. A ParameterError when the
    pitch is on the side without a predicted orbit, when Newton falls onto the focus (s -> 0, where dR/dT
    vanishes), leaves the family's data, or does not converge.
    """
    g_e, v_e = focus_at(family, re_star, pitch, hopf)
    s, T = hopf_guess(hopf, pitch)
    lam = np.linalg.eigvals(jacobian(g_e, v_e, pitch, family, re_star))
    if np.max(lam.imag) > 0:  # the focus's own frequency: near a fold omega changes fast with pitch
        T = 2 * np.pi / float(np.max(lam.imag))
    s0 = s
    e_v = np.array([0.0, 1.0])
    f = _field(family, re_star, pitch)
    for _ in range(max_iter):
        x0 = np.array([g_e, v_e + s])
        sol = flow(family, re_star, pitch, x0, T)
        y = sol.y[:, -1]
        R = y[:2] - x0
        M = y[2:6].reshape(2, 2)
        Jn = np.column_stack([(M - np.eye(2)) @ e_v, f(T, y)[:2]])
        try:
            step = np.linalg.solve(Jn, -R)
        except np.linalg.LinAlgError:
            raise ParameterError(f"shooting at pitch {np.rad2deg(pitch):.6g} deg met a singular Jacobian") from None
        if np.max(np.abs(R)) < tol and np.max(np.abs(step)) < 1e3 * tol:
            return _orbit(family, re_star, pitch, g_e, v_e, s, T, float(np.max(np.abs(R))))
        s, T = s + step[0], T + step[1]
        if not s > 1e-6 * s0:
            raise ParameterError(f"shooting at pitch {np.rad2deg(pitch):.6g} deg fell onto the focus (offset {s:.2e} "
                                 f"from a guess of {s0:.2e}): no orbit near the Hopf prediction")
    raise ParameterError(f"shooting did not converge at pitch {np.rad2deg(pitch):.6g} deg "
                         f"(|R| = {np.max(np.abs(R)):.2e})")


def _orbit(family, re_star, pitch, g_e, v_e, s, T, residual, n=400) -> FamilyOrbit:
    sol = flow(family, re_star, pitch, (g_e, v_e + s), T, dense=True)
    yy = sol.sol(np.linspace(0.0, T, n))
    mu = np.linalg.eigvals(sol.y[2:6, -1].reshape(2, 2))
    other = complex(mu[np.argmax(np.abs(mu - 1.0))])
    return FamilyOrbit(float(pitch), float(g_e), float(v_e), float(s), float(T), residual,
                       tuple(complex(z) for z in mu), other, bool(abs(other) < 1.0),
                       (float(yy[0].min()), float(yy[0].max())), (float(yy[1].min()), float(yy[1].max())))
