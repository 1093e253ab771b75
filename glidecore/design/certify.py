"""Certificates of infeasibility: "cannot be met" only with a proof.

A design is *proved* infeasible when a part of its conditions that every solution must satisfy has no
solution. Two such parts are checked, each a proof on its own:

1. **The linear rows** (an LP). The equilibria's CD = tan(gamma) CL, the branch of a sensitivity target
   through its glide angle, the limits on the change of CL and CD, CD >= cd_min, CL/CD <= max_ld, slopes and
   curvatures are linear in the B-spline coefficients; so is "tau > 0" (a stable type) at a fixed angle of
   attack, written CL' + 3 CD >= 0 (CD > 0 there: cd_min). Every row is taken *without* its margin and with
   the verification's own slack (the condition a design that glide's analysis accepts satisfies at that
   angle), the coefficients are free (the search box is no limit) and the extras keep their bounds (the
   design range). The LP

       min t  subject to  |row_eq(x)| <= t,  row_ineq(x) >= -t,  t >= 0

   (HiGHS, :func:`scipy.optimize.linprog`) gives the smallest violation t* any curves can have; t* >
   CERTIFICATE_TOL (in the rows' units) is the proof. The verification accepts a glide angle within its
   tolerance, which moves the equilibrium's angle of attack too; so the LP is also solved with each such
   glide angle moved across its tolerance (SHIFT_POINTS points each, every combination; its equality, tau
   row and the limits at the moved angle), and the proof needs every one of them infeasible (between these
   points it is not checked). The conflicting rows (of the glide angles as wanted) are found by deletion
   filtering: start from the rows with a nonzero dual, drop each row whose removal leaves t* >
   CERTIFICATE_TOL; what is left is an irreducible infeasible subset (every row of it is needed).
2. **Targets that contradict each other by their definitions**: two equilibrium targets at the same pitch
   and glide angle (the verification takes the same equilibrium for both) of types that exclude each other
   (a stable node and a saddle, a node and a focus); an equilibrium that is *alone* (the only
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
#: the verification's slack on max L/D (verify.check_limits: L/D <= max_ld (1 + 1e-4))
LD_SLACK = 1e-4
#: the verification's tolerance on a sensitivity target's glide angle (verify.check_sensitivity)
SENSITIVITY_TOL_DEG = 0.5
#: glide angles moved across their tolerance at this many points each (3 with more than two such targets)
SHIFT_POINTS = 5
MAX_SHIFT_SETS = 125


@dataclass
class Certificate:
    """A proof that a design cannot be met: ``kind`` ('linear' or 'targets'), the conflicting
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
def _limit_rows_at(P, alphas):
    """The limits at the angles ``alphas`` (rad) without margins: [(M row, b, (group, what, unit, alpha))]."""
    lim = P.spec.limits
    out = []
    fine = np.linspace(P.lo, P.hi, 2001)
    L0f, D0f = P.base.clcd(fine)
    cd_min = lim.get("cd_min", 0.5 * float(np.min(D0f)))
    for a in alphas:
        Ml, bl = P.curve_rows(a, "cl")
        Md, bd = P.curve_rows(a, "cd")
        L0, D0 = float(bl[0]), float(bd[0])
        e_l = (lim["cl_change"] if "cl_change" in lim else lim["cl_change_relative"]
               * max(abs(L0), 0.1 * float(np.max(np.abs(L0f)))) if "cl_change_relative" in lim else None)
        e_d = (lim["cd_change"] if "cd_change" in lim else lim["cd_change_relative"] * D0
               if "cd_change_relative" in lim else None)
        gl = "limit cl_change" if "cl_change" in lim else "limit cl_change_relative"
        gd = "limit cd_change" if "cd_change" in lim else "limit cd_change_relative"
        for e, g, M, u in ((e_l, gl, Ml[0], "CL"), (e_d, gd, Md[0], "CD")):
            if e is not None:
                out += [(-M, e, (g, P.limit_text.get(g, g), u, a)), (M, e, (g, P.limit_text.get(g, g), u, a))]
        out.append((Md[0], D0 - cd_min, ("limit cd_min", P.limit_text["limit cd_min"], "CD", a)))
        if "max_ld" in lim:
            m = lim["max_ld"] * (1 + LD_SLACK)
            w = 1.0 / max(D0, 1e-6)
            out.append((-(Ml[0] - m * Md[0]) * w, -(L0 - m * D0) * w, ("limit max_ld", f"CL/CD <= {lim['max_ld']:g}",
                                                                       "L/D", a)))
    return out


