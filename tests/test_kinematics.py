"""Kinematic coefficients from filmed glides (paper SI section 4)."""

import numpy as np
import pytest

from glidecore import DataFileError, ParameterError, get_species, simulate
from glidecore.aero import kinematics as K
from glidecore.aero.differentiation import moving_window_slope
from glidecore.io.trials import Selection, Trial, read_trials, select_trials


# --- moving-window derivative ---------------------------------------------------------
def test_window_exact_for_lines_everywhere():
    t = np.arange(200) / 125.0
    y = 3.0 - 2.5 * t
    np.testing.assert_allclose(moving_window_slope(t, y), -2.5, rtol=0, atol=1e-12)
    # any spacing
    tt = np.cumsum(np.random.default_rng(0).uniform(0.5, 1.5, 150))
    np.testing.assert_allclose(moving_window_slope(tt, 0.7 * tt + 1, window=21), 0.7, rtol=0, atol=1e-12)


def test_window_exact_for_parabolas_in_the_interior_and_at_the_window_mean_at_the_ends():
    n, h = 200, 40
    t = np.arange(n) / 125.0
    y = 1.0 + 0.5 * t - 4.9 * t ** 2
    d = moving_window_slope(t, y, window=2 * h + 1)
    interior = slice(h, n - h)
    np.testing.assert_allclose(d[interior], 0.5 - 9.8 * t[interior], rtol=0, atol=1e-11)
    # ends: the half-window grows from h + 1 points; the slope is y' at the window's mean time
    for i in list(range(h)) + list(range(n - h, n)):
        lo, hi = max(0, i - h), min(n, i + h + 1)
        assert d[i] == pytest.approx(0.5 - 9.8 * t[lo:hi].mean(), abs=1e-11)
    assert abs(d[0] - (0.5 - 9.8 * t[0])) > 0.1  # the end bias is real, not hidden
    # second derivative: exact where both passes had centred windows
    acc = moving_window_slope(t, d, window=2 * h + 1)
    np.testing.assert_allclose(acc[2 * h: n - 2 * h], -9.8, rtol=0, atol=1e-10)


def test_window_bad_input():
    t = np.arange(10.0)
    with pytest.raises(ParameterError, match="fewer than the window"):
        moving_window_slope(t, t, window=81)
    with pytest.raises(ParameterError, match="odd integer"):
        moving_window_slope(t, t, window=4)
    with pytest.raises(ParameterError, match="strictly increasing"):
        moving_window_slope(t[::-1], t, window=3)


# --- round trip through the whole pipeline --------------------------------------------
@pytest.mark.parametrize("noise_m, tol_cl, tol_cd", [(0.0, 1e-3, 5e-4), (1e-3, 2e-3, 1e-3)])
def test_round_trip_recovers_known_coefficients(noise_m, tol_cl, tol_cd):
    """Simulate at 125 Hz with the airfoil squirrel's CL, CD, then recover them from positions alone.

    Tolerance where both differentiation windows are centred (>= 80 samples from the ends):
    |dCL| < 1e-3, |dCD| < 5e-4 without noise; < 2e-3 and < 1e-3 with 1 mm position noise.
    """
    recipe = K.KinematicsRecipe()
    model = get_species("squirrel").coefficients()
    res = simulate(model, (8.0, -4.0), 0.0, physical=True, scales=recipe.scales(), height=30.0,
                   dt=1 / 125, t_max=4.0)
    rng = np.random.default_rng(42)
    tr = Trial(1, res.t, res.x + noise_m * rng.standard_normal(res.t.size),
               res.z - 30.0 + noise_m * rng.standard_normal(res.t.size))
    k = K.trial_kinematics(tr, recipe)
    sl = slice(80, -80)
    assert np.ptp(np.rad2deg(k.gamma[sl])) > 2.0  # visits a range of glide angles
    np.testing.assert_allclose(k.cl[sl], model.cl(k.alpha[sl]), rtol=0, atol=tol_cl)
    np.testing.assert_allclose(k.cd[sl], model.cd(k.alpha[sl]), rtol=0, atol=tol_cd)
    np.testing.assert_allclose(k.gamma[sl], res.gamma[sl], rtol=0, atol=np.deg2rad(0.02))
    # and through the binning: bin means against the model averaged over the same samples
    bins = K.bin_by_glide_angle(k.gamma[sl], k.cl[sl], k.cd[sl], np.arange(10.0, 45.0, 1.0))
    for b in (b for b in bins if b.n >= 5):
        g = k.gamma[sl]
        sel = (np.rad2deg(g) >= b.lo_deg) & (np.rad2deg(g) < b.hi_deg)
        assert b.cl_mean == pytest.approx(model.cl(k.alpha[sl][sel]).mean(), abs=tol_cl)
        assert b.cd_mean == pytest.approx(model.cd(k.alpha[sl][sel]).mean(), abs=tol_cd)


