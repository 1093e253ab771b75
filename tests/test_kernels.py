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
    """The sugar glider's branch continued with the compiled flow (its right-hand side and DOP853 in C) and with the
    Python right-hand side on solve_ivp: the same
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


def _orbit_cases(sid):
    """(pitch, x0, T) of the orbit flows to test: three converged orbits of ``sid``'s branches (first, middle,
    last), and each also from a point 3 % further out for 0.7 of its period (a Newton iterate, off the orbit)."""
    from glidecore.analysis.orbits import orbit_branches

    orbits = [o for br in orbit_branches(sid) for o in br.orbits]
    out = []
    for o in (orbits[0], orbits[len(orbits) // 2], orbits[-1]):
        x0 = np.asarray(o.x0, float)
        out += [(o.pitch, x0, o.period), (o.pitch, 1.03 * x0, 0.7 * o.period)]
    return out


@needs_cc
@pytest.mark.parametrize("sid", ["kinematic_squirrel", "sugar_glider"])
def test_the_orbit_flow_in_c_ends_where_solve_ivp_does(sid):
    """The compiled orbit flow (solve_ivp's DOP853 in C) against solve_ivp's (orbits._flow, the same right-hand side
    compiled, the same tolerances): the state (vx, vz) to 1e-10 and the variational part (Phi, w) to 1e-7 relative.
    Not bit for bit: scipy sums the stages with numpy's dot (BLAS, its own order), C in the tableau's order, and at
    rtol 1e-11 the error estimate is a difference of stages so close to rounding that it differs by ~1e-6 relative,
    so the step sizes differ in their 8th digit and the step sequences part near the splines' knots (C2 only), where
    DOP853's estimate lets errors of ~1e-8 into Phi (measured: state 2e-13, Phi and w 6e-8). What the shooting uses
    is R = x(T) - x0 (to 1e-10: its tolerance) and Phi only in its Jacobian (Newton's rate, not its root)."""
    from glidecore.analysis.orbits import ABANDON_MARGIN, ATOL, RTOL, SPEED_RANGE, _flow, _start
    from glidecore.species import system_of

    system = system_of(sid)
    for pitch, x0, T in _orbit_cases(sid):
        sol = _flow(system, pitch, x0, T)
        got = kernels.orbit_flow(system.coefficients, system.alpha_range, pitch, _start(x0), T, RTOL, ATOL,
                                 ABANDON_MARGIN, *SPEED_RANGE)
        assert got is not None
        y, reached, steps = got
        want = sol.y[:, -1]
        assert reached and steps > 10
        assert np.max(np.abs(y[:2] - want[:2])) < 1e-10, (pitch, x0, T)
        assert np.max(np.abs(y[2:] - want[2:])) < 1e-7 * max(1.0, np.max(np.abs(want[2:]))), (pitch, x0, T)


@needs_cc
@pytest.mark.parametrize("sid", ["kinematic_squirrel", "sugar_glider"])
@pytest.mark.parametrize("factor", [3.0, 30.0])
def test_a_diverging_orbit_flow_is_reported_diverged(sid, factor):
    """A Newton overshoot (an orbit's section point three times as fast: it strays out of the data range; thirty
    times: it starts above the top speed, and stops where it falls below it, solve_ivp's event firing on either
    crossing) over ten periods: solve_ivp's flow raises _Diverged, the compiled one says it did not reach T, and
    so _residual's flow raises _Diverged both ways; the orbit itself reaches T."""
    from glidecore.analysis import orbits as ob
    from glidecore.species import system_of

    system = system_of(sid)
    pitch, x0, T = _orbit_cases(sid)[0]
    far = factor * x0
    args = (ob.RTOL, ob.ATOL, ob.ABANDON_MARGIN, *ob.SPEED_RANGE)
    with pytest.raises(ob._Diverged):
        ob._flow(system, pitch, far, 10 * T)
    y, reached, steps = kernels.orbit_flow(system.coefficients, system.alpha_range, pitch, ob._start(far), 10 * T,
                                           *args)
    assert not reached and steps >= 1 and np.all(np.isfinite(y))
    with pytest.raises(ob._Diverged):
        ob._flow_end(system, pitch, far, 10 * T)
    assert kernels.orbit_flow(system.coefficients, system.alpha_range, pitch, ob._start(x0), T, *args)[1]


@needs_cc
def test_the_orbit_flow_kernel_refuses_bad_input_before_c_sees_it():
    """Shapes and finite values are checked in Python; a span that is not forward (solve_ivp's own case) and a
    range other than the tables' give None (the caller runs solve_ivp); a flow that cannot end in max_steps is
    diverged."""
    from glidecore.analysis import orbits as ob
    from glidecore.species import system_of

    system = system_of("sugar_glider")
    c, rng = system.coefficients, system.alpha_range
    pitch, x0, T = _orbit_cases("sugar_glider")[0]
    y0 = ob._start(x0)
    args = (ob.RTOL, ob.ATOL, ob.ABANDON_MARGIN, *ob.SPEED_RANGE)
    for bad in (y0[:7], y0.reshape(2, 4), np.where(np.arange(8) == 3, np.nan, y0), y0.astype(complex)):
        with pytest.raises(ValueError):
            kernels.orbit_flow(c, rng, pitch, bad, T, *args)
    for kw in ({"T": np.nan}, {"T": np.inf}, {"pitch": np.nan}, {"rtol": 0.0}, {"v_max": np.inf}):
        call = {"pitch": pitch, "T": T, "rtol": ob.RTOL, "atol": ob.ATOL, "margin": ob.ABANDON_MARGIN,
                "v_min": ob.SPEED_RANGE[0], "v_max": ob.SPEED_RANGE[1], **kw}
        with pytest.raises(ValueError):
            kernels.orbit_flow(c, rng, y0=y0, **call)
    with pytest.raises(ValueError):
        kernels.orbit_flow(c, rng, pitch, y0, T, *args, max_steps=0)
    assert kernels.orbit_flow(c, rng, pitch, y0, 0.0, *args) is None
    assert kernels.orbit_flow(c, rng, pitch, y0, -T, *args) is None
    assert kernels.orbit_flow(c, (rng[0], rng[1] + 0.1), pitch, y0, T, *args) is None
    y, reached, steps = kernels.orbit_flow(c, rng, pitch, y0, T, *args, max_steps=5)
    assert not reached and steps == 5


@pytest.mark.slow
@needs_cc
@pytest.mark.parametrize("sid", ["kinematic_squirrel", "sugar_glider"])
def test_orbit_branches_with_and_without_the_compiled_flow_agree(sid, monkeypatch):
    """All the periodic-orbit branches of ``sid`` (orbits._orbit_branches: Hopf points, continuation, other ends)
    with the compiled flow and with solve_ivp's: the same branches, ends and orbit counts, and the same orbits to
    the shooting tolerance: the focus (alpha_e, pitch), the offset and the start to 1e-9 (measured 1e-10, the
    shooting's |R| < 1e-10); the period to 1e-8 (measured 1.3e-9: near a Hopf point dR/dT ~ s is small, so T is
    the least well conditioned unknown); the glide-angle and angle-of-attack ranges to 1e-8 (measured 4e-10 rad);
    the Floquet multipliers, eigenvalues of Phi(T), to 1e-7 (measured 1e-8: Phi is integrated to ~1e-8 near the
    splines' knots). The sugar glider agrees to 1e-11 throughout; both beat the earlier path (scipy stepping on the
    compiled right-hand side: period 5e-9, multipliers 4e-8 for the kinematic squirrel)."""
    from glidecore.analysis.orbits import _orbit_branches
    from glidecore.species import system_of

    fast = _orbit_branches(system_of(sid))
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    slow = _orbit_branches(system_of(sid))
    assert [b.end for b in fast] == [b.end for b in slow]
    assert [len(b.orbits) for b in fast] == [len(b.orbits) for b in slow] and sum(len(b.orbits) for b in fast) >= 5
    assert [b.other_hopf is None for b in fast] == [b.other_hopf is None for b in slow]
    for p, q in zip(fast, slow):
        for a, b in zip(p.orbits, q.orbits):
            for name in ("pitch", "s", "alpha_e"):
                assert abs(getattr(a, name) - getattr(b, name)) < 1e-9, (name, a, b)
            assert np.max(np.abs(np.asarray(a.x0) - np.asarray(b.x0))) < 1e-9
            for name in ("period", "gamma_min", "gamma_max", "alpha_min", "alpha_max"):
                assert abs(getattr(a, name) - getattr(b, name)) < 1e-8, (name, a, b)
            assert np.max(np.abs(np.sort_complex(a.multipliers) - np.sort_complex(b.multipliers))) < 1e-7
            assert a.stable == b.stable and a.outside_data == b.outside_data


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


# --- the DOP853 kernel (kernels.dop853_glides) and its callers ------------------------------------------------

class _InOrder(np.ndarray):
    """Coefficients whose product with a stack of stages is summed term by term in order, as the C loops sum
    them (numpy's ``@`` goes to BLAS, whose order and fused operations differ from C's by rounding)."""

    def __matmul__(self, other):
        c, o = np.asarray(self), np.asarray(other)
        acc = 0.0
        for i in range(c.shape[-1]):
            acc = acc + c[i] * o[i]
        return np.asarray(acc)


def _numpy_is_libm():
    """Whether numpy's atan2, hypot and pow give the C library's numbers here, as the kernel calls them (SIMD
    versions on some CPUs do not; Python's math.hypot is its own)."""
    import ctypes
    import ctypes.util

    libm = ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")
    fns = {}
    for name in ("atan2", "hypot", "pow"):
        fn = getattr(libm, name)
        fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_double, ctypes.c_double]
        fns[name] = fn
    rng = np.random.default_rng(0)
    a, b, u = rng.normal(size=500), rng.normal(size=500), rng.uniform(0, 1, 500)
    return (np.array_equal(np.arctan2(a, b), [fns["atan2"](x, y) for x, y in zip(a, b)])
            and np.array_equal(np.hypot(a, b), [fns["hypot"](x, y) for x, y in zip(a, b)])
            and all(np.array_equal(u ** e, [fns["pow"](x, float(e)) for x in u]) for e in (3, -0.125, 0.125)))


def _glide_problem(sid, mode, pitch=0.05):
    """A many-glide problem of each layout of solve_glides (the VPD's launches over the paper's box): copies that
    run to the end, leave the data range, leave the box, (mode 2) run backward or are captured by a target."""
    from glidecore.analysis.equilibria import equilibria
    from glidecore.analysis.vpd import BOX, launch_velocities
    from glidecore.species import system_of

    system = system_of(sid)
    vx, vz = launch_velocities(BOX, 8, n_takeoff=(3, 2))
    ok = system.range_margin(vx, vz, pitch) >= 0
    v0 = np.vstack([vx[ok], vz[ok]])
    n = v0.shape[1]
    kw = {"box": BOX}
    if mode == 0:
        return system, v0, pitch, kw
    pitches = pitch + np.radians(np.linspace(-1.0, 1.0, n))
    pitches = np.where(system.range_margin(v0[0], v0[1], pitches) >= 0, pitches, pitch)
    if mode == 1:
        return system, v0, pitches, kw
    stable = [(e.vx, e.vz) for e in equilibria(system, pitch) if e.type.startswith("stable")]
    tg = np.full((n, len(stable) + 1, 2), np.inf)  # (an +inf pad: a target never reached)
    if stable:
        tg[:, :len(stable)] = stable
    kw.update(direction=np.where(np.arange(n) % 3 == 0, -1.0, 1.0), targets=tg, capture=0.05)
    return system, v0, np.full(n, pitch), kw


@needs_cc
@pytest.mark.parametrize("mode", [0, 1, 2])
@pytest.mark.parametrize("sid", ["snake", "squirrel", "kinematic_squirrel", "constant"])
def test_the_dop853_kernel_is_solve_many_operation_for_operation(sid, mode, monkeypatch):
    """The C loop performs solve_many's operations in its order, copy by copy: given numpy the same model (the
    tables) and the same order of the stage sums, the two are bit for bit the same (times, states, derivatives,
    statuses, step counts), the located crossings included; with a step limit too."""
    from glidecore.integrate import dop853
    from glidecore.runtime.system import GlideSystem

    if not _numpy_is_libm():
        pytest.skip("numpy's atan2, hypot or pow differ from the C library's here (SIMD versions): not comparable "
                    "bit for bit")
    system, v0, pitch, kw = _glide_problem(sid, mode)
    tables = GlideSystem(kernels.tables_of(system.coefficients))
    for name in ("A", "B", "E3", "E5"):
        monkeypatch.setattr(dop853, name, getattr(dop853, name).view(_InOrder))
    seen = set()
    for max_steps in (20_000, 10):
        calls = []
        monkeypatch.setattr(kernels, "dop853_glides", _spy(calls, kernels.dop853_glides))
        a = dop853.solve_glides(tables, v0, pitch, 30.0, 1e-12, 1e-14, max_steps=max_steps, **kw)
        assert calls == [True]  # the kernel ran
        monkeypatch.setenv("GLIDE_KERNELS", "0")
        b = dop853.solve_glides(tables, v0, pitch, 30.0, 1e-12, 1e-14, max_steps=max_steps, **kw)
        monkeypatch.delenv("GLIDE_KERNELS")
        assert list(a.status) == list(b.status) and np.array_equal(a.steps, b.steps)
        assert np.array_equal(a.t_end, b.t_end)
        for x, y in ((a.t, b.t), (a.y, b.y), (a.f, b.f)):
            assert all(np.array_equal(p, q) for p, q in zip(x, y))
        seen |= set(a.status)
    assert {dop853.MARGIN, dop853.Stop.STEP_LIMIT} <= seen, seen  # copies that end differently were compared


def _spy(calls, fn):
    def wrapped(*args, **kwargs):
        out = fn(*args, **kwargs)
        calls.append(out is not None)
        return out
    return wrapped


def _path_deviation(a, b, system, mode, pitch, kw):
    """The largest difference of a's accepted states from b's solution at the same times, b's taken by a fresh
    DOP853 step from its accepted step before each time (the integrator's own interpolation, at its accuracy);
    and the same difference normal to b's path (its geometric distance, without a shift along the path)."""
    from glidecore.integrate import dop853

    n = len(a.t)
    pitch = pitch if mode == 0 else np.broadcast_to(np.asarray(pitch, float), (n,))
    fun, _, indexed = dop853._glide_functions(system, mode, pitch, kw.get("box"), kw.get("targets"),
                                              kw.get("capture", 0.0))
    along = normal = 0.0
    for k in range(n):
        inside = a.t[k] <= b.t[k][-1]
        i = np.clip(np.searchsorted(b.t[k], a.t[k][inside], side="right") - 1, 0, b.t[k].size - 1)
        f = (lambda y, k=k: fun(y, np.full(y.shape[1], k))) if indexed else fun
        y, fy, _ = dop853.step(f, b.y[k][:, i], b.f[k][:, i], a.t[k][inside] - b.t[k][i])
        d = a.y[k][:2, inside] - y[:2]
        speed = np.hypot(fy[0], fy[1])
        along = max(along, float(np.max(np.abs(d))))
        normal = max(normal, float(np.max(np.abs(d[0] * fy[1] - d[1] * fy[0]) / np.where(speed > 0, speed, 1.0))))
    return along, normal


def _both_ways(monkeypatch, fn):
    """fn() with the kernels (checking that the DOP853 kernel ran) and with GLIDE_KERNELS=0."""
    calls = []
    monkeypatch.setattr(kernels, "dop853_glides", _spy(calls, kernels.dop853_glides))
    on = fn()
    assert calls and all(calls), calls
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    off = fn()
    monkeypatch.delenv("GLIDE_KERNELS")
    return on, off


@needs_cc
@pytest.mark.parametrize("mode", [0, 1, 2])
@pytest.mark.parametrize("sid", ["snake", "squirrel", "sugar_glider", "kinematic_squirrel", "constant"])
def test_the_dop853_kernel_gives_the_numpy_loops_glides(sid, mode, monkeypatch):
    """The kernel (tables, C sums) against the numpy loop (the fitted spline, BLAS sums) at rtol 1e-12, every
    layout: the same statuses, the total steps within 3 %; states along the paths and the ends within 1e-8; end
    times within 1e-6.

    Why these tolerances: the step sequence is a rounding-sensitive path. On a first step the error estimate
    cancels to ~1e-15 and rounding changes it by 1e-7 relative, so the steps differ from there on (up to 12 of
    146 on the snake). Two step sequences each carry the integrator's error: measured against RK45 at rtol 1e-13
    that is up to 4e-9 on the snake at 0.05 rad (where paths cross the splines' C2 knots, see
    integrate/dop853.py; the kernel's 2.6e-9, the numpy loop's 4.1e-9), above the 1e-9 the module states; hence
    1e-8 along the paths (measured 4.1e-9; squirrel, sugar glider, kinematic squirrel 2e-10 or less). An end on
    an edge moves along the edge by the path's difference times the ratio of the speeds along and across it
    (snake, vx = 1.25 crossed at 0.66 while vz runs at 2.9: 5.9e-9 measured; 1.8e-10 in the VPD's layout). An end
    time is the path's difference over the speed at which the margin crosses zero, small where a glide grazes an
    edge (snake: 0.03 rad per unit time, 7e-8 measured)."""
    from glidecore import ConstantCoefficients
    from glidecore.integrate import dop853

    if sid == "constant":
        from glidecore.runtime.system import GlideSystem

        _, v0, pitch, kw = _glide_problem("snake", mode)
        system = GlideSystem(ConstantCoefficients(0.8, 0.3))  # tables, with an unbounded data range
    else:
        system, v0, pitch, kw = _glide_problem(sid, mode)
    a, b = _both_ways(monkeypatch, lambda: dop853.solve_glides(system, v0, pitch, 30.0, 1e-12, 1e-14, **kw))
    assert list(a.status) == list(b.status)
    assert abs(int(a.steps.sum()) - int(b.steps.sum())) <= 0.03 * b.steps.sum() + 5
    ends = max(float(np.max(np.abs(p[:2, -1] - q[:2, -1]))) for p, q in zip(a.y, b.y))
    assert ends < 1e-8
    assert np.max(np.abs(a.t_end - b.t_end)) < 1e-6
    assert _path_deviation(a, b, system, mode, pitch, kw)[0] < 1e-8
    assert dop853.MARGIN in set(a.status)


@pytest.mark.parametrize("kind", ["no tables", "physical units", "no compiler"])
def test_glides_the_kernel_cannot_take_run_the_numpy_loop(kind, monkeypatch, tmp_path):
    """A model without a piecewise-polynomial form, a system in physical units, a machine without a compiler: the
    numpy loop, with the same numbers as GLIDE_KERNELS=0 (bit for bit)."""
    from glidecore.aero.transform import TransformedCoefficients
    from glidecore.analysis.vpd import BOX
    from glidecore.integrate import dop853

    c = coefficients_of("snake")
    v0 = np.array([[0.3, 0.8, 1.2], [-0.05, -0.4, -0.9]])
    if kind == "no tables":
        system = GlideSystem(TransformedCoefficients(c, cl_scale=1.1))
        assert kernels.tables_of(system.coefficients) is None
    elif kind == "physical units":
        system = GlideSystem(c, "physical", Scales.from_mass_area(0.2, 0.15, 0.03, 1.2, 9.81))
        v0 = v0 * 9.0
    else:
        system = GlideSystem(c)
        monkeypatch.setenv("CC", "")
        monkeypatch.setenv("PATH", str(tmp_path))  # no cc, no gcc
    box = None if kind == "physical units" else BOX
    calls = []
    monkeypatch.setattr(kernels, "dop853_glides", _spy(calls, kernels.dop853_glides))
    a = dop853.solve_glides(system, v0, 0.05, 5.0, 1e-12, 1e-14, box=box)
    assert not any(calls)
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    b = dop853.solve_glides(system, v0, 0.05, 5.0, 1e-12, 1e-14, box=box)
    assert list(a.status) == list(b.status) and all(np.array_equal(p, q) for p, q in zip(a.y, b.y))


@needs_cc
def test_the_dop853_kernels_buffer_is_reused_across_calls(monkeypatch):
    """With no room beyond one copy's worst case, every call integrates one copy: the same results as one call
    for all (the buffer bounds the memory, not the answer)."""
    from glidecore.integrate import dop853

    system, v0, pitch, kw = _glide_problem("snake", 2)
    a = dop853.solve_glides(system, v0, pitch, 30.0, 1e-12, 1e-14, max_steps=500, **kw)
    calls = []
    lib = kernels.library(kernels.tables_of(system.coefficients))
    real = lib.glide_dop853_glides

    class Counting:  # the library's function, counted
        def __getattr__(self, name):
            return getattr(lib, name)

        def glide_dop853_glides(self, *args):
            calls.append(args[1])
            return real(*args)

    monkeypatch.setattr(kernels, "DOP853_ROWS", 0)
    monkeypatch.setattr(kernels, "library", lambda tables: Counting())
    b = dop853.solve_glides(system, v0, pitch, 30.0, 1e-12, 1e-14, max_steps=500, **kw)
    assert calls == list(range(v0.shape[1]))  # one copy per call
    assert list(a.status) == list(b.status) and np.array_equal(a.steps, b.steps)
    assert all(np.array_equal(p, q) for p, q in zip(a.y, b.y)) and all(np.array_equal(p, q) for p, q in zip(a.f, b.f))


@needs_cc
def test_the_dop853_kernel_refuses_bad_input_before_c_sees_it():
    """Shapes, dtypes and values are checked in Python (a crash in C is never an answer); what C cannot hold (a
    step count beyond a C int) and a data range other than the tables' go to the numpy loop (None)."""
    from glidecore.analysis.vpd import BOX

    c = coefficients_of("snake")
    rng = c.alpha_range
    y0 = np.array([[0.5, 1.0], [-0.2, -0.5]])
    th = np.array([0.05, 0.05])
    good = dict(box=BOX)

    def run(mode=0, y=y0, pitch=th, t_end=10.0, rtol=1e-12, atol=1e-14, max_steps=1000, alpha_range=rng, **kw):
        return kernels.dop853_glides(c, alpha_range, mode, y, pitch, t_end, rtol, atol, max_steps, **{**good, **kw})

    assert run() is not None
    for bad in (dict(y=y0[:, :, None]), dict(y=np.vstack([y0, y0])), dict(y=y0.astype(complex)), dict(y=np.array([["a", "b"]] * 2)),
                dict(y=np.where(np.eye(2, dtype=bool), np.nan, y0)), dict(y=y0 * np.inf),
                dict(pitch=np.array([0.05, np.nan])), dict(pitch=np.zeros(3)), dict(mode=1), dict(mode=3),
                dict(mode=1, y=np.vstack([y0, [0.0, 0.1]]), pitch=np.array([0.0, 0.2])),
                dict(t_end=-1.0), dict(t_end=np.inf), dict(rtol=0.0), dict(atol=np.nan), dict(max_steps=-1),
                dict(max_steps=2.5), dict(box=(0.0, 1.0, -1.0)), dict(box=(0.0, np.nan, -1.0, 0.0)),
                dict(targets=np.zeros((3, 1, 2))), dict(targets=np.full((2, 1, 2), np.nan)),
                dict(targets=np.zeros((2, 2))), dict(capture=np.nan)):
        with pytest.raises(ValueError):
            run(**bad)
    assert run(max_steps=2**31) is None  # beyond a C int: the numpy loop
    assert run(alpha_range=(rng[0], rng[1] + 1e-9)) is None  # not the tables' range: the numpy loop
    assert run(targets=np.full((2, 1, 2), np.inf)) is not None  # +inf pads are targets never reached


@needs_cc
@pytest.mark.parametrize("sid", ["snake", "squirrel", "sugar_glider", "kinematic_squirrel", "constant"])
def test_a_velocity_polar_diagram_is_the_same_with_and_without_the_dop853_kernel(sid, monkeypatch):
    """A VPD's as_dict with the kernel and with the numpy loop: everything not integrated by DOP853 identical; the
    same trajectories and manifold branches (also as the terminal velocity manifold) with the same statuses,
    launches and ends (to 1e-8, measured 1.8e-10 for the trajectories and 4.2e-9 for the snake's manifold
    branches, which start 1e-6 from their saddle; end times to 1e-6; see the test above for why). The drawn
    points between are not compared one by one: they are cubic Hermite points between each run's own steps,
    which differ."""
    import glidecore

    a, b = _both_ways(monkeypatch, lambda: glidecore.velocity_polar_diagram(sid, 0.05, orbits=False,
                                                                            trial=False).as_dict())
    drawn = ("trajectories", "trajectory_ends", "manifolds", "terminal")
    assert {k: v for k, v in a.items() if k not in drawn} == {k: v for k, v in b.items() if k not in drawn}
    assert [e["status"] for e in a["trajectory_ends"]] == [e["status"] for e in b["trajectory_ends"]]
    assert max(abs(p["t"] - q["t"]) for p, q in zip(a["trajectory_ends"], b["trajectory_ends"])) < 1e-6

    def same_curves(p, q, tol):
        assert len(p) == len(q)
        for x, y in zip(p, q):
            assert x[0] == y[0] and np.max(np.abs(np.subtract(x[-1], y[-1]))) < tol

    same_curves(a["trajectories"], b["trajectories"], 1e-8)
    same_curves(a["terminal"], b["terminal"], 1e-8)
    assert len(a["manifolds"]) == len(b["manifolds"])
    for p, q in zip(a["manifolds"], b["manifolds"]):
        assert {k: v for k, v in p.items() if k not in ("stable", "unstable")} == \
               {k: v for k, v in q.items() if k not in ("stable", "unstable")}
        same_curves(p["stable"], q["stable"], 1e-8)
        same_curves(p["unstable"], q["unstable"], 1e-8)
    if sid == "snake":
        assert a["manifolds"] and len({e["status"] for e in a["trajectory_ends"]}) >= 2


def _caller_both_ways(monkeypatch, fn):
    """fn() both ways (:func:`_both_ways`), and the solve_glides problem it integrated, both ways."""
    from glidecore.integrate import dop853

    asked = []
    real = dop853.solve_glides

    def spy(*args, **kwargs):
        asked.append((args, kwargs))
        return real(*args, **kwargs)

    monkeypatch.setattr(dop853, "solve_glides", spy)
    on, off = _both_ways(monkeypatch, fn)
    (args, kw), _ = asked
    system, pitch = args[0], args[2]
    sol_on, sol_off = _both_ways(monkeypatch, lambda: real(*args, **kw))
    mode = 2 if kw.get("direction") is not None else (1 if np.ndim(pitch) else 0)
    return on, off, (sol_on, sol_off, system, mode, pitch, kw)


@needs_cc
@pytest.mark.parametrize("sid", ["snake", "squirrel"])
def test_manifold_branches_are_the_same_with_and_without_the_dop853_kernel(sid, monkeypatch):
    """All branches of several pitches integrated together: the same ``end`` of every branch, word for word, and
    the same curves: within 1e-8 normal to the path (measured 4.2e-9 on the snake; the numpy loop with its starts
    changed by 1e-15 relative moves 4.5e-9), the ends within 1e-8. Along the path a branch is not compared point
    by point in time: it leaves its saddle from 1e-6 away, and a difference there becomes a shift in time along
    it (up to 7e-8)."""
    import math

    from glidecore.analysis.manifolds import saddle_manifolds_at_pitches
    from glidecore.analysis.vpd import BOX

    rad = [math.radians(p) for p in (-1.0, 2.0, 5.0, 8.0)]
    a, b, (sa, sb, *problem) = _caller_both_ways(monkeypatch, lambda: saddle_manifolds_at_pitches(sid, rad, BOX))
    branches = [(x, y) for p, q in zip(a, b) for s, r in zip(p, q) for x, y in zip(s.unstable + s.stable,
                                                                                   r.unstable + r.stable)]
    assert branches and [x.end for x, _ in branches] == [y.end for _, y in branches]
    ends = {x.end.split(" at ")[0] for x, _ in branches}
    assert len(ends) >= 2, ends
    for x, y in branches:
        assert x.vx[0] == y.vx[0] and x.vz[0] == y.vz[0]
        assert abs(x.vx[-1] - y.vx[-1]) < 1e-8 and abs(x.vz[-1] - y.vz[-1]) < 1e-8
    assert list(sa.status) == list(sb.status)
    assert _path_deviation(sa, sb, *problem)[1] < 1e-8


@needs_cc
@pytest.mark.parametrize("sid", ["snake", "squirrel"])
def test_slider_frames_are_the_same_with_and_without_the_dop853_kernel(sid, monkeypatch):
    """The slider's frames (rtol 1e-9, pitch riding along): the same paths per frame, launched from the same
    points, ending and running within 1e-4 of each other, a thirtieth of a pixel (the box's 1.25 over 400
    pixels). At rtol 1e-9 the integrator's own error where a path crosses a knot is ~1e-5: the snake's ends
    differ by 2.7e-6, its paths by 1.7e-5 (the numpy loop with its launches changed by 1e-15 relative: 1.9e-5)."""
    import math

    from glidecore.analysis.vpd import BOX
    from glidecore.report.slider import _frame_paths

    rad = [math.radians(p) for p in (-2.0, 0.0, 3.0, 6.5, 10.0)]
    a, b, (sa, sb, *problem) = _caller_both_ways(monkeypatch, lambda: _frame_paths(coefficients_of(sid), rad, BOX))
    assert [len(f) for f in a] == [len(f) for f in b] and sum(len(f) for f in a) > 20
    for fa, fb in zip(a, b):
        for (x, z), (u, w) in zip(fa, fb):
            assert x[0] == u[0] and z[0] == w[0]
            assert abs(x[-1] - u[-1]) < 1e-4 and abs(z[-1] - w[-1]) < 1e-4
    assert list(sa.status) == list(sb.status)
    assert _path_deviation(sa, sb, *problem)[0] < 1e-4
