"""A Reynolds family on the command line (issue 33): `glide equilibria FAMILY --mass --area --chord` and
`glide bifurcation FAMILY ...`, checked against glidecore.analysis.reynolds and the equilibrium equations;
the bifurcation diagram of a family (folds: det J = 0, Hopf points: trace J = 0 with det J > 0) checked
against today's critical_points for identical members and against finite differences of the right-hand side."""

import json
from pathlib import Path

import numpy as np
import pytest

from glidecore import load_species_file
from glidecore.aero.reynolds import ReynoldsFamily
from glidecore.analysis.bifurcation import critical_points
from glidecore.analysis.reynolds import family_of, reynolds_equilibria, rhs
from glidecore.analysis.reynolds_bifurcation import branch_state, reynolds_bifurcation

HERE = Path(__file__).parent / "data" / "solver_polars"
FAMILY = HERE / "family"
G, RHO, MU = 9.81, 1.204, 1.81e-5  # the defaults: g, air at 20 C (density kg/m^3, viscosity Pa s)


def _re_star(mass, area, chord, rho=RHO):
    """Re* = rho c V* / mu with V* = sqrt(c g / eps), eps = rho c S / (2 m) (eq 2.4), written out here."""
    eps = rho * chord * area / (2 * mass)
    v_star = np.sqrt(chord * G / eps)
    return rho * chord * v_star / MU, v_star, np.sqrt(chord / (G * eps))


def _fd_jacobian(g, v, pitch, fam, re_star, h=1e-6):
    out = np.empty((2, 2))
    for j, d in enumerate((np.array([h, 0.0]), np.array([0.0, h]))):
        fp = np.array(rhs(g + d[0], v + d[1], pitch, fam, re_star))
        fm = np.array(rhs(g - d[0], v - d[1], pitch, fam, re_star))
        out[:, j] = (fp - fm) / (2 * h)
    return out


@pytest.mark.parametrize("pitch", [-4.0, -2.0, 0.0])
def test_equilibria_of_a_family_folder_with_its_size(cli, pitch):
    mass, area, chord = 0.1, 0.015, 0.06
    r = cli("equilibria", FAMILY, "--pitch", pitch, "--mass", mass, "--area", area, "--chord", chord, "--json",
            "--physical")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    re_star, v_star, t_star = _re_star(mass, area, chord)
    fam = family_of(FAMILY)
    want = reynolds_equilibria(fam, np.deg2rad(pitch), re_star)
    assert len(got) == len(want) >= 1
    for e, w in zip(got, want):
        assert e["re_star"] == pytest.approx(re_star, rel=1e-12)
        for k in ("gamma_deg", "alpha_deg", "v", "reynolds"):
            assert e[k] == pytest.approx(getattr(w, k), rel=1e-12, abs=1e-12)
        assert e["type"] == w.type
        # the equations themselves: both accelerations vanish at the state, CL and CD taken at Re* v
        g, v, th = np.deg2rad(e["gamma_deg"]), e["v"], np.deg2rad(e["pitch_deg"])
        assert e["reynolds"] == pytest.approx(re_star * v, rel=1e-12)
        assert np.max(np.abs(rhs(g, v, th, fam, e["reynolds"] / v))) < 1e-12
        cl, cd = fam.clcd(g + th, e["reynolds"])
        assert np.tan(g) == pytest.approx(cd / cl, rel=1e-10)
        assert v == pytest.approx((cl * cl + cd * cd) ** -0.25, rel=1e-10)
        assert e["v_m_s"] == pytest.approx(v * v_star, rel=1e-12)
        assert e["vx"] == pytest.approx(v * np.cos(g), rel=1e-12)
        ev = np.array(e["eigenvalues"]) / t_star
        np.testing.assert_allclose(np.array(e["eigenvalues_per_s"]), ev, rtol=1e-12)
    text = cli("equilibria", FAMILY, "--pitch", pitch, "--mass", mass, "--area", area, "--chord", chord)
    assert text.returncode == 0 and "Re* 41" in text.stdout and "stable" in text.stdout


def _family_toml(tmp_path, physical=True):
    import shutil

    shutil.copytree(FAMILY, tmp_path / "sd7003_polars")
    body = 'name = "SD7003 animal"\n[data]\npolar = "sd7003_polars"\n'
    if physical:
        body += "[physical]\nchord_cm = 6.0\nmass_g = 100.0\narea_cm2 = 150.0\n"
    f = tmp_path / "animal.toml"
    f.write_text(body)
    return f


