"""One glide, integrated in time: :func:`simulate` and its :class:`GlideResult`.

The integrator is scipy's adaptive Dormand-Prince RK5(4) (``solve_ivp``
method 'RK45') with rtol = 1e-10 and atol = 1e-12 by default. A glide stops at
the first of these, located by event root finding to the integrator's
tolerance:

``alpha_range``
    the angle of attack leaves the valid range of the coefficient data;
``ground``
    z reaches 0 (only when a launch height is given);
``velocity_box``
    the velocity leaves an optional box (the velocity polar diagram's);
``time_limit``
    t reaches ``t_max`` (rescaled t = 30 by default, as in the paper).

Rescaled units integrate eq 2.5-2.6. Physical units (``physical=True``)
integrate the dimensional eq 2.3-2.4 directly, in seconds and metres with
rho S / (2 m) = eps / c, so that the two paths check each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .checks import finite, positive
from .coefficients import CoefficientModel
from .errors import OutOfRangeError, ParameterError
from .model import angle_of_attack, cartesian_rhs, glide_angle
from .scaling import Scales

RTOL = 1e-10
ATOL = 1e-12
T_MAX_RESCALED = 30.0
STATUSES = ("alpha_range", "ground", "velocity_box", "time_limit")


@dataclass
class GlideResult:
    """A simulated glide.

    Attributes
    ----------
    t : ndarray
        Time (rescaled, or s when ``units == 'physical'``).
    x, z : ndarray
        Position, z up (rescaled lengths, or m).
    vx, vz : ndarray
        Velocity (rescaled, or m/s).
    gamma, alpha, pitch : ndarray
        Glide angle, angle of attack and pitch in radians.
    status : str
        Why it stopped: one of 'alpha_range', 'ground', 'velocity_box', 'time_limit'.
    message : str
        The same in words.
    units : str
        'rescaled' or 'physical'.
    scales : Scales or None
        The unit conversions used in physical mode.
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


