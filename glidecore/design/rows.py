"""The constraint rows of a :class:`~glidecore.design.problem.Problem`: blocks of one smooth quantity of the
curves (:mod:`glidecore.design.rowfuncs`) at fixed or moving angles of attack, linear blocks, and their
values and exact Jacobians (complex steps for the partial derivatives, the chain rule through the basis)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .row_values import RowValues
from .rowfuncs import UNITS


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


class ConstraintRows(RowValues):
    """Adding the rows, and the values and Jacobians of them all (each block's by
    :class:`~glidecore.design.row_values.RowValues`); a part of :class:`~glidecore.design.problem.Problem`: it
    uses its ``blocks``, ``linear``, ``extras``, ``size`` and the design vector's :meth:`split`."""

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