def test_a_species_file_naming_a_family_takes_its_size_from_physical(cli, tmp_path):
    f = _family_toml(tmp_path)
    by_file = cli("equilibria", f, "--pitch", 0, "--json")
    by_flags = cli("equilibria", FAMILY, "--pitch", 0, "--mass", 0.1, "--area", 0.015, "--chord", 0.06, "--json")
    assert by_file.returncode == by_flags.returncode == 0, by_file.stderr
    a, b = json.loads(by_file.stdout), json.loads(by_flags.stdout)
    assert len(a) == len(b) == 1
    for k in ("gamma_deg", "alpha_deg", "v", "reynolds", "re_star"):
        assert a[0][k] == pytest.approx(b[0][k], rel=1e-12)
    text = cli("equilibria", f, "--pitch", 0)
    assert text.stdout.startswith("SD7003 animal: Reynolds family (Re 60000, 100000, 200000)")


def test_a_family_without_a_size_is_refused_in_one_line(cli, tmp_path):
    for target in (FAMILY, _family_toml(tmp_path, physical=False), HERE / "naca0012_neuralfoil.csv"):
        r = cli("equilibria", target, "--pitch", 0)
        assert r.returncode == 2 and r.stdout == ""
        assert r.stderr.count("\n") == 1 and "Reynolds family" in r.stderr and "--mass KG --area M2 --chord M" in r.stderr
    r = cli("bifurcation", FAMILY, "--mass", 0.1, "--chord", 0.06)
    assert r.returncode == 2 and "--area missing" in r.stderr
    r = cli("equilibria", FAMILY, "--pitch", 0, "--mass", -1, "--area", 0.015, "--chord", 0.06)
    assert r.returncode == 2 and "--mass -1.0: give a finite positive number" in r.stderr
    r = cli("equilibria", "sd7003", "--pitch", 0, "--mass", 0.1, "--area", 0.015, "--chord", 0.06)
    assert r.returncode == 2 and "not a Reynolds family" in r.stderr
    (tmp_path / "w").mkdir()
    bad = _family_toml(tmp_path / "w", physical=True)
    bad.write_text(bad.read_text() + "[wing]\naspect_ratio = 6.0\n")
    r = cli("equilibria", bad, "--pitch", 0)
    assert r.returncode == 2 and "unknown key(s) ['wing']" in r.stderr and "do not apply to a family yet" in r.stderr
    out = tmp_path / "out.toml"
    out.write_text('[data]\npolar = "../elsewhere"\n[physical]\nchord_cm = 6.0\nmass_g = 100.0\narea_cm2 = 150.0\n')
    r = cli("equilibria", out, "--pitch", 0)
    assert r.returncode == 2 and "lies outside the species file's folder" in r.stderr


def test_one_curve_still_runs_as_before(cli):
    r = cli("equilibria", HERE / "sd7003_xflr5_661.txt", "--pitch", 0, "--json")
    assert r.returncode == 0
    assert "reynolds" not in json.loads(r.stdout)[0] and "tau" in json.loads(r.stdout)[0]


def test_identical_members_give_todays_folds_and_hopf_points():
    model = load_species_file(HERE / "sd7003_xflr5_661.txt").coefficients()
    fam = ReynoldsFamily([(5e4, model), (1e5, model), (3e5, model)], "same")
    mine = reynolds_bifurcation(fam, 6e4)
    today = critical_points(model)
    assert len(mine.folds) == len(today.folds) >= 1 and len(mine.hopf) == len(today.hopf) >= 1
    for m, t in zip(mine.folds, today.folds):
        assert m.kind == t.kind
        for a, b in ((m.pitch_deg, t.pitch), (m.gamma_deg, t.gamma), (m.alpha_deg, t.alpha)):
            assert np.deg2rad(a) == pytest.approx(b, abs=1e-9)
        assert m.v == pytest.approx(t.v, rel=1e-9)
    for m, t in zip(mine.hopf, today.hopf):
        for a, b in ((m.pitch_deg, t.pitch), (m.gamma_deg, t.gamma), (m.alpha_deg, t.alpha)):
            assert np.deg2rad(a) == pytest.approx(b, abs=1e-9)
        assert m.omega == pytest.approx(t.omega, rel=1e-9)


#: (family, Re*): the SD7003 family at Re* 7e4 and 1e5 has one fold and one Hopf point inside its Re range
REAL = [(FAMILY, 7e4), (FAMILY, 1e5)]


