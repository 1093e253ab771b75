"""Curves from the real world (issue 18): airfoil and finite-wing polars made with AeroSandbox/NeuralFoil
(tests/data/polars, see make_polars.py there) through fitting, fit quality, robustness verdicts and the CLI."""

import json
from pathlib import Path

import numpy as np
import pytest

from glidecore import load_species_file
from glidecore.aero.fitquality import GAMMA_TOLERANCE_DEG, LD_TOLERANCE, fit_quality
from glidecore.aero.fitting import noise_sigma, resolve_smoothing
from glidecore.analysis.bifurcation import critical_points
from glidecore.analysis.equilibria import equilibria
from glidecore.analysis.robustness import PITCH_TOLERANCE_DEG, alternative_models, robustness

POLARS = Path(__file__).parent / "data" / "polars"
AIRFOILS = ("naca0012", "naca4412", "naca0006", "e387")
ALL = AIRFOILS + tuple(f"{a}_ar6" for a in AIRFOILS)
FINE = ("naca0012", "naca4412", "e387")


def polar(name):
    return load_species_file(POLARS / f"{name}.csv")


def raw(name):
    t = np.genfromtxt(POLARS / f"{name}.csv", delimiter=",", names=True)
    return t["alpha_deg"], t["cl"], t["cd"]


@pytest.mark.parametrize("name", ALL)
def test_auto_fit_keeps_max_ld_and_the_best_glide(name):
    """The done-criterion of issue 18: the fit changes max L/D by less than 1 %. Checked against the CSV's own
    points read independently (numpy), not the fitted model's copy of them."""
    a, cl, cd = raw(name)
    q = fit_quality(polar(name).coefficients())
    assert q.max_ld_data == pytest.approx(np.max(cl / cd), rel=1e-12)
    assert abs(q.ld_change) < LD_TOLERANCE and not q.warnings
    assert abs(q.best_glide_fit_deg - np.degrees(np.arctan2(1.0, np.max(cl / cd)))) < GAMMA_TOLERANCE_DEG
    assert q.drag_rms_relative < 0.01  # the drag fit stays within 1 % of the minimum drag (rms)


def test_the_paper_s_absolute_smoothing_biases_airfoil_drag():
    """What the issue measured: s = 1e-4 smooths an airfoil's drag by several % of its minimum and moves max
    L/D by more than the tolerance, which the fit quality reports as a warning."""
    import dataclasses

    from glidecore.aero.fitting import build_model

    sp = polar("e387")
    old = build_model(dataclasses.replace(sp.recipe, smoothing=1e-4), sp.base_dir)
    q = fit_quality(old)
    assert q.ld_change < -0.05 and any("max L/D" in w for w in q.warnings)


def test_noise_estimate_finds_the_noise_it_is_given():
    """sigma from 4th divided differences: zero for a smooth curve at rounding level, the added noise
    within 25 % (median of 20 draws), at any spacing of the angles."""
    rng = np.random.default_rng(1)
    a = np.sort(rng.uniform(-0.2, 1.0, 120))
    y = 0.3 + np.sin(2 * a) + 0.2 * a ** 3
    assert noise_sigma(a, y) < 1e-6
    for sigma in (1e-3, 1e-2):
        est = np.median([noise_sigma(a, y + rng.normal(0, sigma, a.size)) for _ in range(20)])
        assert est == pytest.approx(sigma, rel=0.25)
    assert resolve_smoothing("interpolate", a, y) == 0.0 and resolve_smoothing(0.5, a, y) == 0.5
    assert resolve_smoothing("auto", a, y) < 1e-12  # a smooth curve is (all but) interpolated
    cubic = 0.1 + a - 0.3 * a ** 3  # 4th differences vanish to rounding: interpolated exactly
    assert resolve_smoothing("auto", a, cubic) == 0.0


def test_noisy_points_are_smoothed_by_their_scatter():
    """With scatter 0.01 the auto fit's residual is of the scatter's size: neither interpolating the noise
    nor smoothing the curve away."""
    rng = np.random.default_rng(2)
    a = np.deg2rad(np.arange(-10, 61, 1.0))
    true = 0.3 + np.sin(2 * a)
    y = true + rng.normal(0, 0.01, a.size)
    from glidecore.aero.fitting import fit_spline

    fit = fit_spline(np.rad2deg(a), y, 3, "auto", "noisy")
    rms = np.sqrt(np.mean((fit.spline(a) - y) ** 2))
    assert 0.005 < rms < 0.015
    assert np.sqrt(np.mean((fit.spline(a) - true) ** 2)) < 0.01  # closer to the truth than the points are


