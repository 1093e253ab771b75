"""Dormand-Prince 8(5,3) on many copies of an autonomous system at once, each copy with its own step.

:func:`solve_many` integrates y' = f(y) from many initial states together:
every copy keeps its own time, step size and error control, exactly as
``scipy.integrate.solve_ivp(method="DOP853")`` does for one copy (the same
tableau from scipy, the same initial-step rule, error norm and step-size
factors), so a copy follows solve_ivp's step sequence to rounding. The
right-hand side is evaluated once per stage for all running copies, which
is what makes it fast: a velocity polar diagram's two hundred glides cost
about as many numpy calls as one.

A copy stops at ``t_end``, or where ``margin(y)`` (for example the distance
to the edge of a box, or to the edge of the data range) becomes negative:
the crossing is estimated on the step's cubic Hermite interpolant and then
located by the Illinois method on fresh DOP853 steps from the start of the
step that crossed, to 1e-13 of the step, so the last point is on the edge
at the integrator's accuracy, not at the end of the step.

Accuracy: the glide equations inherit the smoothness of the coefficient
splines, which are only C2 at their knots. There DOP853's error estimate
is too optimistic: at rtol 1e-10 it lets errors of up to 5e-7 through
(scipy's DOP853 alike, snake at 5 deg); at rtol 1e-12 the error stays below
1e-9 (against RK45 at rtol 1e-13), so the callers use rtol 1e-12.

Shapes: states are (d, n) arrays (d components, n copies); times, steps and
margins are (n,). ``fun`` maps a (d, m) array to a (d, m) array for any m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kernels
# the tableau (scipy's), the step-size controller and the constants of the crossing location: defined once for this
# loop and the compiled one (the kernels' glide_dop853.h is generated from that module)
from ..kernels.dop853_tableau import (A, B, C, E3, E5, EXPONENT, HERMITE_ITERATIONS, HERMITE_TOL,  # noqa: F401
                                      LOCATE_G_TOL, LOCATE_ITERATIONS, LOCATE_TOL, MAX_FACTOR, MIN_FACTOR,
                                      N_STAGES, SAFETY, TINY_STEP, WIDEN)
from . import backend
from .stops import Stop, stop_array, velocity_margin

#: the status of a copy whose margin crossed zero: the caller says which edge it was (stops.margin_stop)
MARGIN = "margin"


def _rms(x):
    """Root mean square over the components (axis 0), per copy, as scipy's ``norm``."""
    return np.sqrt(np.mean(x * x, axis=0))


