"""The first Lyapunov coefficient at a Hopf point of a Reynolds family (issue 33).

At a Hopf point of the Re-dependent model (trace J = 0, det J = omega^2 > 0, J the generalised Jacobian of
:func:`glidecore.analysis.reynolds.jacobian`), the coefficient is Kuznetsov's invariant formula
(Elements of Applied Bifurcation Theory, eq 3.20; :func:`glidecore.analysis.hopf.kuznetsov_re_c1`) with the
second and third derivative tensors of the whole (gamma, v) right-hand side
:func:`glidecore.analysis.reynolds.rhs`, the speed partials through Re = Re* v included: exact from the
family's partials in alpha and ln Re (:func:`exact_tensors`), or, as an independent check, central
differences with one Richardson step (:func:`glidecore.analysis.hopf.stencil_tensors`).

**Coordinates.** The coefficient's size depends on the scale of the eigenvector q; its sign does not. glide
takes q = P (1, -i) / 2 with

    P = [[-J12, 0], [J11, omega]],

the real basis in which J = [[0, -omega], [omega, 0]] and whose first coordinate is along the glide angle.
With curves that do not depend on Re, J12 = -2 CL and J11 = 2 v CD at the Hopf point, so P is SI eq 6.34 and
the coefficient is the Guckenheimer-Holmes a of SI eq 6.39 (:class:`glidecore.analysis.hopf.HopfPoint`'s
``lyapunov``). a < 0: supercritical (a small stable orbit where the equilibrium is unstable); a > 0:
subcritical (a small unstable orbit where it is stable).

The crossing speed d = d Re(lambda) / d theta = (d trace J / d alpha) / (2 d theta / d alpha) is taken by
central differences along the branch (:func:`glidecore.analysis.reynolds_bifurcation.crossing_speed`). Near
the Hopf point the orbit has radius rho = sqrt(-d / a (theta - theta_H)) in P's coordinates (SI eq 6.42),
where that is real.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .hopf import kuznetsov_re_c1, stencil_tensors
from .reynolds import jacobian, rhs

def hopf_basis(gamma: float, v: float, pitch: float, family, re_star: float):
    """(J, omega, P) at an equilibrium with det J > 0: the generalised Jacobian, omega = sqrt(det J) and the
    module docstring's basis P."""
    J = jacobian(gamma, v, pitch, family, re_star)
    det = float(np.linalg.det(J))
    if not det > 0:
        raise ParameterError(f"the equilibrium at glide angle {np.rad2deg(gamma):.6g} deg is not a Hopf point: "
                             f"det J = {det:.6g} <= 0")
    omega = float(np.sqrt(det))
    return J, omega, np.array([[-J[0, 1], 0.0], [J[0, 0], omega]])