def _tolerant(spec):
    """The targets with a glide angle at a fixed pitch and the verification's tolerance on it (deg)."""
    out = {}
    for t in spec.targets:
        if t.kind == "equilibrium":
            out[t.name] = (t.values["pitch_deg"], t.values["gamma_deg"], t.values["tolerance_deg"])
        elif t.kind == "sensitivity":
            out[t.name] = (t.values["pitch_deg"][0], t.values["gamma_deg"], SENSITIVITY_TOL_DEG)
    return out


def linear_rows(P, shifts=None):
    """The LP's rows: (A_eq, b_eq, info_eq, A_in, b_in, info_in) with A x + b (= 0 or >= 0), without margins;
    info = (group, what, unit, alpha rad or None) per row. ``shifts`` {target: delta deg} moves a target's
    glide angle, and so its angle of attack, by delta (within its tolerance): its equality, its tau row and
    the limits at the new angle replace the ones at the wanted angle."""
    shifts = shifts or {}
    tol = _tolerant(P.spec)
    eqA, eqb, eqi, inA, inb, ini = [], [], [], [], [], []
    moved = {}
    for name, d in shifts.items():
        if d != 0.0 and name in tol:
            p, g, _ = tol[name]
            moved[name] = (math.radians(p + g), math.radians(p + g + d), math.radians(g + d))
    for blk in P.linear:
        if blk.group in moved and blk.kind == "eq":
            _, a, g = moved[blk.group]
            Ml, bl = P.curve_rows(a, "cl")
            Md, bd = P.curve_rows(a, "cd")
            sc = DEG * math.cos(g) ** 2 / max(float(bl[0]), 1e-3)
            eqA.append(sc * (Md[0] - math.tan(g) * Ml[0])), eqb.append(sc * (bd[0] - math.tan(g) * bl[0]))
            eqi.append((blk.group, blk.what + f" (glide angle moved by {math.degrees(g) - tol[blk.group][1]:+.3g} "
                        "deg within its tolerance)", blk.unit, a))
            continue
        if blk.group == "limit max_ld":  # the verification's slack: L/D <= max_ld (1 + LD_SLACK)
            m = P.spec.limits["max_ld"]
            Md, bd = P.curve_rows(blk.alpha, "cd")
            w = 1.0 / np.maximum(bd, 1e-6)
            M = blk.M + (m * LD_SLACK * w)[:, None] * Md
            b = blk.b + m * LD_SLACK * w * bd
            for i in range(blk.rows):
                inA.append(M[i]), inb.append(b[i]), ini.append((blk.group, blk.what, blk.unit, float(blk.alpha[i])))
            continue
        b = blk.b if blk.relax is None else blk.b + blk.relax
        for i in range(blk.rows):
            al = None if blk.alpha is None else float(blk.alpha[min(i, blk.alpha.size - 1)])
            info = (blk.group, blk.what, blk.unit, al)
            if blk.kind == "eq":
                eqA.append(blk.M[i]), eqb.append(b[i]), eqi.append(info)
            else:
                inA.append(blk.M[i]), inb.append(b[i]), ini.append(info)
    for blk in P.blocks:  # tau > 0 at a fixed angle: CL' + 3 CD >= 0, scaled by 1 / CD0 (units of tau)
        if blk.func != "tau" or blk.kind != "ineq" or blk.A is not None or blk.a1 is not None or blk.Z is not None:
            continue
        for a, sg in zip(blk.a0, blk.sign):
            if sg <= 0:
                continue
            if blk.group in moved and abs(a - moved[blk.group][0]) < 1e-12:
                a = moved[blk.group][1]
            Ml1, bl1 = P.curve_rows(a, "cl", 1)
            Md, bd = P.curve_rows(a, "cd")
            w = 1.0 / max(float(bd[0]), 1e-6)
            inA.append(w * (Ml1[0] + 3.0 * Md[0]))
            inb.append(w * (bl1[0] + 3.0 * bd[0]))
            ini.append((blk.group, "stable: tau > 0", "", float(a)))
    for row, b, info in _limit_rows_at(P, [v[1] for v in moved.values()]):
        inA.append(row), inb.append(b), ini.append(info)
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
    r = linprog(c, A_ub=A, b_ub=b, bounds=bounds, method="highs")
    if r.status != 0:
        return None, None
    duals = None if getattr(r, "ineqlin", None) is None else np.asarray(r.ineqlin.marginals, float)
    return float(r.fun), duals


