"""Equilibrium glides: the exact branch, stability, and the equilibria at a pitch.

At an equilibrium CL/CD = cot(gamma*) (eq 2.9) and alpha* = gamma* + theta,
so every equilibrium of every pitch lies on one curve parameterised by the
angle of attack (radians) over the part of the valid range where CL > 0::

    gamma*(alpha) = atan2(CD, CL)
    theta(alpha)  = alpha - gamma*(alpha)
    v*(alpha)     = (CL^2 + CD^2)^(-1/4)                         (SI eq 1.2)

Stability (eq 2.10-2.12)::

    lambda = CD / (2 (CL^2+CD^2)^(1/4)) * (-tau +- sqrt(tau^2 - 8 Delta))
    tau    = CL'/CD + 3
    Delta  = (CL/CD)' + (CL/CD)^2 + 1

Delta < 0 saddle; Delta > 0 and tau > 0 stable (node if tau^2 >= 8 Delta,
else focus); Delta > 0 and tau < 0 unstable. Delta is proportional to
d theta / d alpha, so folds of the branch are exactly Delta = 0, and the pitch
sensitivity is d gamma*/d theta = g'/(1 - g') with g' = d gamma*/d alpha.

Every function takes the glide system (or anything :func:`glidecore.species.system_of` accepts: a species
id, file, Species or coefficient model) and resolves it once; the branch's intervals and samples are kept
on the system (:meth:`~glidecore.runtime.system.GlideSystem.memo`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..checks import finite
from ..errors import ParameterError
from ..runtime.system import GlideSystem
from ..species import coefficients_of, system_of
#: pitch span (rad) used for a model with no angle-of-attack limits (constant coefficients)
UNBOUNDED_PITCH_SPAN = (np.deg2rad(-60.0), np.deg2rad(60.0))
XTOL = 1e-14  # brentq absolute tolerance on alpha (rad); results are good to ~1e-13 rad


def classify(tau, delta):
    """Equilibrium type from tau and Delta (eq 2.11-2.12), vectorised; degenerate cases are named too."""
    tau = np.asarray(tau, float)
    delta = np.asarray(delta, float)
    out = np.full(np.broadcast(tau, delta).shape, "", dtype=object)
    stable = tau > 0
    node = tau * tau >= 8 * delta
    out[(delta < 0)] = "saddle"
    pos = delta > 0
    out[pos & stable & node] = "stable node"
    out[pos & stable & ~node] = "stable focus"
    out[pos & (tau < 0) & node] = "unstable node"
    out[pos & (tau < 0) & ~node] = "unstable focus"
    out[pos & (tau == 0)] = "centre (Hopf point)"
    out[delta == 0] = "degenerate (fold)"
    return out if out.shape else out.item()


def branch_slopes(system, alpha):
    """Derivatives along the branch with respect to alpha (rad): d gamma*/d alpha, d theta/d alpha, d v*/d alpha.

    From gamma* = atan2(CD, CL) and v* = (CL^2 + CD^2)^(-1/4) (SI eq 1.2); d theta/d alpha = 1 - d gamma*/d alpha.
    """
    return _slopes(*_first_derivatives(system, alpha))


def _first_derivatives(system, alpha):
    """CL, CD, CL', CD' at ``alpha`` (rad): the one evaluation the branch's quantities are computed from."""
    cl, cd = coefficients_of(system).derivatives(alpha, order=1)
    return cl[0], cd[0], cl[1], cd[1]


def _slopes(L, D, Lp, Dp):
    s = L * L + D * D
    g_p = (L * Dp - D * Lp) / s
    return g_p, 1.0 - g_p, -(L * Lp + D * Dp) / (2.0 * s ** 1.25)


def tau_delta(system, alpha):
    """tau and Delta of eq 2.11-2.12 only (cheap; for root finding), at angles of attack ``alpha`` (rad)."""
    L, D, Lp, Dp = _first_derivatives(system, alpha)
    return Lp / D + 3.0, (Lp * D - L * Dp) / (D * D) + (L / D) ** 2 + 1.0


