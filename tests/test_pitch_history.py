"""Pitch histories of filmed glides (issue 23): the pipeline checked against synthetic glides of known pitch, the
fit's machinery against the library (moving window, integrator, gradients, FMU), the trajectory file reader,
the command line and the figures. The 15-trial run is marked slow."""

import json
import math

import numpy as np
import pytest

from glidecore.analysis import pitch_history as ph
from glidecore.analysis import trajectory_file as tf
from glidecore.errors import DataFileError, GlideError, ParameterError

DEG = 180.0 / math.pi
d = np.deg2rad

#: the synthetic truths: a constant, a ramp, a sine of 0.5 Hz and 3 deg, a step (pitch in rad, t in s)
CASES = {
    "constant": lambda t: d(2.0),
    "ramp": lambda t: d(-2.0 + 3.0 * t),
    "sine": lambda t: d(1.0 + 3.0 * math.sin(2 * math.pi * 0.5 * t)),
    "step": lambda t: d(0.0 if t < 1.0 else 4.0),
}
#: noise levels: multiples of the film's position noise (estimated from the 15 trials' residuals)
FACTORS = (1, 4, 16)
#: the stated accuracy: RMS error (deg) of the recovered pitch away from the glide's ends (0.2 s) and, for the
#: step, away from the step (0.3 s), at each noise level. Observed values are 2-4 times smaller.
TOLERANCE_DEG = {
    "constant": {1: 0.02, 4: 0.03, 16: 0.06},
    "ramp": {1: 0.02, 4: 0.03, 16: 0.08},
    "sine": {1: 0.06, 4: 0.12, 16: 0.25},
    "step": {1: 0.6, 4: 0.6, 16: 0.6},
}
#: ... and over the whole glide, ends included (deg)
TOLERANCE_ALL_DEG = {"constant": 0.1, "ramp": 0.1, "sine": 0.5, "step": 1.5}


@pytest.fixture(scope="module")
def noise():
    return ph.film_noise()


@pytest.fixture(scope="module")
def model():
    from glidecore.species import get_species

    return get_species("kinematic_squirrel").coefficients()


_RUNS = {}


def recovered(case, factor, noise):
    """(history, truth at the samples, core mask) of a synthetic glide, computed once per session."""
    key = (case, factor)
    if key not in _RUNS:
        f = CASES[case]
        tr = ph.synthetic_glide(f, noise=noise, factor=factor, seed=1)
        h = ph.pitch_history(tr)
        truth = np.array([f(t) for t in tr.t])
        tau = tr.t - tr.t[0]
        core = (tau > 0.2) & (tau < tr.duration - 0.2)
        if case == "step":
            core &= np.abs(tau - 1.0) > 0.3
        _RUNS[key] = (h, truth, core)
    return _RUNS[key]


def rms_deg(a):
    return float(np.sqrt(np.mean(np.square(a)))) * DEG


# --- the machinery --------------------------------------------------------------------------------------------
def test_window_matrix_is_the_moving_window():
    from glidecore.aero.differentiation import moving_window_slope

    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.005, 0.01, 200))
    y = np.sin(3 * t) + rng.standard_normal(200) * 1e-3
    W = ph.window_matrix(t, 81)
    assert np.allclose(W @ y, moving_window_slope(t, y, 81), rtol=0, atol=1e-12)
    assert np.allclose(W @ np.ones(200), 0.0, atol=1e-10)  # a slope ignores a constant offset


def test_noise_estimate_recovers_a_known_noise(noise):
    # the film's noise: sub-millimetre, growing along the glide (SI section 4 says so)
    assert 1e-4 < noise.rms_x < 2e-3 and 3e-5 < noise.rms_z < 1e-3
    assert noise.x[1] > 0 and noise.z[1] > 0
    tr = ph.synthetic_glide(CASES["constant"], noise=noise, factor=16, seed=5)
    sx = ph.local_noise(tr.x)
    want = 16 * noise.sigma((tr.t - tr.t[0]) / tr.duration)[0]
    assert np.median(sx / want) == pytest.approx(1.0, abs=0.2)


