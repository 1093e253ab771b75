"""Unit conversions (SI eq 2.3-2.6, main text eq 4.1)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from glidecore import ParameterError, Scales
from glidecore.scaling import QUANTITIES


def test_epsilon_from_mass_and_from_wing_loading_agree():
    m, c, s, rho, g = 0.0927, 0.169, 0.0154, 1.204, 9.81
    a = Scales.from_mass_area(m, c, s, rho, g)
    b = Scales.from_wing_loading(m * g / s, c, rho, g)
    assert a.epsilon == pytest.approx(rho * c * s / (2 * m), rel=1e-15)
    assert b.epsilon == pytest.approx(a.epsilon, rel=1e-14)


def test_scales_match_wing_loading_form_of_eq_4_1():
    m, c, s, rho, g = 0.0927, 0.169, 0.0154, 1.204, 9.81
    sc = Scales.from_mass_area(m, c, s, rho, g)
    ws = m * g / s
    assert sc.time == pytest.approx(np.sqrt(2 * ws / (rho * g * g)), rel=1e-14)
    assert sc.length == pytest.approx(2 * ws / (rho * g), rel=1e-14)
    assert sc.velocity == pytest.approx(np.sqrt(2 * ws / rho), rel=1e-14)
    assert sc.acceleration == g
    assert sc.wing_loading(rho) == pytest.approx(ws, rel=1e-14)
    assert sc.length / sc.time ** 2 == pytest.approx(g, rel=1e-14)


def test_nondimensional_chain_of_si_eq_2_3():
    sc = Scales(0.02, 0.15)
    # t = sqrt(c/g) t_bar; t_bar = t_hat / sqrt(eps)
    assert sc.nondim_to_physical("time", 1.0) == pytest.approx(np.sqrt(0.15 / 9.81), rel=1e-15)
    assert sc.nondim_to_physical("length", 1.0) == pytest.approx(0.15, rel=1e-15)
    assert sc.nondim_to_physical("velocity", 1.0) == pytest.approx(np.sqrt(0.15 * 9.81), rel=1e-15)
    assert sc.rescaled_to_nondim("length", 0.02) == pytest.approx(1.0, rel=1e-15)


@given(q=st.sampled_from(QUANTITIES), x=st.floats(-1e6, 1e6), eps=st.floats(1e-4, 1.0), c=st.floats(1e-3, 2.0))
def test_round_trips(q, x, eps, c):
    sc = Scales(eps, c)
    assert sc.to_rescaled(q, sc.to_physical(q, x)) == pytest.approx(x, rel=1e-14, abs=1e-300)
    assert sc.nondim_to_rescaled(q, sc.rescaled_to_nondim(q, x)) == pytest.approx(x, rel=1e-14, abs=1e-300)


@pytest.mark.parametrize("kwargs", [
    dict(mass=0.0, chord=0.1, area=0.01), dict(mass=-1.0, chord=0.1, area=0.01),
    dict(mass=0.1, chord=0.0, area=0.01), dict(mass=0.1, chord=0.1, area=-0.01),
    dict(mass=0.1, chord=0.1, area=0.01, rho=0.0), dict(mass=np.nan, chord=0.1, area=0.01),
    dict(mass=0.1, chord=np.inf, area=0.01),
])
def test_impossible_parameters(kwargs):
    with pytest.raises(ParameterError, match="must be finite and positive"):
        Scales.from_mass_area(**kwargs)


def test_impossible_epsilon_and_quantity():
    with pytest.raises(ParameterError, match="epsilon"):
        Scales(-0.1, 0.1)
    with pytest.raises(ParameterError, match="quantity"):
        Scales(0.1, 0.1).to_physical("speed", 1.0)