def stability(system, alpha):
    """tau, Delta, both eigenvalues (eq 2.10) and the type at equilibria with angle of attack ``alpha`` (rad).

    Returns
    -------
    dict of ndarray
        'tau', 'delta', 'eigenvalues' (complex, shape alpha.shape + (2,), + root first),
        'type', 'sensitivity' (d gamma*/d theta), 'jacobian' (polar, SI eq 1.1, shape (2, 2) + alpha.shape).
    """
    L, D, Lp, Dp = _first_derivatives(system, alpha)
    tau = Lp / D + 3.0
    ratio_p = (Lp * D - L * Dp) / (D * D)
    delta = ratio_p + (L / D) ** 2 + 1.0
    s = L * L + D * D
    pref = D / (2.0 * s ** 0.25)
    root = np.sqrt((tau * tau - 8.0 * delta).astype(complex))
    eig = np.stack([pref * (-tau + root), pref * (-tau - root)], axis=-1)
    g_p, th_p, _ = _slopes(L, D, Lp, Dp)
    with np.errstate(divide="ignore", invalid="ignore"):
        sens = g_p / th_p
    v = s ** -0.25
    jac = np.array([[-v * (Lp + D), -2.0 * L], [v * v * (L - Dp), -2.0 * v * D]])
    return {"tau": tau, "delta": delta, "eigenvalues": eig, "type": classify(tau, delta),
            "sensitivity": sens, "jacobian": jac}


def equilibrium_state(system, alpha):
    """gamma* (rad), theta (rad), v*, vx*, vz* on the branch at angle of attack ``alpha`` (rad)."""
    L, D = coefficients_of(system).clcd(alpha)
    gamma = np.arctan2(D, L)
    v = (L * L + D * D) ** -0.25
    return gamma, np.asarray(alpha) - gamma, v, v * np.cos(gamma), -v * np.sin(gamma)


def branch_intervals(system, n_grid: int = 4001) -> list[tuple[float, float, str, str]]:
    """Sub-intervals of the valid alpha range (rad) where CL > 0, with what ends each.

    Each item is (lo, hi, why_lo, why_hi); why is 'data range' or 'CL = 0'. Computed once per system.
    """
    system = system_of(system)
    return list(system.memo(("branch_intervals", int(n_grid)), lambda: _branch_intervals(system.coefficients,
                                                                                          int(n_grid))))


def _branch_intervals(coeffs, n_grid: int) -> list[tuple[float, float, str, str]]:
    if not np.isfinite(coeffs.alpha_min):
        L, D = coeffs.clcd(0.0)
        if L <= 0:
            raise ParameterError(f"constant CL = {L} is not positive: no equilibrium glide exists")
        g = float(np.arctan2(D, L))
        return [(g + UNBOUNDED_PITCH_SPAN[0], g + UNBOUNDED_PITCH_SPAN[1], "pitch span", "pitch span")]
    a = np.linspace(coeffs.alpha_min, coeffs.alpha_max, n_grid)
    cl = coeffs.cl(a)
    out, i = [], 0
    f = lambda x: float(coeffs.cl(x))  # noqa: E731
    while i < a.size:
        if cl[i] <= 0:
            i += 1
            continue
        j = i
        while j + 1 < a.size and cl[j + 1] > 0:
            j += 1
        lo = a[0] if i == 0 else brentq(f, a[i - 1], a[i], xtol=XTOL)
        hi = a[-1] if j == a.size - 1 else brentq(f, a[j], a[j + 1], xtol=XTOL)
        out.append((float(lo), float(hi), "data range" if i == 0 else "CL = 0",
                    "data range" if j == a.size - 1 else "CL = 0"))
        i = j + 1
    return out


