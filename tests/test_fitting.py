"""Each species' fit follows the recipe of the data README (glidecore/data/README.md) exactly."""

import numpy as np
import pytest
import scipy.io
from scipy.interpolate import InterpolatedUnivariateSpline

from glidecore import get_species
from glidecore.species import REGISTRY

SPLINE_IDS = [sid for sid, sp in REGISTRY.items() if sp.recipe is not None]

# Independent statement of the recipes (data README table), read from the files with numpy directly.
G20 = np.arange(-10, 81, 10)
EXPECTED = {
    "squirrel": dict(k=5, s=0.03, range=(-20, 60), xy=("Song2008/cl_025mm.csv", "Song2008/cd_025mm.csv")),
    "squirrel_010mm": dict(k=5, s=0.03, range=(-20, 60), xy=("Song2008/cl_010mm.csv", "Song2008/cd_010mm.csv")),
    "snake": dict(k=2, s=1e-4, range=(-10, 60), grid=np.arange(-10, 61, 5)),
    "chukar": dict(k=3, s=1e-4, range=(-10, 80), grid=G20,
                   xy=("Heers2011/cl_alpha_20.csv", "Heers2011/cd_alpha_20.csv")),
    "sugar_glider": dict(k=3, s=1e-4, range=(-38, 42), table="Nachtigall1974/F1_polar_10.1ms.csv"),
    "sugar_glider_4_5ms": dict(k=3, s=1e-4, range=(-38, 42), table="Nachtigall1974/F1_polar_4.5ms.csv"),
    "sugar_glider_fur": dict(k=5, s=0.01, range=(-35, 143), table="Nachtigall1974/polar_plate_with_fur.csv"),
    "dragonfly": dict(k=3, s=1e-4, range=(-20, 70), grid=np.array([-20, -10, 0, 10, 20, 30, 50, 70]),
                      xy=("Wakeling1997/wakeling1997_cl.csv", "Wakeling1997/wakeling1997_cd.csv")),
    "flying_fish": dict(k=3, s=1e-4, range=(-15, 45), grid=np.arange(-15, 46, 5),
                        xy=("Park2010/park2010_cl_L2.csv", "Park2010/park2010_cd_L2.csv")),
    **{f"chukar_{d}dph": dict(k=3, s=1e-4, range=(-10, 80), grid=G20,
                              xy=(f"Heers2011/cl_alpha_{d}.csv", f"Heers2011/cd_alpha_{d}.csv")) for d in (8, 10, 49)},
    "chukar_100dph": dict(k=3, s=1e-4, range=(-10, 50), grid=np.arange(-10, 51, 10),
                          xy=("Heers2011/cl_alpha_100.csv", "Heers2011/cd_alpha_100.csv")),
}


def test_every_spline_species_has_an_independent_recipe():
    assert sorted(SPLINE_IDS) == sorted(EXPECTED)


def independent_points(sid, data_dir):
    """(alpha_deg, CL), (alpha_deg, CD) the recipe should fit, computed without glidecore."""
    c = data_dir / "coefficients"
    exp = EXPECTED[sid]
    if sid == "snake":
        m = scipy.io.loadmat(c / "Holden2014/aero_data_mod360.mat")
        a = np.rad2deg(m["alpha"].ravel())
        keep = (a >= -12) & (a <= 61)
        return (a[keep], m["C_lift"].ravel()[keep]), (a[keep], m["C_drag"].ravel()[keep])
    if "table" in exp:
        t = np.loadtxt(c / exp["table"], delimiter=",", skiprows=1)
        return (t[:, 0], t[:, 2]), (t[:, 0], t[:, 1])  # aoa, cw (= drag), ca (= lift)
    cl = np.loadtxt(c / exp["xy"][0], delimiter=",")
    cd = np.loadtxt(c / exp["xy"][1], delimiter=",")
    if "grid" not in exp:
        return (cl[:, 0], cl[:, 1]), (cd[:, 0], cd[:, 1])
    g = exp["grid"]
    # the paper's resampling: a degree-1 interpolating spline, whose end pieces extend linearly
    lin = lambda t: InterpolatedUnivariateSpline(t[:, 0], t[:, 1], k=1, ext=0)(g)  # noqa: E731
    return (g, lin(cl)), (g, lin(cd))


@pytest.mark.parametrize("sid", SPLINE_IDS)
def test_fit_uses_the_recipe_points(sid, data_dir):
    model = get_species(sid).coefficients(data_dir)
    (la, ly), (da, dy) = independent_points(sid, data_dir)
    np.testing.assert_allclose(np.rad2deg(model.lift.alpha), la, rtol=0, atol=1e-12)
    np.testing.assert_allclose(model.lift.values, ly, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.rad2deg(model.drag.alpha), da, rtol=0, atol=1e-12)
    np.testing.assert_allclose(model.drag.values, dy, rtol=0, atol=1e-15)
    exp = EXPECTED[sid]
    assert model.lift.degree == model.drag.degree == exp["k"]
    assert model.lift.smoothing == model.drag.smoothing == exp["s"]
    np.testing.assert_allclose(model.alpha_range_deg, exp["range"], atol=1e-12)
    if sid == "snake":
        assert model.lift.alpha.size == 15


