"""Finite wings from section polars by lifting-line theory (issue 33): the closed form of the lift slope, an
independent solution of Prandtl's lifting-line equation (Glauert's method), what is done past stall, and the
species file's [wing] table."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import root

from glidecore import load_species_file
from glidecore.aero.wing import FiniteWing
from glidecore.errors import DataFileError, ParameterError

HERE = Path(__file__).parent / "data" / "solver_polars"
XFOIL = HERE / "naca0012_xfoil699.pol"


def _table(path, alpha_deg, cl, cd):
    path.write_text("alpha_deg,cl,cd\n" + "".join(f"{float(a)!r},{float(l)!r},{float(d)!r}\n" for a, l, d in zip(alpha_deg, cl, cd)))


def _species(tmp_path, data, ar, e, fit='smoothing = "interpolate"'):
    f = tmp_path / "wing.toml"
    f.write_text(f'name = "wing"\n[data]\n{data}\n[fit]\n{fit}\n[wing]\naspect_ratio = {ar!r}\noswald = {e!r}\n')
    return load_species_file(f)


@pytest.mark.parametrize("ar, e", [(6.0, 0.9), (2.0, 1.0), (10.0, 0.75)])
def test_thin_airfoil_gives_the_classic_lift_slope_and_induced_drag(tmp_path, ar, e):
    """A section with cl = 2 pi alpha_2d and constant cd: the wing's CL = a alpha with a = 2 pi / (1 + 2/(e AR))
    and CD = cd + CL^2 / (pi e AR), both in closed form (the spline through points of a line and a parabola in
    the wing's angle is exact, to rounding)."""
    a2 = np.linspace(-8.0, 8.0, 33)
    _table(tmp_path / "thin.csv", a2, 2 * np.pi * np.deg2rad(a2), np.full(a2.size, 0.01))
    model = _species(tmp_path, 'table = "thin.csv"', ar, e).coefficients()
    slope = 2 * np.pi / (1 + 2 / (e * ar))
    aw = np.deg2rad(np.linspace(-8.0, 8.0, 41))
    aw = aw[(aw >= model.alpha_min) & (aw <= model.alpha_max)]
    assert model.cl(aw, 1) == pytest.approx(np.full(aw.size, slope), rel=1e-10)
    assert model.cl(aw) == pytest.approx(slope * aw, abs=1e-12)
    assert model.cd(aw) == pytest.approx(0.01 + (slope * aw) ** 2 / (np.pi * e * ar), abs=1e-12)
    assert FiniteWing(ar, e).lift_slope(2 * np.pi) == pytest.approx(slope, rel=1e-15)


def _glauert_elliptic(cl2d, cd2d, alpha, ar, n_terms=7):
    """Prandtl's lifting-line equation for an untwisted elliptic wing, solved by Glauert's method with
    ``n_terms`` odd Fourier terms at collocation stations (the section's curves cl2d, cd2d nonlinear):
    2 b sum A_n sin(n t) = c(t)/2 cl(alpha - alpha_i(t)), alpha_i = sum n A_n sin(n t) / sin t. Returns CL, CD
    and the largest higher coefficient |A_n|, n > 1 (zero for an elliptic wing)."""
    b = 1.0
    c0 = 4 * b / (np.pi * ar)
    n = np.arange(1, 2 * n_terms, 2)
    t = np.linspace(np.pi / (4 * n_terms), np.pi / 2, n_terms)
    chord = c0 * np.sin(t)

    def alpha_i(A):
        return (np.sin(np.outer(t, n)) * n) @ A / np.sin(t)

    def residual(A):
        return 2 * b * np.sin(np.outer(t, n)) @ A - 0.5 * chord * cl2d(alpha - alpha_i(A))

    A = root(residual, np.r_[alpha / (1 + ar / 2), np.zeros(n_terms - 1)], method="hybr", tol=1e-13).x
    assert np.max(np.abs(residual(A))) < 1e-12
    CL = np.pi * ar * A[0]
    CDi = np.pi * ar * np.sum(n * A ** 2)
    # profile drag: (1/S) integral of c cd(alpha_eff) dy over the span, y = -(b/2) cos t
    tt = np.linspace(0, np.pi, 4001)[1:-1]
    ai = (np.sin(np.outer(tt, n)) * n) @ A / np.sin(tt)
    f = c0 * np.sin(tt) * cd2d(alpha - ai) * (b / 2) * np.sin(tt)
    cdp = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(tt)) / (np.pi * b * c0 / 4)
    return CL, CDi + cdp, np.max(np.abs(A[1:]))


def test_the_wing_of_an_xfoil_polar_matches_a_lifting_line_solution(tmp_path):
    """Independent check on a real, nonlinear section: Glauert's solution of the lifting-line equation of an
    elliptic wing (e = 1) with the section's own curves gives the wing's CL and CD that glide's wing model
    has at the same angle. Tolerances: the two are different interpolating splines (through the section's
    points and through the wing's), which differ by their interpolation error (about 1e-6 in CL and 2e-7 in CD at this polar's 0.5 deg step)."""
    shutil.copy(XFOIL, tmp_path / "naca0012.pol")
    sec_file = tmp_path / "section.toml"
    sec_file.write_text('[data]\npolar = "naca0012.pol"\n[fit]\nsmoothing = "interpolate"\n')
    sec = load_species_file(sec_file).coefficients()
    wing = _species(tmp_path, 'polar = "naca0012.pol"', 6.0, 1.0).coefficients()

    def cl2d(a):
        return sec.cl(np.clip(a, sec.alpha_min, sec.alpha_max))

    def cd2d(a):
        return sec.cd(np.clip(a, sec.alpha_min, sec.alpha_max))

    for deg in (-5.0, -2.0, 0.5, 3.0, 6.0, 9.0):
        a = np.deg2rad(deg)
        CL, CD, higher = _glauert_elliptic(cl2d, cd2d, a, 6.0)
        assert higher < 1e-10  # the elliptic wing's downwash is uniform: one Fourier term
        assert wing.cl(a) == pytest.approx(CL, abs=1e-5)
        assert wing.cd(a) == pytest.approx(CD, abs=1e-6)