def test_force_balance_at_equilibrium_gives_the_coefficients():
    cl, cd = 0.8, 0.3
    # equilibrium: zero acceleration, speed from eq 2.9 in physical units
    m, s, rho, g = 0.1, 0.02, 1.2, 9.81
    gam = np.arctan2(cd, cl)
    v = np.sqrt(2 * m * g / (rho * s * np.hypot(cl, cd)))
    got = K.force_coefficients(v * np.cos(gam), -v * np.sin(gam), 0.0, 0.0, 0.0, m, s, rho, g)
    assert got[0] == pytest.approx(cl, rel=1e-14) and got[1] == pytest.approx(cd, rel=1e-14)
    assert got[2] == pytest.approx(gam, rel=1e-15)


# --- Taylor moment estimate -----------------------------------------------------------
def test_taylor_estimate_matches_monte_carlo():
    rng = np.random.default_rng(7)
    mu = np.array([2.0, 1.0])
    sd = np.array([0.12, 0.06])
    corr = 0.5
    cov = np.array([[sd[0] ** 2, corr * sd[0] * sd[1]], [corr * sd[0] * sd[1], sd[1] ** 2]])
    L, D = rng.multivariate_normal(mu, cov, size=2_000_000).T
    mc_mean, mc_std = np.mean(L / D), np.std(L / D, ddof=1)
    tm, ts = K.taylor_ratio(L, D)
    # neglected 4th-order terms ~ 3 (sd/mu)^4 ~ 4e-5; Monte Carlo standard error ~ 1e-4
    assert tm == pytest.approx(mc_mean, abs=5e-4)
    assert ts == pytest.approx(mc_std, rel=2e-2)
    naive = L.mean() / D.mean()
    assert abs(naive - mc_mean) > 5 * abs(tm - mc_mean)  # the correction matters


# --- the real data --------------------------------------------------------------------
def test_recipe_selection_gives_the_15_trials(data_dir):
    trials = read_trials(data_dir / "kinematics/Bahlman2013/bahlman2013_rsif20120794_supp2.xls")
    assert len(trials) == 60
    assert [t.number for t in select_trials(trials)] == [8, 15, 17, 19, 22, 23, 27, 29, 33, 34, 45, 46, 50, 54, 59]
    assert [t.number for t in select_trials(trials, Selection(end_x_min=17.5))] != \
        [8, 15, 17, 19, 22, 23, 27, 29, 33, 34, 45, 46, 50, 54, 59]
    t19 = trials[19]
    assert t19.n == 314 and t19.x[-1] > 17  # a full-length column keeps all its samples
    t1 = trials[1]
    assert t1.n == 52 and np.all(t1.x != 0)  # blank cells and the zero padding are trimmed
    assert t1.t[1] == pytest.approx(1 / 125)


def test_bin_table_and_kinematic_species(data_dir):
    res = K.analyse(data_dir)
    assert [b.lo_deg for b in res.bins] == list(np.arange(10.0, 44.0, 2.0))
    assert all(b.n > 50 for b in res.bins)
    total = sum(b.n for b in res.bins)
    g = np.rad2deg(np.concatenate([t.gamma for t in res.trials]))
    assert total == np.sum((g >= 10) & (g < 44))
    b = res.bins[5]
    assert b.cl_sem == pytest.approx(b.cl_std / np.sqrt(b.n), rel=1e-14)
    assert b.lo_deg <= np.rad2deg(b.gamma_mean) < b.hi_deg
    m = get_species("kinematic_squirrel").coefficients(data_dir)
    use = [b for b in res.bins if b.n >= 2]
    np.testing.assert_allclose(m.lift.values, [b.cl_mean for b in use])
    assert m.lift.residual() <= 1e-4 * (1 + 1e-3)
    t22 = get_species("squirrel_trial_22").coefficients(data_dir)
    assert 10 < t22.alpha_range_deg[0] < 12 and 40 < t22.alpha_range_deg[1] < 44


def test_trial_velocity_in_rescaled_units(data_dir):
    res = K.analyse(data_dir)
    k = res.trial(54)
    sc = res.recipe.scales()
    assert sc.epsilon == pytest.approx(1.204 * 0.169 * 0.0154 / (2 * 0.0927), rel=1e-14)
    t, vx, vz = k.rescaled_velocity(sc)
    np.testing.assert_allclose(vx * np.sqrt(0.169 * 9.81 / sc.epsilon), k.vx, rtol=1e-14)
    assert 0.3 < np.median(np.hypot(vx, vz)) < 1.5  # rescaled speeds of order one


