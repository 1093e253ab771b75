"""The frames of a report's interactive pitch slider, precomputed at build time.

Each frame is one pitch (deg) of the species' slider range: its equilibria
exactly as ``glide equilibria`` gives them (:func:`glidecore.analysis.equilibria.equilibria`),
the basin fractions of the take-off region (:func:`glidecore.analysis.basins.basins_at_pitches`,
the 12 x 5 grid of ``glide basins --vx 0.1 1.2 12 --vz -0.3 0.1 5``, t_max 60), and a velocity polar
diagram as SVG markup: trajectories from the border of the species' box and the take-off region
(integrated to t = 30 for all frames together, DOP853 at rtol 1e-9, which is far below a pixel), the
saddles' manifolds, the equilibria and the wedge outside the data. The page's script swaps the
precomputed markup; nothing is computed in the browser.

The box (rescaled velocities) is one for all frames, so that they share their axes
(:func:`slider_box`): the paper's box vx in [0, 1.25], vz in [-1.25, 0] where it holds every
equilibrium at every slider pitch, else grown to hold them all and made square, as the page's plot
area is (equal scales on both axes, so that a glide angle looks like one).

Pitches: every 0.5 deg over the window that holds the species' folds, Hopf points and the paper's
pitches (:func:`slider_pitches`), and every 0.1 deg within 0.6 deg of each fold and Hopf point, where
the structure is dense.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.basins import basins_at_pitches, launch_grid
from ..analysis.equilibria import equilibria
from ..analysis.manifolds import saddle_manifolds_at_pitches
from ..analysis.phaseplane import check_box, out_of_data
from ..analysis.vpd import BOX, box_for, launch_velocities
from ..species import system_of
from ..integrate import TOLERANCES, dop853
from .vpd_figure import clip_to_box

DEG = 180.0 / math.pi
#: the launch grid of the slider's basin fractions (as ``glide basins --vx 0.1 1.2 12 --vz -0.3 0.1 5``)
BASIN_VX, BASIN_VZ = (0.1, 1.2, 12), (-0.3, 0.1, 5)
#: pixel geometry of the slider's diagram: plot area size and margins (left, top)
SIZE, LEFT, TOP = 400.0, 52.0, 12.0


def slider_pitches(diagram, paper_pitches=(), step: float = 0.5, fine: float = 0.1,
                   near: float = 0.6) -> np.ndarray:
    """The slider's pitches (deg): ``step`` apart over the window of the features, ``fine`` apart within
    ``near`` of each fold and Hopf point. ``diagram`` is a BifurcationDiagram."""
    th = diagram.branch.theta * DEG
    t_lo, t_hi = float(np.nanmin(th)), float(np.nanmax(th))
    feats = [f.pitch * DEG for f in diagram.folds] + [h.pitch * DEG for h in diagram.hopf]
    marks = list(paper_pitches) + feats + ([0.0] if t_lo <= 0.0 <= t_hi else [])
    if not marks:
        marks = [0.5 * (t_lo + t_hi)]
    lo = max(t_lo, min(marks) - 10.0, -89.0)
    hi = min(t_hi, max(marks) + 4.0, 89.0)
    lo, hi = math.ceil(lo / step) * step, math.floor(hi / step) * step
    grid = list(np.arange(lo, hi + 1e-9, step))
    for f in feats:
        grid += [x for x in np.arange(f - near, f + near + 1e-9, fine) if lo <= x <= hi]
    return np.unique(np.round(grid, 2))


def slider_box(coeffs, pitches_deg) -> tuple:
    """The one box (vx_min, vx_max, vz_min, vz_max; rescaled) of a species' slider frames.

    Parameters
    ----------
    coeffs : CoefficientModel
    pitches_deg : array_like
        The slider's pitches (deg).

    Returns
    -------
    tuple
        The paper's box :data:`glidecore.analysis.vpd.BOX` (vx in [0, 1.25], vz in [-1.25, 0]) where it
        holds every equilibrium at every pitch (:func:`glidecore.analysis.vpd.box_for`); else the box
        grown to hold them all (10 % beyond the farthest, rounded to 0.25) and then made square,
        [vx_min, vx_min + s] x [vz_max - s, vz_max] with s the larger side, since the page draws the
        diagram in a square of SIZE pixels with equal scales on both axes (the template's plot area).
    """
    b = box_for(coeffs, np.radians(np.asarray(pitches_deg, float)))
    if b == BOX:
        return BOX
    side = max(b[1] - b[0], b[3] - b[2])
    return (b[0], b[0] + side, b[3] - side, b[3])


def _px(vx, vz, box=BOX):
    x = LEFT + (np.asarray(vx) - box[0]) / (box[1] - box[0]) * SIZE
    y = TOP + (box[3] - np.asarray(vz)) / (box[3] - box[2]) * SIZE
    return x, y


def _tenths(n: int) -> str:
    """A whole number of tenths of a pixel as the shortest SVG number: 12, 1.6, .3, -.1."""
    q, r = divmod(abs(n), 10)
    body = str(q) if r == 0 else (f"{q}.{r}" if q else f".{r}")
    return "-" + body if n < 0 else body


def path_data(x, y, close: bool = False) -> str:
    """SVG path data through the pixel points (x, y): an absolute move, then relative lines between the
    points rounded to a tenth of a pixel (the differences of the rounded positions, so no error builds up:
    every vertex is within 0.05 px of its point; a repeated vertex is dropped). About 40 % shorter than
    absolute coordinates; the slider's frames are most of a page."""
    ix = np.rint(np.asarray(x, float) * 10).astype(np.int64)
    iy = np.rint(np.asarray(y, float) * 10).astype(np.int64)
    dx, dy = np.diff(ix), np.diff(iy)
    moved = (dx != 0) | (dy != 0)
    d = f"M{_tenths(int(ix[0]))} {_tenths(int(iy[0]))}"
    if moved.any():
        d += "l" + " ".join(f"{_tenths(int(a))} {_tenths(int(b))}" for a, b in zip(dx[moved], dy[moved]))
    return d.replace(" -", "-") + ("Z" if close else "")


def _polyline(vx, vz, box=BOX) -> str:
    x, y = _px(vx, vz, box)
    keep = np.concatenate([[True], (np.abs(np.diff(x)) + np.abs(np.diff(y))) > 1.2])  # drop ~pixel steps
    keep[-1] = True
    x, y = x[keep], y[keep]  # (a step shorter than a pixel is invisible; the ends stay exact)
    return path_data(x, y)


def _frame_paths(coeffs, pitches_rad, box=BOX, t_max: float = 30.0):
    """Trajectories of every frame, integrated together: the state is (vx, vz, theta) with theta' = 0, so
    that each copy carries its own pitch. Returns per frame a list of (vx, vz) arrays."""
    system = system_of(coeffs)
    vx0, vz0 = launch_velocities(box, n_edge=8, n_takeoff=(3, 2))
    cols, owner = [], []
    for j, p in enumerate(pitches_rad):
        ok = system.range_margin(vx0, vz0, p) >= 0
        cols.append(np.vstack([vx0[ok], vz0[ok], np.full(int(ok.sum()), p)]))
        owner += [j] * int(ok.sum())
    out = [[] for _ in pitches_rad]
    if not owner:
        return out
    y0 = np.hstack(cols)
    # (drawing accuracy: 1e-9 of a 400-pixel box); each copy's pitch rides along as y[2] (the compiled DOP853
    # where there is one, else the numpy loop)
    sol = dop853.solve_glides(system, y0[:2], y0[2], t_max, *TOLERANCES["slider"], box=box, max_steps=20_000)
    for k, j in enumerate(owner):
        _, y = dop853.hermite(sol.t[k], sol.y[k][:2], sol.f[k][:2], 0.01)
        out[j].append(clip_to_box(y[0], y[1], box, pad=0.01))
    return out


def _markup(paths, eqs, saddles, wedge, box=BOX) -> str:
    parts = []
    for rings in wedge:
        for ring in rings:
            x, y = _px(ring[:, 0], ring[:, 1], box)
            parts.append(f'<path class="nodata" d="{path_data(x, y, close=True)}"/>')
    for vx, vz in paths:
        if vx.size > 1:
            parts.append(f'<path class="traj" d="{_polyline(vx, vz, box)}"/>')
    for sm in saddles:
        for cls, branches in (("stable", sm.stable), ("unstable", sm.unstable)):
            for b in branches:
                vx, vz = clip_to_box(np.asarray(b.vx), np.asarray(b.vz), box, pad=0.01)
                if vx.size > 1:
                    parts.append(f'<path class="manifold {cls}" d="{_polyline(vx, vz, box)}"/>')
    for k, e in enumerate(eqs):
        if box[0] <= e.vx <= box[1] and box[2] <= e.vz <= box[3]:
            x, y = _px(e.vx, e.vz, box)
            parts.append(f'<circle class="eq {e.type.replace(" ", "-")}" cx="{float(x):.1f}" cy="{float(y):.1f}" '
                         f'r="5"><title>{e.type}, glide angle {e.gamma * DEG:.2f} deg</title></circle>')
    return "".join(parts)


def equilibrium_rows(eqs) -> list[dict]:
    """The slider table's rows: the values of ``glide equilibria --json`` (full precision, degrees)."""
    return [e.as_dict() for e in eqs]


def pitch_frames(coeffs, diagram, paper_pitches=(), progress=None, box=None, pitches=None) -> dict:
    """Every slider frame of a species: {pitches_deg, box, frames: [{pitch_deg, svg, equilibria, basins}],
    basin_grid}.

    Parameters
    ----------
    coeffs : CoefficientModel
        The species' coefficient model.
    diagram : BifurcationDiagram
        Its pitch bifurcation diagram (:func:`glidecore.analysis.bifurcation.critical_points`).
    paper_pitches : sequence of float
        Pitches (deg) the slider's window must hold (the report's VPDs).
    progress : callable or None
        Called once after each frame.
    box : tuple or None
        (vx_min, vx_max, vz_min, vz_max), rescaled: the frames' one box. None (default): the species'
        :func:`slider_box` over the slider's pitches. The box used is returned as ``box``; draw the axes
        with ``axes_markup(result["box"])``.
    pitches : array_like or None
        The frames' pitches (deg); default :func:`slider_pitches`.
    """
    pitches = slider_pitches(diagram, paper_pitches) if pitches is None else np.asarray(pitches, float)
    rad = [math.radians(p) for p in pitches]
    box = slider_box(coeffs, pitches) if box is None else check_box(box)
    paths = _frame_paths(coeffs, rad, box)
    vx, vz = launch_grid(BASIN_VX, BASIN_VZ)
    bas = basins_at_pitches(coeffs, rad, vx, vz)
    manifolds = saddle_manifolds_at_pitches(coeffs, rad, box)  # all frames' branches together
    frames = []
    for p, r, pth, b, sads in zip(pitches, rad, paths, bas, manifolds):
        eqs = equilibria(coeffs, r)
        fr = b.fractions()
        basin = {"n_launches": int(b.outcome.size),
                 "attractors": [{"type": e.type, "gamma_deg": e.gamma * DEG, "fraction": fr[f"equilibrium_{k}"]}
                                for k, e in enumerate(b.attractors)],
                 "fell": fr["fell"], "undecided": fr["undecided"], "outside_at_launch": fr["outside_at_launch"]}
        frames.append({"pitch_deg": float(p), "svg": _markup(pth, eqs, sads, out_of_data(coeffs, r, box), box),
                       "equilibria": equilibrium_rows(eqs), "basins": basin})
        if progress:
            progress()
    return {"pitches_deg": [float(p) for p in pitches], "box": list(box), "frames": frames,
            "basin_grid": {"vx": list(BASIN_VX), "vz": list(BASIN_VZ), "t_max": 60.0}}


def tick_step(span: float) -> float:
    """The axes' tick spacing (rescaled velocity) for a box side of ``span``: 0.25 (the paper's) up to 8
    intervals, else 0.5, 1, 2, 5, ... (at most 8 intervals, labels at least 50 pixels apart)."""
    for step in (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0):
        if span / step <= 8 + 1e-9:
            return step
    return 10.0 ** math.ceil(math.log10(span / 8))


def axes_markup(box=BOX) -> dict:
    """Static axes of the slider's diagram for ``box`` (vx_min, vx_max, vz_min, vz_max; rescaled velocity):
    the plot area (left, top, size in pixels), the SVG's width and height, and the ticks as pixel positions
    with their labels, every 0.25 for the paper's box (:func:`tick_step` for a larger one). Pass the box of
    the frames (``pitch_frames(...)["box"]``); the default is the paper's box."""
    box = check_box(box)
    step = tick_step(max(box[1] - box[0], box[3] - box[2]))
    xv = np.arange(math.ceil(box[0] / step - 1e-9), math.floor(box[1] / step + 1e-9) + 1) * step
    zv = np.arange(math.floor(box[3] / step + 1e-9), math.ceil(box[2] / step - 1e-9) - 1, -1) * step
    xs = [{"px": float(_px(t, 0.0, box)[0]), "label": f"{t + 0.0:g}"} for t in xv]
    zs = [{"px": float(_px(0.0, t, box)[1]), "label": f"{t + 0.0:g}"} for t in zv]
    return {"left": LEFT, "top": TOP, "size": SIZE, "width": LEFT + SIZE + 12, "height": TOP + SIZE + 44,
            "xticks": xs, "zticks": zs}
