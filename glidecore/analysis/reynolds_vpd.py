"""The velocity polar diagram of a Reynolds family (issue 33): :func:`family_vpd`.

The diagram of :func:`glidecore.analysis.vpd.velocity_polar_diagram`, for curves CL(alpha, Re), CD(alpha, Re)
taken at the speed's Reynolds number Re = Re* |v-hat| (rescaled units, eq 2.5-2.6 with Re* = rho c V* / mu):

* trajectories from the same launch velocities (:func:`glidecore.analysis.vpd.launch_velocities`), integrated
  by the same DOP853 (:func:`glidecore.integrate.dop853.solve_many`, rtol 1e-12, atol 1e-14) on the
  Re-dependent right-hand side (:class:`glidecore.runtime.reynolds.ReynoldsGlideSystem`), to t = 30 or until
  they leave the box, the angle-of-attack range or the family's Reynolds range [Re_1, Re_n] (each end located
  on its edge); launches outside either range are left out;
* the equilibria and their types (:func:`glidecore.analysis.reynolds.reynolds_equilibria`: the Jacobian with
  the speed partials, the generalised eq 2.10);
* each saddle's stable and unstable manifolds, both branches, started :data:`MANIFOLD_STEP` from the saddle
  along the eigenvectors of :func:`glidecore.analysis.reynolds.jacobian` (mapped from (gamma, v) to
  (vx, vz)), integrated forward (unstable) and backward (stable) by the same DOP853 to the box or the data;
* the nullclines vx' = 0 and vz' = 0 of the Re-dependent system (contours of the right-hand side on a grid,
  each point then moved onto the curve by Newton steps along a central-difference gradient, to 1e-10), the
  low-acceleration region |a| < 0.1 g, and the regions outside the data (the angle-of-attack wedge, and the
  speeds whose Reynolds number lies outside the family's range: a disc around the origin and the outside of
  a circle).

Not computed for a family (each is said in the result's ``notes``, never taken from a fixed-Re model): the
2nd/3rd-order approximations of the unstable manifold (SI 6.4, derived for Re-independent curves), the slow
directions of the stable nodes, the periodic orbits, and a filmed trial's track.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..integrate import TOLERANCES, Stop, dop853
from ..integrate.stops import ON_EDGE, box_margin, stop_array
from ..runtime.reynolds import LOG_RE_TOL
from ..runtime.system import check_pitch
from ..trajectories import Paths
from .manifolds import ManifoldBranch
from .phaseplane import _contour_lines, _split, check_box, low_acceleration, out_of_data
from .reynolds import jacobian, reynolds_equilibria
from .reynolds_glide import GliderSize, family_system
from .vpd import BOX, LOW_ACCELERATION, box_containing, box_reason, launch_velocities

#: the integrator's tolerances (those of glidecore.trajectories.integrate_paths: rtol 1e-12, atol 1e-14)
RTOL, ATOL = TOLERANCES["paths"]
#: distance (rescaled velocity) from the saddle where a manifold branch starts
MANIFOLD_STEP = 1e-6
#: integration time of a manifold branch (rescaled)
MANIFOLD_T = 30.0
#: Newton tolerance of a nullcline point: |vx'| or |vz'| at most this (units of g)
NULLCLINE_TOL = 1e-10
#: what the diagram of a family leaves out, in words
NOT_COMPUTED = (
    "the 2nd/3rd-order approximations of the unstable manifold (SI 6.4) are derived for Re-independent curves: "
    "not computed for a family",
    "the slow directions of the stable nodes are not computed for a family (the saddles' unstable branches are)",
    "periodic orbits are not computed for a family",
)


@dataclass(frozen=True)
class FamilyEquilibrium:
    """One equilibrium of a family's diagram (angles in rad, velocities rescaled): the
    :class:`~glidecore.analysis.reynolds.ReynoldsEquilibrium` with its velocity components.

    Attributes: pitch, alpha, gamma, v, vx, vz, reynolds (= Re* v), eigenvalues (complex, ndarray), type,
    residual (max |rhs| of eq 2.7-2.8 there).
    """

    pitch: float
    alpha: float
    gamma: float
    v: float
    vx: float
    vz: float
    reynolds: float
    eigenvalues: np.ndarray
    type: str
    residual: float

    @classmethod
    def of(cls, e) -> "FamilyEquilibrium":
        g = math.radians(e.gamma_deg)
        ev = np.array([complex(a, b) for a, b in e.eigenvalues])
        return cls(math.radians(e.pitch_deg), math.radians(e.alpha_deg), g, e.v, e.v * math.cos(g),
                   -e.v * math.sin(g), e.reynolds, ev, e.type, e.residual)

    def as_dict(self) -> dict:
        return {"pitch_deg": math.degrees(self.pitch), "alpha_deg": math.degrees(self.alpha),
                "gamma_deg": math.degrees(self.gamma), "v": self.v, "vx": self.vx, "vz": self.vz,
                "reynolds": self.reynolds, "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "type": self.type, "residual": self.residual}


@dataclass
class FamilySaddle:
    """A saddle's manifolds: ``saddle`` (FamilyEquilibrium), ``unstable`` and ``stable`` (two
    :class:`~glidecore.analysis.manifolds.ManifoldBranch` each, sign +1 and -1), and the unit eigenvectors in
    (vx, vz) they start along (``unstable_direction``, ``stable_direction``)."""

    saddle: FamilyEquilibrium
    unstable: list
    stable: list
    unstable_direction: np.ndarray
    stable_direction: np.ndarray

    def as_dict(self) -> dict:
        return {"saddle": self.saddle.as_dict(), "unstable_direction": self.unstable_direction.tolist(),
                "stable_direction": self.stable_direction.tolist(),
                "unstable": [np.column_stack([b.vx, b.vz]).tolist() for b in self.unstable],
                "stable": [np.column_stack([b.vx, b.vz]).tolist() for b in self.stable],
                "ends": {"unstable": [b.end for b in self.unstable], "stable": [b.end for b in self.stable]}}


@dataclass
class FamilyVPD:
    """The velocity polar diagram of a Reynolds family at one size and pitch (rescaled velocities; rad).

    The field names are those of :class:`glidecore.analysis.vpd.VelocityPolarDiagram` (so that
    :func:`glidecore.report.vpd_figure.draw_vpd` draws it), with ``slow`` and ``orbits`` empty and ``trial``
    None (not computed for a family: ``notes``), and the family's own: ``size`` (GliderSize), ``re_star``,
    ``reynolds_range`` (Re_1, Re_n) and ``speed_range`` (the rescaled speeds with data, Re_i / Re*).
    """

    species: str
    pitch: float
    box: tuple
    paths: Paths
    equilibria: list
    saddles: list
    slow: list
    nullclines: dict
    low_acceleration: list
    out_of_data: list
    threshold: float
    size: GliderSize
    re_star: float
    reynolds_range: tuple
    notes: list = field(default_factory=list)
    orbits: list = field(default_factory=list)
    trial: object = None
    box_source: str = "given"

    @property
    def speed_range(self) -> tuple:
        return (self.reynolds_range[0] / self.re_star, self.reynolds_range[1] / self.re_star)

    @property
    def box_reason(self) -> str:
        return box_reason(self.box, self.equilibria, self.box_source)

    def contains(self, vx, vz):
        """Whether (vx, vz) lies in the diagram's box (edges included)."""
        x0, x1, z0, z1 = self.box
        return (np.asarray(vx) >= x0) & (np.asarray(vx) <= x1) & (np.asarray(vz) >= z0) & (np.asarray(vz) <= z1)

    def title(self) -> str:
        s = self.size
        return (f"{self.species} (Reynolds family), mass {s.mass:g} kg, area {s.area:g} m$^2$, chord {s.chord:g} m: "
                f"Re* {self.re_star:.4g}, pitch {math.degrees(self.pitch):g} deg")

    def as_dict(self, max_gap: float = 0.01) -> dict:
        """JSON-ready (``glide vpd FAMILY --json``): the keys of the species' diagram that a family has, with
        ``re_star``, ``size``, ``family_reynolds_range``, ``speed_range`` and ``notes``."""
        trajectories, ends = [], []
        for k in range(len(self.paths)):
            _, vx, vz = self.paths.drawn(k, max_gap=max_gap)
            trajectories.append(np.column_stack([vx, vz]).tolist())
            ends.append({"status": str(self.paths.status[k]), "t": float(self.paths.t[k][-1]),
                         "vx": float(self.paths.vx[k][-1]), "vz": float(self.paths.vz[k][-1])})
        return {
            "species": self.species, "pitch_deg": math.degrees(self.pitch), "box": list(self.box),
            "box_source": self.box_source, "box_reason": self.box_reason, "threshold": self.threshold,
            "re_star": self.re_star, "size": self.size.as_dict(), "family_reynolds_range": list(self.reynolds_range),
            "speed_range": list(self.speed_range),
            "equilibria": [dict(e.as_dict(), in_box=bool(self.contains(e.vx, e.vz))) for e in self.equilibria],
            "trajectories": trajectories, "trajectory_ends": ends,
            "manifolds": [sm.as_dict() for sm in self.saddles],
            "terminal": [np.column_stack([b.vx, b.vz]).tolist() for sm in self.saddles for b in sm.unstable],
            "nullclines": {k: [line.tolist() for line in v] for k, v in self.nullclines.items()},
            "low_acceleration": [[ring.tolist() for ring in poly] for poly in self.low_acceleration],
            "out_of_data": [ring.tolist() for poly in self.out_of_data for ring in poly],
            "notes": list(self.notes),
        }


