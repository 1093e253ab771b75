"""Reynolds-number-dependent gliders (issue 33): CL(alpha, Re), CD(alpha, Re) smooth in ln Re, equilibria where
cot(gamma) = CL/CD and v = (CL^2 + CD^2)^(-1/4) hold at Re = Re* v, and the generalised Jacobian's eigenvalues,
checked against finite differences of the whole right-hand side and python-control's linearisation on three
families with real Re dependence; a family of identical members reduces to today's model."""

from pathlib import Path

import numpy as np
import pytest

from glidecore import load_species_file
from glidecore.aero.reynolds import ReynoldsFamily
from glidecore.analysis.equilibria import equilibria
from glidecore.analysis.reynolds import family_of, jacobian, reynolds_equilibria, reynolds_scale, rhs
from glidecore.errors import OutOfRangeError

HERE = Path(__file__).parent / "data" / "solver_polars"
PITCHES_DEG = (-6.0, -3.0, 0.0, 2.0)


def _synthetic(tmp_path):
    """A family made by formula: lift slope and drag both change with Re (thin-airfoil-like)."""
    members = []
    for re_ in (3e4, 6e4, 1.2e5, 2.4e5):
        a = np.linspace(-6.0, 14.0, 41)
        r = np.deg2rad(a)
        s = 1.0 + 0.08 * np.log(re_ / 1e5)
        cl = 2 * np.pi * s * r - 1.5 * r ** 3
        cd = 0.012 * (re_ / 1e5) ** -0.5 + 0.9 * r ** 2
        f = tmp_path / f"syn_{int(re_)}.csv"
        f.write_text("alpha_deg,cl,cd\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in zip(a.tolist(), cl.tolist(),
                                                                                       cd.tolist())))
        members.append((re_, load_species_file(f).coefficients()))
    return ReynoldsFamily(members, "synthetic")


#: family, Re*, pitches (deg) whose equilibria fly inside the family's Reynolds range
FAMILIES = {"sd7003 (XFLR5, 3 Re)": (lambda tmp: family_of(HERE / "family"), 7e4, (-4.0, -2.0, 0.0, 2.0)),
            "naca0012 (NeuralFoil CSV, 2 Re)": (lambda tmp: family_of(HERE / "naca0012_neuralfoil.csv"), 5e4,
                                                (-8.0, -6.0, -4.0, -3.0)),
            "synthetic (4 Re)": (_synthetic, 4e4, (-6.0, -3.0, 0.0, 2.0))}


def _all_equilibria(fam, re_star, pitches):
    return [e for p in pitches for e in reynolds_equilibria(fam, np.deg2rad(p), re_star)]


def test_reynolds_scale_is_rho_c_v_over_mu():
    assert reynolds_scale(0.1, 5.0, rho=1.2, mu=1.8e-5) == pytest.approx(1.2 * 0.1 * 5.0 / 1.8e-5, rel=1e-15)


def test_identical_members_reduce_to_todays_model():
    model = load_species_file(HERE / "sd7003_xflr5_661.txt").coefficients()
    fam = ReynoldsFamily([(5e4, model), (1e5, model), (3e5, model)], "same")
    for p in PITCHES_DEG:
        today = equilibria(model, np.deg2rad(p))
        mine = reynolds_equilibria(fam, np.deg2rad(p), 6e4)
        assert len(mine) == len(today) >= 1
        for e, m in zip((t.as_dict() for t in today), mine):
            assert m.gamma_deg == pytest.approx(e["gamma_deg"], abs=1e-12)
            assert m.alpha_deg == pytest.approx(e["alpha_deg"], abs=1e-12)
            assert m.v == pytest.approx(e["v"], rel=1e-12)
            assert m.type == e["type"]
            got = np.sort_complex([complex(*x) for x in m.eigenvalues])
            want = np.sort_complex([complex(*x) for x in e["eigenvalues"]])
            assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * max(abs(w) for w in want))


@pytest.mark.parametrize("name", FAMILIES)
def test_equilibria_solve_both_conditions_at_their_reynolds_number(name, tmp_path):
    make, re_star, pitches = FAMILIES[name]
    fam = make(tmp_path)
    eqs = _all_equilibria(fam, re_star, pitches)
    assert len(eqs) >= len(pitches)
    for e in eqs:
        a, g = np.deg2rad(e.alpha_deg), np.deg2rad(e.gamma_deg)
        cl, cd = fam.clcd(a, e.reynolds)
        assert e.reynolds == pytest.approx(re_star * e.v, rel=1e-15)
        assert e.residual < 1e-12
        assert np.tan(g) == pytest.approx(cd / cl, rel=1e-10)  # cot gamma = CL / CD
        assert e.v == pytest.approx((cl * cl + cd * cd) ** -0.25, rel=1e-10)
        # the same point is an equilibrium of the curves frozen at its Reynolds number (today's model)
        frozen = equilibria(fam.at(e.reynolds), np.deg2rad(e.pitch_deg))
        assert min(abs(np.rad2deg(f.alpha) - e.alpha_deg) for f in frozen) < 1e-9


