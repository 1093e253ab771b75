"""Terminal velocity manifolds: invariant manifolds of saddles and slow directions of nodes (SI 6.3-6.6).

Numerical manifolds are trajectories started a small distance ``delta`` from
the equilibrium along an eigenvector and integrated (DOP853, rtol 1e-12):

* saddle, unstable eigenvector, forward in time: the two branches of the
  unstable manifold, which run to the stable equilibria (the terminal velocity
  manifold of the paper);
* saddle, stable eigenvector, backward in time: the stable manifold, i.e. the
  separatrices between basins. (Paper SI section 5 has the directions of
  integration the other way round: forward integration traces the unstable
  branches, backward the stable ones.)
* stable node, slow eigenvector, backward in time: the slow direction
  continued away from the node.

Analytic approximations (SI 6.4, derived again here in general form). In
eigen-coordinates [psi, r] = E [x, y] (E = [e_1, e_2], e_1 the direction of the
manifold with eigenvalue l1, e_2 the other with l2), the system is
x' = l1 x + f(x, y), y' = l2 y + g(x, y) with f, g from the (corrected) Taylor
expansion of :mod:`glidecore.taylor`. The invariant manifold y = h(x) =
a x^2 + b x^3 + O(x^4) has::

    a = g20 / (2 l1 - l2)
    b = (g30 + g11 a - 2 a f20) / (3 l1 - l2)

which is the paper's a = d1/(2 lu - ls), b = (g1 - a (2 c1 - d2))/(3 lu - ls),
and the flow on it (eq 6.69-6.70) is x' = l1 x + f20 x^2 + (f11 a + f30) x^3.
All angles are radians, velocities rescaled.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..errors import ParameterError
from ..integrate import TOLERANCES, Stop, capture_events, data_range_event, dop853, solve_one
from ..species import coefficients_of, system_of
from ..runtime.system import acceleration_magnitude, to_cartesian, to_polar
from .equilibria import Equilibrium, equilibria
from .taylor import combine, polar_taylor, substitute

RTOL, ATOL = TOLERANCES["manifolds"]


@dataclass
class ManifoldApproximation:
    """Taylor approximation y = a x^2 + b x^3 of an invariant manifold through an equilibrium.

    Attributes: equilibrium, l1 (eigenvalue along the manifold), l2 (the other), E (2x2 matrix of unit
    eigenvectors [e_1, e_2] in (psi, r) = (gamma - gamma*, v - v*) coordinates), a, b (SI 6.4),
    flow (coefficients (l1, c2, c3) of x' = l1 x + c2 x^2 + c3 x^3 on the manifold, eq 6.69-6.70).
    """

    equilibrium: Equilibrium
    l1: float
    l2: float
    E: np.ndarray
    a: float
    b: float
    flow: tuple

    def polar(self, x, order: int = 3):
        """(gamma, v) on the approximation of ``order`` (1, 2 or 3) at manifold coordinates ``x``."""
        if order not in (1, 2, 3):
            raise ParameterError(f"order must be 1, 2 or 3, got {order}")
        x = np.asarray(x, float)
        y = (self.a * x * x if order >= 2 else 0.0 * x) + (self.b * x ** 3 if order == 3 else 0.0)
        psi = self.E[0, 0] * x + self.E[0, 1] * y
        r = self.E[1, 0] * x + self.E[1, 1] * y
        return self.equilibrium.gamma + psi, self.equilibrium.v + r

    def cartesian(self, x, order: int = 3):
        """(vx, vz) on the approximation of ``order`` at manifold coordinates ``x``."""
        return to_cartesian(*self.polar(x, order))

    def to_eigen(self, gamma, v):
        """Eigen-coordinates (x, y) of polar states (gamma, v)."""
        d = np.stack([np.asarray(gamma) - self.equilibrium.gamma, np.asarray(v) - self.equilibrium.v])
        xy = np.linalg.solve(self.E, d.reshape(2, -1)).reshape(d.shape)
        return xy[0], xy[1]

    def _repr_html_(self) -> str:
        """The equilibrium, the eigenvalues and the coefficients a, b with units (what Jupyter shows)."""
        from ..io.html_repr import key_value_table, repr_block

        e = self.equilibrium
        return repr_block(f"Manifold approximation at the {e.type} (glide angle {np.rad2deg(e.gamma):.4f} deg)",
                          key_value_table(_approximation_rows(self)))


def _approximation_rows(ap: ManifoldApproximation) -> list:
    """(quantity, value, unit) rows of an approximation, for the results' HTML."""
    e = ap.equilibrium
    return [("pitch", np.rad2deg(e.pitch), "deg"), ("glide angle", np.rad2deg(e.gamma), "deg"),
            ("vx", e.vx, "rescaled"), ("vz", e.vz, "rescaled"), ("type", e.type, ""),
            ("eigenvalue along the manifold", ap.l1, "1/rescaled time"),
            ("other eigenvalue", ap.l2, "1/rescaled time"),
            ("a (y = a x^2 + b x^3, SI 6.67)", ap.a, ""), ("b", ap.b, "")]


def _branch_rows(branches) -> list:
    """One row per manifold branch, for the results' HTML."""
    return [(b.kind, b.sign, int(b.t.size), float(b.t[-1]) if b.t.size else None,
             [float(b.vx[-1]), float(b.vz[-1])] if b.vx.size else None, b.end) for b in branches]


_BRANCH_COLUMNS = [("kind", ""), ("side", ""), ("samples", ""), ("t at the end", "rescaled time"),
                   ("vx, vz at the end", "rescaled"), ("end", "")]


def _unit(vec):
    vec = np.real_if_close(vec)
    vec = vec / np.linalg.norm(vec)
    return vec if vec[0] >= 0 else -vec


def approximate_manifold(system, eq: Equilibrium, which: str = "unstable") -> ManifoldApproximation:
    """Second- and third-order approximation of a manifold through a saddle or node (SI 6.3-6.4).

    Parameters
    ----------
    system : GlideSystem
        Or anything :func:`glidecore.species.system_of` accepts.
    eq : Equilibrium
        A saddle (``which`` 'unstable' or 'stable') or a node with real eigenvalues (``which`` 'slow' or
        'fast').
    """
    A, F1, F2, v = polar_taylor(system, eq.alpha)
    w, V = np.linalg.eig(A)
    if np.any(np.abs(np.imag(w)) > 0):
        raise ParameterError(f"the equilibrium at gamma = {np.rad2deg(eq.gamma):.3f} deg is a focus: "
                             "no real invariant directions")
    w = np.real(w)
    if which in ("unstable", "slow"):
        i = int(np.argmax(w))  # unstable: the positive one; slow: the one nearer zero (both negative)
    elif which in ("stable", "fast"):
        i = int(np.argmin(w))
    else:
        raise ParameterError(f"which must be 'unstable', 'stable', 'slow' or 'fast', got {which!r}")
    kinds = {"unstable": "saddle", "stable": "saddle", "slow": "node", "fast": "node"}
    if kinds[which] not in eq.type:
        raise ParameterError(f"which={which!r} needs a {kinds[which]}, but the equilibrium is a {eq.type}")
    j = 1 - i
    E = np.column_stack([_unit(V[:, i]), _unit(V[:, j])])
    l1, l2 = float(w[i]), float(w[j])
    G1, G2 = substitute(F1, E), substitute(F2, E)
    Ei = np.linalg.inv(E)
    f = combine(Ei[0, 0], G1, Ei[0, 1], G2)
    g = combine(Ei[1, 0], G1, Ei[1, 1], G2)
    c = lambda p, k: p.get(k, 0.0)  # noqa: E731
    a = c(g, (2, 0)) / (2 * l1 - l2)
    b = (c(g, (3, 0)) + c(g, (1, 1)) * a - 2 * a * c(f, (2, 0))) / (3 * l1 - l2)
    flow = (l1, c(f, (2, 0)), c(f, (1, 1)) * a + c(f, (3, 0)))
    return ManifoldApproximation(eq, l1, l2, E, float(a), float(b), flow)


@dataclass
class ManifoldBranch:
    """One branch of a numerically integrated manifold (rescaled units, angles in rad).

    Attributes: kind ('unstable', 'stable', 'slow'), sign (+1/-1: which side of the equilibrium), t
    (integration time, negative for backward branches), vx, vz, gamma, v, acceleration (|a| in units of
    g, eq 2.5-2.6), end (why the integration stopped).
    """

    kind: str
    sign: int
    t: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    end: str
    acceleration: np.ndarray = field(repr=False)

    @property
    def arclength(self) -> np.ndarray:
        """Arclength in the velocity plane from the start point (rescaled velocity)."""
        return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(self.vx), np.diff(self.vz)))])

    def as_dict(self, every: int = 1) -> dict:
        return {"kind": self.kind, "sign": self.sign, "end": self.end,
                "vx": self.vx[::every].tolist(), "vz": self.vz[::every].tolist(),
                "acceleration": self.acceleration[::every].tolist()}

    def _repr_html_(self) -> str:
        """The branch's length, end state and why it ended, with units (what Jupyter shows)."""
        from ..io.html_repr import html_table, repr_block

        return repr_block(f"Manifold branch ({self.kind}, side {self.sign:+d})",
                          html_table(_BRANCH_COLUMNS, _branch_rows([self])))


