"""Targets and limits as constraints on the corrected curves (the design problem of :mod:`glidecore.design`).

The design vector is ``x = (c, d, z)``: the B-spline coefficients of the corrections of CL and CD
(:mod:`glidecore.design.curves`) and a few extra scalars ``z`` (angles of attack where the design puts a
fold, the end of a branch segment or a Hopf point; free fold pitches; a margin). Every constraint is a
smooth function of CL, CD and their derivatives at an angle of attack that is either fixed or affine in
``z``; since those are linear in (c, d), the gradients are exact: the derivatives of each function with
respect to CL, CL', ..., CD''' and alpha come from complex steps (machine precision, no step-size
choice), the chain rule does the rest.

* **equilibrium** at (theta, gamma): it sits at alpha = theta + gamma, where CD = tan(gamma) CL: a linear
  equality. Its type is a set of smooth inequalities on tau = CL'/CD + 3 and Delta = (CL/CD)' + (CL/CD)^2 + 1
  (stable: tau, Delta > 0; node: tau^2 - 8 Delta > 0; focus: < 0; saddle: Delta < 0), margins on Re(lambda)
  and the damping ratio tau / sqrt(8 Delta) likewise.
* **bistable** window [p1, p2] (hysteresis): four angles z = (a_lo, f1, f2, a_hi) with theta(f1) = p2 and
  Delta(f1) = 0 (the max-pitch fold ending the lower stable branch), theta(f2) = p1 and Delta(f2) = 0 (the
  min-pitch fold ending the upper one), theta(a_lo) = lower_from, theta(a_hi) = upper_to; on 16 points of
  each segment Delta > 0 and tau > 0 (lower and upper stable branches), Delta < 0 (the saddles between);
  the folds are transversal (Delta' of the right sign).
* **sensitivity** d gamma*/d theta = g'/(1 - g') bounded on the branch segment from (a, gamma) to the
  angle z where theta = b, which is monotone there (Delta > 0).
* **hopf**: none in a pitch window (on a grid of the range: tau keeps its sign at every point whose pitch
  lies in the window with Delta > 0, as a smooth maximum of the three conditions), or one at z with
  tau(z) = 0, Delta(z) > 0, theta(z) in the window and the first Lyapunov coefficient (SI eq 6.39) of the
  requested sign (its gradient by central differences: it needs CL''', CD''').
* **no_saddle** in a pitch window: at every grid angle, Delta > 0 or theta outside the window (a smooth
  maximum).
* **basin**: not a smooth function of the curves; checked on every start's result and in the verification
  (:mod:`glidecore.design.verify`), never optimised.
* **limits**: linear inequalities on a grid (change of CL and CD, absolute or relative; CD >= cd_min;
  CL/CD <= max_ld as CL - max_ld CD <= 0; bounds on slopes and curvatures).

Every row belongs to a *group* (a target's name or ``limit <key>``) and is in the group's natural unit
(degrees of pitch or glide angle, tau and Delta as they are, coefficients, per rad), so that a violation
reads as "how much": the infeasibility report of :mod:`glidecore.design.solve` sums them per group.

Where the pieces live: the numbers (margins, grids) in :mod:`glidecore.design.margins`; the smooth functions
of the curves in :mod:`glidecore.design.rowfuncs`; the :class:`~glidecore.design.problem.Problem` (its design
vector in :mod:`glidecore.design.variables`, its rows in :mod:`glidecore.design.rows`, its objective in
:mod:`glidecore.design.objective`); the grids in :mod:`glidecore.design.grids`; the limits' rows in
:mod:`glidecore.design.limit_rows`. This module turns the targets into rows (:func:`build_problem`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .grids import _fractions, _pairs, _rad, _roots
from .limit_rows import add_limits
from .margins import (ALONE_SKIP_DEG, DEG, DENSE_POINTS, DENSE_STEP_DEG, LIMIT_MARGIN, M_ALONE_DEG,  # noqa: F401
                      M_DDELTA, M_DELTA, M_DISC, M_LYAP, M_REL, M_SENS, M_TAU, M_THETA_DEG, MIN_GAP_DEG, SEARCH_BOX,
                      SEGMENT_POINTS, SMAX_K, WINDOW_STEP_DEG)
from .problem import Problem
# the pieces of the problem, importable from here as before they had modules of their own
from .rowfuncs import FUNCS, ORDER, UNITS, _smax, _smin  # noqa: F401
from .rows import Block, LinearBlock  # noqa: F401
from .variables import Extra  # noqa: F401


# --- building the problem from a design ---------------------------------------------------------------------
def build_problem(spec, base, basis, refine: dict | None = None) -> Problem:
    """The constraints and objective of ``spec`` on ``base`` with the correction ``basis``; ``refine`` adds
    angles to the grids and fractions to the segments (see :attr:`Problem.refine`), without changing the
    design vector (a solution of one problem is a start of the refined one)."""
    from ..analysis.bifurcation import critical_points

    P = Problem(base, basis, spec)
    P.refine = dict(refine or {})
    lo, hi = P.lo, P.hi
    theta_base = lambda a: np.asarray(a) - np.arctan2(base.cd(a), base.cl(a))  # noqa: E731
    try:
        folds = critical_points(base, n_grid=4001, n_branch=50).folds
    except Exception:  # noqa: BLE001  e.g. CL <= 0 everywhere: no base folds to start from
        folds = []
    folds = [f for f in folds if lo < f.alpha < hi]
    for t in spec.targets:
        _ADD[t.kind](P, t, theta_base, folds)
    add_limits(P)
    P.finalize()
    P.set_objective()
    return P


def _type_rows(P: Problem, group, alpha, typ, A=None, ramp=None, what="", seg=None):
    """Rows that make the equilibria at ``alpha`` (fixed, or a0 + A z) of type ``typ``; ``seg`` = (key,
    fractions) names the rows of a branch segment (for the refinement)."""
    alpha = np.atleast_1d(alpha)
    ramp = np.ones(alpha.size) if ramp is None else np.asarray(ramp, float)
    pr = {} if seg is None else {"seg": seg[0], "s": np.asarray(seg[1], float)}
    if typ == "saddle":
        P.add(group, f"saddle{what}: Delta < 0", "ineq", "delta", alpha, -1.0, M_DELTA * ramp, A, params=pr)
        return
    P.add(group, f"stable{what}: Delta > 0", "ineq", "delta", alpha, 1.0, M_DELTA * ramp, A, params=pr)
    P.add(group, f"stable{what}: tau > 0", "ineq", "tau", alpha, 1.0, M_TAU, A, params=pr)
    if typ == "stable node":
        P.add(group, f"node{what}: tau^2 - 8 Delta > 0", "ineq", "disc", alpha, 1.0, M_DISC, A, params=pr)
    elif typ == "stable focus":
        P.add(group, f"focus{what}: tau^2 - 8 Delta < 0", "ineq", "disc", alpha, -1.0, M_DISC, A, params=pr)


def _add_equilibrium(P: Problem, t, theta_base, folds):
    v = t.values
    g = _rad(v["gamma_deg"])
    a = _rad(v["pitch_deg"]) + g
    if not (P.lo + 1e-9 < a < P.hi - 1e-9):
        raise ParameterError(f"target {t.name!r}: its angle of attack {math.degrees(a):g} deg (pitch + glide angle) "
                             f"is outside the design range {math.degrees(P.lo):g} to {math.degrees(P.hi):g} deg")
    Ml, bl = P.curve_rows(a, "cl")
    Md, bd = P.curve_rows(a, "cd")
    # CD - tan(gamma) CL = 0, scaled to degrees of glide angle: d gamma ~ (CD/CL - tan g) cos^2 g
    L0 = max(float(bl[0]), 1e-3)
    s = DEG * math.cos(g) ** 2 / L0
    P.add_linear(t.name, f"glide angle {v['gamma_deg']:g} deg at pitch {v['pitch_deg']:g} deg (CD = tan(gamma) CL)",
                 "eq", s * (Md - math.tan(g) * Ml), s * (bd - math.tan(g) * bl), "deg", [a])
    P.key_alphas.append(a)
    _type_rows(P, t.name, a, v["type"])
    if v.get("max_real") is not None:
        func = {"stable node": "re_node", "stable focus": "re_focus"}.get(v["type"])
        if func is None:  # 'stable': whichever it is, both real parts bounded (the node's slow one is the larger)
            func = "re_node"
        P.add(t.name, f"Re(lambda) <= {v['max_real']:g}", "ineq", func, a, -1.0,
              -v["max_real"] + M_REL * abs(v["max_real"]))
    if v.get("alone"):
        gi, gj = _pairs(P)
        keep = (np.abs(gi - a) > _rad(ALONE_SKIP_DEG)) & (np.abs(gj - a) > _rad(ALONE_SKIP_DEG))
        p = v["pitch_deg"]
        P.add(t.name, f"the only stable glide at pitch {p:g} deg (elsewhere unstable, or pitch away from it)", "ineq",
              "pair_alone", gi[keep], 1.0, 0.0, alpha2=gj[keep],
              params={"lo": p, "hi": p, "dscale": P.delta_scale, "tscale": P.tau_scale})
    if v.get("damping") is not None:
        d0, d1 = v["damping"]
        m = M_REL * (d1 - d0)
        P.add(t.name, f"damping ratio >= {d0:g}", "ineq", "damping", a, 1.0, d0 + m)
        P.add(t.name, f"damping ratio <= {d1:g}", "ineq", "damping", a, -1.0, -d1 + m)
    if P.spec.objective["kind"] == "margin" and v["type"] != "saddle":
        k = _margin_extra(P)
        func = "re_focus" if v["type"] == "stable focus" else "re_node"
        # -Re(lambda) - m >= 0 with m the extra that the objective maximises
        P.add(t.name, "stability margin -Re(lambda) >= m (m maximised)", "ineq", func, a, -1.0, 0.0,
              Z=P.at(k, weight=-1.0))


def _margin_extra(P: Problem) -> int:
    for i, e in enumerate(P.extras):
        if e.name == "margin":
            return i
    k = P.extra("margin", 0.0, 100.0, 0.0, "1/time")
    P.objective_linear[k] = -1.0
    return k


def _segment(P, za, zb, s):
    """A matrix (len(s), n_extras): alpha_s = (1 - s) z_a + s z_b."""
    A = np.zeros((len(s), len(P.extras)))
    A[:, za] = 1.0 - np.asarray(s)
    A[:, zb] += np.asarray(s)
    return A


def _add_bistable(P: Problem, t, theta_base, folds):
    v = t.values
    p1, p2 = v["pitch_deg"]
    lf, ut = v["lower_from_deg"], v["upper_to_deg"]
    lo, hi = P.lo, P.hi
    gap = _rad(MIN_GAP_DEG)
    # first guesses from the base: a max-pitch fold followed by a min-pitch fold, nearest the wanted pitches
    maxf = [f for f in folds if f.kind == "max pitch"]
    minf = [f for f in folds if f.kind == "min pitch"]
    pairs = [(a, b) for a in maxf for b in minf if a.alpha < b.alpha]
    if pairs:
        a, b = min(pairs, key=lambda ab: abs(math.degrees(ab[0].pitch) - p2) + abs(math.degrees(ab[1].pitch) - p1))
        f1, f2 = a.alpha, b.alpha
    else:
        # no fold pair in the base: put the pair where the base's branch passes the window's high pitch (the
        # lower branch then ends there), room left above for the upper branch; else mid-range
        room = _rad(8.0)
        r = [x for x in _roots(theta_base, lo + _rad(2.0), hi - room, _rad(p2))]
        if r:
            f1 = r[0]
            f2 = f1 + _rad(3.0)
        else:
            mid = lo + 0.4 * (hi - lo)
            f1, f2 = mid, mid + _rad(5.0)
    r_lo = [r for r in _roots(theta_base, lo, f1, _rad(lf)) if r < f1 - gap]
    a_lo = max(r_lo) if r_lo else max(lo + gap, f1 - _rad(6.0))
    r_hi = [r for r in _roots(theta_base, f2, hi, _rad(ut)) if r > f2 + gap]
    a_hi = min(r_hi) if r_hi else min(hi - gap, f2 + _rad(6.0))
    ia = P.extra(f"{t.name}: alpha at pitch {lf:g} deg (lower branch)", lo, hi, a_lo)
    i1 = P.extra(f"{t.name}: alpha of the max-pitch fold", lo, hi, f1)
    i2 = P.extra(f"{t.name}: alpha of the min-pitch fold", lo, hi, f2)
    ib = P.extra(f"{t.name}: alpha at pitch {ut:g} deg (upper branch)", lo, hi, a_hi)
    actuation = P.spec.objective["kind"] == "actuation" and P.spec.objective.get("target") == t.name
    fold_hi = fold_lo = None
    if actuation:  # the fold pitches are free: p1 <= p_lo, p_hi <= p2, p_hi - p_lo >= min width; the width minimised
        jl = P.extra(f"{t.name}: pitch of the min-pitch fold", p1, p2, p1, "deg")
        jh = P.extra(f"{t.name}: pitch of the max-pitch fold", p1, p2, p2, "deg")
        P.objective_linear[jh] = 1.0
        P.objective_linear[jl] = -1.0
        fold_hi, fold_lo = P.at(jh, weight=-1.0), P.at(jl, weight=-1.0)
        wmin = P.spec.objective["min_width_deg"]
        M = np.zeros((1, P.size))
        M[0, 2 * P.n + jh] = 1.0
        M[0, 2 * P.n + jl] = -1.0
        P.add_linear(t.name, f"window at least {wmin:g} deg wide", "ineq", M, np.array([-wmin]), "deg")
    hi_what = "the max-pitch fold (free pitch)" if actuation else f"fold at pitch {p2:g} deg"
    lo_what = "the min-pitch fold (free pitch)" if actuation else f"fold at pitch {p1:g} deg"
    P.add(t.name, f"lower branch at pitch {lf:g} deg", "eq", "theta_deg", [0.0], 1.0, lf, P.at(ia))
    P.add(t.name, f"{hi_what}: its pitch", "eq", "theta_deg", [0.0], 1.0, 0.0 if actuation else p2, P.at(i1),
          Z=fold_hi)
    P.add(t.name, f"{lo_what}: its pitch", "eq", "theta_deg", [0.0], 1.0, 0.0 if actuation else p1, P.at(i2),
          Z=fold_lo)
    P.add(t.name, f"upper branch at pitch {ut:g} deg", "eq", "theta_deg", [0.0], 1.0, ut, P.at(ib))
    P.add(t.name, f"{hi_what}: Delta = 0", "eq", "delta", [0.0], 1.0, 0.0, P.at(i1))
    P.add(t.name, f"{lo_what}: Delta = 0", "eq", "delta", [0.0], 1.0, 0.0, P.at(i2))
    P.add(t.name, f"{hi_what} ends the lower branch (Delta' < 0)", "ineq", "ddelta", [0.0], -1.0, M_DDELTA, P.at(i1))
    P.add(t.name, f"{lo_what} ends the upper branch (Delta' > 0)", "ineq", "ddelta", [0.0], 1.0, M_DDELTA, P.at(i2))
    # the order of the four angles: a_lo < f1 < f2 < a_hi, at least MIN_GAP_DEG apart (deg)
    M = np.zeros((3, P.size))
    for r, (i, j) in enumerate(((ia, i1), (i1, i2), (i2, ib))):
        M[r, 2 * P.n + j] += DEG
        M[r, 2 * P.n + i] -= DEG
    P.add_linear(t.name, "order of the branch's angles (lower branch, folds, upper branch)", "ineq", M,
                 np.full(3, -MIN_GAP_DEG), "deg")
    s_open = _fractions(P, f"{t.name}:lower")[:-1]
    _type_rows(P, t.name, np.zeros(s_open.size), "stable", _segment(P, ia, i1, s_open), ramp=1.0 - s_open,
               what=" (lower branch)", seg=(f"{t.name}:lower", s_open))
    inner = _fractions(P, f"{t.name}:mid")[1:-1]
    P.add(t.name, "saddles between the folds: Delta < 0", "ineq", "delta", np.zeros(inner.size), -1.0,
          M_DELTA * 4 * inner * (1 - inner), _segment(P, i1, i2, inner), params={"seg": f"{t.name}:mid", "s": inner})
    s_up = _fractions(P, f"{t.name}:upper")[1:]
    _type_rows(P, t.name, np.zeros(s_up.size), "stable", _segment(P, i2, ib, s_up), ramp=s_up,
               what=" (upper branch)", seg=(f"{t.name}:upper", s_up))
    P.bistable[t.name] = (ia, i1, i2, ib)


def _add_sensitivity(P: Problem, t, theta_base, folds):
    v = t.values
    a, b = v["pitch_deg"]
    g = _rad(v["gamma_deg"])
    a0 = _rad(a) + g
    if not (P.lo < a0 < P.hi):
        raise ParameterError(f"target {t.name!r}: its angle of attack {math.degrees(a0):g} deg is outside the design "
                             "range")
    Ml, bl = P.curve_rows(a0, "cl")
    Md, bd = P.curve_rows(a0, "cd")
    L0 = max(float(bl[0]), 1e-3)
    s = DEG * math.cos(g) ** 2 / L0
    P.add_linear(t.name, f"the branch passes through glide angle {v['gamma_deg']:g} deg at pitch {a:g} deg", "eq",
                 s * (Md - math.tan(g) * Ml), s * (bd - math.tan(g) * bl), "deg", [a0])
    P.key_alphas.append(a0)
    roots = [r for r in _roots(theta_base, a0, P.hi, _rad(b)) if r > a0 + _rad(MIN_GAP_DEG)]
    guess = min(roots) if roots else min(P.hi - 1e-3, a0 + _rad(b - a) + _rad(1.0))
    ie = P.extra(f"{t.name}: alpha at pitch {b:g} deg", a0 + _rad(0.2), P.hi, guess)
    ne = len(P.extras)
    A = np.zeros((1, ne))
    A[0, ie] = 1.0
    P.add(t.name, f"the branch reaches pitch {b:g} deg", "eq", "theta_deg", [0.0], 1.0, b, A)
    sp = _fractions(P, f"{t.name}:branch")
    A = np.zeros((sp.size, ne))
    A[:, ie] = sp
    a_s = a0 * (1 - sp)
    pr = {"seg": f"{t.name}:branch", "s": sp}
    P.add(t.name, "the branch is monotone (Delta > 0)", "ineq", "delta", a_s, 1.0, M_DELTA, A, params=pr)
    m = M_SENS * max(1.0, abs(v.get("max", 0.0)), abs(v.get("min", 0.0)))
    if "max" in v:
        P.add(t.name, f"d gamma*/d theta <= {v['max']:g}", "ineq", "sens", a_s, -1.0, -v["max"] + m, A, params=pr)
    if "min" in v:
        P.add(t.name, f"d gamma*/d theta >= {v['min']:g}", "ineq", "sens", a_s, 1.0, v["min"] + m, A, params=pr)


def _add_no_saddle(P: Problem, t, theta_base, folds):
    a, b = t.values["pitch_deg"]
    gi, gj = _pairs(P)
    P.add(t.name, f"no saddle at pitch {a:g} to {b:g} deg (Delta > 0, or the pitches outside)", "ineq",
          "pair_no_saddle", gi, 1.0, 0.0, alpha2=gj, params={"lo": a, "hi": b, "dscale": P.delta_scale})


def _add_hopf(P: Problem, t, theta_base, folds):
    a, b = t.values["pitch_deg"]
    if t.values["count"] == 0:
        gi, gj = _pairs(P)
        tau0 = P.base.cl(gi, 1) / P.base.cd(gi) + 3.0
        sign = np.where(tau0 >= 0, 1.0, -1.0)
        P.add(t.name, f"no Hopf point at pitch {a:g} to {b:g} deg (tau keeps its sign)", "ineq", "pair_no_hopf", gi,
              1.0, 0.0, alpha2=gj,
              params={"lo": a, "hi": b, "sign": sign, "tscale": P.tau_scale, "dscale": P.delta_scale})
        return
    from ..analysis.bifurcation import critical_points

    guess = None
    try:
        hs = [h for h in critical_points(P.base, n_grid=4001, n_branch=50).hopf if a - 1 <= math.degrees(h.pitch) <= b + 1]
        guess = hs[0].alpha if hs else None
    except Exception:  # noqa: BLE001
        guess = None
    if guess is None:
        r = _roots(theta_base, P.lo, P.hi, _rad(0.5 * (a + b)))
        guess = r[0] if r else 0.5 * (P.lo + P.hi)
    ih = P.extra(f"{t.name}: alpha of the Hopf point", P.lo, P.hi, guess)
    A = np.zeros((1, len(P.extras)))
    A[0, ih] = 1.0
    P.add(t.name, "Hopf point: tau = 0", "eq", "tau", [0.0], 1.0, 0.0, A)
    P.add(t.name, "Hopf point: Delta > 0", "ineq", "delta", [0.0], 1.0, M_DELTA, A)
    # inside the window by a margin, so that the written curves (an interpolant of the design) keep it inside
    m = min(M_THETA_DEG, 0.25 * (b - a))
    P.add(t.name, f"Hopf point at pitch >= {a:g} deg", "ineq", "theta_deg", [0.0], 1.0, a + m, A)
    P.add(t.name, f"Hopf point at pitch <= {b:g} deg", "ineq", "theta_deg", [0.0], -1.0, -b + m, A)
    crit = t.values["criticality"]
    if crit is not None:
        sgn = 1.0 if crit == "subcritical" else -1.0
        P.add(t.name, f"{crit} (first Lyapunov coefficient {'>' if sgn > 0 else '<'} 0)", "ineq", "lyapunov", [0.0],
              sgn, M_LYAP, A)


def _add_basin(P: Problem, t, theta_base, folds):
    P.verify_only.append(t)


_ADD = {"equilibrium": _add_equilibrium, "bistable": _add_bistable, "sensitivity": _add_sensitivity,
        "hopf": _add_hopf, "no_saddle": _add_no_saddle, "basin": _add_basin}


