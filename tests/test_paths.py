"""The vectorised DOP853 (glidecore/integrate/dop853.py) and the paths of many glides (trajectories.integrate_paths)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import glidecore as g
from glidecore.integrate import dop853
from glidecore.runtime.system import GlideSystem
from glidecore.trajectories import integrate_paths

BOX = (0.0, 1.25, -1.25, 0.0)


def _seeds(system, pitch):
    vx0 = np.r_[np.linspace(0.05, 1.25, 25), np.full(25, 1.25), np.linspace(0.05, 0.4, 10)]
    vz0 = np.r_[np.full(25, -1e-9), np.linspace(0.0, -1.25, 25), np.full(10, -0.05)]
    ok = (np.hypot(vx0, vz0) > 0.02) & (system.range_margin(vx0, vz0, pitch) > 0)
    return vx0[ok], vz0[ok]


def test_a_damped_rotation_to_its_tolerance_in_about_scipys_steps():
    M = np.array([[-0.1, 2.0], [-2.0, -0.1]])
    w, V = np.linalg.eig(M)
    y0 = np.array([[1.0, 0.3, -2.0], [0.0, 1.0, 0.5]])

    def exact(t, y):
        return (V @ np.diag(np.exp(w * t)) @ np.linalg.solve(V, y)).real

    sol = dop853.solve_many(lambda y: M @ y, y0, 10.0, rtol=1e-10, atol=1e-12)
    assert list(sol.status) == ["time_limit"] * 3 and np.all(sol.t_end == 10.0)
    for k in range(3):
        ys = np.array([exact(t, y0[:, k]) for t in sol.t[k]]).T
        assert np.max(np.abs(sol.y[k] - ys)) < 1e-8  # global error of a 1e-10 local tolerance over 20 rad
        assert np.allclose(sol.f[k], M @ sol.y[k], rtol=0, atol=1e-15)
        ref = solve_ivp(lambda t, y: M @ y, (0, 10), y0[:, k], method="DOP853", rtol=1e-10, atol=1e-12)
        assert abs(sol.steps[k] - (ref.t.size - 1)) <= 1  # the same controller


def test_a_margin_stops_each_copy_on_its_edge():
    # y' = (1, c): copy k crosses x = 0.7 at t = 0.7 - x0
    y0 = np.array([[0.0, 0.2, 0.69], [0.0, 1.0, -1.0]])
    sol = dop853.solve_many(lambda y: np.vstack([np.ones(y.shape[1]), 0.5 * np.ones(y.shape[1])]), y0, 5.0,
                            margin=lambda y: 0.7 - y[0])
    assert list(sol.status) == ["margin"] * 3
    assert np.allclose(sol.t_end, [0.7, 0.5, 0.01], rtol=0, atol=1e-13)
    assert all(abs(sol.y[k][0, -1] - 0.7) < 1e-13 for k in range(3))
    # a copy outside at the start stops there
    sol = dop853.solve_many(lambda y: y * 0 + 1.0, np.array([[0.8], [0.0]]), 1.0, margin=lambda y: 0.7 - y[0])
    assert sol.status[0] == "margin" and sol.t_end[0] == 0.0 and sol.t[0].size == 1


@pytest.mark.parametrize("sid, deg", [("snake", 5), ("squirrel", 0), ("sugar_glider", 10), ("kinematic_squirrel", 0)])
@pytest.mark.slow
def test_paths_equal_an_independent_integration_and_end_on_their_edges(sid, deg):
    c = g.get_species(sid).coefficients()
    pitch = math.radians(deg)
    system = GlideSystem(c)
    vx0, vz0 = _seeds(system, pitch)
    P = integrate_paths(c, vx0, vz0, pitch, box=BOX)
    assert len(P) == vx0.size and set(P.status) <= {"time_limit", "velocity_box", "alpha_range"}
    for k in range(len(P)):
        t = P.t[k]
        assert t[0] == 0.0 and P.vx[k][0] == vx0[k] and P.vz[k][0] == vz0[k]
        ref = solve_ivp(lambda _, y: system.accelerations(y[0], y[1], pitch, outside="extend"), (0, t[-1]), [vx0[k], vz0[k]],
                        method="RK45", rtol=1e-13, atol=1e-15, dense_output=True)
        assert np.max(np.abs(ref.sol(t) - np.vstack([P.vx[k], P.vz[k]]))) < 1e-9, k
        x, z = P.vx[k][-1], P.vz[k][-1]
        if P.status[k] == "time_limit":
            assert t[-1] == 30.0
        elif P.status[k] == "velocity_box":
            assert min(abs(x - BOX[0]), abs(x - BOX[1]), abs(z - BOX[2]), abs(z - BOX[3])) < 1e-12
        else:
            assert abs(system.range_margin(x, z, pitch)) < 1e-12
        inside = system.range_margin(P.vx[k], P.vz[k], pitch)
        assert np.all(inside[:-1] >= 0)


def test_paths_agree_with_simulate():
    """glidecore.simulate (RK45, rtol 1e-10) from the same launch, to the path's end: 1e-8."""
    c = g.get_species("snake").coefficients()
    pitch = math.radians(5)
    vx0, vz0 = _seeds(GlideSystem(c), pitch)
    P = integrate_paths(c, vx0[::6], vz0[::6], pitch, box=BOX)
    for k in range(len(P)):
        r = g.simulate(c, (vx0[::6][k], vz0[::6][k]), pitch, t_max=P.t[k][-1])
        assert abs(r.vx[-1] - P.vx[k][-1]) < 1e-8 and abs(r.vz[-1] - P.vz[k][-1]) < 1e-8, k


