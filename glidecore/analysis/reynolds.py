"""Equilibria and their stability when the curves depend on the Reynolds number (issue 33, first part).

With CL(alpha, Re), CD(alpha, Re) (:class:`glidecore.aero.reynolds.ReynoldsFamily`) the rescaled equations
(eq 2.7-2.8)

    gamma' = -v CL + cos(gamma) / v,        v' = -v^2 CD + sin(gamma),        alpha = theta + gamma,

gain one parameter: the coefficients are evaluated at Re = Re* v, with Re* = rho c V* / mu the Reynolds
number of the paper's speed scale V* = sqrt(c g / epsilon) (:func:`reynolds_scale`). An equilibrium is
where cot(gamma) = CL/CD and v = (CL^2 + CD^2)^(-1/4) hold together, CL and CD taken at Re* v: for each
angle of attack the speed is a root of that second equation, not a formula.

**Stability (generalised eq 2.10).** The Jacobian of (gamma', v') in (gamma, v) gains the speed partials
through Re (x = ln Re, d x / d v = 1 / v):

    d gamma'/d gamma = -v CL_alpha - sin(gamma) / v
    d gamma'/d v     = -CL - CL_x - cos(gamma) / v^2
    d v'/d gamma     = -v^2 CD_alpha + cos(gamma)
    d v'/d v         = -2 v CD - v CD_x

and the eigenvalues are those of this matrix. With CL_x = CD_x = 0 (curves that do not depend on Re) it is
the paper's Jacobian, whose eigenvalues eq 2.10 gives in closed form. The tests check the eigenvalues
against finite differences of the whole right-hand side and against python-control's linearisation.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import ParameterError
from ..scaling import RHO_AIR

log = logging.getLogger(__name__)

#: dynamic viscosity of air at 20 C, Pa s
MU_AIR = 1.81e-5


def reynolds_scale(chord: float, velocity_scale: float, rho: float = RHO_AIR, mu: float = MU_AIR) -> float:
    """Re* = rho c V* / mu: the chord Reynolds number at the rescaled speed 1 (SI units in)."""
    for name, x in (("chord", chord), ("velocity_scale", velocity_scale), ("rho", rho), ("mu", mu)):
        if not (np.isfinite(x) and x > 0):
            raise ParameterError(f"{name} must be finite and positive, got {x!r}")
    return float(rho * chord * velocity_scale / mu)


def rhs(gamma, v, pitch, family, re_star):
    """(gamma', v') of the Reynolds-dependent glider (rescaled; radians)."""
    cl, cd = family.clcd(np.asarray(gamma) + pitch, re_star * np.asarray(v))
    return -v * cl + np.cos(gamma) / v, -v * v * cd + np.sin(gamma)


def jacobian(gamma, v, pitch, family, re_star) -> np.ndarray:
    """d(gamma', v') / d(gamma, v) with the speed partials through Re (the module docstring's matrix)."""
    cl, cd = family.derivatives(gamma + pitch, re_star * v, 1, 1)
    L, La, Lx = cl[0, 0], cl[1, 0], cl[0, 1]
    D, Da, Dx = cd[0, 0], cd[1, 0], cd[0, 1]
    return np.array([[-v * La - np.sin(gamma) / v, -L - Lx - np.cos(gamma) / v ** 2],
                     [-v * v * Da + np.cos(gamma), -2 * v * D - v * Dx]])


@dataclass(frozen=True)
class ReynoldsEquilibrium:
    """One equilibrium glide of a Reynolds-dependent glider (angles in degrees, speed rescaled).

    ``reynolds`` = Re* v is the Reynolds number it flies at; ``eigenvalues`` are [re, im] pairs in 1/(rescaled
    time).
    """

    pitch_deg: float
    gamma_deg: float
    alpha_deg: float
    v: float
    reynolds: float
    eigenvalues: tuple
    type: str
    residual: float

    def as_dict(self) -> dict:
        return {"pitch_deg": self.pitch_deg, "gamma_deg": self.gamma_deg, "alpha_deg": self.alpha_deg,
                "v": self.v, "reynolds": self.reynolds, "eigenvalues": [list(e) for e in self.eigenvalues],
                "type": self.type, "residual": self.residual}


def _type(ev) -> str:
    re_ = np.real(ev)
    det = np.prod(ev).real
    if det < 0:
        return "saddle"
    if np.all(re_ < 0):
        return "stable node" if np.all(np.imag(ev) == 0) else "stable focus"
    if np.all(re_ > 0):
        return "unstable node" if np.all(np.imag(ev) == 0) else "unstable focus"
    return "degenerate"


def equilibrium_speed(family, alpha: float, re_star: float, n: int = 64) -> list[float]:
    """The speeds v with v = (CL^2 + CD^2)^(-1/4) at (alpha, Re* v), within the family's Reynolds range."""
    lo, hi = family.reynolds[0] / re_star, family.reynolds[-1] / re_star

    def g(v):
        cl, cd = family.clcd(alpha, re_star * v)
        return v - (cl * cl + cd * cd) ** -0.25

    vs = np.geomspace(lo, hi, n)
    cl, cd = family.clcd(np.full(vs.size, float(alpha)), re_star * vs)  # the n bracketing speeds at once
    gs = vs - (cl * cl + cd * cd) ** -0.25
    out = [float(vs[i]) for i in np.flatnonzero(gs == 0)]
    for i in np.flatnonzero(gs[:-1] * gs[1:] < 0):
        out.append(float(brentq(g, vs[i], vs[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps)))
    return sorted(out)


def grid_speeds(family, alphas, re_star: float, n: int = 64):
    """The equilibrium speed at each angle of ``alphas`` (rad) at once: (v, roots).

    ``roots[i]`` counts the sign changes of v - (CL^2 + CD^2)^(-1/4) (CL, CD at Re* v) on ``n`` speeds spaced
    geometrically over the family's Reynolds range; where it is 1, ``v[i]`` is that root by 60 bisections
    (to rounding), elsewhere NaN (no speed in the range, or several: not followed).
    """
    alphas = np.asarray(alphas, float)
    vs = np.geomspace(family.reynolds[0] / re_star, family.reynolds[-1] / re_star, n)
    A, V = np.meshgrid(alphas, vs, indexing="ij")
    cl, cd = family.clcd(A, re_star * V)
    G = V - (cl * cl + cd * cd) ** -0.25
    roots = np.sum(G[:, :-1] * G[:, 1:] < 0, axis=1) + np.sum(G == 0, axis=1)
    out = np.full(alphas.size, np.nan)
    ok = roots == 1
    if np.any(ok):  # bisection of each bracket, all angles at once
        Gk = G[ok]
        j = np.argmax((Gk[:, :-1] * Gk[:, 1:] < 0) | (Gk[:, :-1] == 0), axis=1)
        lo, hi = vs[j], vs[j + 1]
        glo = Gk[np.arange(j.size), j]
        ak = alphas[ok]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            c1, c2 = family.clcd(ak, re_star * mid)
            gm = mid - (c1 * c1 + c2 * c2) ** -0.25
            left = np.sign(gm) == np.sign(glo)
            lo, hi = np.where(left, mid, lo), np.where(left, hi, mid)
            glo = np.where(left, gm, glo)
        out[ok] = 0.5 * (lo + hi)
    return out, roots


#: the speed grids kept per family (Re*, n_grid): the grid does not depend on the pitch
_MAX_GRIDS = 16


def _shared_grid(family, alphas, re_star, n_grid):
    """:func:`grid_speeds` once per (family, Re*, grid) and kept on the family (its members are fixed once it
    is made), so that equilibria at many pitches share it; read-only arrays."""
    grids = family.__dict__.setdefault("_speed_grids", {})
    key = (float(re_star), int(n_grid))
    if key not in grids:
        if len(grids) >= _MAX_GRIDS:
            grids.pop(next(iter(grids)))
        v, roots = grid_speeds(family, alphas, re_star)
        v.flags.writeable = roots.flags.writeable = False
        grids[key] = (v, roots)
    return grids[key]


def reynolds_equilibria(family, pitch: float, re_star: float, n_grid: int = 801) -> list[ReynoldsEquilibrium]:
    """Every equilibrium at pitch ``pitch`` (rad) of the glider with curves ``family`` and Re* ``re_star``.

    Along a grid of angles of attack the equilibrium speed is found (:func:`equilibrium_speed`); at angles
    where it is not unique no equilibrium is computed and a warning names them (a limitation), the pitch of the branch theta(alpha) = alpha - gamma(alpha)
    is bracketed where it crosses ``pitch``, and each crossing is refined by brentq and polished by Newton
    steps on the full right-hand side. Angles whose speed flies outside the family's Reynolds range have no
    equilibrium (no data there).
    """
    if not (np.isfinite(re_star) and re_star > 0):
        raise ParameterError(f"Re* must be finite and positive, got {re_star!r}")
    alphas = np.linspace(family.alpha_min, family.alpha_max, n_grid)

    def speed(a):
        vs = equilibrium_speed(family, a, re_star)
        return vs[0] if len(vs) == 1 else None

    def theta(a):
        v = speed(a)
        if v is None:
            return np.nan
        cl, cd = family.clcd(a, re_star * v)
        return a - np.arctan2(cd, cl) - pitch

    v_grid, roots = _shared_grid(family, alphas, re_star, n_grid)
    if np.any(roots > 1):  # several equilibrium speeds at one angle: not followed (said, not hidden)
        many = np.rad2deg(alphas[roots > 1])
        log.warning("%s: the equilibrium speed is not unique at %d angles of attack between %.4g and %.4g deg; "
                    "equilibria there are not computed (Re* %.4g)", family.name or "Reynolds family",
                    many.size, many.min(), many.max(), re_star)
    h = np.full(alphas.size, np.nan)
    ok = roots == 1
    if np.any(ok):
        ak, v = alphas[ok], v_grid[ok]
        c1, c2 = family.clcd(ak, re_star * v)
        h[ok] = ak - np.arctan2(c2, c1) - pitch
    out = []
    for i in np.flatnonzero(np.isfinite(h[:-1]) & np.isfinite(h[1:]) & (h[:-1] * h[1:] <= 0)):
        if h[i] == 0 and i > 0 and h[i - 1] == 0:
            continue
        a = alphas[i] if h[i] == 0 else brentq(theta, alphas[i], alphas[i + 1], xtol=1e-15,
                                               rtol=4 * np.finfo(float).eps)
        v = speed(a)
        cl, cd = family.clcd(a, re_star * v)
        x = np.array([np.arctan2(cd, cl), v])
        for _ in range(4):  # Newton on the whole right-hand side: residual at rounding
            f = np.array(rhs(x[0], x[1], pitch, family, re_star))
            x = x - np.linalg.solve(jacobian(x[0], x[1], pitch, family, re_star), f)
        f = np.array(rhs(x[0], x[1], pitch, family, re_star))
        ev = np.linalg.eigvals(jacobian(x[0], x[1], pitch, family, re_star))
        ev = ev[np.lexsort((np.imag(ev), -np.real(ev)))]
        out.append(ReynoldsEquilibrium(float(np.rad2deg(pitch)), float(np.rad2deg(x[0])),
                                       float(np.rad2deg(x[0] + pitch)), float(x[1]), float(re_star * x[1]),
                                       tuple((float(e.real), float(e.imag)) for e in ev), _type(ev),
                                       float(np.max(np.abs(f)))))
    return out


def family_of(source, name: str = ""):
    """The :class:`~glidecore.aero.reynolds.ReynoldsFamily` of a family of solver polars (a folder, a list of
    files, a CSV of several Reynolds numbers: :func:`glidecore.io.polars.read_polar_family`), each member
    fitted as a polar species is (smoothing "auto")."""
    from ..aero.fitting import Recipe, build_model
    from ..aero.reynolds import ReynoldsFamily
    from ..io.polars import read_polar_family

    members = read_polar_family(source)
    models = [(m.reynolds, build_model(Recipe("polar", (str(m.path),), smoothing="auto", reynolds=m.reynolds),
                                       None, name=f"{m.airfoil} Re {m.reynolds:g}")) for m in members]
    return ReynoldsFamily(models, name=name or members[0].airfoil)