def initial_step(fun, y0, f0, interval, rtol, atol):
    """scipy's ``select_initial_step`` (Hairer, Norsett & Wanner II.4) for every copy; (n,) array."""
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 > 0, d1, 1.0))
    h0 = np.minimum(h0, interval)
    f1 = fun(y0 + h0 * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    small = (d1 <= 1e-15) & (d2 <= 1e-15)
    h1 = np.where(small, np.maximum(1e-6, h0 * 1e-3),
                  (0.01 / np.maximum(np.maximum(d1, d2), 1e-300)) ** (1.0 / 8.0))
    return np.minimum(np.minimum(100 * h0, h1), interval)


def step(fun, y, f, h):
    """One DOP853 step of length ``h`` (n,) from ``y`` with f(y) = ``f``: (y_new, f_new, K)."""
    K = np.empty((N_STAGES + 1,) + y.shape)
    flat = K.reshape(N_STAGES + 1, -1)  # a view: stage combinations as matrix-vector products
    K[0] = f
    for s in range(1, N_STAGES):
        K[s] = fun(y + (A[s, :s] @ flat[:s]).reshape(y.shape) * h)
    y_new = y + h * (B @ flat[:N_STAGES]).reshape(y.shape)
    f_new = fun(y_new)
    K[N_STAGES] = f_new
    return y_new, f_new, K


def error_norm(K, h, scale):
    """scipy's DOP853 error estimate (the 5th- and 3rd-order estimates combined), per copy."""
    flat = K.reshape(K.shape[0], -1)
    err5 = (E5 @ flat).reshape(K.shape[1:]) / scale
    err3 = (E3 @ flat).reshape(K.shape[1:]) / scale
    e5, e3 = np.sum(err5 * err5, axis=0), np.sum(err3 * err3, axis=0)
    denom = e5 + 0.01 * e3
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.abs(h) * e5 / np.sqrt(denom * K.shape[1])
    return np.where(denom > 0, out, 0.0)


@dataclass
class ManySolution:
    """Result of :func:`solve_many`.

    Attributes: t, y, f (per copy: accepted times (k,), states (d, k) and derivatives (d, k), the first
    at t = 0 and the last at the copy's end), status (per copy: :attr:`Stop.TIME_LIMIT` at t_end,
    :data:`MARGIN` where the margin crossed zero, :attr:`Stop.STEP_LIMIT`), t_end (per copy), steps (accepted
    steps per copy).
    """

    t: list
    y: list
    f: list
    status: np.ndarray
    t_end: np.ndarray
    steps: np.ndarray

    #: most copies :meth:`_repr_html_` lists (the rest are counted in the caption)
    HTML_ROWS = 5

    def _repr_html_(self) -> str:
        """The copies per stop, the ranges of their end times and steps, and the first copies' ends (what
        Jupyter shows). The units are those of the right-hand side integrated (glide's callers: rescaled)."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        t_end, steps = np.asarray(self.t_end, float), np.asarray(self.steps)
        n = len(self.status)
        about = key_value_table([("copies", n, ""), ("state dimension", int(np.shape(self.y[0])[0]) if n else None, ""),
                                 ("end time min, max", [float(t_end.min()), float(t_end.max())] if n else None,
                                  "time of the system"),
                                 ("accepted steps, total", int(steps.sum()), ""),
                                 ("accepted steps min, max", [int(steps.min()), int(steps.max())] if n else None, "")])
        stops = sorted({str(s) for s in self.status})
        counts = html_table([("stopped", ""), ("copies", "")],
                            [(s, int(sum(str(x) == s for x in self.status))) for s in stops],
                            caption="how the copies ended")
        k = min(n, self.HTML_ROWS)
        first = html_table([("copy", ""), ("stopped", ""), ("t_end", ""), ("steps", ""), ("y at the end", "")],
                           [(i, str(self.status[i]), t_end[i], int(steps[i]), np.asarray(self.y[i])[:, -1])
                            for i in range(k)],
                           caption=f"the first {k} of {n} copies" if n > k else "the copies")
        return repr_block("Many solutions (DOP853, copies together; units of the system integrated)", about,
                          counts, first)


def _illinois(g, lo, hi, g_lo, g_hi, tol, iterations, g_tol=0.0):
    """Illinois iterations on a bracket [lo, hi] with g(lo) >= 0 > g(hi), per copy, until the bracket is
    narrower than ``tol`` or |g(hi)| <= ``g_tol``; ``g`` maps (s, open copies, payload) to (values,
    payload)."""
    side = np.zeros(lo.size, int)
    payload = None
    for _ in range(iterations):
        open_ = (hi - lo > tol) & (np.abs(g_hi) > g_tol)
        if not open_.any():
            break
        s = np.clip((lo * g_hi - hi * g_lo) / (g_hi - g_lo), lo, hi)
        s = np.where((s <= lo) | (s >= hi) | ~np.isfinite(s), 0.5 * (lo + hi), s)
        gs, payload = g(s, open_, payload)
        neg = open_ & (gs < 0)
        pos = open_ & ~(gs < 0)
        g_lo = np.where(neg & (side == -1), 0.5 * g_lo, np.where(pos, gs, g_lo))
        g_hi = np.where(pos & (side == 1), 0.5 * g_hi, np.where(neg, gs, g_hi))
        hi, lo = np.where(neg, s, hi), np.where(pos, s, lo)
        side = np.where(neg, -1, np.where(pos, 1, side))
    return lo, hi, payload


def _locate(fun, margin, t, y, f, h, y_end, f_end):
    """The first zero of margin along the steps from (t, y) of length h that ended outside (y_end, f_end).

    First on the step's cubic Hermite interpolant (no evaluations of ``fun``), then on a narrow bracket
    around that estimate refined with fresh DOP853 steps from (t, y) to 1e-13 of the step or until the
    margin is within 1e-14 of zero on the outside; the returned state is such a step's end, so it carries the integrator's accuracy. Returns (t_cross, y, f).
    """
    def hermite_at(s):
        u = s / h
        h00, h10, h01, h11 = 2 * u ** 3 - 3 * u ** 2 + 1, u ** 3 - 2 * u ** 2 + u, -2 * u ** 3 + 3 * u ** 2, u ** 3 - u ** 2
        return h00 * y + h10 * h * f + h01 * y_end + h11 * h * f_end

    m0, m1 = margin(y), margin(y_end)
    zero = np.zeros_like(h)
    lo, hi, _ = _illinois(lambda s, k, p: (margin(hermite_at(s)), None), zero, h.copy(), m0, m1, HERMITE_TOL * h,
                          HERMITE_ITERATIONS)
    guess = 0.5 * (lo + hi)
    # a narrow bracket around the estimate, widened until the real solution changes sign across it
    a, b, ga, gb, yb, fb = zero.copy(), h.copy(), m0.copy(), m1.copy(), y_end.copy(), f_end.copy()
    todo = np.ones(h.size, bool)
    for rel in WIDEN:
        if not todo.any():
            break
        aa, bb = np.maximum(guess - rel * h, 0.0), np.minimum(guess + rel * h, h)
        ya_, fa_, _ = step(fun, y, f, aa)
        yb_, fb_, _ = step(fun, y, f, bb)
        ga_, gb_ = margin(ya_), margin(yb_)
        take = todo & (ga_ >= 0) & (gb_ < 0)
        a, ga = np.where(take, aa, a), np.where(take, ga_, ga)
        b, gb = np.where(take, bb, b), np.where(take, gb_, gb)
        yb, fb = np.where(take, yb_, yb), np.where(take, fb_, fb)
        todo &= ~take
    best = [yb, fb]

    def real(s, k, payload):
        ys, fs, _ = step(fun, y, f, s)
        gs = margin(ys)
        neg = k & (gs < 0)
        best[0], best[1] = np.where(neg, ys, best[0]), np.where(neg, fs, best[1])
        return gs, None

    _, hi, _ = _illinois(real, a, b, ga, gb, np.full_like(h, LOCATE_TOL), LOCATE_ITERATIONS,
                         g_tol=LOCATE_G_TOL)  # 1e-13 in t, also for h > 1
    return t + hi, best[0], best[1]


def solve_many(fun, y0, t_end: float, rtol: float = 1e-10, atol: float = 1e-12, margin=None,
               max_steps: int = 100_000, indexed: bool = False) -> ManySolution:
    """Integrate y' = fun(y) from each column of ``y0`` (d, n) over [0, t_end] with DOP853.

    Parameters
    ----------
    fun : callable
        (d, m) -> (d, m), autonomous right-hand side; with ``indexed``, ``fun(y, cols)`` where ``cols`` (m,)
        are the copies' column numbers in ``y0`` (for per-copy parameters: a pitch, targets).
    y0 : array, shape (d, n)
        Initial states.
    t_end : float
        Final time (> 0).
    rtol, atol : float
        Tolerances, as in solve_ivp.
    margin : callable, optional
        (d, m) -> (m,) (with ``indexed``, ``margin(y, cols)``); a copy stops where it becomes negative
        (located to 1e-13 of the step).
    max_steps : int
        Accepted steps per copy before it stops with status :attr:`Stop.STEP_LIMIT`.
    indexed : bool
        Pass the copies' column numbers to ``fun`` and ``margin``. Each copy's arithmetic is the same as in a
        call of its own.

    Returns
    -------
    ManySolution
    """
    y = np.array(y0, float)
    d, n = y.shape
    if indexed:
        def on(g, cols):  # g restricted to the copies ``cols``
            return None if g is None else (lambda z: g(z, cols))
    else:
        def on(g, cols):
            return g
    every = np.arange(n)
    f = on(fun, every)(y)
    t = np.zeros(n)
    h = initial_step(on(fun, every), y, f, np.full(n, float(t_end)), rtol, atol)
    rejected = np.zeros(n, bool)
    status = stop_array(n)
    steps = np.zeros(n, int)
    active = np.ones(n, bool)
    if margin is not None:
        out = on(margin, every)(y) < 0
        status[out] = MARGIN
        active[out] = False
    log_i, log_t, log_y, log_f = [np.arange(n)], [t.copy()], [y.copy()], [f.copy()]
    pending = []
    while active.any():
        i = np.flatnonzero(active)
        ti, yi, fi, hi = t[i], y[:, i], f[:, i], h[i]
        h_try = np.minimum(hi, t_end - ti)
        last = h_try >= t_end - ti
        y_new, f_new, K = step(on(fun, i), yi, fi, h_try)
        scale = atol + np.maximum(np.abs(yi), np.abs(y_new)) * rtol
        err = error_norm(K, h_try, scale)
        ok = err < 1
        with np.errstate(divide="ignore"):
            grow = np.where(err == 0, MAX_FACTOR, np.minimum(MAX_FACTOR, SAFETY * err ** EXPONENT))
            shrink = np.maximum(MIN_FACTOR, SAFETY * err ** EXPONENT)
        grow = np.where(rejected[i], np.minimum(1.0, grow), grow)
        h[i] = np.where(ok, h_try * grow, h_try * shrink)
        rejected[i] = ~ok
        acc = i[ok]
        if acc.size:
            t_acc = np.where(last[ok], t_end, ti[ok] + h_try[ok])
            ya, fa = y_new[:, ok], f_new[:, ok]
            if margin is not None:
                cross = on(margin, acc)(ya) < 0
                if cross.any():
                    # the crossing is located after the loop, for all copies together
                    c = np.flatnonzero(cross)
                    pending.append((acc[c], ti[ok][c], yi[:, ok][:, c], fi[:, ok][:, c], h_try[ok][c],
                                    ya[:, c], fa[:, c]))
                    status[acc[c]] = MARGIN
                    active[acc[c]] = False
                    keep = ~cross
                    acc, t_acc, ya, fa, ok_last = acc[keep], t_acc[keep], ya[:, keep], fa[:, keep], last[ok][keep]
                else:
                    ok_last = last[ok]
            else:
                ok_last = last[ok]
            t[acc], y[:, acc], f[:, acc] = t_acc, ya, fa
            steps[acc] += 1
            done = acc[ok_last & active[acc]]
            active[done] = False
            limit = acc[(steps[acc] >= max_steps) & active[acc]]
            status[limit] = Stop.STEP_LIMIT
            active[limit] = False
            log_i.append(acc)
            log_t.append(t_acc.copy())
            log_y.append(ya.copy())
            log_f.append(fa.copy())
        small = active & (h < TINY_STEP * np.abs(np.nextafter(t, np.inf) - t))
        status[small] = Stop.STEP_LIMIT
        active[small] = False
    if pending:
        cat = [np.concatenate(x, axis=-1) for x in zip(*pending)]
        ci = cat[0]
        tc, yc, fc = _locate(on(fun, ci), on(margin, ci), *cat[1:])
        t[ci], y[:, ci], f[:, ci] = tc, yc, fc
        steps[ci] += 1
        log_i.append(ci)
        log_t.append(tc)
        log_y.append(yc)
        log_f.append(fc)
    idx = np.concatenate(log_i)
    order = np.argsort(idx, kind="stable")
    T = np.concatenate(log_t)[order]
    Y = np.concatenate(log_y, axis=1)[:, order]
    F = np.concatenate(log_f, axis=1)[:, order]
    bounds = np.searchsorted(idx[order], np.arange(n + 1))
    ts = [T[a:b] for a, b in zip(bounds[:-1], bounds[1:])]
    ys = [Y[:, a:b] for a, b in zip(bounds[:-1], bounds[1:])]
    fs = [F[:, a:b] for a, b in zip(bounds[:-1], bounds[1:])]
    return ManySolution(ts, ys, fs, status, t.copy(), steps)


#: the kernel's status codes, in order
_CODES = np.array([Stop.TIME_LIMIT, MARGIN, Stop.STEP_LIMIT], dtype=object)


def solve_glides(system, v0, pitch, t_end: float, rtol: float, atol: float, box=None, direction=None,
                 targets=None, capture: float = 0.0, max_steps: int = 100_000) -> ManySolution:
    """:func:`solve_many` on many glides of eq 2.5-2.6 described by their data, not by functions: the compiled
    DOP853 (:func:`glidecore.kernels.dop853_glides`, the same algorithm copy by copy in C on the species'
    tables) where it is available (:mod:`glidecore.integrate.backend` decides), else the numpy loop
    (:func:`solve_many`).

    Each copy integrates its velocity with CL and CD continued past the data range (``outside="extend"``)
    and stops where its margin becomes negative: the data range's (rad, the rule of
    :meth:`~glidecore.runtime.system.GlideSystem.range_margin`), the box's (:func:`~.stops.box_margin`, when
    given), and for a copy running forward in time the distance to the nearest of its targets less
    ``capture`` (when given).

    The state integrated is (vx, vz) at one pitch; with one pitch per copy (vx, vz, pitch), the pitch riding
    along as a constant component (the report slider's frames); with ``direction``, (vx, vz, direction), the
    copy's direction of time riding along (the manifold branches). A constant component enters DOP853's error
    norm (a mean over the components) and its initial step, so the layout is part of each copy's step
    sequence; the kernel integrates the same layouts.

    Parameters
    ----------
    system : GlideSystem
        The glide system (rescaled units for the kernel; physical ones run the numpy loop).
    v0 : array, shape (2, n)
        Launch velocities (vx, vz), rescaled.
    pitch : float or array, shape (n,)
        Pitch (rad): one, or one per copy.
    t_end : float
        Integration time (rescaled, > 0); a copy with ``direction`` -1 runs backward over it.
    rtol, atol : float
        Tolerances, as in solve_ivp.
    box : tuple of 4 floats, optional
        (vx_min, vx_max, vz_min, vz_max), rescaled velocities: copies stop on its edge.
    direction : array, shape (n,), optional
        +1 (forward) or -1 (backward, y' = -f) per copy.
    targets : array, shape (n, k, 2), optional
        Per copy, velocities (vx, vz) of its targets (rescaled; +inf pads a shorter list): a forward copy
        stops within ``capture`` (rescaled velocity) of one.
    max_steps : int
        Accepted steps per copy before it stops with :attr:`Stop.STEP_LIMIT`.

    Returns
    -------
    ManySolution
        As :func:`solve_many` returns for that layout: t, y, f per copy (y and f with 2 or 3 rows), status
        (:attr:`Stop.TIME_LIMIT`, :data:`MARGIN`, :attr:`Stop.STEP_LIMIT`), t_end, steps. With the kernel the
        numbers agree with the numpy loop's to rounding (the tables replace the fitted spline), not bit for bit.
    """
    v0 = np.array(v0, float)
    n = v0.shape[1]
    per_copy = np.ndim(pitch) > 0
    pitch_of = np.broadcast_to(np.asarray(pitch, float), (n,))
    if targets is not None:
        targets = np.asarray(targets, float)
        if targets.shape[1] == 0:
            targets = None
    if direction is not None:
        mode, y0 = 2, np.vstack([v0, np.asarray(direction, float)])
    elif per_copy:
        mode, y0 = 1, np.vstack([v0, pitch_of])
    else:
        mode, y0 = 0, v0

    def compiled():
        done = kernels.dop853_glides(system.coefficients, system.alpha_range, mode, y0, pitch_of, t_end, rtol, atol,
                                     max_steps, box, targets, capture)
        if done is None:
            return None
        ts, ys, fs, code, t_stop, steps = done
        return ManySolution(ts, ys, fs, _CODES[code], t_stop, steps)

    def python():
        fun, margin, indexed = _glide_functions(system, mode, float(pitch) if mode == 0 else pitch_of, box, targets,
                                                capture)
        return solve_many(fun, y0, t_end, rtol, atol, margin, max_steps, indexed)

    return backend.run(system, compiled, python)


def _glide_functions(system, mode, pitch, box, targets, capture):
    """(fun, margin, indexed) of :func:`solve_glides`'s layout ``mode`` for :func:`solve_many` (0: (vx, vz) at
    ``pitch``; 1: (vx, vz, pitch); 2: (vx, vz, direction) at ``pitch[cols]``); indexed with targets or mode 2."""
    def near(y, tg):  # the distance to the nearest of each copy's targets, less the capture distance
        return np.min(np.hypot(y[0][:, None] - tg[:, :, 0], y[1][:, None] - tg[:, :, 1]), axis=1) - capture

    if mode == 2:
        in_box = velocity_margin(system, None, box)

        def fun(y, cols):
            # each column's own direction of time rides along as y[2], its pitch is pitch[cols]
            f = np.asarray(system.accelerations(y[0], y[1], pitch[cols], outside="extend")) * y[2]
            return np.vstack([f, np.zeros(y.shape[1])])  # the direction is a constant component

        def margin(y, cols):
            m = in_box(np.vstack([y[0], y[1], pitch[cols]]))
            if targets is not None:
                m = np.where(y[2] > 0, np.minimum(m, near(y, targets[cols])), m)  # forward copies stop at a target
            return m

        return fun, margin, True
    if mode == 0:
        in_box = velocity_margin(system, pitch, box)

        def fun(y):
            return np.asarray(system.accelerations(y[0], y[1], pitch, outside="extend"))
    else:
        in_box = velocity_margin(system, None, box)

        def fun(y):
            ax, az = system.accelerations(y[0], y[1], y[2], outside="extend")
            return np.vstack([ax, az, np.zeros_like(ax)])  # the pitch is a constant component
    if targets is None:
        return fun, in_box, False
    return (lambda y, cols: fun(y)), (lambda y, cols: np.minimum(in_box(y), near(y, targets[cols]))), True


def hermite(t, y, f, max_gap: float):
    """Points along a solution for drawing: cubic Hermite between accepted steps (values and slopes exact
    at the steps, error O(h^4) between), subdivided so that consecutive points are at most ``max_gap``
    apart in the state space. Returns (t, y) with every accepted step among the points.

    All segments at once: segment k gets m_k = ceil(|y_{k+1} - y_k| / max_gap) points at s = 1/m_k, ..., 1
    (the same arithmetic, element by element, as a loop over the segments)."""
    if t.size < 2:
        return t.copy(), y.copy()
    dist = np.array([np.linalg.norm(y[:, k + 1] - y[:, k]) for k in range(t.size - 1)])
    m = np.maximum(1, np.ceil(dist / max_gap).astype(int))
    seg = np.repeat(np.arange(t.size - 1), m)  # the segment of each new point
    ends = np.cumsum(m)
    j = np.arange(seg.size) - np.repeat(ends - m, m) + 1  # 1..m_k within its segment
    s = j / m[seg]
    h = (t[1:] - t[:-1])[seg]
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    y0, y1, f0, f1 = y[:, seg], y[:, seg + 1], f[:, seg], f[:, seg + 1]
    pts = y0 * h00 + f0 * (h10 * h) + y1 * h01 + f1 * (h11 * h)
    pts[:, ends - 1] = y[:, 1:]  # each segment ends exactly on its step
    return np.concatenate([t[:1], t[seg] + s * h]), np.concatenate([y[:, :1], pts], axis=1)