def _solve_branch(system, eq, which, sign, delta, t_max, targets=None, capture=1e-6):
    if sign not in (1, -1):
        raise ParameterError(f"sign must be +1 or -1, got {sign}")
    if not delta > 0:
        raise ParameterError(f"delta must be positive, got {delta}")
    ap = approximate_manifold(system, eq, which)
    x0 = np.array(ap.cartesian(sign * delta, order=3), float)
    direction = 1.0 if which == "unstable" else -1.0
    pitch = eq.pitch

    events = data_range_event(system, lambda t: pitch, velocity=(0, 1)) + capture_events(targets or [], capture)
    one = solve_one(system.integrand(pitch), (0.0, direction * t_max), x0, method="DOP853", rtol=RTOL, atol=ATOL,
                    events=events, dense_output=True)
    sol = one.sol
    end = f"|t| reached t_max = {t_max}"
    if one.stop is Stop.DATA_RANGE:
        end = "angle of attack left the data range"
    elif one.stop is Stop.CAPTURED:
        tgt = targets[one.event.target]
        end = f"reached the {tgt.type} at gamma = {np.rad2deg(tgt.gamma):.3f} deg"
    return sol, end


def integrate_manifold(system, eq: Equilibrium, which: str = "unstable", sign: int = 1,
                       delta: float = 1e-6, t_max: float = 40.0, n: int = 400,
                       targets: list[Equilibrium] | None = None, capture: float = 1e-6) -> ManifoldBranch:
    """Integrate one branch of the manifold ``which`` of ``eq`` from eq + sign*delta*(eigenvector).

    Starts on the 3rd-order approximation (so the start error is O(delta^4)). Unstable manifolds are
    integrated forward, stable and slow ones backward. Stops when the angle of attack leaves the data
    range, when the state comes within ``capture`` of one of ``targets`` (stable equilibria; forward
    only), or at |t| = ``t_max``. ``n`` output samples, spaced uniformly in time. ``system``: a glide
    system, or anything :func:`glidecore.species.system_of` accepts.
    """
    system = system_of(system)
    sol, end = _solve_branch(system, eq, which, sign, delta, t_max, targets, capture)
    t_end = sol.t[-1]
    t = np.linspace(0.0, t_end, n)
    y = sol.sol(t)
    acc = acceleration_magnitude(y[0], y[1], eq.pitch, system.coefficients, outside="nan")
    return ManifoldBranch(which, sign, t, y[0], y[1], end, acc)