@pytest.mark.parametrize("sid", SPLINE_IDS)
def test_spline_residual_matches_smoothing_factor(sid, data_dir):
    """FITPACK's contract: sum of squared residuals fp <= s, and |fp - s| <= 1e-3 s unless the fit
    is the least-squares polynomial (no interior knots), which already has fp < s."""
    model = get_species(sid).coefficients(data_dir)
    for fit in (model.lift, model.drag):
        fp = fit.residual()  # recomputed from the spline at the data points
        assert fp == pytest.approx(fit.spline.get_residual(), rel=1e-8, abs=1e-14)
        s = fit.smoothing
        n_interior = fit.spline.get_knots().size - 2
        if n_interior > 0:
            assert abs(fp - s) <= 1e-3 * s
        else:
            assert fp <= s * (1 + 1e-9)


@pytest.mark.parametrize("sid", SPLINE_IDS)
def test_derivatives_match_finite_differences(sid, data_dir):
    model = get_species(sid).coefficients(data_dir)
    lo, hi = model.alpha_range
    knots = np.concatenate([model.lift.spline.get_knots(), model.drag.spline.get_knots()])
    a = np.linspace(lo + 0.02, hi - 0.02, 37)
    # keep away from knots, where derivatives of order k are discontinuous
    a = a[np.min(np.abs(a[:, None] - knots[None, :]), axis=1) > 5e-3]
    h = 1e-4
    cl, cd = model.derivatives(a, order=3)
    for n in range(1, 4):
        for which, arr in ((0, cl), (1, cd)):
            f = (model.cl if which == 0 else model.cd)
            fd = (f(a + h, nu=n - 1) - f(a - h, nu=n - 1)) / (2 * h)
            scale = max(1.0, np.max(np.abs(arr[n])))
            # central difference error ~ h^2 f^(n+2)/6; degree <= 5 splines keep it below 1e-5 relative
            np.testing.assert_allclose(arr[n], fd, rtol=0, atol=2e-5 * scale)


@pytest.mark.parametrize("sid, file, past", [
    ("dragonfly", "Wakeling1997/wakeling1997_cl.csv", [70.0]),
    ("dragonfly", "Wakeling1997/wakeling1997_cd.csv", [70.0]),
    ("flying_fish", "Park2010/park2010_cl_L2.csv", [-15.0, 45.0]),
])
def test_resampling_past_the_data_extends_the_end_segment(sid, file, past, data_dir):
    """Grid angles a fraction of a degree past the digitised points lie on the line through the last two."""
    pts = np.loadtxt(data_dir / "coefficients" / file, delimiter=",")
    model = get_species(sid).coefficients(data_dir)
    fit = model.lift if "_cl" in file else model.drag
    for a in past:
        assert a < pts[0, 0] or a > pts[-1, 0]  # really past the data
        (x0, y0), (x1, y1) = (pts[:2] if a < pts[0, 0] else pts[-2:])
        expected = y0 + (a - x0) * (y1 - y0) / (x1 - x0)
        i = int(np.argmin(np.abs(np.rad2deg(fit.alpha) - a)))
        assert fit.values[i] == pytest.approx(expected, rel=1e-13)
        held = pts[0, 1] if a < pts[0, 0] else pts[-1, 1]
        assert abs(fit.values[i] - held) > 1e-5  # and differs from holding the end value (by 5e-5 to 1e-3)


def test_third_derivative_of_quadratic_spline_is_zero(data_dir):
    model = get_species("snake").coefficients(data_dir)
    a = np.linspace(*model.alpha_range, 11)
    cl, cd = model.derivatives(a, order=3)
    assert np.all(cl[3] == 0) and np.all(cd[3] == 0)


def test_constant_model_has_zero_derivatives():
    m = get_species("constant").coefficients()
    cl, cd = m.derivatives(np.linspace(-3, 3, 7), order=3)
    assert np.all(cl[0] == 0.54) and np.all(cd[0] == 0.29)
    assert np.all(cl[1:] == 0) and np.all(cd[1:] == 0)


def test_outside_range_is_explicit(data_dir):
    from glidecore import OutOfRangeError

    m = get_species("snake").coefficients(data_dir)
    out = np.deg2rad([-20.0, 0.0, 70.0])
    with pytest.raises(OutOfRangeError, match="-20 deg is outside the valid range"):
        m.cl(out)
    v = m.cl(out, outside="nan")
    assert np.isnan(v[0]) and np.isnan(v[2]) and np.isfinite(v[1])
    assert v[1] == m.lift.spline(0.0)  # inside the range, the spline itself
    with pytest.raises(OutOfRangeError, match="NaN"):
        m.cd(np.nan)
