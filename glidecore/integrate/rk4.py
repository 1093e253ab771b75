"""Fixed-step classical Runge-Kutta (RK4) on an ensemble of glides: the basins' integrator."""

from __future__ import annotations

import numpy as np

from .. import kernels
from . import backend
from .stops import Stop


def ensemble(system, theta, vx, vz, steps, h, out_idx, tg, capture, X, Z, status, target, stop, bar):
    """Classical RK4 on many trajectories of eq 2.5-2.6 at once, ``steps`` steps of ``h`` (rescaled time).

    Each trajectory has its pitch ``theta`` (rad) and targets ``tg`` (m, k, 2; NaN pads a shorter list). A
    trajectory is frozen where its angle of attack leaves the data range (:attr:`Stop.DATA_RANGE`) or where it
    comes within ``capture`` of a target (:attr:`Stop.CAPTURED`, ``target`` its index); the others end at the
    last step with the status they came in with (:attr:`Stop.TIME_LIMIT`). ``vx``, ``vz`` (the states),
    ``X``, ``Z`` (the states at the output steps ``out_idx``), ``status``, ``target`` and ``stop`` (the time
    it stopped) are updated in place; ``bar`` is a tqdm bar advanced by the steps. The same loop runs in C
    (:func:`glidecore.kernels.rk4_ensemble`, glide by glide) where :mod:`~glidecore.integrate.backend` allows it.
    """
    def compiled():
        done = kernels.rk4_ensemble(system.coefficients, theta, vx, vz, steps, h, out_idx, tg, capture, X, Z)
        if done is None:
            return None
        code, tgt, when = done
        for c, stop_ in ((1, Stop.DATA_RANGE), (2, Stop.CAPTURED)):
            status[code == c] = stop_
        target[code == 2] = tgt[code == 2]
        stop[code != 0] = when[code != 0]
        bar.update(steps)
        return True

    backend.run(system, compiled, lambda: _python(system, theta, vx, vz, steps, h, out_idx, tg, capture, X, Z,
                                                  status, target, stop, bar))


def _python(system, theta, vx, vz, steps, h, out_idx, tg, capture, X, Z, status, target, stop, bar):
    """:func:`ensemble`'s loop in numpy, all running trajectories together."""
    active = np.ones(vx.size, bool)
    pitch = theta

    def f(x, z, i):
        return system.accelerations(x, z, theta[i], outside="extend")

    def check(step):
        bad = active & (system.range_margin(vx, vz, pitch) < 0.0)
        status[bad] = Stop.DATA_RANGE
        stop[bad] = step * h
        active[bad] = False
        for j in range(tg.shape[1]):
            with np.errstate(invalid="ignore"):  # NaN pads a launch's shorter list of targets
                hit = active & (np.hypot(vx - tg[:, j, 0], vz - tg[:, j, 1]) < capture)
            status[hit] = Stop.CAPTURED
            target[hit] = j
            stop[hit] = step * h
            active[hit] = False

    check(0)
    k_out = 0
    for step in range(steps + 1):
        if k_out < out_idx.size and out_idx[k_out] == step:
            keep = active | (stop == step * h)
            X[k_out, keep] = vx[keep]
            Z[k_out, keep] = vz[keep]
            k_out += 1
        if step == steps or not active.any():
            bar.update(steps - step)
            break
        i = np.flatnonzero(active)
        x, z = vx[i], vz[i]
        k1 = f(x, z, i)
        k2 = f(x + 0.5 * h * k1[0], z + 0.5 * h * k1[1], i)
        k3 = f(x + 0.5 * h * k2[0], z + 0.5 * h * k2[1], i)
        k4 = f(x + h * k3[0], z + h * k3[1], i)
        vx[i] = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        vz[i] = z + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        check(step + 1)
        bar.update(1)