@pytest.mark.parametrize("source,re_star", REAL)
def test_hopf_and_fold_of_a_real_family_against_finite_differences(source, re_star):
    fam = family_of(source)
    d = reynolds_bifurcation(fam, re_star)
    assert len(d.folds) == 1 and len(d.hopf) == 1
    for h in d.hopf:
        th, g, v = np.deg2rad(h.pitch_deg), np.deg2rad(h.gamma_deg), h.v
        assert np.max(np.abs(rhs(g, v, th, fam, re_star))) < 1e-12  # an equilibrium
        # central differences, step 1e-7: the fitted CL''' makes the truncation ~3e4 h^2 = 3e-10 (at h = 1e-6
        # it is 3e-8), rounding ~1e-16 / h = 1e-9
        J = _fd_jacobian(g, v, th, fam, re_star, h=1e-7)
        assert abs(np.trace(J)) < 1e-8
        assert np.linalg.det(J) > 0
        assert h.omega == pytest.approx(np.sqrt(np.linalg.det(J)), rel=1e-7)
        # the Re dependence is real here: the curves frozen at the Hopf point's Re put it elsewhere
        frozen = critical_points(fam.at(h.reynolds)).hopf
        assert min(abs(np.rad2deg(f.alpha) - h.alpha_deg) for f in frozen) > 1e-3
    for f in d.folds:
        a0 = np.deg2rad(f.alpha_deg)
        # the sampled branch around the fold: its pitch is a local extremum there
        samples = [branch_state(fam, a, re_star)[2] for a in a0 + np.deg2rad(np.linspace(-0.5, 0.5, 41))]
        peak = np.deg2rad(f.pitch_deg)
        assert f.kind == "max pitch"
        assert max(samples) <= peak + 1e-13 and samples[0] < peak - 1e-6 and samples[-1] < peak - 1e-6
        J = _fd_jacobian(np.deg2rad(f.gamma_deg), f.v, peak, fam, re_star, h=1e-7)
        assert abs(np.linalg.det(J)) < 1e-8


def test_bifurcation_of_a_family_on_the_command_line(cli):
    mass, area, chord = 0.3, 0.02, 0.08
    r = cli("bifurcation", FAMILY, "--mass", mass, "--area", area, "--chord", chord, "--json")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    re_star = _re_star(mass, area, chord)[0]
    want = reynolds_bifurcation(family_of(FAMILY), re_star, n_grid=801)
    assert got["re_star"] == pytest.approx(re_star, rel=1e-12)
    assert [f["pitch_deg"] for f in got["folds"]] == pytest.approx([f.pitch_deg for f in want.folds], abs=1e-12)
    assert [h["pitch_deg"] for h in got["hopf"]] == pytest.approx([h.pitch_deg for h in want.hopf], abs=1e-12)
    assert len(got["folds"]) == len(got["hopf"]) == 1
    b = got["branch"]
    assert all(x["reynolds"] == pytest.approx(re_star * x["v"], rel=1e-12) for x in b)
    text = cli("bifurcation", FAMILY, "--mass", mass, "--area", area, "--chord", chord)
    assert "fold (max pitch): pitch 7.32" in text.stdout and "Hopf: pitch 7.32" in text.stdout
    (h,) = want.hopf  # its first Lyapunov coefficient and type, in the JSON and the text
    assert got["hopf"][0]["lyapunov"] == pytest.approx(h.lyapunov, rel=1e-12)
    assert got["hopf"][0]["criticality"] == h.criticality in ("supercritical", "subcritical")
    assert f"first Lyapunov coefficient {h.lyapunov:.4g} ({h.criticality}" in text.stdout


def test_sizes_side_by_side_and_where_the_dynamics_change(cli, tmp_path):
    from glidecore.analysis.reynolds_bifurcation import signature

    masses, area, chord = (0.05, 0.1, 0.2, 0.4), 0.015, 0.06
    out = tmp_path / "sizes.png"
    r = cli("sizes", FAMILY, "--mass", *masses, "--area", area, "--chord", chord, "--json", "--out", out)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fam = family_of(FAMILY)
    sigs = []
    for m, s in zip(masses, got["sizes"]):
        re_star = _re_star(m, area, chord)[0]
        assert s["re_star"] == pytest.approx(re_star, rel=1e-12)
        d = reynolds_bifurcation(fam, re_star)
        assert [f["pitch_deg"] for f in s["folds"]] == [f.pitch_deg for f in d.folds]
        assert [h["pitch_deg"] for h in s["hopf"]] == [h.pitch_deg for h in d.hopf]
        sig = signature(d)
        assert s["signature"] == json.loads(json.dumps(sig))
        # the most equilibria at one pitch, counted on the sampled branch, are the equilibria solved there
        assert len(reynolds_equilibria(fam, np.deg2rad(sig["most_equilibria_pitch_deg"]), re_star)) \
            == sig["most_equilibria"]
        sigs.append(sig)
    # the small animals glide on one stable branch; at 0.2 kg a saddle branch appears (two equilibria at one
    # pitch); at 0.4 kg the branch has a fold and a Hopf point
    assert [len(s["folds"]) for s in sigs] == [0, 0, 0, 1] and [s["hopf"] for s in sigs] == [0, 0, 0, 1]
    assert [s["most_equilibria"] for s in sigs] == [1, 1, 2, 2]
    assert [c["between"] for c in got["changes"]] == [[1, 2], [2, 3]]
    text = cli("sizes", FAMILY, "--mass", *masses, "--area", area, "--chord", chord)
    assert "qualitative change between [1] and [2]" in text.stdout and "[0] and [1]" not in text.stdout


