"""Refinement: constraints on grids miss what happens between their points; glide's analysis does not.

When a start meets every row of its problem but glide's analysis of its curves misses a target, the
violation sits between the grid points (or between the points of a branch segment). :func:`probe` builds
the same problem on dense grids (DENSE_STEP_DEG between angles, DENSE_POINTS per segment) and evaluates
it at the start's design vector: the rows it violates give the angles of attack (and the fractions of the
segments) where the problem must also hold. :func:`refined` adds them to the problem's grids, and the
solver starts again from the same design vector (the design vector does not change). This repeats for at
most REFINE_ROUNDS rounds (:func:`glidecore.design.solve.solve`).
"""

from __future__ import annotations

import math

import numpy as np

from .targets import build_problem

DEG = 180.0 / math.pi
REFINE_ROUNDS = 3
#: at most this many new angles (and fractions per segment) a round adds, the worst first
MAX_NEW = 40
#: new angles at least this far apart (deg); fractions at least this far apart
MIN_SEP_DEG = 0.1
MIN_SEP_S = 0.004


def _thin(points, worst, sep, limit):
    order = np.argsort(-np.asarray(worst))
    kept = []
    for k in order:
        p = points[k]
        if all(abs(p - q) >= sep for q in kept):
            kept.append(p)
        if len(kept) >= limit:
            break
    return sorted(kept)


def probe(P, x, tol: float = 1e-6) -> dict:
    """The angles (rad, key 'alpha') and segment fractions (key 's': {segment: fractions}) where the dense
    version of ``P`` is violated by more than ``tol`` at ``x``, with the largest violation found
    ('worst') and the rows' groups ('groups')."""
    D = build_problem(P.spec, P.base, P.basis, refine={"dense": True})
    x = np.asarray(x, float)
    al, al_w, seg, groups = [], [], {}, set()
    worst = 0.0
    for blk in D.blocks:
        if blk.kind != "ineq":
            continue
        v, _ = D.eval_block(blk, x, jac=False)
        bad = np.flatnonzero(~(v >= -tol))
        if bad.size == 0:
            continue
        viol = np.where(np.isfinite(v[bad]), -v[bad], np.inf)
        worst = max(worst, float(np.max(viol)))
        groups.add(blk.group)
        if blk.a1 is not None:
            for k, w in zip(bad, viol):
                al += [float(blk.a0[k]), float(blk.a1[k])]
                al_w += [w, w]
        elif "seg" in blk.params:
            pts, ws = seg.setdefault(blk.params["seg"], ([], []))
            pts += [float(blk.params["s"][k]) for k in bad]
            ws += list(viol)
    for blk in D.linear:
        if blk.kind != "ineq" or blk.alpha is None:
            continue
        v = blk.M @ x + blk.b
        bad = np.flatnonzero(~(v >= -tol))
        if bad.size:
            groups.add(blk.group)
            worst = max(worst, float(np.max(-v[bad])))
            al += [float(blk.alpha[min(k, blk.alpha.size - 1)]) for k in bad]
            al_w += list(-v[bad])
    return {"alpha": _thin(al, al_w, MIN_SEP_DEG / DEG, MAX_NEW) if al else [],
            "s": {k: _thin(p, w, MIN_SEP_S, MAX_NEW) for k, (p, w) in seg.items()},
            "worst": worst, "groups": sorted(groups)}


def refined(P, found: dict):
    """``P`` with the angles and fractions of ``found`` (:func:`probe`) added to its own refinement."""
    old = P.refine or {}
    alpha = sorted(set(old.get("alpha", [])) | set(found.get("alpha", [])))
    s = {k: sorted(set(v)) for k, v in old.get("s", {}).items()}
    for k, v in found.get("s", {}).items():
        s[k] = sorted(set(s.get(k, [])) | set(v))
    return build_problem(P.spec, P.base, P.basis, refine={"alpha": alpha, "s": s})
