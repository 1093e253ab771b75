"""Matplotlib figures for the reports, made with matplotlib's object API.

Figures are :class:`matplotlib.figure.Figure` objects rendered by their own
Agg canvas: nothing here imports pyplot or selects a backend, so importing
glidecore never changes the matplotlib state of the program that uses it.
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.figure import Figure


def figure_png(fig: Figure) -> bytes:
    """Render a figure to PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def coefficient_figure(model, title: str = ""):
    """CL, CD and CL/CD against angle of attack (deg): data as markers, fit as lines (paper figure 4)."""
    fig = Figure(figsize=(9.5, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    if np.isfinite(model.alpha_min):
        lo, hi = model.alpha_min, model.alpha_max
    else:
        lo, hi = np.deg2rad(-30), np.deg2rad(90)
    a = np.linspace(lo, hi, 400)
    cl, cd = model.clcd(a)
    d = np.rad2deg(a)
    ax1.plot(d, cl, color="tab:blue", label="$C_L$ fit")
    ax1.plot(d, cd, color="tab:red", label="$C_D$ fit")
    ax2.plot(d, cl / cd, color="tab:purple", label="$C_L/C_D$ fit")
    if hasattr(model, "lift"):
        ax1.plot(np.rad2deg(model.lift.alpha), model.lift.values, "o", ms=4, color="tab:blue", mfc="none",
                 label="$C_L$ data")
        ax1.plot(np.rad2deg(model.drag.alpha), model.drag.values, "s", ms=4, color="tab:red", mfc="none",
                 label="$C_D$ data")
    for ax in (ax1, ax2):
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set_xlabel("angle of attack $\\alpha$ (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, frameon=False)
    ax1.set_ylabel("force coefficient")
    ax2.set_ylabel("lift-to-drag ratio")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


#: colours of the equilibrium types in bifurcation diagrams: cool = attracting, warm = repelling (paper fig 6)
TYPE_COLOURS = {"stable node": "tab:blue", "stable focus": "tab:cyan", "unstable node": "tab:red",
                "unstable focus": "tab:orange", "saddle": "tab:purple"}


def bifurcation_figure(diagram, title: str = ""):
    """Equilibrium glide angle against pitch (deg), coloured by type, with folds, Hopf points and edges
    (paper figure 6). ``diagram`` is a :class:`glidecore.analysis.bifurcation.BifurcationDiagram`."""
    b = diagram.branch
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.subplots()
    th, g = np.rad2deg(b.theta), np.rad2deg(b.gamma)
    types = b.type.astype(str)
    for t, col in TYPE_COLOURS.items():
        m = types == t
        if m.any():
            ax.plot(np.where(m, th, np.nan), np.where(m, g, np.nan), color=col, lw=2.2, label=t)
    for f in diagram.folds:
        ax.plot(np.rad2deg(f.pitch), np.rad2deg(f.gamma), "kD", ms=5)
    for h in diagram.hopf:
        ax.plot(np.rad2deg(h.pitch), np.rad2deg(h.gamma), "k*", ms=10)
    for e in diagram.edges:
        ax.plot(np.rad2deg(e.pitch), np.rad2deg(e.gamma), "x", color="0.4", ms=7)
    if diagram.folds:
        ax.plot([], [], "kD", ms=5, label="fold")
    if diagram.hopf:
        ax.plot([], [], "k*", ms=10, label="Hopf point")
    if diagram.edges:
        ax.plot([], [], "x", color="0.4", label="end of branch (data range or $C_L$ = 0)")
    lo = max(-60.0, np.nanmin(th))
    ax.set_xlim(lo, min(60.0, np.nanmax(th)) + 1)
    ax.set_xlabel("pitch angle $\\theta$ (deg)")
    ax.set_ylabel("equilibrium glide angle $\\gamma^*$ (deg)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, frameon=False, loc="best")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig
