"""``glide sweep``: a parameter sweep described by a TOML file, results in a folder of Parquet files."""

from __future__ import annotations

from .common import dump, executor_arguments, executor_of


def cmd_sweep(args) -> int:
    from ..analysis.sweep import load_sweep, open_sweep, run_sweep

    spec = load_sweep(args.file)
    r = run_sweep(spec, args.out, executor_of(args), args.workers, args.scheduler, progress=not args.json)
    if args.json:
        print(dump(r))
        return 0
    df = open_sweep(args.out)
    print(f"{r['tasks']} tasks ({r['computed']} computed, {r['reused']} already in {r['out']}), {len(df)} rows"
          + (f"; {r['failed']} failed (see the error column)" if r["failed"] else ""))
    print(f"open it with: glidecore.analysis.sweep.open_sweep({r['out']!r})  (a pandas DataFrame; .to_xarray())")
    return 0


def add_parsers(sub) -> None:
    s = sub.add_parser("sweep", help="a parameter sweep (species, pitch, launches, coefficient transforms) on Dask",
                       description="Compute a grid described by a TOML sweep file: species, pitch_deg, cl_scale, "
                                   "cd_scale, alpha_shift_deg, launch velocities and a user transform "
                                   "(file.py:function, values), with the outputs equilibria, basins, critical "
                                   "(folds and Hopf points) and launch (README: Sweeps). One Parquet file per "
                                   "species and transform is written into --out as it completes; a rerun computes "
                                   "only what is missing. Runs on a local Dask cluster unless --serial."
                                   "\n\nJSON: {out, tasks, computed, reused, failed}.")
    s.add_argument("file", metavar="SWEEP.toml")
    s.add_argument("--out", default="sweep", metavar="DIR", help="results folder (default sweep/)")
    executor_arguments(s)
    s.set_defaults(func=cmd_sweep)
