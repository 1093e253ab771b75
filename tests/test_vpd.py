"""Velocity polar diagrams: nullclines, regions, wedge, manifolds, trajectories, orbit, trial, JSON, CLI."""

import json
import math

import numpy as np
import pytest

import glidecore as g
from glidecore.analysis import phaseplane as pp
from glidecore.analysis.vpd import BOX, launch_velocities, velocity_polar_diagram
from glidecore.runtime.system import GlideSystem, acceleration_magnitude, cartesian_jacobian, cartesian_rhs

CASES = [("snake", 5.0), ("squirrel", 0.0), ("chukar", 13.0), ("flying_fish", -10.0), ("snake", 0.0)]  # snake at 0: no saddle


@pytest.fixture(scope="module")
def diagrams():
    return {(s, p): velocity_polar_diagram(s, math.radians(p), orbits=False) for s, p in CASES}


def _coeffs(sid):
    return g.get_species(sid).coefficients()


def _segment_distance(p, line):
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
    return float(np.min(np.hypot(*(a + t[:, None] * ab - p).T)))


@pytest.mark.parametrize("sid, deg", CASES)
def test_nullcline_points_are_on_their_curves(diagrams, sid, deg):
    d, c = diagrams[sid, deg], _coeffs(sid)
    for name, comp in (("vx", 0), ("vz", 1)):
        assert d.nullclines[name], name
        for line in d.nullclines[name]:
            f = cartesian_rhs(line[:, 0], line[:, 1], d.pitch, c)[comp]
            assert np.max(np.abs(f)) <= 1e-10
            assert np.all(d.contains(line[:, 0], line[:, 1]))


@pytest.mark.parametrize("sid, deg", CASES)
def test_every_equilibrium_lies_on_both_nullclines(diagrams, sid, deg):
    d = diagrams[sid, deg]
    eqs = [e for e in d.equilibria if d.contains(e.vx, e.vz)]
    assert eqs
    for e in eqs:
        for name in ("vx", "vz"):
            dist = min(_segment_distance(np.array([e.vx, e.vz]), line) for line in d.nullclines[name])
            assert dist < 1e-4, (e.type, name, dist)  # segments between points 1e-12 on the curve


@pytest.mark.parametrize("sid, deg", CASES)
def test_low_acceleration_region_holds_the_stable_equilibria_and_nothing_fast(diagrams, sid, deg):
    d, c = diagrams[sid, deg], _coeffs(sid)
    stable = [e for e in d.equilibria if e.type.startswith("stable") and d.contains(e.vx, e.vz)]
    assert stable and all(d.in_low_acceleration(e.vx, e.vz) for e in stable)
    rng = np.random.default_rng(1)
    vx, vz = rng.uniform(BOX[0], BOX[1], 40000), rng.uniform(BOX[2], BOX[3], 40000)
    # away from the data edge: grid cells that straddle it are left out, so the region may end a cell early
    ok = (GlideSystem(c).range_margin(vx, vz, d.pitch) > math.radians(0.5)) & (np.hypot(vx, vz) > 1e-3)
    vx, vz = vx[ok], vz[ok]
    a = acceleration_magnitude(vx, vz, d.pitch, c)
    inside = d.in_low_acceleration(vx, vz)
    # the outline is the level line interpolated on a 301 x 301 grid: within 3 % of the threshold
    assert not np.any(inside & (a > 1.03 * d.threshold))
    assert not np.any(~inside & (a < 0.97 * d.threshold))
    assert inside.any()


@pytest.mark.parametrize("sid, deg", CASES + [("squirrel_trial_54", 0.0)])
def test_the_wedge_is_exactly_where_the_data_end(diagrams, sid, deg):
    c = _coeffs(sid)
    pitch = math.radians(deg)
    polys = pp.out_of_data(c, pitch, BOX)
    rng = np.random.default_rng(2)
    vx, vz = rng.uniform(BOX[0], BOX[1], 20000), rng.uniform(BOX[2], BOX[3], 20000)
    margin = GlideSystem(c).range_margin(vx, vz, pitch)
    clear = np.abs(margin) > 1e-9
    assert np.array_equal(pp.inside(polys, vx, vz)[clear], (margin < 0)[clear])


