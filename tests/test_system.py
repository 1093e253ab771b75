"""The glide system: one set of equations with a pitch input, outputs and stopping rules, in two unit systems."""

import numpy as np
import pytest

from conftest import model
from glidecore import GlideSystem, ParameterError, Scales, get_species
from glidecore.runtime.system import glide_angle, to_cartesian

SNAKE_SCALES = Scales(0.00439082068965517, 0.022)


def _states(c, n=50, seed=0):
    """Random 4-states whose angle of attack at pitch 0.05 lies inside the data range."""
    rng = np.random.default_rng(seed)
    lo, hi = c.alpha_range if np.isfinite(c.alpha_min) else (-1.0, 1.0)  # constant coefficients: any angle
    alpha = rng.uniform(lo + 0.01, hi - 0.01, n)
    vx, vz = to_cartesian(alpha - 0.05, rng.uniform(0.3, 2.0, n))
    return np.array([rng.normal(size=n), rng.normal(size=n), vx, vz])


@pytest.mark.parametrize("sid", ["snake", "kinematic_squirrel", "constant"])
def test_jacobian_against_central_differences(sid):
    c = model(sid)
    s = GlideSystem(c, pitch=0.05)
    y = _states(c, 8)[:, 0]
    J = s.jacobian(0.0, y)
    h = 1e-6
    for k in range(4):
        e = np.zeros(4)
        e[k] = h
        fd = (s.rhs(0.0, y + e) - s.rhs(0.0, y - e)) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, rtol=0, atol=1e-7 * max(1.0, np.abs(J).max()))
    # the pitch column of the linearisation
    f, J2, f_th = s.linearization(y[2], y[3], 0.05)
    fd = (s.rhs(0.0, y[2:], 0.05 + h) - s.rhs(0.0, y[2:], 0.05 - h)) / (2 * h)
    np.testing.assert_allclose(f_th, fd, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(f, s.rhs(0.0, y[2:]))


def test_physical_units_are_the_rescaled_equations_scaled():
    """eq 2.3-2.4 in m/s against eq 2.5-2.6 with V = sqrt(c g / eps), A = g (SI eq 2.5)."""
    c = model("snake")
    phys = GlideSystem(c, "physical", SNAKE_SCALES)
    resc = GlideSystem(c)
    y = _states(c)
    V, L, T = SNAKE_SCALES.velocity, SNAKE_SCALES.length, SNAKE_SCALES.time
    yp = y * np.array([L, L, V, V])[:, None]
    dp = phys.rhs(0.0, yp, 0.05)
    dr = resc.rhs(0.0, y, 0.05)
    np.testing.assert_allclose(dp, dr * np.array([V, V, SNAKE_SCALES.g, SNAKE_SCALES.g])[:, None], rtol=1e-12,
                               atol=1e-12)
    # and the physical linearisation against central differences of the physical (trigonometric) form
    f, J, f_th = phys.linearization(yp[2], yp[3], 0.05)
    h = 1e-6
    for k in range(2):
        e = np.zeros((2, 1))
        e[k] = h * V
        fd = (phys.rhs(0.0, yp[2:] + e, 0.05) - phys.rhs(0.0, yp[2:] - e, 0.05)) / (2 * h * V)
        np.testing.assert_allclose(J[:, k], fd, rtol=0, atol=1e-6 * np.abs(J).max())
    np.testing.assert_allclose(f, dp[2:], rtol=1e-12, atol=1e-12)
    assert T == pytest.approx(L / V, rel=1e-15)


def test_vectorised_over_many_states_equals_one_at_a_time():
    c = model("squirrel")
    s = GlideSystem(c)
    y = _states(c, 30)
    many = s.rhs(0.0, y, 0.05)
    one = np.column_stack([s.rhs(0.0, y[:, i], 0.05) for i in range(y.shape[1])])
    np.testing.assert_array_equal(many, one)
    out = s.outputs(y, 0.05)
    assert out["gamma"].shape == (30,) and out["in_range"].all()


def test_outputs_forces_and_coefficients():
    sp = get_species("squirrel")
    c = sp.coefficients()
    p = sp.physical_defaults()
    s = GlideSystem(c, "physical", p.scales(), mass=p.mass)
    vx, vz, pitch = 8.0, -3.0, np.deg2rad(4.0)
    out = s.outputs([0.0, 10.0, vx, vz], pitch)
    gam = -np.arctan2(vz, vx)
    assert out["gamma"] == gam and out["alpha"] == gam + pitch and out["v"] == np.hypot(vx, vz)
    cl, cd = c.clcd(gam + pitch)
    assert out["cl"] == cl and out["cd"] == cd
    # L = rho v^2 S CL / 2 with rho S / (2 m) = eps / c: L = m (eps / c) v^2 CL
    rho_s_half = p.epsilon / p.chord * p.mass
    assert out["lift"] == pytest.approx(rho_s_half * (vx * vx + vz * vz) * cl, rel=1e-14)
    assert out["drag"] == pytest.approx(rho_s_half * (vx * vx + vz * vz) * cd, rel=1e-14)
    # the force balance: m a = L (sin g, cos g) + D (-cos g, sin g) - m g (0, 1)
    ax = (out["lift"] * np.sin(gam) - out["drag"] * np.cos(gam)) / p.mass
    az = (out["lift"] * np.cos(gam) + out["drag"] * np.sin(gam)) / p.mass - 9.81
    assert out["ax"] == pytest.approx(ax, rel=1e-12) and out["az"] == pytest.approx(az, rel=1e-12)
    # rescaled: forces in units of the weight, L/(m g) = v^2 CL
    r = GlideSystem(c).outputs([0.9, -0.2], pitch)
    assert r["lift"] == pytest.approx((0.81 + 0.04) * r["cl"], rel=1e-15)


def test_data_range_rule():
    c = model("snake")  # -10 .. 60 deg
    s = GlideSystem(c)
    pitch = np.deg2rad(5.0)
    gam = np.deg2rad([-15.0, -14.999, 20.0, 54.999, 55.001])
    vx, vz = to_cartesian(gam, 1.0)
    inside = s.in_range(vx, vz, pitch)
    assert inside.tolist() == [True, True, True, True, False]
    margin = s.range_margin(vx, vz, pitch)
    np.testing.assert_allclose(margin, np.deg2rad([0.0, 0.001, 35.0, 0.001, -0.001]), atol=1e-12)
    assert GlideSystem(model("constant")).range_margin(1.0, 0.0, 0.3) == np.inf


def test_pitch_input_constant_function_or_set_between_steps():
    s = GlideSystem(model("constant"), pitch=0.1)
    assert s.pitch_at(5.0) == 0.1
    s.set_pitch(lambda t: 0.01 * t)
    assert s.pitch_at(2.0) == pytest.approx(0.02)
    s.set_pitch(-0.2)
    y = np.array([0.0, 0.0, 1.0, -0.3])
    np.testing.assert_array_equal(s.rhs(0.0, y), s.rhs(0.0, y, -0.2))
    for bad in (np.nan, np.inf, 2.0, "x"):
        with pytest.raises(ParameterError):
            s.set_pitch(bad)
    s.set_pitch(lambda t: np.nan)
    with pytest.raises(ParameterError, match="pitch function's value at t = 1"):
        s.rhs(1.0, y)


def test_bad_construction():
    c = model("snake")
    with pytest.raises(ParameterError, match="units must be one of"):
        GlideSystem(c, "imperial")
    with pytest.raises(ParameterError, match="physical units need scales"):
        GlideSystem(c, "physical")
    with pytest.raises(ParameterError, match="mass must be finite and positive"):
        GlideSystem(c, "physical", SNAKE_SCALES, mass=0.0)


def test_the_library_uses_the_one_system():
    """simulate, the many-trajectory integrator and the equations agree on one glide."""
    from glidecore import integrate_many, simulate

    c = model("squirrel")
    g = simulate(c, (0.7, -0.1), 0.0, t_max=3.0, dt=0.5)
    ens = integrate_many(c, [0.7], [-0.1], 0.0, t_max=3.0, dt=0.001, n_out=7)
    np.testing.assert_allclose(ens.vx[:, 0], g.vx[:7], rtol=0, atol=1e-9)  # RK4 at dt 1e-3 vs RK45 at rtol 1e-10
    np.testing.assert_allclose(ens.vz[:, 0], g.vz[:7], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(g.gamma, glide_angle(g.vx, g.vz))


def test_one_outside_default_raise_and_the_integrand_continues_the_end_pieces():
    """Outside the data range every method of the system and every module function raises by default (the
    coefficient models' own default); an integrator's integrand continues the end pieces, as 'extend'."""
    from glidecore import OutOfRangeError, cartesian_rhs
    from glidecore.runtime.system import angle_of_attack

    c = model("snake")
    s = GlideSystem(c)
    lo, hi = c.alpha_range
    v = to_cartesian(hi + 0.2 - 0.05, 1.0)  # angle of attack 0.2 rad past the top of the range at pitch 0.05
    assert angle_of_attack(*v, 0.05) > hi
    for call in (lambda: s.rhs(0.0, list(v), 0.05), lambda: s.accelerations(*v, 0.05),
                 lambda: s.linearization(*v, 0.05), lambda: s.outputs(list(v), 0.05),
                 lambda: s.jacobian(0.0, list(v), 0.05), lambda: cartesian_rhs(*v, 0.05, c)):
        with pytest.raises(OutOfRangeError, match="outside the valid range"):
            call()
    ext = np.array(cartesian_rhs(*v, 0.05, c, outside="extend"))
    np.testing.assert_array_equal(s.integrand(0.05)(0.0, list(v)), ext)
    np.testing.assert_array_equal(s.rhs(0.0, list(v), 0.05, outside="extend"), ext)
    inside = to_cartesian(0.5 * (lo + hi) - 0.05, 1.0)  # inside, the default and 'extend' agree bit for bit
    np.testing.assert_array_equal(s.rhs(0.0, list(inside), 0.05), s.integrand(0.05)(0.0, list(inside)))


def test_analyses_resolve_one_system_per_model_and_keep_what_depends_on_the_coefficients_alone():
    """system_of: one rescaled system per coefficient model, whatever names the model; the critical points
    and the branch are computed once on it; an analysis given the system equals one given the id; the model
    pickles without its system; a physical system resolves to its model's rescaled system."""
    import pickle

    from glidecore import coefficients_of, critical_points, equilibria, system_of

    c = coefficients_of("snake")
    s = system_of("snake")
    assert s.units == "rescaled" and s.coefficients is c
    assert system_of(c) is s and system_of(s) is s and system_of(get_species("snake")) is s
    assert coefficients_of(s) is c
    d = critical_points("snake")
    assert critical_points(s) is d and critical_points(c) is d  # kept on the system: computed once
    assert critical_points(s, n_grid=4001) is not d  # another grid is another result
    fresh = critical_points(pickle.loads(pickle.dumps(c)))  # the copy has no system: computed again, the same
    assert fresh is not d and fresh.as_dict() == d.as_dict()
    assert not hasattr(pickle.loads(pickle.dumps(c)), "_glide_system")
    assert [e.as_dict() for e in equilibria(s, 0.1)] == [e.as_dict() for e in equilibria("snake", 0.1)]
    phys = GlideSystem(c, "physical", SNAKE_SCALES)
    assert system_of(phys) is s
