"""Targets and limits as constraints on the corrected curves (the design problem of :mod:`glidecore.design`).

The design vector is ``x = (c, d, z)``: the B-spline coefficients of the corrections of CL and CD
(:mod:`glidecore.design.curves`) and a few extra scalars ``z`` (angles of attack where the design puts a
fold, the end of a branch segment or a Hopf point; free fold pitches; a margin). Every constraint is a
smooth function of CL, CD and their derivatives at an angle of attack that is either fixed or affine in
``z``; since those are linear in (c, d), the gradients are exact: the derivatives of each function with
respect to CL, CL', ..., CD''' and alpha come from complex steps (machine precision, no step-size
choice), the chain rule does the rest.

* **equilibrium** at (theta, gamma): it sits at alpha = theta + gamma, where CD = tan(gamma) CL: a linear
  equality. Its type is a set of smooth inequalities on tau = CL'/CD + 3 and Delta = (CL/CD)' + (CL/CD)^2 + 1
  (stable: tau, Delta > 0; node: tau^2 - 8 Delta > 0; focus: < 0; saddle: Delta < 0), margins on Re(lambda)
  and the damping ratio tau / sqrt(8 Delta) likewise.
* **bistable** window [p1, p2] (hysteresis): four angles z = (a_lo, f1, f2, a_hi) with theta(f1) = p2 and
  Delta(f1) = 0 (the max-pitch fold ending the lower stable branch), theta(f2) = p1 and Delta(f2) = 0 (the
  min-pitch fold ending the upper one), theta(a_lo) = lower_from, theta(a_hi) = upper_to; on 16 points of
  each segment Delta > 0 and tau > 0 (lower and upper stable branches), Delta < 0 (the saddles between);
  the folds are transversal (Delta' of the right sign).
* **sensitivity** d gamma*/d theta = g'/(1 - g') bounded on the branch segment from (a, gamma) to the
  angle z where theta = b, which is monotone there (Delta > 0).
* **hopf**: none in a pitch window (on a grid of the range: tau keeps its sign at every point whose pitch
  lies in the window with Delta > 0, as a smooth maximum of the three conditions), or one at z with
  tau(z) = 0, Delta(z) > 0, theta(z) in the window and the first Lyapunov coefficient (SI eq 6.39) of the
  requested sign (its gradient by central differences: it needs CL''', CD''').
* **no_saddle** in a pitch window: at every grid angle, Delta > 0 or theta outside the window (a smooth
  maximum).
* **basin**: not a smooth function of the curves; checked on every start's result and in the verification
  (:mod:`glidecore.design.verify`), never optimised.
* **limits**: linear inequalities on a grid (change of CL and CD, absolute or relative; CD >= cd_min;
  CL/CD <= max_ld as CL - max_ld CD <= 0; bounds on slopes and curvatures).

Every row belongs to a *group* (a target's name or ``limit <key>``) and is in the group's natural unit
(degrees of pitch or glide angle, tau and Delta as they are, coefficients, per rad), so that a violation
reads as "how much": the infeasibility report of :mod:`glidecore.design.solve` sums them per group.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError

DEG = 180.0 / math.pi
#: margins that keep the designed types clear of their boundaries (so that the written curves, an
#: interpolant of the design, and small perturbations keep them)
M_TAU = 0.15
M_DELTA = 0.15
M_DISC = 0.5
M_DDELTA = 1.0  # |d Delta / d alpha| at a fold, per rad
M_THETA_DEG = 0.1  # how far outside a window a pitch must stay (deg)
M_LYAP = 1e-3
M_REL = 0.02  # margins of the stability margin (of its bound) and of the damping ratio (of its range)
M_SENS = 0.02  # of the larger bound of d gamma*/d theta (at least 1)
#: an equilibrium target that is 'alone' at its pitch: any other stable equilibrium is this far (deg) away in
#: pitch, and angles of attack within ALONE_SKIP_DEG of the target's own are its own branch
M_ALONE_DEG = 0.25
ALONE_SKIP_DEG = 3.0
SEGMENT_POINTS = 16
#: the probe problem of the refinement (:func:`glidecore.design.refine`): its grids and segments
DENSE_STEP_DEG = 0.05
DENSE_POINTS = 400
#: margin of the limits on the change and on CD (a fraction of the limit at each angle), so that the curves
#: between the grid points keep the limit
LIMIT_MARGIN = 1e-3
#: the coefficients' box, in units of the largest change allowed on each basis function's support
SEARCH_BOX = 3.0
#: the sharpness of the smooth maximum (in units of each condition's scale)
SMAX_K = 12.0
#: grid (deg) of the window conditions (no saddle, no Hopf point)
WINDOW_STEP_DEG = 1.0
MIN_GAP_DEG = 0.5


# --- the functions of (CL and derivatives, CD and derivatives, alpha): complex-step safe ----------------------
def _gamma(L, D):
    """atan2(CD, CL) for CD > 0, written so that complex steps go through it: continuous through CL = 0 (90 deg),
    so that a branch ending where CL reaches 0 never looks like a pitch crossing."""
    return 0.5 * math.pi - np.arctan(L[0] / D[0])


def _tau(L, D):
    return L[1] / D[0] + 3.0


def _delta(L, D):
    return L[1] / D[0] - L[0] * D[1] / D[0] ** 2 + (L[0] / D[0]) ** 2 + 1.0


def _ddelta(L, D):
    """d Delta / d alpha."""
    l0, l1, l2 = L[0], L[1], L[2]
    d0, d1, d2 = D[0], D[1], D[2]
    return (l2 / d0 - l1 * d1 / d0 ** 2 - (l1 * d1 + l0 * d2) / d0 ** 2 + 2 * l0 * d1 ** 2 / d0 ** 3
            + 2 * l0 * l1 / d0 ** 2 - 2 * l0 ** 2 * d1 / d0 ** 3)


def _pref(L, D):
    return D[0] / (2.0 * (L[0] ** 2 + D[0] ** 2) ** 0.25)


def _smax(*u):
    """A smooth lower bound of the maximum of the arrays ``u`` (each in units of its scale): log-sum-exp less
    log(n)/k, which never exceeds the true maximum, so ``_smax(...) >= 0`` guarantees that one of the
    conditions holds (it asks log(n)/k more of the one that does)."""
    k = SMAX_K
    u = np.broadcast_arrays(*u)
    m = np.max(np.real(np.stack(u)), axis=0)
    return m + (np.log(sum(np.exp(k * (x - m)) for x in u)) - math.log(len(u))) / k


def _outside_deg(theta_deg, lo, hi):
    """How far (deg) a pitch lies outside [lo, hi] (negative inside), smoothly."""
    k = SMAX_K
    a, b = lo - theta_deg, theta_deg - hi
    m = np.maximum(np.real(a), np.real(b))
    return m + np.log(np.exp(k * (a - m)) + np.exp(k * (b - m))) / k  # an upper bound: refined by M_THETA_DEG


def _smin(*u):
    """A smooth lower bound of the minimum."""
    k = SMAX_K
    u = np.broadcast_arrays(*u)
    m = np.min(np.real(np.stack(u)), axis=0)
    return m - np.log(sum(np.exp(-k * (x - m)) for x in u)) / k


def _smax_upper(*u):
    """A smooth upper bound of the maximum (log-sum-exp)."""
    k = SMAX_K
    u = np.broadcast_arrays(*u)
    m = np.max(np.real(np.stack(u)), axis=0)
    return m + np.log(sum(np.exp(k * (x - m)) for x in u)) / k


def _disjoint(ti, tj, lo, hi):
    """A smooth lower bound of how far (deg) the pitch interval between ti and tj stays outside [lo, hi]."""
    return _smax(lo - _smax_upper(ti, tj), _smin(ti, tj) - hi)


def _theta_deg(L, D, a):
    return (a - _gamma(L, D)) * DEG


def _pair_no_saddle(Li, Di, ai, Lj, Dj, aj, p):
    """>= 0 when no saddle between two neighbouring angles has a pitch in [lo, hi]: Delta > 0 at both (the
    interval holds no saddle), or the interval's pitches miss the window."""
    ds = p["dscale"]
    both = _smin(_delta(Li, Di), _delta(Lj, Dj)) / ds - M_DELTA / ds
    return _smax(both, _disjoint(_theta_deg(Li, Di, ai), _theta_deg(Lj, Dj, aj), p["lo"], p["hi"]) - M_THETA_DEG)