class _Field:
    """The Re-dependent right-hand side and the margins of one family, size and pitch (rescaled)."""

    def __init__(self, system, pitch, box):
        self.system, self.pitch, self.box = system, pitch, box

    def rhs(self, vx, vz):
        return np.asarray(self.system.accelerations(vx, vz, self.pitch, outside="extend"))

    def margins(self, vx, vz):
        """(angle-of-attack margin in rad, ln Re margin): each >= 0 inside the data."""
        return self.system.range_margin(vx, vz, self.pitch), self.system.reynolds_margin(vx, vz)

    def margin(self, y):
        a, r = self.margins(y[0], y[1])
        m = np.minimum(a, r + LOG_RE_TOL)
        return m if self.box is None else np.minimum(m, box_margin(y[0], y[1], self.box))

    def stop(self, vx, vz) -> Stop:
        a, r = self.margins(vx, vz)
        if not (np.isfinite(a) and np.isfinite(r)) or a <= ON_EDGE or r + LOG_RE_TOL <= ON_EDGE:
            return Stop.DATA_RANGE
        return Stop.BOX


def _integrate(fld, vx0, vz0, t_end, direction=1.0, max_steps=20_000):
    """DOP853 (solve_many) of the Re-dependent field from each launch, forward or backward in time."""
    def fun(y):
        return direction * fld.rhs(y[0], y[1])

    sol = dop853.solve_many(fun, np.vstack([vx0, vz0]), t_end, RTOL, ATOL, fld.margin, max_steps)
    status = np.array(sol.status, dtype=object)
    for k in np.flatnonzero(status == dop853.MARGIN):
        status[k] = fld.stop(sol.y[k][0, -1], sol.y[k][1, -1])
    return sol, status


