"""python-control linearisation at every equilibrium against eq 2.10 and the branch's pitch sensitivity."""

import control
import numpy as np
import pytest

from conftest import ALL_SPECIES, model
from glidecore.aero.coefficients import ConstantCoefficients
from glidecore.analysis.equilibria import equilibrium_at
from glidecore.analysis.linearize import pair_error, glide_iosys, linearize_accurate, verify_linearization
from glidecore.runtime.system import cartesian_jacobian, cartesian_pitch_derivative


#: the species make check linearises (a saddle and a node, a species with Hopf points, a filmed trial); make test all
QUICK_SPECIES = ("snake", "sugar_glider", "squirrel_trial_54")


@pytest.mark.parametrize("sid", [s if s in QUICK_SPECIES else pytest.param(s, marks=pytest.mark.slow)
                                 for s in ALL_SPECIES])
def test_poles_and_gain_match_the_analytic_formulas(sid):
    chk = verify_linearization(model(sid), n=600)
    assert chk.n_equilibria >= 500
    assert chk.max_pole_rel_error <= 1e-8, chk.max_pole_rel_error
    assert chk.max_gain_rel_error <= 1e-6, chk.max_gain_rel_error
    row = chk.rows()[0]
    assert set(row) >= {"pitch_deg", "alpha_deg", "type", "poles", "eigenvalues", "pole_rel_error",
                        "static_gain", "pitch_sensitivity", "gain_rel_error"}


def test_linearised_matrices_match_the_analytic_jacobian():
    c = model("snake")
    sys = glide_iosys(c)
    for alpha in np.linspace(0.3, 0.9, 5):
        eq = equilibrium_at(c, float(alpha))
        lin = linearize_accurate(sys, [eq.vx, eq.vz], [eq.pitch], 1e-4)
        np.testing.assert_allclose(np.asarray(lin.A), cartesian_jacobian(eq.vx, eq.vz, eq.pitch, c), atol=1e-9)
        np.testing.assert_allclose(np.asarray(lin.B)[:, 0], cartesian_pitch_derivative(eq.vx, eq.vz, eq.pitch, c),
                                   atol=1e-9)
        # the plain control.linearize (one-sided default step) agrees to its own, looser accuracy
        plain = control.linearize(sys, [eq.vx, eq.vz], [eq.pitch])
        np.testing.assert_allclose(np.asarray(plain.A), np.asarray(lin.A), atol=1e-4)


def test_the_comparison_detects_a_wrong_eigenvalue():
    eig = np.array([-1 + 2j, -1 - 2j])
    assert pair_error(eig[::-1], eig) == 0.0
    assert pair_error(eig * (1 + 1e-6), eig) == pytest.approx(1e-6, rel=1e-6)
    # a model whose eigenvalues are taken from different coefficients fails by far more than 1e-8
    c, wrong = ConstantCoefficients(1.0, 0.3), ConstantCoefficients(1.0, 0.3 * 1.001)
    eq = equilibrium_at(c, float(np.arctan2(0.3, 1.0)) + 0.1)
    bad = equilibrium_at(wrong, float(np.arctan2(0.3 * 1.001, 1.0)) + 0.1)
    lin = linearize_accurate(glide_iosys(c), [eq.vx, eq.vz], [eq.pitch])
    assert pair_error(np.linalg.eigvals(np.asarray(lin.A)), bad.eigenvalues) > 1e-4
