"""The figures of one species' report page, and how they are embedded in the HTML.

Each function returns a :class:`matplotlib.figure.Figure` (object API, no
pyplot). :func:`embed` turns a figure into inline SVG with text kept as text,
or, when the SVG would be large (velocity polar diagrams with hundreds of
trajectories), a PNG at twice the CSS resolution; either way the figure is part of the
page. :func:`link` writes a figure as an SVG file beside the page instead, for the
many figures of one section that would make the page too large (the 45 figures of
the pitch histories of the filmed trials).

Angles are in degrees on every axis; velocities, times and frequencies rescaled (eq 2.5-2.8) unless an
axis says otherwise.
"""

from __future__ import annotations

import base64
import io
import math
import re

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure

from .bifurcation_figure import ZOOMS, bifurcation_inset, draw_bifurcation, feature_window
from .paper_figures import SIX
from .vpd_figure import draw_vpd, figure_size
from .plotting import plain
from .svg_compact import compact_svg

DEG = 180.0 / math.pi
#: SVG larger than this (bytes) is embedded as a 2x PNG instead
MAX_SVG = 300_000
#: the paper's VPD panels: species -> ((pitch_deg, panel), ...)
PAPER_VPDS = {sid: tuple((p, f"figure 5{letter}{roman}") for p, roman in zip(ps, ("i", "ii")))
              for (sid, ps), letter in zip(SIX, "abcdef")}
PAPER_VPDS.update({"kinematic_squirrel": ((0.0, "figure 7ci"), (6.0, "figure 7cii")),
                   "squirrel_trial_54": ((0.0, "figure 7d"),), "squirrel_trial_22": ((0.0, "figure 7e"),),
                   "constant": ((0.0, "SI figure 1"),)})


def embed(fig: Figure, name: str, max_svg: int = MAX_SVG) -> dict:
    """``fig`` as page markup: {'kind': 'svg' | 'png', 'html': markup, 'bytes': size}.

    SVG keeps text as text; its ids are salted with ``name`` so that several SVGs on one page never share
    an id. Above ``max_svg`` bytes the figure is a PNG at 200 dpi (2x the 100-dpi CSS size) instead.
    """
    from ..io.legends import settle_legends

    settle_legends(fig)  # no legend over the data
    buf = io.StringIO()
    with rc_context({"svg.fonttype": "none", "svg.hashsalt": name}):
        fig.savefig(buf, format="svg", bbox_inches="tight", metadata={"Date": None})  # pages depend on inputs only
    svg = compact_svg(buf.getvalue())
    if len(svg) <= max_svg:
        svg = _prefix_ids(svg[svg.index("<svg"):], re.sub(r"[^A-Za-z0-9_-]", "-", name))
        w = re.search(r'width="([\d.]+)pt"', svg)
        style = f' style="max-width:min(100%, {float(w.group(1)) * 4 / 3:.0f}px)"' if w else ""
        svg = svg.replace("<svg", f'<svg role="img" aria-label="{name}" class="fig"{style}', 1)
        svg = re.sub(r'(<svg[^>]*?) width="[\d.]+pt" height="[\d.]+pt"', r"\1", svg, count=1)
        return {"kind": "svg", "html": svg, "bytes": len(svg)}
    png = io.BytesIO()
    fig.savefig(png, format="png", dpi=200, bbox_inches="tight")
    data = png.getvalue()
    w = int(fig.get_figwidth() * 100)
    uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    return {"kind": "png", "html": f'<img class="fig" src="{uri}" alt="{name}" style="max-width:min(100%, {w}px)">',
            "bytes": len(uri)}


