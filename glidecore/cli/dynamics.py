"""``glide`` subcommands of the dynamics analysis: equilibria, bifurcation, linearize, orbits, basins, manifolds.

Units on the command line and in the JSON: angles in degrees (keys end in
``_deg``), velocities, times and frequencies rescaled (eq 2.5-2.8), eigenvalues
as [re, im] pairs in 1/(rescaled time). The JSON is each result's own
``as_dict()``.
"""

from __future__ import annotations

from .common import UNITS, curve_notes, data_argument, dump, force_argument, gap_at, model_of, pitch_rad, whole


def _eigen_text(ev) -> str:
    return ", ".join(f"{re:.4g}" if im == 0 else f"{re:.4g}{'+' if im > 0 else '-'}{abs(im):.4g}i" for re, im in ev)


def cmd_equilibria(args) -> int:
    from ..analysis.equilibria import equilibria

    sp, c = model_of(args)
    eqs = [e.as_dict() for e in equilibria(c, pitch_rad(args.pitch))]
    curves, notes = curve_notes(sp, args.data)
    if curves is not None and curves["gaps"]:  # a solver polar with non-converged angles: say which glide is there
        for e in eqs:
            e["solver_gap_deg"] = gap_at(curves, e["alpha_deg"])
    scales = sp.physical_defaults(args.data).scales() if args.physical else None
    if scales is not None:  # speeds in m/s, eigenvalues in 1/s (time scale of SI section 2)
        for e in eqs:
            for k in ("v", "vx", "vz"):
                e[k + "_m_s"] = float(scales.to_physical("velocity", e[k]))
            e["eigenvalues_per_s"] = [[re / scales.time, im / scales.time] for re, im in e["eigenvalues"]]
    if args.json:
        print(dump(eqs))
        return 0
    print(f"{sp.name}: {len(eqs)} equilibria at pitch {args.pitch:g} deg")
    speed, unit = ("v_m_s", "m/s") if scales is not None else ("v", "rescaled")
    ev, evu = ("eigenvalues_per_s", "1/s") if scales is not None else ("eigenvalues", "1/rescaled time")
    print(f"{'gamma_deg':>10} {'alpha_deg':>10} {'v':>9} {'tau':>9} {'Delta':>9}  {'type':<14} eigenvalues")
    for e in eqs:
        print(f"{e['gamma_deg']:10.4f} {e['alpha_deg']:10.4f} {e[speed]:9.5g} {e['tau']:9.4f} {e['delta']:9.4f}  "
              f"{e['type']:<14} {_eigen_text(e[ev])}"
              + ("  [in a solver gap: {:.2f}-{:.2f} deg]".format(*e["solver_gap_deg"]) if e.get("solver_gap_deg")
                 else ""))
    for line in notes:
        print(line)
    print(f"v in {unit}; eigenvalues in {evu}. tau = CL'/CD + 3 and Delta = (CL/CD)' + (CL/CD)^2 + 1 are the "
          "paper's normalised trace and determinant (eq 2.11-2.12): lambda = CD / (2 (CL^2+CD^2)^(1/4)) "
          "(-tau +- sqrt(tau^2 - 8 Delta)) (eq 2.10).")
    return 0


def _verdict_text(v) -> str:
    return "" if v is None else f"  [{v.text()}]"


