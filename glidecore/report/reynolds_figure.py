"""The pitch bifurcation diagrams of one Reynolds family at several sizes, side by side (matplotlib object API)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .plotting import TYPE_COLOURS, plain


def sizes_figure(diagrams, labels, title: str = "") -> Figure:
    """One panel per size: the branch of :func:`glidecore.analysis.reynolds_bifurcation.reynolds_bifurcation`
    (glide angle over pitch, degrees) coloured by equilibrium type, folds (diamonds) and Hopf points (stars);
    the panels share their axes, so a change of shape between sizes shows as one."""
    n = len(diagrams)
    fig = Figure(figsize=(3.6 * n + 0.6, 4.2))
    axes = fig.subplots(1, n, sharex=True, sharey=True, squeeze=False)[0]
    for ax, d, label in zip(axes, diagrams, labels):
        b = d.branch
        th, g = np.asarray(b["pitch_deg"]), np.asarray(b["gamma_deg"])
        types, seg = np.asarray(b["type"], dtype=object), np.asarray(b["segment"])
        for s in np.unique(seg):
            for t, col in TYPE_COLOURS.items():
                m = (types == t) & (seg == s)
                if m.any():
                    ax.plot(np.where(m, th, np.nan), np.where(m, g, np.nan), color=col, lw=2.0)
        for f in d.folds:
            ax.plot(f.pitch_deg, f.gamma_deg, "kD", ms=4.5)
        for h in d.hopf:
            ax.plot(h.pitch_deg, h.gamma_deg, "k*", ms=9)
        ax.set_title(plain(f"{label}\nRe* {d.re_star:.4g}"), fontsize=9)
        ax.set_xlabel("pitch angle $\\theta$ (deg)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("equilibrium glide angle $\\gamma^*$ (deg)")
    for t, col in TYPE_COLOURS.items():
        if any(t in d.branch["type"] for d in diagrams):
            axes[-1].plot([], [], color=col, lw=2.0, label=t)
    if any(d.folds for d in diagrams):
        axes[-1].plot([], [], "kD", ms=4.5, label="fold")
    if any(d.hopf for d in diagrams):
        axes[-1].plot([], [], "k*", ms=9, label="Hopf point")
    axes[-1].legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(plain(title), fontsize=10)
    fig.tight_layout()
    return fig