@dataclass
class EquilibriumBranch:
    """Samples of the equilibrium branch (angles in radians, velocities rescaled), made by :func:`branch`.

    Every equilibrium of every pitch lies on this one curve of alpha: CL/CD = cot(gamma*) (eq 2.9), so
    gamma* = atan2(CD, CL), theta = alpha - gamma* and v* = (CL^2 + CD^2)^(-1/4).

    Parameters
    ----------
    alpha : ndarray
        The angles of attack alpha* sampled (rad).
    gamma : ndarray
        Equilibrium glide angle gamma* (rad).
    theta : ndarray
        The pitch at which that alpha* is an equilibrium (rad).
    v, vx, vz : ndarray
        Equilibrium speed and velocity components (rescaled).
    tau, delta : ndarray
        tau (eq 2.11) and Delta (eq 2.12), dimensionless.
    eigenvalues : ndarray of complex, shape (n, 2)
        The eigenvalues of eq 2.10 (1 / rescaled time).
    type : ndarray of str
        'stable node', 'stable focus', 'unstable node', 'unstable focus', 'saddle' (or a degenerate case).
    sensitivity : ndarray
        d gamma*/d theta, the pitch sensitivity (dimensionless).
    segment : ndarray of int
        Numbers the CL > 0 intervals; do not draw lines across segments.
    """

    alpha: np.ndarray
    gamma: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    tau: np.ndarray
    delta: np.ndarray
    eigenvalues: np.ndarray
    type: np.ndarray
    sensitivity: np.ndarray
    segment: np.ndarray

    def as_dict(self) -> list[dict]:
        """JSON-ready samples: alpha_deg, pitch_deg, gamma_deg, v, type, segment."""
        return [{"alpha_deg": float(np.rad2deg(a)), "pitch_deg": float(np.rad2deg(t)),
                 "gamma_deg": float(np.rad2deg(g)), "v": float(v), "type": str(ty), "segment": int(s)}
                for a, t, g, v, ty, s in zip(self.alpha, self.theta, self.gamma, self.v, self.type, self.segment)]

    def _repr_html_(self) -> str:
        """Per segment and type: how many samples, and their ranges of alpha, pitch and glide angle in degrees
        (what Jupyter shows)."""
        from ..io.html_repr import html_table, repr_block

        d = np.rad2deg
        rows = []
        for seg in np.unique(self.segment):
            for ty in dict.fromkeys(self.type[self.segment == seg]):
                m = (self.segment == seg) & (self.type == ty)
                rows.append((int(seg), ty, int(np.count_nonzero(m)), [d(self.alpha[m].min()), d(self.alpha[m].max())],
                             [d(self.theta[m].min()), d(self.theta[m].max())],
                             [d(self.gamma[m].min()), d(self.gamma[m].max())]))
        table = html_table([("segment", ""), ("type", ""), ("samples", ""), ("angle of attack min, max", "deg"),
                            ("pitch min, max", "deg"), ("glide angle min, max", "deg")], rows,
                           caption=f"{len(self.alpha)} samples of the branch (eq 2.9-2.12)")
        return repr_block("Equilibrium branch", table)


def branch(species, n: int = 2001) -> EquilibriumBranch:
    """The equilibrium branch sampled at ``n`` angles of attack spread over its CL > 0 intervals (eq 2.9-2.12).

    Computed once per system (:meth:`~glidecore.GlideSystem.memo`).

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    n : int
        The number of samples (at least 2), shared among the intervals by their length (each gets at
        least 2).

    Returns
    -------
    EquilibriumBranch
        The samples, in increasing alpha within each segment.

    Raises
    ------
    ParameterError
        ``n < 2``.
    """
    system = system_of(species)
    if n < 2:
        raise ParameterError(f"n must be >= 2, got {n}")
    return system.memo(("branch", int(n)), lambda: _branch(system, int(n)))


def _branch(system: GlideSystem, n: int) -> EquilibriumBranch:
    ivs = branch_intervals(system)
    total = sum(hi - lo for lo, hi, *_ in ivs)
    parts, seg = [], []
    for k, (lo, hi, *_) in enumerate(ivs):
        m = max(2, int(round(n * (hi - lo) / total)))
        parts.append(np.linspace(lo, hi, m))
        seg.append(np.full(m, k))
    a = np.concatenate(parts)
    g, th, v, vx, vz = equilibrium_state(system, a)
    st = stability(system, a)
    return EquilibriumBranch(a, g, th, v, vx, vz, st["tau"], st["delta"], st["eigenvalues"], st["type"],
                             st["sensitivity"], np.concatenate(seg))


