"""What a design's solve found: one start's result (:class:`StartResult`), the whole multi-start
(:class:`Solution`), and the verdict of a design without a solution (:class:`Infeasible`, from
:func:`infeasibility`: proved infeasible by a certificate, or not found), with the extras' report."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from .curves import DesignedCoefficients
from .margins import DEG
from .problem import Problem

#: a row counts as met within this much of its bound (in the row's unit)
FEASIBLE = 1e-6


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
