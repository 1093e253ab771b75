"""Curves and regions of the velocity plane: nullclines, low-acceleration regions, the out-of-data wedge.

All in rescaled velocities (vx, vz) at a fixed pitch (rad), inside a box
(vx_min, vx_max, vz_min, vz_max):

* :func:`nullclines` -- vx' = 0 and vz' = 0 of eq 2.5-2.6 (the vz nullcline
  approximates the terminal velocity manifold, paper section 3.3): contoured
  on a grid (contourpy, as matplotlib), then every vertex moved onto the
  curve by Newton steps along the gradient (the analytic Jacobian), so that
  the points satisfy the equation to 1e-12, not to the grid's resolution.
* :func:`low_acceleration` -- where |a| = sqrt(vx'^2 + vz'^2) < threshold (in
  units of g; the paper shades |a| < 0.1 g), as polygons with holes.
* :func:`out_of_data` -- the wedge where the angle of attack alpha = gamma +
  theta lies outside the data range of the coefficients (the empty wedge of
  figure 1g): the sector between the two rays gamma = alpha_max - theta and
  gamma = alpha_min - theta + 2 pi, clipped to the box, exact.

Polygons are lists of rings, each ring an (m, 2) array of (vx, vz); the first
ring is the outline, the others holes. :func:`inside` tests points against
them (even-odd rule).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..runtime.system import cartesian_linearization, cartesian_rhs, range_margin, angle_of_attack
from ..species import system_of

#: default grid (points per side) of the contouring
GRID = 301


def check_box(box) -> tuple[float, float, float, float]:
    """(vx_min, vx_max, vz_min, vz_max) as floats, or ParameterError."""
    try:
        b = tuple(float(x) for x in box)
    except (TypeError, ValueError):
        raise ParameterError(f"box must be four numbers (vx_min, vx_max, vz_min, vz_max), got {box!r}") from None
    if len(b) != 4 or not all(math.isfinite(x) for x in b) or not (b[0] < b[1] and b[2] < b[3]):
        raise ParameterError(f"box must be (vx_min, vx_max, vz_min, vz_max) with finite min < max, got {box!r}")
    return b


def _field(coeffs, pitch, X, Z):
    """(vx', vz') on a grid, NaN where the angle of attack is outside the data (or the speed is 0)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return cartesian_rhs(X, Z, pitch, coeffs, outside="nan")


def _grid(box, n):
    if not (isinstance(n, (int, np.integer)) and 11 <= n <= 4001):
        raise ParameterError(f"grid must be a whole number of points per side in [11, 4001], got {n!r}")
    x = np.linspace(box[0], box[1], n)
    z = np.linspace(box[2], box[3], n)
    return x, z, *np.meshgrid(x, z)


def _contour_lines(x, z, field):
    import contourpy

    gen = contourpy.contour_generator(x, z, np.ma.masked_invalid(field), line_type="Separate")
    return [np.asarray(line, float) for line in gen.lines(0.0) if len(line) >= 2]


def _project(coeffs, pitch, pts, component, tol, iterations=12):
    """Newton steps along the gradient of f_component onto its zero set; returns (points, converged)."""
    vx, vz = pts[:, 0].copy(), pts[:, 1].copy()
    ok = np.zeros(vx.size, bool)
    for _ in range(iterations):
        with np.errstate(invalid="ignore", divide="ignore"):
            f, J, _ = cartesian_linearization(vx, vz, pitch, coeffs, outside="nan")
        F, gx, gz = f[component], J[component, 0], J[component, 1]
        ok = np.abs(F) <= tol
        if np.all(ok | ~np.isfinite(F)):
            break
        g2 = gx * gx + gz * gz
        step = np.where(ok | (g2 == 0), 0.0, F / np.where(g2 == 0, 1.0, g2))
        vx, vz = vx - step * gx, vz - step * gz
    with np.errstate(invalid="ignore", divide="ignore"):
        f = cartesian_rhs(vx, vz, pitch, coeffs, outside="nan")[component]
    ok = np.isfinite(f) & (np.abs(f) <= tol)
    return np.column_stack([vx, vz]), ok