@pytest.mark.parametrize("name", ALL)
def test_every_feature_has_a_verdict_and_hopf_points_a_criticality_verdict(name):
    model = polar(name).coefficients()
    diag = critical_points(model)
    rob = robustness(model, diag)
    assert len(rob.features) == len(diag.folds) + len(diag.hopf)
    for h in diag.hopf:
        v = rob.for_feature("hopf", np.degrees(h.pitch))
        assert v.criticality_verdict in ("confirmed", "uncertain")
        if v.criticality_verdict == "confirmed":  # the quintic refit has it, with the same sign of l1
            q = critical_points(alternative_models(model)["quintic"])
            near = min(q.hopf, key=lambda x: abs(x.pitch - h.pitch))
            assert near.criticality == h.criticality
    for f in diag.folds:
        assert rob.for_feature("fold", np.degrees(f.pitch)).verdict in ("robust", "fit-dependent")


@pytest.mark.parametrize("name", FINE)
def test_no_spurious_fold_against_ten_times_finer_data(name):
    """Every fold of the 1-deg polar's fit that is marked robust is a fold of the 0.1-deg polar's fit (within
    the pitch tolerance); every Hopf point marked confirmed has the same criticality there."""
    coarse, fine = polar(name).coefficients(), polar(f"{name}_fine").coefficients()
    dc, df = critical_points(coarse), critical_points(fine)
    rob = robustness(coarse, dc)
    for f in dc.folds:
        v = rob.for_feature("fold", np.degrees(f.pitch))
        if v.verdict == "robust":
            assert min(abs(np.degrees(g.pitch - f.pitch)) for g in df.folds if g.kind == f.kind) < PITCH_TOLERANCE_DEG
    for h in dc.hopf:
        v = rob.for_feature("hopf", np.degrees(h.pitch))
        if v.criticality_verdict == "confirmed":
            g = min(df.hopf, key=lambda x: abs(x.pitch - h.pitch))
            assert abs(np.degrees(g.pitch - h.pitch)) < PITCH_TOLERANCE_DEG and g.criticality == h.criticality


def test_a_spline_fold_the_monotone_interpolant_lacks_is_flagged(tmp_path):
    """A sharp stall fitted with the paper's absolute s rings; the monotone interpolant of the same points has
    no such folds, and the verdict says so."""
    a, cl, cd = raw("naca0012_ar6")
    p = tmp_path / "ringing.toml"
    (tmp_path / "p.csv").write_text("alpha_deg,cl,cd\n" + "".join(f"{x},{y},{z}\n" for x, y, z in zip(a, cl, cd)))
    p.write_text('[data]\ntable = "p.csv"\n[fit]\nsmoothing = 1e-4\n')
    model = load_species_file(p).coefficients()
    rob = robustness(model)
    flagged = [v for v in rob.features if v.in_monotone is False]
    assert flagged and all(v.verdict == "fit-dependent" for v in flagged)
    assert any("ringing" in w for w in rob.warnings)


def test_scattered_points_get_no_monotone_alternative():
    from glidecore import get_species

    alts = alternative_models(get_species("squirrel").coefficients())
    assert alts["monotone"] is None and alts["quintic"] is not None
    assert robustness("constant") is None


def test_cli_shows_fit_quality_and_verdicts(cli):
    r = cli("coefficients", POLARS / "e387.csv", "--json")
    q = json.loads(r.stdout)["fit_quality"]
    assert r.returncode == 0 and abs(q["ld_change"]) < 0.01 and q["warnings"] == []
    r = cli("coefficients", POLARS / "e387.csv")
    assert "max L/D" in r.stdout and "s = auto" in r.stdout
    r = cli("bifurcation", POLARS / "naca4412.csv", "--json")
    d = json.loads(r.stdout)
    assert all(f["evidence"]["verdict"] == ("robust" if f["evidence"]["probability"] >= 0.95
                                            and not f["evidence"]["artefact"] else "uncertain") for f in d["folds"])
    assert all(h["evidence"]["criticality_verdict"] in ("confirmed", "uncertain") for h in d["hopf"])
    r = cli("bifurcation", "kinematic_squirrel")
    assert "criticality uncertain" in r.stdout