@dataclass
class SaddleManifolds:
    """Both branches of the unstable and stable manifolds of one saddle, with the approximation.

    Made by :func:`saddle_manifolds` (SI section 5; the unstable branches approximate the terminal velocity
    manifold, SI section 6.4).

    Parameters
    ----------
    saddle : Equilibrium
        The saddle (angles in rad, velocities rescaled).
    approximation : ManifoldApproximation
        The Taylor approximation y = a x^2 + b x^3 of the unstable manifold (SI eq 6.67).
    unstable : list of ManifoldBranch
        The two unstable branches (sign +1 and -1), integrated forward in time.
    stable : list of ManifoldBranch
        The two stable branches, integrated backward in time (negative ``t``).
    """

    saddle: Equilibrium
    approximation: ManifoldApproximation
    unstable: list[ManifoldBranch]
    stable: list[ManifoldBranch]

    def as_dict(self, every: int = 1) -> dict:
        """JSON-ready (one item of ``glide manifolds --json``); every ``every``-th sample of the branches."""
        ap = self.approximation
        return {"saddle": self.saddle.as_dict(), "a": ap.a, "b": ap.b, "lambda_u": ap.l1, "lambda_s": ap.l2,
                "unstable": [b.as_dict(every=every) for b in self.unstable],
                "stable": [b.as_dict(every=every) for b in self.stable]}

    def _repr_html_(self) -> str:
        """The saddle, its approximation and the four branches with units (what Jupyter shows)."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        return repr_block(f"Manifolds of the saddle at glide angle {np.rad2deg(self.saddle.gamma):.4f} deg",
                          key_value_table(_approximation_rows(self.approximation), caption="saddle"),
                          html_table(_BRANCH_COLUMNS, _branch_rows(self.unstable + self.stable),
                                     caption="branches (unstable forward, stable backward in time)"))


def saddle_manifolds(species, pitch: float, t_max: float = 40.0, n: int = 400, box=None,
                     delta: float = 1e-6, capture: float = 1e-6) -> list[SaddleManifolds]:
    """Unstable and stable manifolds of every saddle at pitch ``pitch`` (rad) (SI section 5).

    ``species`` is a glide system, or a species id, Species or coefficient model. Without ``box``, each branch is one
    :func:`integrate_manifold` (``n`` samples uniform in time). With ``box`` = (vx_min, vx_max, vz_min,
    vz_max) all branches of all saddles are integrated together by :func:`glidecore.integrate.dop853.solve_glides`
    (the same DOP853 at rtol 1e-12, each branch with its own steps) and also stop at the box edge; their
    samples are the integrator's steps with cubic Hermite points between, at most 0.005 apart (for
    drawing a velocity polar diagram).

    Each branch starts ``delta`` from the saddle on the third-order approximation of its manifold; the
    unstable branches run forward in time and the stable ones backward (see the paper notes: the SI
    swaps the two), until |t| = ``t_max``, the edge of the data range, a stable equilibrium (forward only)
    or the box.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    pitch : float
        Pitch angle theta in radians.
    t_max : float
        Longest integration time per branch (rescaled).
    n : int
        Samples per branch without ``box``.
    box : (float, float, float, float), optional
        The velocity box (vx_min, vx_max, vz_min, vz_max), rescaled.
    delta : float
        Offset of each start from the saddle (manifold coordinate, rescaled); positive.
    capture : float
        Distance (rescaled velocity) from a stable equilibrium at which an unstable branch stops.

    Returns
    -------
    list of SaddleManifolds
        One per saddle at this pitch, in order of glide angle; empty without a saddle.

    Raises
    ------
    ParameterError
        A non-positive ``delta``, a pitch that is not finite.
    """
    system = system_of(species)
    eqs = equilibria(system, pitch)
    attractors = [e for e in eqs if e.type.startswith("stable")]
    saddles = [e for e in eqs if e.type == "saddle"]
    if box is not None:
        return _manifolds_together(system, [(pitch, saddles, attractors)], t_max, box, delta, capture)[0]
    out = []
    for e in saddles:
        un = [integrate_manifold(system, e, "unstable", s, t_max=t_max, n=n, targets=attractors) for s in (1, -1)]
        st = [integrate_manifold(system, e, "stable", s, t_max=t_max, n=n) for s in (1, -1)]
        out.append(SaddleManifolds(e, approximate_manifold(system, e, "unstable"), un, st))
    return out


def saddle_manifolds_at_pitches(species, pitches, box, t_max: float = 40.0, delta: float = 1e-6,
                                capture: float = 1e-6) -> list[list[SaddleManifolds]]:
    """:func:`saddle_manifolds` with ``box`` at each of ``pitches`` (rad), all branches of all pitches
    integrated together (one :func:`glidecore.integrate.dop853.solve_glides`, each branch with its pitch): the
    same branches as pitch by pitch, in a fraction of the time (the report's slider frames)."""
    system = system_of(species)
    jobs = []
    for p in pitches:
        eqs = equilibria(system, p)
        jobs.append((p, [e for e in eqs if e.type == "saddle"], [e for e in eqs if e.type.startswith("stable")]))
    return _manifolds_together(system, jobs, t_max, box, delta, capture)


def _manifolds_together(system, jobs, t_max, box, delta, capture):
    """The branches of every saddle of every (pitch, saddles, attractors) of ``jobs``: a list per job."""
    starts, kinds, signs, owner, aps = [], [], [], [], []
    for j, (pitch, saddles, attractors) in enumerate(jobs):
        for e in saddles:
            ap_u, ap_s = approximate_manifold(system, e, "unstable"), approximate_manifold(system, e, "stable")
            aps.append(ap_u)
            for kind, ap in (("unstable", ap_u), ("stable", ap_s)):
                for sign in (1, -1):
                    starts.append(np.array(ap.cartesian(sign * delta, order=3), float))
                    kinds.append(kind)
                    signs.append(sign)
                    owner.append(j)
    if not starts:
        return [[] for _ in jobs]
    y0 = np.array(starts).T
    direction = np.array([1.0 if k == "unstable" else -1.0 for k in kinds])
    pitch_of = np.array([jobs[j][0] for j in owner], float)
    # each branch's attractors (padded with inf: never within the capture distance)
    k_max = max(len(a) for _, _, a in jobs)
    tg = np.full((len(owner), k_max, 2), np.inf)
    for c, j in enumerate(owner):
        for k, a in enumerate(jobs[j][2]):
            tg[c, k] = a.vx, a.vz
    # each branch's direction of time and pitch ride along (the compiled DOP853 where there is one, else the
    # numpy loop); forward (unstable) branches also stop at an attractor
    sol = dop853.solve_glides(system, y0, pitch_of, t_max, RTOL, ATOL, box=box, direction=direction,
                              targets=tg if k_max else None, capture=capture)
    branches = []
    for k in range(y0.shape[1]):
        pitch, _, attractors = jobs[owner[k]]
        t, y = dop853.hermite(sol.t[k], sol.y[k][:2], sol.f[k][:2], 0.005)
        vx, vz = y
        near = np.hypot(vx[-1] - tg[k, :len(attractors), 0], vz[-1] - tg[k, :len(attractors), 1])
        if sol.status[k] != dop853.MARGIN:
            end = f"|t| reached t_max = {t_max}"
        elif system.range_margin(vx[-1], vz[-1], pitch) <= 1e-12:
            end = "angle of attack left the data range"
        elif kinds[k] == "unstable" and near.size and np.min(near) <= 2 * capture:
            a = attractors[int(np.argmin(near))]
            end = f"reached the {a.type} at gamma = {np.rad2deg(a.gamma):.3f} deg"
        else:
            end = "left the box"
        acc = acceleration_magnitude(vx, vz, pitch, system.coefficients, outside="nan")
        branches.append(ManifoldBranch(kinds[k], signs[k], t * direction[k], vx, vz, end, acc))
    out, i = [], 0
    for pitch, saddles, _ in jobs:
        out.append([SaddleManifolds(e, aps[i + n], branches[4 * (i + n):4 * (i + n) + 2],
                                    branches[4 * (i + n) + 2:4 * (i + n) + 4]) for n, e in enumerate(saddles)])
        i += len(saddles)
    return out


def slow_directions(species, pitch: float, t_max: float = 1.0, n: int = 200) -> list[ManifoldBranch]:
    """The slow eigendirection of every stable node at ``pitch`` (rad), continued backward in time.

    Backward in time the fast direction grows faster than the slow one, so the continued curve is one
    of the many trajectories tangent to the slow direction; ``t_max`` is kept short (1 rescaled time
    unit) so that the curve stays a faithful picture of where trajectories collapse (the less-stable
    direction of a stable node approximates the terminal velocity manifold, paper section 3.1, SI section
    6.3).

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    pitch : float
        Pitch angle theta in radians.
    t_max : float
        Backward integration time (rescaled).
    n : int
        Samples per branch.

    Returns
    -------
    list of ManifoldBranch
        Two branches (sign +1, -1) of kind 'slow' per stable node with distinct eigenvalues; empty without one.
    """
    system = system_of(species)
    out = []
    for e in equilibria(system, pitch):
        ev = e.eigenvalues
        if e.type == "stable node" and abs(ev[0] - ev[1]) > 1e-9 * abs(ev[0]):
            out.extend(integrate_manifold(system, e, "slow", s, t_max=t_max, n=n) for s in (1, -1))
    return out


def approximation_errors(system, saddle: Equilibrium, x_values, sign: int = 1) -> dict:
    """Distance between the 1st/2nd/3rd-order approximations and the numerical unstable manifold.

    For each |x| in ``x_values`` (manifold coordinate along the unit unstable eigenvector, in the
    (psi, r) plane), the transverse coordinate y of the integrated manifold is found by interpolation
    and compared with 0, a x^2 and a x^2 + b x^3. Returns {'x', 'order1', 'order2', 'order3'} arrays.
    """
    system = system_of(system)
    ap = approximate_manifold(system, saddle, "unstable")
    xs = sign * np.abs(np.asarray(x_values, float))
    sol, _ = _solve_branch(system, saddle, "unstable", sign, float(np.min(np.abs(xs))) * 1e-3, 20.0)

    def eigen(t):
        y = sol.sol(t)
        return ap.to_eigen(*to_polar(y[0], y[1]))

    tt = np.linspace(0.0, sol.t[-1], 4001)
    xt = eigen(tt)[0]
    yi = []
    for xv in xs:
        k = int(np.flatnonzero(np.sign(xt - xv) != np.sign(xt[0] - xv))[0])
        t_hit = brentq(lambda t: float(eigen(t)[0]) - xv, tt[k - 1], tt[k], xtol=1e-15)
        yi.append(float(eigen(t_hit)[1]))
    yi = np.array(yi)
    return {"x": xs, "order1": np.abs(yi), "order2": np.abs(yi - ap.a * xs ** 2),
            "order3": np.abs(yi - ap.a * xs ** 2 - ap.b * xs ** 3)}


def acceleration_along(system, approx: ManifoldApproximation, x, order: int = 3) -> np.ndarray:
    """|acceleration| (units of g, rescaled) at the points of the ``order`` approximation (SI figure 3)."""
    vx, vz = approx.cartesian(x, order)
    return acceleration_magnitude(vx, vz, approx.equilibrium.pitch, coefficients_of(system), outside="nan")