def _unstable(L, D, p):
    return _smax(-_delta(L, D) / p["dscale"] - M_DELTA / p["dscale"], -_tau(L, D) / p["tscale"] - M_TAU / p["tscale"])


def _pair_alone(Li, Di, ai, Lj, Dj, aj, p):
    """>= 0 when no stable equilibrium between two neighbouring angles has the pitch p: both unstable, or the
    interval's pitches stay M_ALONE_DEG away from it."""
    both = _smin(_unstable(Li, Di, p), _unstable(Lj, Dj, p))
    return _smax(both, _disjoint(_theta_deg(Li, Di, ai), _theta_deg(Lj, Dj, aj), p["lo"] - M_ALONE_DEG,
                                 p["hi"] + M_ALONE_DEG))


def _pair_no_hopf(Li, Di, ai, Lj, Dj, aj, p):
    """>= 0 when tau keeps its sign (that of the base there) between two neighbouring angles, or both are
    saddles, or the interval's pitches miss the window."""
    s = p["sign"]
    keep = _smin(s * _tau(Li, Di), s * _tau(Lj, Dj)) / p["tscale"] - M_TAU / p["tscale"]
    saddles = _smin(-_delta(Li, Di), -_delta(Lj, Dj)) / p["dscale"] - M_DELTA / p["dscale"]
    return _smax(keep, saddles, _disjoint(_theta_deg(Li, Di, ai), _theta_deg(Lj, Dj, aj), p["lo"], p["hi"])
                 - M_THETA_DEG)


FUNCS = {
    "pair_no_saddle": _pair_no_saddle,
    "pair_alone": _pair_alone,
    "pair_no_hopf": _pair_no_hopf,
    "theta_deg": lambda L, D, a, p: (a - _gamma(L, D)) * DEG,
    "gamma_deg": lambda L, D, a, p: _gamma(L, D) * DEG,
    "tau": lambda L, D, a, p: _tau(L, D),
    "delta": lambda L, D, a, p: _delta(L, D),
    "ddelta": lambda L, D, a, p: _ddelta(L, D),
    "disc": lambda L, D, a, p: _tau(L, D) ** 2 - 8.0 * _delta(L, D),
    "re_node": lambda L, D, a, p: _pref(L, D) * (-_tau(L, D) + np.sqrt(_tau(L, D) ** 2 - 8.0 * _delta(L, D))),
    "re_focus": lambda L, D, a, p: -_pref(L, D) * _tau(L, D),
    "damping": lambda L, D, a, p: _tau(L, D) / np.sqrt(8.0 * _delta(L, D)),
    "sens": lambda L, D, a, p: _sens(L, D),
}
#: highest derivative of CL, CD each function uses
ORDER = {"pair_no_saddle": 1, "pair_alone": 1, "pair_no_hopf": 1, "theta_deg": 0, "gamma_deg": 0, "tau": 1,
         "delta": 1, "ddelta": 2, "disc": 1, "re_node": 1, "re_focus": 1, "damping": 1, "sens": 1, "lyapunov": 3}
UNITS = {"pair_no_saddle": "", "pair_alone": "", "pair_no_hopf": "", "theta_deg": "deg", "gamma_deg": "deg",
         "tau": "", "delta": "", "ddelta": "1/rad", "disc": "", "re_node": "1/time", "re_focus": "1/time",
         "damping": "", "sens": "", "lyapunov": ""}


def _sens(L, D):
    s = L[0] ** 2 + D[0] ** 2
    g1 = (L[0] * D[1] - D[0] * L[1]) / s
    return g1 / (1.0 - g1)


class _Jet:
    """CL, CD and their derivatives at one angle of attack, with the interface lyapunov_si needs."""

    def __init__(self, L, D):
        self.L, self.D = np.asarray(L, float), np.asarray(D, float)

    def derivatives(self, alpha, order=3, outside="raise"):
        return self.L[:order + 1].copy(), self.D[:order + 1].copy()


def _lyapunov(L, D, a, p):
    from ..analysis.hopf import lyapunov_si

    out = np.empty(np.shape(a))
    for i in range(out.size):
        try:
            out.flat[i] = lyapunov_si(_Jet([x.flat[i] for x in L], [x.flat[i] for x in D]), float(np.ravel(a)[i]))
        except Exception:  # noqa: BLE001  omega^2 <= 0: not a Hopf point; the other rows say why
            out.flat[i] = 0.0
    return out


# --- constraint blocks --------------------------------------------------------------------------------------
@dataclass
class Block:
    """Rows ``sign * Q(alpha_i) - offset_i`` (= 0 or >= 0) of one quantity Q at angles alpha = a0 + A z.

    ``A`` is None for fixed angles. ``group`` and ``what`` name the rows for reports; ``unit`` is Q's."""

    group: str
    what: str
    kind: str  # 'eq' or 'ineq'
    func: str
    a0: np.ndarray
    A: np.ndarray | None
    sign: np.ndarray
    offset: np.ndarray
    params: dict = field(default_factory=dict)
    Z: np.ndarray | None = None  # rows x extras added linearly to the values (a free pitch, a margin)
    a1: np.ndarray | None = None  # pair blocks: the second angle of each row (fixed); Q takes both points
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def rows(self) -> int:
        return self.a0.size

    @property
    def unit(self) -> str:
        return UNITS[self.func]


@dataclass
class LinearBlock:
    """Rows ``M x + b`` (= 0 or >= 0): limits, the equilibria's CD = tan(gamma) CL, orderings of z."""

    group: str
    what: str
    kind: str
    M: np.ndarray
    b: np.ndarray
    unit: str = ""
    alpha: np.ndarray | None = None  # where each row holds (for messages), rad
    #: added to ``b`` gives the row without its margin: a condition every design that meets the target or
    #: limit satisfies (what the certificate of :mod:`glidecore.design.certify` may use); None: no margin
    relax: np.ndarray | None = None

    @property
    def rows(self) -> int:
        return self.b.size


