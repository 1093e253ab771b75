"""Certificates of infeasibility: "cannot be met" only with a proof.

A design is *proved* infeasible when a part of its conditions that every solution must satisfy has no
solution. Three such parts are checked, each a proof on its own:

1. **The linear rows** (an LP). The equilibria's CD = tan(gamma) CL, the branch of a sensitivity target
   through its glide angle, the limits on the change of CL and CD, CD >= cd_min, CL/CD <= max_ld, slopes and
   curvatures are linear in the B-spline coefficients; so is "tau >= m" at a fixed angle of attack, written
   CL' + (3 - m) CD >= 0 (CD > 0 there: cd_min). Every row is taken *without* its margin (the condition a
   design meeting the target or limit satisfies at that angle), the coefficients are free (the search box is
   no limit) and the extras keep their bounds (the design range). The LP

       min t  subject to  |row_eq(x)| <= t,  row_ineq(x) >= -t,  t >= 0

   (HiGHS, :func:`scipy.optimize.linprog`) gives the smallest violation t* any curves can have; t* >
   CERTIFICATE_TOL (in the rows' units) proves that no curves meet them all. The conflicting rows are found
   by deletion filtering: start from the rows with a nonzero dual, drop each row whose removal leaves t* >
   CERTIFICATE_TOL; what is left is an irreducible infeasible subset (every row of it is needed).
2. **Opposite rows at one angle**: a nonlinear quantity (Delta, tau^2 - 8 Delta, ...) bounded above and
   below at the same fixed angle of attack with bounds that cross (a stable node and a saddle, a node and a
   focus at one (pitch, glide angle)).
3. **Targets that contradict each other by their definitions**: an equilibrium that is *alone* (the only
   stable glide at its pitch) and another stable equilibrium at that pitch; a saddle, or a hysteresis window
   (whose middle branch holds saddles at every pitch of the window), where a ``no_saddle`` target wants
   none; a Hopf point in a window where a ``hopf`` target with ``count = 0`` wants none.

Nothing else is called infeasible: a design whose search fails is "not found" (:mod:`glidecore.design.solve`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

DEG = 180.0 / math.pi
#: the smallest violation (in the rows' units: deg, CL, CD, L/D, tau) that counts as a proof
CERTIFICATE_TOL = 1e-4
#: the deletion filter's work bound (rows tested)
MAX_FILTER_ROWS = 400


@dataclass
class Certificate:
    """A proof that a design cannot be met: ``kind`` ('linear', 'opposite rows', 'targets'), the conflicting
    rows ({group, what, alpha_deg, unit}) and, for the LP, the smallest violation t* any curves have."""

    kind: str
    rows: list
    smallest_violation: float | None = None
    lp: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"kind": self.kind, "rows": self.rows, "smallest_violation": self.smallest_violation, "lp": self.lp}

    def lines(self) -> list[str]:
        """One line per group of conflicting rows, with the angles they hold at."""
        out, order = {}, []
        for r in self.rows:
            key = (r["group"], r["what"])
            if key not in out:
                out[key] = []
                order.append(key)
            if r.get("alpha_deg") is not None:
                out[key].append(r["alpha_deg"])
        lines = []
        for g, w in order:
            al = sorted(set(round(a, 2) for a in out[(g, w)]))
            at = ""
            if al:
                shown = ", ".join(f"{a:.2f}" for a in al[:8]) + (", ..." if len(al) > 8 else "")
                at = f" at alpha {shown} deg"
            lines.append(f"{g}: {w}{at}")
        return lines


# --- 1. the linear rows -----------------------------------------------------------------------------------------
def linear_rows(P):
    """The LP's rows: (A_eq, b_eq, info_eq, A_in, b_in, info_in) with A x + b (= 0 or >= 0), without margins;
    info = (group, what, unit, alpha rad or None) per row."""
    eqA, eqb, eqi, inA, inb, ini = [], [], [], [], [], []
    for blk in P.linear:
        b = blk.b if blk.relax is None else blk.b + blk.relax
        for i in range(blk.rows):
            al = None if blk.alpha is None else float(blk.alpha[min(i, blk.alpha.size - 1)])
            info = (blk.group, blk.what, blk.unit, al)
            if blk.kind == "eq":
                eqA.append(blk.M[i]), eqb.append(b[i]), eqi.append(info)
            else:
                inA.append(blk.M[i]), inb.append(b[i]), ini.append(info)
    for blk in P.blocks:  # tau >= m at a fixed angle: CL' + (3 - m) CD >= 0, scaled by 1 / CD0 (units of tau)
        if blk.func != "tau" or blk.kind != "ineq" or blk.A is not None or blk.a1 is not None or blk.Z is not None:
            continue
        for a, sg, off in zip(blk.a0, blk.sign, blk.offset):
            if sg <= 0:
                continue
            Ml1, bl1 = P.curve_rows(a, "cl", 1)
            Md, bd = P.curve_rows(a, "cd")
            w = 1.0 / max(float(bd[0]), 1e-6)
            inA.append(w * (Ml1[0] + (3.0 - off) * Md[0]))
            inb.append(w * (bl1[0] + (3.0 - off) * bd[0]))
            ini.append((blk.group, blk.what, "", float(a)))
    n = P.size
    mk = lambda rows: np.array(rows, float).reshape(-1, n)  # noqa: E731
    return mk(eqA), np.array(eqb, float), eqi, mk(inA), np.array(inb, float), ini


def _minimax(P, Ae, be, Ai, bi):
    """t* = min over x of the largest violation of the rows (None when the LP fails), and the duals."""
    from scipy.optimize import linprog

    n = P.size
    # variables (x, t); rows as A_ub y <= b_ub: eq: A x + b <= t, -(A x + b) <= t; ineq: -(A x + b) <= t
    blocks, rhs = [], []
    if Ae.shape[0]:
        blocks += [np.hstack([Ae, -np.ones((Ae.shape[0], 1))]), np.hstack([-Ae, -np.ones((Ae.shape[0], 1))])]
        rhs += [-be, be]
    if Ai.shape[0]:
        blocks.append(np.hstack([-Ai, -np.ones((Ai.shape[0], 1))]))
        rhs.append(bi)
    if not blocks:
        return 0.0, None
    A = np.vstack(blocks)
    b = np.concatenate(rhs)
    c = np.zeros(n + 1)
    c[-1] = 1.0
    bounds = [(None, None)] * (2 * P.n) + [(e.lo, e.hi) for e in P.extras] + [(0.0, None)]
    # scale each row to a unit largest coefficient (the rows' values keep their units through t's column)
    r = linprog(c, A_ub=A, b_ub=b, bounds=bounds, method="highs")
    if r.status != 0:
        return None, None
    duals = None if getattr(r, "ineqlin", None) is None else np.asarray(r.ineqlin.marginals, float)
    return float(r.fun), duals


def linear_certificate(P) -> Certificate | None:
    """The LP certificate (module docstring, 1.), or None when the linear rows can be met."""
    Ae, be, ie, Ai, bi, ii = linear_rows(P)
    t, duals = _minimax(P, Ae, be, Ai, bi)
    if t is None or t <= CERTIFICATE_TOL:
        return None
    ne, ni = Ae.shape[0], Ai.shape[0]
    rows = [("eq", k) for k in range(ne)] + [("in", k) for k in range(ni)]
    if duals is not None:
        d = np.abs(duals)
        act = set()
        for k in range(ne):
            if d[k] > 1e-12 or d[ne + k] > 1e-12:
                act.add(("eq", k))
        for k in range(ni):
            if d[2 * ne + k] > 1e-12:
                act.add(("in", k))
        cand = [r for r in rows if r in act]
        if _t_of(P, cand, Ae, be, Ai, bi) is not None and _t_of(P, cand, Ae, be, Ai, bi) > CERTIFICATE_TOL:
            rows = cand
    kept = list(rows)
    if len(kept) <= MAX_FILTER_ROWS:
        for r in list(kept):
            trial = [q for q in kept if q != r]
            tt = _t_of(P, trial, Ae, be, Ai, bi)
            if tt is not None and tt > CERTIFICATE_TOL:
                kept = trial
    t_iis = _t_of(P, kept, Ae, be, Ai, bi)
    out = []
    for kind, k in kept:
        g, w, u, al = (ie if kind == "eq" else ii)[k]
        out.append({"group": g, "what": w, "unit": u, "alpha_deg": None if al is None else al * DEG})
    return Certificate("linear", out, t, {"rows": ne + ni, "conflicting_rows": len(kept), "variables": P.size,
                                          "irreducible": len(rows) <= MAX_FILTER_ROWS,
                                          "smallest_violation_of_the_subset": t_iis, "solver": "HiGHS",
                                          "subset": [[kind, int(k)] for kind, k in kept]})


def _t_of(P, sel, Ae, be, Ai, bi):
    e = [k for kind, k in sel if kind == "eq"]
    i = [k for kind, k in sel if kind == "in"]
    t, _ = _minimax(P, Ae[e], be[e], Ai[i], bi[i])
    return t


# --- 2. opposite rows at one angle ------------------------------------------------------------------------------
def opposite_rows(P) -> Certificate | None:
    """Two rows sign Q(alpha) >= offset of one quantity Q at the same fixed angle with opposite signs whose
    bounds cross (offset_1 + offset_2 > 0): no value of Q meets both."""
    fixed = [b for b in P.blocks if b.kind == "ineq" and b.A is None and b.a1 is None and b.Z is None
             and b.func not in ("lyapunov",)]
    for i, b1 in enumerate(fixed):
        for b2 in fixed[i:]:
            if b1.func != b2.func:
                continue
            for a1, s1, o1 in zip(b1.a0, b1.sign, b1.offset):
                for a2, s2, o2 in zip(b2.a0, b2.sign, b2.offset):
                    if abs(a1 - a2) < 1e-12 and s1 * s2 < 0 and o1 + o2 > CERTIFICATE_TOL:
                        rows = [{"group": b.group, "what": b.what, "unit": b.unit, "alpha_deg": float(a) * DEG}
                                for b, a in ((b1, a1), (b2, a2))]
                        return Certificate("opposite rows", rows, float(o1 + o2))
    return None


# --- 3. targets that contradict each other ------------------------------------------------------------------
def _row(t, what):
    return {"group": t.name, "what": what, "unit": "", "alpha_deg": None}


def target_conflicts(spec) -> Certificate | None:
    """Targets whose definitions exclude each other (module docstring, 3.)."""
    ts = spec.targets
    eqs = [t for t in ts if t.kind == "equilibrium"]
    for a in eqs:
        if not a.values.get("alone"):
            continue
        pa = a.values["pitch_deg"]
        for b in eqs:
            if b is a or not b.values["type"].startswith("stable"):
                continue
            # at the same pitch, farther apart in glide angle than both tolerances: two stable glides
            far = (abs(b.values["gamma_deg"] - a.values["gamma_deg"])
                   > a.values["tolerance_deg"] + b.values["tolerance_deg"])
            if abs(b.values["pitch_deg"] - pa) < 1e-9 and far:
                return Certificate("targets", [_row(a, f"the only stable glide at pitch {pa:g} deg"),
                                               _row(b, f"{b.describe()}")])
        for b in ts:
            if b.kind == "bistable":
                p1, p2 = b.values["pitch_deg"]
                tol = b.values["tolerance_deg"]
                if p1 + tol < pa < p2 - tol:  # inside every window the target accepts
                    return Certificate("targets", [_row(a, f"the only stable glide at pitch {pa:g} deg"),
                                                   _row(b, f"two stable glides at every pitch between {p1:g} and "
                                                           f"{p2:g} deg")])
    for ns in (t for t in ts if t.kind == "no_saddle"):
        lo, hi = ns.values["pitch_deg"]
        for b in ts:
            if b.kind == "equilibrium" and b.values["type"] == "saddle" and lo <= b.values["pitch_deg"] <= hi:
                return Certificate("targets", [_row(ns, f"no saddle at pitch {lo:g} to {hi:g} deg"),
                                               _row(b, b.describe())])
            if b.kind == "bistable":
                p1, p2 = b.values["pitch_deg"]
                tol = b.values["tolerance_deg"]
                if max(p1 + tol, lo) < min(p2 - tol, hi):
                    return Certificate("targets", [_row(ns, f"no saddle at pitch {lo:g} to {hi:g} deg"),
                                                   _row(b, f"saddles at every pitch between the folds at {p1:g} and "
                                                           f"{p2:g} deg")])
    for h0 in (t for t in ts if t.kind == "hopf" and t.values["count"] == 0):
        lo, hi = h0.values["pitch_deg"]
        for b in ts:
            if b.kind == "hopf" and b.values["count"] == 1:
                c, d = b.values["pitch_deg"]
                if lo <= c and d <= hi:
                    return Certificate("targets", [_row(h0, f"no Hopf point at pitch {lo:g} to {hi:g} deg"),
                                                   _row(b, f"a Hopf point at pitch {c:g} to {d:g} deg")])
    return None


def certify(spec, P) -> Certificate | None:
    """A proof that ``spec`` (its problem ``P``) cannot be met, or None when none of the checks finds one."""
    return target_conflicts(spec) or opposite_rows(P) or linear_certificate(P)