def _trajectories(fld, vx0, vz0, t_max) -> Paths:
    if vx0.size == 0:
        return Paths(fld.pitch, fld.box, RTOL, ATOL, [], [], [], [], [], stop_array(0), np.zeros(0, int))
    sol, status = _integrate(fld, vx0, vz0, t_max)
    return Paths(fld.pitch, fld.box, RTOL, ATOL, sol.t, [y[0] for y in sol.y], [y[1] for y in sol.y],
                 [f[0] for f in sol.f], [f[1] for f in sol.f], status, sol.steps)


def cartesian_eigenvectors(e, family, re_star):
    """(unstable, stable) unit eigenvectors in (vx, vz) of the saddle ``e`` (FamilyEquilibrium): those of
    :func:`glidecore.analysis.reynolds.jacobian` in (gamma, v), mapped by d(vx, vz)/d(gamma, v)."""
    J = jacobian(e.gamma, e.v, e.pitch, family, re_star)
    lam, vec = np.linalg.eig(J)
    order = np.argsort(-lam.real)
    g, v = e.gamma, e.v
    T = np.array([[-v * math.sin(g), math.cos(g)], [-v * math.cos(g), -math.sin(g)]])
    out = []
    for k in order:
        c = T @ np.real(vec[:, k])
        out.append(c / np.linalg.norm(c))
    return out[0], out[1]


