"""Periodic orbits of a Reynolds family near its Hopf points (issue 33), on the SD7003 family (supercritical at
Re* 1e5, subcritical at 7e4): the orbit closes under an independent integration, its period tends to
2 pi / omega at the Hopf point, its nontrivial Floquet multiplier is exp(integral of trace J) with J from
finite differences of the right-hand side, and it is stable iff the Hopf point is supercritical."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from glidecore.analysis.reynolds import family_of, rhs
from glidecore.analysis.reynolds_bifurcation import reynolds_bifurcation
from glidecore.analysis.reynolds_orbits import family_orbit
from glidecore.errors import ParameterError

FAMILY = Path(__file__).parent / "data" / "solver_polars" / "family"

#: (Re*, pitch past the Hopf point in deg on the orbit's side, the Hopf point's type)
CASES = [(1e5, 0.00025, "supercritical"), (7e4, -0.0003, "subcritical")]


def _hopf(re_star):
    fam = family_of(FAMILY)
    (h,) = reynolds_bifurcation(fam, re_star).hopf
    return fam, h


def _plain_flow(fam, re_star, pitch, x0, T):
    """The state alone (no variational equations), DOP853 at rtol 1e-12: an integration independent of the
    shooting's."""
    def f(t, y):
        return np.array(rhs(y[0], y[1], pitch, fam, re_star))
    return solve_ivp(f, (0.0, T), np.asarray(x0, float), method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)


def _fd_trace(fam, re_star, pitch, g, v, h=1e-7):
    d_gamma = (rhs(g + h, v, pitch, fam, re_star)[0] - rhs(g - h, v, pitch, fam, re_star)[0]) / (2 * h)
    d_v = (rhs(g, v + h, pitch, fam, re_star)[1] - rhs(g, v - h, pitch, fam, re_star)[1]) / (2 * h)
    return float(d_gamma + d_v)


@pytest.mark.slow
@pytest.mark.parametrize("re_star,past_deg,kind", CASES)
def test_orbit_closes_and_its_floquet_multiplier_is_liouvilles(re_star, past_deg, kind):
    fam, h = _hopf(re_star)
    assert h.criticality == kind and np.sign(past_deg) == h.cycle_side
    pitch = np.deg2rad(h.pitch_deg + past_deg)
    o = family_orbit(fam, re_star, h, pitch)
    assert o.residual < 1e-10
    sol = _plain_flow(fam, re_star, pitch, o.x0, o.period)
    assert sol.status == 0
    assert np.max(np.abs(sol.y[:, -1] - o.x0)) < 1e-8  # the return map closes
    assert o.s > 0 and o.v_range[1] - o.v_range[0] > 1e-5  # not the focus itself
    trivial = o.multipliers[int(np.argmin([abs(m - 1) for m in o.multipliers]))]
    assert abs(trivial - 1) < 1e-6
    integral, err = quad(lambda t: _fd_trace(fam, re_star, pitch, *sol.sol(t)), 0.0, o.period, limit=400,
                         epsabs=1e-9, epsrel=0.0)
    assert err < 1e-8  # the quadrature of a trace whose differences carry ~1e-9 of rounding
    assert abs(o.multiplier.imag) < 1e-12
    assert o.multiplier.real == pytest.approx(np.exp(integral), rel=1e-6)
    # stable iff supercritical (the orbit is on the side where it exists)
    assert o.stable == (kind == "supercritical")
    assert (abs(o.multiplier) < 1) == (h.lyapunov < 0)


@pytest.mark.slow
def test_period_tends_to_two_pi_over_omega_at_the_hopf_point():
    fam, h = _hopf(1e5)
    t_hopf = 2 * np.pi / h.omega
    past = np.array([0.0005, 0.00025, 0.000125])  # deg above the (supercritical) Hopf point
    periods = np.array([family_orbit(fam, 1e5, h, np.deg2rad(h.pitch_deg + p)).period for p in past])
    err = periods - t_hopf
    assert np.all(err > 0) and np.all(np.diff(err) < 0)  # nearer the Hopf point, nearer 2 pi / omega
    ratios = err[:-1] / err[1:]
    assert np.all((ratios > 1.5) & (ratios < 2.5))  # first order in theta - theta_H, as the amplitude squared
    c = np.polyfit(past, periods, 2)  # the quadratic through the three, extrapolated to the Hopf point
    assert c[-1] == pytest.approx(t_hopf, rel=1e-3)


def test_no_orbit_is_looked_for_on_the_side_without_one():
    fam, h = _hopf(1e5)
    with pytest.raises(ParameterError, match="no small orbit is predicted"):
        family_orbit(fam, 1e5, h, np.deg2rad(h.pitch_deg - 0.001))
