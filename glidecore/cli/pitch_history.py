"""``glide pitch-history``: which pitch history theta(t) makes the model fly a filmed glide (issue 23).

Units: SI (s, m, m/s) and angles in degrees on the command line, in the JSON and the CSV. The JSON is the
result's own ``as_dict()`` (:class:`glidecore.analysis.pitch_history.PitchHistory`, or
:class:`~glidecore.analysis.pitch_history.TrialHistories` for ``all``).
"""

from __future__ import annotations

import os
import re

from .common import data_argument, dump, write_csv

DESCRIPTION = """\
The pitch history theta(t) with which the glide model (eq 2.3-2.4, physical units) flies a sampled glide, in
two steps: (1) at each sample the angle of attack whose (CL, CD) on the coefficient model's curves is nearest
to the measured ones (force balance of SI section 4, weighted by their uncertainty), theta = alpha - gamma;
(2) theta(t) a cubic B-spline (knots every 0.125 s) with a roughness penalty chosen by Mallows' Cp, fitted
with scipy.optimize so that the model driven by it reproduces the film's positions, each weighted by the
film's noise (launch state from the film, refined). Printed: whether the model can fly the glide within the
film's noise (one line: "fit consistent" or "fit UNRELIABLE" with kappa^2, the residual against its noise-only
bootstrap and the distance of the film's (CL, CD) to the fitted glide's, and the likely cause), the pitch (mean,
range), the control effort (integral of |d theta/dt|, time beyond the folds and Hopf points around the pitch
the glide mostly flies), and the RMS errors of the reproduced glide against the film beside pitch 0 and the
best constant pitch; "error removed" is n/a when pitch 0 already fits within the noise. The 95 % band is a
parametric bootstrap of the film's noise through the whole fit (docs/guide/pitch-history.md has its coverage
study).

TRIAL_OR_FILE is a filmed squirrel trial's number (Bahlman et al. 2013: 8, 15, 17, 19, 22, 23, 27, 29, 33, 34,
45, 46, 50, 54, 59 are the 15 of the pooled fit), `all` for those 15 with the mean pitch over them, or a CSV
file of your own:

    # mass_kg = 0.0927
    # area_m2 = 0.0154
    # chord_m = 0.169
    t_s,x_m,z_m
    0.000,3.3276,-1.5244
    ...

(units in the header: t_s or t_ms; x_m, x_cm or x_mm; z likewise, z up; at least 81 rows).

JSON: {label, trial, species, units, animal, method: {knot_spacing_s, roughness_weight, noise_scale_kappa2,
launch, band, bootstrap, ...}, fit_check: {reliable, kappa2, residual_ratio, pointwise_median_distance_sd,
cause, line, definition}, error_reduction (null: n/a), pitch_0_noise_ratio, definitions, launch: {x0_m, z0_m,
vx0_m_s, vz0_m_s, film_vx0_m_s, film_vz0_m_s}, summary: {mean_pitch_deg, binned_mean_pitch_deg, range_deg,
total_variation_deg, error_reduction, reliable, fit_check, ...}, effort: {..., centre_deg, window_deg,
outside_window_s, beyond: [{kind, pitch_deg, side, seconds, fraction}], definitions}, comparisons: {history,
pitch_0, constant: {rms_x_m, rms_z_m, rms_vx_m_s, rms_vz_m_s, rms_v_m_s, outside_data_range_s, pitch_deg}},
series: {t_s, theta_deg, theta_lo_deg, theta_hi_deg, theta_pointwise_deg, ...}}; for `all`: {mean_pitch_deg,
mean_pitch_interval_deg, binned_mean_pitch_deg, ..., rows: [summary per trial], histories: [...]}. CSV: one
row per sample (the series); for `all` one row per trial (the summaries)."""


def _glide(args):
    """The trajectory named by TRIAL_OR_FILE: an int for a trial, 'all', or a Trajectory from the file."""
    what = args.glide.strip()
    if what.lower() == "all":
        return "all"
    m = re.fullmatch(r"(?:trial[_ ]?)?(\d{1,4})", what, re.IGNORECASE)
    if m:
        return int(m.group(1))
    from ..analysis.trajectory_file import read_trajectory_csv

    return read_trajectory_csv(what, mass=args.mass, area=args.area, chord=args.chord, rho=args.rho)


def _name(h) -> str:
    from ..io.names import safe_identifier

    return f"trial_{h.trial}" if h.trial is not None else safe_identifier(h.label.rsplit(".", 1)[0], "glide")


