"""Terminal velocity manifolds, many-trajectory integration and basins, against independent computations."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import model, rad
from glidecore.analysis.basins import basins, launch_grid
from glidecore.analysis.equilibria import equilibria
from glidecore.errors import ParameterError
from glidecore.analysis.manifolds import (acceleration_along, approximate_manifold, approximation_errors,
                                 integrate_manifold, saddle_manifolds, slow_directions)
from glidecore.runtime.system import cartesian_jacobian, cartesian_rhs, polar_rhs, to_polar
from glidecore.trajectories import integrate_many


@pytest.fixture(scope="module")
def snake5():
    c = model("snake")
    eqs = equilibria(c, rad(5.0))
    return c, eqs, next(e for e in eqs if e.type == "saddle")


@pytest.mark.parametrize("sign", [1, -1])
def test_approximation_error_shrinks_with_order_near_the_snake_saddle(snake5, sign):
    # paper figure 5(b ii) inset: flying snake at pitch 5 deg
    c, eqs, sad = snake5
    r = approximation_errors(c, sad, [0.02, 0.01, 0.005, 0.0025], sign=sign)
    for k, p in (("order1", 2), ("order2", 3), ("order3", 4)):
        slopes = np.log2(r[k][:-1] / r[k][1:])
        assert np.all(np.abs(slopes - p) < 0.15), (k, slopes)
    assert np.all(r["order3"] < r["order2"]) and np.all(r["order2"] < r["order1"])


def test_unstable_manifold_joins_the_stable_node(snake5):
    c, eqs, sad = snake5
    (m,) = saddle_manifolds(c, rad(5.0))
    ends = sorted(b.end for b in m.unstable)
    node = next(e for e in eqs if e.type == "stable node")
    assert f"reached the stable node at gamma = {np.rad2deg(node.gamma):.3f} deg" in ends
    # each branch is a trajectory: re-integrate from a middle point with another method
    for b in m.unstable + m.stable:
        i = len(b.t) // 3
        sol = solve_ivp(lambda t, y: cartesian_rhs(y[0], y[1], sad.pitch, c), (b.t[i], b.t[i + 20]),
                        [b.vx[i], b.vz[i]], method="LSODA", rtol=1e-11, atol=1e-13)
        assert np.hypot(sol.y[0, -1] - b.vx[i + 20], sol.y[1, -1] - b.vz[i + 20]) < 1e-8
        assert (b.t[-1] > 0) == (b.kind == "unstable")


def test_eigenvectors_and_flow_on_the_manifold(snake5):
    c, eqs, sad = snake5
    ap = approximate_manifold(c, sad, "unstable")
    assert ap.l1 > 0 > ap.l2
    A = np.array([[0.0, 0.0], [0.0, 0.0]])
    # eigenvectors of the FD polar Jacobian
    h = 1e-6
    for j in range(2):
        e = np.eye(2)[j] * h
        A[:, j] = (np.array(polar_rhs(sad.gamma + e[0], sad.v + e[1], sad.pitch, c))
                   - np.array(polar_rhs(sad.gamma - e[0], sad.v - e[1], sad.pitch, c))) / (2 * h)
    np.testing.assert_allclose(A @ ap.E[:, 0], ap.l1 * ap.E[:, 0], atol=1e-7)
    np.testing.assert_allclose(A @ ap.E[:, 1], ap.l2 * ap.E[:, 1], atol=1e-7)
    # flow on the manifold, eq 6.69-6.70: x' from the true field at the approximate curve, error O(x^4)
    l1, c2, c3 = ap.flow
    errs = []
    for x in (0.01, 0.005):
        g, v = ap.polar(x, 3)
        dg, dv = polar_rhs(g, v, sad.pitch, c)
        xdot = np.linalg.solve(ap.E, [dg, dv])[0]
        errs.append(abs(xdot - (l1 * x + c2 * x * x + c3 * x ** 3)))
    assert np.log2(errs[0] / errs[1]) > 3.8


def test_acceleration_along_the_manifold_vanishes_at_the_saddle_and_matches_the_numerical_curve(snake5):
    c, eqs, sad = snake5
    ap = approximate_manifold(c, sad, "unstable")
    assert acceleration_along(c, ap, 0.0) < 1e-13
    b = integrate_manifold(c, sad, "unstable", -1, n=2000)
    g, v = to_polar(b.vx, b.vz)
    x, _ = ap.to_eigen(g, v)
    i = np.argmin(np.abs(x + 0.01))
    acc3 = acceleration_along(c, ap, x[i], 3)
    acc2 = acceleration_along(c, ap, x[i], 2)
    assert abs(acc3 - b.acceleration[i]) < abs(acc2 - b.acceleration[i])
    assert abs(acc3 - b.acceleration[i]) < 1e-4 * b.acceleration[i] + 1e-9


def test_slow_direction_of_a_stable_node(snake5):
    c, eqs, sad = snake5
    br = slow_directions(c, rad(5.0))
    assert len(br) == 2
    node = next(e for e in eqs if e.type == "stable node")
    ap = approximate_manifold(c, node, "slow")
    assert ap.l2 < ap.l1 < 0
    J = cartesian_jacobian(node.vx, node.vz, node.pitch, c)
    # the slow direction leaves the node along the Cartesian image of e_1
    b = br[0]
    d = np.array([b.vx[1] - b.vx[0], b.vz[1] - b.vz[0]])
    w, V = np.linalg.eig(J)
    slow = np.real(V[:, np.argmax(np.real(w))])
    assert abs(abs(np.dot(d, slow)) / np.linalg.norm(d) - 1) < 1e-3


def test_manifold_bad_input(snake5):
    c, eqs, sad = snake5
    node = next(e for e in eqs if e.type == "stable node")
    with pytest.raises(ParameterError, match="needs a saddle"):
        approximate_manifold(c, node, "unstable")
    with pytest.raises(ParameterError, match="which must be"):
        approximate_manifold(c, sad, "sideways")
    with pytest.raises(ParameterError, match="sign"):
        integrate_manifold(c, sad, "unstable", 0)
    foc = equilibria(model("kinematic_squirrel"), 0.0)[0]
    with pytest.raises(ParameterError, match="focus"):
        approximate_manifold(model("kinematic_squirrel"), foc, "slow")


def test_integrate_many_matches_solve_ivp():
    c = model("squirrel")
    vx0, vz0 = np.array([0.5, 1.0, 1.5]), np.array([0.0, -0.2, -0.5])
    ens = integrate_many(c, vx0, vz0, 0.0, t_max=5.0, dt=0.01)
    assert list(ens.status) == ["time_limit"] * 3
    for k in range(3):
        sol = solve_ivp(lambda t, y: cartesian_rhs(y[0], y[1], 0.0, c), (0, 5.0), [vx0[k], vz0[k]],
                        method="DOP853", rtol=1e-11, atol=1e-13, t_eval=ens.t)
        assert np.abs(sol.y[0] - ens.vx[:, k]).max() < 1e-7
        assert np.abs(sol.y[1] - ens.vz[:, k]).max() < 1e-7


def test_integrate_many_bad_input():
    c = model("squirrel")
    with pytest.raises(ParameterError, match="same size"):
        integrate_many(c, [1.0, 2.0], [0.0], 0.0)
    with pytest.raises(ParameterError, match="finite"):
        integrate_many(c, [np.nan], [0.0], 0.0)
    with pytest.raises(ParameterError, match="zero"):
        integrate_many(c, [0.0], [0.0], 0.0)
    with pytest.raises(ParameterError, match="positive"):
        integrate_many(c, [1.0], [0.0], 0.0, dt=-1)


@pytest.mark.slow
def test_basins_of_the_squirrel_at_zero_pitch():
    c = model("squirrel")
    b = basins(c, 0.0)
    fr = b.fractions()
    assert len(b.attractors) == 2 and b.outcome.size == 24 * 9
    # launches outside the data range, counted independently from the launch angles (range -20..60 deg)
    launch_alpha = -np.degrees(np.arctan2(b.vz0, b.vx0))
    assert fr["outside_at_launch"] == pytest.approx(np.mean((launch_alpha < -20) | (launch_alpha > 60)), abs=1e-15)
    assert 0.0 < fr["outside_at_launch"] < fr["fell"] < 1.0  # some of the take-off region falls
    # independent check of a sample of launches: each alone with solve_ivp, the data-range edge as an event
    from glidecore.runtime.system import angle_of_attack

    def edge(t, y):
        a = angle_of_attack(y[0], y[1], 0.0)
        return min(a - c.alpha_min, c.alpha_max - a)

    edge.terminal = True
    rng = np.random.default_rng(3)
    for i in rng.choice(b.outcome.size, 12, replace=False):
        if b.outcome[i] == -3:
            assert edge(0, [b.vx0[i], b.vz0[i]]) < 0
            continue
        sol = solve_ivp(lambda t, y: cartesian_rhs(y[0], y[1], 0.0, c, outside="extend"), (0, b.t_max),
                        [b.vx0[i], b.vz0[i]], method="DOP853", rtol=1e-10, atol=1e-12, events=edge)
        end = sol.y[:, -1]
        if b.outcome[i] >= 0:
            e = b.attractors[b.outcome[i]]
            assert sol.status == 0 and np.hypot(end[0] - e.vx, end[1] - e.vz) < 1e-3
        else:
            assert b.outcome[i] == -1 and sol.status == 1


def test_launch_grid_and_bad_pitch():
    vx, vz = launch_grid((0.1, 1.0, 3), (-0.1, 0.0, 2))
    assert vx.size == 6 and set(np.round(vx, 12)) == {0.1, 0.55, 1.0}
    with pytest.raises(ParameterError):
        basins(model("squirrel"), float("inf"))


@pytest.mark.parametrize("sid", ["snake", "squirrel"])
def test_branches_of_many_pitches_together_equal_them_pitch_by_pitch(sid):
    """The slider's frames integrate the manifold branches of all their pitches in one solve_many call. Each
    branch has its own steps, but the products of the stage coefficients with the stages are BLAS calls whose
    rounding depends on how many branches run together, so the two agree to the integrator's accuracy, not
    bit for bit: the same ends, end states within 1e-8 (measured 7e-10 over the snake's 89 frames), and the
    same curves (linear interpolation between the drawn points, 0.005 apart, is good to 1e-4)."""
    import math

    from glidecore.analysis.bifurcation import critical_points
    from glidecore.analysis.manifolds import saddle_manifolds, saddle_manifolds_at_pitches
    from glidecore.report.slider import slider_box, slider_pitches
    from glidecore.species import coefficients_of

    c = coefficients_of(sid)
    pitches = slider_pitches(critical_points(c), ())[::6]
    box = slider_box(c, pitches)
    rad = [math.radians(p) for p in pitches]
    together = saddle_manifolds_at_pitches(c, rad, box)
    n = 0
    for r, many in zip(rad, together):
        one = saddle_manifolds(c, r, box=box)
        assert [s.saddle.gamma for s in one] == [s.saddle.gamma for s in many]
        for sa, sb in zip(one, many):
            for x, y in zip(sa.unstable + sa.stable, sb.unstable + sb.stable):
                assert (x.kind, x.sign, x.end) == (y.kind, y.sign, y.end)
                assert abs(x.t[-1] - y.t[-1]) < 1e-7
                assert np.hypot(x.vx[-1] - y.vx[-1], x.vz[-1] - y.vz[-1]) < 1e-8
                o = np.argsort(y.t)
                gap = np.hypot(np.interp(x.t, y.t[o], y.vx[o]) - x.vx, np.interp(x.t, y.t[o], y.vz[o]) - x.vz)
                assert np.max(gap) < 1e-4
                n += 1
    assert n >= 8  # the pitches have saddles (4 branches each): the comparison compared branches