def exact_tensors(gamma: float, v: float, pitch: float, family, re_star: float):
    """H[i, a, b], T[i, a, b, c]: the second and third partials of (gamma', v') in x = (gamma, v), exact from
    the family's partials of CL, CD in alpha and x = ln Re (``family.derivatives``, orders 3 and 3).

    With G(gamma, v) = C(gamma + theta, ln(Re* v)) the v-derivatives follow Faa di Bruno (d x / d v = 1/v):
    G_v = C_x / v, G_vv = (C_xx - C_x) / v^2, G_vvv = (C_xxx - 3 C_xx + 2 C_x) / v^3; then
    d^k/dv^k (v G) = v G_k + k G_(k-1), d^k/dv^k (v^2 G) = v^2 G_k + 2 k v G_(k-1) + k (k-1) G_(k-2), and
    d^k/dv^k (1/v) = (-1)^k k! / v^(k+1).
    """
    cl, cd = family.derivatives(gamma + pitch, re_star * v, 3, 3)

    def in_v(c):  # c[j, m] = d^j/d alpha^j d^m/dx^m C  ->  g[j, k] = d^j/d gamma^j d^k/dv^k G
        g = np.zeros((4, 4))
        for j in range(4):
            g[j, 0] = c[j, 0]
            g[j, 1] = c[j, 1] / v
            g[j, 2] = (c[j, 2] - c[j, 1]) / v ** 2
            g[j, 3] = (c[j, 3] - 3 * c[j, 2] + 2 * c[j, 1]) / v ** 3
        return g

    L, D = in_v(np.asarray(cl, float)), in_v(np.asarray(cd, float))
    trig = [np.cos(gamma), -np.sin(gamma), -np.cos(gamma), np.sin(gamma)]  # d^j cos / d gamma^j
    strig = [np.sin(gamma), np.cos(gamma), -np.sin(gamma), -np.cos(gamma)]
    fact = [1, 1, 2, 6]

    def f1(j, k):
        vg = v * L[j, k] + (k * L[j, k - 1] if k else 0.0)
        return -vg + trig[j] * (-1) ** k * fact[k] / v ** (k + 1)

    def f2(j, k):
        v2g = v * v * D[j, k] + (2 * k * v * D[j, k - 1] if k >= 1 else 0.0) + (k * (k - 1) * D[j, k - 2] if k >= 2
                                                                              else 0.0)
        return -v2g + (strig[j] if k == 0 else 0.0)

    H = np.zeros((2, 2, 2))
    T = np.zeros((2, 2, 2, 2))
    for idx in np.ndindex(2, 2):
        k = sum(idx)
        H[(0,) + idx], H[(1,) + idx] = f1(2 - k, k), f2(2 - k, k)
    for idx in np.ndindex(2, 2, 2):
        k = sum(idx)
        T[(0,) + idx], T[(1,) + idx] = f1(3 - k, k), f2(3 - k, k)
    return H, T


def family_lyapunov(gamma: float, v: float, pitch: float, family, re_star: float, h: float | None = None) -> float:
    """The first Lyapunov coefficient a (the module docstring's coordinates) at the Hopf point (gamma, v) of
    ``family`` at pitch ``pitch`` (rad) and Re* ``re_star``.

    ``h`` None: the derivative tensors are exact (:func:`exact_tensors`); a step ``h``: they are central
    differences of :func:`~glidecore.analysis.reynolds.rhs` with one Richardson step (an independent check;
    the members' fitted splines have third derivatives that jump at their knots, so a step must stay well
    inside one piece, ~1e-4 rad, for the differences to converge).
    """
    J, omega, P = hopf_basis(gamma, v, pitch, family, re_star)
    if h is None:
        H, T = exact_tensors(gamma, v, pitch, family, re_star)
    else:
        if not (np.isfinite(h) and h > 0):
            raise ParameterError(f"the finite-difference step must be finite and positive, got {h!r}")
        H, T = stencil_tensors(lambda g, vv: rhs(g, vv, pitch, family, re_star), (gamma, v), h)
    # at the exact Hopf point trace J = 0; the located one has |trace| ~ 1e-14: J's own eigenvector is used
    w, V = np.linalg.eig(J)
    k = int(np.argmax(w.imag))
    q = V[:, k] * (P[0, 0] / 2.0) / V[0, k]  # scaled so that its first entry is P's, -J12 / 2
    return kuznetsov_re_c1(J, H, T, q, float(w[k].imag))


def criticality(a: float) -> str:
    """'supercritical' (a < 0), 'subcritical' (a > 0) or 'degenerate' (a = 0)."""
    return "supercritical" if a < 0 else "subcritical" if a > 0 else "degenerate"


def type_text(h) -> str:
    """'first Lyapunov coefficient a (supercritical: ...)' of a ReynoldsHopf, or why it is not given."""
    if h.lyapunov is None:
        return "first Lyapunov coefficient not computed (the branch around it leaves the family's data)"
    side = {1: "above", -1: "below"}.get(h.cycle_side)
    kind = {"supercritical": "a stable", "subcritical": "an unstable"}.get(h.criticality)
    where = f": {kind} small orbit at pitch {side} it" if side and kind else ""
    return f"first Lyapunov coefficient {h.lyapunov:.4g} ({h.criticality}{where})"