def test_drawn_points_keep_the_steps_and_follow_the_solution():
    c = g.get_species("squirrel").coefficients()
    system = GlideSystem(c)
    P = integrate_paths(c, [0.2, 1.2], [-0.01, -1.0], 0.0, box=BOX)
    for k in range(len(P)):
        t, vx, vz = P.drawn(k, max_gap=0.005)
        assert np.all(np.diff(t) > 0) and np.all(np.isin(P.t[k], t))
        assert vx[-1] == P.vx[k][-1] and vz[-1] == P.vz[k][-1]
        ref = solve_ivp(lambda _, y: system.accelerations(y[0], y[1], 0.0, outside="extend"), (0, P.t[k][-1]), [vx[0], vz[0]],
                        method="DOP853", rtol=1e-13, atol=1e-15, dense_output=True)
        assert np.max(np.abs(ref.sol(t) - np.vstack([vx, vz]))) < 1e-5  # cubic Hermite between the steps
        assert np.max(np.hypot(np.diff(vx), np.diff(vz))) < 0.0075


@pytest.mark.parametrize("kwargs, match", [
    ({"box": (0, 1, 0)}, "box must be"),
    ({"box": (1, 0, -1, 0)}, "box must be"),
    ({"box": (0, 1, -1, float("nan"))}, "box must be"),
    ({"rtol": 0.0}, "rtol must be"),
    ({"atol": -1.0}, "rtol must be"),
    ({"t_max": float("inf")}, "t_max must be"),
    ({"vx0": [float("nan")], "vz0": [0.0]}, "finite"),
    ({"vx0": [0.0], "vz0": [0.0]}, "zero"),
    ({"vx0": [0.1, 0.2], "vz0": [0.0]}, "same size"),
    ({"pitch": math.radians(91)}, "pitch"),
])
def test_bad_requests_are_refused(kwargs, match):
    args = {"vx0": [0.5], "vz0": [-0.1], "pitch": 0.0}
    args.update(kwargs)
    with pytest.raises(g.GlideError, match=match):
        integrate_paths("snake", args.pop("vx0"), args.pop("vz0"), args.pop("pitch"), **args)


def test_paths_and_ensembles_are_one_result_type_with_one_stop_vocabulary():
    """Paths (adaptive, each glide's steps) and Ensemble (RK4 on a grid) are both ManyGlides: the same
    status words, end times, end velocities, samples and counts, each checked against the stored arrays."""
    from glidecore.integrate import ManyGlides, Stop
    from glidecore.trajectories import integrate_many

    c = g.coefficients_of("squirrel")
    vx0, vz0 = np.array([0.2, 1.2, 0.6]), np.array([-0.01, -1.0, -0.3])
    P = integrate_paths(c, vx0, vz0, 0.0, t_max=5.0, box=BOX)
    E = integrate_many(c, vx0, vz0, 0.0, t_max=5.0, n_out=51)
    for R in (P, E):
        assert isinstance(R, ManyGlides) and len(R) == 3
        assert all(isinstance(s, Stop) for s in R.status)
        assert sum(R.counts().values()) == 3 and list(R.counts()) == [str(s) for s in Stop]
        for k in range(3):
            t, vx, vz = R.path(k)
            assert t[0] == 0.0 and vx[0] == vx0[k] and vz[0] == vz0[k]
            assert t[-1] <= R.t_end[k] + 1e-12
            assert k in R.ended(R.status[k])
    for k in range(3):  # a path's end is its last step, exactly
        assert (P.t_end[k], P.vx_end[k], P.vz_end[k]) == (P.t[k][-1], P.vx[k][-1], P.vz[k][-1])
    ran = E.status == Stop.TIME_LIMIT
    np.testing.assert_array_equal(E.t_end[ran], 5.0)
    np.testing.assert_array_equal(E.t_end[~ran], E.stop_time[~ran])
    assert E.counts()["time_limit"] == int(ran.sum())