def _split(points, keep):
    """Runs of consecutive kept points as separate polylines (2 points at least)."""
    out, start = [], None
    for i, k in enumerate(np.append(keep, False)):
        if k and start is None:
            start = i
        elif not k and start is not None:
            if i - start >= 2:
                out.append(points[start:i])
            start = None
    return out


def acceleration_field(system, pitch: float, box, grid: int = GRID):
    """The accelerations (vx', vz') of eq 2.5-2.6 on a ``grid`` x ``grid`` grid of ``box`` at pitch ``pitch``
    (rad), NaN where the angle of attack is outside the data: (x, z, X, Z, ax, az), rescaled. The one grid
    :func:`nullclines` and :func:`low_acceleration` contour: compute it once and pass it to both as
    ``field`` (a velocity polar diagram does)."""
    coeffs = system_of(system).coefficients
    x, z, X, Z = _grid(check_box(box), grid)
    return (x, z, X, Z, *_field(coeffs, pitch, X, Z))


def _field_of(system, pitch, box, grid, field):
    if field is None:
        return acceleration_field(system, pitch, box, grid)
    if len(field) != 6 or np.shape(field[4]) != (len(field[1]), len(field[0])):
        raise ParameterError("field must be what acceleration_field returns: (x, z, X, Z, ax, az)")
    return field


def nullclines(system, pitch: float, box, grid: int = GRID, tol: float = 1e-12, field=None) -> dict:
    """The vx and vz nullclines (vx' = 0, vz' = 0 of eq 2.5-2.6) inside ``box`` at pitch ``pitch`` (rad).

    Parameters
    ----------
    system : GlideSystem
        Or anything :func:`glidecore.species.system_of` accepts.
    pitch : float
        Pitch angle (rad).
    box : tuple
        (vx_min, vx_max, vz_min, vz_max), rescaled velocities.
    grid : int
        Points per side of the contouring grid.
    tol : float
        Each returned point satisfies |vx'| (or |vz'|) <= tol (rescaled acceleration, units of g).
    field : tuple, optional
        :func:`acceleration_field` of the same system, pitch, box and grid (computed here without it).

    Returns
    -------
    dict
        {'vx': [polyline, ...], 'vz': [polyline, ...]}, each polyline an (m, 2) array of (vx, vz). Only
        where the angle of attack is inside the data range; points that do not converge (or leave the
        box) split a line.
    """
    coeffs = system_of(system).coefficients
    box = check_box(box)
    x, z, X, Z, ax, az = _field_of(system, pitch, box, grid, field)
    out = {}
    for name, comp, field in (("vx", 0, ax), ("vz", 1, az)):
        lines = []
        for line in _contour_lines(x, z, field):
            pts, ok = _project(coeffs, pitch, line, comp, tol)
            ok &= (pts[:, 0] >= box[0]) & (pts[:, 0] <= box[1]) & (pts[:, 1] >= box[2]) & (pts[:, 1] <= box[3])
            lines.extend(_split(pts, ok))
        out[name] = lines
    return out


def low_acceleration(system, pitch: float, box, threshold: float = 0.1,
                     grid: int = GRID, field=None) -> list[list[np.ndarray]]:
    """Polygons of the region |a| < ``threshold`` (units of g) inside ``box``, where the data reach.

    The outline follows the level |a| = threshold interpolated linearly on a ``grid`` x ``grid`` grid, so
    it is accurate to a fraction of a grid cell ((box size) / grid); grid cells that straddle the edge of
    the data range are left out, so there the region may end up to one cell before the edge. ``field``:
    :func:`acceleration_field` of the same system, pitch, box and grid (computed here without it).
    """
    import contourpy

    box = check_box(box)
    if not (math.isfinite(threshold) and threshold > 0):
        raise ParameterError(f"threshold must be a positive acceleration (units of g), got {threshold}")
    x, z, X, Z, ax, az = _field_of(system, pitch, box, grid, field)
    A = np.ma.masked_invalid(np.hypot(ax, az))
    gen = contourpy.contour_generator(x, z, A, fill_type="OuterOffset")
    points, offsets = gen.filled(-1.0, threshold)
    polys = []
    for pts, off in zip(points, offsets):
        polys.append([np.asarray(pts[a:b], float) for a, b in zip(off[:-1], off[1:])])
    return polys