def test_sizes_figure_has_one_panel_per_size():
    from glidecore.report.reynolds_figure import sizes_figure

    fam = family_of(FAMILY)
    ds = [reynolds_bifurcation(fam, r) for r in (4e4, 8e4)]
    fig = sizes_figure(ds, ["small", "large"])
    assert len(fig.axes) == 2
    assert [ax.get_title().splitlines()[0] for ax in fig.axes] == ["small", "large"]
    n_lines = [sum(np.isfinite(ln.get_xdata().astype(float)).sum() for ln in ax.lines) for ax in fig.axes]
    assert n_lines[0] >= len(ds[0].branch["pitch_deg"])


def test_sizes_refuses_one_curve_and_mismatched_sizes(cli):
    r = cli("sizes", "sd7003", "--mass", 0.1, 0.2, "--area", 0.015, "--chord", 0.06)
    assert r.returncode == 2 and "same at every size" in r.stderr
    r = cli("sizes", FAMILY, "--mass", 0.1, 0.2, 0.3, "--area", 0.01, 0.02, "--chord", 0.06)
    assert r.returncode == 2 and "--area: give one value or 3" in r.stderr


@pytest.mark.parametrize("re_star,pitches", [(7e4, (-4.0, 0.0, 4.0, 6.0)), (1e5, (-2.0, 2.0, 7.0))])
def test_generalised_eq_2_10_in_closed_form(re_star, pitches):
    """The docs' closed form: lambda = v CD / 2 (-tau_Re +- sqrt(tau_Re^2 - 8 Delta_Re)), v = (CL^2 + CD^2)^(-1/4),
    tau_Re = tau + CD_x / CD, Delta_Re = Delta + (CD_x (CL_a + CD) + CL_x (CL - CD_a)) / (2 CD^2), equals the
    eigenvalues of the Jacobian at every equilibrium (to 1e-12 relative)."""
    fam = family_of(FAMILY)
    n = 0
    for p in pitches:
        for e in reynolds_equilibria(fam, np.deg2rad(p), re_star):
            cl, cd = fam.derivatives(np.deg2rad(e.alpha_deg), e.reynolds, 1, 1)
            L, La, Lx, D, Da, Dx = cl[0, 0], cl[1, 0], cl[0, 1], cd[0, 0], cd[1, 0], cd[0, 1]
            tau = La / D + 3 + Dx / D
            delta = (La * D - L * Da) / D ** 2 + (L / D) ** 2 + 1 + (Dx * (La + D) + Lx * (L - Da)) / (2 * D * D)
            v = (L * L + D * D) ** -0.25
            root = np.sqrt(complex(tau * tau - 8 * delta))
            lam = np.sort_complex(np.array([v * D / 2 * (-tau + root), v * D / 2 * (-tau - root)]))
            ev = np.sort_complex(np.array([complex(*x) for x in e.eigenvalues]))
            np.testing.assert_allclose(lam, ev, rtol=1e-12, atol=1e-12 * np.abs(ev).max())
            n += 1
    assert n >= len(pitches)


def test_a_family_folder_named_without_a_slash_is_found_and_an_id_stays_an_id(cli, tmp_path, monkeypatch):
    import shutil

    shutil.copytree(FAMILY, tmp_path / "fam")
    monkeypatch.chdir(tmp_path)
    r = cli("equilibria", "fam", "--pitch", 0, "--mass", 0.1, "--area", 0.015, "--chord", 0.06, "--json")
    assert r.returncode == 0, r.stderr
    want = reynolds_equilibria(family_of(FAMILY), 0.0, _re_star(0.1, 0.015, 0.06)[0])
    assert [e["alpha_deg"] for e in json.loads(r.stdout)] == pytest.approx([w.alpha_deg for w in want], abs=1e-12)
    (tmp_path / "snake").mkdir()  # a folder named like a registered species: the id wins, as in get_species
    r = cli("equilibria", "snake", "--pitch", 1, "--json")
    assert r.returncode == 0 and "tau" in json.loads(r.stdout)[0]


def test_the_speed_grid_shared_across_pitches_changes_nothing():
    used, fresh = family_of(FAMILY), family_of(FAMILY)
    for p in (-4.0, -2.0, 0.0):
        reynolds_equilibria(used, np.deg2rad(p), 7e4)
    assert used.__dict__["_speed_grids"] and "_speed_grids" not in fresh.__dict__
    for p in (-3.0, 1.0):
        a = [e.as_dict() for e in reynolds_equilibria(used, np.deg2rad(p), 7e4)]
        b = [e.as_dict() for e in reynolds_equilibria(family_of(FAMILY), np.deg2rad(p), 7e4)]
        assert a == b and a  # bit for bit
