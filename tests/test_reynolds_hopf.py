"""The first Lyapunov coefficient at the Hopf points of a Reynolds family (issue 33): identical members give
hopf.py's SI eq 6.39 a; the exact derivative tensors agree with finite differences of the whole right-hand
side at two steps; on the SD7003 family the sign agrees with direct simulations (simulate_family) just past
the Hopf point on the side where the equilibrium is unstable."""

from pathlib import Path

import numpy as np
import pytest

from glidecore import load_species_file
from glidecore.aero.reynolds import ReynoldsFamily
from glidecore.analysis.bifurcation import critical_points
from glidecore.analysis.reynolds import family_of, reynolds_equilibria
from glidecore.analysis.reynolds_bifurcation import reynolds_bifurcation
from glidecore.analysis.reynolds_glide import GliderSize, simulate_family
from glidecore.analysis.reynolds_hopf import family_lyapunov

HERE = Path(__file__).parent / "data" / "solver_polars"
G, RHO, MU = 9.81, 1.204, 1.81e-5  # the defaults of GliderSize: g, air at 20 C


def _state(h):
    return np.deg2rad(h.gamma_deg), h.v, np.deg2rad(h.pitch_deg)


def test_identical_members_give_hopf_py_lyapunov_coefficient():
    model = load_species_file(HERE / "sd7003_xflr5_661.txt").coefficients()
    fam = ReynoldsFamily([(5e4, model), (1e5, model), (3e5, model)], "same")
    mine, today = reynolds_bifurcation(fam, 6e4).hopf, critical_points(model).hopf
    assert len(mine) == len(today) >= 1
    for m, t in zip(mine, today):
        assert m.lyapunov == pytest.approx(t.lyapunov, rel=1e-6)  # SI eq 6.39, exact substitution
        assert m.criticality == t.criticality and m.cycle_side == t.cycle_side
        assert m.d == pytest.approx(t.d, rel=1e-6)  # SI eq 6.30 over d theta / d alpha


@pytest.mark.parametrize("re_star", [7e4, 1e5])
def test_lyapunov_coefficient_does_not_depend_on_the_finite_difference_step(re_star):
    fam = family_of(HERE / "family")
    (h,) = reynolds_bifurcation(fam, re_star).hopf
    # the members' splines have third derivatives that jump at their knots: steps well inside one piece
    a1, a2 = (family_lyapunov(*_state(h), fam, re_star, h=s) for s in (4e-4, 2e-4))
    assert a1 == pytest.approx(a2, rel=1e-5)
    assert h.lyapunov == pytest.approx(a2, rel=1e-6)  # the exact tensors against the differences


def _size(re_star, mass=0.3, area=0.02):
    """A size whose Re* is ``re_star``: V* = sqrt(2 m g / (rho S)) does not depend on the chord."""
    v_star = np.sqrt(2 * mass * G / (RHO * area))
    return GliderSize(mass, area, re_star * MU / (RHO * v_star))


#: (Re*, the pitch past the Hopf point, deg, on its unstable side): the SD7003 family is supercritical at Re*
#: 1e5 and subcritical at 7e4 (its fold is 0.01 deg past that Hopf point: the step stays before it)
SIM = [(1e5, 0.001, "supercritical"), (7e4, 0.004, "subcritical")]


@pytest.mark.slow
@pytest.mark.parametrize("re_star,past_deg,kind", SIM)
def test_the_sign_agrees_with_a_direct_simulation(re_star, past_deg, kind):
    fam = family_of(HERE / "family")
    size = _size(re_star)
    assert size.re_star == pytest.approx(re_star, rel=1e-12)
    (h,) = reynolds_bifurcation(fam, size.re_star).hopf
    assert h.criticality == kind
    assert h.d > 0  # the focus turns unstable as pitch increases: past the Hopf point is above it
    pitch = np.deg2rad(h.pitch_deg + past_deg)
    e = min(reynolds_equilibria(fam, pitch, size.re_star), key=lambda e: abs(e.alpha_deg - h.alpha_deg))
    assert e.type == "unstable focus"
    g = np.deg2rad(e.gamma_deg)
    v0 = e.v * np.array([np.cos(g), -np.sin(g)])
    start = 1e-5
    r = simulate_family(fam, size, v0 * (1 + start), pitch, t_max=1200.0)
    dist = np.hypot(r.vx - v0[0], r.vz - v0[1])
    late = dist[r.t > r.t[-1] - 100.0]
    if kind == "supercritical":
        # a small stable orbit: the glide stays near the equilibrium to the end, neither back to it nor away;
        # its size is the Hopf prediction's (speed amplitude omega rho, rho = sqrt(-d/a (theta - theta_H)))
        assert r.status == "time_limit"
        rho = np.sqrt(-h.d / h.lyapunov * np.deg2rad(past_deg))
        assert 100 * start * e.v < late.max() < 10 * h.omega * rho
        assert late.max() > 0.3 * h.omega * rho
    else:
        # no small orbit: the glide leaves the neighbourhood (here the data range) soon
        assert dist.max() > 0.03
