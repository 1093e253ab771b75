"""The velocity polar diagram (paper figures 1g, 5, 7c-e, SI figure 1) as one computed object.

:func:`velocity_polar_diagram` gathers, for a species at a pitch, everything
the paper draws in the plane of rescaled velocities (vx, vz):

* trajectories from launch velocities on the border of the box (SI section 5)
  and in the take-off region of low horizontal and near-zero vertical speed
  (section 3.3), integrated to t = 30 or until they leave the box or the
  data range (:func:`glidecore.trajectories.integrate_paths`: DOP853 per
  trajectory at rtol 1e-12, error below 1e-9; the end on the edge);
* the equilibria with their types (eq 2.9-2.12);
* each saddle's stable and unstable manifolds, both branches, with the 2nd-
  and 3rd-order approximations of the unstable one near the saddle (SI
  6.4), and the terminal velocity manifold: the saddles' unstable branches
  and the slow directions of the stable nodes;
* the nullclines, the low-acceleration region |a| < 0.1 g and the wedge
  outside the data (:mod:`glidecore.analysis.phaseplane`);
* the periodic orbits at this pitch, for a species with Hopf points (figure
  7ci), and for a one-trial kinematic species the measured trial's velocity
  trajectory with marks every 0.08 s (figures 7d, 7e).

The box: the paper's box :data:`BOX` (vx in [0, 1.25], vz in [-1.25, 0], SI
section 5) wherever it contains every equilibrium of the pitch; otherwise
the smallest box grown from it that does (:func:`box_containing`,
:func:`box_for`): a high-L/D wing glides at v* = (CL^2 + CD^2)^(-1/4) of 2
to 4, far outside the paper's box, and its main glide would not be drawn.

Everything is in rescaled units; angles in radians (degrees in ``as_dict``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..species import get_species, system_of
from ..species.species import Species
from ..runtime.system import check_pitch
from ..trajectories import integrate_paths
from .equilibria import Equilibrium, equilibria
from .manifolds import SaddleManifolds, saddle_manifolds, slow_directions
from .phaseplane import acceleration_field, check_box, inside, low_acceleration, nullclines, out_of_data

#: the paper's box (SI section 5): vx in [0, 1.25], vz in [-1.25, 0]
BOX = (0.0, 1.25, -1.25, 0.0)
#: a grown box reaches this fraction beyond the farthest equilibrium (of its coordinate) ...
BOX_MARGIN = 0.1
#: ... and is then rounded outwards to a multiple of this (rescaled velocity)
BOX_STEP = 0.25
#: the least distance (rescaled) between an equilibrium and a side of the box: a side closer than this to
#: the farthest equilibrium moves out by whole steps, so that no equilibrium is drawn on the frame (an airfoil's
#: shallow glide, vz of a few hundredths, sat on the paper's top edge vz = 0)
BOX_CLEARANCE = 0.03
#: the stages of :func:`velocity_polar_diagram`, in order, as its ``progress`` callback names them
STAGES = ("equilibria", "trajectories", "saddle manifolds", "nullclines and regions", "periodic orbits",
          "filmed trial")
#: the paper's threshold of the low-acceleration shading (units of g)
LOW_ACCELERATION = 0.1
#: time marks on a filmed trial's velocity trajectory (s; figures 7d, 7e)
TRIAL_MARK_S = 0.08


def box_containing(vx, vz, base=BOX, margin: float = BOX_MARGIN, step: float = BOX_STEP) -> tuple:
    """The diagram box for equilibria at velocities (vx, vz): ``base`` if it holds them all, else grown.

    Parameters
    ----------
    vx, vz : array_like
        Rescaled velocities of the equilibria (any number, also none).
    base : tuple
        (vx_min, vx_max, vz_min, vz_max), rescaled: the box to start from; default the paper's
        :data:`BOX`, vx in [0, 1.25], vz in [-1.25, 0].
    margin : float
        A side that is moved goes ``margin`` (a fraction of the farthest equilibrium's coordinate)
        beyond that equilibrium: 0.1, so the point is not drawn on the frame.
    step : float
        ... and is then rounded outwards to a multiple of ``step`` (rescaled; 0.25, the paper's ticks).

    Returns
    -------
    tuple
        (vx_min, vx_max, vz_min, vz_max), rescaled. Exactly ``base`` (the same floats) when every point lies
        in it at least :data:`BOX_CLEARANCE` from each side. Otherwise only the sides that some point lies
        beyond or closer than that to are moved: for a glider (CL > 0, so 0 < gamma* < 90 deg, vx > 0 > vz)
        vx_max grows and/or vz_min falls, and vx_min = 0 stays; vz_max = 0 stays unless a glide is so
        shallow (vz > -0.03) that its equilibrium would sit on the top edge, and then it rises by a step.
        Non-finite points are ignored.
    """
    b = check_box(base)
    if not (math.isfinite(margin) and margin >= 0 and math.isfinite(step) and step > 0):
        raise ParameterError(f"margin must be >= 0 and step > 0, got {margin!r}, {step!r}")
    vx, vz = np.asarray(vx, float).ravel(), np.asarray(vz, float).ravel()
    if vx.shape != vz.shape:
        raise ParameterError(f"vx and vz must have the same size, got {vx.size} and {vz.size}")
    ok = np.isfinite(vx) & np.isfinite(vz)
    vx, vz = vx[ok], vz[ok]
    if vx.size == 0:
        return b

    def up(x):  # beyond a high side: the margin, then the next multiple of step (a hair of rounding kept)
        return math.ceil((x + margin * abs(x)) / step - 1e-9) * step

    def down(x):
        return math.floor((x - margin * abs(x)) / step + 1e-9) * step

    def high(side, far):  # beyond: grown as above; then by whole steps until the point is clear of the edge
        s = max(side, up(far)) if far > side else side
        while s - far < BOX_CLEARANCE:
            s += step
        return s

    def low(side, far):
        s = min(side, down(far)) if far < side else side
        while far - s < BOX_CLEARANCE:
            s -= step
        return s

    x0, x1, z0, z1 = b
    hi_x, lo_x, hi_z, lo_z = float(vx.max()), float(vx.min()), float(vz.max()), float(vz.min())
    return low(x0, lo_x), high(x1, hi_x), low(z0, lo_z), high(z1, hi_z)


def box_for(species, pitches, base=BOX, margin: float = BOX_MARGIN, step: float = BOX_STEP) -> tuple:
    """The box of a velocity polar diagram that shows every equilibrium at ``pitches``.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
    pitches : float or array_like
        One pitch angle or several (rad). One pitch uses :func:`glidecore.analysis.equilibria.equilibria`
        (the equilibria the diagram draws), several
        :func:`glidecore.analysis.equilibria.equilibria_at_pitches` (one box for all, e.g. a slider's).
    base, margin, step
        As :func:`box_containing`.

    Returns
    -------
    tuple
        (vx_min, vx_max, vz_min, vz_max), rescaled: the paper's box where it holds every equilibrium of
        every pitch, else the smallest box grown from it, ``margin`` beyond the farthest equilibrium and
        rounded to ``step`` (:func:`box_containing`).
    """
    from .equilibria import equilibria_at_pitches

    system = system_of(species)
    if np.ndim(pitches) == 0:
        eqs = equilibria(system, check_pitch(float(pitches)))
        return box_containing([e.vx for e in eqs], [e.vz for e in eqs], base, margin, step)
    t = equilibria_at_pitches(system, [check_pitch(float(p)) for p in np.ravel(pitches)])
    return box_containing(t.vx, t.vz, base, margin, step)


def box_reason(box, equilibria_, source: str) -> str:
    """Why a diagram has its box, in words: ``source`` is 'paper', 'grown' or 'given' (the box passed in);
    ``equilibria_`` the diagram's equilibria (velocities rescaled)."""
    if source == "given":
        out = [e for e in equilibria_ if not _in(box, e.vx, e.vz)]
        return "as given" + (f" (it leaves out {len(out)} equilibri{'um' if len(out) == 1 else 'a'})" if out else "")
    if source == "paper":
        return "the paper's box (SI section 5), which holds every equilibrium at this pitch"
    far = []
    if any(e.vx > BOX[1] for e in equilibria_):
        far.append(f"vx up to {max(e.vx for e in equilibria_):.3g}")
    if any(e.vz < BOX[2] for e in equilibria_):
        far.append(f"vz down to {min(e.vz for e in equilibria_):.3g}")
    return ("grown from the paper's box to hold every equilibrium at this pitch ("
            + " and ".join(far or ["the equilibria"]) + f"; {BOX_MARGIN:.0%} beyond, rounded to {BOX_STEP:g})")


def _in(box, vx, vz) -> bool:
    return bool(box[0] <= vx <= box[1] and box[2] <= vz <= box[3])


def launch_velocities(box=BOX, n_edge: int = 20, takeoff=((0.05, 0.45), (-0.1, 0.0)), n_takeoff=(5, 3)):
    """Launch velocities (vx, vz) of a diagram: ``n_edge`` per side of the box and an ``n_takeoff`` grid in
    the take-off region ((vx_min, vx_max), (vz_min, vz_max)); zero speed is left out. Rescaled."""
    box = check_box(box)
    if not (isinstance(n_edge, (int, np.integer)) and 0 <= n_edge <= 1000):
        raise ParameterError(f"n_edge must be a whole number in [0, 1000], got {n_edge!r}")
    try:
        nx, nz = (int(k) for k in n_takeoff)
        (tx0, tx1), (tz0, tz1) = ((float(a), float(b)) for a, b in takeoff)
    except (TypeError, ValueError):
        raise ParameterError(f"takeoff must be ((vx_min, vx_max), (vz_min, vz_max)) and n_takeoff two counts, "
                             f"got {takeoff!r}, {n_takeoff!r}") from None
    if not (0 <= nx <= 1000 and 0 <= nz <= 1000) or not all(map(math.isfinite, (tx0, tx1, tz0, tz1))):
        raise ParameterError(f"n_takeoff must be counts in [0, 1000] and takeoff finite, got {n_takeoff!r}, "
                             f"{takeoff!r}")
    e = np.linspace(0.0, 1.0, n_edge, endpoint=False) if n_edge else np.zeros(0)
    x0, x1, z0, z1 = box
    sides = [(x0 + (x1 - x0) * e, np.full(e.size, z1)),          # top, left to right
             (np.full(e.size, x1), z1 - (z1 - z0) * e),          # right, top to bottom
             (x1 - (x1 - x0) * e, np.full(e.size, z0)),          # bottom, right to left
             (np.full(e.size, x0), z0 + (z1 - z0) * e)]          # left, bottom to top
    gx, gz = np.meshgrid(np.linspace(tx0, tx1, nx), np.linspace(tz0, tz1, nz))
    vx = np.concatenate([s[0] for s in sides] + [gx.ravel()])
    vz = np.concatenate([s[1] for s in sides] + [gz.ravel()])
    keep = np.hypot(vx, vz) > 1e-12
    return vx[keep], vz[keep]


@dataclass
class TrialTrack:
    """A filmed trial's velocity trajectory in rescaled units (figures 7d, 7e).

    Attributes: number, t (rescaled time), vx, vz, mark_t_s (the physical times of the marks, every
    0.08 s from the first sample), mark_vx, mark_vz (the trajectory there, linearly interpolated).
    """

    number: int
    t: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    mark_t_s: np.ndarray
    mark_vx: np.ndarray
    mark_vz: np.ndarray

    def as_dict(self) -> dict:
        return {"number": self.number, "t": self.t.tolist(), "vx": self.vx.tolist(), "vz": self.vz.tolist(),
                "marks": {"t_s": self.mark_t_s.tolist(), "vx": self.mark_vx.tolist(), "vz": self.mark_vz.tolist()}}


def trial_track(species, data_dir=None) -> TrialTrack | None:
    """The measured velocity trajectory of a one-trial kinematic species (``squirrel_trial_NN``), else None."""
    sp = species if isinstance(species, Species) else None
    if sp is None and isinstance(species, str):
        sp = get_species(species)
    if sp is None or sp.trial is None:
        return None
    from ..aero.kinematics import KinematicsRecipe, analyse

    recipe = KinematicsRecipe()
    res = analyse(path=sp.data_files(data_dir)[0], recipe=recipe)
    k = res.trial(sp.trial)
    t_hat, vx, vz = k.rescaled_velocity(recipe.scales())
    marks = np.arange(k.t[0], k.t[-1] + 1e-12, TRIAL_MARK_S)
    return TrialTrack(sp.trial, np.asarray(t_hat), np.asarray(vx), np.asarray(vz), marks - k.t[0],
                      np.interp(marks, k.t, vx), np.interp(marks, k.t, vz))


@dataclass
class VelocityPolarDiagram:
    """A velocity polar diagram (rescaled velocities; angles in rad), made by :func:`velocity_polar_diagram`.

    Parameters
    ----------
    species : str
        Display name.
    pitch : float
        Pitch angle (rad).
    box : tuple
        (vx_min, vx_max, vz_min, vz_max).
    paths : Paths
        The trajectories (:class:`glidecore.trajectories.Paths`), one per launch.
    equilibria : list of Equilibrium
        Every equilibrium at this pitch, in or out of the box.
    saddles : list of SaddleManifolds
        Stable and unstable branches and the approximation of each saddle.
    slow : list of ManifoldBranch
        Slow directions of the stable nodes (with the saddles' unstable branches: the terminal velocity
        manifold).
    nullclines : dict
        {'vx': [(m, 2) arrays], 'vz': [...]}: the curves where vx' = 0 and vz' = 0 (eq 2.5, eq 2.6),
        rescaled velocities.
    low_acceleration : list
        Polygons (lists of rings) of |a| < threshold.
    out_of_data : list
        The wedge outside the data range (zero or one polygon).
    threshold : float
        Of the low-acceleration region (units of g).
    orbits : list
        Periodic orbits at this pitch: (PeriodicOrbit, vx, vz) each.
    trial : TrialTrack or None
        The filmed trial's velocity trajectory (rescaled) of a one-trial kinematic species.
    box_source : str
        Where the box comes from: 'paper' (the paper's box holds every equilibrium), 'grown' (grown from
        it to hold them: :func:`box_containing`) or 'given' (passed in).
    """

    species: str
    pitch: float
    box: tuple
    paths: object
    equilibria: list[Equilibrium]
    saddles: list[SaddleManifolds]
    slow: list
    nullclines: dict
    low_acceleration: list
    out_of_data: list
    threshold: float
    orbits: list = field(default_factory=list)
    trial: TrialTrack | None = None
    box_source: str = "given"

    @property
    def box_reason(self) -> str:
        """Why the diagram has its box, in words (:func:`box_reason`)."""
        return box_reason(self.box, self.equilibria, self.box_source)

    def _repr_html_(self) -> str:
        """Tables of the box, the equilibria and the periodic orbits with units (what Jupyter shows)."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        about = key_value_table([("species", self.species, ""), ("pitch", np.rad2deg(self.pitch), "deg"),
                                 ("box vx", self.box[:2], "rescaled"), ("box vz", self.box[2:], "rescaled"),
                                 ("box", self.box_source, ""), ("trajectories", len(self.paths.status), ""),
                                 ("saddles with manifolds", len(self.saddles), ""),
                                 ("low-acceleration threshold", self.threshold, "g")])
        eqs = html_table([("type", ""), ("glide angle", "deg"), ("vx", "rescaled"), ("vz", "rescaled"),
                          ("in the box", "")],
                         [(e.type, np.rad2deg(e.gamma), e.vx, e.vz, self.contains(e.vx, e.vz))
                          for e in self.equilibria], caption=f"{len(self.equilibria)} equilibri"
                         + ("um" if len(self.equilibria) == 1 else "a"))
        parts = [about, eqs]
        if self.orbits:
            parts.append(html_table([("stability", ""), ("period", "rescaled time"), ("glide angle min", "deg"),
                                     ("glide angle max", "deg")],
                                    [("stable" if o.stable else "unstable", o.period, np.rad2deg(o.gamma_min),
                                      np.rad2deg(o.gamma_max)) for o, _, _ in self.orbits],
                                    caption=f"{len(self.orbits)} periodic orbit(s)"))
        return repr_block(f"Velocity polar diagram of {self.species} at pitch {np.rad2deg(self.pitch):g} deg",
                          *parts, notes=[self.box_reason])

    def approximations(self, extent: float = 0.15, n: int = 61) -> list[dict]:
        """2nd- and 3rd-order approximations of each saddle's unstable manifold (SI 6.4) as (vx, vz) curves
        over manifold coordinates |x| <= ``extent`` (the unit eigen-coordinate along the manifold)."""
        xs = np.linspace(-extent, extent, n)
        out = []
        for sm in self.saddles:
            ap = sm.approximation
            out.append({"order2": np.vstack(ap.cartesian(xs, 2)), "order3": np.vstack(ap.cartesian(xs, 3))})
        return out

    def as_dict(self, max_gap: float = 0.01) -> dict:
        """JSON-ready (``glide vpd --json``); trajectories as drawn points at most ``max_gap`` apart, their
        ends exact. Keys: pitch_deg, species, box, box_source, box_reason, threshold, equilibria (each with
        in_box), trajectories, trajectory_ends, manifolds, terminal, nullclines, low_acceleration,
        out_of_data, orbit, trial."""
        def pts(a):
            return np.asarray(a).T.tolist() if np.ndim(a) == 2 and np.shape(a)[0] == 2 else np.asarray(a).tolist()

        trajectories, ends = [], []
        for k in range(len(self.paths)):
            _, vx, vz = self.paths.drawn(k, max_gap=max_gap)
            trajectories.append(np.column_stack([vx, vz]).tolist())
            ends.append({"status": str(self.paths.status[k]), "t": float(self.paths.t[k][-1])})
        manifolds = []
        for sm, ap in zip(self.saddles, self.approximations()):
            manifolds.append({"saddle": sm.saddle.as_dict(), "a": sm.approximation.a, "b": sm.approximation.b,
                              "stable": [np.column_stack([b.vx, b.vz]).tolist() for b in sm.stable],
                              "unstable": [np.column_stack([b.vx, b.vz]).tolist() for b in sm.unstable],
                              "approx2": pts(ap["order2"]), "approx3": pts(ap["order3"])})
        terminal = [np.column_stack([b.vx, b.vz]).tolist() for sm in self.saddles for b in sm.unstable]
        terminal += [np.column_stack([b.vx, b.vz]).tolist() for b in self.slow]
        return {
            "species": self.species, "pitch_deg": math.degrees(self.pitch), "box": list(self.box),
            "box_source": self.box_source, "box_reason": self.box_reason, "threshold": self.threshold,
            "equilibria": [dict(e.as_dict(), in_box=bool(self.contains(e.vx, e.vz))) for e in self.equilibria],
            "trajectories": trajectories, "trajectory_ends": ends, "manifolds": manifolds, "terminal": terminal,
            "nullclines": {k: [line.tolist() for line in v] for k, v in self.nullclines.items()},
            "low_acceleration": [[ring.tolist() for ring in poly] for poly in self.low_acceleration],
            "out_of_data": [ring.tolist() for poly in self.out_of_data for ring in poly],
            "orbit": [dict(o.as_dict(), vx=vx.tolist(), vz=vz.tolist()) for o, vx, vz in self.orbits],
            "trial": self.trial.as_dict() if self.trial is not None else None,
        }

    def contains(self, vx, vz):
        """Whether (vx, vz) lies in the diagram's box (edges included)."""
        x0, x1, z0, z1 = self.box
        return (np.asarray(vx) >= x0) & (np.asarray(vx) <= x1) & (np.asarray(vz) >= z0) & (np.asarray(vz) <= z1)

    def in_low_acceleration(self, vx, vz):
        """Whether points lie in the low-acceleration polygons."""
        return inside(self.low_acceleration, vx, vz)


def velocity_polar_diagram(species, pitch: float, box=None, n_edge: int = 20, n_takeoff=(5, 3),
                           t_max: float = 30.0, threshold: float = LOW_ACCELERATION, grid: int = 301,
                           orbits: bool = True, trial: bool = True, data_dir=None,
                           progress=None) -> VelocityPolarDiagram:
    """The velocity polar diagram of ``species`` at pitch ``pitch`` (rad): paper figures 1g, 5, 7c-e.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves (with ``data_dir``).
    pitch : float
        Pitch angle (rad), within +-90 deg.
    box : tuple or None
        (vx_min, vx_max, vz_min, vz_max), rescaled velocities. None (the default): the paper's box
        :data:`BOX`, vx in [0, 1.25], vz in [-1.25, 0], where it holds every equilibrium at this pitch
        (then the diagram is exactly the paper's), else the smallest box grown from it that holds them
        (:func:`box_containing`: 10 % beyond the farthest, rounded to 0.25). A box given is used as it is,
        also when it leaves equilibria out (they are listed with ``in_box`` false in ``as_dict``).
    n_edge, n_takeoff : int, (int, int)
        Launches per side of the box, and the grid of the take-off region (:func:`launch_velocities`).
        Launches outside the data range are left out (SI section 5).
    t_max : float
        Integration time (rescaled; 30 as in the paper).
    threshold : float
        Of the low-acceleration region (units of g; 0.1 as in the paper).
    grid : int
        Points per side of the grid for nullclines and regions.
    orbits, trial : bool
        Compute the periodic orbits at this pitch (species with Hopf points; the branches are continued
        from every Hopf point once per process, which can take tens of seconds), and the filmed trial's
        velocity trajectory (one-trial kinematic species).
    data_dir : path-like, optional
        The data folder of the species' files.
    progress : callable or None
        Called as ``progress(stage, done, total)`` before each stage of :data:`STAGES` (``done`` stages
        finished of ``total``) and once at the end with ``stage`` None and ``done == total``; for a
        progress bar (``glide vpd``). The periodic-orbit stage names the Hopf points it continues from.

    Returns
    -------
    VelocityPolarDiagram
        The trajectories (integrated by DOP853 on eq 2.5-2.6), equilibria, saddle manifolds, slow
        directions, nullclines, low-acceleration and out-of-data regions, orbits and trial.

    Raises
    ------
    ParameterError
        A non-positive ``threshold``, a pitch beyond +-90 deg, a malformed box.
    """
    from ..species import species_name
    from .bifurcation import critical_points
    from .orbits import orbit_curve, orbits_at

    def stage(k, text=None):
        if progress is not None:
            progress(text or (STAGES[k] if k < len(STAGES) else None), k, len(STAGES))

    pitch = check_pitch(pitch)
    source = "given"
    if box is not None:
        box = check_box(box)
    if not (math.isfinite(threshold) and threshold > 0):
        raise ParameterError(f"threshold must be a positive acceleration (units of g), got {threshold}")
    system = system_of(species, data_dir)
    stage(0)
    eqs = equilibria(system, pitch)
    if box is None:
        box = box_containing([e.vx for e in eqs], [e.vz for e in eqs])
        source = "paper" if box == BOX else "grown"
    vx0, vz0 = launch_velocities(box, n_edge, n_takeoff=n_takeoff)
    stage(1)
    ok = system.range_margin(vx0, vz0, pitch) >= 0
    paths = integrate_paths(system, vx0[ok], vz0[ok], pitch, t_max=t_max, box=box)
    stage(2)
    saddles = saddle_manifolds(system, pitch, box=box)
    slow = slow_directions(system, pitch)
    stage(3)
    field = acceleration_field(system, pitch, box, grid)  # one grid for both
    lines = nullclines(system, pitch, box, grid, field=field)
    regions = low_acceleration(system, pitch, box, threshold, grid, field=field)
    wedge = out_of_data(system, pitch, box)
    found = []
    hopf = critical_points(system).hopf if orbits else []
    stage(4, f"{STAGES[4]} (branches from {len(hopf)} Hopf point{'' if len(hopf) == 1 else 's'})" if hopf
          else None)
    if hopf:
        found = [(o, *orbit_curve(system, o)) for o in orbits_at(system, pitch)]
    stage(5)
    track = trial_track(species, data_dir) if trial else None
    stage(6)
    return VelocityPolarDiagram(
        species_name(species) or system.coefficients.name, pitch, box, paths, eqs, saddles, slow, lines, regions, wedge,
        threshold, found, track, source)
