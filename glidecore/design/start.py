"""One start of a design problem (:func:`solve_start`), in phases: the inner box (the limits as bounds on the
coefficients, a sufficient condition), least squares of the violations, the *elastic* problem and SLSQP (or
trust-constr) on the whole problem with exact gradients.

A start that ends infeasible runs the elastic problem from where it stopped: every group of rows (a target,
a limit) gets a slack s_g >= 0 (rows |h| <= s_g, g >= -s_g) and the sum of the slacks is minimised. It always
has a feasible point, so it ends at a local minimum of the total violation: the groups with s_g > 0 there
are the targets or limits left unmet there, each by its largest row violation in that row's unit (a local
minimum, no proof); then SLSQP runs on the whole problem from the elastic point.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .problem import Problem
from .results import FEASIBLE, StartResult


class _Cached:
    """Constraint values and Jacobians of a Problem, computed once per point."""

    def __init__(self, P: Problem):
        self.P = P
        self.key = None
        self.val = None
        self.jkey = None
        self.jac = None

    def values(self, x):
        k = x.tobytes()
        if self.key != k:
            ev, _, iv, _ = self.P.constraints(x, jac=False)
            self.key, self.val = k, (ev, iv)
        return self.val

    def jacobians(self, x):
        k = x.tobytes()
        if self.jkey != k:
            ev, eJ, iv, iJ = self.P.constraints(x, jac=True)
            self.jkey, self.jac = k, (eJ, iJ)
            self.key, self.val = k, (ev, iv)
        return self.jac


def violations(P: Problem, x) -> tuple[float, dict]:
    """Largest violation and, per group, (largest violation, what, unit, alpha_deg) at ``x``."""
    ev, _, iv, _ = P.constraints(x, jac=False)
    P.evaluations -= 1
    eq_info, in_info = P.rows_info()
    Mb, bb, gb = P.bound_rows()
    bv = Mb @ x + bb
    b_info = [(g, P.limit_text.get(g, g), "ineq", "CD" if "cd" in g else "CL", None) for g in gb]
    groups: dict = {}
    worst = 0.0
    for vals, info, kind in ((ev, eq_info, "eq"), (iv, in_info, "ineq"), (bv, b_info, "ineq")):
        bad = np.abs(vals) if kind == "eq" else np.maximum(0.0, -vals)
        bad = np.where(np.isfinite(bad), bad, np.inf)
        for b, (g, what, _, unit, al) in zip(bad, info):
            if g not in groups or b > groups[g][0]:
                groups[g] = (float(b), what, unit, None if al is None else float(np.degrees(al)))
            worst = max(worst, float(b))
    return worst, groups


def start_point(P: Problem, index: int, seed: int) -> np.ndarray:
    """The first point of start ``index``: the base and the guesses (0), or a seeded perturbation of them."""
    x = P.guess()
    lo, hi, _ = P.coef_bounds
    if index == 0:
        return x
    rng = np.random.default_rng([int(seed), int(index)])
    n = P.n
    x[:n] = 0.05 * P.cl_scale * rng.standard_normal(n)
    x[n:2 * n] = 0.05 * P.cd_scale * rng.standard_normal(n)
    for i, e in enumerate(P.extras):
        width = math.radians(2.0) if e.unit == "rad" else 0.25 * (e.hi - e.lo) if e.unit == "deg" else 0.0
        x[2 * n + i] = min(max(e.guess + width * rng.standard_normal(), e.lo), e.hi)
    x[:2 * n] = np.clip(x[:2 * n], lo, hi)
    # keep the angles of each bistable target in order
    for idx in P.bistable.values():
        vals = np.sort(x[[2 * n + i for i in idx]])
        for i, v in zip(idx, vals):
            x[2 * n + i] = v
    return x


def _minimize(P: Problem, x0, method: str, maxiter: int, objective=None, extra_constraints=None, bounds=None):
    from scipy.optimize import NonlinearConstraint, minimize

    cache = _Cached(P)
    fun = objective or P.objective
    bounds = bounds if bounds is not None else P.bounds()
    if method == "SLSQP":
        cons = [{"type": "eq", "fun": lambda x: cache.values(x)[0], "jac": lambda x: cache.jacobians(x)[0]},
                {"type": "ineq", "fun": lambda x: cache.values(x)[1], "jac": lambda x: cache.jacobians(x)[1]}]
        if extra_constraints is not None:
            cons = extra_constraints(cache)
        cons = [c for c in cons if np.size(c["fun"](x0)) > 0]
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = minimize(fun, x0, jac=True, method="SLSQP", bounds=bounds, constraints=cons,
                         options={"maxiter": maxiter, "ftol": 1e-9})
        return r
    lb = [b[0] if b[0] is not None else -np.inf for b in bounds]
    ub = [b[1] if b[1] is not None else np.inf for b in bounds]
    from scipy.optimize import Bounds

    cons = []
    ne = cache.values(x0)[0].size
    ni = cache.values(x0)[1].size
    if ne:
        cons.append(NonlinearConstraint(lambda x: cache.values(x)[0], 0.0, 0.0, jac=lambda x: cache.jacobians(x)[0]))
    if ni:
        cons.append(NonlinearConstraint(lambda x: cache.values(x)[1], 0.0, np.inf,
                                        jac=lambda x: cache.jacobians(x)[1]))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return minimize(fun, x0, jac=True, method="trust-constr", bounds=Bounds(lb, ub), constraints=cons,
                        options={"maxiter": maxiter * 5, "gtol": 1e-10, "xtol": 1e-12})


def _elastic(P: Problem, x_end, groups0: dict, maxiter: int):
    """Minimise the sum of per-group slacks from ``x_end``: (x, {group: (violation, what, unit, alpha)})."""
    Mb, bb, gb = P.bound_rows()
    names = list(dict.fromkeys([*P.groups(), *gb]))
    gi = {g: i for i, g in enumerate(names)}
    eq_info, in_info = P.rows_info()
    eq_g = np.array([gi[r[0]] for r in eq_info], int)
    in_g = np.array([gi[r[0]] for r in in_info] + [gi[g] for g in gb], int)
    n, m = P.size, len(names)
    s0 = np.array([groups0.get(g, (0.0,))[0] for g in names]) * 1.01 + 1e-9

    def split(y):
        return y[:n], y[n:]

    def objective(y):
        x, s = split(y)
        c, g = P.objective(x)
        g = np.r_[1e-9 * g, np.ones(m)]
        return float(np.sum(s) + 1e-9 * c), g

    def cons(cache):
        def eq_plus(y):
            x, s = split(y)
            return cache.values(x)[0] + s[eq_g]

        def eq_minus(y):
            x, s = split(y)
            return -cache.values(x)[0] + s[eq_g]

        def ineq(y):
            x, s = split(y)
            return np.r_[cache.values(x)[1], Mb @ x + bb] + s[in_g]

        def sel(gidx):
            S = np.zeros((gidx.size, m))
            S[np.arange(gidx.size), gidx] = 1.0
            return S

        Se, Si = sel(eq_g), sel(in_g)
        return [{"type": "ineq", "fun": eq_plus, "jac": lambda y: np.hstack([cache.jacobians(split(y)[0])[0], Se])},
                {"type": "ineq", "fun": eq_minus,
                 "jac": lambda y: np.hstack([-cache.jacobians(split(y)[0])[0], Se])},
                {"type": "ineq", "fun": ineq,
                 "jac": lambda y: np.hstack([np.vstack([cache.jacobians(split(y)[0])[1], Mb]), Si])}]

    y0 = np.r_[x_end, s0]
    # the coefficient bounds are rows with slacks here; a box ten times the curves' size keeps a failing line
    # search from wandering off (it is no limit of the design)
    box = [(-10.0 * P.cl_scale, 10.0 * P.cl_scale)] * P.n + [(-10.0 * P.cd_scale, 10.0 * P.cd_scale)] * P.n
    r = _minimize(P, y0, "SLSQP", maxiter, objective=objective, extra_constraints=cons,
                  bounds=box + P.bounds()[2 * P.n:] + [(0.0, None)] * m)
    start = {g: v for g, v in groups0.items() if v[0] > FEASIBLE}
    x = np.asarray(r.x[:n], float)
    if not np.all(np.isfinite(x)):
        return x_end, start
    _, groups = violations(P, x)
    found = {g: v for g, v in groups.items() if v[0] > FEASIBLE}
    total = lambda gs: sum(v[0] for v in gs.values())  # noqa: E731
    if not math.isfinite(total(found)) or total(found) > total(start):
        return x_end, start  # the elastic solve went wrong: its starting point is the smallest violation found
    return x, found


def _least_violation(P: Problem, x0, maxiter: int, inner: bool = False):
    """Phase 1: least squares of the violations (equalities, and inequalities below a small margin) under the
    bounds, by scipy's trust-region reflective method; the point it ends at (feasible or nearly)."""
    from scipy.optimize import least_squares

    cache = _Cached(P)
    Mb, bb, _ = P.bound_rows()
    margin = 10 * FEASIBLE

    def res(x):
        ev, iv = cache.values(x)
        return np.r_[ev, np.minimum(0.0, iv - margin)]

    def jac(x):
        ev, iv = cache.values(x)
        eJ, iJ = cache.jacobians(x)
        return np.vstack([eJ, np.where((iv - margin < 0)[:, None], iJ, 0.0)])

    lo = np.array([b[0] if b[0] is not None else -np.inf for b in P.bounds(inner)])
    hi = np.array([b[1] if b[1] is not None else np.inf for b in P.bounds(inner)])
    with np.errstate(invalid="ignore"):
        x0 = np.clip(x0, np.where(np.isfinite(lo), lo + 1e-12, lo), np.where(np.isfinite(hi), hi - 1e-12, hi))
        x0 = np.where(np.isfinite(lo) & np.isfinite(hi) & (hi - lo < 1e-9), 0.5 * (lo + hi), x0)
    try:
        r = least_squares(res, x0, jac=jac, bounds=(lo, hi), method="trf", max_nfev=maxiter, xtol=1e-12,
                          ftol=1e-14, gtol=1e-14)
        return np.asarray(r.x, float)
    except (ValueError, FloatingPointError, np.linalg.LinAlgError):
        return x0


