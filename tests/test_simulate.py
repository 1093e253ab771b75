"""Simulated glides: convergence, stop reasons, physical against rescaled."""

import numpy as np
import pytest

from glidecore import ConstantCoefficients, OutOfRangeError, ParameterError, Scales, get_species, simulate


@pytest.mark.parametrize("v0", [(0.5, 0.0), (0.1, -0.2), (1.5, -1.0)])
def test_constant_coefficients_converge_to_equilibrium(v0):
    cl, cd = 0.54, 0.29
    r = simulate("constant", v0, 0.0, t_max=70.0)
    assert r.status == "time_limit" and r.t[-1] == 70.0
    assert abs(r.gamma[-1] - np.arctan(cd / cl)) < 1e-8
    assert abs(r.v[-1] - (cl * cl + cd * cd) ** -0.25) < 1e-8


def test_stops_where_alpha_leaves_the_data_range():
    m = get_species("snake").coefficients()
    r = simulate("snake", (0.3, 0.0), np.deg2rad(5.0))
    assert r.status == "alpha_range"
    edge = min(m.alpha_range, key=lambda e: abs(e - r.alpha[-1]))
    assert abs(r.alpha[-1] - edge) < 1e-9
    inside = r.alpha[:-1]
    assert np.all((inside >= m.alpha_min - 1e-12) & (inside <= m.alpha_max + 1e-12))


def test_ground_and_box_events():
    r = simulate("constant", (1.0, 0.0), 0.0, height=5.0)
    assert r.status == "ground" and abs(r.z[-1]) < 1e-9 and np.all(r.z[:-1] > 0)
    r = simulate("constant", (1.0, 0.0), 0.0, box=((0.0, 1.25), (-0.5, 0.0)))
    assert r.status == "velocity_box" and abs(r.vz[-1] + 0.5) < 1e-9


def test_pitch_as_function_of_time():
    f = lambda t: np.deg2rad(2.0) * np.sin(t)  # noqa: E731
    r = simulate("constant", (1.0, 0.0), f, t_max=5.0, dt=0.5)
    np.testing.assert_allclose(r.pitch, f(r.t), rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.alpha, r.gamma + r.pitch, atol=1e-15)
    np.testing.assert_allclose(r.t, np.r_[np.arange(0.0, 5.0, 0.5), 5.0])


def test_positions_integrate_velocities():
    r = simulate("squirrel", (0.6, -0.1), 0.0, t_max=8.0)
    from scipy.integrate import cumulative_trapezoid

    # trapezoid error on the adaptive grid is small but not zero
    np.testing.assert_allclose(r.x, cumulative_trapezoid(r.vx, r.t, initial=0.0), atol=2e-4)
    np.testing.assert_allclose(r.z, cumulative_trapezoid(r.vz, r.t, initial=0.0), atol=2e-4)


def test_physical_snake_from_10_m_matches_rescaled_converted():
    """eq 2.3-2.4 integrated in seconds and metres against eq 2.5-2.6 converted with SI eq 2.5."""
    sc = get_species("snake").physical_defaults().scales()
    v0_ms = np.array([4.0, -1.0])
    theta = np.deg2rad(3.0)
    dt_r = 0.05
    phys = simulate("snake", v0_ms, theta, physical=True, height=10.0, t_max=60.0, dt=dt_r * sc.time)
    resc = simulate("snake", v0_ms / sc.velocity, theta, height=10.0 / sc.length, t_max=60.0 / sc.time, dt=dt_r)
    assert phys.status == resc.status == "ground"
    assert phys.t.size == resc.t.size > 20
    np.testing.assert_allclose(phys.t, sc.to_physical("time", resc.t), rtol=1e-9)
    for a, b, q in ((phys.x, resc.x, "length"), (phys.z, resc.z, "length"),
                    (phys.vx, resc.vx, "velocity"), (phys.vz, resc.vz, "velocity")):
        # both integrators run at rtol 1e-10; their dense outputs agree far below 1e-7 of the range
        np.testing.assert_allclose(a, sc.to_physical(q, b), rtol=0, atol=1e-7 * np.max(np.abs(a)))
    np.testing.assert_allclose(phys.gamma, resc.gamma, rtol=0, atol=1e-7)
    assert phys.x[-1] > 5.0  # it really glided: more than 5 m forward from 10 m


def test_physical_needs_sizes():
    with pytest.raises(ParameterError, match="no physical sizes"):
        simulate("chukar", (3.0, 0.0), 0.0, physical=True)
    r = simulate("chukar", (3.0, 0.0), 0.0, physical=True, scales=Scales(0.02, 0.05), height=2.0)
    assert r.units == "physical"


def test_bad_simulation_input():
    with pytest.raises(OutOfRangeError, match="initial angle of attack"):
        simulate("snake", (1.0, 0.0), np.deg2rad(80.0))
    with pytest.raises(ParameterError, match="v0 must be finite"):
        simulate("constant", (np.nan, 0.0), 0.0)
    with pytest.raises(ParameterError, match="pitch must be finite"):
        simulate("constant", (1.0, 0.0), np.inf)
    with pytest.raises(ParameterError, match="t_max"):
        simulate("constant", (1.0, 0.0), 0.0, t_max=-1)
    with pytest.raises(ParameterError, match="height"):
        simulate("constant", (1.0, 0.0), 0.0, height=0.0)
    with pytest.raises(ParameterError, match="pitch function's value at t = 0 must be finite, got nan"):
        simulate("constant", (1.0, 0.0), lambda t: np.nan)
    with pytest.raises(ParameterError, match=r"v0 = \(0, 0\) has zero speed"):
        simulate("constant", (0.0, 0.0), 0.0)
    with pytest.raises(ParameterError, match=r"pitch = 120 deg is beyond \+-90 deg"):
        simulate("constant", (1.0, 0.0), np.deg2rad(120.0))
    with pytest.raises(ParameterError, match=r"value at t = 0\.5\d* = 114\.592 deg is beyond \+-90 deg"):
        simulate("constant", (1.0, 0.0), lambda t: 0.0 if t < 0.5 else 2.0, t_max=2.0)
    with pytest.raises(ParameterError, match="max_steps must be a whole number"):
        simulate("constant", (1.0, 0.0), 0.0, max_steps=0)


def test_step_limit_ends_a_glide_with_its_result():
    """A t_max far beyond any glide stops at the step limit with the glide up to there, not endlessly."""
    full = simulate("constant", (1.0, 0.0), 0.0, t_max=50.0)
    r = simulate("constant", (1.0, 0.0), 0.0, t_max=1e12, max_steps=40)
    assert r.status == "step_limit" and "40 steps" in r.message and "1e+12" in r.message
    assert 0 < r.t[-1] < 50.0 and r.t.size == 41  # t = 0 and 40 steps, the last one where it stopped
    # the same integration as without a limit, step for step and bit for bit; the stop state comes from
    # the integrator's interpolant at the step's end, equal to its last step to rounding
    np.testing.assert_array_equal(r.t, full.t[:41])
    np.testing.assert_array_equal(r.vx[:40], full.vx[:40])
    np.testing.assert_array_equal(r.z[:40], full.z[:40])
    np.testing.assert_allclose([r.vx[40], r.vz[40], r.z[40]], [full.vx[40], full.vz[40], full.z[40]], rtol=1e-14)
    with pytest.raises(ParameterError, match="CD"):
        ConstantCoefficients(0.5, 0.0)