def cmd_bifurcation(args) -> int:
    from ..analysis.bifurcation import critical_points
    from ..analysis.evidence import N_MEMBERS, evidence

    sp, c = model_of(args)
    diagram = critical_points(c, n_branch=args.samples)
    ev = evidence(sp if (getattr(sp, "recipe", None) is not None or getattr(sp, "kinematics", None) is not None)
                  else c, diagram)
    d = diagram.as_dict()
    for kind, key in (("fold", "folds"), ("hopf", "hopf")):
        for f in d[key]:
            v = None if ev is None else ev.for_feature(kind, f["pitch_deg"])
            f["evidence"] = None if v is None else v.as_dict()
    d["evidence"] = None if ev is None else {k: x for k, x in ev.as_dict().items() if k != "points"}
    d["evidence_warnings"] = [] if ev is None else ev.warnings()
    curves, notes = curve_notes(sp, args.data)
    if curves is not None and curves["gaps"]:  # a fold or Hopf point where the solver gave no point: say so
        for key in ("folds", "hopf"):
            for f in d[key]:
                f["solver_gap_deg"] = gap_at(curves, f["pitch_deg"] + f["gamma_deg"])
    if args.json:
        print(dump(d))
        return 0
    print(f"{sp.name}: pitch bifurcation diagram"
          + ("" if ev is None else f" (evidence: {ev.n_ok} plausible fits of the same data, {ev.errors.describe()}; "
             "robust: exists in >= 95 % of them; docs: Uncertainty)"))
    for f in d["folds"]:
        v = None if ev is None else ev.for_feature("fold", f["pitch_deg"])
        print(f"  fold ({f['kind']}): pitch {f['pitch_deg']:.4f} deg, glide angle {f['gamma_deg']:.4f} deg"
              + _verdict_text(v) + _gap_text(f))
    for h in d["hopf"]:
        v = None if ev is None else ev.for_feature("hopf", h["pitch_deg"])
        print(f"  Hopf ({h['criticality']}, {h['direction']}): pitch {h['pitch_deg']:.4f} deg, glide angle "
              f"{h['gamma_deg']:.4f} deg, omega {h['omega']:.4f}, first Lyapunov coefficient {h['lyapunov']:.4g}"
              + _verdict_text(v) + _gap_text(h))
    for e in d["edges"]:
        refused = abs(e["pitch_deg"]) > 90.0  # what --pitch refuses (glidecore.checks.pitch_deg)
        print(f"  edge ({e['reason']}): pitch {e['pitch_deg']:.4f} deg, glide angle {e['gamma_deg']:.4f} deg"
              + ("  [beyond the pitches --pitch accepts, [-90, 90] deg: the branch continues into backward dives]"
                 if refused else ""))
    stated = [g["model_deg"] for g in (curves or {}).get("gaps", [])]  # the polar reader's notes name these
    for j in ([] if ev is None else ev.jumps):
        if j.kind == "gap" and any(abs(j.alpha_deg - lo) < 1e-9 and abs(j.alpha_end_deg - hi) < 1e-9
                                   for lo, hi in stated):
            continue
        print(f"  {j.kind} of the computed polar: {j.text()}")
    for w in d["evidence_warnings"]:
        print(f"  warning: {w}")
    for line in notes:
        print(line)
    return 0


def _gap_text(row) -> str:
    gap = row.get("solver_gap_deg")
    return "" if not gap else "  [at alpha {:.2f} deg, in a solver gap: {:.2f}-{:.2f} deg]".format(
        row["pitch_deg"] + row["gamma_deg"], *gap)


def cmd_linearize(args) -> int:
    from ..analysis.linearize import verify_linearization

    from ..io.limits import MAX_EQUILIBRIA, check_size

    check_size("equilibria to linearise (--n)", whole(args.n, "--n", 2), MAX_EQUILIBRIA, bytes_each=4096,
               force=args.force, seconds_each=0.03)  # about 0.03 s an equilibrium here
    sp, c = model_of(args)
    chk = verify_linearization(c, n=args.n, progress=not args.json)
    if args.json:
        print(dump(dict(chk.as_dict(), species=sp.id)))
        return 0
    print(f"{sp.name}: {chk.n_equilibria} equilibria linearised with python-control")
    print(f"  largest relative pole error (vs eq 2.10):          {chk.max_pole_rel_error:.3e}")
    print(f"  largest gain error (vs d gamma*/d theta of branch): {chk.max_gain_rel_error:.3e}")
    return 0


def cmd_orbits(args) -> int:
    from tqdm import tqdm

    from ..analysis.bifurcation import critical_points
    from ..analysis.orbits import continue_orbits

    sp, c = model_of(args)
    hopf = critical_points(c).hopf
    branches = [continue_orbits(c, h, max_steps=args.max_steps, extrapolate=args.extrapolate).as_dict()
                for h in tqdm(hopf, desc="orbit branches", unit="Hopf point", disable=args.json or not hopf)]
    if args.json:
        print(dump({"species": sp.id, "branches": branches}))
        return 0
    if not branches:
        print(f"{sp.name}: no Hopf point on the branch, so no periodic orbits born there")
    for d in branches:
        h = d["hopf"]
        print(f"{sp.name}: {h['criticality']} Hopf point at pitch {h['pitch_deg']:.4f} deg: "
              f"{len(d['samples'])} orbits, ended because: {d['end']}")
        print(f"  {'pitch_deg':>10} {'period':>8} {'gamma_min':>10} {'gamma_max':>10}  stable")
        for s in d["samples"]:
            print(f"  {s['pitch_deg']:10.4f} {s['period']:8.4f} {s['gamma_min_deg']:10.4f} "
                  f"{s['gamma_max_deg']:10.4f}  {s['stable']}")
    return 0


