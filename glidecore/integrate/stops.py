"""Why an integration stops: one vocabulary for every integrator of glide, and the stop conditions built once.

:class:`Stop` names every reason a glide (or a path, a branch, a trajectory of an ensemble) ends. The stop
conditions are built here from a :class:`~glidecore.runtime.system.GlideSystem`, in two forms:

* :class:`StopEvent` for one trajectory integrated by ``scipy.integrate.solve_ivp``
  (:func:`glidecore.integrate.one.solve_one`): a function g(t, y) that is >= 0 while the glide goes on, with
  the :class:`Stop` it stands for;
* margins for many trajectories at once (:func:`velocity_margin`, :func:`box_margin`): a function of the
  (d, m) state array, >= 0 inside; the vectorised integrators stop a copy where it becomes negative.

All margins are in rescaled velocity or in radians of angle of attack (the data range), as stated.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


class Stop(enum.StrEnum):
    """Why an integration ended. Each member is its own string (``Stop.GROUND == "ground"``), so results
    compare and print as plain words and go into JSON unchanged.

    Attributes
    ----------
    TIME_LIMIT : str
        ``'time_limit'``: the time limit t_max (rescaled, or s) was reached.
    DATA_RANGE : str
        ``'alpha_range'``: the angle of attack left the data range of the coefficients.
    GROUND : str
        ``'ground'``: z reached 0 (a glide launched from a height).
    BOX : str
        ``'velocity_box'``: the velocity left the box (of a velocity polar diagram).
    CAPTURED : str
        ``'captured'``: the glide came within the capture distance of a target (a stable equilibrium).
    STEP_LIMIT : str
        ``'step_limit'``: the integrator took its largest number of steps (or its step fell below the
        rounding of t).
    DIVERGED : str
        ``'diverged'``: a guard against a meaningless trajectory fired (a Newton iterate of the orbit
        solver straying far).
    """

    #: the time limit (t_max) was reached
    TIME_LIMIT = "time_limit"
    #: the angle of attack left the data range of the coefficients
    DATA_RANGE = "alpha_range"
    #: z reached 0 (a glide launched from a height)
    GROUND = "ground"
    #: the velocity left the box (of a velocity polar diagram)
    BOX = "velocity_box"
    #: the glide came within the capture distance of a target (a stable equilibrium)
    CAPTURED = "captured"
    #: the integrator took its largest number of steps (or its step fell below the rounding of t)
    STEP_LIMIT = "step_limit"
    #: a guard against a meaningless trajectory fired (a Newton iterate of the orbit solver straying far)
    DIVERGED = "diverged"


def stop_array(n: int, stop: Stop = Stop.TIME_LIMIT) -> np.ndarray:
    """An object array of ``n`` copies of ``stop`` (``np.full`` would turn the members into plain strings)."""
    out = np.empty(n, dtype=object)
    out.fill(Stop(stop))
    return out


#: each stop in words
STOP_REASONS = {
    Stop.DATA_RANGE: "the angle of attack left the valid range of the coefficient data",
    Stop.GROUND: "the glider reached the ground (z = 0)",
    Stop.BOX: "the velocity left the box",
    Stop.TIME_LIMIT: "the time limit was reached",
    Stop.STEP_LIMIT: "the step limit was reached (raise max_steps / --max-steps, or lower t_max)",
    Stop.CAPTURED: "the glide reached a target",
    Stop.DIVERGED: "the trajectory strayed far outside the data range",
}

#: a copy that stopped on a combined margin is on the data-range edge when its range margin is at most this (rad)
ON_EDGE = 1e-12


@dataclass(frozen=True)
class StopEvent:
    """A stop condition of one trajectory: ``fun(t, y)`` >= 0 while it goes on; the integration ends where
    it crosses zero in ``direction`` (-1: from positive to negative). ``target`` is the index of the target
    of a :attr:`Stop.CAPTURED` event (-1 otherwise)."""

    stop: Stop
    fun: Callable = field(repr=False)
    direction: float = -1.0
    target: int = -1

    def for_solve_ivp(self) -> Callable:
        """The event function in solve_ivp's form (``terminal`` and ``direction`` set)."""
        fn = self.fun

        def event(t, y):
            return fn(t, y)

        event.terminal = True
        event.direction = self.direction
        return event


def data_range_event(system, pitch_at, velocity: tuple = (2, 3)) -> list[StopEvent]:
    """The angle of attack leaves the data range: [StopEvent] (none when the range is unbounded).

    ``pitch_at(t)`` gives the pitch (rad); ``velocity`` the indices of (vx, vz) in the state."""
    if not np.any(np.isfinite(system.alpha_range)):
        return []
    i, j = velocity
    return [StopEvent(Stop.DATA_RANGE, lambda t, y: system.range_margin(y[i], y[j], pitch_at(t)))]


def ground_event(system) -> list[StopEvent]:
    """z reaches 0 (state (x, z, vx, vz))."""
    return [StopEvent(Stop.GROUND, lambda t, y: system.ground_margin(y))]


def box_events(box, velocity: tuple = (2, 3)) -> list[StopEvent]:
    """The velocity leaves ``box`` = ((vx_lo, vx_hi), (vz_lo, vz_hi)): one event per edge."""
    (vxl, vxh), (vzl, vzh) = box
    i, j = velocity
    return [StopEvent(Stop.BOX, lambda t, y: y[i] - vxl), StopEvent(Stop.BOX, lambda t, y: vxh - y[i]),
            StopEvent(Stop.BOX, lambda t, y: y[j] - vzl), StopEvent(Stop.BOX, lambda t, y: vzh - y[j])]


def capture_events(targets, capture: float, velocity: tuple = (0, 1)) -> list[StopEvent]:
    """The velocity comes within ``capture`` (rescaled) of a target (objects with ``vx``, ``vz``)."""
    i, j = velocity
    return [StopEvent(Stop.CAPTURED, lambda t, y, a=a: np.hypot(y[i] - a.vx, y[j] - a.vz) - capture, target=k)
            for k, a in enumerate(targets)]


def box_margin(vx, vz, box):
    """Distance (rescaled velocity) to the nearest edge of ``box`` = (vx_min, vx_max, vz_min, vz_max):
    positive inside, negative outside."""
    return np.minimum(np.minimum(vx - box[0], box[1] - vx), np.minimum(vz - box[2], box[3] - vz))


def velocity_margin(system, pitch, box=None) -> Callable:
    """The margin of a velocity state (vx, vz, ...) as (d, m) arrays: the data range's (rad) at ``pitch`` (a
    number, or None when the pitch rides along as the third component), and the box's when given."""

    def margin(y):
        m = system.range_margin(y[0], y[1], y[2] if pitch is None else pitch)
        return m if box is None else np.minimum(m, box_margin(y[0], y[1], box))

    return margin


def margin_stop(system, vx, vz, pitch) -> Stop:
    """Which edge a copy stopped on by a combined margin ended at: the data range when its angle of attack is
    on the edge (or undefined), else the box."""
    m = system.range_margin(vx, vz, pitch)
    return Stop.DATA_RANGE if m <= ON_EDGE or not np.isfinite(m) else Stop.BOX
