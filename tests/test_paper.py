"""The paper's statements about each species (sections 3.2-3.3), checked against this implementation.

Where a number differs from the paper's text, the test pins our number and README ("Notes on the paper")
says why.
"""

import numpy as np
import pytest

from conftest import model, rad
from glidecore.analysis.bifurcation import critical_points
from glidecore.aero.coefficients import ConstantCoefficients
from glidecore.analysis.equilibria import equilibria, stability


def test_squirrel_fold_near_2_deg_and_four_equilibria():
    bd = critical_points(model("squirrel"))
    top = max(f.pitch for f in bd.folds)
    assert abs(np.rad2deg(top) - 2.021) < 1e-3  # paper: "about 2 deg"
    counts = [len(equilibria(model("squirrel"), rad(p))) for p in np.arange(-20, 2.0, 0.25)]
    assert max(counts) == 4


def test_snake_more_than_four_equilibria_near_1_deg():
    assert len(equilibria(model("snake"), rad(1.0))) == 5


def test_kinematic_squirrel_hopf_points_near_minus_1_and_5_6_deg():
    hopf = sorted(h.pitch for h in critical_points(model("kinematic_squirrel")).hopf)
    deg = np.rad2deg(hopf)
    assert abs(deg[0] - (-0.755)) < 1e-3  # paper: about -1 deg
    assert abs(deg[1] - 5.621) < 1e-3  # paper: about 5.6 deg
    assert len(deg) == 3  # and a third at 6.17 deg, which the paper does not mention


def test_sugar_glider_glide_angle_changes_about_10_deg_over_25_deg_of_pitch():
    # figure 6(d) spans pitch -20..10 deg on the low-glide-angle stable branch; every 25 deg window in it
    # changes gamma* by 7.1 (window ending at the Hopf point, 10.72 deg) to 10.5 deg (window -20..5 deg)
    c = model("sugar_glider")
    for start in np.linspace(-20.0, 10.7 - 25.0, 8):
        lo, hi = (equilibria(c, rad(p))[0] for p in (start, start + 25.0))
        assert lo.type.startswith("stable") and hi.type.startswith("stable")
        change = np.rad2deg(lo.gamma - hi.gamma)
        assert 7.0 < change < 11.0, (start, change)


def test_dragonfly_equilibria_near_70_deg():
    c = model("dragonfly")
    gam = [np.rad2deg(e.gamma) for p in (-30.0, -20.0, -10.0) for e in equilibria(c, rad(p))]
    assert gam and all(65.0 < g < 80.0 for g in gam)


@pytest.mark.parametrize("sid", ["flying_fish", "dragonfly"])
def test_stable_equilibria_only_at_negative_pitch(sid):
    bd = critical_points(model(sid))
    stable = np.char.startswith(bd.branch.type.astype(str), "stable")
    assert stable.any()
    assert bd.branch.theta[stable].max() < 0
    assert max(e.pitch for e in bd.edges) < 0  # the whole branch lies at negative pitch


def test_constant_coefficients_focus_iff_ratio_above_1_over_2_sqrt_2():
    # stable focus iff tau^2 < 8 Delta with tau = 3, Delta = (CL/CD)^2 + 1
    crit = 1 / (2 * np.sqrt(2))
    for r in (crit * 0.9, crit * 0.999, crit * 1.001, 1.0, 3.0):
        c = ConstantCoefficients(r * 0.5, 0.5)
        e = equilibria(c, 0.0)
        assert len(e) == 1
        assert e[0].type == ("stable focus" if r > crit else "stable node")
        ev = e[0].eigenvalues
        assert (abs(ev[0].imag) > 0) == (r > crit)
