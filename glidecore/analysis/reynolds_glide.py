"""One glide of a Reynolds-number-dependent glider, integrated in time: :func:`simulate_family` (issue 33).

The equations are :func:`glidecore.simulate`'s, in the same Cartesian form and with the same states, units,
integrator (solve_ivp RK45, rtol 1e-10, atol 1e-12), stops and :class:`~glidecore.simulation.GlideResult`;
only CL and CD are taken at the Reynolds number of the speed:

    rescaled (eq 2.5-2.6)   vx' = -v (CL vz + CD vx),  vz' = v (CL vx - CD vz) - 1,   Re = Re* v,
    physical (eq 2.3-2.4)   vx' = k v^2 (CL sin(gamma) - CD cos(gamma)), ...,         Re = rho v c / mu,

with Re* = rho c V* / mu (V* = sqrt(c g / epsilon), epsilon = rho c S / (2 m)), so that both are the same
glide (Re* v-hat = rho |v| c / mu). In polar form these are :func:`glidecore.analysis.reynolds.rhs`. The
system is :class:`glidecore.runtime.reynolds.ReynoldsGlideSystem` over the library's family
(:class:`FamilyCoefficients`: the members' fitted splines and the family's weights in ln Re, as
:class:`~glidecore.aero.reynolds.ReynoldsFamily` evaluates them).

A glide also stops where its speed's Reynolds number leaves the family's range [Re_1, Re_n] (no data there):
the status is then ``'alpha_range'`` (:attr:`~glidecore.integrate.Stop.DATA_RANGE`, the family's data range)
and the message says that the Reynolds number left it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import finite, positive
from ..errors import OutOfRangeError, ParameterError
from ..integrate import STOP_REASONS, Stop, StopEvent, data_range_event, ground_event, solve_one
from ..runtime.reynolds import LOG_RE_TOL, ReynoldsGlideSystem
from ..runtime.system import check_pitch, glide_angle
from ..scaling import G, RHO_AIR, Scales
from ..simulation import ATOL, MAX_STEPS, RTOL, GlideResult, checked_job
from .reynolds import MU_AIR, reynolds_scale


@dataclass(frozen=True)
class GliderSize:
    """An animal's size and its air: mass (kg), projected area S (m^2), chord c (m), rho (kg/m^3), the air's
    dynamic viscosity mu (Pa s) and g (m/s^2).

    Attributes
    ----------
    scales : Scales
        epsilon = rho c S / (2 m) (eq 2.4), chord and g.
    re_star : float
        Re* = rho c V* / mu, the Reynolds number of the rescaled speed 1.
    re_per_m_s : float
        rho c / mu (s/m): the Reynolds number per m/s of airspeed.
    """

    mass: float
    area: float
    chord: float
    rho: float = RHO_AIR
    mu: float = MU_AIR
    g: float = G

    def __post_init__(self):
        for name, unit in (("mass", "kg"), ("area", "m^2"), ("chord", "m"), ("rho", "kg/m^3"), ("mu", "Pa s"),
                           ("g", "m/s^2")):
            object.__setattr__(self, name, positive(name, getattr(self, name), unit))

    @property
    def scales(self) -> Scales:
        return Scales.from_mass_area(self.mass, self.chord, self.area, self.rho, self.g)

    @property
    def re_star(self) -> float:
        return reynolds_scale(self.chord, self.scales.velocity, self.rho, self.mu)

    @property
    def re_per_m_s(self) -> float:
        return self.rho * self.chord / self.mu

    def as_dict(self) -> dict:
        return {"mass": self.mass, "area": self.area, "chord": self.chord, "rho": self.rho, "mu": self.mu,
                "g": self.g}


class FamilyCoefficients:
    """A :class:`~glidecore.aero.reynolds.ReynoldsFamily` in the interface of
    :class:`~glidecore.runtime.reynolds.ReynoldsGlideSystem`: CL, CD = sum_i w_i(ln Re) (CL_i, CD_i)(alpha), with
    the family's own weights and members (so the same numbers as ``family.clcd``).

    ``outside`` applies to the angle as for the members ('raise', 'nan', 'extend'); a Reynolds number outside
    the family's range is refused with 'raise' and otherwise held at the nearest end (an integrator's trial
    stages just past the edge, before its stop event ends the glide there).
    """

    def __init__(self, family):
        self.family = family
        self.name = family.name
        self.alpha_min, self.alpha_max = family.alpha_min, family.alpha_max
        self.reynolds_range = (float(family.reynolds[0]), float(family.reynolds[-1]))
        self._lo, self._hi = float(np.log(family.reynolds[0])), float(np.log(family.reynolds[-1]))

    @property
    def alpha_range(self) -> tuple[float, float]:
        return (self.alpha_min, self.alpha_max)

    def log_re_margin(self, reynolds):
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.log(np.asarray(reynolds, dtype=float))
        m = np.minimum(x - self._lo, self._hi - x)
        return float(m) if m.ndim == 0 else m

    def clcd_re(self, alpha, reynolds, outside: str = "raise"):
        r = np.asarray(reynolds, dtype=float)
        if outside != "raise":
            r = np.clip(r, *self.reynolds_range)
        w = self.family.weights(r)  # raises outside the range
        cl = cd = 0.0
        for wi, m in zip(w, self.family.models):
            a, b = m.clcd(alpha, outside=outside)
            cl, cd = cl + wi * a, cd + wi * b
        if np.ndim(cl) == 0:
            return float(cl), float(cd)
        return cl, cd


def _step_limit(max_steps: int) -> StopEvent:
    """A stop after ``max_steps`` accepted steps (as :func:`glidecore.simulate`'s): solve_ivp calls an event once
    per accepted step, and during its root finding only after the event has fired."""
    count = {"steps": 0, "t_limit": None}

    def step_limit(t, y):
        if count["t_limit"] is None:
            count["steps"] += 1
            if count["steps"] <= max_steps:
                return 1.0
            count["t_limit"] = t
        return count["t_limit"] - t

    return StopEvent(Stop.STEP_LIMIT, step_limit)


def _pieces(system, pitch, y0, t_max: float, dt, breaks, events, rtol: float, atol: float):
    """The glide integrated piece by piece between the pitch's jumps ``breaks``: (t, y, the last piece's
    OneSolution); the samples before each piece's end, then the end once."""
    grid = None if dt is None else np.append(np.arange(0.0, t_max, dt), t_max)
    edges = [0.0] + sorted({float(b) for b in finite("breaks", list(breaks or ())) if 0.0 < b < t_max}) + [t_max]
    ts, ys = [], []
    base = pitch
    for k, (ta, tb) in enumerate(zip(edges[:-1], edges[1:])):  # one integration per piece between the jumps
        if callable(base) and len(edges) > 2:
            # on [ta, tb] the piece's own pitch: at its end the value just before the jump (its left limit)
            left = tb if k == len(edges) - 2 else float(np.nextafter(tb, -np.inf))
            system.set_pitch(lambda t, _a=ta, _b=left: base(min(max(t, _a), _b)))
        t_eval = None if grid is None else grid[(grid >= ta) & (grid <= tb)]
        sol = solve_one(system.integrand(), (ta, tb), y0, method="RK45", rtol=rtol, atol=atol, events=events,
                        t_eval=t_eval)
        t, y = sol.sol.t, sol.sol.y
        keep = t < sol.t_end  # the samples before where this piece ended; the end is added once, below
        ts.append(t[keep])
        ys.append(y[:, keep])
        y0 = sol.y_end
        if sol.stop is not Stop.TIME_LIMIT:
            break
    system.set_pitch(base)
    t, y = np.concatenate(ts + [[sol.t_end]]), np.column_stack(ys + [sol.y_end[:, None]])
    return t, y, sol