def test_equilibria_table_says_what_tau_and_delta_are_and_has_physical_units(cli):
    r = cli("equilibria", "squirrel", "--pitch", "0")
    assert "normalised trace and determinant" in r.stdout and "eigenvalues" in r.stdout
    rows = json.loads(cli("equilibria", "squirrel", "--pitch", "0", "--json", "--physical").stdout)
    from glidecore import get_species

    sc = get_species("squirrel").physical_defaults().scales()
    for e in rows:
        assert e["v_m_s"] == pytest.approx(e["v"] * sc.velocity, rel=1e-14)
        for (re, im), (rp, ip) in zip(e["eigenvalues"], e["eigenvalues_per_s"]):
            assert rp == pytest.approx(re / sc.time, rel=1e-14) and ip == pytest.approx(im / sc.time, rel=1e-14)
    r = cli("equilibria", "chukar", "--pitch", "0", "--physical")
    assert r.returncode == 2 and "supply them" in r.stderr


def test_report_help_states_the_exit_status(cli):
    r = cli("report", "--help")
    assert "exit status is 2" in r.stdout


def test_transfer_function_has_no_spurious_zero():
    from glidecore.report.page_data import trim_polynomial

    np.testing.assert_array_equal(trim_polynomial([1e-17, 0.5, 2.0]), [0.5, 2.0])
    np.testing.assert_array_equal(trim_polynomial([0.0, 0.0, 3.0]), [3.0])
    np.testing.assert_array_equal(trim_polynomial([1e-3, 0.5, 2.0]), [1e-3, 0.5, 2.0])


def test_stable_glides_of_high_ld_wings_exist_and_are_exact():
    """The branch of every polar holds its equilibria exactly: alpha - atan2(CD, CL) = theta to 1e-12."""
    for name in ALL:
        m = polar(name).coefficients()
        for e in equilibria(m, np.deg2rad(2.0)):
            cl, cd = m.clcd(e.alpha)
            assert abs(e.alpha - np.arctan2(cd, cl) - np.deg2rad(2.0)) < 1e-12


# --- the digitisation check in the scale of each curve ---------------------------------------------------

def test_perturbations_are_in_each_curve_s_scale_and_keep_drag_positive():
    from glidecore.aero.fitting import read_raw
    from glidecore.analysis.uncertainty import LIFT_FLOOR, perturb_points

    sp = polar("naca0012")
    raw = read_raw(sp.recipe, sp.base_dir)
    z = np.random.default_rng(3).standard_normal((4000, raw.lift.size + raw.drag.size))
    lift = np.array([perturb_points(raw, zz, ("relative", 0.02)).lift for zz in z])
    drag = np.array([perturb_points(raw, zz, ("relative", 0.02)).drag for zz in z])
    assert np.all(drag > 0)
    m = np.maximum(np.abs(raw.lift), LIFT_FLOOR * np.max(np.abs(raw.lift)))
    np.testing.assert_allclose(np.std(lift - raw.lift, axis=0) / m, 0.02, rtol=0.1)
    np.testing.assert_allclose(np.std(np.log(drag / raw.drag), axis=0), 0.02, rtol=0.1)
    lift = np.array([perturb_points(raw, zz, ("absolute", (0.01, 0.002))).lift for zz in z])
    drag = np.array([perturb_points(raw, zz, ("absolute", (0.01, 0.002))).drag for zz in z])
    np.testing.assert_allclose(np.std(lift - raw.lift, axis=0), 0.01, rtol=0.1)
    assert np.all(drag > 0)
    small = raw.drag > 0.05  # where 0.002 is small against CD the error is absolute
    np.testing.assert_allclose(np.std(drag - raw.drag, axis=0)[small], 0.002, rtol=0.15)


def test_digitisation_check_of_an_airfoil_succeeds_and_counts_failures():
    """The issue's failure: 199 of 200 refits of an airfoil failed with negative drag at 2 % of the range."""
    from glidecore.analysis.uncertainty import digitisation_check

    r = digitisation_check(polar("naca0012"), 40, 0.02, seed=0)
    s = r.summary()
    assert s["failed"] == 0 and s["enough"] and r.bands() is not None
    feats = r.feature_table()
    assert feats and all(f["n_ok"] == 40 for f in feats)