@dataclass
class Equilibrium:
    """One equilibrium glide (angles in radians, velocities rescaled), made by :func:`equilibria`.

    Parameters
    ----------
    pitch : float
        Pitch angle theta (rad).
    alpha : float
        Angle of attack alpha* = gamma* + theta (rad).
    gamma : float
        Glide angle gamma* (rad), with CL(alpha*)/CD(alpha*) = cot(gamma*) (eq 2.9).
    v, vx, vz : float
        Speed v* = (CL^2 + CD^2)^(-1/4) and its components v* cos gamma*, -v* sin gamma* (rescaled).
    tau, delta : float
        tau (eq 2.11) and Delta (eq 2.12), dimensionless.
    eigenvalues : ndarray of complex, shape (2,)
        The eigenvalues of eq 2.10 (1 / rescaled time), + root first.
    type : str
        'stable node', 'stable focus', 'unstable node', 'unstable focus' or 'saddle' (or a degenerate case).
    sensitivity : float
        d gamma*/d theta, the pitch sensitivity (dimensionless; infinite at a fold).
    residual : float
        max |(vx', vz')| of eq 2.5-2.6 evaluated at the state (rescaled, in g).
    """

    pitch: float
    alpha: float
    gamma: float
    v: float
    vx: float
    vz: float
    tau: float
    delta: float
    eigenvalues: np.ndarray
    type: str
    sensitivity: float
    residual: float

    def as_dict(self) -> dict:
        """JSON-ready, with angles in degrees (keys of ``glide equilibria --json``)."""
        return {"pitch_deg": float(np.rad2deg(self.pitch)), "gamma_deg": float(np.rad2deg(self.gamma)),
                "alpha_deg": float(np.rad2deg(self.alpha)), "v": self.v, "vx": self.vx, "vz": self.vz,
                "tau": self.tau, "delta": self.delta,
                "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
                "type": self.type, "pitch_sensitivity": _finite_or_none(self.sensitivity),
                "residual": self.residual}

    def _repr_html_(self) -> str:
        """A table of the equilibrium with units (what Jupyter shows)."""
        from ..io.html_repr import key_value_table, repr_block

        rows = [("pitch", np.rad2deg(self.pitch), "deg"), ("glide angle gamma*", np.rad2deg(self.gamma), "deg"),
                ("angle of attack alpha*", np.rad2deg(self.alpha), "deg"), ("speed v*", self.v, "rescaled"),
                ("vx", self.vx, "rescaled"), ("vz", self.vz, "rescaled"), ("type", self.type, ""),
                ("tau (eq 2.11)", self.tau, ""), ("Delta (eq 2.12)", self.delta, ""),
                ("eigenvalues (eq 2.10)", list(self.eigenvalues), "1/rescaled time"),
                ("d gamma*/d theta", self.sensitivity, ""), ("residual", self.residual, "rescaled")]
        return repr_block(f"Equilibrium: {self.type} at glide angle {np.rad2deg(self.gamma):.4f} deg",
                          key_value_table(rows))


def _finite_or_none(x):
    return float(x) if np.isfinite(x) else None


def equilibrium_at(system, alpha: float, pitch: float | None = None) -> Equilibrium:
    """The equilibrium on the branch at angle of attack ``alpha`` (rad), with its residual."""
    system = system_of(system)
    g, th, v, vx, vz = (float(x) for x in equilibrium_state(system, alpha))
    st = stability(system, alpha)
    p = th if pitch is None else pitch
    ax, az = system.accelerations(vx, vz, p)
    return Equilibrium(float(p), float(alpha), g, v, vx, vz, float(st["tau"]), float(st["delta"]),
                       np.asarray(st["eigenvalues"]), str(st["type"]), float(st["sensitivity"]),
                       float(max(abs(ax), abs(az))))


