"""Periodic orbits from Hopf points: shooting + continuation, checked by independent integration."""

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from conftest import model
from glidecore.analysis.bifurcation import critical_points
from glidecore.runtime.system import cartesian_jacobian, cartesian_rhs
from glidecore.analysis.orbits import continue_orbits
import glidecore as g


@pytest.fixture(scope="module")
def kinematic():
    c = model("kinematic_squirrel")
    hopf = sorted(critical_points(c).hopf, key=lambda h: h.pitch)
    return c, hopf, continue_orbits(c, hopf[1])


def _independent_return_error(c, o):
    sol = solve_ivp(lambda t, y: cartesian_rhs(y[0], y[1], o.pitch, c), (0, o.period), o.x0, method="LSODA",
                    rtol=1e-12, atol=1e-13)
    return np.abs(sol.y[:, -1] - o.x0).max()


@pytest.mark.slow
def test_stable_branch_joins_the_hopf_points_at_5_6_and_6_2_deg(kinematic):
    c, hopf, br = kinematic
    assert br.end.startswith("amplitude returned to zero")
    assert len(br.orbits) >= 8
    assert all(o.stable for o in br.orbits)  # both Hopf points are supercritical
    assert abs(br.orbits[-1].pitch - hopf[2].pitch) < np.deg2rad(0.01)
    assert all(hopf[1].pitch - 1e-9 <= o.pitch <= hopf[2].pitch + 1e-9 for o in br.orbits)


@pytest.mark.slow
def test_orbits_are_periodic_under_an_independent_integrator(kinematic):
    c, hopf, br = kinematic
    for o in br.orbits[:: max(1, len(br.orbits) // 5)]:
        assert _independent_return_error(c, o) < 1e-8


@pytest.mark.slow
def test_floquet_multiplier_is_the_exponential_of_the_trace_integral(kinematic):
    c, hopf, br = kinematic
    for o in br.orbits[1::4]:
        sol = solve_ivp(lambda t, y: cartesian_rhs(y[0], y[1], o.pitch, c), (0, o.period), o.x0,
                        method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)

        def trace(t):
            y = sol.sol(t)
            return np.trace(cartesian_jacobian(y[0], y[1], o.pitch, c))

        integral = sum(quad(trace, a, b, limit=200)[0] for a, b in zip(*[np.linspace(0, o.period, 21)[k:]
                                                                          for k in (0, 1)]))
        mu = sorted(o.multipliers, key=lambda m: abs(m - 1))
        assert abs(mu[0] - 1) < 1e-6  # the trivial multiplier
        assert abs(mu[1] - np.exp(integral)) < 1e-6 * max(1.0, abs(mu[1]))


@pytest.mark.parametrize("sid", ["kinematic_squirrel", "sugar_glider", "squirrel_trial_22", "squirrel_trial_54"])
def test_first_orbit_matches_the_hopf_prediction(sid):
    # the first orbit has a predicted glide-angle amplitude of 0.2 deg; observed: period within 0.2 %,
    # amplitude within 1.8 % (the next order of the normal form)
    c = model(sid)
    hopf = critical_points(c).hopf
    assert hopf
    for h in hopf:
        o = continue_orbits(c, h, max_steps=0).orbits[0]
        assert abs(o.period - h.period) < 0.003 * h.period  # eq 6.42: T ~ 2 pi / omega
        amp = 0.5 * (o.gamma_max - o.gamma_min)
        assert abs(amp - h.amplitude(o.pitch)) < 0.025 * amp  # eq 6.43
        assert abs(np.rad2deg(amp) - 0.2) < 0.01
        assert o.stable == (h.criticality == "supercritical")


@pytest.mark.slow
def test_sugar_glider_unstable_cycle_below_its_subcritical_hopf_point():
    c = model("sugar_glider")
    (h,) = critical_points(c).hopf
    br = continue_orbits(c, h)
    assert br.end == "orbit left the data range of the coefficients"
    assert len(br.orbits) >= 4
    assert all(not o.stable and o.pitch < h.pitch for o in br.orbits)
    o = br.orbits[-1]
    assert _independent_return_error(c, o) < 1e-8
    lo, hi = c.alpha_range
    assert lo <= o.alpha_min and o.alpha_max <= hi and not o.outside_data
    # past the data, with extrapolate=True, the orbits are flagged
    ext = continue_orbits(c, h, max_steps=len(br.orbits) + 2, extrapolate=True)
    assert len(ext.orbits) > len(br.orbits)
    assert ext.orbits[len(br.orbits)].outside_data and ext.orbits[len(br.orbits)].as_dict()["outside_data"]


@pytest.mark.slow
def test_orbits_at_every_pitch_near_the_hopf_point_at_minus_0_755_deg():
    """Issue 21's bug: orbits_at(kinematic_squirrel, -0.6864 deg) failed ('shooting did not converge', |R|
    6e-15): Newton had fallen onto the focus itself (s = 0 solves R = 0 for every period). Every pitch of
    the branch from the Hopf point at -0.755 deg to where it leaves the data (1.067 deg), 0.01 deg apart,
    now gives a true orbit: periodic under an independent integrator, of nonzero size, at that pitch."""
    from glidecore.analysis.orbits import orbit_branches

    c = model("kinematic_squirrel")
    hopf = sorted(critical_points(c).hopf, key=lambda h: h.pitch)[0]
    (br,) = [b for b in orbit_branches(c) if b.hopf.alpha == hopf.alpha]
    top = max(o.pitch for o in br.orbits)
    pitches = np.arange(np.rad2deg(hopf.pitch) + 0.01, np.rad2deg(top), 0.01)
    assert pitches.size > 150
    from glidecore.io.processes import process_pool

    with process_pool(2) as pool:  # independent pitches: on both cores
        results = list(pool.map(_orbit_at_pitch, [(c, br, float(p)) for p in pitches], chunksize=8))
    for p, (found, pitch, s, size, err) in zip(pitches, results):
        assert found and abs(pitch - np.deg2rad(p)) < 1e-12, p
        assert s > 1e-4 and size > 1e-4, p
        assert err < 1e-8, p


def _orbit_at_pitch(job):
    """(found, its pitch, s, glide-angle range, independent return error) of the orbit on ``br`` at ``p`` deg."""
    from glidecore.analysis.orbits import orbit_on_branch

    c, br, p = job
    o = orbit_on_branch(c, br, np.deg2rad(p))
    if o is None:
        return False, np.nan, np.nan, np.nan, np.nan
    return True, o.pitch, o.s, o.gamma_max - o.gamma_min, _independent_return_error(c, o)


def test_a_dense_flow_that_strays_after_a_compiled_convergence_is_an_error_not_a_crash(monkeypatch):
    """_orbit integrates the converged orbit once more with scipy (the compiled flow gives only its end): if that
    flow strayed, the orbit is refused with a ParameterError that says so (never the private _Diverged)."""
    import importlib

    O = importlib.import_module("glidecore.analysis.orbits")

    def strays(*a, **k):
        raise O._Diverged("test")

    monkeypatch.setattr(O, "_flow", strays)
    sys_ = g.system_of("sugar_glider")
    with pytest.raises(g.ParameterError, match="dense flow strayed"):
        O._orbit(sys_, 0.01, 10.0, 0.5, None)
