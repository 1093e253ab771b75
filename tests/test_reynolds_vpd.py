"""The velocity polar diagram of a Reynolds family (issue 33): glidecore.analysis.reynolds_vpd.family_vpd and
`glide vpd FAMILY --mass --area --chord`, each checked independently: a family of identical members against
vpd.velocity_polar_diagram of its one polar; every trajectory's end against scipy's solve_ivp of the Cartesian
equations written out here (CL, CD from the family at Re = Re* |v|); the saddle manifolds against the
right-hand side (tangent) and a finite-difference Jacobian of it (the start direction); the nullclines against
the right-hand side; and the command line against family_vpd."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from glidecore import load_species_file
from glidecore.aero.reynolds import ReynoldsFamily
from glidecore.analysis.reynolds import family_of, reynolds_equilibria
from glidecore.analysis.reynolds_glide import GliderSize
from glidecore.analysis.reynolds_vpd import MANIFOLD_STEP, family_vpd
from glidecore.analysis.vpd import velocity_polar_diagram
from glidecore.errors import ParameterError

HERE = Path(__file__).parent / "data" / "solver_polars"
#: Re* = 6.98e4: the sd7003 family has a stable node and a saddle at pitch 2 deg inside its Re range 6e4..2e5
SIZE = GliderSize(0.1, 0.0148, 0.1)
PITCH = np.deg2rad(2.0)


@pytest.fixture(scope="module")
def sd7003():
    return family_of(HERE / "family")


@pytest.fixture(scope="module")
def diagram(sd7003):
    return family_vpd(sd7003, SIZE, PITCH, n_edge=3, grid=41)


def _cartesian(family, re_star, pitch):
    """vx' = -v (CL vz + CD vx), vz' = v (CL vx - CD vz) - 1 (eq 2.5-2.6), CL and CD of ``family`` at alpha =
    atan2(-vz, vx) + pitch and Re = Re* v (held at the family's ends for trial stages just beyond them)."""
    lo, hi = family.reynolds[0], family.reynolds[-1]

    def f(t, y):
        vx, vz = y
        v = np.hypot(vx, vz)
        a = np.arctan2(-vz, vx) + pitch
        per = [m.clcd(a, outside="extend") for m in family.models]
        w = family.weights(min(max(re_star * v, lo), hi))
        cl = sum(wi * p[0] for wi, p in zip(w, per))
        cd = sum(wi * p[1] for wi, p in zip(w, per))
        return [-v * (cl * vz + cd * vx), v * (cl * vx - cd * vz) - 1.0]

    return f


@pytest.mark.slow
def test_identical_members_give_the_single_polars_diagram():
    """Members all the same polar (Re 1e2..1e8: every launch's Re inside): the same box, launches, trajectory
    ends (to 1e-8) and stops, and the same equilibria (to 1e-12) as velocity_polar_diagram of that polar."""
    model = load_species_file(HERE / "sd7003_xflr5_661.txt").coefficients()
    fam = ReynoldsFamily([(r, model) for r in (1e2, 1e5, 1e8)], "same")
    for p in (2.0, 5.0):
        d = family_vpd(fam, SIZE, np.deg2rad(p), n_edge=3, grid=21)
        ref = velocity_polar_diagram(model, np.deg2rad(p), n_edge=3, grid=21, orbits=False, trial=False)
        assert d.box == ref.box and d.box_source == ref.box_source
        assert len(d.paths) == len(ref.paths) >= 6
        for k in range(len(ref.paths)):
            assert d.paths.vx[k][0] == ref.paths.vx[k][0] and d.paths.vz[k][0] == ref.paths.vz[k][0]
        np.testing.assert_allclose(d.paths.vx_end, ref.paths.vx_end, rtol=0, atol=1e-8)
        np.testing.assert_allclose(d.paths.vz_end, ref.paths.vz_end, rtol=0, atol=1e-8)
        np.testing.assert_allclose(d.paths.t_end, ref.paths.t_end, rtol=0, atol=1e-8)
        assert [str(s) for s in d.paths.status] == [str(s) for s in ref.paths.status]
        assert len(d.equilibria) == len(ref.equilibria) >= 1
        for e, r in zip(d.equilibria, ref.equilibria):
            assert e.type == r.type
            assert abs(e.vx - r.vx) < 1e-12 and abs(e.vz - r.vz) < 1e-12
            assert abs(e.reynolds - SIZE.re_star * r.v) < 1e-12 * e.reynolds
    assert any(e.type == "saddle" for e in d.equilibria) and len(d.saddles) == 1  # pitch 5: a saddle too


def test_every_trajectory_end_against_solve_ivp(sd7003, diagram):
    """From each launch, solve_ivp (DOP853, rtol 1e-12) of the Cartesian equations over the path's own time
    reaches the path's end to 1e-8."""
    d = diagram
    f = _cartesian(sd7003, SIZE.re_star, PITCH)
    assert len(d.paths) >= 2
    for k in range(len(d.paths)):
        t_end = d.paths.t[k][-1]
        sol = solve_ivp(f, (0.0, t_end), [d.paths.vx[k][0], d.paths.vz[k][0]], method="DOP853", rtol=1e-12,
                        atol=1e-14)
        assert sol.status == 0
        assert abs(sol.y[0, -1] - d.paths.vx[k][-1]) < 1e-8 and abs(sol.y[1, -1] - d.paths.vz[k][-1]) < 1e-8
    # the launches left out are exactly those outside the data (speed or angle of attack)
    assert any("launches lie outside the data" in n for n in d.notes)


def test_equilibria_are_the_familys(sd7003, diagram):
    want = reynolds_equilibria(sd7003, PITCH, SIZE.re_star)
    assert [e.type for e in diagram.equilibria] == [w.type for w in want] == ["stable node", "saddle"]
    for e, w in zip(diagram.equilibria, want):
        assert e.reynolds == w.reynolds and e.v == w.v
        assert np.max(np.abs(_cartesian(sd7003, SIZE.re_star, PITCH)(0.0, [e.vx, e.vz]))) < 1e-12


def _fd_jacobian(f, vx, vz, h=1e-6):
    J = np.empty((2, 2))
    for j, d in enumerate(((h, 0.0), (0.0, h))):
        fp = np.array(f(0.0, [vx + d[0], vz + d[1]]))
        fm = np.array(f(0.0, [vx - d[0], vz - d[1]]))
        J[:, j] = (fp - fm) / (2 * h)
    return J


def test_saddle_manifolds_follow_the_field_and_start_along_its_eigenvectors(sd7003, diagram):
    """Each branch: its start direction is the eigenvector of a finite-difference Cartesian Jacobian (of the
    unstable eigenvalue for the forward branches, the stable one for the backward ones), its first points lie
    along it (sine of the angle below 10 x the distance), the rhs is tangent to it (the cross product of the unit
    second-order three-point tangent and the unit rhs below 1e3 ds^2, ds the larger neighbouring step, at the
    points 1e-4 or more from the saddle, where the rhs is well above the saddle's residual, and with ds < 1e-3),
    and solve_ivp from each point over the branch's time step reaches the next point to 1e-9."""
    f = _cartesian(sd7003, SIZE.re_star, PITCH)
    (sm,) = diagram.saddles
    e = sm.saddle
    lam, vec = np.linalg.eig(_fd_jacobian(f, e.vx, e.vz))
    assert lam.real.min() < 0 < lam.real.max()
    u, s = vec[:, np.argmax(lam.real)], vec[:, np.argmin(lam.real)]
    for d_got, d_want in ((sm.unstable_direction, u), (sm.stable_direction, s)):
        assert abs(abs(np.dot(d_got, d_want)) - 1.0) < 1e-8  # the same line (finite differences: ~1e-10)
    checked, edges = 0, []
    for b, direction in [(b, u) for b in sm.unstable] + [(b, s) for b in sm.stable]:
        P = np.column_stack([b.vx, b.vz])
        dist = np.hypot(P[:, 0] - e.vx, P[:, 1] - e.vz)
        assert dist[0] == pytest.approx(MANIFOLD_STEP, rel=1e-9)
        assert dist.max() > 1e-2 or b.end == "alpha_range"  # the saddle is 0.3 deg inside alpha_max here
        near = (dist > 2 * MANIFOLD_STEP) & (dist < 1e-3)  # O(distance) from the line through the saddle
        assert np.any(near)
        off = P[near] - [e.vx, e.vz]
        sin = np.abs(off[:, 0] * direction[1] - off[:, 1] * direction[0]) / dist[near]
        assert np.all(sin < 10 * dist[near])
        # the rhs tangent to the curve at the interior points (quadratic through three points, by arclength)
        h1 = np.hypot(*(P[1:-1] - P[:-2]).T)
        h2 = np.hypot(*(P[2:] - P[1:-1]).T)
        tan = ((h1[:, None] ** 2 * (P[2:] - P[1:-1]) + h2[:, None] ** 2 * (P[1:-1] - P[:-2]))
               / (h1 * h2 * (h1 + h2))[:, None])
        F = np.array([f(0.0, p) for p in P[1:-1]]) * np.sign(b.t[-1])  # the direction of time of the branch
        tn = tan / np.hypot(tan[:, 0], tan[:, 1])[:, None]
        fn = F / np.hypot(F[:, 0], F[:, 1])[:, None]
        cross = np.abs(tn[:, 0] * fn[:, 1] - tn[:, 1] * fn[:, 0])
        ds = np.maximum(h1, h2)
        ok = (dist[1:-1] > 1e-4) & (ds < 1e-3)
        assert np.all(cross[ok] < 1e3 * ds[ok] ** 2), cross[ok].max()
        assert np.all(np.sum(tn * fn, axis=1) > 0.99)  # and in the branch's direction of time
        checked += np.count_nonzero(ok)
        if b.end == "alpha_range":  # stopped on an edge of the data: the angle of attack's or the speed's
            alpha = np.arctan2(-P[-1, 1], P[-1, 0]) + PITCH
            v, (lo, hi) = np.hypot(*P[-1]), diagram.speed_range
            edges.append(min(abs(v - lo), abs(v - hi), abs(alpha - sd7003.alpha_min), abs(alpha - sd7003.alpha_max)))
        # consecutive points lie on one solution of the rhs (backward for a stable branch)
        for i in range(0, len(P) - 1, max(1, (len(P) - 1) // 12)):
            sol = solve_ivp(f, (b.t[i], b.t[i + 1]), P[i], method="DOP853", rtol=1e-12, atol=1e-14)
            assert np.max(np.abs(sol.y[:, -1] - P[i + 1])) < 1e-9
    assert checked > 40
    assert len(edges) >= 1 and max(edges) < 1e-9


def test_nullclines_are_zeros_of_the_reynolds_dependent_field(sd7003, diagram):
    f = _cartesian(sd7003, SIZE.re_star, PITCH)
    n = 0
    for name, comp in (("vx", 0), ("vz", 1)):
        for line in diagram.nullclines[name]:
            vals = np.array([f(0.0, p)[comp] for p in line])
            assert np.max(np.abs(vals)) < 1e-9
            n += len(line)
    assert n > 10


def _winding(rings, x, y):
    """The winding number of each point (x, y) about the closed rings, summed (written out here)."""
    w = np.zeros(x.shape)
    for r in rings:
        a = np.arctan2(r[:, 1][:, None] - y[None, :], r[:, 0][:, None] - x[None, :])
        d = np.diff(np.vstack([a, a[:1]]), axis=0)
        w += np.sum((d + np.pi) % (2 * np.pi) - np.pi, axis=0) / (2 * np.pi)
    return np.rint(w)


def test_the_regions_without_data_are_the_speeds_and_angles_outside_the_family(sd7003):
    """A box reaching beyond the family's speeds: the hatched polygons (their summed winding number, the nonzero
    rule draw_vpd's patch is filled by) cover exactly the points whose angle of attack or Re* |v| lies outside
    the family's data, away from the edges by 0.01 (the circles are 181-gons)."""
    d = family_vpd(sd7003, SIZE, PITCH, box=(0.0, 3.5, -3.5, 0.25), n_edge=2, grid=21)
    x, y = (a.ravel() for a in np.meshgrid(np.linspace(0.01, 3.49, 50), np.linspace(-3.49, 0.24, 50)))
    v = np.hypot(x, y)
    alpha = np.arctan2(-y, x) + PITCH
    lo, hi = sd7003.reynolds[0] / SIZE.re_star, sd7003.reynolds[-1] / SIZE.re_star
    outside = (v < lo) | (v > hi) | (alpha < sd7003.alpha_min) | (alpha > sd7003.alpha_max)
    clear = (np.minimum(np.abs(v - lo), np.abs(v - hi)) > 0.01) & (
        np.minimum(np.abs(alpha - sd7003.alpha_min), np.abs(alpha - sd7003.alpha_max)) * v > 0.01)
    w = _winding([r for poly in d.out_of_data for r in poly], x, y)
    assert np.count_nonzero(outside & clear) > 500 and np.count_nonzero(~outside & clear) > 100
    np.testing.assert_array_equal((w != 0)[clear], outside[clear])


def test_what_is_not_computed_is_said(diagram):
    assert diagram.slow == [] and diagram.orbits == [] and diagram.trial is None
    text = " ".join(diagram.notes)
    for word in ("approximations", "slow directions", "periodic orbits"):
        assert word in text


def test_a_size_whose_speeds_miss_the_box_says_so(sd7003):
    """A light animal (Re* 2.2e4): its data need speeds 2.7 to 9.1, the paper's box has none, and no equilibrium
    flies inside the Re range: an empty diagram whose notes say both (and which speeds to look at)."""
    size = GliderSize(0.01, 0.0148, 0.1)
    d = family_vpd(sd7003, size, PITCH, n_edge=3, grid=21)
    lo = sd7003.reynolds[0] / size.re_star
    assert lo > np.hypot(1.25, 1.25) and d.box == (0.0, 1.25, -1.25, 0.0)
    assert len(d.paths) == 0 and d.equilibria == [] and d.saddles == []
    text = " ".join(d.notes)
    assert "no equilibrium at pitch 2 deg" in text and f"reaching speeds {lo:.4g}" in text
    assert json.loads(json.dumps(d.as_dict()))["trajectories"] == []


def test_bad_size_is_refused(sd7003):
    with pytest.raises(ParameterError, match="GliderSize"):
        family_vpd(sd7003, (0.1, 0.0148, 0.1), PITCH)


@pytest.mark.slow
def test_cli_writes_the_figure_and_json(cli, tmp_path, sd7003, diagram):
    out = tmp_path / "fam.svg"
    args = ("vpd", HERE / "family", "--pitch", 2, "--mass", SIZE.mass, "--area", SIZE.area, "--chord", SIZE.chord,
            "--n-edge", 3, "--grid", 41)
    r = cli(*args, "--out", out, "--json")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert out.stat().st_size > 1000 and got["figure"] == str(out)
    svg = out.read_text()
    assert "Reynolds family" in svg and "Re* 6.98e+04" in svg and "mass 0.1 kg" in svg
    assert got["re_star"] == pytest.approx(SIZE.re_star, rel=1e-12)
    want = reynolds_equilibria(sd7003, PITCH, SIZE.re_star)
    assert [e["reynolds"] for e in got["equilibria"]] == pytest.approx([w.reynolds for w in want], rel=1e-12)
    assert [e["type"] for e in got["equilibria"]] == [w.type for w in want]
    ends = np.array([(e["vx"], e["vz"]) for e in got["trajectory_ends"]])
    np.testing.assert_allclose(ends, np.column_stack([diagram.paths.vx_end, diagram.paths.vz_end]), rtol=0, atol=1e-12)
    assert got["notes"] and len(got["manifolds"]) == 1
    r = cli(*args)
    assert r.returncode == 0 and "Re* 69799.7" in r.stdout and "note:" in r.stdout


@pytest.mark.slow
def test_cli_takes_the_size_from_a_family_tomls_physical_table(cli, tmp_path, diagram):
    import shutil

    shutil.copytree(HERE / "family", tmp_path / "sd7003_polars")
    toml = tmp_path / "animal.toml"
    toml.write_text('name = "SD7003 animal"\n[data]\npolar = "sd7003_polars"\n[physical]\nchord_cm = 10.0\n'
                    'mass_g = 100.0\narea_cm2 = 148.0\n')
    r = cli("vpd", toml, "--pitch", 2, "--n-edge", 3, "--grid", 41, "--json")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["species"] == "SD7003 animal" and got["re_star"] == pytest.approx(SIZE.re_star, rel=1e-12)
    assert [e["reynolds"] for e in got["equilibria"]] == pytest.approx([e.reynolds for e in diagram.equilibria],
                                                                         rel=1e-12)


def test_cli_refuses_inset_for_a_family_and_sizes_for_a_species(cli):
    r = cli("vpd", HERE / "family", "--pitch", 2, "--mass", 0.1, "--area", 0.0148, "--chord", 0.1, "--inset")
    assert r.returncode != 0 and "--inset" in r.stderr and "not computed for a family" in r.stderr
    r = cli("vpd", "snake", "--pitch", 2, "--mass", 0.1)
    assert r.returncode != 0 and "not a Reynolds family" in r.stderr
