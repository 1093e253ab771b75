"""The glide of a Reynolds family (issue 33): glidecore.analysis.reynolds_glide.simulate_family, checked against
glidecore.simulate (a family of identical members), an equilibrium of glidecore.analysis.reynolds (launched there,
it stays), and an independent solve_ivp of analysis.reynolds.rhs in (gamma, v) form; and the family's exact
two-dimensional tables (what its FMU carries) against the family."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from glidecore import load_species_file, simulate
from glidecore.aero.reynolds import ReynoldsFamily
from glidecore.aero.reynolds_tables import family_tables
from glidecore.analysis.reynolds import family_of, reynolds_equilibria, rhs
from glidecore.analysis.reynolds_glide import GliderSize, simulate_family
from glidecore.errors import OutOfRangeError, ParameterError
from glidecore.runtime.reynolds import ReynoldsTables, tables_digest

HERE = Path(__file__).parent / "data" / "solver_polars"
#: Re* = 6.98e4: the sd7003 family's equilibria at pitch -4..2 deg fly inside its Re range 6e4..2e5
SIZE = GliderSize(0.1, 0.0148, 0.1)


@pytest.fixture(scope="module")
def sd7003():
    return family_of(HERE / "family")


def _launch(e, factor=1.0, dgamma=0.0):
    g = np.deg2rad(e.gamma_deg) + dgamma
    return factor * e.v * np.cos(g), -factor * e.v * np.sin(g)


def _same_family(n=3):
    model = load_species_file(HERE / "sd7003_xflr5_661.txt").coefficients()
    return model, ReynoldsFamily([(r, model) for r in np.geomspace(1e2, 1e8, n)], "same")


@pytest.mark.parametrize("n", [2, 4])
@pytest.mark.parametrize("physical", [False, True])
def test_identical_members_give_simulates_glide(n, physical):
    model, fam = _same_family(n)
    sc = SIZE.scales
    v0 = np.array([1.3, -0.2]) * (sc.velocity if physical else 1.0)
    pitch = lambda t: np.deg2rad(1.0 + 2.0 * np.sin(0.3 * t / (sc.time if physical else 1.0)))  # noqa: E731
    dt = 0.25 * (sc.time if physical else 1.0)
    t_max = 15.0 * (sc.time if physical else 1.0)
    ref = simulate(model, v0, pitch, physical=physical, scales=sc if physical else None, dt=dt, t_max=t_max)
    got = simulate_family(fam, SIZE, v0, pitch, physical=physical, dt=dt, t_max=t_max)
    assert got.status == ref.status and got.units == ref.units
    assert got.t.size == ref.t.size > 50
    np.testing.assert_array_equal(got.t, ref.t)
    for k in ("x", "z", "vx", "vz", "gamma", "alpha", "pitch"):
        a, b = getattr(got, k), getattr(ref, k)
        assert np.max(np.abs(a - b)) <= 1e-10 * max(1.0, np.max(np.abs(b))), k


@pytest.mark.parametrize("pitch_deg, which", [(0.0, 0), (-4.0, 0), (2.0, 1)])
def test_an_equilibrium_launched_exactly_stays_there(sd7003, pitch_deg, which):
    """Stable nodes (to t = 30) and a saddle (to t = 10 / lambda_max, while a deviation grows by exp(10)): the glide
    keeps the equilibrium's speed and glide angle, whose residual is at rounding."""
    e = reynolds_equilibria(sd7003, np.deg2rad(pitch_deg), SIZE.re_star)[which]
    assert e.residual < 1e-13
    lam = max(re for re, _ in e.eigenvalues)
    t_max = 30.0 if lam < 0 else 10.0 / lam
    g = simulate_family(sd7003, SIZE, _launch(e), np.deg2rad(pitch_deg), t_max=t_max, dt=t_max / 50)
    assert g.status == "time_limit" and g.t.size == 51
    assert np.max(np.abs(g.v - e.v)) < 1e-9 * e.v
    assert np.max(np.abs(np.rad2deg(g.gamma) - e.gamma_deg)) < 1e-8
    if lam > 0:  # a launch 1e-8 off the saddle's speed grows away: the test can fail
        assert e.type == "saddle"
        off = simulate_family(sd7003, SIZE, _launch(e, 1.0 + 1e-8), np.deg2rad(pitch_deg), t_max=t_max, dt=t_max / 50)
        assert np.max(np.abs(off.v - e.v)) > 100 * 1e-8 * e.v  # grown a hundredfold


