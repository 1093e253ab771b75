"""The pitch bifurcation diagram of a Reynolds-number-dependent glider (issue 33): folds and Hopf points.

The branch of equilibria is parametrised by the angle of attack alpha: for each alpha the speed v is the
root of v = (CL^2 + CD^2)^(-1/4) with CL, CD at (alpha, Re* v)
(:func:`~glidecore.analysis.reynolds.equilibrium_speed`), the glide angle follows from cot(gamma) = CL/CD, and the pitch is theta = alpha - gamma.

* A **fold** is where d theta / d alpha = 0 along the branch. With F(gamma, v; theta) the right-hand side
  and J its generalised Jacobian (:func:`~glidecore.analysis.reynolds.jacobian`, the speed partials through
  Re included), the implicit function theorem gives d(gamma, v)/d theta = -J^-1 dF/d theta, so the branch
  turns in theta exactly where det J = 0 (dF/d theta = (-v CL_alpha, -v^2 CD_alpha) != 0). Folds are the roots
  of det J(alpha) bracketed on a grid and refined by brentq.
* A **Hopf point** is where trace J = 0 with det J > 0: a pair of eigenvalues +- i omega, omega = sqrt(det J).

With CL_x = CD_x = 0 (a family of identical members) det J and trace J are the paper's (eq 2.10-2.12), so
the diagram is today's (:func:`glidecore.analysis.bifurcation.critical_points`). Each Hopf point carries its
first Lyapunov coefficient and its type (:mod:`glidecore.analysis.reynolds_hopf`: Kuznetsov's formula on the
whole right-hand side; with identical members it is SI eq 6.39's a).
The branch is the CL > 0 one (as today's). Angles where the equilibrium speed is not unique, or outside the
family's Reynolds range, split it into segments; no fold or Hopf point is claimed across a split.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..errors import GlideError, ParameterError
from .reynolds import _type, equilibrium_speed, grid_speeds, jacobian

log = logging.getLogger(__name__)


def branch_state(family, alpha: float, re_star: float):
    """(gamma, v, pitch) of the equilibrium at angle of attack ``alpha`` (rad), or None if its speed is not
    unique or not in the family's Reynolds range, or CL <= 0 there."""
    vs = equilibrium_speed(family, alpha, re_star)
    if len(vs) != 1:
        return None
    cl, cd = family.clcd(alpha, re_star * vs[0])
    if not cl > 0:  # the branch is the CL > 0 one, as today's (glidecore.analysis.equilibria.branch_intervals)
        return None
    g = float(np.arctan2(cd, cl))
    return g, vs[0], float(alpha - g)


def _trace_det(family, alpha: float, re_star: float):
    s = branch_state(family, alpha, re_star)
    if s is None:
        return np.nan, np.nan
    g, v, th = s
    J = jacobian(g, v, th, family, re_star)
    return float(np.trace(J)), float(np.linalg.det(J))


@dataclass(frozen=True)
class ReynoldsFold:
    """A fold of the branch (angles in degrees, speed rescaled); ``kind`` 'max pitch' or 'min pitch' (or
    'unknown' where the branch is not followed on both sides)."""

    pitch_deg: float
    gamma_deg: float
    alpha_deg: float
    v: float
    reynolds: float
    kind: str

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class ReynoldsHopf:
    """A Hopf point (trace J = 0, det J > 0): angles in degrees, omega = sqrt(det J) in rad/rescaled time.

    ``lyapunov`` is the first Lyapunov coefficient a (:func:`~glidecore.analysis.reynolds_hopf.family_lyapunov`;
    SI eq 6.39's a for identical members), ``criticality`` 'supercritical' (a < 0) or 'subcritical' (a > 0),
    ``d`` = d Re(lambda) / d theta (per rad of pitch) and ``cycle_side`` +1 if the small orbit exists for pitch
    above the Hopf point, -1 below (sign of -d / a; 0 if a or d is 0). None where they could not be computed.
    """

    pitch_deg: float
    gamma_deg: float
    alpha_deg: float
    v: float
    reynolds: float
    omega: float
    trace: float
    lyapunov: float | None = None
    criticality: str | None = None
    d: float | None = None
    cycle_side: int | None = None

    def as_dict(self) -> dict:
        return dict(self.__dict__, period=2 * np.pi / self.omega)