def test_no_wedge_without_a_data_range():
    assert pp.out_of_data(_coeffs("constant"), 0.0, BOX) == []


@pytest.mark.parametrize("sid, deg", [("snake", 5.0), ("squirrel", 0.0)])
def test_manifold_branches_leave_the_saddle_along_its_eigenvectors(diagrams, sid, deg):
    d, c = diagrams[sid, deg], _coeffs(sid)
    assert d.saddles
    for sm in d.saddles:
        e = sm.saddle
        w, V = np.linalg.eig(cartesian_jacobian(e.vx, e.vz, d.pitch, c))  # independent: the Cartesian Jacobian
        for kind, branches in (("unstable", sm.unstable), ("stable", sm.stable)):
            vec = V[:, np.argmax(w.real)] if kind == "unstable" else V[:, np.argmin(w.real)]
            for b in branches:
                start = np.array([b.vx[0] - e.vx, b.vz[0] - e.vz])
                assert 0 < np.hypot(*start) < 1e-5
                assert abs(abs(np.dot(start, vec.real)) / (np.hypot(*start) * np.linalg.norm(vec.real)) - 1) < 1e-5
            assert np.sign(np.dot([branches[0].vx[0] - e.vx, branches[0].vz[0] - e.vz], vec.real)) != \
                np.sign(np.dot([branches[1].vx[0] - e.vx, branches[1].vz[0] - e.vz], vec.real))  # both sides


def test_trajectories_start_at_the_launches_and_equal_simulate(diagrams):
    d, c = diagrams["snake", 5.0], _coeffs("snake")
    vx0, vz0 = launch_velocities(BOX, 20)
    inside = GlideSystem(c).range_margin(vx0, vz0, d.pitch) >= 0
    assert len(d.paths) == int(inside.sum()) and len(d.paths) > 40
    assert np.allclose([p[0] for p in d.paths.vx], vx0[inside], rtol=0, atol=0)
    for k in range(0, len(d.paths), 7):
        r = g.simulate(c, (d.paths.vx[k][0], d.paths.vz[k][0]), d.pitch, t_max=d.paths.t[k][-1])
        assert abs(r.vx[-1] - d.paths.vx[k][-1]) < 1e-8 and abs(r.vz[-1] - d.paths.vz[k][-1]) < 1e-8


def test_the_trial_track_is_the_pipelines_velocity_in_rescaled_units():
    from glidecore.aero.kinematics import KinematicsRecipe, analyse

    d = velocity_polar_diagram("squirrel_trial_22", 0.0, orbits=False, n_edge=4)
    r = KinematicsRecipe()
    k = analyse(recipe=r).trial(22)
    V = math.sqrt(2 * r.mass * r.g / (r.rho * r.area))  # the velocity scale sqrt(2 W_S / rho), eq 2.8
    assert d.trial.number == 22
    assert np.allclose(d.trial.vx * V, k.vx, rtol=1e-12) and np.allclose(d.trial.vz * V, k.vz, rtol=1e-12)
    assert np.allclose(np.diff(d.trial.mark_t_s), 0.08) and d.trial.mark_t_s[0] == 0.0
    assert d.trial.mark_t_s[-1] <= k.t[-1] - k.t[0] + 1e-12
    assert velocity_polar_diagram("squirrel", 0.0, orbits=False, n_edge=2).trial is None


