"""The glide's variational system at one pitch, integrated with DOP853: the orbit shooting's flow.

The state is 8 numbers: the velocity x = (vx, vz) of eq 2.5-2.6 (rescaled), its state-transition matrix Phi
(row by row) and w = dx/d theta, with Phi' = J Phi and w' = J w + df/d theta (J the analytic Jacobian of
:meth:`glidecore.runtime.system.GlideSystem.linearization`, CL and CD continued past the data range). A flow
strays (:attr:`~glidecore.integrate.stops.Stop.DIVERGED`) where its angle of attack goes ``margin`` past the data
range or its speed leaves ``speed_range``.

Both integrations have a compiled twin, chosen by :mod:`glidecore.integrate.backend`: the right-hand side
(:func:`glidecore.kernels.orbit_rhs`) under solve_ivp for the dense flow (:func:`solve_variational`), and the
whole flow in C (:func:`glidecore.kernels.orbit_flow`, solve_ivp's DOP853 and the same stray rule) for the last
state alone (:func:`variational_end`).
"""

from __future__ import annotations

import numpy as np

from .. import kernels
from . import backend
from .one import solve_one
from .stops import Stop, StopEvent


def variational_rhs(system, pitch: float):
    """The right-hand side (t, y) -> dy/dt of the variational system at ``pitch`` (rad): compiled on the model's
    exact tables where the backend allows it (equal to rounding), else the Python one on the model itself."""
    def python_rhs(t, y):
        f, J, f_th = system.linearization(y[0], y[1], pitch, outside="extend")
        Phi = y[2:6].reshape(2, 2)
        return np.concatenate([f, (J @ Phi).ravel(), J @ y[6:8] + f_th])

    return backend.run(system, lambda: kernels.orbit_rhs(system.coefficients, pitch), lambda: python_rhs)


def stray_margin(system, pitch: float, margin: float, speed_range):
    """The stray rule (t, y) -> min(range margin + ``margin``, v - v_min, v_max - v): negative once the flow has
    strayed (the rule the compiled flow applies too)."""
    v_min, v_max = speed_range

    def stray(t, y):
        v = np.hypot(y[0], y[1])
        return min(system.range_margin(y[0], y[1], pitch) + margin, v - v_min, v_max - v)

    return stray


def solve_variational(system, pitch: float, y0, T: float, rtol: float, atol: float, margin: float, speed_range):
    """The variational system from ``y0`` (8,) over [0, ``T``] at ``pitch`` (rad) with solve_ivp's DOP853 and dense
    output, stopping with :attr:`~glidecore.integrate.stops.Stop.DIVERGED` where :func:`stray_margin` changes
    sign. Returns the :class:`~glidecore.integrate.one.OneSolution`; raises ParameterError when the integrator
    fails."""
    return solve_one(variational_rhs(system, pitch), (0.0, T), y0, method="DOP853", rtol=rtol, atol=atol,
                     dense_output=True,
                     events=[StopEvent(Stop.DIVERGED, stray_margin(system, pitch, margin, speed_range),
                                       direction=0.0)])


def variational_end(system, pitch: float, y0, T: float, rtol: float, atol: float, margin: float, speed_range):
    """The last state of :func:`solve_variational`: by the compiled flow where the backend allows it and the
    kernel takes it, else from the dense flow.

    Returns
    -------
    y : ndarray, shape (8,)
        The last state.
    reached : bool
        Whether the flow reached ``T`` (False: it strayed, or its step collapsed).
    why : str
        Why it did not reach ``T`` (empty when it did).
    sol : OdeSolution or None
        The dense solution (the Python path), None on the compiled one.

    Raises
    ------
    ParameterError
        When solve_ivp fails (the Python path).
    """
    def compiled():
        done = kernels.orbit_flow(system.coefficients, system.alpha_range, pitch, y0, T, rtol, atol, margin,
                                  *speed_range)
        if done is None:
            return None
        y, reached, _ = done
        why = "" if reached else ("the flow strayed out of the data range or the speed range, or its step collapsed "
                                  "(compiled flow)")
        return y, reached, why, None

    def python():
        one = solve_variational(system, pitch, y0, T, rtol, atol, margin, speed_range)
        reached = one.stop is Stop.TIME_LIMIT
        return one.sol.y[:, -1], reached, "" if reached else one.sol.message, one.sol

    return backend.run(system, compiled, python)