def _pitch_function(pitch) -> Callable[[float], float]:
    if callable(pitch):
        def f(t):
            p = float(pitch(t))
            if not np.isfinite(p):
                raise ParameterError(f"pitch function returned {p!r} at t = {t!r}; it must return finite radians")
            return p
        return f
    p = float(finite("pitch", pitch))
    return lambda t: p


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
) -> GlideResult:
    """Integrate one glide.

    Parameters
    ----------
    species : str, Species or CoefficientModel
        Species id (or .csv/.toml path), a Species, or a coefficient model.
    v0 : (float, float)
        Initial velocity (vx, vz): rescaled, or m/s when ``physical``.
    pitch : float or callable
        Pitch angle theta in **radians**, constant or a function of time
        (time in the result's units).
    t_max : float, optional
        Time limit; default rescaled t = 30 (converted to s when physical).
    physical : bool
        Integrate in SI units (eq 2.3-2.4) with the species' physical sizes
        or ``scales``.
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
    rtol, atol : float
        Integrator tolerances.

    Returns
    -------
    GlideResult
    """
    from .species import Species, get_species

    name = species if isinstance(species, str) else getattr(species, "id", getattr(species, "name", ""))
    if isinstance(species, CoefficientModel):
        coeffs = species
    else:
        sp = species if isinstance(species, Species) else get_species(species)
        coeffs = sp.coefficients(data_dir)
        if physical and scales is None:
            scales = sp.physical_defaults(data_dir).scales()
    if physical and scales is None:
        raise ParameterError("physical=True needs scales= (or a species with physical sizes)")

    v0 = finite("v0", v0)
    if v0.shape != (2,):
        raise ParameterError(f"v0 must be two numbers (vx, vz), got {v0.tolist()!r}")
    theta = _pitch_function(pitch)
    x0 = float(finite("x0", x0))
    if t_max is None:
        t_max = T_MAX_RESCALED * (scales.time if physical else 1.0)
    t_max = positive("t_max", t_max)
    positive("rtol", rtol)
    positive("atol", atol)
    z0 = 0.0 if height is None else positive("height", height)
    if dt is not None:
        positive("dt", dt)

    alpha0 = float(angle_of_attack(v0[0], v0[1], theta(0.0)))
    lo, hi = coeffs.alpha_range
    if not lo <= alpha0 <= hi:
        raise OutOfRangeError(
            f"initial angle of attack {np.rad2deg(alpha0):.6g} deg (glide angle + pitch) is outside the valid "
            f"range [{np.rad2deg(lo):.6g}, {np.rad2deg(hi):.6g}] deg; change v0 or pitch"
        )

    if physical:
        k = scales.epsilon / scales.chord  # rho S / (2 m), 1/m
        g = scales.g

        def accel(t, vx, vz):
            v2 = vx * vx + vz * vz
            gam = glide_angle(vx, vz)
            cl, cd = coeffs.clcd(gam + theta(t), outside="extend")
            return (k * v2 * (cl * np.sin(gam) - cd * np.cos(gam)),       # eq 2.3
                    k * v2 * (cl * np.cos(gam) + cd * np.sin(gam)) - g)   # eq 2.4
    else:
        def accel(t, vx, vz):
            return cartesian_rhs(vx, vz, theta(t), coeffs, outside="extend")  # eq 2.5-2.6

    def rhs(t, y):
        ax, az = accel(t, y[2], y[3])
        return [y[2], y[3], float(ax), float(az)]

    events, names = [], []

    def add(fn, name, direction=-1.0):
        fn.terminal = True
        fn.direction = direction
        events.append(fn)
        names.append(name)

    if np.isfinite(lo):
        add(lambda t, y: angle_of_attack(y[2], y[3], theta(t)) - lo, "alpha_range")
    if np.isfinite(hi):
        add(lambda t, y: hi - angle_of_attack(y[2], y[3], theta(t)), "alpha_range")
    if height is not None:
        add(lambda t, y: y[1], "ground")
    if box is not None:
        (vxl, vxh), (vzl, vzh) = finite("box", box)
        if not (v0[0] >= vxl and v0[0] <= vxh and v0[1] >= vzl and v0[1] <= vzh):
            raise ParameterError(f"v0 = {v0.tolist()} lies outside the velocity box {np.asarray(box).tolist()}")
        add(lambda t, y: y[2] - vxl, "velocity_box")
        add(lambda t, y: vxh - y[2], "velocity_box")
        add(lambda t, y: y[3] - vzl, "velocity_box")
        add(lambda t, y: vzh - y[3], "velocity_box")

    t_eval = None
    if dt is not None:
        t_eval = np.arange(0.0, t_max, dt)
    sol = solve_ivp(rhs, (0.0, t_max), [x0, z0, v0[0], v0[1]], method="RK45", rtol=rtol, atol=atol,
                    events=events or None, t_eval=t_eval)
    if sol.status == -1:
        raise ParameterError(f"integration failed: {sol.message}")

    status, t_end, y_end = "time_limit", t_max, sol.y[:, -1]
    if sol.status == 1:
        first = min((te[0], i) for i, te in enumerate(sol.t_events) if te.size)
        t_end, i = first
        status = names[i]
        y_end = sol.y_events[i][0]
    t, y = sol.t, sol.y
    if dt is not None:
        keep = t < t_end
        t, y = t[keep], y[:, keep]
    if t[-1] != t_end:
        t = np.append(t, t_end)
        y = np.column_stack([y, y_end])
    else:
        y[:, -1] = y_end
    pitch_arr = np.array([theta(ti) for ti in t])
    gam = glide_angle(y[2], y[3])
    messages = {
        "alpha_range": "the angle of attack left the valid range of the coefficient data",
        "ground": "the glider reached the ground (z = 0)",
        "velocity_box": "the velocity left the box",
        "time_limit": "the time limit was reached",
    }
    return GlideResult(t, y[0], y[1], y[2], y[3], gam, gam + pitch_arr, pitch_arr, status,
                       f"{messages[status]} at t = {t_end:.6g}", "physical" if physical else "rescaled",
                       str(name), scales)
