"""Taylor expansion of the polar equations about an equilibrium (paper SI section 6.1).

In shifted coordinates psi = gamma - gamma*, r = v - v* (eq 6.1) the polar
system (eq 2.7-2.8) reads, through third order (eq 6.18-6.21)::

    [psi', r'] = A [psi, r] + F(psi, r) + O(4)

A bivariate polynomial is a dict {(i, j): coefficient of psi^i r^j}. The
coefficients below were derived again from eq 6.3 and are checked against
finite differences of :func:`glidecore.runtime.system.polar_rhs` in the tests. One
printed coefficient is wrong: the psi r^2 term of F^2 is -CD' (from
-(v*+r)^2 CD(alpha*+psi)), not -CD'/2 as printed in eq 6.17 and 6.21 (and
B_3 of section 6.4). Eq 6.12 also writes CD''' where eq 6.13 correctly has
CL''' in the psi^3 term of F^1.
"""

from __future__ import annotations

import numpy as np

from ..species import coefficients_of


def polar_taylor(system, alpha: float):
    """(A, F1, F2, v*) at the equilibrium with angle of attack ``alpha`` (rad).

    A is the 2x2 Jacobian (eq 6.22); F1, F2 the second- and third-order
    polynomials of eq 6.20-6.21 (corrected, see module docstring).
    """
    cl, cd = coefficients_of(system).derivatives(alpha, order=3)
    L, L1, L2, L3 = (float(c) for c in cl)
    D, D1, D2, D3 = (float(c) for c in cd)
    v = (L * L + D * D) ** -0.25
    A = np.array([[v * (-L1 - D), -2.0 * L], [v * v * (L - D1), -2.0 * v * D]])
    F1 = {(2, 0): v / 2 * (-L - L2), (1, 1): D - L1, (0, 2): L / v,
          (3, 0): v / 6 * (D - L3), (2, 1): 0.5 * (L - L2), (1, 2): -D / v, (0, 3): -L / v ** 2}
    F2 = {(2, 0): v * v / 2 * (-D - D2), (1, 1): -2.0 * v * D1, (0, 2): -D,
          (3, 0): v * v / 6 * (-L - D3), (2, 1): -v * D2, (1, 2): -D1, (0, 3): 0.0}
    return A, F1, F2, v


def _mul(p, q):
    out = {}
    for (i, j), a in p.items():
        for (k, l), b in q.items():
            out[(i + k, j + l)] = out.get((i + k, j + l), 0.0) + a * b
    return out


def substitute(poly: dict, P: np.ndarray) -> dict:
    """poly(psi, r) with [psi, r] = P [x, y]: the polynomial in (x, y), same dict form."""
    lin = [{(1, 0): P[0, 0], (0, 1): P[0, 1]}, {(1, 0): P[1, 0], (0, 1): P[1, 1]}]
    out = {}
    for (i, j), c in poly.items():
        term = {(0, 0): c}
        for _ in range(i):
            term = _mul(term, lin[0])
        for _ in range(j):
            term = _mul(term, lin[1])
        for k, val in term.items():
            out[k] = out.get(k, 0.0) + val
    return out


def combine(a: float, p: dict, b: float, q: dict) -> dict:
    """a p + b q."""
    out = {k: a * v for k, v in p.items()}
    for k, v in q.items():
        out[k] = out.get(k, 0.0) + b * v
    return out


def partial(poly: dict, i: int, j: int) -> float:
    """d^(i+j) poly / dx^i dy^j at the origin."""
    from math import factorial

    return poly.get((i, j), 0.0) * factorial(i) * factorial(j)
