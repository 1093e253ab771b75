"""One glide, integrated in time: :func:`simulate` and its :class:`GlideResult`.

The integrator is scipy's adaptive Dormand-Prince RK5(4) (``solve_ivp``
method 'RK45') with rtol = 1e-10 and atol = 1e-12 by default, on the
equations of :class:`glidecore.runtime.system.GlideSystem`. A glide stops at the
first of these, located by event root finding to the integrator's
tolerance:

``alpha_range``
    the angle of attack leaves the valid range of the coefficient data;
``ground``
    z reaches 0 (only when a launch height is given);
``velocity_box``
    the velocity leaves an optional box (the velocity polar diagram's);
``time_limit``
    t reaches ``t_max`` (rescaled t = 30 by default, as in the paper);
``step_limit``
    the integrator took ``max_steps`` steps (a guard against a ``t_max`` far
    beyond any glide: the result holds the glide up to there).

Rescaled units integrate eq 2.5-2.6. Physical units (``physical=True``)
integrate the dimensional eq 2.3-2.4 directly, in seconds and metres with
rho S / (2 m) = eps / c, so that the two paths check each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .aero.coefficients import CoefficientModel
from .checks import finite, launch_velocity, positive
from .errors import OutOfRangeError, ParameterError
from .integrate import (STOP_REASONS, TOLERANCES, Stop, StopEvent, box_events, data_range_event, ground_event,
                        solve_one)
from .scaling import Scales
from .species import coefficients_of, get_species, species_name
from .runtime.system import GlideSystem, glide_angle

RTOL, ATOL = TOLERANCES["glide"]
T_MAX_RESCALED = 30.0
#: default bound on the integrator's steps: a glide to t = 30 takes a few hundred; 50000 take about 10 s here
MAX_STEPS = 50_000
#: memory and time of one integrator step (RK45 keeps each step's state and dense output; about 10 s for 50000)
BYTES_PER_STEP = 400.0
SECONDS_PER_STEP = 2e-4
@dataclass
class GlideResult:
    """A simulated glide (made by :func:`simulate`).

    Parameters
    ----------
    t : ndarray
        Time (rescaled, or s when ``units == 'physical'``).
    x, z : ndarray
        Position, z up (rescaled lengths, or m).
    vx, vz : ndarray
        Velocity (rescaled, or m/s).
    gamma, alpha, pitch : ndarray
        Glide angle, angle of attack and pitch in radians.
    status : Stop
        Why it stopped (a :class:`~glidecore.integrate.Stop`, which is its own string: 'alpha_range', 'ground',
        'velocity_box', 'time_limit' or 'step_limit'; in words in :data:`~glidecore.integrate.STOP_REASONS`).
    message : str
        The same in words, with the time.
    units : str
        'rescaled' or 'physical'.
    species : str
        The species' display name.
    scales : Scales or None
        The unit conversions used in physical mode.

    Attributes
    ----------
    v : ndarray
        Airspeed sqrt(vx^2 + vz^2) (rescaled, or m/s).
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    gamma: np.ndarray
    alpha: np.ndarray
    pitch: np.ndarray
    status: str
    message: str
    units: str = "rescaled"
    species: str = ""
    scales: Scales | None = field(default=None, repr=False)

    @property
    def v(self) -> np.ndarray:
        """Airspeed sqrt(vx^2 + vz^2)."""
        return np.hypot(self.vx, self.vz)

    def columns(self) -> dict[str, np.ndarray]:
        """CSV columns t, x, z, vx, vz, gamma_deg, alpha_deg."""
        return {"t": self.t, "x": self.x, "z": self.z, "vx": self.vx, "vz": self.vz,
                "gamma_deg": np.rad2deg(self.gamma), "alpha_deg": np.rad2deg(self.alpha)}

    def as_dict(self) -> dict:
        """JSON-ready (``glide simulate --json``): stop reason, units, and the columns as lists."""
        return {"species": self.species, "units": self.units, "status": self.status, "message": self.message,
                "n": int(self.t.size), **{k: v.tolist() for k, v in self.columns().items()}}

    def _repr_html_(self) -> str:
        """The glide's start, end and why it stopped, with units (what Jupyter shows)."""
        from .io.html_repr import html_table, key_value_table, repr_block

        phys = self.units == "physical"
        tu, lu, vu = ("s", "m", "m/s") if phys else ("rescaled time", "rescaled", "rescaled")
        about = key_value_table([("species", self.species, ""), ("units", self.units, ""),
                                 ("stopped", str(self.status), ""), ("samples", int(self.t.size), "")])
        ends = html_table([("", ""), ("t", tu), ("x", lu), ("z", lu), ("vx", vu), ("vz", vu),
                           ("glide angle", "deg"), ("angle of attack", "deg")],
                          [(what, self.t[k], self.x[k], self.z[k], self.vx[k], self.vz[k], np.rad2deg(self.gamma[k]),
                            np.rad2deg(self.alpha[k])) for what, k in (("start", 0), ("end", -1))] if self.t.size
                          else [], caption="start and end")
        return repr_block(f"Glide of {self.species or 'a glider'}", about, ends, notes=[self.message])


