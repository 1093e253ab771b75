"""Convergence artefacts of a computed polar: jumps and gaps.

A solver's polar (XFOIL, XFLR5, NeuralFoil) has no measurement noise, but its points can jump where the
solution changes (a laminar bubble bursts, a run converges to another solution) and it can miss points
where the solver did not converge. :func:`find_jumps` finds both in one polar:

jump
    a point off its neighbours' trend by more than :data:`JUMP_FACTOR` times their scatter: the trend is the
    quadratic through the two points on each side (least squares, the point itself left out), the scatter
    1.4826 times the median absolute deviation of every interior point from its own neighbours' trend (a
    smooth polar gives small deviations everywhere, a jump one large one), floored at :data:`FLOOR` of the
    curve's range so that a polar without any scatter does not flag its rounding; and the change from the
    point to one of its neighbours is more than :data:`STEP_RATIO` times the changes of the intervals next
    to it (an isolated change, not a curve that bends). At a coarse spacing a stall sharper than the
    spacing looks the same: the text says so;
gap
    a spacing of the angles more than :data:`GAP_FACTOR` times the median spacing (points the solver did not
    return).

Angles in degrees (the points as read).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: a point this many times the scatter off its neighbours' trend is a jump
JUMP_FACTOR = 10.0
#: ... and the change to a neighbour is this many times the changes next to it (not a curve bending)
STEP_RATIO = 3.0
#: the scatter is at least this fraction of the curve's range
FLOOR = 2e-3
#: a spacing this many times the median spacing is a gap
GAP_FACTOR = 2.5


@dataclass(frozen=True)
class Jump:
    """A jump (at one point) or a gap (from ``alpha_deg`` to ``alpha_end_deg``) of one curve."""

    curve: str  # 'lift' or 'drag' ('both' for a gap of a table)
    kind: str  # 'jump' or 'gap'
    alpha_deg: float
    alpha_end_deg: float
    size: float  # a jump: its distance from the trend in units of the scatter; a gap: its width in spacings

    def text(self) -> str:
        if self.kind == "gap":
            return (f"no {self.curve} points from {self.alpha_deg:.4g} to {self.alpha_end_deg:.4g} deg "
                    f"({self.size:.1f} spacings)")
        return f"{self.curve} at {self.alpha_deg:.4g} deg ({self.size:.0f} times the scatter off its neighbours' trend)"

    def as_dict(self) -> dict:
        return {"curve": self.curve, "kind": self.kind, "alpha_deg": self.alpha_deg,
                "alpha_end_deg": self.alpha_end_deg, "size": self.size, "text": self.text()}


def trend_deviations(alpha, values) -> np.ndarray:
    """Each interior point's deviation from the least-squares quadratic through its two neighbours on each
    side (NaN for the two points at each end)."""
    a, y = np.asarray(alpha, float), np.asarray(values, float)
    out = np.full(a.size, np.nan)
    for i in range(2, a.size - 2):
        idx = [i - 2, i - 1, i + 1, i + 2]
        x = a[idx] - a[i]
        c = np.polyfit(x, y[idx], 2)
        out[i] = y[i] - c[-1]
    return out


def _curve_jumps(name, alpha, values) -> list[Jump]:
    a, y = np.asarray(alpha, float), np.asarray(values, float)
    out = []
    if a.size >= 7:
        d = trend_deviations(a, y)
        inner = np.isfinite(d)
        scatter = max(1.4826 * float(np.median(np.abs(d[inner]))), FLOOR * float(np.ptp(y)))
        step = np.diff(y)
        floor = FLOOR * float(np.ptp(y))
        # the change of one interval against the mean of the intervals on its sides, in units of how much
        # those two differ (a curve that bends changes them smoothly; a jump changes one interval alone)
        isolated = np.zeros(a.size, bool)
        for k in range(1, step.size - 1):
            off = abs(step[k] - 0.5 * (step[k - 1] + step[k + 1]))
            if off > STEP_RATIO * (0.5 * abs(step[k + 1] - step[k - 1]) + floor):
                isolated[k] = isolated[k + 1] = True  # the points at both ends of the interval
        for i in range(1, step.size):  # a lone point off the curve: the two intervals at it change oppositely
            if i + 1 < step.size and i - 2 >= 0:
                off = abs(step[i - 1] - step[i]) / 2
                if off > STEP_RATIO * (0.5 * abs(step[i + 1] - step[i - 2]) + floor):
                    isolated[i] = True
        big = np.flatnonzero(inner & (np.abs(d) > JUMP_FACTOR * scatter) & isolated)
        out += [Jump(name, "jump", float(a[i]), float(a[i]), float(abs(d[i]) / scatter)) for i in big]
    return out


def _gaps(name, alpha) -> list[Jump]:
    a = np.asarray(alpha, float)
    if a.size < 4:
        return []
    h = np.diff(a)
    med = float(np.median(h))
    return [Jump(name, "gap", float(a[i]), float(a[i + 1]), float(h[i] / med))
            for i in np.flatnonzero(h > GAP_FACTOR * med)]


def find_jumps(lift_alpha, lift, drag_alpha, drag) -> list[Jump]:
    """The jumps of the lift and drag points and the gaps of their angles (see the module docstring)."""
    out = _curve_jumps("lift", lift_alpha, lift) + _curve_jumps("drag", drag_alpha, drag)
    same = np.size(lift_alpha) == np.size(drag_alpha) and np.array_equal(lift_alpha, drag_alpha)
    out += _gaps("lift and drag", lift_alpha) if same else _gaps("lift", lift_alpha) + _gaps("drag", drag_alpha)
    return sorted(out, key=lambda j: (j.alpha_deg, j.curve))