def link(fig: Figure, files_dir, page_id: str, name: str, alt: str) -> dict:
    """``fig`` written as ``files_dir/<name>.svg`` (text as text) and shown by an ``<img>`` of the page
    ``<page_id>.html``, which finds it in ``<page_id>/``: {'kind': 'file', 'html': markup, 'bytes': file size,
    'file': its path relative to the page}. ``name``: a relative path of letters, digits, '_', '-' and '/'."""
    from html import escape as _escape

    from ..io.output import write_atomic
    from ..io.paths import under

    if not re.fullmatch(r"[A-Za-z0-9_-]+(/[A-Za-z0-9_-]+)*", name):
        raise ValueError(f"figure file name {name!r}: only letters, digits, '_', '-' and '/' are allowed")
    from ..io.legends import settle_legends

    settle_legends(fig)  # no legend over the data
    buf = io.StringIO()
    with rc_context({"svg.fonttype": "none", "svg.hashsalt": name}):
        fig.savefig(buf, format="svg", bbox_inches="tight", metadata={"Date": None})
    svg = compact_svg(buf.getvalue()).encode("utf-8")
    target = under(files_dir, name + ".svg")
    target.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(target, svg)
    rel = f"{page_id}/{name}.svg"
    w = int(fig.get_figwidth() * 100)
    return {"kind": "file", "file": rel, "bytes": len(svg),
            "html": f'<img class="fig" src="{_escape(rel)}" alt="{_escape(alt)}" style="max-width:min(100%, {w}px)">'}


def _prefix_ids(svg: str, prefix: str) -> str:
    """Every id of ``svg`` and every reference to it (url(#id), href="#id") prefixed, so that the ids of
    several inline SVGs (matplotlib numbers them 'axes_1', 'line2d_1', ... in each) never clash on a page."""
    svg = re.sub(r'\bid="([^"]+)"', lambda m: f'id="{prefix}-{m.group(1)}"', svg)
    svg = re.sub(r"url\(#([^)]+)\)", lambda m: f"url(#{prefix}-{m.group(1)})", svg)
    return re.sub(r'href="#([^"]+)"', lambda m: f'href="#{prefix}-{m.group(1)}"', svg)


