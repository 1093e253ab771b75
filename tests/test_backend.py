"""The one switch between the compiled kernels and the Python loops (glidecore/integrate/backend.py), and the
orbit flow's variational system (glidecore/integrate/variational.py) against finite differences of its flow."""

import numpy as np
import pytest

from glidecore import kernels
from glidecore.aero.tabulate import tables_from_model
from glidecore.integrate import backend
from glidecore.integrate.stops import Stop
from glidecore.integrate.variational import solve_variational, variational_end
from glidecore.runtime.system import GlideSystem
from glidecore.scaling import Scales
from glidecore.species import coefficients_of, system_of

needs_cc = pytest.mark.skipif(not kernels.enabled(), reason="no C compiler: the compiled kernels are not built")


def _run(system, taken=True, **kw):
    """backend.run with a kernel that records its call and returns "C" (None when not ``taken``)."""
    calls = []

    def kernel():
        calls.append(1)
        return "C" if taken else None

    return backend.run(system, kernel, lambda: "Python", **kw), len(calls)


def test_kernels_off_run_the_python_loop_without_asking_the_kernel(monkeypatch):
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    assert not backend.allowed()
    assert _run(system_of("snake")) == ("Python", 0)


@needs_cc
def test_the_kernel_runs_where_it_may_and_the_python_loop_where_it_declines():
    snake = system_of("snake")
    assert backend.compiled(snake)
    assert _run(snake) == ("C", 1)
    assert _run(snake, taken=False) == ("Python", 1)  # the kernel declined (returned None): the Python loop


@needs_cc
def test_units_and_exact_tables_decide_before_the_kernel_is_asked():
    c = coefficients_of("snake")
    physical = GlideSystem(c, "physical", Scales.from_mass_area(0.2, 0.15, 0.03, 1.2, 9.81))
    assert _run(physical) == ("Python", 0)  # the kernel integrates eq 2.5-2.6 only
    assert _run(physical, units=("physical", "rescaled")) == ("C", 1)
    assert _run(GlideSystem(c), exact=True) == ("Python", 0)  # a fitted spline, not tables: not bit for bit
    assert _run(GlideSystem(tables_from_model(c)), exact=True) == ("C", 1)


@pytest.mark.parametrize("sid", ["sugar_glider", "kinematic_squirrel"])
def test_the_variational_flow_is_the_derivative_of_the_flow(sid, monkeypatch):
    """Phi(T) and w(T) of the Python path against central differences of the state flow in x0 and in the pitch
    (rad), steps 1e-6: equal to 1e-7 (the quotients' own error is their truncation, h^2 times a third derivative of
    ~3e3: measured 3.3e-3, 3.3e-5, 3.3e-7, 3.7e-9 for steps 1e-3 to 1e-6, the same at rtol 1e-13)."""
    from glidecore.analysis.orbits import ABANDON_MARGIN, SPEED_RANGE, _start, orbit_branches

    system = system_of(sid)
    o = orbit_branches(system)[0].orbits[0]  # (a start only: found with the kernels where there are some)
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    pitch, x0, T = o.pitch, np.asarray(o.x0, float), 0.6 * o.period
    args = (1e-11, 1e-13, ABANDON_MARGIN, SPEED_RANGE)

    def end(x, th):
        one = solve_variational(system, th, _start(x), T, *args)
        assert one.stop is Stop.TIME_LIMIT
        return one.sol.y[:, -1]

    y = end(x0, pitch)
    Phi, w = y[2:6].reshape(2, 2), y[6:8]
    h = 1e-6
    fd = np.column_stack([(end(x0 + h * e, pitch)[:2] - end(x0 - h * e, pitch)[:2]) / (2 * h) for e in np.eye(2)])
    assert np.max(np.abs(Phi - fd)) < 1e-7 * max(1.0, np.max(np.abs(Phi))), np.max(np.abs(Phi - fd))
    k = 1e-6
    fd_w = (end(x0, pitch + k)[:2] - end(x0, pitch - k)[:2]) / (2 * k)
    assert np.max(np.abs(w - fd_w)) < 1e-7 * max(1.0, np.max(np.abs(w))), np.max(np.abs(w - fd_w))
    # and the last state that the shooting's Newton takes is that flow's (the Python path keeps the dense solution)
    last, reached, why, sol = variational_end(system, pitch, _start(x0), T, *args)
    assert reached and why == "" and np.array_equal(last, y) and sol is not None


def test_a_stray_flow_says_why_on_the_python_path(monkeypatch):
    """Launched at thirty times an orbit's section speed, past the top speed: not reached, with solve_ivp's
    message, the same rule the compiled flow applies (tests/test_kernels.py)."""
    from glidecore.analysis.orbits import ABANDON_MARGIN, SPEED_RANGE, _start, orbit_branches

    system = system_of("sugar_glider")
    o = orbit_branches(system)[0].orbits[0]
    monkeypatch.setenv("GLIDE_KERNELS", "0")
    y, reached, why, sol = variational_end(system, o.pitch, _start(30 * np.asarray(o.x0)), 10 * o.period, 1e-11,
                                           1e-13, ABANDON_MARGIN, SPEED_RANGE)
    assert not reached and "termination event" in why and np.all(np.isfinite(y))
    assert np.hypot(y[0], y[1]) == pytest.approx(SPEED_RANGE[1], rel=1e-6)  # it stopped where it fell below it
