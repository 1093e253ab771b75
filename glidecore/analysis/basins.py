"""Basins of the stable equilibria among launch velocities (paper section 4: take-off and the ballistic phase).

Each launch velocity (rescaled) is integrated at fixed pitch (all together,
:func:`glidecore.trajectories.integrate_many`) until it comes within
``capture`` of a stable equilibrium, its angle of attack leaves the data range
(it stalls or dives out of the measured curves: counted as *falls*), or
``t_max`` passes (*undecided*: e.g. circling on a stable periodic orbit or
still slowly converging). Launches whose angle of attack is already outside
the data range are counted apart (*outside at launch*): the model says
nothing about them.

The default launch set is the paper's typical take-off region: small
horizontal speed and near-zero vertical speed, vx in [0.1, 1.2] and vz in
[-0.3, 0.1] (rescaled), 24 x 9 velocities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import finite
from ..errors import ParameterError
from ..species import system_of
from ..trajectories import MAX_TRAJECTORIES, integrate_many
from .equilibria import Equilibrium, equilibria

DEFAULT_VX = (0.1, 1.2, 24)
DEFAULT_VZ = (-0.3, 0.1, 9)


@dataclass
class Basins:
    """Result of :func:`basins`: launch grid, outcome per launch, and fractions.

    Parameters
    ----------
    pitch : float
        Pitch angle theta (rad).
    vx0, vz0 : ndarray
        The launch velocities (rescaled, 1-d).
    outcome : ndarray of int
        Per launch: the index into ``attractors`` of the equilibrium it reached, -1 fell (left the data
        range), -2 undecided at t_max, -3 outside the data range at launch.
    attractors : list of Equilibrium
        The stable equilibria at this pitch.
    t_max : float
        Integration time (rescaled).
    """

    pitch: float
    vx0: np.ndarray
    vz0: np.ndarray
    outcome: np.ndarray
    attractors: list[Equilibrium]
    t_max: float

    def fractions(self) -> dict:
        n = self.outcome.size
        out = {f"equilibrium_{k}": float(np.mean(self.outcome == k)) for k in range(len(self.attractors))}
        out["fell"] = float(np.sum(self.outcome == -1) / n)
        out["undecided"] = float(np.sum(self.outcome == -2) / n)
        out["outside_at_launch"] = float(np.sum(self.outcome == -3) / n)
        return out

    def as_dict(self) -> dict:
        """JSON-ready (``glide basins --json``): angles in degrees, velocities rescaled."""
        fr = self.fractions()
        return {
            "pitch_deg": float(np.rad2deg(self.pitch)), "t_max": self.t_max, "n_launches": int(self.outcome.size),
            "attractors": [dict(e.as_dict(), index=k, fraction=fr[f"equilibrium_{k}"])
                           for k, e in enumerate(self.attractors)],
            "fell_fraction": fr["fell"], "undecided_fraction": fr["undecided"],
            "outside_at_launch_fraction": fr["outside_at_launch"],
            "launches": [{"vx": float(x), "vz": float(z), "outcome": int(o)}
                         for x, z, o in zip(self.vx0, self.vz0, self.outcome)],
        }

    def _repr_html_(self) -> str:
        """A table of the outcomes and their fractions with units (what Jupyter shows)."""
        from ..io.html_repr import html_table, repr_block

        fr, n = self.fractions(), int(self.outcome.size)
        rows = [(e.type, np.rad2deg(e.gamma), int(np.sum(self.outcome == k)),
                 100 * fr[f"equilibrium_{k}"]) for k, e in enumerate(self.attractors)]
        rows += [(what, None, int(np.sum(self.outcome == code)), 100 * fr[key])
                 for what, code, key in (("fell (left the data range)", -1, "fell"),
                                         ("undecided at t_max", -2, "undecided"),
                                         ("outside the data range at launch", -3, "outside_at_launch"))]
        table = html_table([("outcome", ""), ("glide angle", "deg"), ("launches", ""), ("fraction", "%")], rows,
                           caption=f"{n} launches, t_max {self.t_max:g} (rescaled time)")
        return repr_block(f"Basins at pitch {np.rad2deg(self.pitch):g} deg", table)


def launch_grid(vx=DEFAULT_VX, vz=DEFAULT_VZ):
    """Launch velocities on a grid: ``vx`` and ``vz`` as (start, stop, count); returns flat arrays."""
    for name, (a, b, n) in (("vx", vx), ("vz", vz)):
        if not (np.isfinite(a) and np.isfinite(b) and np.isfinite(n)) or int(n) != n or n < 1:
            raise ParameterError(f"launch grid {name} = ({a:g}, {b:g}, {n:g}) needs finite start and stop and a "
                                 "whole count >= 1")
    if int(vx[2]) * int(vz[2]) > MAX_TRAJECTORIES:
        raise ParameterError(f"a launch grid of {int(vx[2])} x {int(vz[2])} velocities exceeds the limit of "
                             f"{MAX_TRAJECTORIES} launches: use fewer points")
    from ..io.limits import announce

    # about 2 ms per launch here (900 launches of t_max 60 in 2 s): the estimate is shown beyond a minute
    announce("launches of the basin grid", int(vx[2]) * int(vz[2]), 2e-3, bytes_each=64.0)
    gx, gz = np.meshgrid(np.linspace(*vx[:2], int(vx[2])), np.linspace(*vz[:2], int(vz[2])))
    return gx.ravel(), gz.ravel()


def basins(species, pitch: float, vx0=None, vz0=None, t_max: float = 60.0, dt: float = 0.01,
           capture: float = 1e-4, progress: bool = False) -> Basins:
    """Which launch velocities end in which stable equilibrium at pitch ``pitch`` (rad), and which fall.

    ``species`` is a glide system, or a species id, Species or coefficient model; the launches default to the typical
    take-off region (:data:`DEFAULT_VX`, :data:`DEFAULT_VZ`). Memory stays bounded for any grid (the
    launches are integrated in chunks); more than
    :data:`glidecore.trajectories.MAX_TRAJECTORIES` launches are refused. Each launch is integrated by
    fixed-step RK4 on eq 2.5-2.6 (:func:`~glidecore.integrate_many`) until it comes within ``capture`` of a
    stable equilibrium or leaves the data range.

    Parameters
    ----------
    species : str, Species, CoefficientModel or GlideSystem
        What :func:`~glidecore.system_of` resolves.
    pitch : float
        Pitch angle theta in radians.
    vx0, vz0 : array_like, optional
        Launch velocities (rescaled); default the grid of :func:`launch_grid`.
    t_max : float
        Integration time (rescaled).
    dt : float
        RK4 step (rescaled time).
    capture : float
        Distance (rescaled velocity) from a stable equilibrium at which a launch counts as reaching it.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    Basins
        The outcome of every launch and the attractors.

    Raises
    ------
    ParameterError
        A pitch that is not finite or beyond +-90 deg, bad launches, too many launches.
    """
    pitch = float(finite("pitch", pitch))
    return basins_at_pitches(species, [pitch], vx0, vz0, t_max, dt, capture, progress)[0]


def basins_at_pitches(species, pitches, vx0=None, vz0=None, t_max: float = 60.0, dt: float = 0.01,
                      capture: float = 1e-4, progress: bool = False) -> list[Basins]:
    """:func:`basins` at every pitch of ``pitches`` (rad), all launches of all pitches integrated together.

    The same launches at each pitch; the result at each pitch is bit-identical to ``basins`` there (the
    integration is the same arithmetic, only batched). Returns one :class:`Basins` per pitch.
    """
    system = system_of(species)
    pitches = [float(finite("pitch", p)) for p in np.ravel(pitches)]
    if vx0 is None or vz0 is None:
        vx0, vz0 = launch_grid()
    vx0, vz0 = np.asarray(vx0, float).ravel(), np.asarray(vz0, float).ravel()
    if vx0.size * len(pitches) > MAX_TRAJECTORIES:
        raise ParameterError(f"{vx0.size} launches at {len(pitches)} pitches exceed the limit of "
                             f"{MAX_TRAJECTORIES} trajectories: use fewer launches or pitches")
    atts = [[e for e in equilibria(system, p) if e.type.startswith("stable")] for p in pitches]
    k = max([len(a) for a in atts] + [0])
    m = vx0.size
    tg = np.full((len(pitches) * m, k, 2), np.nan)
    for j, att in enumerate(atts):
        for q, e in enumerate(att):
            tg[j * m:(j + 1) * m, q] = (e.vx, e.vz)
    ens = integrate_many(system, np.tile(vx0, len(pitches)), np.tile(vz0, len(pitches)),
                         np.repeat(pitches, m), t_max=t_max, dt=dt, targets=tg, capture=capture, n_out=2,
                         progress=progress)
    outcome = np.where(ens.status == "captured", ens.target, np.where(ens.status == "alpha_range", -1, -2))
    outcome[(ens.status == "alpha_range") & (ens.stop_time == 0)] = -3
    outcome = outcome.astype(int)
    return [Basins(p, vx0, vz0, outcome[j * m:(j + 1) * m].copy(), att, t_max)
            for j, (p, att) in enumerate(zip(pitches, atts))]