@dataclass
class ReynoldsDiagram:
    """Folds, Hopf points and the sampled branch of a Reynolds family at one Re*.

    ``branch`` holds the samples (alpha_deg, pitch_deg, gamma_deg, v, reynolds, type, segment); ``segment``
    numbers the pieces of the branch between splits (angles whose speed is not unique or not in range).
    """

    re_star: float
    folds: list
    hopf: list
    branch: dict = field(repr=False)
    not_unique_deg: list = field(default_factory=list)

    def as_dict(self, samples: bool = True) -> dict:
        out = {"re_star": self.re_star, "folds": [f.as_dict() for f in self.folds],
               "hopf": [h.as_dict() for h in self.hopf], "not_unique_alpha_deg": self.not_unique_deg}
        if samples:
            b = self.branch
            out["branch"] = [dict(alpha_deg=a, pitch_deg=p, gamma_deg=g, v=v, reynolds=r, type=t, segment=s)
                             for a, p, g, v, r, t, s in zip(b["alpha_deg"], b["pitch_deg"], b["gamma_deg"], b["v"],
                                                            b["reynolds"], b["type"], b["segment"])]
        return out

    def summary(self) -> dict:
        """What the diagram is, qualitatively: the folds and Hopf points and the stability types along it."""
        by_seg = []
        for t, sg in zip(self.branch["type"], self.branch["segment"]):
            if sg >= len(by_seg):
                by_seg.append([])
            if not by_seg[sg] or by_seg[sg][-1] != t:
                by_seg[sg].append(t)
        return {"folds": len(self.folds), "hopf": len(self.hopf), "types_by_segment": by_seg,
                "segments": len(by_seg)}