@dataclass
class Extra:
    """One extra scalar of the design vector: a name, bounds and a first guess."""

    name: str
    lo: float
    hi: float
    guess: float
    unit: str = "rad"


class Problem:
    """The design problem: the base curves, the correction basis, constraint blocks, extras and objective.

    Everything here is plain data (numpy arrays, the base model), so a Problem is sent once to every Dask
    worker of a multi-start."""

    def __init__(self, base, basis, spec):
        self.base, self.basis, self.spec = base, basis, spec
        self.n = basis.size
        self.extras: list[Extra] = []
        self.blocks: list[Block] = []
        self.linear: list[LinearBlock] = []
        self.lo, self.hi = basis.lo, basis.hi
        grid = np.linspace(self.lo, self.hi, 401)
        L0, D0 = base.clcd(grid)
        self.cl_scale = float(np.sqrt(np.mean(L0 ** 2))) or 1.0
        self.cd_scale = float(np.sqrt(np.mean(D0 ** 2)))
        st = _delta([L0, base.cl(grid, 1)], [D0, base.cd(grid, 1)])
        self.delta_scale = float(np.median(np.abs(st))) or 1.0
        self.tau_scale = float(np.median(np.abs(base.cl(grid, 1) / D0 + 3.0))) or 1.0
        self.objective_linear: dict[int, float] = {}
        self.verify_only: list = []
        self.coef_bounds = (np.full(2 * self.n, -np.inf), np.full(2 * self.n, np.inf), [None] * (2 * self.n))
        self.inner_bounds = None
        self.limit_text: dict = {}
        self.bistable: dict = {}  # bistable target name -> indices of its extras (a_lo, f1, f2, a_hi)
        self.evaluations = 0
        #: angles of attack (rad) where the limits must hold besides their grid (the targets' own angles)
        self.key_alphas: list = []
        #: refinement (:func:`build_problem`'s ``refine``): extra angles of the window and limit grids
        #: ('alpha', rad), extra fractions of the branch segments ('s': {segment key: fractions}), or
        #: 'dense' (a probe: every grid at DENSE_STEP_DEG, DENSE_POINTS per segment)
        self.refine: dict = {}

    # the design vector ---------------------------------------------------------------------------------
    @property
    def size(self) -> int:
        return 2 * self.n + len(self.extras)

    def extra(self, name, lo, hi, guess, unit="rad") -> int:
        """Add an extra scalar; returns its index into z."""
        self.extras.append(Extra(name, float(lo), float(hi), float(min(max(guess, lo), hi)), unit))
        return len(self.extras) - 1

    def split(self, x):
        n = self.n
        return x[:n], x[n:2 * n], x[2 * n:]

    def bounds(self, inner: bool = False):
        """Bounds of the design vector: the coefficients' search box, or with ``inner`` the inner box (a
        sufficient condition for the change limits and cd_min, see :func:`_limits`), then the extras'."""
        lo, hi, _ = self.inner_bounds if inner and self.inner_bounds is not None else self.coef_bounds
        b = [(None if not np.isfinite(a) else float(a), None if not np.isfinite(c) else float(c))
             for a, c in zip(lo, hi)]
        return b + [(e.lo, e.hi) for e in self.extras]

    def bound_rows(self):
        """The coefficient bounds as rows (M x + b >= 0) with their groups, for the elastic problem."""
        lo, hi, groups = self.coef_bounds
        rows, b, g = [], [], []
        for j in range(2 * self.n):
            for val, sgn in ((lo[j], 1.0), (hi[j], -1.0)):
                if np.isfinite(val):
                    r = np.zeros(self.size)
                    r[j] = sgn
                    rows.append(r)
                    b.append(-sgn * val)
                    g.append(groups[j])
        return (np.array(rows).reshape(-1, self.size), np.array(b), g)

    def guess(self) -> np.ndarray:
        return np.r_[np.zeros(2 * self.n), [e.guess for e in self.extras]]

    def z_row(self, index: int, weight: float = 1.0) -> np.ndarray:
        r = np.zeros(len(self.extras))
        r[index] = weight
        return r

    # adding constraints --------------------------------------------------------------------------------
    def add(self, group, what, kind, func, alpha, sign=1.0, offset=0.0, A=None, params=None, Z=None,
            alpha2=None) -> Block:
        a0 = np.atleast_1d(np.asarray(alpha, float))
        blk = Block(group, what, kind, func, a0, None if A is None else np.atleast_2d(np.asarray(A, float)),
                    np.broadcast_to(np.asarray(sign, float), a0.shape).copy(),
                    np.broadcast_to(np.asarray(offset, float), a0.shape).copy(), dict(params or {}),
                    None if Z is None else np.atleast_2d(np.asarray(Z, float)),
                    None if alpha2 is None else np.atleast_1d(np.asarray(alpha2, float)))
        self.blocks.append(blk)
        return blk

    def at(self, i: int, rows: int = 1, weight: float = 1.0) -> np.ndarray:
        """A (rows, extras so far) matrix selecting extra ``i`` (times ``weight``) in every row."""
        A = np.zeros((rows, len(self.extras)))
        A[:, i] = weight
        return A

    def finalize(self) -> None:
        """Widen every matrix built before later extras were added to the final number of extras."""
        m = len(self.extras)
        for blk in self.blocks:
            for name in ("A", "Z"):
                X = getattr(blk, name)
                if X is not None and X.shape[1] < m:
                    setattr(blk, name, np.hstack([X, np.zeros((X.shape[0], m - X.shape[1]))]))
        for blk in self.linear:
            if blk.M.shape[1] < self.size:
                blk.M = np.hstack([blk.M, np.zeros((blk.M.shape[0], self.size - blk.M.shape[1]))])

    def add_linear(self, group, what, kind, M, b, unit="", alpha=None, relax=None) -> LinearBlock:
        blk = LinearBlock(group, what, kind, np.atleast_2d(np.asarray(M, float)), np.atleast_1d(np.asarray(b, float)),
                          unit, None if alpha is None else np.atleast_1d(np.asarray(alpha, float)),
                          None if relax is None else np.atleast_1d(np.asarray(relax, float)))
        self.linear.append(blk)
        return blk

    def curve_rows(self, alpha, which: str, nu: int = 0):
        """(M, b) with M x + b = CL^(nu)(alpha) (``which`` 'cl') or CD^(nu)(alpha)."""
        a = np.atleast_1d(np.asarray(alpha, float))
        B = self.basis.matrix(a, nu)
        M = np.zeros((a.size, self.size))
        if which == "cl":
            M[:, :self.n] = B
            b = self.base.cl(a, nu)
        else:
            M[:, self.n:2 * self.n] = B
            b = self.base.cd(a, nu)
        return M, np.asarray(b, float)

    # evaluation ----------------------------------------------------------------------------------------
    def _local(self, blk: Block, x, order):
        """CL^(0..order), CD^(0..order) at the block's angles, their basis rows, and the angles."""
        c, d, z = self.split(x)
        if blk.A is None:
            if "fixed" not in blk._cache:
                a = blk.a0
                base = [self.base._eval(a, nu) for nu in range(order + 1)]
                B = [self.basis.matrix(a, nu) for nu in range(order + 1)]
                blk._cache["fixed"] = (a, base, B)
            a, base, B = blk._cache["fixed"]
        else:
            a = blk.a0 + blk.A @ z
            a = np.clip(a, self.lo, self.hi)
            base = [self.base._eval(a, nu) for nu in range(order + 1)]
            B = [self.basis.matrix(a, nu) for nu in range(order + 1)]
        L = [base[nu][0] + B[nu] @ c for nu in range(order + 1)]
        D = [base[nu][1] + B[nu] @ d for nu in range(order + 1)]
        return a, L, D, B

    def _pair_block(self, blk: Block, x, jac: bool):
        """A block whose rows each take two fixed angles (consecutive grid points): Q(point i, point j)."""
        order = ORDER[blk.func]
        c, d, _ = self.split(x)
        if "pair" not in blk._cache:
            sides = []
            for a in (blk.a0, blk.a1):
                base = [self.base._eval(a, nu) for nu in range(order + 1)]
                B = [self.basis.matrix(a, nu) for nu in range(order + 1)]
                sides.append((a, base, B))
            blk._cache["pair"] = sides
        loc = []
        for a, base, B in blk._cache["pair"]:
            loc.append((a, [base[nu][0] + B[nu] @ c for nu in range(order + 1)],
                        [base[nu][1] + B[nu] @ d for nu in range(order + 1)], B))
        (ai, Li, Di, Bi), (aj, Lj, Dj, Bj) = loc
        fn, p = FUNCS[blk.func], blk.params
        out = blk.sign * np.real(fn(Li, Di, ai, Lj, Dj, aj, p)) - blk.offset
        if not jac:
            return out, None
        J = np.zeros((ai.size, self.size))
        for side, (L, D, B) in enumerate(((Li, Di, Bi), (Lj, Dj, Bj))):
            if side == 0:
                f = lambda LL, DD, aa: fn(LL, DD, aa, Lj, Dj, aj, p)  # noqa: E731
                a = ai
            else:
                f = lambda LL, DD, aa: fn(Li, Di, ai, LL, DD, aa, p)  # noqa: E731
                a = aj
            dL, dD, _ = self._partials(f, L, D, a)
            for nu in range(order + 1):
                J[:, :self.n] += dL[nu][:, None] * B[nu]
                J[:, self.n:2 * self.n] += dD[nu][:, None] * B[nu]
        J *= blk.sign[:, None]
        return out, J

    def eval_block(self, blk: Block, x, jac: bool = True):
        """Values (and Jacobian, rows x size) of one block at ``x``."""
        if blk.a1 is not None:
            return self._pair_block(blk, x, jac)
        order = ORDER[blk.func]
        moving = blk.A is not None
        a, L, D, B = self._local(blk, x, order + (1 if moving and jac else 0))
        L, D = L[:order + 1] if not (moving and jac) else L, D[:order + 1] if not (moving and jac) else D
        p = blk.params
        if blk.func == "lyapunov":
            f = lambda LL, DD, aa: _lyapunov(LL, DD, aa, p)  # noqa: E731
        else:
            fn = FUNCS[blk.func]
            f = lambda LL, DD, aa: fn(LL, DD, aa, p)  # noqa: E731
        Lk, Dk = L[:order + 1], D[:order + 1]
        val = np.real(f(Lk, Dk, a))
        out = blk.sign * val - blk.offset
        if blk.Z is not None:
            out = out + blk.Z @ self.split(x)[2]
        if not jac:
            return out, None
        rows = a.size
        J = np.zeros((rows, self.size))
        dL, dD, da = self._partials(f, Lk, Dk, a, complex_ok=blk.func != "lyapunov")
        for nu in range(order + 1):
            J[:, :self.n] += dL[nu][:, None] * B[nu]
            J[:, self.n:2 * self.n] += dD[nu][:, None] * B[nu]
        if moving:
            total = da.copy()
            for nu in range(order + 1):
                total += dL[nu] * L[nu + 1] + dD[nu] * D[nu + 1]
            J[:, 2 * self.n:] += total[:, None] * blk.A
        J *= blk.sign[:, None]
        if blk.Z is not None:
            J[:, 2 * self.n:] += blk.Z
        return out, J

    @staticmethod
    def _partials(f, L, D, a, complex_ok=True):
        """d f / d L[nu], d f / d D[nu], d f / d alpha (explicit), by complex steps (or central differences)."""
        n = len(L)
        if complex_ok:
            # all the complex steps in one evaluation: variable k is stepped in slice k of a leading axis
            h = 1e-30
            k = 2 * n + 1
            rows = np.shape(a)
            LL = [np.broadcast_to(x, (k, *rows)).astype(complex) for x in L]
            DD = [np.broadcast_to(x, (k, *rows)).astype(complex) for x in D]
            aa = np.broadcast_to(a, (k, *rows)).astype(complex)
            for nu in range(n):
                LL[nu][nu] += 1j * h
                DD[nu][n + nu] += 1j * h
            aa[2 * n] += 1j * h
            g = np.imag(f(LL, DD, aa)) / h
            return [g[nu] for nu in range(n)], [g[n + nu] for nu in range(n)], g[2 * n]
        else:
            def step(kind, nu):
                def shifted(s):
                    LL, DD, aa = [x.copy() for x in L], [x.copy() for x in D], a.copy()
                    target = LL if kind == "L" else DD
                    if kind == "a":
                        hh = 1e-7
                        aa = aa + s * hh
                        return f(LL, DD, aa), hh
                    hh = 1e-6 * np.maximum(1.0, np.abs(target[nu]))
                    target[nu] = target[nu] + s * hh
                    return f(LL, DD, aa), hh
                (fp, hh), (fm, _) = shifted(1.0), shifted(-1.0)
                return (fp - fm) / (2 * hh)
        dL = [step("L", nu) for nu in range(n)]
        dD = [step("D", nu) for nu in range(n)]
        return dL, dD, step("a", 0)

    def constraints(self, x, jac: bool = True):
        """All rows: (eq values, eq Jacobian, ineq values, ineq Jacobian)."""
        self.evaluations += 1
        eq_v, eq_J, in_v, in_J = [], [], [], []
        for blk in self.blocks:
            v, J = self.eval_block(blk, x, jac)
            (eq_v if blk.kind == "eq" else in_v).append(v)
            if jac:
                (eq_J if blk.kind == "eq" else in_J).append(J)
        for blk in self.linear:
            v = blk.M @ x + blk.b
            (eq_v if blk.kind == "eq" else in_v).append(v)
            if jac:
                (eq_J if blk.kind == "eq" else in_J).append(blk.M)

        def cat(vs, Js):
            v = np.concatenate(vs) if vs else np.zeros(0)
            J = (np.vstack(Js) if Js else np.zeros((0, self.size))) if jac else None
            return v, J

        return (*cat(eq_v, eq_J), *cat(in_v, in_J))

    def rows_info(self):
        """(group, what, kind, unit, alpha or None) of every row, in the order of :meth:`constraints`."""
        eq, ineq = [], []
        for blk in self.blocks:
            for i in range(blk.rows):
                (eq if blk.kind == "eq" else ineq).append((blk.group, blk.what, blk.kind, blk.unit, None))
        for blk in self.linear:
            for i in range(blk.rows):
                al = None if blk.alpha is None else float(blk.alpha[min(i, blk.alpha.size - 1)])
                (eq if blk.kind == "eq" else ineq).append((blk.group, blk.what, blk.kind, blk.unit, al))
        return eq, ineq

    def groups(self) -> list[str]:
        seen = {}
        for blk in [*self.blocks, *self.linear]:
            seen.setdefault(blk.group, None)
        return list(seen)

    # the objective -------------------------------------------------------------------------------------
    def set_objective(self):
        lim = self.spec.limits
        W = self.hi - self.lo
        h = (self.basis.hi - self.basis.lo) / max(1, self.basis.size - self.basis.degree)
        G0, G2 = self.basis.gram(0), self.basis.gram(2)
        rough = lim.get("roughness", 1e-4)
        QL = (G0 + rough * h ** 4 * G2) / (W * self.cl_scale ** 2)
        QD = (G0 + rough * h ** 4 * G2) / (W * self.cd_scale ** 2)
        Q = np.zeros((self.size, self.size))
        Q[:self.n, :self.n] = QL
        Q[self.n:2 * self.n, self.n:2 * self.n] = QD
        self.Q = Q
        kind = self.spec.objective["kind"]
        # SLSQP starts from the identity as the Hessian of the Lagrangian: scale the change so that its Hessian
        # in the coefficients is about that (30 times fewer iterations than unscaled on the squirrel example)
        factor = 1.5 / float(np.mean(np.diag(Q)[:2 * self.n]))
        #: weight of the change; a small one when the objective is another (a regularisation: a unique answer)
        self.change_weight = factor * (1.0 if kind == "change" else 0.01)

    def change(self, x) -> float:
        """The size of the change: mean squared change of CL and of CD, each relative to its RMS, with the
        roughness term (the 'change' objective)."""
        return float(x @ self.Q @ x)

    def objective(self, x):
        c = self.change_weight * (x @ self.Q @ x)
        g = self.change_weight * 2.0 * (self.Q @ x)
        for k, w in self.objective_linear.items():
            c += w * x[2 * self.n + k]
            g[2 * self.n + k] += w
        return float(c), g