def cmd_basins(args) -> int:
    from ..analysis.basins import basins, launch_grid

    sp, c = model_of(args)
    vx, vz = launch_grid(tuple(args.vx), tuple(args.vz))
    b = basins(c, pitch_rad(args.pitch), vx, vz, t_max=args.t_max, progress=not args.json)
    d = dict(b.as_dict(), species=sp.id)
    if args.json:
        print(dump(d))
        return 0
    print(f"{sp.name} at pitch {args.pitch:g} deg: {d['n_launches']} launches, t_max {args.t_max:g}")
    for a in d["attractors"]:
        print(f"  {a['type']} at glide angle {a['gamma_deg']:.3f} deg: {100 * a['fraction']:.1f} %")
    print(f"  fell (angle of attack left the data range): {100 * d['fell_fraction']:.1f} %")
    print(f"  undecided at t_max: {100 * d['undecided_fraction']:.1f} %")
    print(f"  outside the data range at launch: {100 * d['outside_at_launch_fraction']:.1f} %")
    return 0


def cmd_manifolds(args) -> int:
    from ..analysis.manifolds import saddle_manifolds, slow_directions

    whole(args.every, "--every")
    sp, c = model_of(args)
    pitch = pitch_rad(args.pitch)
    out = {"species": sp.id, "pitch_deg": args.pitch,
           "saddles": [m.as_dict(every=args.every) for m in saddle_manifolds(c, pitch)],
           "slow_directions": [b.as_dict(every=args.every) for b in slow_directions(c, pitch)]}
    if args.json:
        print(dump(out))
        return 0
    print(f"{sp.name} at pitch {args.pitch:g} deg: {len(out['saddles'])} saddle(s)")
    for s in out["saddles"]:
        print(f"  saddle at glide angle {s['saddle']['gamma_deg']:.3f} deg; manifold y = a x^2 + b x^3 with "
              f"a = {s['a']:.5g}, b = {s['b']:.5g}")
        for b in s["unstable"] + s["stable"]:
            print(f"    {b['kind']} branch ({b['sign']:+d}): {b['end']}")
    return 0


def _parser(sub, name, func, help, description, pitch=False):
    """A dynamics subparser: SPECIES, --data, optional --pitch DEG, and --json."""
    s = sub.add_parser(name, help=help, description=description)
    s.add_argument("species", metavar="SPECIES")
    data_argument(s)
    if pitch:
        s.add_argument("--pitch", type=float, required=True, metavar="DEG", help="pitch angle theta in degrees")
    s.add_argument("--json", action="store_true", help="machine-readable output (keys in the description)")
    s.set_defaults(func=func)
    return s