def _inner_phase(P: Problem, x0, method: str, maxiter: int):
    """Least squares and then the objective under every constraint within the inner box; the point if it is
    feasible, else None."""
    lo, hi, _ = P.inner_bounds
    x = x0.copy()
    x[:2 * P.n] = np.clip(x[:2 * P.n], lo, hi)
    worst, _ = violations(P, x)
    if worst > FEASIBLE:
        x = _least_violation(P, x, maxiter, inner=True)
        worst, _ = violations(P, x)
        if worst > FEASIBLE:
            return None
    try:
        r = _minimize(P, x, method, maxiter, bounds=P.bounds(inner=True))
        xr = np.asarray(r.x, float)
        if np.all(np.isfinite(xr)) and violations(P, xr)[0] <= FEASIBLE:
            return xr
    except (ValueError, FloatingPointError, np.linalg.LinAlgError):
        pass
    return x


def solve_start(P: Problem, index: int, seed: int, method: str = "SLSQP", maxiter: int = 300,
                x0=None) -> StartResult:
    """One start of the design problem, in two phases: (1) the elastic problem from the start point (the sum
    of the groups' slacks minimised: a feasible point, or the smallest violation found and which targets or
    limits carry it); (2) from a feasible point, the objective under every constraint. If phase 2 does not
    end feasible, the start keeps phase 1's feasible point."""
    import warnings

    # nan from a square root or a division at a far point is handled as an infinite violation: no warnings
    with one_thread(), warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return _solve_start(P, index, seed, method, maxiter, x0)