# --- building the problem from a design ---------------------------------------------------------------------
def _roots(theta_fn, lo, hi, pitch_rad, n=801):
    a = np.linspace(lo, hi, n)
    f = theta_fn(a) - pitch_rad
    idx = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    return [float(a[i] - f[i] * (a[i + 1] - a[i]) / (f[i + 1] - f[i])) for i in idx]


def build_problem(spec, base, basis, refine: dict | None = None) -> Problem:
    """The constraints and objective of ``spec`` on ``base`` with the correction ``basis``; ``refine`` adds
    angles to the grids and fractions to the segments (see :attr:`Problem.refine`), without changing the
    design vector (a solution of one problem is a start of the refined one)."""
    from ..analysis.bifurcation import critical_points

    P = Problem(base, basis, spec)
    P.refine = dict(refine or {})
    lo, hi = P.lo, P.hi
    theta_base = lambda a: np.asarray(a) - np.arctan2(base.cd(a), base.cl(a))  # noqa: E731
    try:
        folds = critical_points(base, n_grid=4001, n_branch=50).folds
    except Exception:  # noqa: BLE001  e.g. CL <= 0 everywhere: no base folds to start from
        folds = []
    folds = [f for f in folds if lo < f.alpha < hi]
    for t in spec.targets:
        _ADD[t.kind](P, t, theta_base, folds)
    _limits(P)
    P.finalize()
    P.set_objective()
    return P


