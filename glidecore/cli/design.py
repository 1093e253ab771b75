"""``glide design``: lift and drag curves that put chosen equilibria where they are wanted (the inverse problem).

Exit status: 0 every target met by glide's own analysis of the written species (and the switch scenario
passed); 1 no design found (no start met the constraints, and there is no proof that none exists: the
smallest violation found is listed), its verification failed after the refinement rounds, or its switch
scenario failed; 4 the design is proved infeasible (a certificate: the conflicting rows are named). On 1
and 4 nothing that looks like a success is written (``OUT/NAME`` then holds only ``NAME_FAILED.json``);
2 bad input; 3 an internal error; 130 interrupted.
"""

from __future__ import annotations

import sys

from .common import dump, executor_arguments, executor_of, force_argument

#: the exit status of a design proved infeasible
EXIT_INFEASIBLE = 4

JSON_KEYS = ("JSON: {name, status (met | infeasible | not found | not met | switch failed), design_file, "
             "design_sha256, glide_version, solver: {starts, feasible_starts, failed_starts, evaluations, seconds, "
             "start_seconds, evaluations_per_second, executor, variables, rows, method, chosen_start, objective, "
             "iterations, refinement_rounds, refinement: [{round, alpha_deg, segments, worst, groups}], homotopy}, "
             "extras: [{name, value, unit}], change: {cl_rms, cl_max_abs, cl_max_at_deg, cd_rms_relative, "
             "cd_max_relative, ...}, verification: [{target, what, wanted, achieved, met, value}], robustness: "
             "{samples, succeeded, size, correlation_deg, survives_deg, targets: [{target, frequency (met as stated), "
             "survives (type right, within survives_deg), n, n_survives, n_ok, intervals_5_95}]}, switch: [{host, "
             "fmu, passed, expected, measured}], infeasible: {verdict (infeasible | not found), violations: [{group, "
             "what, violation, unit, alpha_deg}], start, message, tried, certificate: {kind, rows: [{group, what, "
             "unit, alpha_deg}], smallest_violation, lp}}, files, seconds, message}. Angles in degrees.")


def _examples(as_json: bool) -> int:
    from ..design.spec import examples, parse_design

    rows = []
    for name, text in examples().items():
        sp = parse_design(text, f"examples/{name}.toml")
        rows.append({"name": name, "base": sp.base_label(), "description": sp.description,
                     "targets": [f"{t.name}: {t.describe()}" for t in sp.targets], "objective": sp.objective["kind"]})
    if as_json:
        print(dump(rows))
        return 0
    for r in rows:
        print(f"{r['name']}  (base {r['base']}; objective {r['objective']})")
        print(f"  {r['description']}")
        for t in r["targets"]:
            print(f"  - {t}")
    print("run one with: glide design NAME --out DIR   (or write its TOML out with: glide design NAME --show)")
    return 0


