"""Benchmarks of the dynamics analysis against plain baselines measured in the same run.

Run: ``make bench`` (or ``python -m benchmarks.run [--quick]``). Prints ratios (baseline time / glidecore
time) and the accuracy of both, and writes benchmarks/results.json. Timings on a shared machine are noisy;
the ratios, measured back to back, are what to compare.

1. Bifurcation diagram, all species: glidecore's exact branch with folds and Hopf points
   (:func:`glidecore.analysis.bifurcation.critical_points`) against the paper's grid method (4000 pitches x 1000 glide
   angles, Newton from every sign change; :func:`benchmarks.baselines.grid_newton_branch`). Accuracy: the
   pitch error of each fold and Hopf point against the exact ones (whose own residuals |Delta|, |tau| are
   also reported).
2. Periodic-orbit branches (kinematic squirrel from -0.76 deg, sugar glider): pseudo-arclength shooting
   (:func:`glidecore.analysis.orbits.continue_orbits`) against backward-time integration from near the focus at every
   pitch of the branch until successive returns agree to 1e-9. Accuracy: the return error of each method's
   orbit under an independent integrator (LSODA, rtol 1e-12).
3. FMU co-simulation steps: the glide FMUs (FMI 2 and FMI 3 CS) in fmpy at h = 0.01 s against
   glidecore.simulate of the same glide and a trivial FMU of the same builder (:mod:`benchmarks.fmu_bench`).
4.-6. Velocity polar diagrams, equilibria at 4000 pitches, all figures (:mod:`benchmarks.vpd_bench`).
7. The species reports, cold and warm, serial against parallel, and the slider's batched basins
   (:mod:`benchmarks.report_bench`).
8. Native FMU steps: the native FMUs in fmpy and in a C master against the Python FMU and glidecore.simulate
   (:mod:`benchmarks.native_bench`); and a species' native FMU build with the shared binary, cold and warm,
   against the per-species build of before.
9. The kinematic squirrel's bootstrap, serial against a 2-worker Dask cluster (:mod:`benchmarks.uncertainty_bench`).
10. The compiled kernels against the Python loops they replace: a pitch history, orbit branches, the slider's
    basins, a velocity polar diagram per species (:mod:`benchmarks.kernels_bench`).
11. The planted design problems: how often ``glide design`` finds a design glide's analysis verifies, that it
    never calls a solvable one infeasible, and the seconds per design (:mod:`benchmarks.design_bench`).
12. A Reynolds-number-dependent analysis (equilibria, bifurcation diagram of a polar family) against the
    fixed-curve one of its member (:mod:`benchmarks.reynolds_bench`).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from glidecore.analysis.bifurcation import critical_points
from glidecore.analysis.equilibria import stability
from glidecore.runtime.system import cartesian_rhs
from glidecore.analysis.orbits import continue_orbits
from glidecore.species import get_species

from .baselines import backward_orbit, grid_newton_branch

CASES_VPD = (("snake", 5.0), ("squirrel", 0.0), ("sugar_glider", 10.0), ("chukar", 13.0))
CASES_QUICK = (("snake", 5.0),)
SPECIES = ("squirrel", "snake", "chukar", "sugar_glider", "dragonfly", "flying_fish", "kinematic_squirrel",
           "squirrel_trial_22", "squirrel_trial_54")


def _nearest_error(found, exact):
    """Max over exact points of the distance to the nearest found one (deg); inf if one is missed."""
    if not exact:
        return 0.0
    if not found:
        return float("inf")
    return float(max(min(abs(f - e) for f in found) for e in exact))


def _spurious(found, exact, tol_deg):
    """Found points farther than ``tol_deg`` from every exact one (e.g. branch edges taken for folds)."""
    return int(sum(all(abs(f - e) > tol_deg for e in exact) for f in found))


def bench_bifurcation(n_pitch=4000, n_gamma=1000):
    rows = []
    t_exact = t_base = 0.0
    for sid in SPECIES:
        c = get_species(sid).coefficients()
        t0 = time.perf_counter()
        bd = critical_points(c)
        t1 = time.perf_counter()
        base = grid_newton_branch(c, n_pitch, n_gamma)
        t2 = time.perf_counter()
        t_exact += t1 - t0
        t_base += t2 - t1
        in_window = lambda p: abs(np.rad2deg(p)) <= 45.0  # noqa: E731  (the baseline's pitch window)
        ex_f = [float(np.rad2deg(f.pitch)) for f in bd.folds if in_window(f.pitch)]
        ex_h = [float(np.rad2deg(h.pitch)) for h in bd.hopf if in_window(h.pitch)]
        rows.append({
            "species": sid, "exact_s": t1 - t0, "baseline_s": t2 - t1,
            "folds_deg": ex_f, "hopf_deg": ex_h,
            "exact_max_abs_delta_at_folds": max([abs(float(stability(c, f.alpha)["delta"])) for f in bd.folds],
                                                default=0.0),
            "exact_max_abs_tau_at_hopf": max([abs(float(stability(c, h.alpha)["tau"])) for h in bd.hopf],
                                             default=0.0),
            "baseline_fold_error_deg": _nearest_error(list(np.rad2deg(base["folds"])), ex_f),
            "baseline_hopf_error_deg": _nearest_error(list(np.rad2deg(base["hopf"])), ex_h),
            "baseline_spurious_folds": _spurious(list(np.rad2deg(base["folds"])), ex_f, 4 * 90.0 / n_pitch),
        })
        print(f"  {sid:<20} exact {t1 - t0:7.3f} s   baseline {t2 - t1:7.2f} s   baseline errors: fold "
              f"{rows[-1]['baseline_fold_error_deg']:.1e} deg, Hopf {rows[-1]['baseline_hopf_error_deg']:.1e} deg, "
              f"{rows[-1]['baseline_spurious_folds']} spurious folds (edges)",
              flush=True)
    return {"ratio": t_base / t_exact, "exact_s": t_exact, "baseline_s": t_base, "rows": rows,
            "grid": [n_pitch, n_gamma]}


def _return_error(c, pitch, x0, T):
    sol = solve_ivp(lambda t, y: cartesian_rhs(y[0], y[1], pitch, c, outside="extend"), (0, T), x0,
                    method="LSODA", rtol=1e-12, atol=1e-13)
    return float(np.hypot(*(sol.y[:, -1] - x0)))


def bench_orbits(cases=(("kinematic_squirrel", 0), ("sugar_glider", 0)), max_orbits=None):
    out = []
    for sid, k in cases:
        c = get_species(sid).coefficients()
        h = sorted(critical_points(c).hopf, key=lambda q: q.pitch)[k]
        t0 = time.perf_counter()
        br = continue_orbits(c, h)
        t1 = time.perf_counter()
        orbits = br.orbits[:max_orbits] if max_orbits else br.orbits
        t_cont = (t1 - t0) * len(orbits) / len(br.orbits)
        base_err, cont_err, t_base, n_conv, per_orbit = [], [], 0.0, 0, []
        for o in orbits:
            tb = time.perf_counter()
            T, gmin, gmax, t_int, conv, x_b = backward_orbit(c, o.alpha_e, o.period)
            dt = time.perf_counter() - tb
            t_base += dt
            per_orbit.append({"pitch_deg": float(np.rad2deg(o.pitch)), "baseline_s": dt,
                              "baseline_periods_integrated": float(t_int / o.period), "converged": bool(conv),
                              # against the continued orbit (which closes to 1e-10 independently)
                              "baseline_period_error": float(abs(T - o.period)) if conv else None,
                              "baseline_gamma_max_error_deg": float(np.rad2deg(abs(gmax - o.gamma_max)))
                              if conv else None})
            n_conv += conv
            if conv:
                base_err.append(_return_error(c, o.pitch, x_b, T))
            cont_err.append(_return_error(c, o.pitch, o.x0, o.period))
        row = {"species": sid, "hopf_pitch_deg": float(np.rad2deg(h.pitch)), "n_orbits": len(orbits),
               "continuation_s": t_cont, "baseline_s": t_base, "ratio": t_base / t_cont,
               "baseline_converged": n_conv, "per_orbit": per_orbit,
               "continuation_s_per_orbit": t_cont / len(orbits),
               "continuation_max_return_error": max(cont_err), "baseline_max_return_error": max(base_err or [np.nan])}
        out.append(row)
        print(f"  {sid:<20} {len(orbits)} orbits: continuation {t_cont:6.2f} s, backward integration "
              f"{t_base:7.2f} s ({n_conv} converged); return errors {row['continuation_max_return_error']:.1e} vs "
              f"{row['baseline_max_return_error']:.1e}", flush=True)
        for q in per_orbit:
            err = ("not converged" if not q["converged"] else
                   f"period error {q['baseline_period_error']:.1e}, gamma_max error "
                   f"{q['baseline_gamma_max_error_deg']:.1e} deg")
            print(f"     pitch {q['pitch_deg']:8.4f} deg: backward {q['baseline_s']:6.2f} s over "
                  f"{q['baseline_periods_integrated']:7.0f} periods ({err}) vs {t_cont / len(orbits):5.2f} s per "
                  "continued orbit", flush=True)
    tc = sum(r["continuation_s"] for r in out)
    tb = sum(r["baseline_s"] for r in out)
    return {"ratio": tb / tc, "continuation_s": tc, "baseline_s": tb, "rows": out}


ALL = ("bifurcation", "orbits", "fmu", "vpd", "equilibria", "figures", "reports", "native", "uncertainty", "kernels",
       "design", "reynolds")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.run", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="smaller baseline grid (400 x 100) and 3 orbits per branch")
    p.add_argument("--out", default=str(Path(__file__).with_name("results.json")), help="where to write JSON")
    p.add_argument("--only", nargs="*", choices=ALL, default=None,
                   help="run only these benchmarks (default: all)")
    args = p.parse_args(argv)
    only = set(args.only or ALL)
    results = {}
    if "bifurcation" in only:
        print("1. bifurcation diagram: exact branch vs 4000 x 1000 grid + Newton" if not args.quick else
              "1. bifurcation diagram (quick: 400 x 100 grid)")
        bif = results["bifurcation"] = bench_bifurcation(*((400, 100) if args.quick else (4000, 1000)))
        print(f"   ratio baseline/exact = {bif['ratio']:.0f}x  (aim >= 100x)")
    if "orbits" in only:
        print("2. periodic-orbit branches: continuation vs backward integration per pitch")
        orb = results["orbits"] = bench_orbits(max_orbits=3 if args.quick else None)
        print(f"   ratio backward/continuation = {orb['ratio']:.1f}x  (aim >= 50x)")
    if "fmu" in only:
        from .fmu_bench import bench_fmu, report

        print("3. FMU co-simulation steps (fmpy) vs glidecore.simulate and fmpy's bare per-step cost")
        results["fmu"] = bench_fmu(repeats=2 if args.quick else 5)
        report(results["fmu"])
    from .vpd_bench import bench_equilibria, bench_figures, bench_vpd

    if "vpd" in only:
        print("4. velocity polar diagram trajectories: vectorised DOP853 vs a solve_ivp loop per launch", flush=True)
        results["vpd"] = bench_vpd(CASES_QUICK if args.quick else CASES_VPD)
    if "equilibria" in only:
        print("5. equilibria at 4000 pitches: vectorised vs the grid sweep and vs equilibria() per pitch", flush=True)
        results["equilibria"] = bench_equilibria(*((4000, 100) if args.quick else (4000, 1000)))
    if "figures" in only and not args.quick:
        print("6. all figures", flush=True)
        results["figures"] = bench_figures()
    if "reports" in only:
        from .report_bench import bench_reports

        print("7. species reports: every species from a cold cache and warm; serial vs parallel", flush=True)
        results["reports"] = bench_reports(full=not args.quick)
    if "native" in only:
        from .native_bench import bench_native

        print("8. native FMU steps: fmpy and a C master vs the Python FMU and glidecore.simulate", flush=True)
        results["native"] = bench_native(repeats=2 if args.quick else 5)
        from .native_bench import bench_native_build

        print("8b. native FMU builds: the shared binary (cold: compiled; warm: cached) vs the per-species build",
              flush=True)
        results["native"]["build"] = bench_native_build(repeats=2 if args.quick else 5)
    if "uncertainty" in only:
        from .uncertainty_bench import bench_uncertainty

        print("9. bootstrap of the kinematic squirrel: serial vs a 2-worker local Dask cluster", flush=True)
        results["uncertainty"] = bench_uncertainty(100 if args.quick else 1000)
    if "kernels" in only:
        from .kernels_bench import bench_kernels

        print("10. compiled kernels vs the Python loops: a pitch history, orbit branches, the slider's basins, VPDs",
              flush=True)
        results["kernels"] = bench_kernels(quick=args.quick)
    if "design" in only:
        from .design_bench import bench_design, report as report_design

        print("11. planted design problems: found and verified, never called infeasible, seconds per design",
              flush=True)
        results["design"] = bench_design(quick=args.quick, progress=False)
        report_design(results["design"])
    if "reynolds" in only:
        from .reynolds_bench import bench_reynolds

        print("12. Reynolds family: equilibria and bifurcation diagram vs the fixed-curve ones of its member", flush=True)
        results["reynolds"] = bench_reynolds(repeats=1 if args.quick else 3)
    Path(args.out).write_text(json.dumps(results, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