def _manifolds(fld, e, family, re_star) -> FamilySaddle:
    u, s = cartesian_eigenvectors(e, family, re_star)
    branches = {}
    for kind, d, direction in (("unstable", u, 1.0), ("stable", s, -1.0)):
        vx0 = e.vx + MANIFOLD_STEP * np.array([d[0], -d[0]])
        vz0 = e.vz + MANIFOLD_STEP * np.array([d[1], -d[1]])
        sol, status = _integrate(fld, vx0, vz0, MANIFOLD_T, direction)
        out = []
        for k, sign in enumerate((1, -1)):
            y, f = sol.y[k], sol.f[k] * direction
            out.append(ManifoldBranch(kind, sign, direction * sol.t[k], y[0], y[1], str(status[k]),
                                      np.hypot(f[0], f[1])))
        branches[kind] = out
    return FamilySaddle(e, branches["unstable"], branches["stable"], u, s)


def _nullclines(fld, box, grid):
    """The nullclines of the Re-dependent field and its grid (x, z, ax, az; NaN outside the data)."""
    x = np.linspace(box[0], box[1], grid)
    z = np.linspace(box[2], box[3], grid)
    X, Z = np.meshgrid(x, z)
    with np.errstate(invalid="ignore", divide="ignore"):
        ax, az = fld.system.accelerations(X, Z, fld.pitch, outside="nan")
        a, r = fld.margins(X, Z)
    bad = ~((a >= 0) & (r >= -LOG_RE_TOL))
    ax, az = np.where(bad, np.nan, ax), np.where(bad, np.nan, az)
    h = 1e-7 * max(1.0, max(abs(b) for b in box))
    out = {}
    for name, comp, F in (("vx", 0, ax), ("vz", 1, az)):
        lines = []
        for line in _contour_lines(x, z, F):
            vx, vz = line[:, 0].copy(), line[:, 1].copy()
            for _ in range(12):  # Newton along the central-difference gradient onto f_comp = 0
                with np.errstate(invalid="ignore", divide="ignore"):
                    f = fld.rhs(vx, vz)[comp]
                    gx = (fld.rhs(vx + h, vz)[comp] - fld.rhs(vx - h, vz)[comp]) / (2 * h)
                    gz = (fld.rhs(vx, vz + h)[comp] - fld.rhs(vx, vz - h)[comp]) / (2 * h)
                g2 = gx * gx + gz * gz
                done = np.abs(f) <= NULLCLINE_TOL
                if np.all(done | ~np.isfinite(f)):
                    break
                step = np.where(done | (g2 == 0), 0.0, f / np.where(g2 == 0, 1.0, g2))
                vx, vz = vx - step * gx, vz - step * gz
            with np.errstate(invalid="ignore", divide="ignore"):
                f = fld.rhs(vx, vz)[comp]
                a_, r_ = fld.margins(vx, vz)
            ok = (np.isfinite(f) & (np.abs(f) <= NULLCLINE_TOL) & (a_ >= 0) & (r_ >= -LOG_RE_TOL)
                  & (vx >= box[0]) & (vx <= box[1]) & (vz >= box[2]) & (vz <= box[3]))
            lines.extend(_split(np.column_stack([vx, vz]), ok))
        out[name] = lines
    return out, (x, z, X, Z, ax, az)


def _circle(r, box, n=181):
    from .phaseplane import _clip

    t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return _clip(np.column_stack([r * np.cos(t), r * np.sin(t)]), box)


def _outside_speeds(speed_range, box):
    """The parts of the box whose speed lies outside ``speed_range`` (rescaled): polygons (lists of rings; outer
    rings clockwise like :func:`~glidecore.analysis.phaseplane.out_of_data`'s wedge, holes counter-clockwise, so
    that a drawing by the nonzero winding rule fills their overlaps with the wedge)."""
    lo, hi = speed_range
    polys = []
    inner = _circle(lo, box)
    if inner.shape[0] >= 3:
        polys.append([inner[::-1]])  # clockwise, as the angle-of-attack wedge (out_of_data): overlaps add up
    x0, x1, z0, z1 = box
    corners = np.array([[x0, z0], [x0, z1], [x1, z1], [x1, z0]])  # clockwise
    if np.max(np.hypot(corners[:, 0], corners[:, 1])) > hi:
        ring = _circle(hi, box)
        rings = [corners]
        if ring.shape[0] >= 3:
            rings.append(ring)  # a hole: counter-clockwise
        polys.append(rings)
    return polys


