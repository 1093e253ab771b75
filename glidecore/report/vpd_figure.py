"""Drawing a velocity polar diagram (paper figures 1g, 5, 7c-e) with matplotlib's object API.

:func:`draw_vpd` draws a :class:`glidecore.analysis.vpd.VelocityPolarDiagram`
on an Axes, in the paper's style: grey trajectories with arrows in the
direction of time, the low-acceleration region shaded purple, the wedge
outside the data left empty (hatched), the vz nullcline purple, saddles and
their manifolds red, stable nodes and foci in two clearly different blues,
the periodic orbit black, a filmed trial blue with its 0.08 s marks.
:func:`save_figure` writes SVG, PDF or PNG with text kept as text.

The axes are the diagram's box (``d.box``, rescaled velocities, equal scales):
:func:`glidecore.analysis.vpd.velocity_polar_diagram` makes it the paper's box
where that holds every equilibrium of the pitch and grows it otherwise, so a
high-L/D wing's main glide is drawn. A figure of one pitch (``glide vpd``, the
report's section of VPDs, the paper's figures) uses the box of its own pitch,
not one box for the species: each stands alone and is read by itself, so the
smallest box that holds its equilibria shows them at the largest scale (a
species box would shrink the paper's pitches of a species whose slider reaches
fast glides elsewhere). Only the report's pitch slider, whose frames replace
each other on the same axes, shares one box over its pitches
(:func:`glidecore.report.slider.slider_box`). A wide box gets a wider figure
(:func:`figure_size`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath

from ..errors import OutputError
from .plotting import plain

#: marker colours of the equilibrium types: attracting cool (node and focus clearly apart), repelling warm
EQ_STYLE = {"stable node": ("o", "#1f4e9c"), "stable focus": ("D", "#17becf"),
            "saddle": ("s", "#d62728"), "unstable node": ("o", "#ff7f0e"), "unstable focus": ("D", "#e377c2")}
PURPLE = "#7b3fa0"
#: the legend entries of the inset of :func:`draw_vpd` (``inset=True``): the approximations of the manifold
INSET_LABELS = ("2nd-order approximation (inset)", "3rd-order approximation (inset)")
MANIFOLD_RED = "#d62728"
FORMATS = ("svg", "pdf", "png")


def _poly_patch(polygons, **kw):
    verts, codes = [], []
    for rings in polygons:
        for ring in rings:
            if len(ring) < 3:
                continue
            verts.extend(ring.tolist() + [ring[0].tolist()])
            codes.extend([MplPath.MOVETO] + [MplPath.LINETO] * (len(ring) - 1) + [MplPath.CLOSEPOLY])
    if not verts:
        return None
    return PathPatch(MplPath(verts, codes), **kw)


def _arrow(ax, x, y, colour, lw=0.8, at=0.35):
    """An arrowhead on the polyline (x, y) at the fraction ``at`` of its length, pointing forward."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    if s[-1] < 0.05 or len(x) < 3:
        return
    k = int(np.searchsorted(s, at * s[-1]))
    k = min(max(k, 1), len(x) - 1)
    ax.annotate("", xy=(x[k], y[k]), xytext=(x[k - 1], y[k - 1]),
                arrowprops=dict(arrowstyle="-|>", color=colour, lw=lw, mutation_scale=8, shrinkA=0, shrinkB=0))


def clip_to_box(vx, vz, box, pad=0.02):
    """The polyline (vx, vz) up to and including its first point more than ``pad`` outside ``box``."""
    keep = (vx >= box[0] - pad) & (vx <= box[1] + pad) & (vz >= box[2] - pad) & (vz <= box[3] + pad)
    if keep.all():
        return vx, vz
    stop = np.flatnonzero(~keep)
    return vx[: stop[0] + 1], vz[: stop[0] + 1]


