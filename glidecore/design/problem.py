"""The design problem: the base curves, the correction basis, the constraint rows, the extras and the objective.

:class:`Problem` holds the data; its concerns live in modules of their own: the design vector
(:mod:`glidecore.design.variables`), the constraint rows (:mod:`glidecore.design.rows`) and the objective
(:mod:`glidecore.design.objective`). :func:`glidecore.design.targets.build_problem` fills one from a design.
"""

from __future__ import annotations

import numpy as np

from .objective import Objective
from .rowfuncs import _delta
from .rows import Block, ConstraintRows, LinearBlock
from .variables import DesignVector, Extra


class Problem(DesignVector, ConstraintRows, Objective):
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
        #: refinement (:func:`~glidecore.design.targets.build_problem`'s ``refine``): extra angles of the window and limit grids
        #: ('alpha', rad), extra fractions of the branch segments ('s': {segment key: fractions}), or
        #: 'dense' (a probe: every grid at DENSE_STEP_DEG, DENSE_POINTS per segment)
        self.refine: dict = {}