@pytest.mark.slow
def test_the_periodic_orbit_of_a_species_with_hopf_points():
    pitch = math.radians(10.7)
    d = velocity_polar_diagram("sugar_glider", pitch, n_edge=2, grid=101)
    assert len(d.orbits) == 1
    o, vx, vz = d.orbits[0]
    assert abs(vx[-1] - vx[0]) < 1e-7 and abs(vz[-1] - vz[0]) < 1e-7  # closes after one period
    foci = [e for e in d.equilibria if "focus" in e.type]
    assert len(foci) == 1 and pp.inside([[np.column_stack([vx, vz])]], foci[0].vx, foci[0].vz)
    assert abs(o.pitch - pitch) < 1e-12


def test_as_dict_has_the_documented_keys(diagrams):
    out = json.loads(json.dumps(diagrams["snake", 5.0].as_dict()))
    assert set(out) >= {"pitch_deg", "box", "equilibria", "trajectories", "manifolds", "nullclines",
                        "low_acceleration", "out_of_data", "orbit", "trial"}
    assert out["pitch_deg"] == pytest.approx(5.0) and out["box"] == list(BOX)
    m = out["manifolds"][0]
    assert set(m) >= {"saddle", "stable", "unstable", "approx2", "approx3"} and len(m["stable"]) == 2
    assert set(out["nullclines"]) == {"vx", "vz"}
    assert all(len(p) == 2 for traj in out["trajectories"] for p in traj)  # [[vx, vz], ...] per trajectory
    assert len(m["approx2"]) == 61 and len(m["approx2"][0]) == 2


@pytest.mark.parametrize("kwargs, match", [
    ({"box": (0, 1, 0)}, "box must be"),
    ({"box": (1, 0, -1, 0)}, "box must be"),
    ({"threshold": 0.0}, "threshold must be"),
    ({"grid": 5}, "grid must be"),
    ({"n_edge": -1}, "n_edge must be"),
    ({"pitch": math.radians(120)}, "pitch"),
])
def test_bad_requests_are_refused(kwargs, match):
    args = {"pitch": 0.0, "orbits": False}
    args.update(kwargs)
    with pytest.raises(g.GlideError, match=match):
        velocity_polar_diagram("constant", args.pop("pitch"), **args)


@pytest.mark.slow
def test_cli_vpd_json_and_figures(cli, tmp_path):
    svg = tmp_path / "vpd.svg"
    r = cli("vpd", "snake", "--pitch", "5", "--json", "--out", svg, "--inset", "--n-edge", "6")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["figure"] == str(svg) and "<text" in svg.read_text()  # text stays text
    assert [e["type"] for e in out["equilibria"]] == ["stable node", "saddle"]
    for fmt in ("png", "pdf"):
        r = cli("vpd", "constant", "--pitch", "0", "--out", tmp_path / f"c.{fmt}", "--n-edge", "4")
        assert r.returncode == 0 and (tmp_path / f"c.{fmt}").stat().st_size > 1000 and "wrote" in r.stdout
    r = cli("vpd", "snake", "--pitch", "5", "--out", tmp_path / "x.gif")
    assert r.returncode == 2 and "suffix must be one of" in r.stderr
    r = cli("vpd", "snake", "--pitch", "5", "--grid", "3")
    assert r.returncode == 2 and "grid must be" in r.stderr


def test_manifolds_in_the_box_are_trajectories_from_the_saddle():
    """The branches integrated together (saddle_manifolds(box=...)) against solve_ivp from the same start."""
    from scipy.integrate import solve_ivp

    from glidecore.analysis.manifolds import saddle_manifolds

    c = _coeffs("squirrel")
    system = GlideSystem(c)
    sms = saddle_manifolds(c, 0.0, box=BOX)
    assert len(sms) == 2 and all(len(sm.unstable) == 2 and len(sm.stable) == 2 for sm in sms)  # squirrel at 0 deg
    for sm in sms:
        for b in sm.unstable + sm.stable:
            ref = solve_ivp(lambda t, y: system.rhs(t, y, 0.0, outside="extend"), (0.0, b.t[-1]), [b.vx[0], b.vz[0]], method="DOP853",
                            rtol=1e-13, atol=1e-15, dense_output=True)
            y = ref.sol(b.t)
            assert np.max(np.abs(y - np.vstack([b.vx, b.vz]))) < 1e-5  # Hermite points between the steps
            assert np.all(np.sign(b.t[1:]) == (1 if b.kind == "unstable" else -1))
            assert b.end in ("left the box", "angle of attack left the data range", "|t| reached t_max = 40.0") \
                or b.end.startswith("reached the stable")