def _solve_start(P: Problem, index: int, seed: int, method: str, maxiter: int, x_start=None) -> StartResult:
    t0 = time.perf_counter()
    e0 = P.evaluations
    x0 = start_point(P, index, seed) if x_start is None else np.asarray(x_start, float).copy()
    msg = ""
    if x_start is None and P.inner_bounds is not None:
        # phase 0: the inner box (the limits as bounds on the coefficients, a sufficient condition), least
        # squares and SLSQP; a feasible end is the start of the rest, which can only improve on it
        xi = _inner_phase(P, x0, method, maxiter)
        if xi is not None:
            x0 = xi
            msg = "from the inner box's solution; "
    worst, groups = violations(P, x0)
    x1 = x0
    if worst > FEASIBLE:
        x1 = _least_violation(P, x0, maxiter)
        worst, groups = violations(P, x1)
    if worst > FEASIBLE:
        try:
            x1, eg = _elastic(P, x1, groups, maxiter)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            x1, eg = x0, {g: v for g, v in groups.items() if v[0] > FEASIBLE}
            msg = f"the elastic problem failed: {exc}; "
        worst, groups = violations(P, x1)
        if worst > FEASIBLE:  # continuation: the constrained problem itself from the elastic point
            try:
                r = _minimize(P, x1, method, maxiter)
                xc = np.asarray(r.x, float)
                if np.all(np.isfinite(xc)):
                    wc, gc = violations(P, xc)
                    if wc <= FEASIBLE:
                        x1, worst, groups = xc, wc, gc
                        msg += "feasible by SLSQP from the elastic point; "
            except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                pass
        if worst > FEASIBLE:
            res = StartResult(index, x1, P.objective(x1)[0], P.change(x1), worst, groups, 0, 0, 0.0,
                              msg + "no feasible point found (the smallest violation is reported)")
            res.elastic, res.elastic_x = {g: v for g, v in groups.items() if v[0] > FEASIBLE}, x1
            res.evaluations = P.evaluations - e0
            res.seconds = time.perf_counter() - t0
            return res
    try:
        r = _minimize(P, x1, method, maxiter)
        x, nit, msg = np.asarray(r.x, float), int(getattr(r, "nit", 0)), msg + str(r.message)
    except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
        x, nit, msg = x1, 0, msg + f"the solver stopped: {exc}"
    w2, g2 = violations(P, x) if np.all(np.isfinite(x)) else (math.inf, groups)
    if w2 > FEASIBLE:  # phase 2 lost feasibility: keep the feasible point of phase 1
        x, w2, g2 = x1, worst, groups
        msg += "; kept the first feasible point (the objective did not converge under the constraints)"
    res = StartResult(index, x, P.objective(x)[0], P.change(x), w2, g2, nit, 0, 0.0, msg)
    res.evaluations = P.evaluations - e0
    res.seconds = time.perf_counter() - t0
    return res


def one_thread():
    """A context in which BLAS runs on one thread (threadpoolctl, when installed; else nothing changes).

    The design problem's matrices are small (tens of columns): a multi-threaded OpenBLAS only adds overhead,
    and on a loaded 2-core machine it made each start 4 to 6 times slower (7 s against 1.3 s)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        import contextlib

        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")
