"""12. The cost of a Reynolds-number-dependent analysis against the fixed-curve one, measured in the same run.

The SD7003 family of the tests (XFLR5 polars at Re 6e4, 1e5, 2e5; ``tests/data/solver_polars/family``) at
Re* 7e4 and 1e5, against its member at Re 1e5 analysed as one pair of curves (today's model):

* equilibria at 61 pitches (-6 to 8 deg): :func:`glidecore.analysis.reynolds.reynolds_equilibria` against
  :func:`glidecore.analysis.equilibria.equilibria`, one call per pitch; accuracy: the largest residual of the
  right-hand side at the equilibria found;
* the bifurcation diagram (folds and Hopf points): :func:`glidecore.analysis.reynolds_bifurcation.
  reynolds_bifurcation` (801 angles) against :func:`glidecore.analysis.bifurcation.critical_points` (8001
  angles per interval, and the Hopf points' Lyapunov coefficients), on a new system each repeat (no memo).

The ratio is Re-dependent time / fixed-curve time (the price of the speed equation), best of ``repeats``,
each repeat on freshly fitted curves (no cache carried over, on either side).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

FAMILY = Path(__file__).resolve().parents[1] / "tests" / "data" / "solver_polars" / "family"


def bench_reynolds(repeats: int = 3, n_pitch: int = 61) -> dict:
    import logging

    from glidecore.analysis.bifurcation import critical_points
    from glidecore.analysis.equilibria import equilibria
    from glidecore.analysis.reynolds import family_of, reynolds_equilibria, rhs
    from glidecore.analysis.reynolds_bifurcation import reynolds_bifurcation
    from glidecore.runtime.system import GlideSystem

    logging.getLogger("glidecore").setLevel(logging.ERROR)  # the family's not-unique-speed notes
    fam = family_of(FAMILY)
    pitches = np.deg2rad(np.linspace(-6.0, 8.0, n_pitch))
    idx = list(fam.reynolds).index(1e5)

    def fresh():  # the member refitted from its file: no cache of a model (branch intervals, critical points)
        return family_of(FAMILY).models[idx]  # carries over between repeats

    t_fix, t_bf = float("inf"), float("inf")
    for _ in range(repeats):
        m = fresh()
        t0 = time.perf_counter()
        fixed = [e for p in pitches for e in equilibria(m, p)]
        t_fix = min(t_fix, time.perf_counter() - t0)
        m = fresh()
        t0 = time.perf_counter()
        diag = critical_points(GlideSystem(m))
        t_bf = min(t_bf, time.perf_counter() - t0)
    res_fix = max((e.as_dict()["residual"] for e in fixed), default=0.0)
    rows = []
    for re_star in (7e4, 1e5):
        t_re = t_rb = float("inf")
        for _ in range(repeats):  # a fresh family each repeat: its shared speed grid is built inside the timing
            f = family_of(FAMILY)
            t0 = time.perf_counter()
            eqs = [e for p in pitches for e in reynolds_equilibria(f, p, re_star)]
            t_re = min(t_re, time.perf_counter() - t0)
            f = family_of(FAMILY)
            t0 = time.perf_counter()
            rd = reynolds_bifurcation(f, re_star)
            t_rb = min(t_rb, time.perf_counter() - t0)
        res = max((e.residual for e in eqs), default=0.0)
        for e in eqs[:5]:  # the residual the result states is the right-hand side's
            g, v, th = np.deg2rad(e.gamma_deg), e.v, np.deg2rad(e.pitch_deg)
            assert np.max(np.abs(rhs(g, v, th, fam, re_star))) <= max(e.residual, 1e-15) * 10
        rows.append({"re_star": re_star, "equilibria_s": t_re, "n_equilibria": len(eqs), "residual_max": res,
                     "bifurcation_s": t_rb, "folds": len(rd.folds), "hopf": len(rd.hopf),
                     "equilibria_ratio": t_re / t_fix, "bifurcation_ratio": t_rb / t_bf})
        print(f"   Re* {re_star:g}: equilibria at {n_pitch} pitches {t_re:.3f} s vs fixed {t_fix:.3f} s "
              f"({t_re / t_fix:.1f}x; {len(eqs)} vs {len(fixed)} equilibria, residual <= {res:.1e} vs {res_fix:.1e}); bifurcation "
              f"{t_rb:.3f} s vs fixed {t_bf:.3f} s ({t_rb / t_bf:.1f}x; {len(rd.folds)} fold(s), {len(rd.hopf)} "
              f"Hopf vs {len(diag.folds)}, {len(diag.hopf)})", flush=True)
    return {"fixed_equilibria_s": t_fix, "fixed_n_equilibria": len(fixed), "fixed_residual_max": res_fix,
            "fixed_bifurcation_s": t_bf, "rows": rows}
