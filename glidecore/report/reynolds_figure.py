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


#: at most this many curves at the Reynolds numbers of stable glides are drawn (each in its own colour)
MAX_GLIDE_CURVES = 10


def family_curves_figure(family, glides) -> Figure:
    """CL, CD (left) and CL/CD (right) of a Reynolds family against the angle of attack, at the Reynolds
    numbers of its stable glides.

    Parameters
    ----------
    family : ReynoldsFamily
    glides : sequence of dict
        One per stable equilibrium: ``reynolds``, ``alpha_deg`` and ``label`` (the legend's text, e.g. its Re
        and pitch). Its curves are the family's at that Re (:meth:`ReynoldsFamily.at`), solid (CL) and
        dashed (CD), with the equilibrium's angle of attack marked on them.

    The members' own curves are drawn faintly in grey behind them.
    """
    fig = Figure(figsize=(9.6, 3.9))
    ax1, ax2 = fig.subplots(1, 2)
    a = np.linspace(family.alpha_min, family.alpha_max, 300)
    deg = np.rad2deg(a)
    for k, (re_, m) in enumerate(zip(family.reynolds, family.models)):
        cl, cd = m.clcd(a)
        lab = plain(f"members (Re {', '.join(f'{r:g}' for r in family.reynolds)})") if k == 0 else None
        ax1.plot(deg, cl, color="0.6", lw=0.9, alpha=0.5, label=lab)
        ax1.plot(deg, cd, color="0.6", lw=0.9, alpha=0.5, ls="--")
        ax2.plot(deg, cl / cd, color="0.6", lw=0.9, alpha=0.5, label=lab)
    colours = [f"C{i}" for i in range(10)]
    for k, g in enumerate(list(glides)[:MAX_GLIDE_CURVES]):
        col = colours[k % len(colours)]
        cl, cd = family.clcd(a, np.full(a.size, g["reynolds"]))
        cl_e, cd_e = family.clcd(np.deg2rad(g["alpha_deg"]), g["reynolds"])
        ax1.plot(deg, cl, color=col, lw=1.6, label=plain(g["label"]))
        ax1.plot(deg, cd, color=col, lw=1.6, ls="--")
        ax1.plot([g["alpha_deg"]] * 2, [cl_e, cd_e], "o", color=col, ms=4)
        ax2.plot(deg, cl / cd, color=col, lw=1.6, label=plain(g["label"]))
        ax2.plot(g["alpha_deg"], cl_e / cd_e, "o", color=col, ms=4)
    ax1.set_ylabel("force coefficient ($C_L$ solid, $C_D$ dashed)")
    ax2.set_ylabel("lift-to-drag ratio $C_L/C_D$")
    for ax in (ax1, ax2):
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set_xlabel("angle of attack $\\alpha$ (deg)")
        ax.grid(alpha=0.3)
    ax1.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return fig