@pytest.mark.slow
def test_the_glide_against_an_independent_solve_of_the_polar_form(sd7003):
    """gamma' = -v CL + cos(gamma)/v, v' = -v^2 CD + sin(gamma) at Re = Re* v (analysis.reynolds.rhs), DOP853 at
    rtol 1e-12, with a pitch that changes in time: the Cartesian glide's speed and glide angle agree to 1e-8."""
    pitch = lambda t: np.deg2rad(-1.0 + 1.5 * np.sin(0.4 * t))  # noqa: E731
    e = reynolds_equilibria(sd7003, pitch(0.0), SIZE.re_star)[0]
    v0 = _launch(e, 1.15, np.deg2rad(2.0))
    g = simulate_family(sd7003, SIZE, v0, pitch, t_max=20.0, dt=0.5)
    assert g.status == "time_limit"
    gam0, sp0 = -np.arctan2(v0[1], v0[0]), np.hypot(*v0)
    ref = solve_ivp(lambda t, y: rhs(y[0], y[1], pitch(t), sd7003, SIZE.re_star), (0.0, 20.0), [gam0, sp0],
                    method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    y = ref.sol(g.t)
    assert np.max(np.abs(g.gamma - y[0])) < 1e-8
    assert np.max(np.abs(g.v - y[1]) / y[1]) < 1e-8
    assert np.ptp(g.v) > 0.1  # a glide with real speed changes, through the family's Re range
    # x, z by the quadrature of v (cos gamma, -sin gamma) on the reference's dense output
    tt = np.linspace(0.0, 20.0, 40001)
    yy = ref.sol(tt)
    from scipy.integrate import cumulative_simpson
    x = cumulative_simpson(yy[1] * np.cos(yy[0]), x=tt, initial=0.0)
    z = cumulative_simpson(-yy[1] * np.sin(yy[0]), x=tt, initial=0.0)
    assert abs(g.x[-1] - x[-1]) < 1e-8 * abs(x[-1]) and abs(g.z[-1] - z[-1]) < 1e-8 * abs(z[-1])


def test_physical_and_rescaled_glides_are_the_same_glide(sd7003):
    """Re = rho |v| c / mu (physical) and Re* |v-hat| (rescaled) are the same number: the states agree."""
    e = reynolds_equilibria(sd7003, 0.0, SIZE.re_star)[0]
    v0 = np.array(_launch(e, 1.2))
    sc = SIZE.scales
    r = simulate_family(sd7003, SIZE, v0, 0.0, t_max=10.0, dt=0.5)
    p = simulate_family(sd7003, SIZE, v0 * sc.velocity, 0.0, physical=True, t_max=10.0 * sc.time, dt=0.5 * sc.time)
    assert p.units == "physical" and p.scales == sc
    np.testing.assert_allclose(p.t / sc.time, r.t, rtol=1e-12)
    for k, q in (("x", sc.length), ("z", sc.length), ("vx", sc.velocity), ("vz", sc.velocity)):
        np.testing.assert_allclose(getattr(p, k) / q, getattr(r, k), rtol=1e-8, atol=1e-9)


def test_the_glide_stops_where_its_reynolds_number_leaves_the_family(sd7003):
    up = np.deg2rad(20.0)  # climbing at Re* v = 6.3e4 (the family starts at 6e4), alpha 0: it slows below
    g = simulate_family(sd7003, SIZE, (0.9 * np.cos(up), 0.9 * np.sin(up)), up)
    assert g.status == "alpha_range" and "Reynolds number left the family's range" in g.message
    assert SIZE.re_star * g.v[-1] == pytest.approx(sd7003.reynolds[0], rel=1e-9)
    assert np.all(SIZE.re_star * g.v[:-1] > sd7003.reynolds[0])
    e = reynolds_equilibria(sd7003, 0.0, SIZE.re_star)[0]
    with pytest.raises(OutOfRangeError, match="launch's Reynolds number"):
        simulate_family(sd7003, SIZE, _launch(e, 3.0), 0.0)
    with pytest.raises(ParameterError, match="GliderSize"):
        simulate_family(sd7003, (0.1, 0.0148, 0.1), _launch(e), 0.0)
    with pytest.raises(ParameterError, match="mass"):
        GliderSize(-1.0, 0.01, 0.1)


def test_the_two_dimensional_tables_are_the_family(sd7003, tmp_path):
    """The FMU's tables (members' exact pieces times the weights' exact pieces in ln Re) against the family, on a
    grid and on floats, for 2, 3 and 4 members."""
    from test_reynolds import _synthetic

    two = family_of(HERE / "naca0012_neuralfoil.csv")
    for fam in (two, sd7003, _synthetic(tmp_path)):
        tab = family_tables(fam)
        a = np.linspace(fam.alpha_min, fam.alpha_max, 61)
        r = np.geomspace(fam.reynolds[0], fam.reynolds[-1], 37)
        A, R = np.meshgrid(a, r)
        cl, cd = fam.clcd(A, R)
        tl, td = tab.clcd_re(A, R)
        assert np.max(np.abs(tl - cl)) < 1e-13 and np.max(np.abs(td - cd)) < 1e-13
        fl = tab.clcd_re(float(a[7]), float(r[5]), "hold")
        assert fl[0] == pytest.approx(float(cl[5, 7]), abs=1e-13) and fl[1] == pytest.approx(float(cd[5, 7]), abs=1e-13)
        d = tab.as_dict()
        back = ReynoldsTables.from_dict(d, digest=tables_digest(d))
        np.testing.assert_array_equal(back.clcd_re(A, R)[0], tl)
        with pytest.raises(OutOfRangeError, match="Reynolds number"):
            tab.clcd_re(0.0, fam.reynolds[-1] * 1.01)
