"""Many trajectories at once: one vectorised right-hand side for all of them.

Two integrators. :func:`integrate_paths` is adaptive and accurate (DOP853 at
rtol 1e-12 per trajectory, error below 1e-9, :mod:`glidecore.integrate.dop853`) and returns whole paths
with exact ends on the edge of a velocity box or of the data range: the
trajectories of velocity polar diagrams. :func:`integrate_many` is fixed-step
RK4 sampled on a common time grid, for launch-velocity basins, where
thousands of glides are classified by where they end. The equations
and the data-range rule are those of :class:`glidecore.runtime.system.GlideSystem`
(rescaled units). Each trajectory stops (is frozen) when its angle of attack
leaves the data range, or when it comes within ``capture`` of a stable
equilibrium. With the default step dt = 0.01 (rescaled time) the RK4 error
per unit time is ~1e-9 for these smooth fields (tested against solve_ivp at
rtol 1e-11); classification near a separatrix is as uncertain as that.

Memory is bounded: launches are integrated in chunks of at most ``chunk``
trajectories, and a request beyond :data:`MAX_TRAJECTORIES` launches or
:data:`MAX_OUTPUT_VALUES` stored samples is refused with a clear error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .integrate import TOLERANCES, dop853, rk4
from .integrate.results import ManyGlides
from .integrate.stops import margin_stop, stop_array
from .species import system_of
from .runtime.system import check_pitch

#: most launches one call integrates (about a minute per 10^5 launches over t = 30 here)
MAX_TRAJECTORIES = 1_000_000
#: most stored output samples (n_out x launches) per call: 2 x 8 bytes each, 320 MB at the cap
MAX_OUTPUT_VALUES = 20_000_000
#: default number of trajectories integrated together (bounds the temporaries to a few MB)
CHUNK = 4096


@dataclass
class Ensemble(ManyGlides):
    """Result of :func:`integrate_many` (rescaled units): a :class:`~glidecore.integrate.results.ManyGlides`
    on one common time grid.

    Parameters
    ----------
    t : ndarray, shape (n_out,)
        The output times (rescaled).
    vx, vz : ndarray, shape (n_out, n_traj)
        Rescaled velocities at the output times; NaN after a trajectory stopped.
    stop_time : ndarray, shape (n_traj,)
        When each trajectory stopped (rescaled time; inf if it ran to t_max).
    status : ndarray of Stop, shape (n_traj,)
        Why each ended: 'time_limit' if it reached t_max, 'alpha_range' if its angle of attack left the
        data range, 'captured' if it reached a target.
    target : ndarray of int, shape (n_traj,)
        Index of the captured target, -1 otherwise.
    vx_end, vz_end : ndarray, shape (n_traj,)
        The last state (rescaled velocity), also between two output times.

    Attributes
    ----------
    t_end : ndarray
        As every ManyGlides: the stop time, or t_max (rescaled); and :meth:`path`, :meth:`counts`,
        :meth:`ended`.
    """

    t: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    stop_time: np.ndarray
    status: np.ndarray
    target: np.ndarray
    vx_end: np.ndarray
    vz_end: np.ndarray

    @property
    def t_end(self) -> np.ndarray:
        """Per trajectory, when it ended: its stop time, or t_max when it ran to the end (rescaled)."""
        return np.where(np.isfinite(self.stop_time), self.stop_time, self.t[-1])

    def path(self, k: int):
        """(t, vx, vz) of trajectory ``k`` at the output times up to its stop (the grid's samples; its end
        state between two output times is ``vx_end[k]``, ``vz_end[k]``)."""
        keep = ~np.isnan(self.vx[:, k])
        return self.t[keep], self.vx[keep, k], self.vz[keep, k]

    def _repr_html_(self) -> str:
        """The grid, the glides per stop and the captures, with units (what Jupyter shows)."""
        caught = np.asarray(self.target)
        return self._many_html("Ensemble of glides (fixed-step RK4, rescaled units)",
                              [("output times", int(np.size(self.t)), ""),
                               ("t_max", float(self.t[-1]) if np.size(self.t) else None, "rescaled time"),
                               ("captured by a target", int(np.count_nonzero(caught >= 0)), "")])


@dataclass
class Paths(ManyGlides):
    """Result of :func:`integrate_paths` (rescaled units; angles in rad): a
    :class:`~glidecore.integrate.results.ManyGlides` stored as each path's own steps.

    Parameters
    ----------
    pitch : float
        Pitch angle theta in radians.
    box : (float, float, float, float) or None
        The velocity box (vx_min, vx_max, vz_min, vz_max), rescaled; None for none.
    rtol, atol : float
        The integrator's tolerances.
    t, vx, vz : list of ndarray
        Per path: the accepted integrator steps, from the launch to the end (rescaled time and velocity).
    ax, az : list of ndarray
        Per path: the accelerations vx', vz' of eq 2.5-2.6 at those steps (rescaled, in g).
    status : ndarray of Stop
        Per path: 'time_limit', 'velocity_box' (left the box), 'alpha_range' (the angle of attack left the
        data range) or 'step_limit'.
    steps : ndarray of int
        Accepted steps per path.

    Attributes
    ----------
    t_end, vx_end, vz_end : ndarray
        As every ManyGlides: each path's last step, its exact end (rescaled); and :meth:`path`,
        :meth:`counts`, :meth:`ended`.
    """

    pitch: float
    box: tuple | None
    rtol: float
    atol: float
    t: list
    vx: list
    vz: list
    ax: list
    az: list
    status: np.ndarray
    steps: np.ndarray

    @property
    def t_end(self) -> np.ndarray:
        return np.array([t[-1] for t in self.t], float)

    @property
    def vx_end(self) -> np.ndarray:
        return np.array([v[-1] for v in self.vx], float)

    @property
    def vz_end(self) -> np.ndarray:
        return np.array([v[-1] for v in self.vz], float)

    def path(self, k: int):
        """(t, vx, vz) of path ``k``: its accepted steps, from the launch to the exact end."""
        return self.t[k], self.vx[k], self.vz[k]

    def drawn(self, k: int, max_gap: float = 0.005):
        """Path ``k`` as points for drawing: (t, vx, vz) with cubic Hermite points between the steps, at most
        ``max_gap`` apart (rescaled velocity); the steps themselves, and so both ends, are exact."""
        t, y = dop853.hermite(self.t[k], np.vstack([self.vx[k], self.vz[k]]),
                              np.vstack([self.ax[k], self.az[k]]), max_gap)
        return t, y[0], y[1]

    def _repr_html_(self) -> str:
        """The pitch, box, tolerances and the paths per stop, with units (what Jupyter shows)."""
        return self._many_html("Paths (adaptive DOP853, rescaled units)",
                              [("pitch", float(np.rad2deg(self.pitch)), "deg"),
                               ("box vx", list(self.box[:2]) if self.box else None, "rescaled"),
                               ("box vz", list(self.box[2:]) if self.box else None, "rescaled"),
                               ("rtol, atol", [self.rtol, self.atol], ""),
                               ("accepted steps", int(np.sum(self.steps)), "")])


def integrate_paths(species, vx0, vz0, pitch: float, t_max: float = 30.0, box=None,
                    rtol: float = TOLERANCES["paths"][0], atol: float = TOLERANCES["paths"][1],
                    max_steps: int = 20_000) -> Paths:
    """Integrate eq 2.5-2.6 from every (vx0[i], vz0[i]) at pitch ``pitch`` (rad), adaptively, together.

    Each path is a DOP853 solution with its own step control (rtol, atol as in solve_ivp; the default
    rtol 1e-12 keeps the error below 1e-9 where a path crosses a knot of the coefficient splines, see
    :mod:`glidecore.integrate.dop853`), stopped at ``t_max`` (rescaled), where the angle of attack leaves the
    data range, or where it leaves ``box`` = (vx_min, vx_max, vz_min, vz_max) (rescaled velocities). A
    stop at an edge is located on the edge to 1e-13 of the step.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    vx0, vz0 : array_like
        Launch velocities (rescaled), the same size.
    pitch : float
        Pitch angle (rad).
    t_max : float
        Integration time (rescaled; the paper's diagrams use 30).
    box : tuple of 4 floats, optional
        The velocity box; paths stop on its edge.
    rtol, atol : float
        Relative and absolute tolerances of the step control.
    max_steps : int
        Accepted steps per path before it stops ('step_limit').

    Returns
    -------
    Paths
        Each path's accepted steps and why it ended.

    Raises
    ------
    ParameterError
        A pitch beyond +-90 deg, launches of different sizes, not finite or of zero speed, more than
        :data:`MAX_TRAJECTORIES`, a non-positive ``t_max``, tolerances out of range, a malformed box.
    """
    pitch = check_pitch(pitch)
    system = system_of(species)
    vx_all, vz_all = _launches(vx0, vz0)
    if not (np.isfinite(t_max) and t_max > 0):
        raise ParameterError(f"t_max must be positive and finite, got {t_max}")
    if not (0 < rtol < 1 and atol > 0):
        raise ParameterError(f"rtol must be in (0, 1) and atol positive, got rtol={rtol}, atol={atol}")
    if box is not None:
        box = tuple(float(b) for b in box)
        if len(box) != 4 or not all(np.isfinite(box)) or not (box[0] < box[1] and box[2] < box[3]):
            raise ParameterError(f"box must be (vx_min, vx_max, vz_min, vz_max) with min < max, got {box}")

    # the compiled DOP853 where there is one (glidecore.kernels), else the numpy loop: the same algorithm
    sol = dop853.solve_glides(system, np.vstack([vx_all, vz_all]), pitch, t_max, rtol, atol, box=box,
                              max_steps=max_steps)
    status = np.array(sol.status, dtype=object)
    for k in np.flatnonzero(status == dop853.MARGIN):
        status[k] = margin_stop(system, sol.y[k][0, -1], sol.y[k][1, -1], pitch)
    return Paths(pitch, box, rtol, atol, sol.t, [y[0] for y in sol.y], [y[1] for y in sol.y],
                 [f[0] for f in sol.f], [f[1] for f in sol.f], status, sol.steps)


def _launches(vx0, vz0):
    vx_all = np.array(vx0, float).ravel()
    vz_all = np.array(vz0, float).ravel()
    if vx_all.shape != vz_all.shape:
        raise ParameterError(f"vx0 and vz0 must have the same size, got {vx_all.size} and {vz_all.size}")
    if not (np.all(np.isfinite(vx_all)) and np.all(np.isfinite(vz_all))):
        raise ParameterError("initial velocities must be finite")
    if np.any(np.hypot(vx_all, vz_all) == 0):
        raise ParameterError("an initial velocity is zero: the angle of attack is undefined there")
    if vx_all.size > MAX_TRAJECTORIES:
        raise ParameterError(f"{vx_all.size} launches exceed the limit of {MAX_TRAJECTORIES} per call: use a "
                             "coarser grid (or several calls)")
    return vx_all, vz_all


def integrate_many(species, vx0, vz0, pitch, t_max: float = 30.0, dt: float = 0.01, targets=(),
                   capture: float = 1e-4, n_out: int = 301, chunk: int = CHUNK,
                   progress: bool = False) -> Ensemble:
    """Integrate eq 2.5-2.6 from every (vx0[i], vz0[i]) at pitch ``pitch`` (rad) together.

    ``species`` is a glide system, or a species id, Species or coefficient model. ``pitch`` is one pitch (rad) or one per
    launch. ``targets`` is a sequence of (vx, vz) points (stable equilibria), or one such set per launch
    as an array (n_launches, k, 2) padded with NaN; a trajectory within ``capture`` of one stops there.
    ``n_out`` output times are spread evenly over [0, t_max]. One pitch for all launches and a per-launch
    array of that same pitch give bit-identical results.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    vx0, vz0 : array_like
        Launch velocities (rescaled), the same size.
    pitch : float or array_like
        Pitch angle theta in radians: one, or one per launch.
    t_max : float
        Integration time (rescaled).
    dt : float
        The RK4 step (rescaled time; the step used is t_max / ceil(t_max / dt)).
    targets : array_like
        Points (vx, vz) (rescaled) a trajectory is captured by: shape (k, 2), or (n_launches, k, 2) padded
        with NaN.
    capture : float
        Capture distance (rescaled velocity).
    n_out : int
        Number of output times.
    chunk : int
        Launches integrated together (bounds the memory of the temporaries).
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    Ensemble
        The samples at the output times, the stop times, why each ended and which target caught it.

    Raises
    ------
    ParameterError
        A pitch beyond +-90 deg or a pitch array of the wrong size, bad launches (as in
        :func:`integrate_paths`), a non-positive ``dt`` or ``t_max``, a bad ``chunk``, more than
        :data:`MAX_OUTPUT_VALUES` stored samples, targets of the wrong shape.
    """
    system = system_of(species)
    vx_all, vz_all = _launches(vx0, vz0)
    n = vx_all.size
    if np.ndim(pitch) == 0:
        theta = np.full(n, check_pitch(pitch))
    else:
        theta = np.array(pitch, float).ravel()
        if theta.size != n:
            raise ParameterError(f"pitch has {theta.size} values for {n} launches: give one pitch or one per launch")
        for p in np.unique(theta):
            check_pitch(p)
    if not (dt > 0 and t_max > 0):
        raise ParameterError(f"dt and t_max must be positive, got dt={dt}, t_max={t_max}")
    if not (isinstance(chunk, (int, np.integer)) and chunk >= 1):
        raise ParameterError(f"chunk must be a whole number >= 1, got {chunk!r}")
    steps = int(np.ceil(t_max / dt))
    h = t_max / steps
    out_idx = np.unique(np.round(np.linspace(0, steps, n_out)).astype(int))
    if out_idx.size * n > MAX_OUTPUT_VALUES:
        raise ParameterError(f"{out_idx.size} output times x {n} launches exceed {MAX_OUTPUT_VALUES} stored "
                             "samples: ask for fewer output times (n_out) or fewer launches")
    tg = np.array(targets, float)
    if tg.ndim == 3:
        if tg.shape[0] != n or tg.shape[2] != 2:
            raise ParameterError(f"per-launch targets must have shape ({n}, k, 2), got {tg.shape}")
    else:
        tg = np.broadcast_to(tg.reshape(-1, 2), (n, tg.size // 2, 2))
    t_out = out_idx * h
    X = np.full((out_idx.size, n), np.nan)
    Z = np.full((out_idx.size, n), np.nan)
    status = stop_array(n)
    target = np.full(n, -1)
    stop = np.full(n, np.inf)
    vx_end, vz_end = vx_all.copy(), vz_all.copy()

    from tqdm import tqdm

    starts = range(0, n, chunk)
    bar = tqdm(total=len(starts) * steps, desc="trajectories", unit="step", delay=0.5, disable=not progress,
               leave=False)
    try:
        for s0 in starts:
            sl = slice(s0, min(n, s0 + chunk))
            rk4.ensemble(system, theta[sl], vx_end[sl], vz_end[sl], steps, h, out_idx, tg[sl], capture,
                       X[:, sl], Z[:, sl], status[sl], target[sl], stop[sl], bar)
    finally:
        bar.close()
    return Ensemble(t_out, X, Z, stop, status, target, vx_end, vz_end)