def _clip(poly, box):
    """Sutherland-Hodgman: the polygon ``poly`` ((m, 2) array) clipped to the box (convex)."""
    edges = ((0, box[0], 1), (0, box[1], -1), (1, box[2], 1), (1, box[3], -1))
    pts = [tuple(p) for p in poly]
    for axis, value, sign in edges:
        if not pts:
            break
        out = []
        for i, cur in enumerate(pts):
            prev = pts[i - 1]
            cin, pin = sign * (cur[axis] - value) >= 0, sign * (prev[axis] - value) >= 0
            if cin != pin:
                s = (value - prev[axis]) / (cur[axis] - prev[axis])
                cross = [prev[0] + s * (cur[0] - prev[0]), prev[1] + s * (cur[1] - prev[1])]
                cross[axis] = value
                out.append(tuple(cross))
            if cin:
                out.append(cur)
        pts = out
    return np.array(pts, float).reshape(-1, 2)


def out_of_data(system, pitch: float, box) -> list[list[np.ndarray]]:
    """The wedge of the box where the angle of attack is outside the data range (one polygon, or none).

    With gamma = atan2(-vz, vx) and alpha = gamma + pitch (eq 2.2), the data range [alpha_min, alpha_max]
    is the sector of glide angles [alpha_min - pitch, alpha_max - pitch]; its complement is the sector
    from gamma = alpha_max - pitch round to alpha_min - pitch + 2 pi, bounded by two rays from the origin.
    """
    coeffs = system_of(system).coefficients
    box = check_box(box)
    lo, hi = coeffs.alpha_range
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo >= 2 * math.pi:
        return []
    g0, g1 = hi - pitch, lo - pitch + 2 * math.pi
    R = 4.0 * max(abs(v) for v in box) + 1.0
    arc = np.linspace(g0, g1, max(8, int(math.ceil((g1 - g0) / math.radians(2.0)))))
    sector = np.vstack([[0.0, 0.0], np.column_stack([R * np.cos(arc), -R * np.sin(arc)])])
    ring = _clip(sector, box)
    if ring.shape[0]:
        keep = np.any(np.abs(ring - np.roll(ring, 1, axis=0)) > 1e-15, axis=1)  # drop repeated vertices
        ring = ring[keep]
    if ring.shape[0] < 3 or abs(_area(ring)) < 1e-15:
        return []
    return [[ring]]


def _area(ring):
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def inside(polygons, vx, vz) -> np.ndarray:
    """Whether each point (vx, vz) lies inside any of ``polygons`` (even-odd over each polygon's rings)."""
    from matplotlib.path import Path

    pts = np.column_stack([np.ravel(vx), np.ravel(vz)])
    hit = np.zeros(pts.shape[0], bool)
    for rings in polygons:
        parity = np.zeros(pts.shape[0], bool)
        for ring in rings:
            parity ^= Path(ring).contains_points(pts)
        hit |= parity
    return hit.reshape(np.shape(vx))


def in_data(system, pitch: float, vx, vz) -> np.ndarray:
    """Whether the angle of attack at (vx, vz) is inside the data range (for tests and masks)."""
    coeffs = system_of(system).coefficients
    return range_margin(angle_of_attack(vx, vz, pitch), coeffs.alpha_range) >= 0