def family_system(family, size: GliderSize, physical: bool = False, pitch=0.0) -> ReynoldsGlideSystem:
    """The glide system of ``family`` at ``size``: rescaled with Re = Re* v, or physical with Re = rho v c / mu."""
    coeffs = FamilyCoefficients(family)
    if physical:
        return ReynoldsGlideSystem(coeffs, size.re_per_m_s, "physical", size.scales, mass=size.mass, pitch=pitch)
    return ReynoldsGlideSystem(coeffs, size.re_star, pitch=pitch)


def simulate_family(family, size: GliderSize, v0, pitch=0.0, *, t_max: float | None = None, physical: bool = False,
                    height: float | None = None, x0: float = 0.0, dt: float | None = None, rtol: float = RTOL,
                    atol: float = ATOL, max_steps: int = MAX_STEPS, breaks=(), force: bool = False) -> GlideResult:
    """Integrate one glide of a Reynolds family (the module docstring's equations).

    Parameters
    ----------
    family : ReynoldsFamily
        CL(alpha, Re), CD(alpha, Re).
    size : GliderSize
        The animal's size and air (they fix Re*, and the units of a physical glide).
    v0 : (float, float)
        Launch velocity (vx, vz): rescaled, or m/s when ``physical``.
    pitch : float or callable
        Pitch theta in radians (within +-pi/2), constant or a function of time (in the result's units).
    t_max, physical, height, x0, dt, rtol, atol, max_steps, force
        As :func:`glidecore.simulate` (t_max default: rescaled 30, in s when physical).
    breaks : sequence of float
        Times where a pitch function jumps (in the result's units): the integration restarts there, so that no
        step straddles a jump: the glide an FMU host's input held over each communication step gives. On each
        piece the pitch is ``pitch(t)``, at its end the value just before the jump.

    Returns
    -------
    GlideResult
        States t, x, z, vx, vz and gamma, alpha, pitch as :func:`glidecore.simulate` gives them; ``species`` is
        the family's name, ``scales`` the size's (physical).

    Raises
    ------
    ParameterError
        As :func:`glidecore.simulate`; a size that is not a :class:`GliderSize`.
    OutOfRangeError
        A launch whose angle of attack or Reynolds number lies outside the family's data.
    """
    if not isinstance(size, GliderSize):
        raise ParameterError(f"size must be a GliderSize(mass, area, chord, rho, mu, g), got {type(size).__name__}")
    if not callable(pitch):
        pitch = check_pitch(pitch)
    system = family_system(family, size, physical, pitch)
    v0, x0, t_max, z0 = checked_job(v0, x0, t_max, physical, size.scales, rtol, atol, max_steps, height, dt,
                                    force)
    theta = system.pitch_at
    coeffs = system.coefficients
    vx0, vz0 = float(v0[0]), float(v0[1])
    if system.reynolds_margin(vx0, vz0) < -LOG_RE_TOL:
        lo, hi = coeffs.reynolds_range
        raise OutOfRangeError(f"the launch's Reynolds number {system.reynolds(vx0, vz0):.6g} is outside the family "
                              f"{family.name} [{lo:.6g}, {hi:.6g}]; change v0 or the size")
    if system.range_margin(vx0, vz0, theta(0.0)) < 0.0:
        lo, hi = np.rad2deg(coeffs.alpha_range)
        raise OutOfRangeError(f"initial angle of attack {np.rad2deg(glide_angle(vx0, vz0) + theta(0.0)):.6g} deg "
                              f"(glide angle + pitch) is outside the valid range [{lo:.6g}, {hi:.6g}] deg; change v0 "
                              "or pitch")
    re_event = StopEvent(Stop.DATA_RANGE, lambda t, y: system.reynolds_margin(y[2], y[3]))
    events = data_range_event(system, theta) + (ground_event(system) if height is not None else [])
    events += [re_event, _step_limit(max_steps)]
    t, y, sol = _pieces(system, pitch, [x0, z0, vx0, vz0], t_max, dt, breaks, events, rtol, atol)
    pitch_arr = np.array([theta(ti) for ti in t])
    gam = glide_angle(y[2], y[3])
    if sol.event is re_event:
        lo, hi = coeffs.reynolds_range
        msg = f"the Reynolds number left the family's range [{lo:.6g}, {hi:.6g}] at t = {sol.t_end:.6g}"
    elif sol.stop is Stop.STEP_LIMIT:
        msg = f"{STOP_REASONS[sol.stop]}: {max_steps} steps took the glide to t = {sol.t_end:.6g} of t_max = {t_max:.6g}"
    else:
        msg = f"{STOP_REASONS[sol.stop]} at t = {sol.t_end:.6g}"
    res = GlideResult(t, y[0], y[1], y[2], y[3], gam, gam + pitch_arr, pitch_arr, sol.stop, msg, system.units,
                      family.name, size.scales if physical else None)
    return res


__all__ = ["GliderSize", "FamilyCoefficients", "family_system", "simulate_family"]
