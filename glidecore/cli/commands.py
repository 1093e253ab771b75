"""``glide`` subcommands about species and single glides: species, coefficients, simulate, kinematics, report."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .common import curve_notes, data_argument, dump, force_argument, model_of, pitch_rad, write_csv


def cmd_species(args) -> int:
    from ..species import REGISTRY

    rows = [sp.as_dict(args.data) for sp in REGISTRY.values()]
    if args.json:
        print(dump(rows))
        return 0
    print(f"{'id':<19} {'name':<44} {'alpha range (deg)':<18} {'epsilon':<10} source")
    for r in rows:
        rng = "any" if r["alpha_range_deg"] is None else "{:.4g} .. {:.4g}".format(*r["alpha_range_deg"])
        eps = "-" if r["physical"] is None else f"{r['physical']['epsilon']:.4g}"
        print(f"{r['id']:<19} {r['name']:<44} {rng:<18} {eps:<10} {r['citation']}")
    return 0


def _coefficient_table(model, step_deg: float, force: bool = False) -> dict:
    from ..io.limits import MAX_POINTS, check_size

    if np.isfinite(model.alpha_min):
        lo, hi = model.alpha_range_deg
    else:
        lo, hi = -90.0, 90.0
    check_size(f"points of the coefficient table (--step {step_deg:g} deg over {hi - lo:g} deg)",
               (hi - lo) / step_deg + 1, MAX_POINTS, bytes_each=48 * 8, force=force)
    a_deg = np.arange(lo, hi + 1e-9, step_deg)
    a_deg[-1] = min(a_deg[-1], hi)
    a = np.deg2rad(a_deg)
    cl, cd = model.derivatives(a, order=1)
    return {"alpha_deg": a_deg, "cl": cl[0], "cd": cd[0], "cl_over_cd": cl[0] / cd[0],
            "dcl_dalpha_per_rad": cl[1], "dcd_dalpha_per_rad": cd[1]}


def cmd_coefficients(args) -> int:
    from ..checks import positive

    from ..aero.fitquality import fit_quality

    sp, model = model_of(args)
    table = _coefficient_table(model, positive("--step", args.step, "deg"), args.force)
    if args.csv:
        write_csv(table)
        return 0
    summary = sp.as_dict(args.data)
    quality = fit_quality(model)
    if args.json:
        out = {"species": sp.id, "alpha_range_deg": summary["alpha_range_deg"], "fit": table,
               "fit_quality": None if quality is None else quality.as_dict()}
        for key in ("metadata", "polar", "curves"):  # a solver polar, a finite wing: which curves, what conditions
            if key in summary:
                out[key] = summary[key]
        if summary["kind"] == "spline":
            out["recipe"] = summary["recipe"]
            out["data"] = {
                "lift": {"alpha_deg": np.rad2deg(model.lift.alpha), "cl": model.lift.values},
                "drag": {"alpha_deg": np.rad2deg(model.drag.alpha), "cd": model.drag.values},
            }
        print(dump(out))
        return 0
    print(f"{sp.name} ({sp.id}): {sp.citation}")
    if summary["kind"] == "spline":
        r = summary["recipe"]
        rule = f"{r['smoothing']} (s = {quality.smoothing[0]:.3g} lift, {quality.smoothing[1]:.3g} drag)" \
            if isinstance(r["smoothing"], str) else f"{r['smoothing']:g}"
        print(f"spline degree {r['degree']}, s = {rule}, valid alpha "
              "{:.4g} .. {:.4g} deg".format(*summary["alpha_range_deg"]))
    for line in curve_notes(sp, args.data)[1]:
        print(line)
    if quality is not None:
        for line in quality.lines():
            print(line)
        for w in quality.warnings:
            print(f"warning: {w}")
    print(f"{'alpha_deg':>10} {'CL':>9} {'CD':>9} {'CL/CD':>9}")
    for a, cl, cd, r in zip(table["alpha_deg"], table["cl"], table["cd"], table["cl_over_cd"]):
        print(f"{a:10.2f} {cl:9.4f} {cd:9.4f} {r:9.4f}")
    return 0


def _scales_from_args(args, sp):
    from ..scaling import RHO_AIR, Scales

    rho = RHO_AIR if args.rho is None else args.rho
    if args.epsilon is not None or args.mass is not None or args.wing_loading is not None:
        if args.chord is None:
            raise ParameterError("--chord M is needed with --epsilon, --mass or --wing-loading")
        if args.epsilon is not None:
            return Scales(args.epsilon, args.chord)
        if args.mass is not None:
            if args.area is None:
                raise ParameterError("--area M2 is needed with --mass")
            return Scales.from_mass_area(args.mass, args.chord, args.area, rho)
        return Scales.from_wing_loading(args.wing_loading, args.chord, rho)
    return sp.physical_defaults(args.data).scales()


def cmd_simulate(args) -> int:
    import sys

    from ..simulation import MAX_STEPS, simulate
    from ..species import get_species

    sp = get_species(args.species)
    scales = _scales_from_args(args, sp) if args.physical else None
    res = simulate(sp, tuple(args.v0), pitch_rad(args.pitch), t_max=args.t_max, physical=args.physical,
                   height=args.height, scales=scales, dt=args.dt, data_dir=args.data,
                   max_steps=MAX_STEPS if args.max_steps is None else args.max_steps,
                   progress=True, force=args.force)
    if res.status == "step_limit":
        print(f"glide: warning: {res.message}", file=sys.stderr)
    if args.csv:
        write_csv(res.columns())
        return 0
    if args.json:
        print(dump(res.as_dict()))
        return 0
    u = "s" if args.physical else "rescaled"
    print(f"{sp.name}, pitch {args.pitch:g} deg, v0 = ({args.v0[0]:g}, {args.v0[1]:g}) [{res.units}]")
    print(f"stopped: {res.status}: {res.message} ({u})")
    print(f"final: x = {res.x[-1]:.6g}, z = {res.z[-1]:.6g}, vx = {res.vx[-1]:.6g}, vz = {res.vz[-1]:.6g}, "
          f"gamma = {np.rad2deg(res.gamma[-1]):.4f} deg, alpha = {np.rad2deg(res.alpha[-1]):.4f} deg")
    print("(use --csv or --json for the whole trajectory)")
    return 0


def _trial_list(text: str | None):
    if text is None:
        return None
    try:
        nums = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise ParameterError(f"--trials takes comma-separated trial numbers like 22,54; got {text!r}") from None
    if not nums:
        raise ParameterError("--trials needs at least one trial number")
    return nums


def cmd_kinematics(args) -> int:
    from ..aero.kinematics import analyse
    from ..io.datadir import relative_name, resolve_data_dir

    res = analyse(args.data, trials=_trial_list(args.trials))
    d = res.as_dict()
    bins = d["bins"]
    if args.json:
        print(dump(d))
        return 0
    if args.csv:
        cols = {k: [b[k] if b[k] is not None else float("nan") for b in bins] for k in bins[0]}
        write_csv(cols)
        return 0
    print(f"{len(res.trials)} trials: {', '.join(str(t.number) for t in res.trials)}  "
          f"({relative_name(res.path, resolve_data_dir(args.data))})")
    print(f"{'gamma bin (deg)':<16} {'n':>5} {'gamma':>7} {'CL':>7} {'+-sem':>6} {'CD':>7} {'+-sem':>6} "
          f"{'CL/CD':>7} {'+-std':>6} {'ratio':>7}")

    def f(v, w=7, p=3):
        return f"{'-':>{w}}" if v is None else f"{v:{w}.{p}f}"

    for b in bins:
        print(f"{b['lo_deg']:5.1f} - {b['hi_deg']:5.1f}    {b['n']:5d} {f(b['gamma_mean_deg'], 7, 2)} "
              f"{f(b['cl_mean'])} {f(b['cl_sem'], 6)} {f(b['cd_mean'])} {f(b['cd_sem'], 6)} "
              f"{f(b['clcd_taylor_mean'])} {f(b['clcd_taylor_std'], 6)} {f(b['clcd_ratio_of_means'])}")
    print("CL/CD: second-order Taylor estimate (mean +- std); ratio: ratio of the bin means")
    return 0


def cmd_report(args) -> int:
    from ..report import build_reports

    if args.jobs < 1:
        raise ParameterError(f"--jobs must be >= 1, got {args.jobs}")
    error = args.digitisation_error if args.digitisation_error_absolute is None else args.digitisation_error_absolute
    species = [*args.species, *(args.species_option or [])] or None  # positional and --species together
    paths = build_reports(args.out, data_dir=args.data, species=species, jobs=args.jobs,
                          use_cache=not args.no_cache, digitisation_error=error)
    for p in paths:
        print(p)
    return 0


def add_parsers(sub) -> None:
    """Register the species and single-glide subcommands on the ``glide`` parser."""
    s = sub.add_parser("species", help="list the registered species",
                       description="List the registered species: sources, data files (relative to the data "
                                   "folder), valid angle-of-attack range and physical sizes (epsilon, chord).")
    data_argument(s)
    s.add_argument("--json", action="store_true", help="machine-readable output: a list of species summaries")
    s.set_defaults(func=cmd_species)

    s = sub.add_parser("coefficients", help="fitted CL, CD of a species",
                       description="Print the fitted lift and drag coefficients of SPECIES on a grid of angles "
                                   "of attack over its valid range. Derivatives are per radian.")
    s.add_argument("species", metavar="SPECIES")
    data_argument(s)
    g = s.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true", help="fit on the grid, the data points and the recipe as JSON")
    g.add_argument("--csv", action="store_true",
                   help="CSV columns alpha_deg,cl,cd,cl_over_cd,dcl_dalpha_per_rad,dcd_dalpha_per_rad")
    s.add_argument("--step", type=float, default=1.0, metavar="DEG", help="grid spacing in degrees (default 1)")
    force_argument(s)
    s.set_defaults(func=cmd_coefficients)

    s = sub.add_parser("simulate", help="integrate one glide",
                       description="Integrate one glide (adaptive Dormand-Prince, rtol 1e-10, atol 1e-12) until "
                                   "the angle of attack leaves the data range, the time limit, or (with --height) "
                                   "the ground. Rescaled units unless --physical. A progress bar appears on "
                                   "stderr for long integrations; --max-steps bounds them.\n\nJSON: {species, "
                                   "units, status, message, n, t, x, z, vx, vz, gamma_deg, alpha_deg}.")
    s.add_argument("species", metavar="SPECIES")
    data_argument(s)
    s.add_argument("--pitch", type=float, required=True, metavar="DEG", help="pitch angle theta in degrees")
    s.add_argument("--v0", type=float, nargs=2, required=True, metavar=("VX", "VZ"),
                   help="initial velocity (rescaled, or m/s with --physical); VZ < 0 is descending")
    s.add_argument("--t-max", type=float, default=None, metavar="T",
                   help="time limit (default rescaled t = 30, as in the paper; seconds with --physical)")
    s.add_argument("--max-steps", type=int, default=None, metavar="N",
                   help="stop after N integrator steps (default 50000, about 10 s; a glide to t = 30 takes hundreds; "
                        "more than 1,000,000 needs --force)")
    force_argument(s)
    s.add_argument("--physical", action="store_true",
                   help="SI units: v0 in m/s, --height in m, output in s and m (uses the species' epsilon and "
                        "chord unless --epsilon/--mass/--wing-loading and --chord are given)")
    s.add_argument("--height", type=float, default=None, metavar="H",
                   help="launch height (m with --physical, else rescaled); stops at the ground z = 0")
    s.add_argument("--epsilon", type=float, default=None, help="glide scaling parameter epsilon (with --chord)")
    s.add_argument("--mass", type=float, default=None, metavar="KG", help="mass in kg (with --chord, --area)")
    s.add_argument("--area", type=float, default=None, metavar="M2", help="projected area in m^2")
    s.add_argument("--chord", type=float, default=None, metavar="M", help="chord in m")
    s.add_argument("--wing-loading", type=float, default=None, metavar="N_M2", help="wing loading in N/m^2")
    s.add_argument("--rho", type=float, default=None, metavar="KG_M3", help="air density (default 1.204)")
    s.add_argument("--dt", type=float, default=None, help="output spacing (default: the integrator's steps)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--csv", action="store_true", help="CSV columns t,x,z,vx,vz,gamma_deg,alpha_deg with a header")
    g.add_argument("--json", action="store_true", help="the whole glide as JSON (keys in the description)")
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("kinematics", help="coefficients from filmed squirrel glides",
                       description="Derive CL and CD from the filmed glides of Bahlman et al. (2013) (paper SI "
                                   "section 4): select trials by start and end position, differentiate positions "
                                   "with 81-point moving linear fits, apply the force balance with pitch 0, and "
                                   "bin by glide angle (10-44 deg, 2 deg bins). Prints the trials and the bin "
                                   "table: n, mean glide angle (deg), CL and CD mean/std/sem, CL/CD by the "
                                   "second-order Taylor estimate (mean, std) and the ratio of the means.")
    data_argument(s)
    s.add_argument("--trials", default=None, metavar="N,...",
                   help="use exactly these trial numbers (default: the recipe's selection of 15 trials)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true",
                   help='{"trials": [...], "bins": [{"lo_deg", "hi_deg", "n", "gamma_mean_deg", "cl_mean", ...}]}')
    g.add_argument("--csv", action="store_true", help="the bin table as CSV (empty statistics are nan)")
    s.set_defaults(func=cmd_kinematics)

    import os

    s = sub.add_parser("report", help="write the HTML reports",
                       description="Write one self-contained HTML page per species into --out: summary, "
                                   "coefficients, bifurcation diagram, an interactive pitch slider (VPD, "
                                   "equilibria and basin fractions at every pitch), VPDs at the paper's "
                                   "pitches, periodic orbits, the python-control check and a transfer function, "
                                   "the FMUs (written into --out/SPECIES/) with their scenarios' results, physical "
                                   "units and provenance; and index.html and species.json. Page data are cached "
                                   "by content (glide version and code, species recipe, data files, scenarios) "
                                   "in $GLIDE_CACHE/reports or ~/.cache/glide/reports, so a rerun with nothing "
                                   "changed only renders. Each file is written to a temporary name and renamed "
                                   "into place. A species that fails is listed on the index with its error, the "
                                   "others are written, and the exit status is 2 (failures listed on stderr).")
    data_argument(s)
    s.add_argument("species", nargs="*", metavar="SPECIES",
                   help="only these species (ids or species files; default: every registered species)")
    s.add_argument("--out", default="reports", metavar="DIR", help="output folder (default reports/)")
    s.add_argument("--species", nargs="*", default=None, metavar="SPECIES", dest="species_option",
                   action="extend", help="the same as the positional SPECIES (kept for older scripts)")
    s.add_argument("--jobs", type=int, default=min(4, os.cpu_count() or 1), metavar="N",
                   help="species computed in parallel processes (default: the number of cores, at most 4)")
    s.add_argument("--no-cache", action="store_true", help="recompute every page (the cache is refreshed)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--digitisation-error", type=float, default=None, metavar="FRACTION",
                   help="the digitisation check of species fitted to digitised points: noise sd as a fraction of "
                        "each point's magnitude (default: the species file's [uncertainty], else 0.02)")
    g.add_argument("--digitisation-error-absolute", type=float, nargs=2, default=None, metavar=("CL", "CD"),
                   help="the same as absolute noise sd of CL and of CD")
    s.set_defaults(func=cmd_report)
