"""``glide uncertainty``: bootstrap the kinematic squirrel's bifurcation structure over its filmed glides."""

from __future__ import annotations

from .common import data_argument, dump

JSON_KEYS = ("JSON: {species, seed, trials, executor, seconds, summary: {resamples, succeeded, failed, failures, "
             "hopf_between_-2_and_0_deg, unstable_orbit_near_0, unstable_orbit_near_0_reference, hopf_count, "
             "fold_count, stable_gamma_at_0_deg, stable_gamma_at_6_deg}, features: [{feature, pitch_deg, gamma_deg, "
             "frequency, n, pitch_interval_deg, gamma_interval_deg, subcritical_reference, subcritical_fraction}], "
             "bands: {alpha_deg, cl, cd, cl_over_cd: {p5, p50, p95, std}}, sem_comparison: {bins, median_ratio_cl, "
             "median_ratio_cd}, resamples: [{trials, error, folds_deg, hopf_deg}]}. Angles in degrees; frequencies "
             "are fractions of the resamples that succeeded; intervals are 5-95 % percentiles.")


def cmd_uncertainty(args) -> int:
    from ..analysis.uncertainty import bootstrap_kinematic
    from ..errors import ParameterError
    from ..io.output import output_folder, write_atomic

    if args.species != "kinematic_squirrel":
        raise ParameterError(f"the bootstrap resamples filmed trials: only kinematic_squirrel has them, got "
                             f"{args.species!r} (the digitisation check of the wind-tunnel species is not written "
                             "yet; README: Uncertainty)")
    executor = "serial" if args.serial else "dask"
    r = bootstrap_kinematic(args.resamples, args.seed, executor, args.workers, args.scheduler, args.data,
                            progress=not args.json)
    d = r.as_dict()
    if args.out:
        out = output_folder(args.out)
        path = write_atomic(out / "uncertainty_kinematic_squirrel.json", dump(d))
        if not args.json:
            print(f"wrote {path}")
    if args.json:
        print(dump(d))
        return 0
    s = d["summary"]
    print(f"kinematic squirrel: {s['resamples']} bootstrap resamples of the {len(d['trials'])} filmed trials "
          f"(seed {d['seed']}, {d['executor']}, {d['seconds']:.1f} s); {s['failed']} failed")
    for f in d["features"]:
        iv = f.get("pitch_interval_deg")
        extra = f", pitch 5-95 % {iv[0]:.2f} to {iv[1]:.2f} deg" if iv else ""
        if f["feature"] == "Hopf":
            extra += f", subcritical in {100 * f['subcritical_fraction']:.0f} % (paper's fit: " \
                     f"{'sub' if f['subcritical_reference'] else 'super'}critical)"
        print(f"  {f['feature']} point at {f['pitch_deg']:.3f} deg: in {100 * f['frequency']:.0f} % of resamples "
              f"(within 1 deg){extra}")
    print(f"  a Hopf point between -2 and 0 deg: {100 * s['hopf_between_-2_and_0_deg']:.0f} %")
    print(f"  the unstable periodic orbit near pitch 0 (Hopf theory): {100 * s['unstable_orbit_near_0']:.0f} % "
          f"(paper's fit: {'yes' if s['unstable_orbit_near_0_reference'] else 'no'})")
    for p in ("0", "6"):
        g = s[f"stable_gamma_at_{p}_deg"]
        iv = g["interval_deg"]
        print(f"  a stable glide at pitch {p} deg in {100 * g['frequency']:.0f} %"
              + (f", glide angle 5-95 % {iv[0]:.2f} to {iv[1]:.2f} deg" if iv else ""))
    c = d["sem_comparison"]
    print(f"  bootstrap spread of CL, CD vs the per-bin s.e.m.: median ratio {c['median_ratio_cl']:.2f} (CL), "
          f"{c['median_ratio_cd']:.2f} (CD)")
    return 0


def add_parsers(sub) -> None:
    s = sub.add_parser("uncertainty", help="bootstrap the kinematic squirrel's bifurcations (Dask)",
                       description="Resample the kinematic squirrel's 15 filmed trials with replacement, rerun the "
                                   "pipeline (pooling, glide-angle bins, the spline) and the bifurcation analysis "
                                   "for each resample, and report how often each fold and Hopf point of the paper's "
                                   "fit appears, with intervals, whether the unstable orbit near pitch 0 exists, "
                                   "the stable glide angles at 0 and 6 deg, and the coefficient bands. Runs on a "
                                   "local Dask cluster (one worker per core) unless --serial; --scheduler sends "
                                   "the same work to an existing cluster. The same --seed gives the same result "
                                   "either way.\n\n" + JSON_KEYS)
    s.add_argument("species", metavar="SPECIES", help="kinematic_squirrel")
    data_argument(s)
    s.add_argument("--resamples", type=int, default=1000, metavar="N", help="bootstrap resamples (default 1000)")
    s.add_argument("--seed", type=int, default=0, help="seed of the resample draws (default 0)")
    s.add_argument("--workers", type=int, default=None, metavar="N", help="workers of the local Dask cluster")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler, e.g. "
                                                                          "tcp://10.0.0.5:8786")
    s.add_argument("--serial", action="store_true", help="no Dask: every resample in this process")
    s.add_argument("--json", action="store_true", help="machine-readable output (keys in the description)")
    s.add_argument("--out", default=None, metavar="DIR", help="also write uncertainty_kinematic_squirrel.json here")
    s.set_defaults(func=cmd_uncertainty)
