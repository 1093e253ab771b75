"""Legends that hide no data: every figure glide saves has its legends checked, and moved, just before it is
written (:func:`settle_legends`, called by the savers: ``embed``, ``link``, ``save_figure``, ``figure_png``).

A legend stays where its figure put it when its box covers no plotted point (of its own axes or of any other
of the figure); else it goes to the first of matplotlib's nine inside places whose box covers none; else
outside the axes: to their right, below them or above them.
The plotted points are every line's vertices and the points along its segments (every 2 pixels), and every
marker of a scatter, inside the axes; reference lines spanning the axes (``axhline``, ``axvline``: not in
data coordinates) and filled areas (bands, shading) are not data points and may lie under a legend.
:func:`covered_points` is the test's measure: 0 for every legend of every figure.
"""

from __future__ import annotations

import numpy as np

#: matplotlib's inside places, in the order they are tried
PLACES = ("upper right", "upper left", "lower left", "lower right", "center right", "center left",
          "lower center", "upper center", "center")
#: the legend's box is grown by this many pixels on each side before it is checked (a gap to the data)
PAD_PX = 3.0


def _renderer(fig):
    return fig._get_renderer()  # noqa: SLF001  matplotlib's own way to a renderer for any canvas


def data_points(ax) -> np.ndarray:
    """The plotted points of ``ax`` in display coordinates (N x 2), segments sampled every 2 pixels; only
    those inside the axes."""
    pts = []
    for line in ax.get_lines():
        if not line.get_visible() or line.get_transform() != ax.transData:
            continue  # hidden, or a reference line spanning the axes (axhline, axvline)
        xy = np.asarray(line.get_xydata(), float)
        if xy.ndim != 2 or len(xy) == 0:
            continue
        d = ax.transData.transform(xy)
        d = d[np.all(np.isfinite(d), axis=1)]
        if len(d) == 0:
            continue
        pts.append(d)
        if line.get_linestyle() not in ("None", "", " ") and len(d) > 1:
            seg = np.diff(d, axis=0)
            n = np.clip(np.ceil(np.hypot(*seg.T) / 2.0).astype(int), 1, 2000)
            for k in np.flatnonzero(n > 1):
                t = np.linspace(0.0, 1.0, n[k] + 1)[1:-1, None]
                pts.append(d[k] + t * seg[k])
    for coll in ax.collections:
        if not coll.get_visible() or type(coll).__name__ != "PathCollection":
            continue  # scatters only; filled areas (PolyCollection) are not data points
        off = np.asarray(coll.get_offsets(), float)
        if off.size:
            d = coll.get_offset_transform().transform(off)
            pts.append(d[np.all(np.isfinite(d), axis=1)])
    if not pts:
        return np.zeros((0, 2))
    p = np.concatenate(pts)
    box = ax.get_window_extent()
    inside = (p[:, 0] >= box.x0) & (p[:, 0] <= box.x1) & (p[:, 1] >= box.y0) & (p[:, 1] <= box.y1)
    return p[inside]


def _all_axes(fig):
    out = []
    for a in fig.get_axes():
        out.append(a)
        out.extend(a.child_axes)
    return out


def covered_points(ax, legend=None, pad: float = 0.0) -> int:
    """How many plotted points (:func:`data_points`) of any axes of the figure (the legend's own, its
    neighbours, insets) lie under the legend of ``ax`` (its box grown by ``pad`` pixels); 0 for no legend."""
    legend = legend if legend is not None else ax.get_legend()
    if legend is None or not legend.get_visible():
        return 0
    b = legend.get_window_extent(_renderer(ax.figure))
    n = 0
    for a in _all_axes(ax.figure):
        p = data_points(a)
        n += int(np.sum((p[:, 0] >= b.x0 - pad) & (p[:, 0] <= b.x1 + pad) & (p[:, 1] >= b.y0 - pad)
                        & (p[:, 1] <= b.y1 + pad)))
    return n