def _print_one(h) -> None:
    s = h.summary()
    c = h.comparisons
    e = h.effort
    print(f"{h.label} with the {h.species} coefficients ({h.seconds:.1f} s): pitch history over "
          f"{h.duration:.2f} s, knots every {h.spline.spacing:.3f} s, roughness weight {h.lam:g}")
    print(f"  pitch: mean {e.mean_deg:.2f} deg (on the samples of the 10-44 deg glide-angle bins "
          f"{s['binned_mean_pitch_deg']:.2f} deg), from {e.min_deg:.2f} to {e.max_deg:.2f} deg (range "
          f"{e.range_deg:.2f} deg); best constant pitch {h.constant_pitch * 57.29577951308232:.2f} +- "
          f"{h.constant_sd * 57.29577951308232:.2f} deg")
    if h.fit_check is not None:
        print(f"  {h.fit_check.line()}")
    print(f"  effort: integral of |d theta/dt| {e.total_variation_deg:.1f} deg, RMS rate {e.rms_rate_deg_s:.1f} "
          f"deg/s, largest {e.max_rate_deg_s:.1f} deg/s")
    if e.beyond:
        lo, hi = e.window_deg
        win = (f"{'-inf' if lo is None else f'{lo:.3f}'} to {'inf' if hi is None else f'{hi:.3f}'} deg")
        print(f"  outside the window of critical pitches around the median pitch {e.centre_deg:.2f} deg ({win}): "
              f"{e.outside_window_s:.2f} s of {e.duration_s:.2f} s")
        for b in e.beyond:
            print(f"    {b['kind']} at {b['pitch_deg']:.3f} deg: {b['seconds']:.2f} s {b['side']} it")
    else:
        print("  the model has no fold or Hopf point")
    print(f"  {'model':<22} {'x (m)':>8} {'z (m)':>8} {'vx (m/s)':>9} {'vz (m/s)':>9} {'speed':>8} "
          f"{'outside (s)':>11}   RMS errors against the film")
    for k in ("history", "pitch_0", "constant"):
        m = c[k]
        name = m.name if k != "constant" else f"constant {m.pitch_deg:.2f} deg"
        print(f"  {name:<22} {m.rms_x:8.3f} {m.rms_z:8.3f} {m.rms_vx:9.3f} {m.rms_vz:9.3f} {m.rms_v:8.3f} "
              f"{m.outside_s:11.2f}")
    if h.error_reduction is None:
        removed = (f"error removed: n/a (pitch 0 already fits within the film's noise: its residual is "
                   f"{h.pitch_0_noise_ratio:.2f} x the noise's 99th percentile)")
    else:
        removed = f"the pitch history removes {100 * h.error_reduction:.0f} % of the pitch-0 model's speed error"
    print(f"  {removed}; step 1 leaves a median distance of {s['pointwise_median_distance']:.3f} in (CL, CD) to the "
          f"curves "
          f"({100 * s['pointwise_at_edge_fraction']:.0f} % of samples nearest an end of the data range)")


def cmd_pitch_history(args) -> int:
    from ..analysis.pitch_history import pitch_history, trial_histories
    from ..io.output import output_folder

    if args.jobs < 1:
        from ..errors import ParameterError

        raise ParameterError(f"--jobs must be a whole number >= 1, got {args.jobs}")
    glide = _glide(args)
    opts = dict(knot_spacing=args.knot_spacing, launch=args.launch)
    quiet = args.json or args.csv
    if glide == "all":
        res = trial_histories(species=args.coefficients, data_dir=args.data, progress=not quiet, jobs=args.jobs,
                              **opts)
        hs = res.histories
        d = res.as_dict(series=False)
    else:
        h = pitch_history(glide, args.coefficients, data_dir=args.data, **opts)
        hs = [h]
        d = h.as_dict()
    if args.out:
        out = output_folder(args.out)
        written = _write_outputs(out, hs, d, glide == "all", args)
        if not quiet:
            for p in written:
                print(f"wrote {p}")
    if args.json:
        print(dump(d))
        return 0
    if args.csv:
        if glide == "all":
            rows = res.rows()
            write_csv({k: [r[k] for r in rows] for k in rows[0] if k != "label"})
        else:
            write_csv(h.columns())
        return 0
    if glide == "all":
        for x in hs:
            _print_one(x)
        lo, hi = res.mean_pitch_interval_deg
        blo, bhi = res.binned_mean_pitch_interval_deg
        red = "n/a" if res.mean_error_reduction is None else f"{100 * res.mean_error_reduction:.0f} %"
        bad = [x.trial for x in hs if x.fit_check is not None and not x.fit_check.reliable]
        print(f"mean pitch over the {len(hs)} trials: {res.mean_pitch_deg:.2f} deg (95 % interval {lo:.2f} to "
              f"{hi:.2f}); on the samples of the glide-angle bins {res.binned_mean_pitch_deg:.2f} deg ({blo:.2f} to "
              f"{bhi:.2f}); mean error reduction {red}; fits unreliable: "
              f"{', '.join(str(b) for b in bad) if bad else 'none'}")
    else:
        _print_one(h)
    return 0


