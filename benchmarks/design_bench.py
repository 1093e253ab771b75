"""The planted design problems (:mod:`glidecore.design.planted`): how often ``glide design`` finds a design
that glide's analysis verifies, that it never calls a solvable design infeasible, and the time per design.

Each problem is run through the whole solve-write-verify pipeline of ``glide design``
(:func:`glidecore.design.run.run_design`, serially, without robustness, FMUs, switch and report): a
success is status 'met', i.e. glide's analysis of the *written* species meets every target and limit.
Run: ``python -m benchmarks.run --only design`` (or ``python -m benchmarks.design_bench [--quick]``).
"""

from __future__ import annotations

import argparse
import json
import time


def bench_design(n: int = 42, quick: bool = False, progress: bool = True) -> dict:
    from glidecore.design.planted import problems
    from glidecore.design.run import run_design
    from glidecore.design.spec import parse_design

    t0 = time.perf_counter()
    ps = problems(8 if quick else n)
    made = time.perf_counter() - t0
    rows = []
    for p in ps:
        spec = parse_design(p.text, p.name)
        t = time.perf_counter()
        res = run_design(spec, None, "serial", skip=("robustness", "fmu", "switch", "report"))
        sec = time.perf_counter() - t
        rows.append({"name": p.name, "species": p.species, "kinds": list(p.kinds), "usage": p.usage,
                     "status": res.status, "seconds": sec,
                     "refinement_rounds": res.solver.get("refinement_rounds", 0),
                     "homotopy": res.solver.get("homotopy", False),
                     "chosen_start": res.solver.get("chosen_start"),
                     "from_the_elastic_point": "from the elastic point" in res.solver.get("solver_message", ""),
                     "from_the_inner_box": "from the inner box" in res.solver.get("solver_message", ""),
                     "message": res.message[:300]})
        if progress:
            print(f"{p.name}: {res.status} in {sec:.1f} s", flush=True)
    met = [r for r in rows if r["status"] == "met"]
    secs = sorted(r["seconds"] for r in rows)
    kinds = sorted({k for r in rows for k in r["kinds"]})
    return {"problems": len(rows), "species": sorted({r["species"] for r in rows}), "met": len(met),
            "success_rate": len(met) / len(rows) if rows else float("nan"),
            "said_infeasible": sum(r["status"] == "infeasible" for r in rows),
            "not_found": sum(r["status"] == "not found" for r in rows),
            "not_met": sum(r["status"] == "not met" for r in rows),
            "per_kind": {k: [sum(r["status"] == "met" for r in rows if k in r["kinds"]),
                             sum(k in r["kinds"] for r in rows)] for k in kinds},
            "seconds_median": secs[len(secs) // 2] if secs else float("nan"),
            "seconds_mean": sum(secs) / len(secs) if secs else float("nan"),
            "seconds_max": secs[-1] if secs else float("nan"), "seconds_making_problems": made,
            "usage_range": [min(min(r["usage"].values()) for r in rows), max(max(r["usage"].values()) for r in rows)]
            if rows else None,
            "refined": sum(r["refinement_rounds"] > 0 for r in rows),
            # what each strategy rescued: a met design that needed it (without it, that start was rejected, or
            # no start was feasible)
            "met_after_refinement": sum(r["refinement_rounds"] > 0 and r["status"] == "met" for r in rows),
            "met_by_the_homotopy": sum(r["chosen_start"] == -1 and r["status"] == "met" for r in rows),
            "met_from_the_elastic_point": sum(r["from_the_elastic_point"] and r["status"] == "met" for r in rows),
            # met, where the chosen start's inner-box phase (least squares within the limits as sufficient
            # bounds on the coefficients) found no feasible point and the start went on from its start point
            "met_without_an_inner_box_point": sum(not r["from_the_inner_box"] and r["status"] == "met"
                                                  for r in rows),
            "rows": rows}


def report(res: dict) -> None:
    print(f"planted designs: {res['met']} of {res['problems']} met ({100 * res['success_rate']:.1f} %) over "
          f"{len(res['species'])} species; said infeasible: {res['said_infeasible']}; not found: {res['not_found']}; "
          f"not met: {res['not_met']}; refined: {res['refined']}")
    print(f"  per kind (met / problems): {res['per_kind']}")
    print(f"  met after refinement rounds: {res['met_after_refinement']}; by the homotopy in the limits: "
          f"{res['met_by_the_homotopy']}; by SLSQP from the elastic point: {res['met_from_the_elastic_point']}; "
          f"without an inner-box point: {res['met_without_an_inner_box_point']}")
    print(f"  seconds per design: median {res['seconds_median']:.1f}, mean {res['seconds_mean']:.1f}, "
          f"max {res['seconds_max']:.1f}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.design_bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="8 problems instead of 42")
    p.add_argument("--out", default=None, help="also write the numbers as JSON here")
    args = p.parse_args(argv)
    res = bench_design(quick=args.quick)
    report(res)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
