"""``glide uncertainty``: how sure the bifurcations are: the kinematic squirrel's bootstrap over its filmed
glides, or a wind-tunnel species' digitised points perturbed within a digitisation error."""

from __future__ import annotations

from .common import data_argument, dump, executor_arguments, executor_of, force_argument

JSON_KEYS = ("JSON: {species, method, fraction, seed, trials, executor, seconds, summary: {resamples, succeeded, "
             "failed, failures, hopf_between_-2_and_0_deg, unstable_orbit_near_0, unstable_orbit_near_0_reference, "
             "hopf_count, fold_count, stable_gamma_at_0_deg, stable_gamma_at_6_deg}, features: [{feature, pitch_deg, "
             "gamma_deg, frequency, n, pitch_interval_deg, gamma_interval_deg, subcritical_reference, "
             "subcritical_fraction}], bands: {alpha_deg, cl, cd, cl_over_cd: {p5, p50, p95, std}}, sem_comparison: "
             "{bins, median_ratio_cl, median_ratio_cd} (null for the digitisation check), resamples: [{trials, error, "
             "folds_deg, hopf_deg}]}. Angles in degrees; frequencies are fractions of the resamples that succeeded; "
             "intervals are 5-95 % percentiles.")


def cmd_uncertainty(args) -> int:
    from ..analysis.tasks import TaskError
    from ..errors import RunFailedError
    from ..analysis.uncertainty import bootstrap_kinematic, check_seed, digitisation_check
    from ..io.output import output_folder, write_atomic
    from ..species import get_species

    executor = executor_of(args)
    from ..io.limits import MAX_SWEEP_TASKS, check_size

    check_seed(args.seed, "--seed")
    check_size("resamples (--resamples)", args.resamples, MAX_SWEEP_TASKS, bytes_each=4096, force=args.force,
               seconds_each=0.1)  # a refit and its analysis: about 0.1 s each here
    sp = get_species(args.species)
    try:
        if sp.id == "kinematic_squirrel":
            r = bootstrap_kinematic(args.resamples, args.seed, executor, args.workers, args.scheduler, args.data,
                                    progress=not args.json)
        else:
            r = digitisation_check(sp, args.resamples, args.digitisation_error, args.seed, executor, args.workers,
                                   args.scheduler, args.data, progress=not args.json,
                                   absolute=args.digitisation_error_absolute)
    except TaskError as exc:  # a task lost its worker or raised: not bad input, a failed run (cli.main: exit 1)
        raise RunFailedError(str(exc)) from exc
    d = r.as_dict()
    if args.out:
        out = output_folder(args.out)
        path = write_atomic(out / f"uncertainty_{sp.id}.json", dump(d))
        if not args.json:
            print(f"wrote {path}")
    if args.json:
        print(dump(d))
        return 0
    s = d["summary"]
    what = (f"{s['resamples']} bootstrap resamples of the {len(d['trials'])} filmed trials" if d["trials"] else
            f"{s['resamples']} refits with {d['error']['text']}")
    print(f"{sp.name}: {what} (seed {d['seed']}, {d['executor']}, {d['seconds']:.1f} s); {s['failed']} of "
          f"{s['resamples']} failed")
    if s["failed"]:
        print(f"  failures: {'; '.join(s['failures'])}")
    if not s["enough"]:
        print(f"  too few succeeded for intervals and bands (at least {max(20, s['resamples'] // 2)} needed); "
              "frequencies are of the {s['succeeded']} that did".replace("{s['succeeded']}", str(s["succeeded"])))
    for f in d["features"]:
        iv = f.get("pitch_interval_deg")
        extra = f", pitch 5-95 % {iv[0]:.2f} to {iv[1]:.2f} deg" if iv else ""
        if f["feature"] == "Hopf" and f["n"]:
            extra += f", subcritical in {100 * f['subcritical_fraction']:.0f} % (the fit: " \
                     f"{'sub' if f['subcritical_reference'] else 'super'}critical)"
        freq = "no successful resample" if not f["n_ok"] else (
            f"in {100 * f['frequency']:.0f} % of the {f['n_ok']} successful resamples")
        print(f"  {f['feature']} point at {f['pitch_deg']:.3f} deg: {freq} (within 1 deg){extra}")
    if not d["features"]:
        print("  the fit has no fold or Hopf point")
    if d["trials"]:
        print(f"  a Hopf point between -2 and 0 deg: {100 * s['hopf_between_-2_and_0_deg']:.0f} %")
        print(f"  the unstable periodic orbit near pitch 0 (Hopf theory): {100 * s['unstable_orbit_near_0']:.0f} % "
              f"(paper's fit: {'yes' if s['unstable_orbit_near_0_reference'] else 'no'})")
    for p in ("0", "6"):
        g = s[f"stable_gamma_at_{p}_deg"]
        iv = g["interval_deg"]
        print(f"  a stable glide at pitch {p} deg in {100 * g['frequency']:.0f} %"
              + (f", glide angle 5-95 % {iv[0]:.2f} to {iv[1]:.2f} deg" if iv else ""))
    c = d["sem_comparison"]
    if c:
        print(f"  bootstrap spread of CL, CD vs the per-bin s.e.m.: median ratio {c['median_ratio_cl']:.2f} (CL), "
              f"{c['median_ratio_cd']:.2f} (CD)")
    return 0


def add_parsers(sub) -> None:
    s = sub.add_parser("uncertainty", help="how sure the bifurcations are: bootstrap or digitisation check (Dask)",
                       description="kinematic_squirrel: resample its 15 filmed trials with replacement, rerun the "
                                   "pipeline (pooling, glide-angle bins, the spline) and the bifurcation analysis "
                                   "for each resample. A wind-tunnel species: add independent Gaussian noise to every "
                                   "digitised point, in the scale of each curve (--digitisation-error times the "
                                   "point's magnitude, CD multiplicatively so that it stays positive; or "
                                   "--digitisation-error-absolute CL CD), and refit its recipe; the species "
                                   "file's [uncertainty] table sets the default. Failed refits are counted; "
                                   "intervals and bands need at least 20 successful ones and half of all. Either way: how often each fold and Hopf point of the "
                                   "fit appears, with intervals, (kinematic) whether the unstable orbit near pitch "
                                   "0 exists, the stable glide angles at 0 and 6 deg, and the coefficient bands. "
                                   "Runs on a "
                                   "local Dask cluster (one worker per core) unless --serial; --scheduler sends "
                                   "the same work to an existing cluster. The same --seed gives the same result "
                                   "either way.\n\n" + JSON_KEYS)
    s.add_argument("species", metavar="SPECIES", help="kinematic_squirrel, or a species with digitised data")
    data_argument(s)
    s.add_argument("--resamples", type=int, default=1000, metavar="N", help="bootstrap resamples (default 1000)")
    force_argument(s)
    s.add_argument("--seed", type=int, default=0, help="seed of the resample draws, 0 to 2**32 - 1 (default 0)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--digitisation-error", type=float, default=None, metavar="FRACTION",
                   help="digitisation check: noise sd as a fraction of each point's magnitude (default: the "
                        "species file's [uncertainty], else 0.02)")
    g.add_argument("--digitisation-error-absolute", type=float, nargs=2, default=None, metavar=("CL", "CD"),
                   help="digitisation check: absolute noise sd of CL and of CD instead")
    executor_arguments(s)
    s.add_argument("--out", default=None, metavar="DIR", help="also write uncertainty_<species>.json here")
    s.set_defaults(func=cmd_uncertainty)