def _shift_sets(spec):
    """The glide-angle shifts (deg) the proof covers: each target with a tolerance at SHIFT_POINTS points
    across it (fewer when there are many such targets), every combination; (None, {}) when they are more than MAX_SHIFT_SETS (then no proof)."""
    import itertools

    tol = _tolerant(spec)
    names = list(tol)
    k = len(names)
    pts = SHIFT_POINTS if k <= 2 else 3
    grids = [np.linspace(-tol[nm][2], tol[nm][2], pts) for nm in names]
    sets = [dict(zip(names, c)) for c in itertools.product(*grids)] if names else [{}]
    if len(sets) > MAX_SHIFT_SETS:
        sets = [dict(zip(names, c)) for c in itertools.product(*[[-tol[nm][2], 0.0, tol[nm][2]] for nm in names])]
    if len(sets) > MAX_SHIFT_SETS:
        return None, {}  # too many combinations to check every one: no proof is offered
    return sets, {nm: tol[nm][2] for nm in names}


def linear_certificate(P) -> Certificate | None:
    """The LP certificate (module docstring, 1.), or None when the linear rows can be met, for the glide angles
    as wanted or moved anywhere the proof samples within their tolerances."""
    Ae, be, ie, Ai, bi, ii = linear_rows(P)
    t, duals = _minimax(P, Ae, be, Ai, bi)
    if t is None or t <= CERTIFICATE_TOL:
        return None
    sets, tols = _shift_sets(P.spec)
    if sets is None:
        return None  # not every combination of the glide angles' shifts could be checked: "not found", no proof
    t_min = t
    for sh in sets:
        if not any(sh.values()):
            continue
        ts, _ = _minimax(P, *_four(linear_rows(P, sh)))
        if ts is None or ts <= CERTIFICATE_TOL:
            return None  # a glide angle within its tolerance escapes: no proof
        t_min = min(t_min, ts)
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
        tc = _t_of(P, cand, Ae, be, Ai, bi)
        if tc is not None and tc > CERTIFICATE_TOL:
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
    return Certificate("linear", out, t_min, {"rows": ne + ni, "conflicting_rows": len(kept), "variables": P.size,
                                              "irreducible": len(rows) <= MAX_FILTER_ROWS,
                                              "smallest_violation_as_wanted": t,
                                              "smallest_violation_of_the_subset": t_iis, "solver": "HiGHS",
                                              "glide_angle_shifts": len(sets), "tolerances_deg": tols,
                                              "subset": [[kind, int(k)] for kind, k in kept]})


def _four(rows):
    Ae, be, _, Ai, bi, _ = rows
    return Ae, be, Ai, bi


def _t_of(P, sel, Ae, be, Ai, bi):
    e = [k for kind, k in sel if kind == "eq"]
    i = [k for kind, k in sel if kind == "in"]
    t, _ = _minimax(P, Ae[e], be[e], Ai[i], bi[i])
    return t


# --- 2. targets that contradict each other ------------------------------------------------------------------
def _row(t, what):
    return {"group": t.name, "what": what, "unit": "", "alpha_deg": None}


def _compatible(t1: str, t2: str) -> bool:
    """Whether one equilibrium can be of both types (verify._type_ok: 'stable' takes either stable type)."""
    if t1 == t2:
        return True
    return {t1, t2} in ({"stable", "stable node"}, {"stable", "stable focus"})


def target_conflicts(spec) -> Certificate | None:
    """Targets whose definitions exclude each other (module docstring, 3.)."""
    ts = spec.targets
    eqs = [t for t in ts if t.kind == "equilibrium"]
    for i, a in enumerate(eqs):
        for b in eqs[i + 1:]:
            va, vb = a.values, b.values
            same = abs(va["pitch_deg"] - vb["pitch_deg"]) < 1e-9 and abs(va["gamma_deg"] - vb["gamma_deg"]) < 1e-9
            if same and not _compatible(va["type"], vb["type"]):
                return Certificate("targets", [_row(a, a.describe()), _row(b, b.describe() + ": the same "
                                                                          "equilibrium, of another type")])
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
    return target_conflicts(spec) or linear_certificate(P)