def test_one_acceleration_field_serves_the_nullclines_and_the_low_acceleration_region():
    """A VPD computes the grid of accelerations once (phaseplane.acceleration_field) for its nullclines and its
    low-acceleration region: passing it gives the same lines and polygons as computing it again; a field that
    is not one is refused; the field is the equations on the grid (NaN outside the data)."""
    c = g.coefficients_of("snake")
    p = math.radians(5.0)
    f = pp.acceleration_field(c, p, BOX, 101)
    x, z, X, Z, ax, az = f
    ref = np.array(cartesian_rhs(X, Z, p, c, outside="nan"))
    np.testing.assert_array_equal(np.vstack([ax, az]), np.vstack([ref[0], ref[1]]))
    assert np.isnan(ax).any() and np.isfinite(ax).any()  # the wedge outside the data, and the rest
    a, b = pp.nullclines(c, p, BOX, 101), pp.nullclines(c, p, BOX, 101, field=f)
    for k in ("vx", "vz"):
        assert len(a[k]) == len(b[k]) > 0 and all(np.array_equal(u, v) for u, v in zip(a[k], b[k]))
    ra, rb = pp.low_acceleration(c, p, BOX, 0.1, 101), pp.low_acceleration(c, p, BOX, 0.1, 101, field=f)
    assert len(ra) == len(rb) > 0
    assert all(np.array_equal(u, v) for pa, pb in zip(ra, rb) for u, v in zip(pa, pb))
    with pytest.raises(g.ParameterError, match="acceleration_field"):
        pp.nullclines(c, p, BOX, 101, field=(x, z, ax))


@pytest.mark.parametrize("sid, deg", CASES)
def test_the_caption_names_exactly_what_the_figure_draws(diagrams, sid, deg):
    from matplotlib.figure import Figure

    from glidecore.report.vpd_figure import caption_items, draw_vpd, vpd_caption

    d = diagrams[(sid, deg)]
    ax = draw_vpd(Figure().add_subplot(1, 1, 1), d)
    _, labels = ax.get_legend_handles_labels()
    assert [label for label, _ in caption_items(d)] == sorted(labels, key=[lab for lab, _ in caption_items(d)].index)
    assert set(labels) == {label for label, _ in caption_items(d)}
    assert ("saddle manifolds" in vpd_caption(d)) == bool(d.saddles)  # no saddle, no word of its manifolds
    if d.saddles:  # with figure 5(bii)'s inset: its key in the legend and in the caption
        ax = draw_vpd(Figure().add_subplot(1, 1, 1), d, nullclines=("vz", "vx"), inset=True)
        assert set(ax.get_legend_handles_labels()[1]) == {lab for lab, _ in caption_items(d, ("vz", "vx"), True)}
        assert ax.child_axes and ax.child_axes[0].get_legend() is None and "3rd-order" in vpd_caption(d, True)


def test_a_diagram_without_a_saddle_has_no_saddle_in_its_caption(diagrams):
    from glidecore.report.vpd_figure import vpd_caption

    no_saddle = [d for d in diagrams.values() if not d.saddles]
    with_saddle = [d for d in diagrams.values() if d.saddles]
    assert no_saddle and with_saddle  # both kinds are among the cases
    assert all("saddle" not in vpd_caption(d) for d in no_saddle)
    assert all("red: saddle manifolds" in vpd_caption(d) for d in with_saddle)
