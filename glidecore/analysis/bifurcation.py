"""Pitch bifurcation diagram: folds, Hopf points and edges of the equilibrium branch (paper section 3.2).

Folds (saddle-node points) are roots of Delta(alpha) (proportional to
d theta/d alpha), Hopf points roots of tau(alpha) with Delta > 0; both are
bracketed on a fine alpha grid and refined by brentq to 1e-14 rad. Where the
branch stops because the data range stops (or CL reaches 0, where the glide
angle would pass 90 deg), that is an *edge*, not a fold.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..species import system_of
from .equilibria import XTOL, EquilibriumBranch, branch, branch_intervals, equilibrium_state, tau_delta
from .hopf import HopfPoint, hopf_point


@dataclass
class Fold:
    """A saddle-node point: alpha, pitch, gamma in rad; v rescaled; ``kind`` 'max pitch' or 'min pitch'."""

    alpha: float
    pitch: float
    gamma: float
    v: float
    kind: str

    def as_dict(self) -> dict:
        return {"pitch_deg": float(np.rad2deg(self.pitch)), "gamma_deg": float(np.rad2deg(self.gamma)),
                "alpha_deg": float(np.rad2deg(self.alpha)), "v": self.v, "kind": self.kind}

    def _repr_html_(self) -> str:
        """The fold with units (what Jupyter shows)."""
        from ..io.html_repr import key_value_table, repr_block

        d = np.rad2deg
        return repr_block(f"Fold ({self.kind})", key_value_table(
            [("kind", self.kind, ""), ("pitch", d(self.pitch), "deg"), ("glide angle", d(self.gamma), "deg"),
             ("angle of attack", d(self.alpha), "deg"), ("v", self.v, "rescaled")]))


@dataclass
class Edge:
    """An end of the branch: alpha, pitch, gamma in rad; ``reason`` 'data range' or 'CL = 0'."""

    alpha: float
    pitch: float
    gamma: float
    reason: str

    def as_dict(self) -> dict:
        return {"pitch_deg": float(np.rad2deg(self.pitch)), "gamma_deg": float(np.rad2deg(self.gamma)),
                "alpha_deg": float(np.rad2deg(self.alpha)), "reason": self.reason}

    def _repr_html_(self) -> str:
        """The edge with units (what Jupyter shows)."""
        from ..io.html_repr import key_value_table, repr_block

        d = np.rad2deg
        return repr_block(f"Edge of the branch ({self.reason})", key_value_table(
            [("reason", self.reason, ""), ("pitch", d(self.pitch), "deg"), ("glide angle", d(self.gamma), "deg"),
             ("angle of attack", d(self.alpha), "deg")]))


@dataclass
class BifurcationDiagram:
    """Result of :func:`critical_points`: folds, Hopf points, edges and the sampled branch.

    The pitch bifurcation diagram (paper section 3.2, figure 6): the equilibrium branch over pitch, with
    its folds (Delta = 0, eq 2.12) and Hopf points (tau = 0 with Delta > 0, eq 2.11).

    Parameters
    ----------
    folds : list of Fold
        Saddle-node points ('max pitch' or 'min pitch'), angles in rad, speed rescaled.
    hopf : list of HopfPoint
        Hopf points with their first Lyapunov coefficient and criticality.
    edges : list of Edge
        The ends of the branch: where it leaves the data range or CL reaches 0 (angles in rad).
    branch : EquilibriumBranch
        The sampled branch, for drawing.
    """

    folds: list[Fold]
    hopf: list[HopfPoint]
    edges: list[Edge]
    branch: EquilibriumBranch = field(repr=False)

    def as_dict(self) -> dict:
        """JSON-ready (``glide bifurcation --json``): folds, hopf, edges and the branch samples (degrees)."""
        return {"folds": [f.as_dict() for f in self.folds], "hopf": [h.as_dict() for h in self.hopf],
                "edges": [e.as_dict() for e in self.edges], "branch": self.branch.as_dict()}

    def _repr_html_(self) -> str:
        """Tables of the folds, Hopf points and edges with units (what Jupyter shows)."""
        from ..io.html_repr import html_table, repr_block

        d = np.rad2deg
        folds = html_table([("kind", ""), ("pitch", "deg"), ("glide angle", "deg"), ("angle of attack", "deg"),
                            ("v", "rescaled")],
                           [(f.kind, d(f.pitch), d(f.gamma), d(f.alpha), f.v) for f in self.folds],
                           caption=f"{len(self.folds)} fold(s)")
        hopf = html_table([("pitch", "deg"), ("glide angle", "deg"), ("angle of attack", "deg"),
                           ("omega", "rad/rescaled time"), ("period", "rescaled time"),
                           ("first Lyapunov coefficient (SI 6.39)", ""), ("criticality", "")],
                          [(d(h.pitch), d(h.gamma), d(h.alpha), h.omega, h.period, h.lyapunov,
                            h.criticality) for h in self.hopf],
                          caption=f"{len(self.hopf)} Hopf point(s)")
        edges = html_table([("reason", ""), ("pitch", "deg"), ("glide angle", "deg"), ("angle of attack", "deg")],
                           [(e.reason, d(e.pitch), d(e.gamma), d(e.alpha)) for e in self.edges],
                           caption=f"{len(self.edges)} edge(s) of the branch")
        return repr_block("Bifurcation diagram", folds, hopf, edges,
                          notes=[f"branch: {len(self.branch.alpha)} samples, angle of attack "
                                 f"{d(np.min(self.branch.alpha)):.2f} to {d(np.max(self.branch.alpha)):.2f} deg"
                                 if len(self.branch.alpha) else "branch: no samples"])


def _roots(fun, a, f):
    """Roots of ``fun`` bracketed by sign changes of its samples ``f`` on the grid ``a``, refined by brentq."""
    out = [a[i] for i in np.flatnonzero(f[1:-1] == 0.0) + 1]
    for i in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0):
        out.append(brentq(lambda x: float(fun(x)), a[i], a[i + 1], xtol=XTOL, rtol=4 * np.finfo(float).eps))
    return sorted(out)


def critical_points(species, n_grid: int = 8001, n_branch: int = 2001) -> BifurcationDiagram:
    """Folds, Hopf points and edges of the equilibrium branch, each located to ~1e-13 rad in alpha.

    Folds are the roots of Delta (eq 2.12), Hopf points the roots of tau (eq 2.11) where Delta > 0, both
    bracketed on a grid of alpha and refined by brentq. Computed once per system
    (:meth:`~glidecore.runtime.system.GlideSystem.memo`): every analysis of the same model shares it.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    n_grid : int
        Bracketing angles per CL > 0 interval.
    n_branch : int
        Branch samples kept for drawing (:func:`glidecore.analysis.equilibria.branch`).

    Returns
    -------
    BifurcationDiagram
        The folds, Hopf points and edges in increasing alpha per interval, and the branch.

    Raises
    ------
    ParameterError
        ``n_branch < 2`` (from :func:`~glidecore.branch`).
    """
    system = system_of(species)
    return system.memo(("critical_points", int(n_grid), int(n_branch)),
                       lambda: _critical_points(system, int(n_grid), int(n_branch)))


def _critical_points(system, n_grid: int, n_branch: int) -> BifurcationDiagram:
    folds, hopfs, edges = [], [], []
    for lo, hi, why_lo, why_hi in branch_intervals(system):
        for a, why in ((lo, why_lo), (hi, why_hi)):
            if why == "pitch span":
                continue
            g, th, *_ = equilibrium_state(system, a)
            edges.append(Edge(float(a), float(th), float(g), why))
        grid = np.linspace(lo, hi, n_grid)
        tau, delta = tau_delta(system, grid)
        for a in _roots(lambda x: tau_delta(system, x)[1], grid, delta):
            g, th, v, *_ = equilibrium_state(system, a)
            # theta(alpha) has a maximum where d theta/d alpha = (Delta CD^2/(CL^2+CD^2)) goes from + to -
            h = 1e-6
            kind = "max pitch" if tau_delta(system, a - h)[1] > 0 else "min pitch"
            folds.append(Fold(float(a), float(th), float(g), float(v), kind))
        for a in _roots(lambda x: tau_delta(system, x)[0], grid, tau):
            if tau_delta(system, a)[1] > 0:
                hopfs.append(hopf_point(system, a))
    return BifurcationDiagram(folds, hopfs, edges, branch(system, n_branch))