def coefficient_figure(sp, model, data_dir=None, bands=None) -> Figure:
    """CL, CD (left) and CL/CD (right) against angle of attack (paper figure 4; kinematic species as figure
    7a with the samples of SI figure 2 behind the bin means +- s.e.m.). ``bands``: the pointwise 5-95 % bands
    of :meth:`glidecore.analysis.uncertainty.BootstrapResult.bands`, shaded."""
    fig = Figure(figsize=(9.6, 3.8))
    ax1, ax2 = fig.subplots(1, 2)
    if np.isfinite(model.alpha_min):
        lo, hi = model.alpha_range
    else:
        lo, hi = np.deg2rad(-30.0), np.deg2rad(90.0)
    a = np.linspace(lo, hi, 400)
    cl, cd = model.clcd(a)
    if sp.kinematics is not None:
        res, bins = kinematic_bins(sp, data_dir)
        trials = res.trials if sp.trial is None else [res.trial(sp.trial)]
        g = np.concatenate([k.gamma for k in trials]) * DEG  # pitch 0 in the recipe: alpha = gamma
        ax1.plot(g, np.concatenate([k.cl for k in trials]), ".", ms=2, color="tab:blue", alpha=0.25,
                 label="$C_L$ samples")
        ax1.plot(g, np.concatenate([k.cd for k in trials]), ".", ms=2, color="tab:red", alpha=0.25,
                 label="$C_D$ samples")
        ga = [b.gamma_mean * DEG for b in bins]
        ax1.errorbar(ga, [b.cl_mean for b in bins], yerr=[b.cl_sem for b in bins], fmt="o", color="navy", ms=4,
                     capsize=2, label="$C_L$ bin mean $\\pm$ s.e.m.")
        ax1.errorbar(ga, [b.cd_mean for b in bins], yerr=[b.cd_sem for b in bins], fmt="s", color="darkred",
                     ms=4, capsize=2, label="$C_D$ bin mean $\\pm$ s.e.m.")
        ax1.set_ylim(-0.5, 4.0)
    elif hasattr(model, "lift"):
        wing = _is_wing(sp)
        if wing:  # the section polar the wing's curves are made from, behind them (issue 33)
            _section_curves(sp, data_dir, ax1, ax2)
        what = "wing (lifting line)" if wing else "data"
        ax1.plot(model.lift.alpha * DEG, model.lift.values, "o", ms=4, mfc="none", color="tab:blue",
                 label=f"$C_L$ {what}")
        ax1.plot(model.drag.alpha * DEG, model.drag.values, "s", ms=4, mfc="none", color="tab:red",
                 label=f"$C_D$ {what}")
    if bands:
        ab = np.asarray(bands["alpha_deg"])
        ax1.fill_between(ab, bands["cl"]["p5"], bands["cl"]["p95"], color="tab:blue", alpha=0.18, lw=0,
                         label="$C_L$ 5-95 % band")
        ax1.fill_between(ab, bands["cd"]["p5"], bands["cd"]["p95"], color="tab:red", alpha=0.18, lw=0,
                         label="$C_D$ 5-95 % band")
        ax2.fill_between(ab, bands["cl_over_cd"]["p5"], bands["cl_over_cd"]["p95"], color="tab:purple", alpha=0.18,
                         lw=0, label="5-95 % band")
    ax1.plot(a * DEG, cl, color="tab:blue", label="$C_L$ fit")
    ax1.plot(a * DEG, cd, color="tab:red", label="$C_D$ fit")
    ax2.plot(a * DEG, cl / cd, color="tab:purple", label="$C_L/C_D$ fit" + (" (wing)" if _is_wing(sp) else ""))
    for ax in (ax1, ax2):
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set_xlabel("angle of attack $\\alpha$ (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)
    ax1.set_ylabel("force coefficient")
    ax2.set_ylabel("lift-to-drag ratio")
    fig.tight_layout()
    return fig


def _is_wing(sp) -> bool:
    return sp.recipe is not None and bool(sp.recipe.wing)


def _section_curves(sp, data_dir, ax1, ax2) -> None:
    """A finite-wing species' section polar (its own angles, before lifting-line theory), drawn faintly dashed:
    the curves the wing's are made from (:func:`glidecore.aero.fitting.wing_curves`)."""
    from dataclasses import replace

    from ..aero.fitting import read_raw

    files = tuple(str(p) for p in sp.data_files(data_dir))  # absolute: the species' own data folder
    raw = read_raw(replace(sp.recipe, files=files), None)
    ax1.plot(raw.lift_alpha_deg, raw.lift, "--", lw=1.0, color="tab:blue", alpha=0.45, label="section $c_l$ (2-D polar)")
    ax1.plot(raw.drag_alpha_deg, raw.drag, "--", lw=1.0, color="tab:red", alpha=0.45, label="section $c_d$ (2-D polar)")
    ax2.plot(raw.lift_alpha_deg, raw.lift / raw.drag, "--", lw=1.0, color="tab:purple", alpha=0.45,
             label="section $c_l/c_d$ (2-D polar)")


def kinematic_bins(sp, data_dir=None):
    """(KinematicsResult, non-empty bins) of a kinematic species (all selected trials, or its one trial)."""
    from ..aero.kinematics import analyse, bin_by_glide_angle, KinematicsRecipe

    res = analyse(path=sp.data_files(data_dir)[0])
    if sp.trial is None:
        return res, [b for b in res.bins if b.n > 0]
    k = res.trial(sp.trial)
    bins = bin_by_glide_angle(k.gamma, k.cl, k.cd, KinematicsRecipe().bin_edges_deg)
    return res, [b for b in bins if b.n > 0]


def bifurcation_figure(sp_id, model, diag, pitches, orbits=None, features=None) -> Figure:
    """Paper figure 6 style: the readable window with the data-range shading, the whole branch in an inset,
    a zoom where features crowd, the pitches of the VPDs dashed, and the periodic orbits' glide-angle
    extremes (``orbits``: OrbitBranch list). ``features``: the uncertainty's feature table
    (:meth:`~glidecore.analysis.uncertainty.BootstrapResult.feature_table`) or the evidence's points
    (:meth:`~glidecore.analysis.evidence.PointEvidence.as_dict`): 5-95 % pitch intervals drawn as bars through
    the fold and Hopf markers, and the evidence's probability beside each point (grey below 95 %)."""
    fig = Figure(figsize=(7.6, 5.4))
    ax = fig.subplots()
    window = feature_window(diag, pitches)
    th = diag.branch.theta * DEG
    draw_bifurcation(ax, model, diag, pitches, orbits=orbits, zoom=(window[0], window[1], 0.0, 90.0))
    for k, f in enumerate(features or []):
        iv = f.get("pitch_interval_deg")
        if iv:  # a bar from the 5 % to the 95 % pitch (it need not contain the fit's own point)
            ax.plot(iv, [f["gamma_deg"]] * 2, color="black", lw=1.0, marker="|", ms=6, zorder=6,
                    label="5-95 % interval of the pitch" if k == 0 else None)
        if f.get("probability") is not None and window[0] <= f["pitch_deg"] <= window[1]:
            # the evidence (glidecore.analysis.evidence): how often the plausible fits have the point
            ax.annotate(f"{100 * f['probability']:.0f} %", (f["pitch_deg"], f["gamma_deg"]), xytext=(4, 4),
                        textcoords="offset points", fontsize=6, color="black" if f["probability"] >= 0.95 else "0.45",
                        zorder=7)
    from ..io.legends import settle_legends

    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    fig.tight_layout()
    settle_legends(fig)  # the legend first, then the insets where they hide neither the branch nor the legend
    _, whole = _free_inset(ax, model, diag, 0.34, 0.28,
                           (float(np.nanmin(th)) - 2, float(np.nanmax(th)) + 2, 0.0, 90.0), "the whole branch")
    zoom = dense_zoom(sp_id, diag)
    if zoom:
        ins, _ = _free_inset(ax, model, diag, 0.32, 0.28, zoom, f"zoom: {zoom[0]:g} to {zoom[1]:g} deg", [whole])
        ax.indicate_inset_zoom(ins, edgecolor="0.3")
    return fig


def _free_inset(ax, model, diag, w, h, window, title, avoid=()):
    """A bifurcation inset of size (w, h) (axes fractions) where it, its tick labels and its title hide no
    part of the main diagram, its legend or the rectangles ``avoid``
    (:func:`glidecore.io.legends.free_inset_bounds`); returns (inset, the rectangle it takes with its
    labels). Where no place is free at that size, a smaller inset is tried (down to 60 %). The inset is
    drawn where it is measured, then where it goes."""
    from ..io.legends import free_inset_bounds

    ins = bifurcation_inset(ax, model, diag, [0.3, 0.3, w, h], window, title)
    tb = ins.get_tightbbox(ax.figure._get_renderer()).transformed(ax.transAxes.inverted())  # noqa: SLF001
    labels = (0.3 - tb.x0 + 0.01, 0.3 - tb.y0 + 0.01, tb.x1 - 0.3 - w + 0.01, tb.y1 - 0.3 - h + 0.01)
    ins.remove()
    best = None
    for scale in (1.0, 0.85, 0.72, 0.6):
        b, n = free_inset_bounds(ax, w * scale, h * scale, avoid, labels)
        if best is None or n < best[1]:
            best = (b, n)
        if n == 0:
            break
    b = best[0]
    taken = (b[0] - labels[0], b[1] - labels[1], b[2] + labels[0] + labels[2], b[3] + labels[1] + labels[3])
    return bifurcation_inset(ax, model, diag, b, window, title), taken


def dense_zoom(sp_id, diag):
    """(pitch_lo, pitch_hi, gamma_lo, gamma_hi) deg of a zoom inset where folds and Hopf points lie within
    1.5 deg of pitch of each other, or None."""
    zoom = ZOOMS.get(sp_id)
    pts = [(f.pitch * DEG, f.gamma * DEG) for f in diag.folds] + [(h.pitch * DEG, h.gamma * DEG) for h in diag.hopf]
    if zoom is None:
        pts_sorted = sorted(pts)
        close = [(a, b) for a, b in zip(pts_sorted, pts_sorted[1:]) if b[0] - a[0] < 1.5]
        if not close:
            return None
        p0, p1 = close[0][0][0], close[0][1][0]
        zoom = (round(p0 - 0.6, 1), round(p1 + 0.6, 1))
    feats = [g for p, g in pts if zoom[0] <= p <= zoom[1]]
    return (zoom[0], zoom[1], min(feats) - 3, max(feats) + 3) if feats else None


def vpd_pitches(sp_id, diag) -> list[tuple[float, str | None]]:
    """(pitch_deg, the paper's panel or None) of the static VPDs of a species: the paper's pitches, else
    pitch 0 if the branch reaches it, else 2 deg inside the branch's end."""
    if sp_id in PAPER_VPDS:
        return list(PAPER_VPDS[sp_id])
    th = diag.branch.theta * DEG
    lo, hi = float(np.nanmin(th)), float(np.nanmax(th))
    return [(0.0 if lo <= 0.0 <= hi else round(hi - 2.0 if hi < 0 else lo + 2.0), None)]


def vpd_panel(d) -> Figure:
    """One of the report's VPDs: the diagram at its pitch in the box of that pitch (the paper's box where it
    holds every equilibrium, else grown; see :mod:`glidecore.report.vpd_figure`), wider for a wide box."""
    fig = Figure(figsize=figure_size(d.box, 5.6, 5.4))
    draw_vpd(fig.add_subplot(1, 1, 1), d)
    fig.tight_layout()
    return fig


def orbit_figure(branches) -> Figure:
    """Periodic orbits along each branch: period (left) and glide-angle extremes (right) against pitch,
    computed (solid: stable, dashed: unstable Floquet multipliers) beside the Hopf-theory prediction of SI
    eq 6.42-6.43 (dotted)."""
    fig = Figure(figsize=(9.6, 3.8))
    ax1, ax2 = fig.subplots(1, 2)
    colours = ["black", "tab:blue", "tab:green", "tab:orange", "tab:purple"]
    for k, br in enumerate(branches):
        col = colours[k % len(colours)]
        h = br.hopf
        lab = f"from Hopf at {h.pitch * DEG:.2f} deg"
        ax1.plot(h.pitch * DEG, h.period, "*", color=col, ms=10)
        ax2.plot(h.pitch * DEG, h.gamma * DEG, "*", color=col, ms=10)
        if not br.orbits:
            continue
        p = np.array([o.pitch for o in br.orbits]) * DEG
        T = np.array([o.period for o in br.orbits])
        st = np.array([o.stable for o in br.orbits])
        for mask, ls in ((st, "-"), (~st, "--")):
            ax1.plot(p, np.where(mask, T, np.nan), ls, color=col, lw=1.5)
            ax2.plot(p, np.where(mask, [o.gamma_min * DEG for o in br.orbits], np.nan), ls, color=col, lw=1.5)
            ax2.plot(p, np.where(mask, [o.gamma_max * DEG for o in br.orbits], np.nan), ls, color=col, lw=1.5)
        ax1.plot([], [], "-", color=col, label=lab)
        pp = np.linspace(p.min(), p.max(), 200) if p.size > 1 else p
        amp = np.asarray(h.amplitude(np.deg2rad(pp))) * DEG
        ax1.plot([pp.min(), pp.max()], [h.period, h.period], ":", color=col, lw=1.2)
        ax2.plot(pp, h.gamma * DEG + amp / 2, ":", color=col, lw=1.2)
        ax2.plot(pp, h.gamma * DEG - amp / 2, ":", color=col, lw=1.2)
    ax1.plot([], [], "k-", label="computed, stable")
    ax1.plot([], [], "k--", label="computed, unstable")
    ax1.plot([], [], "k:", label="Hopf theory (SI eq 6.42-6.43)")
    ax1.set_ylabel("period (rescaled time)")
    ax2.set_ylabel("glide-angle extremes (deg)")
    for ax in (ax1, ax2):
        ax.set_xlabel("pitch angle $\\theta$ (deg)")
        ax.grid(alpha=0.3)
    ax1.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return fig


def bode_figure(omega, magnitude, phase_deg, title: str) -> Figure:
    """Bode plot of pitch -> glide angle (gain in rad/rad, phase in deg, frequency in rad per rescaled time)."""
    fig = Figure(figsize=(6.4, 4.6))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.loglog(omega, magnitude, color="tab:blue")
    ax2.semilogx(omega, phase_deg, color="tab:blue")
    ax1.set_ylabel("|G| (rad/rad)")
    ax2.set_ylabel("phase (deg)")
    ax2.set_xlabel("frequency $\\omega$ (rad per rescaled time)")
    ax1.set_title(title, fontsize=9)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return fig


def epsilon_figure(epsilon: float | None, name: str, data_dir=None) -> Figure:
    """Paper figure 8 with the species' epsilon drawn across it."""
    from .paper_figures import figure_8

    p = figure_8(data_dir).panels[0]
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.subplots()
    p.draw(ax)
    if epsilon:
        ax.axhline(epsilon, color="black", lw=1.2, ls="--", label=f"{plain(name)}: $\\epsilon$ = {epsilon:.4g}")
        ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return fig
