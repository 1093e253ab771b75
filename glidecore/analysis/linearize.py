"""Verification of the eigenvalue formula (eq 2.10) with python-control.

The glide system (:class:`glidecore.runtime.system.GlideSystem`, eq 2.5-2.6) is
wrapped as a ``control.NonlinearIOSystem`` with states (vx, vz), input pitch
(rad) and outputs (glide angle [rad], speed). At each equilibrium it is linearised with ``control.linearize``.
python-control differentiates with one-sided differences of step ``eps``;
calling it with eps = +h, -h, +h/2 and -h/2 and combining the four results
(central differences and one Richardson step) gives A, B, C, D with error
O(h^4) instead of O(h). The poles of A are compared with eq 2.10, and the
static gain of pitch -> glide angle, -C A^-1 B + D, with the pitch
sensitivity d gamma*/d theta read off the branch.

Splines are piecewise polynomials, so finite differences are exact only
within one piece: the verified equilibria are chosen at least 3 h (in alpha)
away from every spline knot, and h shrinks near knots.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..species import system_of
from ..runtime.system import GlideSystem
from .equilibria import branch_intervals, equilibrium_at

H_DEFAULT = 1e-4  # chosen by a scan of h: rounding ~1e-16/h, truncation ~h^4 f^(5)


def glide_iosys(species, name: str = "glide") -> control.NonlinearIOSystem:
    """The glide system as a python-control nonlinear I/O system.

    ``species``: a :class:`GlideSystem` (its units are kept), or a species id, Species or coefficient
    model (rescaled units). States ``vx``, ``vz`` (rescaled or m/s); input ``pitch`` (rad); outputs
    ``gamma`` (rad) and ``v`` (rescaled or m/s).
    """
    system = species if isinstance(species, GlideSystem) else system_of(species)

    # the finite differences of control.linearize step h past an equilibrium on the edge of the data
    # range: there the continued end pieces, as an integrator sees them
    def updfcn(t, x, u, params):
        return system.rhs(t, x[:2], u[0], outside="extend")

    def outfcn(t, x, u, params):
        out = system.outputs(x[:2], u[0], outside="extend")
        return np.array([out["gamma"], out["v"]], dtype=float)

    return control.nlsys(updfcn, outfcn, states=["vx", "vz"], inputs=["pitch"], outputs=["gamma", "v"],
                         name=name)


def linearize_accurate(sys: control.NonlinearIOSystem, x0, u0, h: float = H_DEFAULT) -> control.StateSpace:
    """``control.linearize`` at eps = +-h, +-h/2, combined to O(h^4) accuracy."""
    def mats(eps):
        L = control.linearize(sys, x0, u0, eps=eps)
        return [np.asarray(M, float) for M in (L.A, L.B, L.C, L.D)]

    def central(eps):
        p, m = mats(eps), mats(-eps)
        return [(a + b) / 2 for a, b in zip(p, m)]

    c1, c2 = central(h), central(h / 2)
    A, B, C, D = [(4 * b - a) / 3 for a, b in zip(c1, c2)]
    return control.ss(A, B, C, D)


def _knots(coeffs) -> np.ndarray:
    ks = [getattr(coeffs, w).spline.get_knots() for w in ("lift", "drag") if hasattr(coeffs, w)]
    return np.unique(np.concatenate(ks)) if ks else np.array([])


@dataclass
class LinearizationCheck:
    """python-control poles and gains against the formulas at each verified equilibrium (angles in rad).

    Made by :func:`verify_linearization`; one entry per equilibrium checked.

    Parameters
    ----------
    alpha, pitch : ndarray
        Angle of attack and pitch of each equilibrium (rad).
    poles : ndarray of complex, shape (n, 2)
        Eigenvalues of python-control's A matrix of the Cartesian system (eq 2.5-2.6), 1 / rescaled time.
    eigenvalues : ndarray of complex, shape (n, 2)
        The formula's eigenvalues, eq 2.10.
    pole_rel_error : ndarray
        max |pole - eigenvalue| of the closer pairing over max |eigenvalue|.
    gain : ndarray
        Static gain D - C A^-1 B of the transfer function pitch -> glide angle (rad per rad).
    sensitivity : ndarray
        d gamma*/d theta read off the branch (dimensionless).
    gain_rel_error : ndarray
        |gain - sensitivity| / max(|sensitivity|, 1).
    types : ndarray of str
        The equilibrium types.

    Attributes
    ----------
    n_equilibria : int
        The number of equilibria checked.
    max_pole_rel_error, max_gain_rel_error : float
        The largest errors.
    """

    alpha: np.ndarray
    pitch: np.ndarray
    poles: np.ndarray  # (n, 2) complex, from control
    eigenvalues: np.ndarray  # (n, 2) complex, eq 2.10
    pole_rel_error: np.ndarray
    gain: np.ndarray  # static gain pitch -> gamma from control
    sensitivity: np.ndarray  # d gamma*/d theta from the branch
    gain_rel_error: np.ndarray
    types: np.ndarray

    @property
    def n_equilibria(self) -> int:
        return int(self.alpha.size)

    @property
    def max_pole_rel_error(self) -> float:
        return float(np.max(self.pole_rel_error))

    @property
    def max_gain_rel_error(self) -> float:
        return float(np.max(self.gain_rel_error))

    def rows(self) -> list[dict]:
        return [{"alpha_deg": float(np.rad2deg(a)), "pitch_deg": float(np.rad2deg(p)), "type": str(t),
                 "poles": [[float(z.real), float(z.imag)] for z in P],
                 "eigenvalues": [[float(z.real), float(z.imag)] for z in E],
                 "pole_rel_error": float(pe), "static_gain": float(g), "pitch_sensitivity": float(s),
                 "gain_rel_error": float(ge)}
                for a, p, t, P, E, pe, g, s, ge in zip(self.alpha, self.pitch, self.types, self.poles,
                                                       self.eigenvalues, self.pole_rel_error, self.gain,
                                                       self.sensitivity, self.gain_rel_error)]

    def as_dict(self) -> dict:
        """JSON-ready (``glide linearize --json``): counts, largest errors and one row per equilibrium."""
        return {"n_equilibria": self.n_equilibria, "max_pole_rel_error": self.max_pole_rel_error,
                "max_gain_rel_error": self.max_gain_rel_error, "rows": self.rows()}

    def _repr_html_(self) -> str:
        """The largest errors overall and per equilibrium type (what Jupyter shows)."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        n = self.n_equilibria
        about = key_value_table([("equilibria checked", n, ""),
                                 ("largest pole error (relative, vs eq 2.10)", self.max_pole_rel_error if n else None,
                                  ""),
                                 ("largest gain error (vs d gamma*/d theta)", self.max_gain_rel_error if n else None,
                                  "")])
        rows = []
        for ty in dict.fromkeys(self.types):
            m = self.types == ty
            rows.append((ty, int(np.count_nonzero(m)), np.rad2deg([self.pitch[m].min(), self.pitch[m].max()]),
                         float(np.max(self.pole_rel_error[m])), float(np.max(self.gain_rel_error[m]))))
        per_type = html_table([("type", ""), ("equilibria", ""), ("pitch min, max", "deg"),
                               ("largest pole error", ""), ("largest gain error", "")], rows, caption="per type")
        return repr_block("python-control linearization check", about, per_type)