def draw_vpd(ax, d, nullclines=("vz",), legend: bool = True, title: str | None = None, inset: bool = False):
    """Draw the diagram ``d`` on ``ax``. ``nullclines``: which to draw ('vz', 'vx'); ``inset``: add the
    2nd/3rd-order approximations of the first saddle's unstable manifold in a zoomed inset (figure 5bii)."""
    box = d.box
    patch = _poly_patch(d.low_acceleration, facecolor=PURPLE, alpha=0.22, edgecolor="none",
                        label=f"|a| < {d.threshold:g} g")
    if patch is not None:
        ax.add_patch(patch)
    wedge = _poly_patch(d.out_of_data, facecolor="white", edgecolor="0.6", hatch="///", lw=0.6,
                        label="outside the data range")
    if wedge is not None:
        ax.add_patch(wedge)
    for k in range(len(d.paths)):
        _, vx, vz = d.paths.drawn(k, max_gap=0.01)
        ax.plot(vx, vz, color="0.55", lw=0.7, label="trajectories" if k == 0 else None, zorder=2)
        _arrow(ax, vx, vz, "0.45")
    styles = {"vz": ("-", "vz nullcline (vz' = 0)"), "vx": ("--", "vx nullcline (vx' = 0)")}
    for name in nullclines:
        ls, lab = styles[name]
        for i, line in enumerate(d.nullclines.get(name, [])):
            ax.plot(line[:, 0], line[:, 1], ls, color=PURPLE, lw=1.4, label=lab if i == 0 else None, zorder=3)
    first = True
    for sm in d.saddles:
        for b in sm.stable + sm.unstable:
            vx, vz = clip_to_box(b.vx, b.vz, box)
            ax.plot(vx, vz, color=MANIFOLD_RED, lw=1.3, zorder=4,
                    label="saddle manifolds" if first else None)
            first = False
    for i, (o, vx, vz) in enumerate(d.orbits):
        ax.plot(vx, vz, color="black", lw=1.6, zorder=5,
                label=f"{'stable' if o.stable else 'unstable'} periodic orbit (T = {o.period:.2f})")
    if d.trial is not None:
        tr = d.trial
        ax.plot(tr.vx, tr.vz, color="#1f77b4", lw=1.8, zorder=6, label=f"trial {tr.number} (measured)")
        ax.plot(tr.mark_vx, tr.mark_vz, "o", ms=3.5, color="#1f77b4", mec="white", mew=0.5, zorder=7,
                label=f"every {0.08:g} s")
    seen = set()
    for e in d.equilibria:
        if not d.contains(e.vx, e.vz):
            continue
        m, col = EQ_STYLE.get(e.type, ("o", "black"))
        ax.plot(e.vx, e.vz, m, ms=7, color=col, mec="black", mew=0.6, zorder=8,
                label=e.type if e.type not in seen else None)
        seen.add(e.type)
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("equal")
    ax.set_xlabel("horizontal velocity $\\hat v_x$ (rescaled)")
    ax.set_ylabel("vertical velocity $\\hat v_z$ (rescaled)")
    ax.set_title(title if title is not None else f"{plain(display_name(d.species))}, pitch {np.degrees(d.pitch):g} deg",
                 fontsize=10)
    if inset and d.saddles:
        _approximation_inset(ax, d)
    if legend:
        # below the axes: a diagram's trajectories fill its box, so no place inside is free of data
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, frameon=False)
    return ax


def display_name(species: str) -> str:
    """The species' display name ("Flying snake (airfoil)") for a registered id ("snake"); anything else
    (a name already, a user's file) as it is."""
    from ..species.registry import REGISTRY

    sp = REGISTRY.get(species) if isinstance(species, str) else None
    return sp.name if sp is not None and sp.name else str(species)


def vpd_caption(d, inset: bool = False, nullclines=("vz",)) -> str:
    """The key of the diagram ``d`` as :func:`draw_vpd` draws it, in words (plain text): only what the figure
    holds (no saddle manifolds where there is no saddle, no nullcline where none crosses the box, ...)."""
    return "; ".join(text for _, text in caption_items(d, nullclines, inset)) + "."