def _refine(fun, a, f):
    out = []
    for i in np.flatnonzero(np.isfinite(f[:-1]) & np.isfinite(f[1:]) & (np.sign(f[:-1]) * np.sign(f[1:]) < 0)):
        try:
            out.append(brentq(fun, a[i], a[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps))
        except ValueError:  # the speed became not unique inside the bracket: no root claimed there
            continue
    return out


def crossing_speed(family, alpha: float, re_star: float, da: float = 1e-6) -> float:
    """d Re(lambda) / d theta at the branch's angle of attack ``alpha`` (rad), by central differences."""
    vals = []
    for a in (alpha - da, alpha + da):
        s = branch_state(family, a, re_star)
        if s is None:
            raise ParameterError(f"the branch is not followed at alpha {np.rad2deg(a):.6g} deg (speed not unique "
                                 "or out of the family's range): no crossing speed")
        vals.append((float(np.trace(jacobian(*s, family, re_star))), s[2]))
    (t0, th0), (t1, th1) = vals
    return 0.5 * (t1 - t0) / (th1 - th0)


def _hopf_type(family, alpha, gamma, v, pitch, re_star) -> dict:
    """lyapunov, criticality, d and cycle_side of a located Hopf point (all None, with a warning, where the
    finite-difference stencil or the branch around it leaves the family's data)."""
    from .reynolds_hopf import criticality, family_lyapunov

    try:
        a = family_lyapunov(gamma, v, pitch, family, re_star)
        d = crossing_speed(family, alpha, re_star)
    except GlideError as exc:
        log.warning("%s: the first Lyapunov coefficient of the Hopf point at alpha %.4f deg is not computed: %s",
                    family.name or "Reynolds family", np.rad2deg(alpha), exc)
        return {}
    side = int(np.sign(-d / a)) if a != 0 and d != 0 else 0
    return {"lyapunov": float(a), "criticality": criticality(a), "d": float(d), "cycle_side": side}


def reynolds_bifurcation(family, re_star: float, n_grid: int = 801) -> ReynoldsDiagram:
    """The pitch bifurcation diagram of ``family`` at Re* ``re_star`` (the module docstring's method).

    Parameters
    ----------
    family : ReynoldsFamily
    re_star : float
        Re* = rho c V* / mu (:func:`~glidecore.analysis.reynolds.reynolds_scale`).
    n_grid : int
        Bracketing angles over the family's common range of angles of attack.

    Returns
    -------
    ReynoldsDiagram
        Folds (roots of det J) and Hopf points (roots of trace J with det J > 0), each located by brentq to
        ~1e-15 rad in alpha, and the branch samples.
    """
    if not (np.isfinite(re_star) and re_star > 0):
        raise ParameterError(f"Re* must be finite and positive, got {re_star!r}")
    if n_grid < 3:
        raise ParameterError(f"n_grid must be at least 3, got {n_grid}")
    alphas = np.linspace(family.alpha_min, family.alpha_max, n_grid)
    v, roots = grid_speeds(family, alphas, re_star)
    ok = np.isfinite(v)
    if np.any(ok):  # the CL > 0 branch, as today's (glidecore.analysis.equilibria.branch_intervals)
        ok[ok] = family.clcd(alphas[ok], re_star * v[ok])[0] > 0
    tr, det = np.full(alphas.size, np.nan), np.full(alphas.size, np.nan)
    gam, types = np.full(alphas.size, np.nan), [None] * alphas.size
    if np.any(ok):
        a = alphas[ok]
        cl, cd = family.derivatives(a, re_star * v[ok], 1, 1)
        g = np.arctan2(cd[0, 0], cl[0, 0])
        vv = v[ok]
        j11 = -vv * cl[1, 0] - np.sin(g) / vv
        j12 = -cl[0, 0] - cl[0, 1] - np.cos(g) / vv ** 2
        j21 = -vv * vv * cd[1, 0] + np.cos(g)
        j22 = -2 * vv * cd[0, 0] - vv * cd[0, 1]
        tr[ok], det[ok], gam[ok] = j11 + j22, j11 * j22 - j12 * j21, g
        for k, i in enumerate(np.flatnonzero(ok)):
            J = np.array([[j11[k], j12[k]], [j21[k], j22[k]]])
            types[i] = _type(np.linalg.eigvals(J))
    many = alphas[roots > 1]
    if many.size:
        log.warning("%s: the equilibrium speed is not unique at %d angles of attack between %.4g and %.4g deg; "
                    "the branch is not followed there (Re* %.4g)", family.name or "Reynolds family", many.size,
                    np.rad2deg(many.min()), np.rad2deg(many.max()), re_star)
    folds, hopfs = [], []
    for r in _refine(lambda x: _trace_det(family, x, re_star)[1], alphas, det):
        state = branch_state(family, r, re_star)
        if state is None:  # the bracket held an angle whose speed is not unique: no fold claimed
            continue
        g, vr, th = state
        h = 1e-6  # theta(alpha) has a maximum where it stops rising: compare its neighbours
        near = [s[2] for s in (branch_state(family, r - h, re_star), branch_state(family, r + h, re_star)) if s]
        kind = ("max pitch" if all(p < th for p in near) else "min pitch" if all(p > th for p in near)
                else "unknown") if near else "unknown"
        folds.append(ReynoldsFold(float(np.rad2deg(th)), float(np.rad2deg(g)), float(np.rad2deg(r)), float(vr),
                                  float(re_star * vr), kind))
    for r in _refine(lambda x: _trace_det(family, x, re_star)[0], alphas, tr):
        t, d = _trace_det(family, r, re_star)
        if d > 0:  # (NaN, NaN) where the speed is not unique: no Hopf point claimed
            g, vr, th = branch_state(family, r, re_star)
            hopfs.append(ReynoldsHopf(float(np.rad2deg(th)), float(np.rad2deg(g)), float(np.rad2deg(r)), float(vr),
                                      float(re_star * vr), float(np.sqrt(d)), float(t),
                                      **_hopf_type(family, r, g, vr, th, re_star)))
    seg = np.cumsum(np.r_[0, (ok[1:] & ~ok[:-1]).astype(int)]) + (1 if ok[0] else 0) - 1
    keep = np.flatnonzero(ok)
    branch = {"alpha_deg": np.rad2deg(alphas[keep]).tolist(), "gamma_deg": np.rad2deg(gam[keep]).tolist(),
              "pitch_deg": np.rad2deg(alphas[keep] - gam[keep]).tolist(), "v": v[keep].tolist(),
              "reynolds": (re_star * v[keep]).tolist(), "type": [types[i] for i in keep],
              "segment": [int(s) for s in seg[keep]]}
    return ReynoldsDiagram(float(re_star), folds, hopfs, branch,
                           [] if not many.size else [float(np.rad2deg(many.min())), float(np.rad2deg(many.max()))])


def most_equilibria(diagram: ReynoldsDiagram, n_pitch: int = 2001) -> tuple[int, float | None]:
    """(the largest number of equilibria at one pitch on the sampled branch, a pitch in degrees where it is),
    counting the crossings of each segment with a grid of ``n_pitch`` pitches."""
    b = diagram.branch
    if not b["pitch_deg"]:
        return 0, None
    p, seg = np.asarray(b["pitch_deg"]), np.asarray(b["segment"])
    grid = np.linspace(p.min(), p.max(), n_pitch)
    count = np.zeros(grid.size, int)
    for s in np.unique(seg):
        q = p[seg == s]
        if q.size == 1:
            count += np.isclose(grid, q[0], rtol=0, atol=1e-12)
            continue
        lo, hi = np.minimum(q[:-1], q[1:]), np.maximum(q[:-1], q[1:])
        count += np.sum((grid[:, None] >= lo[None]) & (grid[:, None] < hi[None]), axis=1)
    k = int(np.argmax(count))
    return int(count[k]), float(grid[k])


def signature(diagram: ReynoldsDiagram) -> dict:
    """What decides the diagram's qualitative shape: the folds by kind, the Hopf points, the stability types
    along each segment of the branch and the most equilibria at one pitch."""
    s = diagram.summary()
    most, where = most_equilibria(diagram)
    return {"folds": [f.kind for f in diagram.folds], "hopf": len(diagram.hopf),
            "types_by_segment": s["types_by_segment"], "most_equilibria": most, "most_equilibria_pitch_deg": where}


def qualitative_changes(signatures: list[dict]) -> list[dict]:
    """Between consecutive sizes, what changes in their :func:`signature` (an empty list: none)."""
    out = []
    names = {"folds": "folds", "hopf": "Hopf points", "types_by_segment": "stability types along the branch",
             "most_equilibria": "most equilibria at one pitch"}
    for i in range(len(signatures) - 1):
        a, b = signatures[i], signatures[i + 1]
        what = [f"{names[k]}: {_show(a[k])} -> {_show(b[k])}" for k in names if a[k] != b[k]]
        if what:
            out.append({"between": [i, i + 1], "changes": what})
    return out


def _show(x) -> str:
    if isinstance(x, list) and x and isinstance(x[0], list):
        return " | ".join(" > ".join(seg) for seg in x)
    if isinstance(x, list):
        return f"{len(x)} ({', '.join(x)})" if x else "0"
    return str(x)