def pair_error(poles, eig):
    """Relative error of the closer pairing of two poles with two eigenvalues.

    Parameters
    ----------
    poles, eig : sequence of complex
        Two poles (of a linearisation) and two eigenvalues (of the Jacobian at the same equilibrium).

    Returns
    -------
    float
        The larger distance of the two pairs, for the pairing that makes it smaller, divided by the larger
        eigenvalue's modulus (used by :func:`verify_linearization` and by the scenarios' linear checks).
    """
    e1 = max(abs(poles[0] - eig[0]), abs(poles[1] - eig[1]))
    e2 = max(abs(poles[0] - eig[1]), abs(poles[1] - eig[0]))
    return min(e1, e2) / max(abs(eig[0]), abs(eig[1]))


def verify_linearization(species, n: int = 600, h: float = H_DEFAULT,
                         progress: bool = False) -> LinearizationCheck:
    """Linearise with python-control at ``n`` equilibria spread along the branch and compare.

    Gain relative error is |G - S| / max(|S|, 1): relative for sensitivities of
    order one and larger, absolute where the sensitivity is near zero.
    Equilibria within 1e-6 (relative) of a fold (Delta = 0), where the gain
    is infinite and A singular, are skipped. Samples within 8 h of a knot of the coefficient splines are
    moved off it, so that the finite-difference stencil stays inside one spline piece.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    n : int
        About how many equilibria, spread along the CL > 0 intervals by their length.
    h : float
        Finite-difference step of the linearisation (rescaled velocity; scaled by min(1, v*)), combined at
        h and h/2 to O(h^4).
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    LinearizationCheck
        Poles against eq 2.10 and static gains against the pitch sensitivity, per equilibrium.
    """
    system = system_of(species)
    sys = glide_iosys(system)
    ivs = branch_intervals(system)
    total = sum(hi - lo for lo, hi, *_ in ivs)
    knots = _knots(system.coefficients)
    alphas = []
    for lo, hi, *_ in ivs:
        m = max(2, int(np.ceil(n * (hi - lo) / total)))
        a = np.linspace(lo, hi, m + 2)[1:-1]
        if knots.size:  # move samples off the knots by a few steps
            for i, x in enumerate(a):
                d = np.min(np.abs(knots - x))
                if d < 8 * h:
                    k = knots[np.argmin(np.abs(knots - x))]
                    a[i] = k + np.copysign(8 * h, x - k if x != k else 1.0)
        alphas.extend(a[(a > lo) & (a < hi)])
    it = alphas
    if progress:
        from tqdm import tqdm

        it = tqdm(alphas, desc="linearize", unit="eq")
    rows = []
    for a in it:
        eq = equilibrium_at(system, float(a))
        if abs(eq.delta) < 1e-6:
            continue
        # alpha moves by up to h / v when a state moves by h: keep the stencil inside one spline piece
        hh = h * min(1.0, eq.v)
        lin = linearize_accurate(sys, [eq.vx, eq.vz], [eq.pitch], hh)
        poles = np.linalg.eigvals(np.asarray(lin.A))
        pe = pair_error(poles, eq.eigenvalues)
        A, B, C, D = (np.asarray(M) for M in (lin.A, lin.B, lin.C, lin.D))
        gain = float((D - C @ np.linalg.solve(A, B))[0, 0])
        s = eq.sensitivity
        rows.append((eq.alpha, eq.pitch, poles, eq.eigenvalues, pe, gain, s, abs(gain - s) / max(abs(s), 1.0),
                     eq.type))
    cols = list(zip(*rows))
    return LinearizationCheck(np.array(cols[0]), np.array(cols[1]), np.array(cols[2]), np.array(cols[3]),
                              np.array(cols[4]), np.array(cols[5]), np.array(cols[6]), np.array(cols[7]),
                              np.array(cols[8]))
