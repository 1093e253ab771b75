"""Hopf points: first Lyapunov coefficient, frequency, and the predicted limit cycle (SI section 6.2).

At a Hopf point tau = 0 (CL' = -3 CD, eq 6.28) with Delta > 0, the
eigenvalues are +-i omega, omega = sqrt(2) v* sqrt(CL^2 - CL CD' - 2 CD^2)
(eq 6.33). In the eigenbasis [psi, r] = P [x, y], P = [[2 CL, 0],
[2 v* CD, omega]] (eq 6.34), the system is x' = -omega y + f, y' = omega x + g
and the Guckenheimer-Holmes coefficient (eq 6.39) is::

    a = (f_xxx + f_xyy + g_xxy + g_yyy) / 16
        + (f_xy (f_xx + f_yy) - g_xy (g_xx + g_yy) - f_xx g_xx + f_yy g_yy) / (16 omega)

This module computes ``a`` three ways:

* :func:`lyapunov_si` -- eq 6.39 with the partials of f = P^-1 F obtained by
  exact polynomial substitution of the (re-derived) expansion 6.20-6.21;
* :func:`lyapunov_si_printed` -- eq 6.39 with the partials exactly as printed
  in eq 6.40-6.41, kept to document that they are wrong;
* :func:`lyapunov_kuznetsov` -- an independent, coordinate-free computation
  (Kuznetsov, Elements of Applied Bifurcation Theory, eq 3.20) with the
  multilinear forms B, C of the polar right-hand side from finite
  differences, normalised so that it equals Re c1 = a.

The printed partials (eq 6.40) disagree with the expansion they are meant to
come from: e.g. F^1_xx = v*(4 CL^3 - 4 CL^3 CL'' + 36 CL CD^2) is printed, but
substituting psi = 2 CL x, r = 2 v* CD x into eq 6.20 gives
F^1_xx = v*(-4 CL^3 - 4 CL^2 CL'' + 40 CL CD^2). The tests show that
:func:`lyapunov_si` agrees with :func:`lyapunov_kuznetsov`, and the printed
list does not; the package uses :func:`lyapunov_si`.

The speed of the crossing is d = d Re(lambda)/d theta. Eq 6.30 gives
(1/2) v* (-CL'' - 3 CD'), which is the derivative with respect to alpha; along
the branch d alpha/d theta = 1/(1 - g'), so d = (1/2) v* (-CL'' - 3 CD') /
(1 - g') (checked against finite differences of the eigenvalues in the
tests). Near the Hopf point the limit cycle has period ~ 2 pi / omega and
radius rho = sqrt(-d/a (theta - theta_H)) in (x, y) (eq 6.42), i.e.
glide-angle amplitude 2 CL rho (eq 6.43); it exists where -d/a (theta -
theta_H) > 0, and is stable when a < 0 (supercritical), unstable when a > 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..runtime.system import polar_rhs
from ..species import coefficients_of
from .equilibria import branch_slopes, equilibrium_state
from .taylor import combine, partial, polar_taylor, substitute


def _hopf_basis(system, alpha):
    A, F1, F2, v = polar_taylor(system, alpha)
    cl, cd = coefficients_of(system).derivatives(alpha, order=1)
    L, D, D1 = float(cl[0]), float(cd[0]), float(cd[1])
    w2 = 2.0 * v * v * (L * L - L * D1 - 2.0 * D * D)
    if w2 <= 0:
        raise ParameterError(f"alpha = {np.rad2deg(alpha):.6g} deg is not a Hopf point: omega^2 = {w2:.6g} <= 0, "
                             "i.e. Delta <= 0 there (eq 6.29 fails)")
    omega = float(np.sqrt(w2))
    P = np.array([[2.0 * L, 0.0], [2.0 * v * D, omega]])
    return A, F1, F2, v, L, D, omega, P


def _gh_a(fx, gx, omega):
    """Eq 6.39 from dicts of partials {'xx': ..., 'xxx': ...} of f and g."""
    return ((fx["xxx"] + fx["xyy"] + gx["xxy"] + gx["yyy"]) / 16.0
            + (fx["xy"] * (fx["xx"] + fx["yy"]) - gx["xy"] * (gx["xx"] + gx["yy"])
               - fx["xx"] * gx["xx"] + fx["yy"] * gx["yy"]) / (16.0 * omega))


_KEYS = {"xx": (2, 0), "xy": (1, 1), "yy": (0, 2), "xxx": (3, 0), "xxy": (2, 1), "xyy": (1, 2), "yyy": (0, 3)}


def lyapunov_si(system, alpha: float) -> float:
    """Eq 6.39 with f = P^-1 F computed by exact substitution into the verified expansion."""
    A, F1, F2, v, L, D, omega, P = _hopf_basis(system, alpha)
    G1, G2 = substitute(F1, P), substitute(F2, P)
    Pi = np.linalg.inv(P)
    f = combine(Pi[0, 0], G1, Pi[0, 1], G2)
    g = combine(Pi[1, 0], G1, Pi[1, 1], G2)
    fx = {k: partial(f, *ij) for k, ij in _KEYS.items()}
    gx = {k: partial(g, *ij) for k, ij in _KEYS.items()}
    return float(_gh_a(fx, gx, omega))


def printed_partials(system, alpha: float) -> dict:
    """The partial derivatives F^i_.. exactly as printed in eq 6.40 (for the record; they are wrong)."""
    cl, cd = coefficients_of(system).derivatives(alpha, order=3)
    L, L1, L2, L3 = (float(c) for c in cl)
    D, D1, D2, D3 = (float(c) for c in cd)
    v = (L * L + D * D) ** -0.25
    w = float(np.sqrt(2.0 * v * v * (L * L - L * D1 - 2 * D * D)))
    K = L * L - L * D1 - 2 * D * D
    F1 = {"xx": v * (4 * L ** 3 - 4 * L ** 3 * L2 + 36 * L * D * D), "xy": w * 12 * L * D, "yy": v * 4 * L * K,
          "xxx": -v * (8 * L ** 3 * L3 + 24 * L * L * D * L2 + 96 * L * D ** 3 - 32 * L ** 3 * D),
          "xyy": -v * 32 * D * L * K,
          "xxy": v * (4 * (L - L2) * L * L * (w / v) - 40 * L * D * D * (w / v)),
          "yyy": -v * 12 * L * K * (w / v)}
    F2 = {"xx": -v * v * (4 * L * L * D + 8 * D ** 3 + 4 * L * L * D2 + 16 * L * D * D1),
          "xy": -v * w * (L * L1 + D * D), "yy": -v * v * 4 * D * K,
          "xxy": -v * w * (8 * L * L * D2 + 8 * L * D * D1), "yyy": 0.0}
    return {"F1": F1, "F2": F2, "omega": w, "v": v, "CL": L, "CD": D}


def lyapunov_si_printed(system, alpha: float) -> float:
    """Eq 6.39 with the printed partials of eq 6.40 mapped to f = P^-1 F through eq 6.41.

    (Eq 6.39 needs f_xx, f_xy, f_yy, f_xxx, f_xyy and g_xx, g_xy, g_yy, g_xxy,
    g_yyy; eq 6.40 prints every F entry these need.)
    """
    pp = printed_partials(system, alpha)
    F1, F2, w, v, L, D = pp["F1"], pp["F2"], pp["omega"], pp["v"], pp["CL"], pp["CD"]
    fx = {k: F1[k] / (2 * L) for k in ("xx", "xy", "yy", "xxx", "xyy")}
    gx = {}
    for k in ("xx", "xy", "yy", "xxy", "yyy"):
        gx[k] = -(v * D) / (w * L) * F1[k] + F2[k] / w
    return float(_gh_a(fx, gx, w))


def _derivative_tensors(system, alpha, pitch, h=2e-3):
    """Second and third derivative tensors of the polar RHS at the equilibrium (:func:`stencil_tensors`)."""
    g, _, v, *_ = equilibrium_state(system, alpha)
    x0 = np.array([float(g), float(v)])
    coeffs = coefficients_of(system)
    return stencil_tensors(lambda gam, vel: polar_rhs(gam, vel, pitch, coeffs, outside="extend"), x0, h)


def stencil_tensors(fun, x0, h=2e-3):
    """Second and third derivative tensors H[i, j, k], T[i, j, k, l] of a planar right-hand side at ``x0``, by
    central differences with one Richardson step (error O(h^4)); all stencil points are evaluated in one
    vectorised call ``fun(x_array, y_array) -> (f1_array, f2_array)``."""
    x0 = np.asarray(x0, float)
    signs3 = np.array([(a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)], float)
    signs2 = signs3[::2, :2]  # (+,+), (+,-), (-,+), (-,-)
    idx2 = [(i, j) for i in range(2) for j in range(2)]
    idx3 = [(i, j, k) for i in range(2) for j in range(2) for k in range(2)]
    E = np.eye(2)
    # the stencil points, in the order the loops below read them: per step s, each (i, j) with its four
    # sign pairs, then each (i, j, k) with its eight sign triples (the same operations as point by point)
    i2 = np.repeat(np.array(idx2), len(signs2), axis=0)
    s2 = np.tile(signs2, (len(idx2), 1))
    i3 = np.repeat(np.array(idx3), len(signs3), axis=0)
    s3 = np.tile(signs3, (len(idx3), 1))
    parts = []
    for s in (h, h / 2):
        parts.append(x0 + s * (s2[:, :1] * E[i2[:, 0]] + s2[:, 1:2] * E[i2[:, 1]]))
        parts.append(x0 + s * (s3[:, :1] * E[i3[:, 0]] + s3[:, 1:2] * E[i3[:, 1]] + s3[:, 2:3] * E[i3[:, 2]]))
    P = np.concatenate(parts)
    F = np.array(fun(P[:, 0], P[:, 1])).T  # (n_points, 2)
    w2 = np.prod(signs2, axis=1)
    w3 = np.prod(signs3, axis=1)
    H = np.zeros((2, 2, 2))
    T = np.zeros((2, 2, 2, 2))
    pos = 0
    d2, d3 = {}, {}
    for s in (h, h / 2):
        for ij in idx2:
            d2[s, ij] = w2 @ F[pos:pos + 4] / (4 * s * s)
            pos += 4
        for ijk in idx3:
            d3[s, ijk] = w3 @ F[pos:pos + 8] / (8 * s ** 3)
            pos += 8
    for ij in idx2:
        H[:, ij[0], ij[1]] = (4 * d2[h / 2, ij] - d2[h, ij]) / 3
    for ijk in idx3:
        T[:, ijk[0], ijk[1], ijk[2]] = (4 * d3[h / 2, ijk] - d3[h, ijk]) / 3
    return H, T


def lyapunov_kuznetsov(system, alpha: float, h: float = 2e-3) -> float:
    """Re c1 by Kuznetsov's invariant formula with finite-difference multilinear forms (independent of eq 6.40).

    With A q = i omega q, A^T p = -i omega p, <p, q> = conj(p) . q = 1 and
    q = P (1, -i) / 2 (so that z = x + i y in the eigenbasis of eq 6.34)::

        Re c1 = 1/2 Re[<p, C(q,q,qbar)> - 2 <p, B(q, A^-1 B(q,qbar))> + <p, B(qbar, (2 i omega - A)^-1 B(q,q))>]
    """
    A, F1, F2, v, L, D, omega, P = _hopf_basis(system, alpha)
    pitch = alpha - float(np.arctan2(D, L))
    H, T = _derivative_tensors(system, alpha, pitch, h)
    return kuznetsov_re_c1(A, H, T, P @ np.array([1.0, -1j]) / 2.0, omega)


def kuznetsov_re_c1(A, H, T, q, omega: float) -> float:
    """Re c1 of Kuznetsov's invariant formula (Elements of Applied Bifurcation Theory, eq 3.20) from the
    Jacobian ``A`` (eigenvalues +- i ``omega``), the derivative tensors ``H``, ``T`` and the eigenvector ``q``
    (A q = i omega q; its scale fixes the coordinates the coefficient is in), with p normalised by
    conj(p) . q = 1 (the formula of :func:`lyapunov_kuznetsov`)."""
    Aj = A
    w, V = np.linalg.eig(Aj.T)
    p = V[:, np.argmin(np.abs(w + 1j * omega))]
    p = p / np.conj(np.vdot(p, q))  # make conj(p) . q = 1

    def B(a, b):
        return np.einsum("ijk,j,k->i", H, a, b)

    def C(a, b, c):
        return np.einsum("ijkl,j,k,l->i", T, a, b, c)

    term = (np.vdot(p, C(q, q, np.conj(q)))
            - 2 * np.vdot(p, B(q, np.linalg.solve(Aj, B(q, np.conj(q)))))
            + np.vdot(p, B(np.conj(q), np.linalg.solve(2j * omega * np.eye(2) - Aj, B(q, q)))))
    return float(0.5 * term.real)


@dataclass
class HopfPoint:
    """A Hopf point of the branch (angles in rad, rescaled units): tau = 0 (eq 2.11, SI eq 6.28) with Delta > 0.

    Parameters
    ----------
    alpha, pitch, gamma : float
        Angle of attack, pitch theta_H and glide angle of the Hopf point (rad).
    v : float
        Equilibrium speed v* (rescaled).
    omega : float
        Frequency at the Hopf point (rad per rescaled time), SI eq 6.33.
    lyapunov : float
        The first Lyapunov coefficient a of SI eq 6.39, with re-derived partial derivatives (verified
        against ``lyapunov_independent``; see the paper notes).
    lyapunov_independent : float
        The same coefficient by Kuznetsov's formula, an independent computation.
    lyapunov_printed : float
        a with the partial derivatives of SI eq 6.40 as printed (kept to show the slip).
    d : float
        d Re(lambda) / d theta (per rad): SI eq 6.30, divided by d theta/d alpha (SI eq 6.30 is the derivative
        with respect to alpha).
    direction : str
        'stable to unstable' or 'unstable to stable' as pitch increases.
    criticality : str
        'subcritical' (unstable cycle, a > 0) or 'supercritical' (stable cycle, a < 0).
    cycle_side : int
        +1 if the cycle exists for pitch > theta_H, -1 if below (0 if a or d is 0).
    cl : float
        CL at the Hopf point (the amplitude of SI eq 6.43 scales with it).

    Attributes
    ----------
    period : float
        Predicted period 2 pi / omega of the cycle near the Hopf point (rescaled time).
    """

    alpha: float
    pitch: float
    gamma: float
    v: float
    omega: float
    lyapunov: float
    lyapunov_independent: float
    lyapunov_printed: float
    d: float
    direction: str
    criticality: str
    cycle_side: int
    cl: float

    @property
    def period(self) -> float:
        """Predicted period 2 pi / omega of the cycle near the Hopf point (rescaled time)."""
        return 2 * np.pi / self.omega

    def amplitude(self, pitch) -> np.ndarray:
        """Predicted glide-angle amplitude 2 CL sqrt(-d/a (theta - theta_H)) in rad (eq 6.43); NaN where no cycle."""
        arg = -self.d / self.lyapunov * (np.asarray(pitch, float) - self.pitch)
        with np.errstate(invalid="ignore"):
            return np.where(arg >= 0, 2 * self.cl * np.sqrt(np.abs(arg)), np.nan)

    def as_dict(self) -> dict:
        return {"pitch_deg": float(np.rad2deg(self.pitch)), "gamma_deg": float(np.rad2deg(self.gamma)),
                "alpha_deg": float(np.rad2deg(self.alpha)), "v": self.v, "omega": self.omega,
                "period": self.period, "lyapunov": self.lyapunov,
                "lyapunov_independent": self.lyapunov_independent, "lyapunov_printed_si": self.lyapunov_printed,
                "d": self.d, "direction": self.direction, "criticality": self.criticality}

    def _repr_html_(self) -> str:
        """The Hopf point's quantities with units and equations (what Jupyter shows)."""
        from ..io.html_repr import key_value_table, repr_block

        d = np.rad2deg
        rows = [("pitch", d(self.pitch), "deg"), ("glide angle", d(self.gamma), "deg"),
                ("angle of attack", d(self.alpha), "deg"), ("v", self.v, "rescaled"),
                ("omega (SI 6.33)", self.omega, "rad/rescaled time"), ("period", self.period, "rescaled time"),
                ("first Lyapunov coefficient (SI 6.39)", self.lyapunov, ""),
                ("same, independent (Kuznetsov)", self.lyapunov_independent, ""),
                ("same, SI 6.40 as printed", self.lyapunov_printed, ""),
                ("d Re(lambda)/d theta", self.d, "1/(rescaled time rad)"), ("direction", self.direction, ""),
                ("criticality", self.criticality, "")]
        return repr_block(f"Hopf point ({self.criticality}) at pitch {d(self.pitch):.4f} deg", key_value_table(rows))


def hopf_point(system, alpha: float) -> HopfPoint:
    """All Hopf quantities at a located Hopf point (tau(alpha) = 0, Delta > 0)."""
    A, F1, F2, v, L, D, omega, P = _hopf_basis(system, alpha)
    cl, cd = coefficients_of(system).derivatives(alpha, order=2)
    L2, D1 = float(cl[2]), float(cd[1])
    gamma = float(np.arctan2(D, L))
    d = 0.5 * v * (-L2 - 3 * D1) / float(branch_slopes(system, alpha)[1])
    a = lyapunov_si(system, alpha)
    side = int(np.sign(-d / a)) if a != 0 and d != 0 else 0
    return HopfPoint(float(alpha), float(alpha - gamma), gamma, float(v), omega, a,
                     lyapunov_kuznetsov(system, alpha), lyapunov_si_printed(system, alpha), float(d),
                     "stable to unstable" if d > 0 else "unstable to stable",
                     "subcritical" if a > 0 else "supercritical", side, L)