def test_too_few_successful_refits_give_no_intervals_or_bands():
    from glidecore.analysis.uncertainty import BootstrapResult, Resample

    good = [Resample([]) for _ in range(5)]
    for g in good:
        g.folds, g.hopf, g.curves = [(0.01, 0.4)], [], np.zeros((3, 4))
    bad = [Resample([], error="fitted drag coefficient is not positive") for _ in range(45)]
    ref = Resample([])
    ref.folds, ref.hopf = [(0.01, 0.4)], []
    r = BootstrapResult(0, [], ref, good + bad, np.linspace(0, 1, 4), None, species="x", error=("relative", 0.02))
    assert not r.enough and r.bands() is None
    (row,) = r.feature_table()
    assert row["frequency"] == 1.0 and row["n"] == 5 and row["n_ok"] == 5 and "pitch_interval_deg" not in row
    assert r.summary()["failed"] == 45 and r.summary()["failures"] == ["fitted drag coefficient is not positive"]


def test_species_file_sets_its_digitisation_error(tmp_path):
    from glidecore.errors import DataFileError

    (tmp_path / "p.csv").write_text((POLARS / "e387.csv").read_text())
    t = tmp_path / "s.toml"
    t.write_text('[data]\ntable = "p.csv"\n[uncertainty]\ndigitisation_error_absolute = [0.01, 0.001]\n')
    assert load_species_file(t).digitisation == ("absolute", (0.01, 0.001))
    t.write_text('[data]\ntable = "p.csv"\n[uncertainty]\ndigitisation_error = 0.01\n')
    assert load_species_file(t).digitisation == ("relative", 0.01)
    for bad in ("digitisation_error = 2.0", "digitisation_error = -0.1", "digitisation_error_absolute = [0, 0]",
                'digitisation_error = 0.01\ndigitisation_error_absolute = [0.1, 0.1]', "sigma = 1"):
        t.write_text(f'[data]\ntable = "p.csv"\n[uncertainty]\n{bad}\n')
        with pytest.raises(DataFileError, match=r"s\.toml: \[uncertainty\]"):
            load_species_file(t)


def test_the_uncertainty_section_never_fails_the_page(monkeypatch, tmp_path):
    from glidecore.analysis import uncertainty
    from glidecore.report.page_data import uncertainty_section

    def broken(*a, **k):
        raise IndexError("no refit")

    monkeypatch.setattr(uncertainty, "digitisation_check", broken)
    (tmp_path / "p.csv").write_text((POLARS / "e387.csv").read_text())
    (tmp_path / "d.toml").write_text('[data]\ntable = "p.csv"\n[uncertainty]\npoints = "digitised"\n')
    out = uncertainty_section(load_species_file(tmp_path / "d.toml"))
    assert out == {"na": "The uncertainty analysis could not be computed: no refit"}
    # a computed polar (a clean CSV: assumed computed) has no noisy refits to fail: the section says so
    out = uncertainty_section(polar("e387"))
    assert out["points"]["kind"] == "computed" and out["computed"] is True


@pytest.mark.slow
def test_report_writes_a_complete_page_for_every_polar(tmp_path):
    """The done-criterion of issue 18: glide report writes a page for each of the four airfoils and their
    finite wings, with the fit quality, a verdict per feature, the uncertainty section and the FMUs."""
    import json as _json

    from glidecore.report import build_reports

    out = tmp_path / "out"
    build_reports(out, species=[str(POLARS / f"{n}.csv") for n in ALL], jobs=2, progress=False)
    listed = _json.loads((out / "species.json").read_text())
    assert [x["id"] for x in listed] == list(ALL) and not any("error" in x for x in listed)
    for name in ALL:
        html = (out / f"{name}.html").read_text()
        assert "max L/D" in html and "evidence: plausible fits" in html and "How sure are these points?" in html
        assert "could not be computed" not in html and "Traceback" not in html
        assert (out / name / f"{name}_fmi2.fmu").is_file() and (out / name / f"{name}_fmi3.fmu").is_file()
