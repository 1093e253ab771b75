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

The results live in :mod:`glidecore.design.results` (:class:`StartResult`, :class:`Solution`, :class:`Infeasible`,
:func:`infeasibility`), one start in :mod:`glidecore.design.start` (:func:`solve_start`, :func:`violations`);
both stay importable from here.

Work is bounded before it starts (:mod:`glidecore.io.limits`): starts, starts x iterations (the evaluations
of the constraints), the size of the problem; each start has a timeout.
"""

from __future__ import annotations

import math
import time

from ..errors import GlideError, ParameterError
from ..io.limits import check_size
from .curves import CorrectionBasis, PlateCoefficients, RangedModel
# the results and one start, importable from here as before they had modules of their own
from .results import (FEASIBLE, Infeasible, Solution, StartResult, extras_report, infeasibility,  # noqa: F401
                      rows_count)
from .start import one_thread, solve_start, start_point, violations  # noqa: F401
from .targets import Problem, build_problem

MAX_STARTS = 1000
#: starts x max_iterations: each iteration is about 2 to 4 evaluations of every constraint row and its gradient
MAX_ITERATIONS_TOTAL = 1_000_000
MAX_VARIABLES = 2000
MAX_ROWS = 200_000


class DesignError(GlideError, ValueError):
    """A design that cannot be set up (its base, range or targets do not fit together)."""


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