@pytest.mark.parametrize("name", FAMILIES)
def test_generalised_eigenvalues_against_finite_differences_and_python_control(name, tmp_path):
    import control

    make, re_star, pitches = FAMILIES[name]
    fam = make(tmp_path)
    eqs = _all_equilibria(fam, re_star, pitches)
    changed = 0
    for e in eqs:
        pitch, g, v = np.deg2rad(e.pitch_deg), np.deg2rad(e.gamma_deg), e.v
        J = jacobian(g, v, pitch, fam, re_star)
        # central differences of the whole right-hand side, step 1e-6 (truncation ~1e-12, rounding ~1e-10)
        h = 1e-6
        fd = np.empty((2, 2))
        for j, d in enumerate((np.array([h, 0.0]), np.array([0.0, h]))):
            fp = np.array(rhs(g + d[0], v + d[1], pitch, fam, re_star))
            fm = np.array(rhs(g - d[0], v - d[1], pitch, fam, re_star))
            fd[:, j] = (fp - fm) / (2 * h)
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-6 * np.abs(J).max())
        sys = control.NonlinearIOSystem(lambda t, x, u, params: np.array(rhs(x[0], x[1], u[0], fam, re_star)),
                                        None, inputs=1, outputs=2, states=2)
        lin = control.linearize(sys, [g, v], [pitch])
        ev = np.sort_complex(np.array([complex(*x) for x in e.eigenvalues]))
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(lin.A)), ev, rtol=1e-5,
                                   atol=1e-5 * np.abs(ev).max())
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(J)), ev, rtol=1e-13, atol=1e-13 * np.abs(ev).max())
        # the Re dependence is real: the frozen-Re Jacobian (no speed partials through Re) differs
        cl, cd = fam.derivatives(g + pitch, re_star * v, 1, 1)
        if abs(cl[0, 1]) + abs(cd[0, 1]) * 10 > 1e-3:
            changed += 1
        # ... and the speed partials move the eigenvalues away from eq 2.10 of the curves frozen at Re* v
        frozen = min(equilibria(fam.at(e.reynolds), pitch), key=lambda f: abs(f.alpha - g - pitch))
        moved = np.max(np.abs(np.sort_complex(frozen.eigenvalues) - ev)) / np.abs(ev).max()
        assert moved > 1e-4
    assert changed == len(eqs)


def test_coefficients_are_smooth_in_log_re_and_exact_at_members(tmp_path):
    fam = _synthetic(tmp_path)
    a = np.deg2rad(np.linspace(-5, 13, 19))
    for r, m in zip(fam.reynolds, fam.models):
        np.testing.assert_allclose(fam.clcd(a, r)[0], m.cl(a), rtol=0, atol=1e-14)
    for r in fam.reynolds[1:-1]:  # C2 across an interior member: second derivatives in ln Re agree
        lo, hi = fam.weights(r * (1 - 1e-9), 2), fam.weights(r * (1 + 1e-9), 2)
        np.testing.assert_allclose(lo, hi, atol=1e-6)
    assert np.allclose(np.sum(fam.weights(np.geomspace(3e4, 2.4e5, 50)), axis=0), 1.0, atol=1e-14)
    with pytest.raises(OutOfRangeError, match="outside the family"):
        fam.clcd(0.1, 1e4)


def test_angles_with_several_equilibrium_speeds_are_skipped_with_a_warning(caplog):
    """SD7003 at Re* 34666 (an 80 g animal of chord 5 cm): near alpha -1.37 deg the second condition has two
    speed roots; those angles are named in a warning and no equilibrium is claimed there."""
    from glidecore.analysis.reynolds import equilibrium_speed

    fam = family_of(HERE / "family")
    re_star = 34666.38
    a = np.deg2rad(-1.37)
    assert len(equilibrium_speed(fam, a, re_star)) == 2
    with caplog.at_level("WARNING"):
        eqs = reynolds_equilibria(fam, np.deg2rad(-2.0), re_star)
    assert "not unique at" in caplog.text and "equilibria there are not computed" in caplog.text
    assert all(len(equilibrium_speed(fam, np.deg2rad(e.alpha_deg), re_star)) == 1 for e in eqs)
