"""Solving a design: SLSQP (or trust-constr) with exact gradients, from several starts, as Dask tasks.

:func:`prepare` turns a :class:`~glidecore.design.spec.DesignSpec` into a
:class:`~glidecore.design.targets.Problem` (the base curves, the correction basis, the constraints);
:func:`solve` runs the starts through :func:`glidecore.analysis.tasks.run_tasks` (serially, on a local
Dask cluster or on a given scheduler; the problem is scattered to the workers once) and keeps the start
with the smallest objective among those that meet every constraint (to 1e-6 in each row's unit) and that
``accept`` takes (``glide design``: glide's own analysis of the start's curves meets every target, the basin
fractions too, which are checked, never optimised; constraints on grids can miss a thin wiggle between their
points, the analysis does not). Start 0 begins at the base curves with the first
guesses of the extras; start k > 0 perturbs the extras (normal, 2 deg) and the corrections (small smooth
changes), from the design's seed, so a run is reproducible with any executor.

Before any start, :func:`glidecore.design.certify.certify` looks for a proof that the design cannot be met
(then nothing is searched and the verdict is 'infeasible'). When no start is feasible, a homotopy in the
limits is the last attempt; when glide's analysis rejects every feasible start, the refinement
(:mod:`glidecore.design.refine`) adds the angles where a dense version of the problem is violated and solves
again, for at most three rounds.

A start that ends infeasible runs a second, *elastic* problem from where it stopped: every group of rows
(a target, a limit) gets a slack s_g >= 0 (rows |h| <= s_g, g >= -s_g) and the sum of the slacks is
minimised. It always has a feasible point, so it ends at a local minimum of the total violation: the groups
with s_g > 0 there are the targets or limits left unmet there, each by its largest row violation in that
row's unit: a local minimum, no proof. That is what a design 'not found' reports (:class:`Infeasible`);
then SLSQP runs on the whole problem from the elastic point (a continuation from the slack solution).

Work is bounded before it starts (:mod:`glidecore.io.limits`): starts, starts x iterations (the evaluations
of the constraints), the size of the problem; each start has a timeout.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import GlideError, ParameterError
from ..io.limits import check_size
from .curves import CorrectionBasis, DesignedCoefficients, PlateCoefficients, RangedModel
from .targets import DEG, Problem, build_problem

#: a row counts as met within this much of its bound (in the row's unit)
FEASIBLE = 1e-6
MAX_STARTS = 1000
#: starts x max_iterations: each iteration is about 2 to 4 evaluations of every constraint row and its gradient
MAX_ITERATIONS_TOTAL = 1_000_000
MAX_VARIABLES = 2000
MAX_ROWS = 200_000


class DesignError(GlideError, ValueError):
    """A design that cannot be set up (its base, range or targets do not fit together)."""


@dataclass
class StartResult:
    """One start: the design vector it ended at and how good it is."""

    index: int
    x: np.ndarray
    objective: float
    change: float
    violation: float  # largest row violation (each in its own unit)
    groups: dict  # group -> (largest violation, row description, unit, alpha_deg or None)
    iterations: int
    evaluations: int
    seconds: float
    message: str
    elastic: dict | None = None  # for an infeasible start: group -> (violation, what, unit, alpha_deg)
    elastic_x: np.ndarray | None = None

    @property
    def feasible(self) -> bool:
        return self.violation <= FEASIBLE


@dataclass
class Solution:
    """The result of :func:`solve`: the chosen start (or None), every start, and the problem."""

    problem: Problem
    best: StartResult | None
    starts: list
    seconds: float
    executor: str
    failures: list = field(default_factory=list)  # (start, reason) of starts that failed as tasks
    rejected: list = field(default_factory=list)  # (start, why) feasible starts that a checked target rejected
    certificate: object = None  # a proof of infeasibility (glidecore.design.certify), when no start is feasible
    refinement: list = field(default_factory=list)  # the refinement rounds: {round, alpha_deg, segments, ...}
    tried: dict = field(default_factory=dict)  # what the search tried (for the 'not found' verdict)

    def model(self, name: str = "designed") -> DesignedCoefficients:
        if self.best is None:
            raise ParameterError("the design has no feasible solution")
        return self.problem_model(self.best.x, name)

    def problem_model(self, x, name="designed") -> DesignedCoefficients:
        c, d, _ = self.problem.split(np.asarray(x, float))
        return DesignedCoefficients(self.problem.base, self.problem.basis, c, d, name)

    @property
    def evaluations(self) -> int:
        return int(sum(s.evaluations for s in self.starts))

    def stats(self) -> dict:
        ev = self.evaluations
        busy = sum(s.seconds for s in self.starts)
        return {"starts": len(self.starts), "feasible_starts": sum(s.feasible for s in self.starts),
                "failed_starts": len(self.failures), "evaluations": ev, "seconds": self.seconds,
                "start_seconds": busy, "evaluations_per_second": ev / busy if busy > 0 else math.nan,
                "executor": self.executor, "variables": self.problem.size, "rows": rows_count(self.problem),
                "refinement_rounds": len(self.refinement), "refinement": self.refinement,
                "homotopy": any(s.index == -1 for s in self.starts)}


@dataclass
class Infeasible:
    """Why no design was found. With a ``certificate`` (:mod:`glidecore.design.certify`) the design is proved
    infeasible (``verdict`` 'infeasible'): its conflicting rows are named. Without one (``verdict`` 'not
    found') the search failed: the groups (targets, limits) still violated at the smallest total violation
    found, each with its largest violation, and what was tried."""

    violations: list  # [{group, what, violation, unit, alpha_deg}]
    start: int
    message: str
    certificate: object = None
    tried: dict = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        return "infeasible" if self.certificate is not None else "not found"

    def lines(self) -> list[str]:
        if self.certificate is not None:
            return self.certificate.lines()
        out = []
        for v in self.violations:
            at = f" at alpha {v['alpha_deg']:.2f} deg" if v.get("alpha_deg") is not None else ""
            unit = f" {v['unit']}" if v["unit"] else ""
            if v["violation"] is None:
                out.append(f"{v['group']}: {v['what']}{at}: not met")
            else:
                out.append(f"{v['group']}: {v['what']}{at}: not met, short by {v['violation']:.4g}{unit}")
        return out

    def as_dict(self) -> dict:
        return {"verdict": self.verdict, "violations": self.violations, "start": self.start,
                "message": self.message, "tried": self.tried,
                "certificate": None if self.certificate is None else self.certificate.as_dict()}


def rows_count(P: Problem) -> int:
    return sum(b.rows for b in P.blocks) + sum(b.rows for b in P.linear)


# --- the base curves and the problem -----------------------------------------------------------------------
def base_model(spec, data_dir=None):
    """The base coefficient model restricted to the design range, and a description of it."""
    kind, value = spec.base
    if kind == "species":
        from ..species import get_species

        try:
            sp = get_species(value)
            m = sp.coefficients(data_dir)
        except GlideError as exc:
            raise DesignError(f"{spec.path}: [base] species: {exc}") from None
        lo, hi = m.alpha_range
        if not (math.isfinite(lo) and math.isfinite(hi)):
            if spec.range_deg is None:
                raise DesignError(f"{spec.path}: [base] species {sp.id} is valid at every angle (constant "
                                  "coefficients): give range_deg")
            lo, hi = (math.radians(x) for x in spec.range_deg)
            m = RangedModel(m, lo, hi, sp.name)
        elif spec.range_deg is not None:
            a, b = (math.radians(x) for x in spec.range_deg)
            if a < lo - 1e-9 or b > hi + 1e-9:
                raise DesignError(f"{spec.path}: [base] range_deg [{spec.range_deg[0]:g}, {spec.range_deg[1]:g}] "
                                  f"leaves the base's valid range [{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg: "
                                  "the base curves are not known there")
            m = RangedModel(m, max(a, lo), min(b, hi), sp.name)
        return m, sp
    lo, hi = (math.radians(x) for x in spec.range_deg)
    if kind == "constant":
        from ..aero.coefficients import ConstantCoefficients

        return RangedModel(ConstantCoefficients(*value), lo, hi, "constant coefficients"), None
    return PlateCoefficients(value["lift"], value["cd0"], lo, hi), None


def prepare(spec, data_dir=None, force: bool = False) -> Problem:
    """The design problem of ``spec``: sizes checked against the limits first."""
    base, _ = base_model(spec, data_dir)
    lo, hi = base.alpha_range
    spacing = math.radians(spec.curves["knot_spacing_deg"])
    n_funcs = int(math.ceil((hi - lo) / spacing)) + spec.curves["degree"]
    check_size("design variables (B-spline coefficients of both corrections)", 2 * n_funcs, MAX_VARIABLES,
               force=force, how="a larger [curves] knot_spacing_deg, or --force")
    grid = math.degrees(hi - lo) / spec.limits["step_deg"]
    check_size("rows of the limits ([limits] step_deg)", 8 * grid, MAX_ROWS, bytes_each=8.0 * 2 * n_funcs,
               force=force, how="a larger [limits] step_deg, or --force")
    s = spec.solve
    check_size("design starts ([solve] starts)", s["starts"], MAX_STARTS, force=force)
    check_size("solver iterations ([solve] starts x max_iterations)", s["starts"] * s["max_iterations"],
               MAX_ITERATIONS_TOTAL, force=force)
    basis = CorrectionBasis(lo, hi, spacing, spec.curves["degree"])
    try:
        return build_problem(spec, base, basis)
    except ParameterError as exc:
        raise DesignError(f"{spec.path}: {exc}") from None


# --- one start -------------------------------------------------------------------------------------------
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


def _starts_task(items, P):
    """A Dask (or serial) task: the starts ``items`` = [(index, seed, method, maxiter)] of problem ``P``."""
    return [solve_start(P, i, s, m, it) for i, s, m, it in items]


#: the homotopy in the limits: every limit loosened by these factors in turn, each stage from the last one's
#: solution, the last stage the design's own limits
HOMOTOPY = (3.0, 2.0, 1.5, 1.2, 1.0)


def loosened_limits(spec, factor: float):
    """``spec`` with every limit ``factor`` times looser (changes, curvatures and max_ld larger, cd_min
    smaller, slope intervals wider about their middle)."""
    from dataclasses import replace

    lim = dict(spec.limits)
    for k in ("cl_change", "cl_change_relative", "cd_change", "cd_change_relative", "cl_curvature",
              "cd_curvature", "max_ld"):
        if k in lim:
            lim[k] = lim[k] * factor
    if "cd_min" in lim:
        lim["cd_min"] = lim["cd_min"] / factor
    for k in ("cl_slope", "cd_slope"):
        if k in lim:
            a, b = lim[k]
            m, h = 0.5 * (a + b), 0.5 * (b - a) * factor
            lim[k] = (m - h, m + h)
    return replace(spec, limits=lim)


def homotopy(spec, P: Problem, seed: int, method: str, maxiter: int, factors=HOMOTOPY) -> StartResult:
    """Continuation in the limits: solve with the limits loosened (:func:`loosened_limits`), then tighten
    them stage by stage, each stage starting from the previous one's point, down to the design's own."""
    from .targets import build_problem

    x = None
    last = None
    t0 = time.perf_counter()
    evals = 0
    for f in factors:
        Pk = P if f == 1.0 else build_problem(loosened_limits(spec, f), P.base, P.basis, P.refine)
        r = solve_start(Pk, 0, seed, method, maxiter, x0=x)
        evals += r.evaluations
        if r.feasible or f == 1.0:
            x = r.x
        last = r
    last.index = -1
    last.message = f"homotopy in the limits (x {', '.join(f'{f:g}' for f in factors)}): " + last.message
    last.seconds = time.perf_counter() - t0
    last.evaluations = evals
    return last


def solve(spec, problem: Problem | None = None, executor: str = "serial", workers=None, scheduler=None,
          progress: bool = False, data_dir=None, force: bool = False, starts: int | None = None,
          accept=None, refine_rounds: int | None = None, continuation: bool = True) -> Solution:
    """Solve ``spec`` from ``[solve] starts`` starts (``starts`` overrides). ``accept(model) -> (ok, why)``
    checks a feasible start's curves against glide's analysis (by default :func:`glidecore.design.verify.verify`
    of every target and limit); the first acceptable start in order of the objective is the answer.

    When no start meets the rows, the certificate is tried (:func:`glidecore.design.certify.certify`); without
    one, the homotopy in the limits (``continuation``) is the last attempt. When feasible starts are
    rejected by ``accept``, the refinement (:mod:`glidecore.design.refine`) adds the angles where the dense
    problem is violated and solves again from those starts, for at most ``refine_rounds`` rounds."""
    from ..analysis.tasks import check_executor, run_tasks
    from .certify import certify
    from .refine import REFINE_ROUNDS, probe, refined

    check_executor(executor, workers, scheduler)
    P = problem if problem is not None else prepare(spec, data_dir, force)
    if accept is None:  # glide's analysis of the start's curves: every target, the limits between grid points
        accept = _verify_accept(spec, P.base)
    s = spec.solve
    n = int(starts if starts is not None else s["starts"])
    if n < 1:
        from ..errors import ParameterError

        raise ParameterError(f"design starts {n}: give a whole number >= 1 (no start cannot find a design)")
    check_size("design starts", n, MAX_STARTS, force=force)
    items = [(k, s["seed"], s["method"], s["max_iterations"]) for k in range(n)]
    failures = []
    t0 = time.perf_counter()
    # a proof first (an LP and a few comparisons, milliseconds): a design proved infeasible is not searched
    cert = certify(spec, P)
    if cert is not None:
        sol = Solution(P, None, [], time.perf_counter() - t0, executor, failures, certificate=cert,
                       tried={"starts": 0})
        return sol
    results = run_tasks(_starts_task, items, P, executor, workers, scheduler, progress, chunk=1, desc="starts",
                        timeout=s["timeout_s"], on_failure=lambda k, why: failures.append((k, why)), scatter=True)
    results.sort(key=lambda r: r.index)
    sol = Solution(P, None, results, 0.0, executor, failures)
    sol.tried = {"starts": n, "seed": s["seed"], "method": s["method"], "max_iterations": s["max_iterations"],
                 "continuation_from_the_elastic_point": True}
    loosens = {"cl_change", "cl_change_relative", "cd_change", "cd_change_relative", "cl_curvature",
               "cd_curvature", "max_ld", "cd_min", "cl_slope", "cd_slope"} & set(spec.limits)
    if not any(r.feasible for r in results):
        if continuation and loosens:  # (without a limit to loosen, every stage would be the same problem)
            h = homotopy(spec, P, s["seed"], s["method"], s["max_iterations"])
            sol.starts.append(h)
            sol.tried["homotopy_in_the_limits"] = list(HOMOTOPY)
    _choose(sol, accept)
    rounds = REFINE_ROUNDS if refine_rounds is None else int(refine_rounds)
    k = 0
    while sol.best is None and accept is not None and sol.rejected and k < rounds:
        k += 1
        # the rejected starts, best first: the dense problem's violated angles of the first two
        cand = sorted([r for r in sol.starts if r.feasible and r.index in {i for i, _ in sol.rejected}],
                      key=lambda r: (r.objective, r.index))[:2]
        found = [probe(sol.problem, r.x) for r in cand]
        new = {"alpha": sorted({a for f in found for a in f["alpha"]}), "s": {}}
        for f in found:
            for key, v in f["s"].items():
                new["s"].setdefault(key, set()).update(v)
        new["s"] = {key: sorted(v) for key, v in new["s"].items()}
        info = {"round": k, "alpha_deg": [a * 180.0 / math.pi for a in new["alpha"]],
                "segments": {key: len(v) for key, v in new["s"].items()},
                "worst": max((f["worst"] for f in found), default=0.0),
                "groups": sorted({g for f in found for g in f["groups"]})}
        sol.refinement.append(info)
        if not new["alpha"] and not any(new["s"].values()):
            info["note"] = "the dense problem holds at the rejected starts: refining the grids cannot help"
            break
        P2 = refined(sol.problem, new)
        sol.problem = P2
        redo = [solve_start(P2, r.index, s["seed"], s["method"], s["max_iterations"], x0=r.x) for r in cand]
        for r in redo:
            r.message = f"refinement round {k}: " + r.message
        sol.starts = sorted([r for r in sol.starts if r.index not in {q.index for q in redo}] + redo,
                            key=lambda r: (r.index < 0, r.index))
        sol.rejected = []
        _choose(sol, accept)
    sol.seconds = time.perf_counter() - t0
    return sol


def _verify_accept(spec, base):
    from .verify import verify

    def accept(model):
        bad = [r for r in verify(spec, model, base) if not r.met]
        return not bad, [(r.target, f"{r.what}: wanted {r.wanted}, achieved {r.achieved}", None, "") for r in bad]

    return accept


def _choose(sol: Solution, accept) -> None:
    feasible = sorted([r for r in sol.starts if r.feasible], key=lambda r: (r.objective, r.index))
    sol.best = None
    sol.rejected = []
    for r in feasible:
        if accept is None:
            sol.best = r
            return
        ok, why = accept(sol.problem_model(r.x))
        if ok:
            sol.best = r
            return
        sol.rejected.append((r.index, why))


def infeasibility(sol: Solution) -> Infeasible:
    """The verdict of a design without a solution: proved infeasible (the certificate's conflicting rows), or
    not found (the smallest violation found over the starts, each start's elastic problem, per group)."""
    tried = dict(getattr(sol, "tried", {}))
    tried["refinement_rounds"] = len(getattr(sol, "refinement", []))
    cert = getattr(sol, "certificate", None)
    if cert is not None:
        t = cert.smallest_violation
        what = {"linear": "the linear rows below (limits, glide angles, tau at fixed angles, taken without "
                          f"margins) admit no curves: the closest any curves come is {t if t is None else f'{t:.4g}'} "
                          "in the rows' units (an LP, HiGHS)",
                "targets": "the targets below contradict each other by their definitions"}[cert.kind]
        return Infeasible([], -1, f"cannot be met (proved): {what}", cert, tried)
    if not sol.starts:
        return Infeasible([], -1, "no start finished: " + "; ".join(f"start {k}: {w}" for k, w in sol.failures),
                          None, tried)
    if sol.rejected and any(r.feasible for r in sol.starts):
        # every feasible start failed a check that is not optimised (glide's analysis of its curves, a basin)
        k, why = sol.rejected[0]
        return Infeasible([dict(group=w[0], what=w[1], violation=w[2], unit=w[3], alpha_deg=None) for w in why],
                          k, "every start that meets the optimised constraints misses a check of glide's analysis",
                          None, tried)
    scored = []
    for r in sol.starts:
        el = r.elastic if r.elastic is not None else {g: v for g, v in r.groups.items() if v[0] > FEASIBLE}
        scored.append((sum(v[0] for v in el.values()), r.index, el))
    total, k, el = min(scored, key=lambda t: (t[0], t[1]))
    rows = [dict(group=g, what=v[1], violation=v[0], unit=v[2], alpha_deg=v[3])
            for g, v in sorted(el.items(), key=lambda kv: -kv[1][0])]
    ns = tried.get("starts", len(sol.starts))
    how = f"{ns} start{'s' if ns != 1 else ''}"
    if "homotopy_in_the_limits" in tried:
        how += " and a homotopy in the limits"
    where = "the homotopy" if k == -1 else f"start {k}"
    return Infeasible(rows, k, f"no design found in {how} (no proof that none exists); the smallest total "
                               f"violation found ({where}) leaves {len(rows)} of the targets and limits unmet",
                      None, tried)


def extras_report(P: Problem, x) -> list[dict]:
    """The extras at ``x`` (angles in degrees)."""
    _, _, z = P.split(np.asarray(x, float))
    return [{"name": e.name, "value": float(v * DEG) if e.unit == "rad" else float(v),
             "unit": "deg" if e.unit in ("rad", "deg") else e.unit} for e, v in zip(P.extras, z)]