def _rad(deg):
    return math.radians(deg)


def _fractions(P: Problem, key: str) -> np.ndarray:
    """The fractions 0 .. 1 of a branch segment where its rows hold: SEGMENT_POINTS + 1 even ones and the
    refinement's (DENSE_POINTS + 1 in a probe)."""
    if P.refine.get("dense"):
        return np.linspace(0.0, 1.0, DENSE_POINTS + 1)
    s = np.r_[np.linspace(0.0, 1.0, SEGMENT_POINTS + 1), P.refine.get("s", {}).get(key, [])]
    return _unique(s, 1e-9)


def _unique(v, tol):
    v = np.sort(np.asarray(v, float))
    if v.size == 0:
        return v
    keep = np.r_[True, np.diff(v) > tol]
    return v[keep]


def _type_rows(P: Problem, group, alpha, typ, A=None, ramp=None, what="", seg=None):
    """Rows that make the equilibria at ``alpha`` (fixed, or a0 + A z) of type ``typ``; ``seg`` = (key,
    fractions) names the rows of a branch segment (for the refinement)."""
    alpha = np.atleast_1d(alpha)
    ramp = np.ones(alpha.size) if ramp is None else np.asarray(ramp, float)
    pr = {} if seg is None else {"seg": seg[0], "s": np.asarray(seg[1], float)}
    if typ == "saddle":
        P.add(group, f"saddle{what}: Delta < 0", "ineq", "delta", alpha, -1.0, M_DELTA * ramp, A, params=pr)
        return
    P.add(group, f"stable{what}: Delta > 0", "ineq", "delta", alpha, 1.0, M_DELTA * ramp, A, params=pr)
    P.add(group, f"stable{what}: tau > 0", "ineq", "tau", alpha, 1.0, M_TAU, A, params=pr)
    if typ == "stable node":
        P.add(group, f"node{what}: tau^2 - 8 Delta > 0", "ineq", "disc", alpha, 1.0, M_DISC, A, params=pr)
    elif typ == "stable focus":
        P.add(group, f"focus{what}: tau^2 - 8 Delta < 0", "ineq", "disc", alpha, -1.0, M_DISC, A, params=pr)


def _add_equilibrium(P: Problem, t, theta_base, folds):
    v = t.values
    g = _rad(v["gamma_deg"])
    a = _rad(v["pitch_deg"]) + g
    if not (P.lo + 1e-9 < a < P.hi - 1e-9):
        raise ParameterError(f"target {t.name!r}: its angle of attack {math.degrees(a):g} deg (pitch + glide angle) "
                             f"is outside the design range {math.degrees(P.lo):g} to {math.degrees(P.hi):g} deg")
    Ml, bl = P.curve_rows(a, "cl")
    Md, bd = P.curve_rows(a, "cd")
    # CD - tan(gamma) CL = 0, scaled to degrees of glide angle: d gamma ~ (CD/CL - tan g) cos^2 g
    L0 = max(float(bl[0]), 1e-3)
    s = DEG * math.cos(g) ** 2 / L0
    P.add_linear(t.name, f"glide angle {v['gamma_deg']:g} deg at pitch {v['pitch_deg']:g} deg (CD = tan(gamma) CL)",
                 "eq", s * (Md - math.tan(g) * Ml), s * (bd - math.tan(g) * bl), "deg", [a])
    P.key_alphas.append(a)
    _type_rows(P, t.name, a, v["type"])
    if v.get("max_real") is not None:
        func = {"stable node": "re_node", "stable focus": "re_focus"}.get(v["type"])
        if func is None:  # 'stable': whichever it is, both real parts bounded (the node's slow one is the larger)
            func = "re_node"
        P.add(t.name, f"Re(lambda) <= {v['max_real']:g}", "ineq", func, a, -1.0,
              -v["max_real"] + M_REL * abs(v["max_real"]))
    if v.get("alone"):
        gi, gj = _pairs(P)
        keep = (np.abs(gi - a) > _rad(ALONE_SKIP_DEG)) & (np.abs(gj - a) > _rad(ALONE_SKIP_DEG))
        p = v["pitch_deg"]
        P.add(t.name, f"the only stable glide at pitch {p:g} deg (elsewhere unstable, or pitch away from it)", "ineq",
              "pair_alone", gi[keep], 1.0, 0.0, alpha2=gj[keep],
              params={"lo": p, "hi": p, "dscale": P.delta_scale, "tscale": P.tau_scale})
    if v.get("damping") is not None:
        d0, d1 = v["damping"]
        m = M_REL * (d1 - d0)
        P.add(t.name, f"damping ratio >= {d0:g}", "ineq", "damping", a, 1.0, d0 + m)
        P.add(t.name, f"damping ratio <= {d1:g}", "ineq", "damping", a, -1.0, -d1 + m)
    if P.spec.objective["kind"] == "margin" and v["type"] != "saddle":
        k = _margin_extra(P)
        func = "re_focus" if v["type"] == "stable focus" else "re_node"
        # -Re(lambda) - m >= 0 with m the extra that the objective maximises
        P.add(t.name, "stability margin -Re(lambda) >= m (m maximised)", "ineq", func, a, -1.0, 0.0,
              Z=P.at(k, weight=-1.0))