def test_the_wings_points_are_the_sections_transformed_point_by_point(tmp_path):
    """Computed independently from the file (numpy): alpha_w = alpha + CL/(pi e AR) (in degrees), CD_w = cd +
    CL^2/(pi e AR) up to the section's stall; past it the induced angle stays at CL_max/(pi e AR) and the
    induced drag is CL times it."""
    shutil.copy(XFOIL, tmp_path / "naca0012.pol")
    ar, e = 6.0, 0.9
    model = _species(tmp_path, 'polar = "naca0012.pol"', ar, e, fit='smoothing = "auto"').coefficients()
    rows = np.loadtxt(XFOIL, skiprows=12)
    a, idx = np.unique(rows[:, 0], return_index=True)
    cl, cd = rows[idx, 1], rows[idx, 2]
    k = 1 / (np.pi * e * ar)
    i_stall = int(np.argmax(cl))
    assert a[i_stall] == 12.0 and i_stall < a.size - 1  # the section stalls inside the polar
    ai = k * np.where(np.arange(a.size) > i_stall, cl[i_stall], cl)
    np.testing.assert_allclose(np.rad2deg(model.lift.alpha), a + np.rad2deg(ai), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(model.lift.values, cl)
    np.testing.assert_allclose(model.drag.values, cd + cl * ai, rtol=0, atol=1e-15)
    pre = np.arange(a.size) <= i_stall
    np.testing.assert_allclose(model.drag.values[pre], cd[pre] + cl[pre] ** 2 * k, rtol=0, atol=1e-15)


def test_validity_and_which_curves_are_analysed(tmp_path, cli):
    shutil.copy(XFOIL, tmp_path / "naca0012.pol")
    sp = _species(tmp_path, 'polar = "naca0012.pol"', 6.0, 0.9)
    c = sp.curves()
    k = 1 / (np.pi * 0.9 * 6.0)
    assert c["analysed"] == "finite wing"
    w = c["wing"]
    assert w["stall_deg"][0] == 12.0 and w["negative_stall_deg"] is None
    assert w["stall_deg"][1] == pytest.approx(12.0 + np.rad2deg(k * 1.1113), abs=1e-12)  # CL_max 1.1113 at 12 deg
    assert w["valid_deg"][1] == w["stall_deg"][1]
    assert "past stall the induced angle is held" in w["validity"]
    assert c["gaps"][0]["model_deg"][1] == w["stall_deg"][1]  # the gap 10-12 deg in the wing's angles
    d = json.loads(cli("coefficients", tmp_path / "wing.toml", "--json").stdout)
    assert d["curves"]["analysed"] == "finite wing" and d["recipe"]["wing"] == {"aspect_ratio": 6.0, "oswald": 0.9}
    r = cli("equilibria", tmp_path / "wing.toml", "--pitch", "0")
    assert "curves: finite wing from naca0012.pol" in r.stdout and "lifting-line theory (AR 6, e 0.9)" in r.stdout


def test_no_stall_in_the_polar_is_valid_to_its_ends():
    a = np.linspace(-4, 8, 13)
    info = FiniteWing(5.0).transform(a, 0.1 * a, np.full(13, 0.02))[3]
    assert info["stall_deg"] is None and info["negative_stall_deg"] is None
    assert info["valid_deg"] == pytest.approx([-4 + np.rad2deg(-0.4 / (5 * np.pi)), 8 + np.rad2deg(0.8 / (5 * np.pi))])
    text = FiniteWing(5.0).validity(info)
    assert "the polar's first angle" in text and "the polar's last angle" in text and "past stall" not in text


def test_a_lift_that_falls_faster_than_pi_e_ar_before_stall_is_refused():
    a = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    cl = np.array([-0.3, 0.1, 0.5, 0.1, 0.6, 0.7, 0.65])  # a drop of 0.4 in 1 deg below the maximum
    with pytest.raises(DataFileError, match="do not increase between the section's 2 and 3 deg"):
        FiniteWing(6.0, 0.9).transform(a, cl, np.full(7, 0.02), "x.csv")


def test_bad_wing_tables(tmp_path):
    (tmp_path / "t.csv").write_text("alpha_deg,cl,cd\n0,0,0.01\n1,0.1,0.01\n2,0.2,0.01\n3,0.3,0.01\n4,0.4,0.01\n")
    f = tmp_path / "w.toml"
    for body, match in (('[data]\ntable = "t.csv"\n[wing]\nspan = 3\n', "unknown key"),
                        ('[data]\ntable = "t.csv"\n[wing]\noswald = 0.9\n', "needs aspect_ratio"),
                        ('[data]\ntable = "t.csv"\n[wing]\naspect_ratio = 6\noswald = 1.2\n', r"in \(0, 1\]"),
                        ('[data]\ntable = "t.csv"\n[wing]\naspect_ratio = -1\n', "finite and positive"),
                        ('[data]\nconstant = [0.5, 0.1]\n[wing]\naspect_ratio = 6\n', "applies only")):
        f.write_text(body)
        with pytest.raises(DataFileError, match=match):
            load_species_file(f)
    with pytest.raises(ParameterError):
        FiniteWing(0.0)