def simulate(
    species,
    v0,
    pitch=0.0,
    *,
    t_max: float | None = None,
    physical: bool = False,
    height: float | None = None,
    x0: float = 0.0,
    scales: Scales | None = None,
    box: tuple | None = None,
    dt: float | None = None,
    data_dir=None,
    rtol: float = RTOL,
    atol: float = ATOL,
    max_steps: int = MAX_STEPS,
    progress: bool = False,
    force: bool = False,
) -> GlideResult:
    """Integrate one glide.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        Species id (or .csv/.toml path), a Species, a coefficient model, or a glide system (its
        coefficients; with ``physical``, a physical system's scales unless ``scales`` is given).
    v0 : (float, float)
        Initial velocity (vx, vz): rescaled, or m/s when ``physical``; its speed must be > 0.
    pitch : float or callable
        Pitch angle theta in **radians** (within +-pi/2), constant or a function of time
        (time in the result's units).
    t_max : float, optional
        Time limit; default rescaled t = 30 (converted to s when physical).
    physical : bool
        Integrate in SI units (eq 2.3-2.4) with the species' physical sizes or ``scales``.
    height : float, optional
        Launch height (rescaled length, or m); the glide stops at z = 0.
        Without it z starts at 0 and there is no ground.
    x0 : float
        Initial horizontal position.
    scales : Scales, optional
        Physical sizes; default the species' (see :meth:`Species.physical_defaults`).
    box : ((vx_lo, vx_hi), (vz_lo, vz_hi)), optional
        Stop when the velocity leaves this box (same units as v0).
    dt : float, optional
        Output on a uniform time grid with this spacing (plus the final
        point); default the integrator's own steps.
    data_dir : path-like, optional
        The data folder of the species' files.
    rtol, atol : float
        Integrator tolerances.
    max_steps : int
        Stop (status 'step_limit') after this many integrator steps.
    progress : bool
        Show a progress bar (on stderr, after half a second) over the time span.
    force : bool
        Run a job larger than the size limits (:mod:`glidecore.io.limits`) allow.

    Returns
    -------
    GlideResult
        The glide up to its stop (eq 2.5-2.6 rescaled, eq 2.3-2.4 physical), with why it stopped.

    Raises
    ------
    ParameterError
        Physical units without sizes, a non-finite or zero-speed ``v0``, a non-positive ``t_max``,
        tolerance, height or ``dt``, a bad ``max_steps``, a job beyond the size limits without ``force``.
    OutOfRangeError
        An initial angle of attack (glide angle of ``v0`` + pitch) outside the data range.
    """
    coeffs, system, scales = _glide_system(species, pitch, physical, scales, data_dir)
    v0, x0, t_max, z0 = checked_job(v0, x0, t_max, physical, scales, rtol, atol, max_steps, height, dt, force)
    theta = system.pitch_at
    _check_launch(system, coeffs, v0, theta)
    events = _stop_events(system, theta, height, box, v0)

    from tqdm import tqdm

    bar = tqdm(total=t_max, desc="simulate", unit="time", delay=0.5, disable=not progress, leave=False,
               bar_format="{l_bar}{bar}| t = {n:.4g} of {total:.4g} [{elapsed}<{remaining}]")
    events.append(_step_limit(max_steps, bar))
    t_eval = None
    if dt is not None:
        t_eval = np.append(np.arange(0.0, t_max, dt), t_max)  # the grid, and the end when no event comes first
    try:
        one = solve_one(system.integrand(), (0.0, t_max), [x0, z0, v0[0], v0[1]], method="RK45", rtol=rtol, atol=atol,
                        events=events, t_eval=t_eval)
    finally:
        bar.close()
    return _result(one, dt, theta, system, species, scales, max_steps, t_max)


def _glide_system(species, pitch, physical: bool, scales, data_dir):
    """(coefficients, GlideSystem, scales) of :func:`simulate`: the scales given, a physical system's own or the
    species' physical sizes when ``physical``."""
    coeffs = coefficients_of(species, data_dir)
    if physical and scales is None and isinstance(species, GlideSystem):
        scales = species.scales  # a physical system's own scales (None for a rescaled one)
    elif physical and scales is None and not isinstance(species, CoefficientModel):
        scales = get_species(species).physical_defaults(data_dir).scales()
    if physical and scales is None:
        raise ParameterError("physical=True needs scales= (or a species with physical sizes)")
    return coeffs, GlideSystem(coeffs, "physical" if physical else "rescaled", scales, pitch=pitch), scales