def equilibria(species, pitch: float, n_grid: int = 4001) -> list[Equilibrium]:
    """All equilibria at pitch ``pitch`` (rad), ordered by glide angle (eq 2.9-2.12).

    ``species`` is a glide system, or a species id, Species or coefficient model.

    The roots of theta(alpha) = pitch are bracketed on ``n_grid`` angles per
    CL > 0 interval and refined by brentq to 1e-14 rad; equilibria closer
    together than the grid spacing (about 0.02 deg for a 80 deg range) at a
    near-tangency can be missed, so folds are located separately
    (:func:`glidecore.analysis.bifurcation.critical_points`).

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    pitch : float
        Pitch angle theta in radians.
    n_grid : int
        Bracketing angles per CL > 0 interval.

    Returns
    -------
    list of Equilibrium
        Ordered by glide angle; empty when there is none at this pitch.

    Raises
    ------
    ParameterError
        A pitch that is not a finite number.
    """
    system = system_of(species)
    pitch = float(finite("pitch", pitch))
    found = []
    for lo, hi, *_ in branch_intervals(system):
        a = np.linspace(lo, hi, n_grid)
        f = equilibrium_state(system, a)[1] - pitch
        fun = lambda x: float(equilibrium_state(system, x)[1]) - pitch  # noqa: E731
        for i in range(a.size):
            if f[i] == 0.0:
                found.append(a[i])
        idx = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
        for i in idx:
            found.append(brentq(fun, a[i], a[i + 1], xtol=XTOL, rtol=4 * np.finfo(float).eps))
    eqs = [equilibrium_at(system, float(x), pitch) for x in sorted(set(found))]
    return sorted(eqs, key=lambda e: e.gamma)


@dataclass
class EquilibriumTable:
    """Every equilibrium at each of many pitches (:func:`equilibria_at_pitches`); flat arrays, one entry per
    equilibrium, sorted by pitch and then glide angle. Angles in rad, velocities rescaled.

    Parameters
    ----------
    pitch, alpha, gamma : ndarray
        Pitch theta, angle of attack alpha* and glide angle gamma* of each equilibrium (rad).
    v, vx, vz : ndarray
        Equilibrium speed and velocity components (rescaled).
    tau, delta : ndarray
        tau (eq 2.11) and Delta (eq 2.12), dimensionless.
    type : ndarray of str
        The type from tau and Delta (as :attr:`Equilibrium.type`).
    index : ndarray of int
        Position of the equilibrium's pitch in the request.
    count : ndarray of int
        Equilibria per requested pitch (length of the request).
    """

    pitch: np.ndarray
    alpha: np.ndarray
    gamma: np.ndarray
    v: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    tau: np.ndarray
    delta: np.ndarray
    type: np.ndarray
    index: np.ndarray
    count: np.ndarray

    def at(self, k: int) -> dict:
        """The equilibria of the ``k``-th requested pitch, as arrays."""
        m = self.index == k
        return {name: getattr(self, name)[m] for name in ("alpha", "gamma", "v", "vx", "vz", "tau", "delta", "type")}

    #: most equilibria :meth:`_repr_html_` lists (the rest are counted in a note)
    HTML_ROWS = 40

    def _repr_html_(self) -> str:
        """The equilibria (up to :attr:`HTML_ROWS`) with units, and how many per pitch (what Jupyter shows)."""
        from ..io.html_repr import html_table, repr_block

        d = np.rad2deg
        n = int(self.pitch.size)
        rows = [(d(self.pitch[i]), self.type[i], d(self.gamma[i]), d(self.alpha[i]), self.v[i], self.tau[i],
                 self.delta[i]) for i in range(min(n, self.HTML_ROWS))]
        table = html_table([("pitch", "deg"), ("type", ""), ("glide angle", "deg"), ("angle of attack", "deg"),
                            ("v", "rescaled"), ("tau (eq 2.11)", ""), ("Delta (eq 2.12)", "")], rows,
                           caption=f"{n} equilibria at {self.count.size} pitches")
        notes = [f"the first {self.HTML_ROWS} of {n} shown"] if n > self.HTML_ROWS else []
        return repr_block("Equilibria at many pitches", table, notes=notes)


