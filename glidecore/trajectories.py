"""Many trajectories at once: one vectorised right-hand side, fixed-step RK4 with per-trajectory stopping.

Used for launch-velocity basins and for the trajectories of velocity polar
diagrams, where thousands of glides are integrated together. Each trajectory
stops (is frozen) when its angle of attack leaves the data range, or when it
comes within ``capture`` of a stable equilibrium. With the default step
dt = 0.01 (rescaled time) the RK4 error per unit time is ~1e-9 for these
smooth fields (tested against solve_ivp at rtol 1e-11); classification near a
separatrix is as uncertain as that.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .coefficients import CoefficientModel
from .errors import ParameterError
from .model import angle_of_attack, cartesian_rhs


@dataclass
class Ensemble:
    """Result of :func:`integrate_many` (rescaled units).

    Attributes: t (output times), vx, vz (shape (n_out, n_traj); NaN after a trajectory stopped),
    stop_time (per trajectory; inf if it ran to t_max), status (per trajectory: 'running' if it reached
    t_max, 'alpha_range' if its angle of attack left the data range, 'captured' if it reached a target),
    target (index of the captured target, -1 otherwise), vx_end, vz_end (last state).
    """

    t: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    stop_time: np.ndarray
    status: np.ndarray
    target: np.ndarray
    vx_end: np.ndarray
    vz_end: np.ndarray


def integrate_many(coeffs: CoefficientModel, vx0, vz0, pitch: float, t_max: float = 30.0, dt: float = 0.01,
                   targets=(), capture: float = 1e-4, n_out: int = 301) -> Ensemble:
    """Integrate eq 2.5-2.6 from every (vx0[i], vz0[i]) at pitch ``pitch`` (rad) together.

    ``targets`` is a sequence of (vx, vz) points (stable equilibria); a trajectory within ``capture`` of
    one stops there.
    """
    vx = np.array(vx0, float).ravel()
    vz = np.array(vz0, float).ravel()
    if vx.shape != vz.shape:
        raise ParameterError(f"vx0 and vz0 must have the same size, got {vx.size} and {vz.size}")
    if not (np.all(np.isfinite(vx)) and np.all(np.isfinite(vz))):
        raise ParameterError("initial velocities must be finite")
    if np.any(np.hypot(vx, vz) == 0):
        raise ParameterError("an initial velocity is zero: the angle of attack is undefined there")
    if not (dt > 0 and t_max > 0):
        raise ParameterError(f"dt and t_max must be positive, got dt={dt}, t_max={t_max}")
    lo, hi = coeffs.alpha_range
    n = vx.size
    status = np.full(n, "running", dtype=object)
    target = np.full(n, -1)
    stop = np.full(n, np.inf)
    tg = np.array(targets, float).reshape(-1, 2)
    steps = int(np.ceil(t_max / dt))
    h = t_max / steps
    out_idx = np.unique(np.round(np.linspace(0, steps, n_out)).astype(int))
    t_out = out_idx * h
    X = np.full((out_idx.size, n), np.nan)
    Z = np.full((out_idx.size, n), np.nan)
    k_out = 0
    active = np.ones(n, bool)

    def f(x, z):
        return cartesian_rhs(x, z, pitch, coeffs, outside="extend")

    def check(step):
        a = angle_of_attack(vx, vz, pitch)
        bad = active & ((a < lo) | (a > hi))
        status[bad] = "alpha_range"
        stop[bad] = step * h
        active[bad] = False
        for j, (tx, tz) in enumerate(tg):
            hit = active & (np.hypot(vx - tx, vz - tz) < capture)
            status[hit] = "captured"
            target[hit] = j
            stop[hit] = step * h
            active[hit] = False

    check(0)
    for step in range(steps + 1):
        if k_out < out_idx.size and out_idx[k_out] == step:
            X[k_out, active | (stop == step * h)] = vx[active | (stop == step * h)]
            Z[k_out, active | (stop == step * h)] = vz[active | (stop == step * h)]
            k_out += 1
        if step == steps or not active.any():
            break
        i = np.flatnonzero(active)
        x, z = vx[i], vz[i]
        k1 = f(x, z)
        k2 = f(x + 0.5 * h * k1[0], z + 0.5 * h * k1[1])
        k3 = f(x + 0.5 * h * k2[0], z + 0.5 * h * k2[1])
        k4 = f(x + h * k3[0], z + h * k3[1])
        vx[i] = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        vz[i] = z + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        check(step + 1)
    return Ensemble(t_out, X, Z, stop, status, target, vx, vz)
