"""A benchmark of the design solver (not a test): ``python -m glidecore.design.bench [--quick] [--out FILE]``.

1. The three-target example ``squirrel_switch`` (a stable node, a stable focus, a hysteresis window) from
   one start, serially on one core (BLAS on one thread): seconds, iterations, evaluations (aim: under 10 s).
2. The evaluations per second of the constraint functions alone: every row's values (and with the Jacobian)
   at the start point and at the solution.
3. A 16-start design on a local Dask cluster of 1 and of 2 workers: wall-clock seconds and the speed-up
   (``--quick``: 4 starts).

Prints one line per number and, with ``--out``, writes them as JSON.
"""

from __future__ import annotations

import argparse
import time

from ..io.jsonfile import dumps


def _rate(P, x, jac: bool, seconds: float = 1.0) -> float:
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        P.constraints(x, jac=jac)
        n += 1
    return n / (time.perf_counter() - t0)


def run(quick: bool = False) -> dict:
    from .solve import one_thread, prepare, solve, solve_start
    from .spec import example

    spec = example("squirrel_switch")
    out = {"design": spec.name, "targets": len(spec.targets)}
    P = prepare(spec)
    out["variables"] = P.size
    with one_thread():
        solve_start(P, 0, 0)  # warm-up (imports, caches)
        P.evaluations = 0
        t0 = time.perf_counter()
        r = solve_start(P, 0, 0)
        out["one_start_seconds"] = time.perf_counter() - t0
        out["one_start_iterations"] = r.iterations
        out["one_start_evaluations"] = r.evaluations
        out["one_start_feasible"] = bool(r.feasible)
        out["rows"] = sum(b.rows for b in P.blocks) + sum(b.rows for b in P.linear)
        x0 = P.guess()
        out["evaluations_per_second_values"] = _rate(P, x0, False)
        out["evaluations_per_second_with_jacobian"] = _rate(P, x0, True)
        out["evaluations_per_second_with_jacobian_at_solution"] = _rate(P, r.x, True)
        out["solver_evaluations_per_second"] = r.evaluations / out["one_start_seconds"]
    n = 4 if quick else 16
    for workers in (1, 2):
        t0 = time.perf_counter()
        sol = solve(spec, P, executor="dask", workers=workers, starts=n)
        out[f"starts_{n}_dask_{workers}_workers_seconds"] = time.perf_counter() - t0
        out[f"starts_{n}_dask_{workers}_workers_start_seconds"] = sum(s.seconds for s in sol.starts)
        out[f"starts_{n}_feasible"] = sum(s.feasible for s in sol.starts)
    out[f"starts_{n}_speedup_2_over_1"] = (out[f"starts_{n}_dask_1_workers_seconds"]
                                           / out[f"starts_{n}_dask_2_workers_seconds"])
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m glidecore.design.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="4 starts on Dask instead of 16")
    p.add_argument("--out", default=None, help="also write the numbers as JSON here")
    args = p.parse_args(argv)
    res = run(args.quick)
    for k, v in res.items():
        print(f"{k}: {v:.4g}" if isinstance(v, float) else f"{k}: {v}")
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(dumps(res, indent=1, nonfinite="keep"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
