"""Figures of pitch histories (issue 23): matplotlib Figure objects (object API, no pyplot), like
:mod:`glidecore.report.species_figures`.

* :func:`history_figure`: theta(t) with its 95 % band beside step 1's pointwise estimates, the best constant
  pitch and pitch 0; and the measured against the reproduced velocities (pitch history, pitch 0);
* :func:`bifurcation_path_figure`: the path (theta(t), gamma(t)) over the species' pitch bifurcation diagram,
  coloured by time, as the paper's conclusion suggests;
* :func:`vpd_history_figure`: the measured and the reproduced velocity trajectories on the velocity polar
  diagram at the history's mean pitch (rescaled velocities, eq 2.5-2.6), coloured by time;
* :func:`overview_figure`: every trial's theta(t) with its band, small multiples.

Angles in degrees on every axis; velocities in m/s, or rescaled on the velocity polar diagram.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from .plotting import plain

DEG = 180.0 / math.pi
CMAP = "viridis"


def _coloured_path(ax, x, y, t, lw=2.2, zorder=9, label=None):
    pts = np.column_stack([x, y]).reshape(-1, 1, 2)
    seg = np.concatenate([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(seg, cmap=CMAP, linewidths=lw, zorder=zorder, label=label)
    lc.set_array(0.5 * (t[1:] + t[:-1]))
    ax.add_collection(lc)
    return lc


def pitch_limits_deg(h, margin: float = 0.5, least: float = 5.0) -> tuple[float, float]:
    """The pitch axis (deg) of a history's plots: theta(t), the best constant pitch and 0, widened by ``margin``
    of their span (at least ``least`` deg). The 95 % band is not used: where the film's first or last samples
    hardly constrain the pitch it reaches hundreds of degrees and would flatten the history to a line."""
    vals = np.concatenate([np.asarray(h.theta) * DEG, [h.constant_pitch * DEG, 0.0]])
    lo, hi = float(np.min(vals)), float(np.max(vals))
    pad = margin * max(hi - lo, least)
    return lo - pad, hi + pad


def history_figure(h) -> Figure:
    """theta(t) (left) and the velocities (right) of one :class:`~glidecore.analysis.pitch_history.PitchHistory`."""
    fig = Figure(figsize=(9.6, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    t = h.t - h.t0
    lo, hi = h.band()
    ax1.fill_between(t, lo * DEG, hi * DEG, color="tab:blue", alpha=0.25, lw=0, label="95 % band")
    ax1.plot(t, h.pointwise.theta * DEG, ".", ms=2, color="0.55", label="step 1: pointwise")
    ax1.plot(t, h.theta * DEG, color="tab:blue", lw=1.8, label="pitch history")
    ax1.axhline(h.constant_pitch * DEG, color="tab:orange", ls="--", lw=1.2,
                label=f"best constant ({h.constant_pitch * DEG:.2f} deg)")
    ax1.axhline(0.0, color="black", lw=0.8, ls=":", label="pitch 0 (the paper)")
    ax1.set_ylim(*pitch_limits_deg(h))  # the band may leave the axis where the film hardly constrains the pitch
    ax1.set_xlabel("time since the first sample (s)")
    ax1.set_ylabel("pitch angle $\\theta$ (deg)")
    ax1.set_title(f"{plain(h.label)}: {plain(h.species)}", fontsize=9)
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=7, frameon=False)
    ax2.plot(t, h.film.vx, color="black", lw=1.4, label="$v_x$ film")
    ax2.plot(t, h.film.vz, color="black", lw=1.4, ls="--", label="$v_z$ film")
    ax2.plot(t, h.model_velocity[:, 0], color="tab:blue", lw=1.2, label="pitch history")
    ax2.plot(t, h.model_velocity[:, 1], color="tab:blue", lw=1.2, ls="--")
    c = h.comparisons
    ax2.set_title(f"RMS speed error {c['history'].rms_v:.3f} m/s (pitch 0: {c['pitch_0'].rms_v:.3f}, constant: "
                  f"{c['constant'].rms_v:.3f})", fontsize=8)
    ax2.set_xlabel("time since the first sample (s)")
    ax2.set_ylabel("velocity (m/s)")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return fig


def bifurcation_path_figure(h, model, diag=None) -> Figure:
    """The pitch history as the path (theta(t), gamma(t)) of the reproduced glide over the pitch bifurcation
    diagram (paper figure 6 style: branches coloured by type, folds and Hopf points), coloured by time; step 1's
    (theta_i, measured gamma_i) as grey dots."""
    from ..analysis.bifurcation import critical_points
    from .bifurcation_figure import draw_bifurcation

    diag = critical_points(model) if diag is None else diag
    fig = Figure(figsize=(7.2, 5.0))
    ax = fig.subplots()
    th = h.theta * DEG
    g = h.gamma_model * DEG
    x0 = min(float(np.min(th)), float(np.nanmin(diag.branch.theta * DEG))) - 2.0
    x1 = max(float(np.max(th)), float(np.nanmax(diag.branch.theta * DEG))) + 2.0
    y0 = min(0.0, float(np.min(g)) - 3.0, float(np.min(h.film.gamma * DEG)) - 3.0)
    draw_bifurcation(ax, model, diag, (), zoom=(max(x0, -90.0), min(x1, 90.0), y0, 90.0))
    ax.plot(h.pointwise.theta * DEG, h.film.gamma * DEG, ".", ms=2, color="0.6", zorder=7,
            label="step 1: pointwise (measured $\\gamma$)")
    lc = _coloured_path(ax, th, g, h.t - h.t0, label="pitch history (reproduced $\\gamma$)")
    ax.plot(th[0], g[0], "o", color="black", ms=5, zorder=10)
    ax.plot(th[-1], g[-1], "s", color="black", ms=5, zorder=10)
    cb = fig.colorbar(lc, ax=ax, pad=0.01)
    cb.set_label("time since the first sample (s)")
    ax.set_ylabel("glide angle $\\gamma$ (deg)")
    ax.set_title(f"{plain(h.label)} on the pitch bifurcation diagram of {plain(h.species)} (circle: first sample, square: last)",
                 fontsize=8)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    fig.tight_layout()
    return fig


def vpd_history_figure(h, model, n_edge: int = 10, data_dir=None) -> Figure:
    """The velocity polar diagram of ``model`` at the history's mean pitch (paper figure 5 style; its box grown to
    hold the glide), with the film's velocity trajectory (coloured by time) and the reproduced one (black)."""
    from ..analysis.vpd import box_containing, velocity_polar_diagram
    from .vpd_figure import draw_vpd, figure_size

    sc = h.trajectory.scales()
    fvx, fvz = sc.to_rescaled("velocity", h.film.vx), sc.to_rescaled("velocity", h.film.vz)
    mvx, mvz = sc.to_rescaled("velocity", h.model[:, 2]), sc.to_rescaled("velocity", h.model[:, 3])
    from ..analysis.equilibria import equilibria

    pitch = float(np.clip(h.mean_pitch, -math.pi / 2 + 1e-6, math.pi / 2 - 1e-6))
    eqs = equilibria(model, pitch)
    box = box_containing(list(fvx) + list(mvx) + [e.vx for e in eqs], list(fvz) + list(mvz) + [e.vz for e in eqs])
    d = velocity_polar_diagram(model, pitch, box=box, n_edge=n_edge, orbits=False, trial=False, data_dir=data_dir)
    d.species = h.species
    fig = Figure(figsize=figure_size(d.box, 6.2, 6.0))
    ax = fig.add_subplot(1, 1, 1)
    draw_vpd(ax, d, legend=False, title=f"{plain(h.label)} at its mean pitch {h.mean_pitch * DEG:.2f} deg ({plain(h.species)})")
    ts = (h.t - h.t0) / sc.time
    lc = _coloured_path(ax, fvx, fvz, h.t - h.t0, lw=2.4, zorder=9, label="film (measured)")
    ax.plot(mvx, mvz, color="black", lw=1.2, ls="--", zorder=10, label="model driven by the pitch history")
    ax.plot(fvx[0], fvz[0], "o", color="black", ms=5, zorder=11)
    cb = fig.colorbar(lc, ax=ax, pad=0.01, shrink=0.8)
    cb.set_label(f"time since the first sample (s; {ts[-1]:.2f} rescaled at the end)")
    ax.legend(fontsize=7, loc="lower left", framealpha=0.85)
    fig.tight_layout()
    return fig


