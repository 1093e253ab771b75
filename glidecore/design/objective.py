"""The objective of a :class:`~glidecore.design.problem.Problem`: the size of the change of the curves (a
quadratic form of the coefficients: mean squares relative to the curves' RMS, with a roughness term) and the
linear terms of the other objectives (a window's width, a stability margin)."""

from __future__ import annotations

import numpy as np


class Objective:
    """The objective (a part of :class:`~glidecore.design.problem.Problem`: it uses its ``basis``, ``spec``,
    ``cl_scale``, ``cd_scale`` and ``objective_linear``)."""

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