def settle_legend(ax, outside: bool = True) -> None:
    """Move the legend of ``ax`` where it covers no plotted point (the module docstring's rule); with
    ``outside`` False (an inset's legend) only to places inside its axes."""
    leg = ax.get_legend()
    if leg is None or not leg.get_visible() or covered_points(ax, leg, PAD_PX) == 0:
        return
    tries = [(place, None) for place in PLACES]
    # outside the axes: to the right, below the axes' labels, above the title
    if outside:
        tries += [("upper left", (1.02, 1.0)), ("upper center", (0.5, -0.18)), ("lower center", (0.5, 1.08))]
    best = None
    for place, anchor in tries:
        if anchor is None:
            leg.set_bbox_to_anchor(None)
        else:
            leg.set_bbox_to_anchor(anchor, transform=ax.transAxes)
        leg._set_loc(leg.codes[place])  # noqa: SLF001  move this legend, keeping its entries and style
        n = covered_points(ax, leg, PAD_PX)
        if n == 0:
            return
        if best is None or n < best[0]:
            best = (n, place, anchor)
    _, place, anchor = best  # nowhere free: where it covers the fewest points
    leg.set_bbox_to_anchor(None if anchor is None else anchor, transform=None if anchor is None else ax.transAxes)
    leg._set_loc(leg.codes[place])  # noqa: SLF001


def settle_legends(fig) -> None:
    """:func:`settle_legend` for every axes of ``fig`` (insets too), before the figure is written."""
    for ax in fig.get_axes():
        settle_legend(ax)
        for child in ax.child_axes:
            settle_legend(child, outside=False)


#: places of an inset (x0, y0 in axes fractions, for its width and height), in the order they are tried
INSET_PLACES = ("lower left", "lower right", "upper left", "upper right", "center left", "center right",
                "lower center", "upper center")


def _rect_at(place: str, w: float, h: float, margin: float = 0.04) -> tuple[float, float, float, float]:
    v, _, u = place.partition(" ") if " " in place else ("center", " ", place)
    x0 = {"left": margin, "right": 1 - margin - w, "center": (1 - w) / 2}[u]
    y0 = {"lower": margin + 0.02, "upper": 1 - margin - h, "center": (1 - h) / 2}[v]
    return x0, y0, w, h


def _overlaps(a, b) -> bool:
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and b[1] < a[1] + a[3]


def free_inset_bounds(ax, w: float, h: float, avoid=(), labels=(0.07, 0.075, 0.02, 0.05)) -> list[float]:
    """[x0, y0, w, h] (axes fractions) of an inset of width ``w`` and height ``h`` that covers none of the
    plotted points of ``ax`` (:func:`data_points`), nor its legend, nor the rectangles ``avoid`` (axes
    fractions, e.g. another inset), with room for the inset's tick labels and title (``labels``: left, bottom,
    right, top, axes fractions): the first free of :data:`INSET_PLACES`, else the free position on a grid
    nearest a corner, else the place covering the fewest points; returns (bounds, points covered), the
    second 0 where the place is free (10**6 per rectangle it overlaps)."""
    fig = ax.figure
    p = data_points(ax)
    p = ax.transAxes.inverted().transform(p) if len(p) else np.zeros((0, 2))
    rects = list(avoid)
    leg = ax.get_legend()
    if leg is not None:
        b = leg.get_window_extent(_renderer(fig)).transformed(ax.transAxes.inverted())
        rects.append((b.x0, b.y0, b.width, b.height))
    left, bottom, right, top = labels

    def cost(r):
        fx0, fy0, fx1, fy1 = r[0] - left, r[1] - bottom, r[0] + r[2] + right, r[1] + r[3] + top
        if fx0 < 0 or fy0 < 0 or fx1 > 1 or fy1 > 1:
            return 10 ** 9
        n = int(np.sum((p[:, 0] >= fx0) & (p[:, 0] <= fx1) & (p[:, 1] >= fy0) & (p[:, 1] <= fy1)))
        return n + 10 ** 6 * sum(_overlaps((fx0, fy0, fx1 - fx0, fy1 - fy0), o) for o in rects)

    best = None
    for place in INSET_PLACES:
        r = _rect_at(place, w, h, margin=0.0)
        r = (min(max(r[0], left + 0.01), 1 - right - w - 0.01), min(max(r[1], bottom + 0.01), 1 - top - h - 0.01), w, h)
        n = cost(r)
        if n == 0:
            return list(r), 0
        if best is None or n < best[0]:
            best = (n, r)
    free = [(x0, y0) for x0 in np.arange(left, 1 - w - right + 1e-9, 0.02)
            for y0 in np.arange(bottom, 1 - h - top + 1e-9, 0.02) if cost((x0, y0, w, h)) == 0]
    if free:
        corner = min(free, key=lambda q: min(np.hypot(q[0] - cx, q[1] - cy) for cx in (0, 1 - w) for cy in (0, 1 - h)))
        return [float(corner[0]), float(corner[1]), w, h], 0
    return list(best[1]), best[0]