def cmd_design(args) -> int:
    from ..analysis.tasks import TaskError
    from ..design.output import as_table
    from ..design.run import run_design
    from ..design.spec import examples, resolve
    from ..errors import ParameterError, RunFailedError

    if args.examples:
        if args.file:
            raise ParameterError("give a design FILE or --examples, not both")
        return _examples(args.json)
    if not args.file:
        raise ParameterError("give a design file (FILE.toml) or the name of an example (see --examples)")
    if args.show:
        if args.file not in examples():
            raise ParameterError(f"--show prints a shipped example; the examples are {sorted(examples())}")
        sys.stdout.write(examples()[args.file])
        return 0
    if args.starts is not None and args.starts < 1:
        raise ParameterError(f"--starts {args.starts}: give a whole number of solver starts >= 1")
    if args.robustness is not None and args.robustness < 0:
        raise ParameterError(f"--robustness {args.robustness}: give a whole number of perturbations >= 0 (0: none)")
    executor = executor_of(args)
    spec = resolve(args.file)
    if not args.json:
        print(f"design {spec.name}: {len(spec.targets)} target(s) on {spec.base_label()}, objective "
              f"{spec.objective['kind']}, {args.starts or spec.solve['starts']} start(s) on "
              f"{'a local Dask cluster' if executor == 'dask' and not args.scheduler else args.scheduler or 'this process'}",
              flush=True)
    try:
        res = run_design(spec, args.out, executor, args.workers, args.scheduler, progress=not args.json,
                         skip=args.skip or (), starts=args.starts, force=args.force,
                         robustness_samples=args.robustness)
    except TaskError as exc:  # a failed run, not bad input: cli.main prints it and exits 1
        raise RunFailedError(str(exc)) from exc
    if args.json:
        print(dump(res.as_dict()))
        return 0 if res.ok else EXIT_INFEASIBLE if res.status == "infeasible" else 1
    st = res.solver
    if st:
        print(f"solved: {st['starts']} start(s), {st['feasible_starts']} feasible, {st['evaluations']} evaluations in "
              f"{st['start_seconds']:.1f} s of solver time ({st['evaluations_per_second']:.0f} per second); "
              f"{st['variables']} variables, {st['rows']} constraint rows")
    if res.status in ("infeasible", "not found"):
        head = "is infeasible" if res.status == "infeasible" else "was not solved"
        print(f"glide: design {spec.name} {head}: {res.infeasible.message}", file=sys.stderr)
        for line in res.infeasible.lines():
            print(f"  {line}", file=sys.stderr)
        if res.folder:
            print(f"  nothing of the design was written; {args.out}/{res.folder}/{spec.name}_FAILED.json says why",
                  file=sys.stderr)
        return EXIT_INFEASIBLE if res.status == "infeasible" else 1
    if res.verification:
        print("verification by glide's analysis of the written species:")
        print(as_table(res.verification))
    c = res.change
    if c:
        print(f"change of the curves: RMS dCL {c['cl_rms']:.4f} (largest {c['cl_max_abs']:.4f} at "
              f"{c['cl_max_at_deg']:.1f} deg), RMS dCD/CD {100 * c['cd_rms_relative']:.2f} % (largest "
              f"{100 * c['cd_max_relative']:.1f} % at {c['cd_max_relative_at_deg']:.1f} deg)")
    if res.robustness:
        r = res.robustness
        print(f"robustness ({r['samples']} smooth perturbations of {100 * r['size']:g} %, correlation "
              f"{r['correlation_deg']:g} deg; {r['succeeded']} refits): met as stated / survives (type right, within "
              f"{r['survives_deg']:g} deg): "
              + ", ".join(f"{t['target']} {100 * t['frequency']:.0f} / {100 * t['survives']:.0f} %" for t in r["targets"]))
    for s in res.switch:
        m = s.measured
        print(f"switch on {s.host} ({s.fmu}): {'passed' if s.passed else 'FAILED'}; glide angle "
              f"{m['gamma_before_step_up_deg']:.3f} -> {m['gamma_before_step_down_deg']:.3f} -> {m['gamma_end_deg']:.3f} "
              f"deg, settling {m['settling_time_up']:.1f} / {m['settling_time_down']:.1f}, ramp switches at "
              f"{m['ramp_switch_up_at_pitch_deg']:.2f} / {m['ramp_switch_down_at_pitch_deg']:.2f} deg"
              + (f" ({s.note})" if s.note else ""))
    if res.status != "met":
        print(f"glide: design {spec.name}: {res.message}", file=sys.stderr)
        if res.folder:
            print(f"  nothing of the design was kept; {args.out}/{res.folder}/{spec.name}_FAILED.json says why",
                  file=sys.stderr)
        return 1
    if res.folder:
        print(f"wrote {args.out}/{res.folder}/: {spec.name}.toml (the species), {spec.name}.csv, design.toml, "
              f"{spec.name}_design.json" + (f", {spec.name}_design.html, report/" if "report" in res.seconds else "")
              + (", fmus/" if "fmu" in res.seconds else "") + (", scenarios/" if res.switch else ""))
    else:
        print("nothing written (give --out DIR to keep the species, its FMUs, scenario and report)")
    return 0


def add_parsers(sub) -> None:
    s = sub.add_parser("design", help="design lift and drag curves that put chosen equilibria where wanted",
                       description="Solve a design file (docs: Designing a glider): smooth B-spline corrections "
                                   "of the base curves, with the targets (equilibria of a type and glide angle, "
                                   "hysteresis windows bounded by folds, pitch sensitivity, Hopf points, no saddle "
                                   "in a pitch window, basin fractions) as constraints, by SLSQP from several starts "
                                   "(a local Dask cluster unless --serial). The designed curves are written as a "
                                   "species of their own, fitted as a user species and checked by glide's ordinary analysis "
                                   "(the table: target, wanted, achieved, met); then the robustness to small smooth "
                                   "perturbations, the FMUs, the switch scenario of a hysteresis design (fmpy and "
                                   "libcosim) and the report page. Only --out DIR keeps files (OUT/NAME/)."
                                   "\n\nExit status: 0 every target met; 1 no design found (no proof that none "
                                   "exists; the smallest violation found is listed), not met by the verification "
                                   "after the refinement rounds, or the switch failed; 4 proved infeasible (the "
                                   "conflicting rows of the certificate are named); 2 bad input.\n\n" + JSON_KEYS)
    s.add_argument("file", metavar="FILE.toml", nargs="?", default=None,
                   help="a design file, or the name of a shipped example (see --examples)")
    s.add_argument("--out", default=None, metavar="DIR", help="write the design into DIR/NAME/ (default: nothing kept)")
    s.add_argument("--examples", action="store_true", help="list the example designs shipped with glide")
    s.add_argument("--show", action="store_true", help="print the example design NAME's TOML")
    s.add_argument("--starts", type=int, default=None, metavar="N", help="starts of the solver (default: the file's "
                   "[solve] starts)")
    s.add_argument("--robustness", type=int, default=None, metavar="N",
                   help="perturbations of the robustness check (default: the file's [robustness] samples; 0: none)")
    s.add_argument("--skip", action="append", choices=("robustness", "fmu", "switch", "report"), default=None,
                   help="leave out a stage (repeatable)")
    force_argument(s)
    executor_arguments(s)
    s.set_defaults(func=cmd_design)
