"""The compiled kernels (glidecore.kernels): the same numbers as their Python loops, bit for bit, a cache that
verifies what it returns, and the Python loops when there is no compiler."""

import logging

import numpy as np
import pytest

from glidecore import kernels
from glidecore.analysis import pitch_history as ph
from glidecore.runtime.system import GlideSystem
from glidecore.scaling import Scales
from glidecore.species import coefficients_of


#: the tests that need the compiled path; without a C compiler they skip (the Python loops are tested everywhere)
needs_cc = pytest.mark.skipif(not kernels.enabled(), reason="no C compiler: the compiled kernels are not built")


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """An empty kernel cache and no library remembered by this process."""
    monkeypatch.setenv("GLIDE_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(kernels, "_loaded", {})
    monkeypatch.setattr(kernels, "_of_tables", kernels.weakref.WeakKeyDictionary())
    monkeypatch.setattr(kernels, "_said", set())
    return tmp_path / "cache" / "kernels"


def _drive(sid="kinematic_squirrel"):
    """A pitch-history drive of a 1.6 s glide sampled at 125 Hz whose pitch is a spline through wild values (the
    glide leaves the data range, where CL and CD are held)."""
    system = GlideSystem(ph.hold_model(coefficients_of(sid)), "physical",
                         Scales.from_mass_area(0.2, 0.15, 0.03, 1.2, 9.81))
    tau = np.arange(201) * 0.008
    spline = ph.PitchSpline.uniform(tau[-1], 0.25)
    c = np.radians(np.linspace(-12.0, 25.0, spline.coefficients.size)) * np.cos(np.arange(spline.coefficients.size))
    return ph._Drive(system, tau, (0.0, 10.0, 7.5, -1.2), True), ph._Pitch("spline", spline), c


@needs_cc
def test_the_drive_kernel_is_the_python_loop_bit_for_bit(fresh, monkeypatch):
    drive, pitch, c = _drive()
    launch = (7.6, -1.1)
    on = drive.run(pitch, c, launch)
    assert any(p.name.endswith(".so") for p in fresh.iterdir())  # the kernel ran
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    off = drive.run(pitch, c, launch)
    assert np.array_equal(on[0], off[0]) and np.array_equal(on[1], off[1])
    gamma = -np.arctan2(off[0][:, 3], off[0][:, 2])
    lo, hi = drive.system.alpha_range
    alpha = gamma + pitch.values(c, drive.tau)
    assert np.any((alpha < lo) | (alpha > hi))  # the glide leaves the data range (CL, CD held), and returns
    assert np.any((alpha > lo) & (alpha < hi))
    # the kernel's own output: the stage velocities of every step
    monkeypatch.delenv("GLIDE_KERNELS")
    th_st = [pitch.values(c, ts) for ts in drive.t_stage]
    Y, V = kernels.drive_rk4(drive.system.coefficients, False, drive.system.k, drive.system.g, drive.h, *th_st,
                             (0.0, 10.0, 7.6, -1.1))
    Yp, Vp = drive._run_python(th_st, 0.0, 10.0, 7.6, -1.1)
    assert np.array_equal(Y, Yp) and np.array_equal(V, Vp)


@needs_cc
def test_a_pitch_history_is_the_same_with_and_without_kernels(fresh, monkeypatch):
    """Bit for bit (the kernel and the loop evaluate the same tables with the same operations)."""
    traj = ph.synthetic_glide(lambda t: np.radians(3.0) * np.sin(np.pi * t), duration=1.2, factor=1.0, seed=3)
    a = ph.pitch_history(traj).as_dict()
    assert any(p.suffix == ".so" for p in fresh.iterdir())  # the kernel ran
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    b = ph.pitch_history(traj).as_dict()
    a["method"].pop("seconds", None)
    b["method"].pop("seconds", None)
    assert a == b


def test_without_a_compiler_the_python_loop_runs_and_says_so_once(fresh, monkeypatch, caplog):
    monkeypatch.setenv("CC", "")
    monkeypatch.setenv("PATH", str(fresh))  # no cc, no gcc
    drive, pitch, c = _drive()
    with caplog.at_level(logging.INFO, logger="glidecore.kernels"):
        a = drive.run(pitch, c, (7.6, -1.1))
        drive.run(pitch, c, (7.6, -1.1))
    said = [r.getMessage() for r in caplog.records if r.name == "glidecore.kernels"]
    assert len(said) == 1 and said[0].startswith("no C compiler") and "same results" in said[0]
    assert not fresh.exists()
    monkeypatch.undo()
    assert np.array_equal(a[0], _drive()[0].run(pitch, c, (7.6, -1.1))[0])


@needs_cc
def test_a_compiler_that_fails_is_one_line_and_the_python_loop(fresh, monkeypatch, caplog, tmp_path):
    bad = tmp_path / "cc"
    bad.write_text("#!/bin/sh\necho 'broken compiler' >&2\nexit 1\n")
    bad.chmod(0o755)
    monkeypatch.setenv("CC", str(bad))
    drive, pitch, c = _drive()
    with caplog.at_level(logging.INFO, logger="glidecore.kernels"):
        assert kernels.library(drive.system.coefficients) is None
        drive.run(pitch, c, (7.6, -1.1))
    said = [r.getMessage() for r in caplog.records if r.name == "glidecore.kernels"]
    assert len(said) == 1 and "broken compiler" in said[0] and "Python" in said[0]


@needs_cc
def test_the_cached_library_is_verified_and_rebuilt_when_corrupt(fresh, monkeypatch, caplog):
    tables = ph.hold_model(coefficients_of("snake"))
    assert kernels.library(tables) is not None
    (so,) = [p for p in fresh.iterdir() if p.suffix == ".so"]
    assert (fresh / (so.name + ".sha256")).is_file()
    data = so.read_bytes()
    so.unlink()  # (a new file: this process has the library mapped)
    so.write_bytes(data[:100])  # truncated (an interrupted write, a full disk)
    monkeypatch.setattr(kernels, "_loaded", {})
    monkeypatch.setattr(kernels, "_of_tables", kernels.weakref.WeakKeyDictionary())
    with caplog.at_level(logging.WARNING):
        lib = kernels.library(ph.hold_model(coefficients_of("snake")))
    assert lib is not None and so.stat().st_size > 1000
    assert any("rebuil" in r.getMessage() or "corrupt" in r.getMessage() or "seal" in r.getMessage()
               for r in caplog.records), [r.getMessage() for r in caplog.records]


def test_the_generated_header_holds_the_tables_exactly():
    tables = ph.hold_model(coefficients_of("snake"))
    text = kernels.model_header(tables)
    for name, pw in (("lift", tables.lift), ("drag", tables.drag)):
        body = text.split(f"glide_{name}_breaks[")[1].split("};")[0].split("{")[1]
        assert [float(v) for v in body.replace("\n", " ").split(",")] == list(pw.breaks)
    assert f"#define GLIDE_ALPHA_MIN {tables.alpha_min!r}" in text


def _python_orbit_rhs(c, pitch):
    from glidecore.runtime.system import GlideSystem

    system = GlideSystem(c)

    def rhs(t, y):
        f, J, f_th = system.linearization(y[0], y[1], pitch, outside="extend")
        return np.concatenate([f, (J @ y[2:6].reshape(2, 2)).ravel(), J @ y[6:8] + f_th])

    return rhs


@needs_cc
@pytest.mark.parametrize("sid", ["kinematic_squirrel", "sugar_glider", "snake", "constant"])
def test_the_orbit_right_hand_side_in_c_equals_the_python_one(sid):
    """The variational system of the orbit solver: the kernel evaluates CL, CD and their slopes on the exact
    tables, Python on the fitted model itself; equal to rounding (1e-13 relative) inside and past the data range
    (both continue the end pieces)."""
    c = coefficients_of(sid)
    rng = np.random.default_rng(4)
    lo, hi = c.alpha_range
    for pitch in np.radians([-10.0, 0.0, 7.0]):
        k, p = kernels.orbit_rhs(c, pitch), _python_orbit_rhs(c, pitch)
        assert k is not None
        for _ in range(50):
            v = rng.uniform(0.3, 3.0)
            gamma = rng.uniform(max(lo, -1.4) - 0.2, min(hi, 1.4) + 0.2) - pitch
            y = np.concatenate([[v * np.cos(gamma), -v * np.sin(gamma)], rng.normal(size=6)])
            a, b = k(0.0, y), p(0.0, y)
            assert np.allclose(a, b, rtol=1e-13, atol=1e-13 * np.max(np.abs(b))), (sid, pitch, y)


@pytest.mark.slow
@needs_cc
def test_orbits_with_and_without_kernels_agree_to_the_shooting_tolerance(monkeypatch):
    """The sugar glider's branch continued with the compiled right-hand side and with the Python one: the same
    orbits (pitch, period, amplitude, start) to 1e-9, the shooting's own tolerance (measured: 5e-12; the
    kinematic squirrel's branch from -0.755 deg, near its Hopf point, 5e-9)."""
    from glidecore.analysis.bifurcation import critical_points
    from glidecore.analysis.orbits import continue_orbits

    c = coefficients_of("sugar_glider")
    hopf = sorted(critical_points(c).hopf, key=lambda h: h.pitch)[0]
    fast = continue_orbits(c, hopf)
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    slow = continue_orbits(c, hopf)
    assert len(fast.orbits) == len(slow.orbits) >= 3 and fast.end == slow.end
    for a, b in zip(fast.orbits, slow.orbits):
        assert abs(a.pitch - b.pitch) < 1e-9 and abs(a.period - b.period) < 1e-9 and abs(a.s - b.s) < 1e-9
        assert np.max(np.abs(np.asarray(a.x0) - np.asarray(b.x0))) < 1e-9


@needs_cc
@pytest.mark.parametrize("sid", ["snake", "squirrel", "constant"])
def test_the_rk4_ensemble_in_c_gives_the_numpy_ensembles_glides(sid, fresh, monkeypatch):
    """Basins' RK4 ensemble: the C loop (tables) and numpy's (the fitted model) give the same statuses, targets,
    stop times and outcomes, and states equal to rounding (1e-13), for glides that run on, leave the data
    range (some at launch) or are captured, over several pitches at once."""
    import math

    from glidecore.analysis.basins import basins_at_pitches, launch_grid
    from glidecore.trajectories import integrate_many

    c = coefficients_of(sid)
    vx, vz = launch_grid((0.1, 1.6, 9), (-1.2, 0.1, 7))
    pitches = [math.radians(p) for p in (-5.0, 0.0, 4.0, 12.0)]
    th = np.repeat(pitches, vx.size)
    tg = [(0.9, -0.4), (0.6, -0.2)]
    runs = []
    for on in ("1", "0"):
        monkeypatch.setenv("GLIDE_KERNELS", on)
        e = integrate_many(c, np.tile(vx, 4), np.tile(vz, 4), th, t_max=15, targets=tg, capture=2e-2, n_out=31)
        b = basins_at_pitches(c, pitches, vx, vz, t_max=20)
        runs.append((e, b))
    (e1, b1), (e0, b0) = runs
    assert [p.suffix for p in fresh.iterdir()].count(".so") == 1  # the kernel ran (its library was built)
    assert list(e1.status) == list(e0.status) and np.array_equal(e1.target, e0.target)
    assert np.array_equal(e1.stop_time, e0.stop_time)
    assert np.array_equal(np.isnan(e1.vx), np.isnan(e0.vx))
    for a, b in ((e1.vx, e0.vx), (e1.vz, e0.vz), (e1.vx_end, e0.vx_end), (e1.vz_end, e0.vz_end)):
        assert np.nanmax(np.abs(a - b)) < 1e-13
    assert len(set(e1.status)) >= 2  # glides that end differently were compared
    assert all(np.array_equal(x.outcome, y.outcome) for x, y in zip(b1, b0))