def _margin_extra(P: Problem) -> int:
    for i, e in enumerate(P.extras):
        if e.name == "margin":
            return i
    k = P.extra("margin", 0.0, 100.0, 0.0, "1/time")
    P.objective_linear[k] = -1.0
    return k


def _segment(P, za, zb, s):
    """A matrix (len(s), n_extras): alpha_s = (1 - s) z_a + s z_b."""
    A = np.zeros((len(s), len(P.extras)))
    A[:, za] = 1.0 - np.asarray(s)
    A[:, zb] += np.asarray(s)
    return A


def _add_bistable(P: Problem, t, theta_base, folds):
    v = t.values
    p1, p2 = v["pitch_deg"]
    lf, ut = v["lower_from_deg"], v["upper_to_deg"]
    lo, hi = P.lo, P.hi
    gap = _rad(MIN_GAP_DEG)
    # first guesses from the base: a max-pitch fold followed by a min-pitch fold, nearest the wanted pitches
    maxf = [f for f in folds if f.kind == "max pitch"]
    minf = [f for f in folds if f.kind == "min pitch"]
    pairs = [(a, b) for a in maxf for b in minf if a.alpha < b.alpha]
    if pairs:
        a, b = min(pairs, key=lambda ab: abs(math.degrees(ab[0].pitch) - p2) + abs(math.degrees(ab[1].pitch) - p1))
        f1, f2 = a.alpha, b.alpha
    else:
        # no fold pair in the base: put the pair where the base's branch passes the window's high pitch (the
        # lower branch then ends there), room left above for the upper branch; else mid-range
        room = _rad(8.0)
        r = [x for x in _roots(theta_base, lo + _rad(2.0), hi - room, _rad(p2))]
        if r:
            f1 = r[0]
            f2 = f1 + _rad(3.0)
        else:
            mid = lo + 0.4 * (hi - lo)
            f1, f2 = mid, mid + _rad(5.0)
    r_lo = [r for r in _roots(theta_base, lo, f1, _rad(lf)) if r < f1 - gap]
    a_lo = max(r_lo) if r_lo else max(lo + gap, f1 - _rad(6.0))
    r_hi = [r for r in _roots(theta_base, f2, hi, _rad(ut)) if r > f2 + gap]
    a_hi = min(r_hi) if r_hi else min(hi - gap, f2 + _rad(6.0))
    ia = P.extra(f"{t.name}: alpha at pitch {lf:g} deg (lower branch)", lo, hi, a_lo)
    i1 = P.extra(f"{t.name}: alpha of the max-pitch fold", lo, hi, f1)
    i2 = P.extra(f"{t.name}: alpha of the min-pitch fold", lo, hi, f2)
    ib = P.extra(f"{t.name}: alpha at pitch {ut:g} deg (upper branch)", lo, hi, a_hi)
    actuation = P.spec.objective["kind"] == "actuation" and P.spec.objective.get("target") == t.name
    fold_hi = fold_lo = None
    if actuation:  # the fold pitches are free: p1 <= p_lo, p_hi <= p2, p_hi - p_lo >= min width; the width minimised
        jl = P.extra(f"{t.name}: pitch of the min-pitch fold", p1, p2, p1, "deg")
        jh = P.extra(f"{t.name}: pitch of the max-pitch fold", p1, p2, p2, "deg")
        P.objective_linear[jh] = 1.0
        P.objective_linear[jl] = -1.0
        fold_hi, fold_lo = P.at(jh, weight=-1.0), P.at(jl, weight=-1.0)
        wmin = P.spec.objective["min_width_deg"]
        M = np.zeros((1, P.size))
        M[0, 2 * P.n + jh] = 1.0
        M[0, 2 * P.n + jl] = -1.0
        P.add_linear(t.name, f"window at least {wmin:g} deg wide", "ineq", M, np.array([-wmin]), "deg")
    hi_what = "the max-pitch fold (free pitch)" if actuation else f"fold at pitch {p2:g} deg"
    lo_what = "the min-pitch fold (free pitch)" if actuation else f"fold at pitch {p1:g} deg"
    P.add(t.name, f"lower branch at pitch {lf:g} deg", "eq", "theta_deg", [0.0], 1.0, lf, P.at(ia))
    P.add(t.name, f"{hi_what}: its pitch", "eq", "theta_deg", [0.0], 1.0, 0.0 if actuation else p2, P.at(i1),
          Z=fold_hi)
    P.add(t.name, f"{lo_what}: its pitch", "eq", "theta_deg", [0.0], 1.0, 0.0 if actuation else p1, P.at(i2),
          Z=fold_lo)
    P.add(t.name, f"upper branch at pitch {ut:g} deg", "eq", "theta_deg", [0.0], 1.0, ut, P.at(ib))
    P.add(t.name, f"{hi_what}: Delta = 0", "eq", "delta", [0.0], 1.0, 0.0, P.at(i1))
    P.add(t.name, f"{lo_what}: Delta = 0", "eq", "delta", [0.0], 1.0, 0.0, P.at(i2))
    P.add(t.name, f"{hi_what} ends the lower branch (Delta' < 0)", "ineq", "ddelta", [0.0], -1.0, M_DDELTA, P.at(i1))
    P.add(t.name, f"{lo_what} ends the upper branch (Delta' > 0)", "ineq", "ddelta", [0.0], 1.0, M_DDELTA, P.at(i2))
    # the order of the four angles: a_lo < f1 < f2 < a_hi, at least MIN_GAP_DEG apart (deg)
    M = np.zeros((3, P.size))
    for r, (i, j) in enumerate(((ia, i1), (i1, i2), (i2, ib))):
        M[r, 2 * P.n + j] += DEG
        M[r, 2 * P.n + i] -= DEG
    P.add_linear(t.name, "order of the branch's angles (lower branch, folds, upper branch)", "ineq", M,
                 np.full(3, -MIN_GAP_DEG), "deg")
    s_open = _fractions(P, f"{t.name}:lower")[:-1]
    _type_rows(P, t.name, np.zeros(s_open.size), "stable", _segment(P, ia, i1, s_open), ramp=1.0 - s_open,
               what=" (lower branch)", seg=(f"{t.name}:lower", s_open))
    inner = _fractions(P, f"{t.name}:mid")[1:-1]
    P.add(t.name, "saddles between the folds: Delta < 0", "ineq", "delta", np.zeros(inner.size), -1.0,
          M_DELTA * 4 * inner * (1 - inner), _segment(P, i1, i2, inner), params={"seg": f"{t.name}:mid", "s": inner})
    s_up = _fractions(P, f"{t.name}:upper")[1:]
    _type_rows(P, t.name, np.zeros(s_up.size), "stable", _segment(P, i2, ib, s_up), ramp=s_up,
               what=" (upper branch)", seg=(f"{t.name}:upper", s_up))
    P.bistable[t.name] = (ia, i1, i2, ib)


