"""The values and exact Jacobians of the nonlinear rows of a :class:`~glidecore.design.problem.Problem`: each
block's quantity (:mod:`glidecore.design.rowfuncs`) at its angles, its partial derivatives with respect to CL,
CL', ..., CD''' and alpha by complex steps (:func:`partials`; central differences for the first Lyapunov
coefficient), and the chain rule through the correction basis and the moving angles."""

from __future__ import annotations

import numpy as np

from .rowfuncs import FUNCS, ORDER, _lyapunov


def partials(f, L, D, a, complex_ok=True):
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


class RowValues:
    """Evaluating the blocks (a part of :class:`~glidecore.design.problem.Problem`: it uses its ``base``,
    ``basis``, ``lo``, ``hi``, ``n``, ``size`` and :meth:`split`). A block ``blk`` is a
    :class:`~glidecore.design.rows.Block`, read by its fields only: design/rows.py imports this module, so this
    module does not import it back (no import circle, tests/test_package.py)."""

    def _local(self, blk, x, order):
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

    def _pair_block(self, blk, x, jac: bool):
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
            dL, dD, _ = partials(f, L, D, a)
            for nu in range(order + 1):
                J[:, :self.n] += dL[nu][:, None] * B[nu]
                J[:, self.n:2 * self.n] += dD[nu][:, None] * B[nu]
        J *= blk.sign[:, None]
        return out, J

    def eval_block(self, blk, x, jac: bool = True):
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
        dL, dD, da = partials(f, Lk, Dk, a, complex_ok=blk.func != "lyapunov")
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
