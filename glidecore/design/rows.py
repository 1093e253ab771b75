"""The constraint rows of a :class:`~glidecore.design.problem.Problem`: blocks of one smooth quantity of the
curves (:mod:`glidecore.design.rowfuncs`) at fixed or moving angles of attack, linear blocks, and their
values and exact Jacobians (complex steps for the partial derivatives, the chain rule through the basis)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rowfuncs import FUNCS, ORDER, UNITS, _lyapunov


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



class ConstraintRows:
    """Adding and evaluating the rows (a part of :class:`~glidecore.design.problem.Problem`: it uses its
    ``blocks``, ``linear``, ``extras``, ``base``, ``basis`` and the design vector's :meth:`split`)."""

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