def _add_sensitivity(P: Problem, t, theta_base, folds):
    v = t.values
    a, b = v["pitch_deg"]
    g = _rad(v["gamma_deg"])
    a0 = _rad(a) + g
    if not (P.lo < a0 < P.hi):
        raise ParameterError(f"target {t.name!r}: its angle of attack {math.degrees(a0):g} deg is outside the design "
                             "range")
    Ml, bl = P.curve_rows(a0, "cl")
    Md, bd = P.curve_rows(a0, "cd")
    L0 = max(float(bl[0]), 1e-3)
    s = DEG * math.cos(g) ** 2 / L0
    P.add_linear(t.name, f"the branch passes through glide angle {v['gamma_deg']:g} deg at pitch {a:g} deg", "eq",
                 s * (Md - math.tan(g) * Ml), s * (bd - math.tan(g) * bl), "deg", [a0])
    P.key_alphas.append(a0)
    roots = [r for r in _roots(theta_base, a0, P.hi, _rad(b)) if r > a0 + _rad(MIN_GAP_DEG)]
    guess = min(roots) if roots else min(P.hi - 1e-3, a0 + _rad(b - a) + _rad(1.0))
    ie = P.extra(f"{t.name}: alpha at pitch {b:g} deg", a0 + _rad(0.2), P.hi, guess)
    ne = len(P.extras)
    A = np.zeros((1, ne))
    A[0, ie] = 1.0
    P.add(t.name, f"the branch reaches pitch {b:g} deg", "eq", "theta_deg", [0.0], 1.0, b, A)
    sp = _fractions(P, f"{t.name}:branch")
    A = np.zeros((sp.size, ne))
    A[:, ie] = sp
    a_s = a0 * (1 - sp)
    pr = {"seg": f"{t.name}:branch", "s": sp}
    P.add(t.name, "the branch is monotone (Delta > 0)", "ineq", "delta", a_s, 1.0, M_DELTA, A, params=pr)
    m = M_SENS * max(1.0, abs(v.get("max", 0.0)), abs(v.get("min", 0.0)))
    if "max" in v:
        P.add(t.name, f"d gamma*/d theta <= {v['max']:g}", "ineq", "sens", a_s, -1.0, -v["max"] + m, A, params=pr)
    if "min" in v:
        P.add(t.name, f"d gamma*/d theta >= {v['min']:g}", "ineq", "sens", a_s, 1.0, v["min"] + m, A, params=pr)


def _grid(P, step_deg):
    """A grid (rad) of the design range about ``step_deg`` apart, with the refinement's angles (DENSE_STEP_DEG
    apart in a probe)."""
    if P.refine.get("dense"):
        step_deg = min(step_deg, DENSE_STEP_DEG)
    n = max(8, int(round(math.degrees(P.hi - P.lo) / step_deg)) + 1)
    extra = [a for a in P.refine.get("alpha", []) if P.lo < a < P.hi]
    return _unique(np.r_[np.linspace(P.lo, P.hi, n), extra], 1e-9)


def _pairs(P):
    """Neighbouring angles (rad) of the window grid: every interval of WINDOW_STEP_DEG over the range, split
    at the refinement's angles."""
    g = _grid(P, WINDOW_STEP_DEG)
    return g[:-1], g[1:]


def _add_no_saddle(P: Problem, t, theta_base, folds):
    a, b = t.values["pitch_deg"]
    gi, gj = _pairs(P)
    P.add(t.name, f"no saddle at pitch {a:g} to {b:g} deg (Delta > 0, or the pitches outside)", "ineq",
          "pair_no_saddle", gi, 1.0, 0.0, alpha2=gj, params={"lo": a, "hi": b, "dscale": P.delta_scale})


def _add_hopf(P: Problem, t, theta_base, folds):
    a, b = t.values["pitch_deg"]
    if t.values["count"] == 0:
        gi, gj = _pairs(P)
        tau0 = P.base.cl(gi, 1) / P.base.cd(gi) + 3.0
        sign = np.where(tau0 >= 0, 1.0, -1.0)
        P.add(t.name, f"no Hopf point at pitch {a:g} to {b:g} deg (tau keeps its sign)", "ineq", "pair_no_hopf", gi,
              1.0, 0.0, alpha2=gj,
              params={"lo": a, "hi": b, "sign": sign, "tscale": P.tau_scale, "dscale": P.delta_scale})
        return
    from ..analysis.bifurcation import critical_points

    guess = None
    try:
        hs = [h for h in critical_points(P.base, n_grid=4001, n_branch=50).hopf if a - 1 <= math.degrees(h.pitch) <= b + 1]
        guess = hs[0].alpha if hs else None
    except Exception:  # noqa: BLE001
        guess = None
    if guess is None:
        r = _roots(theta_base, P.lo, P.hi, _rad(0.5 * (a + b)))
        guess = r[0] if r else 0.5 * (P.lo + P.hi)
    ih = P.extra(f"{t.name}: alpha of the Hopf point", P.lo, P.hi, guess)
    A = np.zeros((1, len(P.extras)))
    A[0, ih] = 1.0
    P.add(t.name, "Hopf point: tau = 0", "eq", "tau", [0.0], 1.0, 0.0, A)
    P.add(t.name, "Hopf point: Delta > 0", "ineq", "delta", [0.0], 1.0, M_DELTA, A)
    # inside the window by a margin, so that the written curves (an interpolant of the design) keep it inside
    m = min(M_THETA_DEG, 0.25 * (b - a))
    P.add(t.name, f"Hopf point at pitch >= {a:g} deg", "ineq", "theta_deg", [0.0], 1.0, a + m, A)
    P.add(t.name, f"Hopf point at pitch <= {b:g} deg", "ineq", "theta_deg", [0.0], -1.0, -b + m, A)
    crit = t.values["criticality"]
    if crit is not None:
        sgn = 1.0 if crit == "subcritical" else -1.0
        P.add(t.name, f"{crit} (first Lyapunov coefficient {'>' if sgn > 0 else '<'} 0)", "ineq", "lyapunov", [0.0],
              sgn, M_LYAP, A)