def caption_items(d, nullclines=("vz",), inset: bool = False) -> list[tuple[str, str]]:
    """(legend label, caption text) of each kind of mark :func:`draw_vpd` puts on the diagram ``d`` (with
    its argument ``nullclines``), in the legend's order; the labels are exactly the legend's (a test holds
    the two together)."""
    items = []
    if _poly_patch(d.low_acceleration) is not None:
        items.append((f"|a| < {d.threshold:g} g", f"purple shading: |a| < {d.threshold:g} g"))
    if _poly_patch(d.out_of_data) is not None:
        items.append(("outside the data range", "hatched: outside the data range"))
    if len(d.paths):
        items.append(("trajectories", "grey: trajectories to t = 30"))
    if "vz" in nullclines and d.nullclines.get("vz"):
        items.append(("vz nullcline (vz' = 0)", "purple line: the vz nullcline"))
    if "vx" in nullclines and d.nullclines.get("vx"):
        items.append(("vx nullcline (vx' = 0)", "purple dashed: the vx nullcline"))
    if any(sm.stable or sm.unstable for sm in d.saddles):
        items.append(("saddle manifolds", "red: saddle manifolds"))
    for o, _, _ in d.orbits:
        kind = "stable" if o.stable else "unstable"
        items.append((f"{kind} periodic orbit (T = {o.period:.2f})", f"black: the {kind} periodic orbit"))
    if d.trial is not None:
        items.append((f"trial {d.trial.number} (measured)", f"blue: trial {d.trial.number} as filmed"))
        items.append((f"every {0.08:g} s", "blue dots every 0.08 s"))
    seen = []
    for e in d.equilibria:
        if d.contains(e.vx, e.vz) and e.type not in seen:
            seen.append(e.type)
    items.extend((kind, f"{dict(o='circle', D='diamond', s='square').get(EQ_STYLE.get(kind, ('o',))[0], 'marker')}: "
                  f"{kind}") for kind in seen)
    if inset and d.saddles:
        items.append((INSET_LABELS[0], "inset: the unstable manifold near the saddle (red) with its 2nd-order "
                                       "(green dashed)"))
        items.append((INSET_LABELS[1], "and 3rd-order (black dotted) approximations"))
    return items


def _approximation_inset(ax, d):
    sm = d.saddles[0]
    ap = d.approximations(extent=0.3)[0]
    ins = ax.inset_axes([0.57, 0.05, 0.41, 0.36])  # lower right: away from the equilibria and the legend
    ins.set_zorder(20)
    b = sm.unstable
    for br in b:
        ins.plot(br.vx, br.vz, color=MANIFOLD_RED, lw=1.4, label="numerical" if br is b[0] else None)
    ins.plot(*ap["order2"], "--", color="tab:green", lw=1.1, label="2nd order")
    ins.plot(*ap["order3"], ":", color="black", lw=1.3, label="3rd order")
    e = sm.saddle
    ins.plot(e.vx, e.vz, "s", color=MANIFOLD_RED, mec="black", ms=5)
    allx = np.concatenate([ap["order2"][0], ap["order3"][0]])
    allz = np.concatenate([ap["order2"][1], ap["order3"][1]])
    ins.set_xlim(allx.min(), allx.max())
    ins.set_ylim(allz.min(), allz.max())
    ins.set_title("near the saddle", fontsize=7)
    ins.tick_params(labelsize=6)
    # the inset's key goes into the diagram's legend below the axes: inside the small inset every place
    # would cover its curves
    ax.plot([], [], "--", color="tab:green", lw=1.1, label=INSET_LABELS[0])
    ax.plot([], [], ":", color="black", lw=1.3, label=INSET_LABELS[1])


def figure_size(box, width: float = 6.2, height: float = 6.0, widest: float = 1.6) -> tuple[float, float]:
    """(width, height) in inches of a one-panel figure of a diagram with ``box`` (vx_min, vx_max, vz_min,
    vz_max; rescaled): ``(width, height)`` for a box no wider than tall (the paper's square box), else the
    width times sqrt(aspect), at most ``widest`` times, so that a wide grown box is not drawn as a strip."""
    aspect = (box[1] - box[0]) / (box[3] - box[2])
    return (width * min(widest, aspect ** 0.5), height) if aspect > 1 else (width, height)


def vpd_figure(d, **kw) -> Figure:
    """A one-panel figure of the diagram (``glide vpd --out``), sized for its box (:func:`figure_size`)."""
    fig = Figure(figsize=figure_size(d.box))
    draw_vpd(fig.add_subplot(1, 1, 1), d, **kw)
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, path) -> Path:
    """Write ``fig`` to ``path`` (.svg, .pdf or .png by the suffix; text stays text in SVG and PDF)."""
    from ..io.output import output_folder, write_atomic
    import io

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise OutputError(f"cannot write {str(path)!r}: the suffix must be one of .svg, .pdf, .png")
    output_folder(path.parent if str(path.parent) else ".")
    buf = io.BytesIO()
    rc = {"svg.fonttype": "none", "pdf.fonttype": 42}
    from matplotlib import rc_context

    from ..io.legends import settle_legends

    settle_legends(fig)  # no legend over the data
    with rc_context(rc):
        fig.savefig(buf, format=fmt, dpi=150 if fmt == "png" else None, bbox_inches="tight")
    return write_atomic(path, buf.getvalue())
