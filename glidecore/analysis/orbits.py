"""Periodic orbits born at Hopf points: shooting with Newton, continued along the branch.

An orbit around the focus with angle of attack alpha_e (the continuation
parameter; pitch theta(alpha_e) = alpha_e - gamma*(alpha_e) is monotonic
between Hopf points) is found on the section gamma = gamma*, v = v* + s
(s > 0). Unknowns (s, T); equations Phi_T(x0(s)) - x0(s) = 0, with the
state-transition matrix M from the variational equations (analytic Jacobian
of :meth:`glidecore.runtime.system.GlideSystem.linearization`) and DOP853 at rtol 1e-11. The
branch is followed by pseudo-arclength continuation in (s, T, alpha_e),
so folds of the orbit branch are passed, until the amplitude returns to zero
(another Hopf point), the orbit leaves the data range, or the period grows
past ``t_max`` (approach to a homoclinic loop).

Floquet multipliers are the eigenvalues of M; one is 1 (up to the solver
tolerance), the other exp(int trace J dt); the orbit is stable when the other
has modulus < 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..integrate import TOLERANCES, Stop
from ..integrate.variational import solve_variational, variational_end
from ..species import system_of
from ..runtime.system import angle_of_attack, glide_angle
from .equilibria import branch_slopes, equilibrium_state
from .hopf import HopfPoint

RTOL, ATOL = TOLERANCES["orbits"]


#: a trial orbit whose angle of attack goes this far (rad) past the data range is abandoned (Newton overshoot)
ABANDON_MARGIN = 0.2


class _Diverged(Exception):
    pass


#: the speeds (rescaled) outside which a trial orbit is abandoned
SPEED_RANGE = (0.05, 20.0)


def _flow(system, pitch, x0, T):
    """Integrate the state, its state-transition matrix Phi and w = dx/d theta together (8 states; the
    variational system of :mod:`glidecore.integrate.variational`), with dense output.

    Raises _Diverged when the trajectory strays ABANDON_MARGIN past the data range or the speed leaves
    SPEED_RANGE (a Newton overshoot: the spline's continued end pieces are meaningless out there).
    """
    try:
        one = solve_variational(system, pitch, _start(x0), T, RTOL, ATOL, ABANDON_MARGIN, SPEED_RANGE)
    except ParameterError as e:  # the integrator failed: as much a lost iterate as a stray one
        raise _Diverged(str(e)) from None
    if one.stop is not Stop.TIME_LIMIT:
        raise _Diverged(one.sol.message)
    return one.sol


def _start(x0):
    """The flow's initial state: x0, Phi = I, w = 0."""
    return np.concatenate([x0, np.eye(2).ravel(), [0.0, 0.0]])


def _flow_end(system, pitch, x0, T):
    """The last state (8,) of :func:`_flow` (:func:`glidecore.integrate.variational.variational_end`: compiled where
    the integration layer allows it, the same stray rule); raises _Diverged as :func:`_flow` does. Returns
    (y, sol): sol is the dense solution on the Python path, None on the compiled one."""
    try:
        y, reached, why, sol = variational_end(system, pitch, _start(x0), T, RTOL, ATOL, ABANDON_MARGIN, SPEED_RANGE)
    except ParameterError as e:  # the integrator failed: as much a lost iterate as a stray one
        raise _Diverged(str(e)) from None
    if not reached:
        raise _Diverged(why)
    return y, sol


def _section(system, alpha_e):
    """Pitch, v* and the unit vector u from the origin through the focus at alpha_e (rad)."""
    g, th, v, vx, vz = (float(x) for x in equilibrium_state(system, alpha_e))
    return th, v, np.array([np.cos(g), -np.sin(g)])


def _section_derivatives(system, alpha_e, s):
    """d x0/d alpha_e and d theta/d alpha_e for x0 = (v* + s) u(gamma*), analytic (SI eq 1.2)."""
    g, _, v, *_ = (float(x) for x in equilibrium_state(system, alpha_e))
    dg, dth, dv = (float(x) for x in branch_slopes(system, alpha_e))
    u = np.array([np.cos(g), -np.sin(g)])
    du = np.array([-np.sin(g), -np.cos(g)]) * dg
    return dv * u + (v + s) * du, dth


def _residual(system, s, T, alpha_e):
    """R = Phi_T(x0) - x0, dR/d(s, T, alpha_e) (2x3), and the solution (dense) of the flow, None when the
    compiled flow gave only its last state (:func:`_flow_end`; :func:`_orbit` integrates again then)."""
    th, v, u = _section(system, alpha_e)
    x0 = (v + s) * u
    y, sol = _flow_end(system, th, x0, T)
    R = y[:2] - x0
    M = y[2:6].reshape(2, 2)
    f = system.rhs(0.0, y[:2], th, outside="extend")
    dx0, dth = _section_derivatives(system, alpha_e, s)
    d_alpha = M @ dx0 + y[6:8] * dth - dx0
    return R, np.column_stack([(M - np.eye(2)) @ u, f, d_alpha]), sol


@dataclass
class PeriodicOrbit:
    """One periodic orbit (angles in rad, rescaled time), found by Newton shooting on eq 2.5-2.6.

    Parameters
    ----------
    pitch : float
        Pitch angle theta (rad).
    alpha_e : float
        Angle of attack of the enclosed focus (rad).
    s : float
        Offset of the orbit's point from the focus on the section (rescaled speed).
    period : float
        The period (rescaled time).
    gamma_min, gamma_max : float
        Smallest and largest glide angle along the orbit (rad).
    alpha_min, alpha_max : float
        Smallest and largest angle of attack along the orbit (rad).
    multipliers : ndarray of complex, shape (2,)
        The Floquet multipliers (one is 1).
    stable : bool
        Whether the other multiplier lies inside the unit circle.
    x0 : ndarray, shape (2,)
        The orbit's point on the section, (vx, vz) rescaled.
    outside_data : bool
        True when the orbit reaches angles of attack outside the data range; only with
        ``continue_orbits(extrapolate=True)``.
    """

    pitch: float
    alpha_e: float
    s: float
    period: float
    gamma_min: float
    gamma_max: float
    alpha_min: float
    alpha_max: float
    multipliers: np.ndarray
    stable: bool
    x0: np.ndarray
    outside_data: bool = False

    def as_dict(self) -> dict:
        return {"pitch_deg": float(np.rad2deg(self.pitch)), "period": self.period,
                "gamma_min_deg": float(np.rad2deg(self.gamma_min)),
                "gamma_max_deg": float(np.rad2deg(self.gamma_max)),
                "floquet_multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers],
                "stable": bool(self.stable), "outside_data": bool(self.outside_data)}

    def _repr_html_(self) -> str:
        """The orbit's pitch, period, ranges of glide angle and angle of attack (deg), Floquet multipliers and
        stability (what Jupyter shows); rescaled time and speed."""
        from ..io.html_repr import key_value_table, repr_block

        d = np.rad2deg
        rows = [("pitch", d(self.pitch), "deg"), ("angle of attack of the focus", d(self.alpha_e), "deg"),
                ("offset s from the focus", self.s, "rescaled"), ("period", self.period, "rescaled time"),
                ("glide angle min, max", [d(self.gamma_min), d(self.gamma_max)], "deg"),
                ("angle of attack min, max", [d(self.alpha_min), d(self.alpha_max)], "deg"),
                ("Floquet multipliers", list(self.multipliers), ""), ("stable", bool(self.stable), ""),
                ("point on the section (vx, vz)", list(self.x0), "rescaled"),
                ("outside the data range", bool(self.outside_data), "")]
        return repr_block(f"Periodic orbit ({'stable' if self.stable else 'unstable'}) at pitch "
                          f"{d(self.pitch):.4f} deg", key_value_table(rows))


def _orbit(system, s, T, alpha_e, sol, n=400) -> PeriodicOrbit:
    """The orbit record from a converged (s, T, alpha_e) and the flow solution of its last residual (dense; when
    None, that flow is integrated again by :func:`_flow`, the one dense integration per converged orbit)."""
    th, v, u = _section(system, alpha_e)
    if sol is None:
        try:
            sol = _flow(system, th, (v + s) * u, T)
        except _Diverged as exc:  # the compiled flow reached T, the dense one strayed: not an orbit to report
            raise ParameterError(f"the orbit at alpha_e = {np.rad2deg(alpha_e):.4f} deg converged on the compiled "
                                 f"flow, but its dense flow strayed ({exc}); run with GLIDE_KERNELS=0") from None
    tt = np.linspace(0, min(T, sol.t[-1]), n)
    y = sol.sol(tt)
    g = glide_angle(y[0], y[1])
    a = angle_of_attack(y[0], y[1], th)
    M = sol.y[2:6, -1].reshape(2, 2)
    mu = np.linalg.eigvals(M)
    other = mu[np.argmax(np.abs(mu - 1.0))]
    inside = system.in_range(y[0], y[1], th)
    return PeriodicOrbit(float(th), float(alpha_e), float(s), float(T), float(g.min()), float(g.max()),
                         float(a.min()), float(a.max()), mu, bool(abs(other) < 1.0), (v + s) * u,
                         not bool(np.all(inside)))


#: an iterate whose offset from the focus falls below this fraction of the guess's has collapsed onto it
COLLAPSED = 1e-6


def shoot(system, alpha_e: float, s0: float, T0: float, tol: float = 1e-10,
          max_iter: int = 12) -> PeriodicOrbit:
    """Newton shooting for the orbit around the focus at ``alpha_e`` (rad) from a guess (s0, T0).

    Converged when |R| < ``tol`` and the last Newton step is below 1e3 ``tol``. The focus itself solves
    R = 0 for every period (a collapsed orbit, s = 0, where dR/dT vanishes); a Newton iterate that falls
    onto it is refused with a ParameterError saying so, never returned as an orbit. ``system``: a glide
    system, or anything :func:`glidecore.species.system_of` accepts.
    """
    system = system_of(system)
    s, T = float(s0), float(T0)
    for _ in range(max_iter):
        try:
            R, J, sol = _residual(system, s, T, alpha_e)
            if abs(s) < COLLAPSED * max(abs(float(s0)), 1e-300):
                raise ParameterError(f"shooting at alpha_e = {np.rad2deg(alpha_e):.4f} deg fell onto the focus "
                                     f"(offset {s:.2e} from a guess of {float(s0):.2e}): no orbit near the guess")
            step = np.linalg.solve(J[:, :2], -R)
        except (_Diverged, np.linalg.LinAlgError) as exc:
            raise ParameterError(f"shooting diverged at alpha_e = {np.rad2deg(alpha_e):.4f} deg: {exc}") from None
        if np.max(np.abs(R)) < tol and np.max(np.abs(step)) < 1e3 * tol:
            return _orbit(system, s, T, alpha_e, sol)
        s, T = s + step[0], T + step[1]
    raise ParameterError(f"shooting did not converge at alpha_e = {np.rad2deg(alpha_e):.4f} deg "
                         f"(|R| = {np.max(np.abs(R)):.2e})")


@dataclass
class OrbitBranch:
    """Periodic orbits continued from one Hopf point, in continuation order, and why it ended.

    Made by :func:`continue_orbits`; beside each orbit :meth:`as_dict` gives the prediction of SI eq
    6.42-6.43.

    Parameters
    ----------
    hopf : HopfPoint
        Where the branch starts.
    orbits : list of PeriodicOrbit
        The orbits in continuation order.
    end : str
        Why the branch ended, in words.
    other_hopf : HopfPoint or None
        The Hopf point at the other end, when the branch runs from one Hopf point to another.
    """

    hopf: HopfPoint
    orbits: list[PeriodicOrbit] = field(default_factory=list)
    end: str = ""
    #: the Hopf point at the other end, when the branch runs from one Hopf point to another
    other_hopf: HopfPoint | None = None

    def as_dict(self) -> dict:
        """JSON-ready (one item of ``glide orbits --json``): the Hopf point, why the branch ended, the
        orbits, and beside each the prediction of SI eq 6.42-6.43 (period, glide-angle amplitude)."""
        return {"hopf_pitch_deg": float(np.rad2deg(self.hopf.pitch)), "end": self.end,
                "other_hopf_pitch_deg": (float(np.rad2deg(self.other_hopf.pitch)) if self.other_hopf is not None
                                         else None),
                "hopf": self.hopf.as_dict(), "samples": [o.as_dict() for o in self.orbits],
                "predicted": [{"pitch_deg": float(np.rad2deg(o.pitch)), "period": self.hopf.period,
                               "gamma_amplitude_deg": float(np.rad2deg(self.hopf.amplitude(o.pitch)))}
                              for o in self.orbits]}

    #: most orbits :meth:`_repr_html_` lists (the rest are counted in the caption)
    HTML_ROWS = 10

    def _repr_html_(self) -> str:
        """Where the branch starts and ends, why it ended, the ranges over its orbits and the first orbits beside
        the prediction of SI eq 6.42-6.43 (what Jupyter shows); angles in deg, rescaled time."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        d = np.rad2deg
        orbits = self.orbits
        pitch = d(np.array([o.pitch for o in orbits], float))
        period = np.array([o.period for o in orbits], float)
        about = key_value_table([
            ("Hopf point's pitch", d(self.hopf.pitch), "deg"),
            ("other Hopf point's pitch", None if self.other_hopf is None else d(self.other_hopf.pitch), "deg"),
            ("ended", self.end, ""), ("orbits", len(orbits), ""),
            ("stable orbits", sum(bool(o.stable) for o in orbits), ""),
            ("pitch min, max", [pitch.min(), pitch.max()] if orbits else None, "deg"),
            ("period min, max", [period.min(), period.max()] if orbits else None, "rescaled time")])
        k = min(len(orbits), self.HTML_ROWS)
        table = html_table(
            [("pitch", "deg"), ("period", "rescaled time"), ("glide angle min", "deg"), ("glide angle max", "deg"),
             ("stable", ""), ("predicted period (SI 6.42)", "rescaled time"),
             ("predicted glide-angle amplitude (SI 6.43)", "deg")],
            [(d(o.pitch), o.period, d(o.gamma_min), d(o.gamma_max), bool(o.stable), self.hopf.period,
              float(d(self.hopf.amplitude(o.pitch)))) for o in orbits[:k]],
            caption=f"the first {k} of {len(orbits)} orbits" if len(orbits) > k else "the orbits")
        return repr_block(f"Branch of periodic orbits from the Hopf point at pitch {d(self.hopf.pitch):.4f} deg",
                          about, table)


def _correct(system, Xp, X, tangent, W, step, alpha_range, t_max):
    """Newton's corrector of one pseudo-arclength step from the prediction ``Xp`` (s, T, alpha_e) of the last
    orbit ``X``: at most 10 iterations, given up when the orbit leaves ``alpha_range`` or (0, ``t_max``] in
    period, diverges, or its Jacobian is singular. Returns (converged, the last iterate, its shooting solution)."""
    lo, hi = alpha_range
    sol = None
    r_prev = np.inf
    for _it in range(10):
        s, T, a = Xp
        if not (lo < a < hi) or T <= 0 or T > t_max:
            return False, Xp, sol
        try:
            R, J, sol = _residual(system, s, T, a)
        except _Diverged:
            return False, Xp, sol
        r_now = np.max(np.abs(R))
        if r_now > 2 * r_prev:  # Newton is diverging: retry with a smaller step
            return False, Xp, sol
        r_prev = r_now
        F = np.concatenate([R, [np.dot(W * (Xp - X), tangent) - step]])
        JJ = np.vstack([J, W * tangent])
        try:
            dX = np.linalg.solve(JJ, -F)
        except np.linalg.LinAlgError:
            return False, Xp, sol
        if r_now < 1e-10:  # Newton converges quadratically: the step would be ~|R| too
            return True, Xp, sol
        Xp = Xp + dX
    return False, Xp, sol


def continue_orbits(species, hopf: HopfPoint, ds: float = 0.01, max_steps: int = 400,
                    t_max: float = 200.0, start_amplitude: float = np.deg2rad(0.2),
                    extrapolate: bool = False) -> OrbitBranch:
    """Continue the periodic orbits from a Hopf point by pseudo-arclength in (s, T, alpha_e).

    The first orbit is shot from the Hopf prediction (period 2 pi/omega, radius
    of eq 6.42) on the side where the cycle exists. The branch ends when the
    amplitude falls back below that of the first orbit (another Hopf point),
    when an orbit leaves the data range, when the period exceeds ``t_max``, or
    when Newton fails at the smallest step.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    hopf : HopfPoint
        Where the branch starts (:func:`glidecore.analysis.hopf.hopf_point`).
    ds : float
        Base arclength step in the weighted (s, T, alpha_e) norm; steps adapt between ds/64 and 2 ds.
    max_steps : int
        Hard limit on continuation steps (each is a few shooting integrations).
    t_max : float
        Stop when the period (rescaled time) exceeds this (approach to a homoclinic loop).
    start_amplitude : float
        Predicted glide-angle amplitude (rad, eq 6.43) of the first orbit shot.
    extrapolate : bool
        Keep following orbits that reach angles of attack outside the data range
        (the spline's end pieces are continued). Off by default; such orbits have
        ``outside_data`` set and are not backed by data.

    Returns
    -------
    OrbitBranch
        The orbits found, with ``end`` saying why the branch stopped (a failure of Newton ends the branch,
        it is not raised).
    """
    system = system_of(species)
    out = OrbitBranch(hopf)
    # which way in alpha is "towards the cycle side" in pitch: d theta / d alpha at the Hopf point
    dth = float(branch_slopes(system, hopf.alpha)[1])
    sgn = np.sign(dth) * hopf.cycle_side
    if sgn == 0:
        out.end = "degenerate Hopf point"
        return out
    lo, hi = system.alpha_range
    # eq 6.43: amplitude 2 CL sqrt(-d/a dtheta)  ->  dtheta for the requested starting amplitude
    dtheta_start = (start_amplitude / (2 * hopf.cl)) ** 2 * abs(hopf.lyapunov / hopf.d)
    start_offset = min(dtheta_start / abs(dth), 0.02)
    a1 = hopf.alpha + sgn * start_offset
    th1 = float(equilibrium_state(system, a1)[1])
    s_guess = hopf.omega * float(np.sqrt(abs(-hopf.d / hopf.lyapunov * (th1 - hopf.pitch))))
    try:
        o = shoot(system, a1, s_guess, 2 * np.pi / hopf.omega)
    except (ParameterError, np.linalg.LinAlgError):
        out.end = "no orbit found near the Hopf point"
        return out
    out.orbits.append(o)
    X = np.array([o.s, o.period, a1])
    tangent = np.array([s_guess, 0.0, sgn * start_offset])
    tangent /= np.linalg.norm(tangent)
    W = np.array([1.0, 0.05, 1.0])  # weights: period varies on a larger scale than s and alpha
    step = ds
    for _ in range(max_steps):
        Xp = X + step * tangent / W
        if not lo < Xp[2] < hi:
            out.end = "the enclosed equilibrium reached the end of the data range"
            return out
        ok, Xp, sol = _correct(system, Xp, X, tangent, W, step, (lo, hi), t_max)
        if not ok:
            if step > ds / 64:
                step /= 2
                continue
            out.end = "continuation failed to converge"
            return out
        s, T, a = Xp
        if s < 1e-3 * out.orbits[0].s:
            # converged onto the trivial solution (the equilibrium, any T): the step jumped across
            # the end of the branch; retry smaller
            if step > ds / 64:
                step /= 2
                continue
            out.end = "amplitude returned to zero (another Hopf point)"
            return out
        if s < 0.5 * out.orbits[0].s:
            out.end = "amplitude returned to zero (another Hopf point)"
            return out
        try:
            o = _orbit(system, s, T, a, sol)
        except ParameterError as exc:
            out.end = f"continuation failed: {exc}"
            return out
        if not extrapolate and o.outside_data:
            out.end = "orbit left the data range of the coefficients"
            return out
        new_t = (Xp - X) * W
        tangent = new_t / np.linalg.norm(new_t)
        X = Xp
        out.orbits.append(o)
        if T > t_max:
            out.end = "period exceeded t_max (homoclinic approach)"
            return out
        step = min(step * 1.5, 2 * ds)
    out.end = "step limit reached"
    return out


def orbit_branches(species) -> list[OrbitBranch]:
    """The periodic-orbit branches of ``species``, each once: continued from its Hopf points in order of
    pitch (:func:`continue_orbits`); a branch that ends at another Hopf point (the amplitude returns to
    zero there) records it as ``other_hopf``, and that point is not continued again. Computed once per
    system (:meth:`~glidecore.runtime.system.GlideSystem.memo`), so once per coefficient model."""
    system = system_of(species)
    return system.memo("orbit_branches", lambda: _orbit_branches(system))


def _orbit_branches(system) -> list[OrbitBranch]:
    from .bifurcation import critical_points

    hopfs = sorted(critical_points(system).hopf, key=lambda h: h.pitch)
    done, branches = set(), []
    for i, h in enumerate(hopfs):
        if i in done:
            continue
        br = continue_orbits(system, h)
        if br.orbits and br.end.startswith("amplitude returned to zero"):
            last = br.orbits[-1].alpha_e
            j = min((k for k in range(len(hopfs)) if k != i), key=lambda k: abs(hopfs[k].alpha - last),
                    default=None)
            if j is not None and abs(hopfs[j].alpha - last) < 0.05:
                br.other_hopf = hopfs[j]
                done.add(j)
        branches.append(br)
    return branches


def orbits_at(species, pitch: float) -> list[PeriodicOrbit]:
    """The periodic orbits at pitch ``pitch`` (rad): on every Hopf point's branch that reaches this pitch,
    the orbit shot at the exact pitch (:func:`orbit_on_branch`).

    The branches are continued from every Hopf point once per system (:func:`continue_orbits`, kept with
    :meth:`~glidecore.GlideSystem.memo`), which can take tens of seconds the first time.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    pitch : float
        Pitch angle theta in radians.

    Returns
    -------
    list of PeriodicOrbit
        One per branch that reaches this pitch; empty if none.
    """
    system = system_of(species)
    found = []
    for br in orbit_branches(system):
        o = orbit_on_branch(system, br, pitch)
        if o is not None:
            found.append(o)
    return found


def orbit_on_branch(system, branch: OrbitBranch, pitch: float) -> PeriodicOrbit | None:
    """The orbit of ``branch`` at pitch ``pitch`` (rad), or None when the branch does not reach it.

    The guess is interpolated linearly in the focus's angle of attack between the two continued orbits that
    bracket it along the branch (the nearest orbit's own offset, taken as it is, lets Newton fall onto the
    focus close to a Hopf point, where the offset changes fastest), then :func:`shoot` at the exact pitch.
    """
    from scipy.optimize import brentq

    orbits = branch.orbits
    ps = [o.pitch for o in orbits]
    if len(ps) < 2 or not min(ps) <= pitch <= max(ps):
        return None
    k = next((i for i in range(len(orbits) - 1) if (ps[i] - pitch) * (ps[i + 1] - pitch) <= 0), None)
    if k is None:
        return None
    o, nxt = orbits[k], orbits[k + 1]
    lo, hi = sorted((o.alpha_e, nxt.alpha_e))

    def th(a):
        return float(equilibrium_state(system, a)[1]) - pitch

    while th(lo) * th(hi) > 0:  # widen until the bracket holds the focus at this pitch
        lo, hi = lo - (hi - lo), hi + (hi - lo)
    a = brentq(th, lo, hi, xtol=1e-14)
    w = 0.0 if nxt.alpha_e == o.alpha_e else (a - o.alpha_e) / (nxt.alpha_e - o.alpha_e)
    return shoot(system, a, o.s + w * (nxt.s - o.s), o.period + w * (nxt.period - o.period))


def orbit_curve(species, orbit: PeriodicOrbit, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """(vx, vz) at ``n`` times over one period of ``orbit``, from its section point (closed: the last point
    returns to the first to the shooting tolerance)."""
    system = system_of(species)
    sol = _flow(system, orbit.pitch, np.asarray(orbit.x0, float), orbit.period)
    y = sol.sol(np.linspace(0.0, orbit.period, n))
    return y[0], y[1]