def equilibria_at_pitches(species, pitches, n_grid: int = 4001) -> EquilibriumTable:
    """All equilibria at every pitch of ``pitches`` (rad) at once, reusing one sample of the branch.

    The branch theta(alpha) = alpha - gamma*(alpha) is sampled once on ``n_grid`` angles per CL > 0
    interval (as :func:`equilibria`); for each grid interval the pitches strictly between its end values are
    found by a binary search in the sorted pitches, and every (interval, pitch) root is refined together by
    the Illinois method to 1e-14 rad in alpha. The result equals :func:`equilibria` at each pitch (the same
    brackets), at a cost of a few evaluations of the coefficients for all roots together.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    pitches : array_like
        Pitch angles theta in radians, in any order.
    n_grid : int
        Bracketing angles per CL > 0 interval.

    Returns
    -------
    EquilibriumTable
        One entry per equilibrium, with ``index`` pointing back into ``pitches``.

    Raises
    ------
    ParameterError
        A pitch that is not finite.
    """
    system = system_of(species)
    P = np.asarray(pitches, float).ravel()
    if not np.all(np.isfinite(P)):
        raise ParameterError("pitches must be finite (rad)")
    order = np.argsort(P, kind="stable")
    Ps = P[order]
    lo_all, hi_all, pit_all = [], [], []
    for lo, hi, *_ in branch_intervals(system, n_grid):
        a = np.linspace(lo, hi, n_grid)
        th = equilibrium_state(system, a)[1]
        t0, t1 = th[:-1], th[1:]
        k0 = np.searchsorted(Ps, np.minimum(t0, t1), side="right")
        k1 = np.searchsorted(Ps, np.maximum(t0, t1), side="left")
        n = np.maximum(k1 - k0, 0)
        seg = np.repeat(np.arange(t0.size), n)
        offs = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n)
        lo_all.append(a[:-1][seg])
        hi_all.append(a[1:][seg])
        pit_all.append(order[k0[seg] + offs])
        exact = np.flatnonzero(np.isin(th, Ps))  # a grid angle exactly on a pitch
        for i in exact:
            for k in order[Ps == th[i]]:
                lo_all.append(np.array([a[i]]))
                hi_all.append(np.array([a[i]]))
                pit_all.append(np.array([k]))
    a_lo, a_hi = np.concatenate(lo_all), np.concatenate(hi_all)
    idx = np.concatenate(pit_all).astype(int)
    p = P[idx]

    def f(x):
        return equilibrium_state(system, x)[1] - p

    f_lo, f_hi = f(a_lo), f(a_hi)
    side = np.zeros(a_lo.size, int)
    for _ in range(100):
        open_ = a_hi - a_lo > XTOL
        if not open_.any():
            break
        x = np.where(f_hi != f_lo, (a_lo * f_hi - a_hi * f_lo) / np.where(f_hi != f_lo, f_hi - f_lo, 1.0),
                     0.5 * (a_lo + a_hi))
        x = np.where((x <= a_lo) | (x >= a_hi), 0.5 * (a_lo + a_hi), x)
        fx = f(x)
        same_lo = np.sign(fx) == np.sign(f_lo)
        root = fx == 0
        # Illinois: halve the value kept twice in a row
        f_hi = np.where(open_ & same_lo & (side == 1), 0.5 * f_hi, f_hi)
        f_lo = np.where(open_ & ~same_lo & (side == -1), 0.5 * f_lo, f_lo)
        a_lo = np.where(open_ & (same_lo | root), x, a_lo)
        f_lo = np.where(open_ & (same_lo | root), fx, f_lo)
        a_hi = np.where(open_ & (~same_lo | root), x, a_hi)
        f_hi = np.where(open_ & (~same_lo | root), fx, f_hi)
        side = np.where(open_, np.where(same_lo, 1, -1), side)
    alpha = np.where(np.abs(f_lo) <= np.abs(f_hi), a_lo, a_hi)
    g, _, v, vx, vz = equilibrium_state(system, alpha)
    st = tau_delta(system, alpha)
    srt = np.lexsort((g, p))
    alpha, g, v, vx, vz, tau, delta, idx = (np.asarray(x)[srt] for x in (alpha, g, v, vx, vz, st[0], st[1], idx))
    return EquilibriumTable(p[srt], alpha, g, v, vx, vz, tau, delta, np.asarray(classify(tau, delta)), idx,
                            np.bincount(idx, minlength=P.size))