@pytest.mark.parametrize("data", ["position", "velocity"])
def test_drive_matches_the_library_and_its_gradient_is_exact(model, data):
    from glidecore.simulation import simulate

    tr = ph.synthetic_glide(CASES["sine"], factor=0)
    kin = ph.film_kinematics(tr)
    prob = ph._Problem(tr, kin, model, "fit", data=data)
    spl = ph.PitchSpline.uniform(tr.duration)
    pitch = ph._Pitch("spline", spl)
    rng = np.random.default_rng(0)
    launch = prob.launch0 + np.array([0.01, -0.02, 0.05, -0.03])
    p = np.concatenate([d(1.0 + rng.standard_normal(pitch.n)), prob.launch_parameters(launch)])
    assert p.size == pitch.n + (4 if data == "position" else 2)  # positions fitted: the launch position too
    x0, z0 = (launch[0], launch[1]) if data == "position" else (prob.launch0[0], prob.launch0[1])
    fit, r = prob.evaluate(pitch, p, penalty=True, lam=10.0)
    # the residual vector without the sensitivities is the same vector
    assert np.array_equal(prob.evaluate(pitch, p, penalty=True, lam=10.0, sens=False)[1], r)
    # the RK4 glide (2 steps per 8 ms sample) equals simulate (adaptive, rtol 1e-10) at the samples
    s = spl.with_coefficients(p[:pitch.n])
    lib = simulate(model, tuple(p[-2:]), lambda t: float(s(t)), physical=True, scales=tr.scales(),
                   t_max=tr.duration, dt=1 / 125, x0=x0)
    m = min(lib.t.size, tr.n)
    assert np.max(np.abs(lib.vx[:m] - fit.states[:m, 2])) < 1e-7
    assert np.max(np.abs(lib.z[:m] + z0 - fit.states[:m, 1])) < 1e-7
    # the residual rows: model minus film, positions or the moving window's velocities, over their noise sd
    W = kin.W
    want = (np.concatenate([fit.states[:, 0] - tr.x, fit.states[:, 1] - tr.z]) if data == "position" else
            np.concatenate([W @ fit.states[:, 0] - kin.vx, W @ fit.states[:, 1] - kin.vz]))
    assert np.allclose(r[:2 * tr.n], want / prob.sd, rtol=1e-12, atol=1e-12)
    # forward sensitivities = central differences of the residual vector
    for j in (0, pitch.n // 2, pitch.n, p.size - 1):
        q = p.copy()
        q[j] += 1e-6
        rp = prob.evaluate(pitch, q, True, lam=10.0)[1]
        q[j] -= 2e-6
        rm = prob.evaluate(pitch, q, True, lam=10.0)[1]
        num = (rp - rm) / 2e-6
        assert np.max(np.abs(fit.J[:, j] - num)) <= 1e-5 * np.max(np.abs(fit.J))


def test_pointwise_step_finds_the_pitch_of_a_glide(noise, model):
    """Step 1 alone: biased by the 81-point window's smoothing of the accelerations (about 1-2 deg), which step 2
    removes."""
    tr = ph.synthetic_glide(CASES["constant"], noise=noise, factor=1, seed=1)
    kin = ph.film_kinematics(tr)
    pw = ph.pointwise_pitch(kin, model)
    core = slice(40, -40)
    assert abs(np.median(pw.theta[core]) * DEG - 2.0) < 1.0
    assert np.all(np.isfinite(pw.residual)) and np.all(pw.distance >= 0)
    lo, hi = model.alpha_range
    assert np.all((pw.alpha >= lo - 1e-12) & (pw.alpha <= hi + 1e-12))


# --- the truth: synthetic glides ------------------------------------------------------------------------------
#: every case at every level, except the step at 4x (its error is its smoothing, the same at every level)
RUNS = [(c, f) for c in CASES for f in FACTORS if not (c == "step" and f == 4)]


@pytest.mark.parametrize("case,factor", RUNS)
@pytest.mark.slow
def test_synthetic_glide_recovers_the_pitch(case, factor, noise):
    h, truth, core = recovered(case, factor, noise)
    err = h.theta - truth
    assert rms_deg(err[core]) <= TOLERANCE_DEG[case][factor], (case, factor, rms_deg(err[core]))
    if factor == 1:
        assert rms_deg(err) <= TOLERANCE_ALL_DEG[case]
    # the fitted glide stays inside the data range and reproduces the film far better than pitch 0 would
    assert h.comparisons["history"].outside_s == 0.0
    assert h.comparisons["history"].rms_v <= h.comparisons["pitch_0"].rms_v
    assert np.all(h.theta_sd > 0)


@pytest.mark.parametrize("case", ["constant", "ramp", "sine"])
@pytest.mark.slow
def test_error_shrinks_with_the_noise(case, noise):
    """For the smooth truths the error falls with the noise (the step's is its smoothing: the same at every level)."""
    errs = []
    for f in FACTORS:
        h, truth, core = recovered(case, f, noise)
        errs.append(rms_deg((h.theta - truth)[core]))
    assert errs[0] < errs[-1] and errs[1] < errs[-1], errs


def test_band_covers_the_truth_for_smooth_pitches(noise):
    for case in ("constant", "ramp"):
        h, truth, core = recovered(case, 16, noise)
        lo, hi = h.band()
        assert np.mean((truth >= lo) & (truth <= hi)) >= 0.9
    h, truth, core = recovered("sine", 16, noise)
    lo, hi = h.band()
    assert np.mean(((truth >= lo) & (truth <= hi))[core]) >= 0.6


def test_constant_and_effort(noise):
    h, truth, core = recovered("constant", 4, noise)
    assert h.constant_pitch * DEG == pytest.approx(2.0, abs=0.05)
    e = h.effort
    assert e.range_deg < 0.3 and e.total_variation_deg < 0.5 and e.mean_deg == pytest.approx(2.0, abs=0.05)
    # pitch 2 deg is beyond no critical pitch of the kinematic squirrel nearest 0 from above (5.621 deg) but beyond
    # the Hopf point at -0.755 deg it is not either: the whole glide lies inside the window
    assert e.window_deg[0] == pytest.approx(-0.755, abs=0.01) and e.window_deg[1] == pytest.approx(5.621, abs=0.01)
    assert e.outside_window_s == 0.0
    h2, _, _ = recovered("ramp", 4, noise)
    e2 = h2.effort
    assert e2.range_deg == pytest.approx(6.0, abs=0.3)           # -2 to +4 deg over 2 s
    assert e2.total_variation_deg == pytest.approx(6.0, abs=0.3)
    below = [b for b in e2.beyond if b["side"] == "below"][0]
    assert below["seconds"] == pytest.approx((2.0 - 0.755) / 3.0, abs=0.05)  # ramp below -0.755 deg until t = 0.415 s
    d_ = h2.as_dict()
    json.dumps(d_, allow_nan=False)
    assert d_["summary"]["range_deg"] == pytest.approx(e2.range_deg)
    assert set(d_["comparisons"]) == {"history", "pitch_0", "constant"}


def test_fmu_driven_by_the_history_equals_the_library(noise, tmp_path):
    """The fitted theta(t) as the FMU's pitch input table (fmpy): the same glide as the library's to 1e-6."""
    from glidecore.fmu.build import cached_fmu
    from glidecore.fmu.pitch_drive import drive_fmu

    h, _, _ = recovered("sine", 1, noise)
    path = cached_fmu("kinematic_squirrel", 2)
    chk = drive_fmu(h, path, step=1e-3)
    assert chk.n > 1900
    assert chk.max_rel < 1e-6, chk.as_dict()
    assert max(chk.max_abs.values()) < 1e-6
    assert chk.library_vs_fit < 1e-6  # the fit's own RK4 glide is the library's too
    table = h.fmu_input(1e-3)
    assert table.dtype.names == ("time", "pitch") and table["time"][0] == 0.0


# --- a real trial ---------------------------------------------------------------------------------------------
def test_trial_54_pointwise(model):
    """Step 1 on a film: the measured coefficients lie off the pooled curves (what pitch alone cannot explain)."""
    tr = ph.trial_trajectory(54)
    kin = ph.film_kinematics(tr)
    pw = ph.pointwise_pitch(kin, model)
    assert 0.05 < np.median(pw.distance) < 0.3
    assert abs(np.median(pw.theta) * DEG) < 10.0
    assert 0.0 < np.mean(pw.at_edge) < 0.6


@pytest.fixture(scope="module")
def trial_54():
    return ph.pitch_history(54)


@pytest.mark.slow
def test_trial_54(trial_54):
    h = trial_54
    c = h.comparisons
    assert c["history"].outside_s == 0.0 and c["pitch_0"].outside_s > 0.0  # pitch 0 leaves the data range
    assert 0.0 < h.error_reduction < 1.0
    assert c["history"].rms_v < c["pitch_0"].rms_v
    assert abs(h.effort.mean_deg) < 10.0 and h.effort.range_deg < 40.0


@pytest.mark.slow
def test_fifteen_trials_mean_pitch_is_near_zero(trial_54):
    """The pooled coefficients were fitted at pitch 0: over the 15 trials the pitch histories average near 0."""
    res = ph.trial_histories(progress=False, jobs=2)
    assert len(res.histories) == 15 and [h.trial for h in res.histories] == ph.selected_trials()
    lo, hi = res.binned_mean_pitch_interval_deg
    assert abs(res.binned_mean_pitch_deg) < 2.0 and lo < res.binned_mean_pitch_deg < hi
    assert abs(res.constant_pitch_deg) < 2.0
    # the data-range penalty is soft: where a film pushes against an end of the curves (trials 19 and 27) the
    # fitted angle of attack passes the end by a hair for a few samples
    assert all(h.comparisons["history"].outside_s < 0.05 for h in res.histories)
    reds = [h.error_reduction for h in res.histories if h.error_reduction is not None]
    assert len(reds) == 15 and np.mean(reds) > 0.1  # pitch 0 fits no film within its noise
    # no film is flown by the pooled curves within its noise, and every fit says so (issue 29)
    assert all(not h.fit_check.reliable and h.kappa2 > 4 for h in res.histories)
    json.dumps(res.as_dict(), allow_nan=False)
    # two worker processes give the numbers of one: trial 54 as fitted in this process
    h54 = next(h for h in res.histories if h.trial == 54)
    assert np.array_equal(h54.theta, trial_54.theta) and np.array_equal(h54.model, trial_54.model)
    with pytest.raises(ph.ParameterError, match="jobs must be a whole number"):
        ph.trial_histories(jobs=0)


# --- a user's trajectory file ---------------------------------------------------------------------------------
def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


SIZES = "# mass_kg = 0.0927\n# area_m2 = 0.0154\n# chord_m = 0.169\n"


def test_trajectory_file_round_trip_and_units(tmp_path):
    tr = ph.trial_trajectory(54)
    p = tf.write_trajectory_csv(tmp_path / "g.csv", tr)
    back = tf.read_trajectory_csv(p)
    assert np.allclose(back.x, tr.x, atol=1e-8) and back.mass == pytest.approx(0.0927)
    rows = "".join(f"{1000 * t:.3f},{100 * x:.6f},{1000 * z:.6f}\n" for t, x, z in zip(tr.t, tr.x, tr.z))
    q = _write(tmp_path / "cm.csv", "# mass_g = 92.7\n# area_cm2 = 154\n# chord_cm = 16.9\n"
                                    "t (ms),x [cm],z_mm\n" + rows)
    b2 = tf.read_trajectory_csv(q)
    assert np.allclose(b2.t, tr.t, atol=1e-9) and np.allclose(b2.z, tr.z, atol=1e-8)
    assert b2.area == pytest.approx(0.0154) and b2.chord == pytest.approx(0.169)
    b3 = tf.read_trajectory_csv(q, mass=0.1)
    assert b3.mass == 0.1


GOOD_ROWS = "".join(f"{0.008 * i:.3f},{3 + 0.06 * i:.4f},{-1.5 - 0.05 * i:.4f}\n" for i in range(90))
BAD = {
    "no header": ("1,2,3\n" + GOOD_ROWS, "line 1: expected a header"),
    "no unit": ("t,x,z\n" + GOOD_ROWS, "no unit"),
    "unknown unit": ("t_s,x_SECRET,z_m\n" + GOOD_ROWS, "the unit of the x column is not one of m, cm, mm"),
    "unknown column": ("t_s,SECRET_m,z_m\n" + GOOD_ROWS, "column 2: expected one of t_s"),
    "bad unit": ("t_s,x_ft,z_m\n" + GOOD_ROWS, "not one of m, cm, mm"),
    "two columns": ("t_s,x_m\n" + GOOD_ROWS, "expected 3 columns"),
    "twice": ("t_s,x_m,x_m\n" + GOOD_ROWS, "exactly one x column"),
    "too few rows": ("t_s,x_m,z_m\n0,1,2\n0.1,1,2\n", "at least 81"),
    "text cell": ("t_s,x_m,z_m\n" + GOOD_ROWS.replace("3.4200", "SECRET"), "line 9, column x: not a number"),
    "nan": ("t_s,x_m,z_m\n" + GOOD_ROWS.replace("3.4200", "nan"), "line 9, column x: not finite"),
    "extra cell": ("t_s,x_m,z_m\n" + GOOD_ROWS.replace("3.4200,", "3.42,SECRET,"), "line 9: expected 3 columns"),
    "time order": ("t_s,x_m,z_m\n" + GOOD_ROWS.replace("0.056,", "0.040,"), "line 9: the time is not later"),
    "size unit": ("# mass_lb = 0.2\nt_s,x_m,z_m\n" + GOOD_ROWS, "line 1: the unit of the mass"),
    "size value": ("# mass_kg = SECRET\nt_s,x_m,z_m\n" + GOOD_ROWS, "line 1: the mass is not a number"),
    "missing sizes": ("t_s,x_m,z_m\n" + GOOD_ROWS, "mass, area, chord missing"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_trajectory_files_get_clear_errors(name, tmp_path):
    text, expected = BAD[name]
    p = _write(tmp_path / "bad.csv", (SIZES if "size" not in name else "") + text)
    with pytest.raises(DataFileError) as exc:
        tf.read_trajectory_csv(p)
    msg = str(exc.value)
    assert str(p) in msg and "SECRET" not in msg
    if "size" not in name:  # the three size lines come first
        expected = expected.replace("line 1:", "line 4:").replace("line 9", "line 12")
    assert expected in msg, msg


def test_trajectory_file_that_is_not_a_file(tmp_path):
    with pytest.raises(DataFileError, match="folder"):
        tf.read_trajectory_csv(tmp_path)
    with pytest.raises(DataFileError, match="does not exist"):
        tf.read_trajectory_csv(tmp_path / "none.csv")
    with pytest.raises(DataFileError, match="empty"):
        tf.read_trajectory_csv(_write(tmp_path / "e.csv", ""))


def test_trajectory_checks():
    t = np.arange(100) * 0.008
    with pytest.raises(ParameterError, match="mass"):
        ph.Trajectory(t, t, t, -1.0, 0.01, 0.1)
    with pytest.raises(ParameterError, match="increase"):
        ph.Trajectory(t[::-1], t, t, 0.1, 0.01, 0.1)
    with pytest.raises(ParameterError, match="fewer than the moving window"):
        ph.film_kinematics(ph.Trajectory(t[:50], t[:50], t[:50], 0.1, 0.01, 0.1))
    with pytest.raises(ParameterError, match="launch"):
        ph.pitch_history(ph.Trajectory(t, t, -t, 0.1, 0.01, 0.1), launch="guess")


# --- the command line and the figures -------------------------------------------------------------------------
def _parser():
    from glidecore.cli import pitch_history as cph
    from glidecore.cli.common import Parser, data_argument

    p = Parser(prog="glide")
    data_argument(p, top=True)
    sub = p.add_subparsers(dest="command", required=True)
    cph.add_parsers(sub)
    return p


@pytest.mark.slow
def test_cli_on_a_users_file(tmp_path, capsys, noise):
    tr = ph.synthetic_glide(CASES["ramp"], noise=noise, factor=4, seed=2)
    p = tf.write_trajectory_csv(tmp_path / "my glide.csv", tr)
    args = _parser().parse_args(["pitch-history", str(p), "--json", "--out", str(tmp_path / "out")])
    assert args.func(args) == 0
    d_ = json.loads(capsys.readouterr().out)
    assert d_["label"] == "my glide.csv" and d_["trial"] is None and d_["species"] == "kinematic_squirrel"
    assert d_["summary"]["mean_pitch_deg"] == pytest.approx(1.0, abs=0.1)
    assert len(d_["series"]["theta_deg"]) == tr.n
    names = sorted(x.name for x in (tmp_path / "out").iterdir())
    assert names == ["pitch_history_my_glide.csv", "pitch_history_my_glide.json", "pitch_history_my_glide.svg",
                     "pitch_history_my_glide_bifurcation.svg", "pitch_history_my_glide_vpd.svg"]
    args = _parser().parse_args(["pitch-history", str(p), "--csv"])
    assert args.func(args) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("t_s,theta_deg,theta_lo_deg,theta_hi_deg") and len(lines) == tr.n + 1


def test_cli_arguments_and_errors(tmp_path):
    from glidecore.cli.pitch_history import _glide

    p = _parser()
    a = p.parse_args(["pitch-history", "54"])
    assert _glide(a) == 54 and a.coefficients == "kinematic_squirrel" and a.launch == "fit"
    assert _glide(p.parse_args(["pitch-history", "trial_22", "--coefficients", "squirrel"])) == 22
    assert _glide(p.parse_args(["pitch-history", "all"])) == "all"
    with pytest.raises(SystemExit):
        p.parse_args(["pitch-history", "54", "--json", "--csv"])
    bad = _write(tmp_path / "b.csv", "t_s,x_m,z_m\n1,2\n")
    a = p.parse_args(["pitch-history", str(bad)])
    with pytest.raises(GlideError, match="b.csv"):
        a.func(a)


def test_figures(noise, model):
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    from glidecore.report import pitch_history_figures as pf

    h, _, _ = recovered("sine", 4, noise)
    for fig in (pf.history_figure(h), pf.bifurcation_path_figure(h, model), pf.vpd_history_figure(h, model),
                pf.overview_figure([h, h])):
        assert isinstance(fig, Figure)
    fig = pf.bifurcation_path_figure(h, model)
    assert any(isinstance(c, LineCollection) for c in fig.axes[0].collections)
    # the pitch axis holds the whole history, and is not stretched by a band that runs off at a film's end
    lo, hi = pf.pitch_limits_deg(h)
    th = h.theta * np.degrees(1.0)
    span = np.ptp(np.append(th, [0.0, h.constant_pitch * np.degrees(1.0)]))
    assert lo < th.min() and th.max() < hi and hi - lo <= 2 * max(span, 5.0) + 1e-9
    assert pf.history_figure(h).axes[0].get_ylim() == (lo, hi)
    assert pf.overview_figure([h, h]).axes[0].get_ylim() == (lo, hi)


# --- issue 29: metrics that say when they do not apply, and misfits said -------------------------------------
def test_effort_window_is_around_the_pitch_flown():
    """A glider whose stable branch lies at negative pitch: the window is the interval of critical pitches around
    the pitch the glide flies (-5 deg), not the one around 0 (which the glide never enters)."""
    spl = ph.PitchSpline.uniform(2.0, coefficients=None)
    spl = spl.with_coefficients(np.full(spl.coefficients.size, d(-5.0)))
    crit = [("fold", d(-8.0)), ("Hopf", d(-2.0)), ("fold", d(3.0))]
    e = ph.control_effort(spl, 0.0, 2.0, crit)
    assert e.centre_deg == pytest.approx(-5.0, abs=1e-9)
    assert e.window_deg[0] == pytest.approx(-8.0) and e.window_deg[1] == pytest.approx(-2.0)
    assert e.outside_window_s == 0.0
    assert [b["side"] for b in e.beyond] == ["below", "above", "above"]
    assert [b["seconds"] for b in e.beyond] == [0.0, 0.0, 0.0]
    # a ramp from -5 to +1 deg: it crosses the Hopf point at -2 deg at t = 1 s, its median pitch; the Hopf point is
    # at the centre, so it bounds the window from below and the ramp spends 1 s beyond... above it
    knots = spl.knots
    from scipy.interpolate import make_lsq_spline

    t = np.linspace(0, 2, 201)
    c = make_lsq_spline(t, d(-5.0 + 3.0 * t), knots, k=3).c
    e2 = ph.control_effort(spl.with_coefficients(c), 0.0, 2.0, crit)
    assert e2.centre_deg == pytest.approx(-2.0, abs=1e-6)
    hopf = next(b for b in e2.beyond if b["kind"] == "Hopf")
    assert hopf["seconds"] == pytest.approx(1.0, abs=2e-3)
    d_ = e2.as_dict()
    assert set(ph.EFFORT_DEFINITIONS) <= set(d_["definitions"]) and "centre_deg" in d_


@pytest.mark.slow
def test_error_removed_is_na_when_pitch_0_fits(noise, capsys):
    """A glide whose true pitch is 0: pitch 0 fits within the noise, so "error removed" is n/a (the issue: it
    printed -161380 %), in the result, the JSON and the text."""
    tr = ph.synthetic_glide(lambda t: 0.0, noise=noise, factor=1, seed=3)
    h = ph.pitch_history(tr)
    assert h.pitch_0_noise_ratio <= 1.0 and h.error_reduction is None
    d_ = h.as_dict(series=False)
    assert d_["error_reduction"] is None and d_["summary"]["error_reduction"] is None
    assert "error_reduction" in d_["definitions"] and "band" in d_["definitions"]
    json.dumps(d_, allow_nan=False)
    from glidecore.cli.pitch_history import _print_one

    _print_one(h)
    out = capsys.readouterr().out
    assert "error removed: n/a (pitch 0 already fits within the film's noise" in out and "%" not in out.split(
        "error removed")[1].split(";")[0]
    assert "fit consistent with the film's noise" in out
    # and a glide at 2 deg is not n/a: pitch 0 leaves far more than the noise
    h2, _, _ = recovered("constant", 1, noise)
    assert h2.pitch_0_noise_ratio > 10 and 0.9 < h2.error_reduction < 1.0


@pytest.mark.slow
def test_issue_misfit_is_said_and_not_chased(capsys):
    """The issue's case: a glide flown with an interpolating fit of the wind-tunnel squirrel's points and analysed
    with its default (smoothed) fit. The text, the JSON and the summary row say the fit is unreliable with kappa^2
    and the likely cause, and the history does not oscillate (the issue's: 2 Hz, up to 270 deg/s)."""
    from benchmarks.pitch_history_coverage import curves

    tr = ph.synthetic_glide(lambda t: d(1.0 + 3.0 * math.sin(math.pi * t)), species=curves("squirrel interpolated"),
                            factor=1, seed=1)
    h = ph.pitch_history(tr, "squirrel")
    fc = h.fit_check
    assert not fc.reliable and fc.kappa2 > 100 and fc.distance_sd > 3
    assert "curves do not match" in fc.cause
    d_ = h.as_dict(series=False)
    assert d_["fit_check"]["reliable"] is False and d_["fit_check"]["kappa2"] == pytest.approx(h.kappa2)
    assert d_["summary"]["reliable"] is False and d_["summary"]["fit_check"].startswith("fit UNRELIABLE")
    from glidecore.cli.pitch_history import _print_one

    _print_one(h)
    lines = [x for x in capsys.readouterr().out.splitlines() if "UNRELIABLE" in x]
    assert len(lines) == 1 and f"kappa^2 = {h.kappa2:.3g}" in lines[0] and "curves do not match" in lines[0]
    assert h.effort.max_rate_deg_s < 30.0
    assert h.discrepancy is not None and h.discrepancy.structured