def _write_outputs(out, hs, d, many: bool, args) -> list:
    """JSON, CSV and the figures (SVG: the path on the bifurcation diagram, the velocity polar diagram, the
    history) into ``out``."""
    import io

    from ..io.output import write_atomic
    from ..report import pitch_history_figures as pf
    from ..report.vpd_figure import save_figure
    from ..species import coefficients_of

    written = []
    stem = "pitch_histories" if many else f"pitch_history_{_name(hs[0])}"
    written.append(write_atomic(out / f"{stem}.json", dump(d)))
    buf = io.StringIO()
    if many:
        rows = [h.summary() for h in hs]
        write_csv({k: [r[k] for r in rows] for k in rows[0] if k != "label"}, buf)
    else:
        write_csv(hs[0].columns(), buf)
    written.append(write_atomic(out / f"{stem}.csv", buf.getvalue()))
    model = coefficients_of(args.coefficients, args.data)
    for h in hs:
        n = _name(h)
        written.append(save_figure(pf.history_figure(h), out / f"pitch_history_{n}.svg"))
        written.append(save_figure(pf.bifurcation_path_figure(h, model), out / f"pitch_history_{n}_bifurcation.svg"))
        written.append(save_figure(pf.vpd_history_figure(h, model, data_dir=args.data),
                                   out / f"pitch_history_{n}_vpd.svg"))
    if many:
        written.append(save_figure(pf.overview_figure(hs), out / "pitch_histories.svg"))
    return written


def add_parsers(sub) -> None:
    """Register ``glide pitch-history`` on the ``glide`` parser."""
    from ..analysis.pitch_history import DEFAULT_SPECIES, KNOT_SPACING_S

    s = sub.add_parser("pitch-history", help="the pitch history that makes the model fly a filmed glide",
                       description=DESCRIPTION)
    s.add_argument("glide", metavar="TRIAL_OR_FILE", help="a trial number, 'all', or a trajectory CSV file")
    s.add_argument("--coefficients", default=DEFAULT_SPECIES, metavar="SPECIES",
                   help=f"the coefficient model: a species id or file (default {DEFAULT_SPECIES}, the pooled fit of "
                        "the filmed glides; e.g. squirrel for the wind-tunnel curves)")
    fmt = s.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="machine-readable output (keys in the description)")
    fmt.add_argument("--csv", action="store_true", help="the per-sample series as CSV (all: one row per trial)")
    s.add_argument("--out", metavar="DIR", default=None,
                   help="also write the JSON, the CSV and the figures (SVG) into DIR")
    s.add_argument("--mass", type=float, default=None, metavar="KG", help="the animal's mass (a file's own lines "
                                                                         "otherwise)")
    s.add_argument("--area", type=float, default=None, metavar="M2", help="its projected area S (m^2)")
    s.add_argument("--chord", type=float, default=None, metavar="M", help="its chord c (m)")
    s.add_argument("--rho", type=float, default=None, metavar="KG_M3", help="air density (default 1.204)")
    s.add_argument("--knot-spacing", type=float, default=KNOT_SPACING_S, metavar="S",
                   help=f"spacing of the pitch spline's knots in s (default {KNOT_SPACING_S})")
    s.add_argument("--jobs", type=int, default=min(4, os.cpu_count() or 1), metavar="N",
                   help="with 'all': trials fitted in parallel processes (default: the number of cores, at most "
                        "4; the same numbers as one)")
    s.add_argument("--launch", choices=("fit", "film"), default="fit",
                   help="refine the film's launch velocity with the pitch (default) or keep it")
    data_argument(s)
    s.set_defaults(func=cmd_pitch_history)