def checked_job(v0, x0, t_max, physical: bool, scales, rtol, atol, max_steps, height, dt, force: bool):
    """:func:`simulate`'s numbers checked and the job's size counted before it starts: (v0, x0, t_max, z0).
    Also :func:`glidecore.analysis.reynolds_glide.simulate_family`'s (``scales`` its size's)."""
    v0 = launch_velocity(v0)
    x0 = float(finite("x0", x0))
    if t_max is None:
        t_max = T_MAX_RESCALED * (scales.time if physical else 1.0)
    t_max = positive("t_max", t_max)
    positive("rtol", rtol)
    positive("atol", atol)
    if not (isinstance(max_steps, (int, np.integer)) and max_steps >= 1):
        raise ParameterError(f"max_steps must be a whole number >= 1, got {max_steps!r}")
    from .io.limits import MAX_POINTS, check_size

    # the job counted before it starts: the steps it may take (each kept with its dense output) and the grid
    check_size(f"integrator steps (--max-steps {max_steps})", max_steps, MAX_POINTS, bytes_each=BYTES_PER_STEP,
               seconds_each=SECONDS_PER_STEP, force=force)
    z0 = 0.0 if height is None else positive("height", height)
    if dt is not None:
        positive("dt", dt)
        check_size(f"output times (--t-max {t_max:g} / --dt {dt:g})", t_max / dt, MAX_POINTS, bytes_each=7 * 8.0,
                   force=force)
    return v0, x0, t_max, z0


def _check_launch(system, coeffs, v0, theta) -> None:
    """OutOfRangeError unless the launch's angle of attack lies in the coefficients' data range."""
    alpha0 = float(glide_angle(v0[0], v0[1]) + theta(0.0))
    if not system.in_range(v0[0], v0[1], theta(0.0)):
        lo, hi = coeffs.alpha_range
        raise OutOfRangeError(
            f"initial angle of attack {np.rad2deg(alpha0):.6g} deg (glide angle + pitch) is outside the valid "
            f"range [{np.rad2deg(lo):.6g}, {np.rad2deg(hi):.6g}] deg; change v0 or pitch"
        )


def _stop_events(system, theta, height, box, v0) -> list:
    """The stops of one glide: the data range, the ground (with a launch height), the velocity box."""
    events = data_range_event(system, theta)
    if height is not None:
        events += ground_event(system)
    if box is not None:
        (vxl, vxh), (vzl, vzh) = finite("box", box)
        if not (v0[0] >= vxl and v0[0] <= vxh and v0[1] >= vzl and v0[1] <= vzh):
            raise ParameterError(f"v0 = {v0.tolist()} lies outside the velocity box {np.asarray(box).tolist()}")
        events += box_events(((vxl, vxh), (vzl, vzh)))
    return events


def _step_limit(max_steps: int, bar) -> StopEvent:
    """A stop after ``max_steps`` accepted steps, which also moves the progress ``bar``."""
    count = {"steps": 0, "t_limit": None}

    def step_limit(t, y):
        # called once per accepted step (and during root finding only after it has fired)
        if count["t_limit"] is None:
            count["steps"] += 1
            if not bar.disable and t > bar.n:
                bar.update(t - bar.n)
            if count["steps"] <= max_steps:
                return 1.0
            count["t_limit"] = t
        return count["t_limit"] - t

    return StopEvent(Stop.STEP_LIMIT, step_limit)


def _result(one, dt, theta, system, species, scales, max_steps: int, t_max: float) -> GlideResult:
    """The GlideResult of :func:`simulate`'s integration ``one``: its steps (or grid) up to the stop, then the stop."""
    sol, status, t_end, y_end = one.sol, one.stop, one.t_end, one.y_end
    t, y = sol.t, sol.y
    if dt is not None:
        keep = t < t_end
        t, y = t[keep], y[:, keep]
    if t.size == 0 or t[-1] != t_end:
        t = np.append(t, t_end)
        y = np.column_stack([y, y_end])
    else:
        y[:, -1] = y_end
    pitch_arr = np.array([theta(ti) for ti in t])
    gam = glide_angle(y[2], y[3])
    msg = f"{STOP_REASONS[status]} at t = {t_end:.6g}"
    if status is Stop.STEP_LIMIT:
        msg = f"{STOP_REASONS[status]}: {max_steps} steps took the glide to t = {t_end:.6g} of t_max = {t_max:.6g}"
    return GlideResult(t, y[0], y[1], y[2], y[3], gam, gam + pitch_arr, pitch_arr, status, msg,
                       system.units, species_name(species), scales)