@pytest.mark.slow
def test_kinematics_cli_json(run_cli):
    import json

    r = run_cli("kinematics", "--json")
    out = json.loads(r.stdout)
    assert out["trials"] == [8, 15, 17, 19, 22, 23, 27, 29, 33, 34, 45, 46, 50, 54, 59]
    keys = ["lo_deg", "hi_deg", "n", "gamma_mean_deg", "cl_mean", "cl_std", "cl_sem", "cd_mean", "cd_std",
            "cd_sem", "clcd_taylor_mean", "clcd_taylor_std", "clcd_ratio_of_means"]
    assert list(out["bins"][0]) == keys and len(out["bins"]) == 17
    lib = K.analyse().bins
    assert out["bins"][3]["cl_mean"] == pytest.approx(lib[3].cl_mean, rel=1e-15)
    r = run_cli("kinematics", "--trials", "22,54", "--csv")
    assert r.returncode == 0 and r.stdout.startswith("lo_deg,hi_deg,n,gamma_mean_deg")
    r = run_cli("kinematics", "--trials", "22,x")
    assert r.returncode == 2 and "comma-separated" in r.stderr


# --- bad spreadsheets -----------------------------------------------------------------
def _write_xls(path, columns, sheet="Sheet1"):
    import xlwt

    wb = xlwt.Workbook()
    ws = wb.add_sheet(sheet)
    for c, (head, vals) in enumerate(columns):
        ws.write(0, c, head)
        for r, v in enumerate(vals, start=1):
            if v is not None:
                ws.write(r, c, v)
    wb.save(str(path))
    return path


def _glide(n=120):
    t = np.arange(n) / 125.0
    return list(3.0 + 7.0 * t), list(-1.0 - 2.0 * t - 1.0 * t ** 2)


def test_xls_missing_sheet(tmp_path):
    x, z = _glide()
    p = _write_xls(tmp_path / "a.xls", [("'Caribou_Trial_01_Xvalues'", x), ("'Caribou_Trial_01_Zvalues'", z)],
                   sheet="Other")
    with pytest.raises(DataFileError, match="missing sheet 'Sheet1'"):
        read_trials(p)


def test_xls_text_and_gap(tmp_path):
    x, z = _glide()
    z_text = z[:10] + ["oops"] + z[11:]
    p = _write_xls(tmp_path / "b.xls", [("Caribou_Trial_03_Xvalues", x), ("Caribou_Trial_03_Zvalues", z_text)])
    with pytest.raises(DataFileError, match=r"trial 3: cell B12 is not a number$"):
        read_trials(p)
    x_gap = x[:50] + [None, None] + x[52:]
    p = _write_xls(tmp_path / "c.xls", [("Caribou_Trial_04_Xvalues", x_gap), ("Caribou_Trial_04_Zvalues", z)])
    with pytest.raises(DataFileError, match=r"trial 4: gap in the middle of the data: blank cell A52"):
        read_trials(p)
    # trailing zero padding after blanks is the file's own layout, not a gap
    pad = x[:80] + [None] * 5 + [0.0] * 3
    padz = z[:80] + [None] * 5 + [0.0] * 3
    p = _write_xls(tmp_path / "d.xls", [("Caribou_Trial_05_Xvalues", pad), ("Caribou_Trial_05_Zvalues", padz)])
    assert read_trials(p)[5].n == 80


def test_short_trial_and_zero_velocity(tmp_path):
    x, z = _glide(60)
    p = _write_xls(tmp_path / "e.xls", [("Caribou_Trial_07_Xvalues", x), ("Caribou_Trial_07_Zvalues", z)])
    with pytest.raises(ParameterError, match="trial 7: 60 samples are fewer than the window of 81"):
        K.analyse(path=p, trials=[7])
    still = [2.0] * 100
    p = _write_xls(tmp_path / "f.xls", [("Caribou_Trial_09_Xvalues", still), ("Caribou_Trial_09_Zvalues", still)])
    with pytest.raises(ParameterError, match="trial 9: zero velocity at sample 0"):
        K.analyse(path=p, trials=[9])


def test_not_a_spreadsheet(tmp_path):
    p = tmp_path / "g.xls"
    p.write_text("hello")
    with pytest.raises(DataFileError, match="not a readable .xls"):
        read_trials(p)