def overview_figure(histories, cols: int = 5) -> Figure:
    """Every history's theta(t) with its 95 % band and the best constant pitch, small multiples (deg, s)."""
    n = len(histories)
    rows = max(1, math.ceil(n / cols))
    fig = Figure(figsize=(2.3 * cols, 1.9 * rows))
    axs = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True)).ravel()
    for ax, h in zip(axs, histories):
        t = h.t - h.t0
        lo, hi = h.band()
        ax.fill_between(t, lo * DEG, hi * DEG, color="tab:blue", alpha=0.25, lw=0)
        ax.plot(t, h.theta * DEG, color="tab:blue", lw=1.3)
        ax.axhline(h.constant_pitch * DEG, color="tab:orange", ls="--", lw=0.9)
        ax.axhline(0.0, color="black", lw=0.6, ls=":")
        ax.set_title(f"{plain(h.label)}: mean {h.effort.mean_deg:.1f} deg", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.grid(alpha=0.3)
    for ax in axs[n:]:
        ax.set_visible(False)
    if histories:  # one pitch axis for all (shared), from the histories, not their bands
        lims = [pitch_limits_deg(h) for h in histories]
        axs[0].set_ylim(min(a for a, _ in lims), max(b for _, b in lims))
    for ax in axs[::cols]:
        ax.set_ylabel("pitch (deg)", fontsize=7)
    for ax in axs[-cols:]:
        ax.set_xlabel("time (s)", fontsize=7)
    fig.tight_layout()
    return fig