def _add_basin(P: Problem, t, theta_base, folds):
    P.verify_only.append(t)


_ADD = {"equilibrium": _add_equilibrium, "bistable": _add_bistable, "sensitivity": _add_sensitivity,
        "hopf": _add_hopf, "no_saddle": _add_no_saddle, "basin": _add_basin}


def _limits(P: Problem):
    """The limits, as linear rows on a grid of ``step_deg`` (at most 0.5 deg for the change and CD) with the
    targets' angles of attack and the refinement's angles added: |Delta CL(alpha)| and |Delta CD(alpha)| at
    most (1 - LIMIT_MARGIN) times the limit there, CD >= cd_min (1 + LIMIT_MARGIN), CL/CD <= max_ld, slopes
    and curvatures. The coefficients also get a box (SEARCH_BOX times the largest limit over each basis
    function's support) that only keeps the search finite: the curve limits themselves are the rows, so the
    limits are met with all they allow, not with a sufficient condition on the coefficients (that, with a
    relative limit, allowed only a fraction of it). Between the grid points the verification checks them, and
    the refinement adds the angles it finds."""
    lim = P.spec.limits
    n = P.n
    lo = np.full(2 * n, -np.inf)
    hi = np.full(2 * n, np.inf)
    groups = ["search box (coefficients)"] * (2 * n)
    fine = np.linspace(P.lo, P.hi, 2001)
    Bf = P.basis.matrix(fine) > 1e-12
    L0f, D0f = P.base.clcd(fine)
    floor_l = 0.1 * float(np.max(np.abs(L0f)))

    def cl_limit(L0):
        if "cl_change" in lim:
            return np.full(np.shape(L0), lim["cl_change"]), "limit cl_change"
        if "cl_change_relative" in lim:
            return lim["cl_change_relative"] * np.maximum(np.abs(L0), floor_l), "limit cl_change_relative"
        return None, None

    def cd_limit(D0):
        if "cd_change" in lim:
            return np.full(np.shape(D0), lim["cd_change"]), "limit cd_change"
        if "cd_change_relative" in lim:
            return lim["cd_change_relative"] * np.asarray(D0), "limit cd_change_relative"
        return None, None

    el, _ = cl_limit(L0f)
    ed, _ = cd_limit(D0f)
    for j in range(n):
        on = Bf[:, j]
        if el is not None:
            e = SEARCH_BOX * float(np.max(el[on]))
            lo[j], hi[j] = -e, e
        if ed is not None:
            e = SEARCH_BOX * float(np.max(ed[on]))
            lo[n + j], hi[n + j] = -e, e
    P.coef_bounds = (lo, hi, groups)
    # the inner box: the basis functions are >= 0 and sum to 1, so |c_j| <= the smallest limit on the support
    # of B_j (and d_j >= cd_min - the smallest base CD there) keeps the curves within the limits at every
    # angle. A sufficient condition, and with a relative limit only a fraction of it: the solver's first
    # phase, whose solution (when it has one) is feasible for the rows and the second phase improves on it
    ilo, ihi = np.full(2 * n, -np.inf), np.full(2 * n, np.inf)
    for j in range(n):
        on = Bf[:, j]
        if el is not None:
            e = float(np.min(el[on]))
            ilo[j], ihi[j] = -e, e
        e = float(np.min(ed[on])) if ed is not None else np.inf
        cmin = lim.get("cd_min", 0.5 * float(np.min(D0f)))
        floor = cmin - float(np.min(D0f[on]))
        ilo[n + j], ihi[n + j] = max(-e, floor), e
    P.inner_bounds = (ilo, ihi, groups)
    cd_min = lim.get("cd_min", 0.5 * float(np.min(D0f)))
    P.limit_text = {"limit cl_change": f"|Delta CL| <= {lim.get('cl_change', 0):g}",
                    "limit cl_change_relative": f"|Delta CL| <= {lim.get('cl_change_relative', 0):g} |CL| "
                                                "(10 % floor)",
                    "limit cd_change": f"|Delta CD| <= {lim.get('cd_change', 0):g}",
                    "limit cd_change_relative": f"|Delta CD| <= {lim.get('cd_change_relative', 0):g} CD",
                    "limit cd_min": f"CD >= {cd_min:.4g}",
                    "search box (coefficients)": f"|coefficient| <= {SEARCH_BOX:g} x the largest change allowed "
                                                 "on its support"}
    keys = [a for a in P.key_alphas if P.lo <= a <= P.hi]
    grid = _unique(np.r_[_grid(P, lim["step_deg"]), keys], 1e-9)
    cgrid = _unique(np.r_[_grid(P, min(lim["step_deg"], 0.5)), keys], 1e-9)
    Mlc, blc = P.curve_rows(cgrid, "cl")
    Mdc, bdc = P.curve_rows(cgrid, "cd")
    e, g = cl_limit(blc)
    if e is not None:  # |CL - CL0| <= e (1 - margin): two rows, in CL
        P.add_linear(g, P.limit_text[g], "ineq", np.vstack([-Mlc, Mlc]), np.r_[e, e] * (1 - LIMIT_MARGIN), "CL",
                     np.r_[cgrid, cgrid], relax=np.r_[e, e] * LIMIT_MARGIN)
    e, g = cd_limit(bdc)
    if e is not None:
        P.add_linear(g, P.limit_text[g], "ineq", np.vstack([-Mdc, Mdc]), np.r_[e, e] * (1 - LIMIT_MARGIN), "CD",
                     np.r_[cgrid, cgrid], relax=np.r_[e, e] * LIMIT_MARGIN)
    P.add_linear("limit cd_min", P.limit_text["limit cd_min"], "ineq", Mdc, bdc - cd_min * (1 + LIMIT_MARGIN), "CD",
                 cgrid, relax=np.full(cgrid.size, cd_min * LIMIT_MARGIN))
    Ml, bl = P.curve_rows(grid, "cl")
    Md, bd = P.curve_rows(grid, "cd")
    if "max_ld" in lim:
        m = lim["max_ld"]
        w = 1.0 / np.maximum(bd, 1e-6)  # (m CD - CL) / CD0: about m - CL/CD, in units of L/D
        P.add_linear("limit max_ld", f"CL/CD <= {m:g}", "ineq", -(Ml - m * Md) * w[:, None], -(bl - m * bd) * w, "L/D",
                     grid)
    for key, which, nu, unit in (("cl_slope", "cl", 1, "1/rad"), ("cd_slope", "cd", 1, "1/rad")):
        if key in lim:
            M, b = P.curve_rows(grid, which, nu)
            s0, s1 = lim[key]
            P.add_linear(f"limit {key}", f"{s0:g} <= d{which.upper()}/d alpha <= {s1:g}", "ineq",
                         np.vstack([M, -M]), np.r_[b - s0, s1 - b], unit, np.r_[grid, grid])
    for key, which in (("cl_curvature", "cl"), ("cd_curvature", "cd")):
        if key in lim:
            M, b = P.curve_rows(grid, which, 2)
            k = lim[key]
            P.add_linear(f"limit {key}", f"|d2{which.upper()}/d alpha2| <= {k:g}", "ineq", np.vstack([M, -M]),
                         np.r_[k - b, k + b], "1/rad2", np.r_[grid, grid])