def add_parsers(sub) -> None:
    """Register the dynamics subcommands on the ``glide`` parser."""
    units = UNITS
    s = _parser(sub, "equilibria", cmd_equilibria, pitch=True, help="all equilibrium glides at a pitch",
                description="All equilibria at pitch --pitch, located exactly on the branch parameterised by "
                            "the angle of attack (brentq to 1e-14 rad), with tau, Delta, eigenvalues "
                            "(eq 2.10-2.12) and type. " + units + "\n\nJSON: a list of {pitch_deg, gamma_deg, "
                            "alpha_deg, v, vx, vz, tau, delta, eigenvalues [[re, im], [re, im]], type, "
                            "pitch_sensitivity (d gamma*/d theta), residual (max |acceleration| at the state)}; "
                            "with --physical also v_m_s, vx_m_s, vz_m_s and eigenvalues_per_s.")
    s.add_argument("--physical", action="store_true",
                   help="speeds in m/s and eigenvalues in 1/s too (uses the species' epsilon and chord)")

    s = _parser(sub, "bifurcation", cmd_bifurcation, help="folds, Hopf points and edges of the branch",
                description="Pitch bifurcation diagram (paper figure 6): folds (Delta = 0), Hopf points "
                            "(tau = 0, Delta > 0) with omega and the first Lyapunov coefficient (SI eq "
                            "6.39, verified), and the edges where the data range or CL = 0 ends the branch. "
                            + units + "\n\nJSON: {folds: [{pitch_deg, gamma_deg, alpha_deg, v, kind}], "
                            "hopf: [{pitch_deg, gamma_deg, omega, lyapunov, d, period, criticality, ...}], "
                            "edges: [{pitch_deg, gamma_deg, reason}], branch: [{alpha_deg, pitch_deg, "
                            "gamma_deg, v, type, segment}], evidence: {members, succeeded, errors, fits, jumps, ...}, "
                            "evidence_warnings: [...]}; each fold and Hopf point has evidence: {probability (the "
                            "share of an ensemble of plausible fits that has it), pitch_interval_deg (5-95 %), "
                            "gamma_interval_deg, alpha_interval_deg, criticality_agreement, verdict ('robust': "
                            "probability >= 0.95 | 'uncertain'), criticality_verdict ('confirmed' | 'uncertain'), "
                            "absent_in, artefact} (null for constant coefficients; docs: Uncertainty).")
    s.add_argument("--samples", type=int, default=501, help="branch samples in the JSON (default 501)")

    s = _parser(sub, "linearize", cmd_linearize, help="python-control check of the eigenvalue formulas",
                description="Build the Cartesian model as a control.NonlinearIOSystem (states vx, vz; "
                            "input pitch; outputs glide angle, speed), linearise it with control.linearize "
                            "(Richardson-extrapolated central steps) at N equilibria along the branch, and "
                            "compare the poles with eq 2.10 and the static pitch-to-glide-angle gain with "
                            "d gamma*/d theta of the branch.\n\nJSON: {n_equilibria, max_pole_rel_error, "
                            "max_gain_rel_error, rows: [{alpha_deg, pitch_deg, type, poles, eigenvalues, "
                            "pole_rel_error, static_gain, pitch_sensitivity, gain_rel_error}]}.")
    s.add_argument("--n", type=int, default=600, help="number of equilibria (default 600)")
    force_argument(s)

    s = _parser(sub, "orbits", cmd_orbits, help="periodic orbits continued from Hopf points",
                description="Periodic orbits born at each Hopf point, by Newton shooting with the "
                            "state-transition matrix and pseudo-arclength continuation in pitch. Periods in "
                            "rescaled time; stability from the Floquet multipliers. " + units +
                            "\n\nJSON: {branches: [{hopf_pitch_deg, end, hopf, samples: [{pitch_deg, period, "
                            "gamma_min_deg, gamma_max_deg, floquet_multipliers, stable, outside_data}], predicted: "
                            "[{pitch_deg, period, gamma_amplitude_deg}] (SI eq 6.42-6.43)}]}.")
    s.add_argument("--max-steps", type=int, default=200, help="continuation step limit per branch (default 200)")
    s.add_argument("--extrapolate", action="store_true",
                   help="follow orbits past the data range of the coefficients (not backed by data)")

    s = _parser(sub, "basins", cmd_basins, pitch=True, help="which launch velocities reach which equilibrium",
                description="Integrate a grid of launch velocities at pitch --pitch and report which stable "
                            "equilibrium each reaches, which fall (angle of attack leaves the data range), "
                            "which are undecided at --t-max and which start outside the data range. Default "
                            "grid: the paper's typical take-off region, vx 0.1..1.2, vz -0.3..0.1 "
                            "(rescaled). " + units + "\n\nJSON: {pitch_deg, n_launches, attractors: [equilibrium "
                            "items + index, fraction], fell_fraction, undecided_fraction, "
                            "outside_at_launch_fraction, launches: [{vx, vz, outcome}]} with outcome = "
                            "attractor index, -1 fell, -2 undecided, -3 outside at launch.")
    s.add_argument("--vx", type=float, nargs=3, default=[0.1, 1.2, 24], metavar=("START", "STOP", "N"),
                   help="horizontal launch speeds (rescaled; default 0.1 1.2 24)")
    s.add_argument("--vz", type=float, nargs=3, default=[-0.3, 0.1, 9], metavar=("START", "STOP", "N"),
                   help="vertical launch speeds (rescaled, negative = descending; default -0.3 0.1 9)")
    s.add_argument("--t-max", type=float, default=60.0, help="rescaled time limit (default 60)")

    s = _parser(sub, "manifolds", cmd_manifolds, pitch=True, help="terminal velocity manifolds at a pitch",
                description="Stable and unstable manifolds of every saddle (integrated forward for the "
                            "unstable, backward for the stable branches), their 2nd/3rd-order approximation "
                            "coefficients a, b (SI 6.4), and the slow direction of stable nodes. " + units +
                            "\n\nJSON: {saddles: [{saddle, a, b, lambda_u, lambda_s, unstable: [{kind, "
                            "sign, end, vx, vz, acceleration}], stable: [...]}], slow_directions: [...]}.")
    s.add_argument("--every", type=int, default=4, help="keep every N-th manifold sample in the JSON (default 4)")