def family_vpd(family, size: GliderSize, pitch: float, box=None, n_edge: int = 20, n_takeoff=(5, 3),
               t_max: float = 30.0, threshold: float = LOW_ACCELERATION, grid: int = 301,
               n_grid: int = 801) -> FamilyVPD:
    """The velocity polar diagram of ``family`` at ``size`` and pitch ``pitch`` (rad): the module docstring's
    contents, with CL and CD at Re = Re* |v| throughout.

    Parameters
    ----------
    family : ReynoldsFamily
    size : GliderSize
        The animal's size and air (Re* = rho c V* / mu).
    pitch : float
        Pitch angle (rad), within +-90 deg.
    box : tuple or None
        (vx_min, vx_max, vz_min, vz_max), rescaled; None: the paper's box where it holds every equilibrium,
        else grown to hold them (:func:`glidecore.analysis.vpd.box_containing`).
    n_edge, n_takeoff, t_max, threshold, grid
        As :func:`glidecore.analysis.vpd.velocity_polar_diagram`.
    n_grid : int
        Angles of attack of :func:`~glidecore.analysis.reynolds.reynolds_equilibria`'s search.

    Returns
    -------
    FamilyVPD

    Raises
    ------
    ParameterError
        A size that is not a GliderSize, a pitch beyond +-90 deg, a malformed box, a non-positive threshold.
    """
    if not isinstance(size, GliderSize):
        raise ParameterError(f"size must be a GliderSize(mass, area, chord, rho, mu, g), got {type(size).__name__}")
    pitch = check_pitch(pitch)
    if not (math.isfinite(threshold) and threshold > 0):
        raise ParameterError(f"threshold must be a positive acceleration (units of g), got {threshold}")
    re_star = size.re_star
    eqs = [FamilyEquilibrium.of(e) for e in reynolds_equilibria(family, pitch, re_star, n_grid=n_grid)]
    source = "given"
    if box is None:
        box = box_containing([e.vx for e in eqs], [e.vz for e in eqs])
        source = "paper" if box == BOX else "grown"
    else:
        box = check_box(box)
    system = family_system(family, size, pitch=pitch)
    fld = _Field(system, pitch, box)
    vx0, vz0 = launch_velocities(box, n_edge, n_takeoff=n_takeoff)
    a, r = fld.margins(vx0, vz0)
    ok = (a >= 0) & (r >= -LOG_RE_TOL)
    paths = _trajectories(fld, vx0[ok], vz0[ok], t_max)
    saddles = [_manifolds(fld, e, family, re_star) for e in eqs if e.type == "saddle"]
    lines, grid_field = _nullclines(fld, box, grid)
    regions = low_acceleration(None, pitch, box, threshold, grid, field=grid_field)
    reynolds_range = (float(family.reynolds[0]), float(family.reynolds[-1]))
    d = FamilyVPD(family.name, pitch, box, paths, eqs, saddles, [], lines, regions, [], threshold, size, re_star,
                  reynolds_range, box_source=source)
    d.out_of_data = out_of_data(system, pitch, box) + _outside_speeds(d.speed_range, box)
    notes = list(NOT_COMPUTED)
    if np.count_nonzero(~ok):
        notes.append(f"{np.count_nonzero(~ok)} of {ok.size} launches lie outside the data (angle of attack or "
                     "Reynolds number): left out")
    lo, hi = d.speed_range
    if not eqs:
        notes.append(f"no equilibrium at pitch {math.degrees(pitch):g} deg flies inside the family's Reynolds range "
                     "(or its speed is not unique there: a warning then names the angles)")
    x0, x1, z0, z1 = box
    far = max(math.hypot(x, z) for x in (x0, x1) for z in (z0, z1))
    near = math.hypot(min(max(0.0, x0), x1), min(max(0.0, z0), z1))
    if far < lo or near > hi:
        notes.append(f"the box holds no speed with data: give a box reaching speeds {lo:.4g} to {hi:.4g} (rescaled)")
    notes.append(f"the family's data reach speeds {lo:.4g} to {hi:.4g} (rescaled; Re {reynolds_range[0]:.4g} to "
                 f"{reynolds_range[1]:.4g} at Re* {re_star:.4g}); trajectories stop where the Reynolds number "
                 "leaves that range ('alpha_range', the data range)")
    d.notes = notes
    return d


__all__ = ["FamilyVPD", "FamilyEquilibrium", "FamilySaddle", "family_vpd", "cartesian_eigenvectors"]
