"""The analysis layer: what the equations of motion imply, computed from the glide system.

* :mod:`.equilibria` -- the exact equilibrium branch, stability types (eq 2.9-2.12), equilibria at a pitch;
* :mod:`.bifurcation` -- folds, Hopf points and edges of the pitch bifurcation diagram;
* :mod:`.taylor`, :mod:`.hopf` -- the Taylor expansion about an equilibrium, first Lyapunov coefficient;
* :mod:`.orbits` -- periodic orbits by shooting and continuation from Hopf points;
* :mod:`.manifolds` -- saddle manifolds, terminal velocity manifolds and their approximations;
* :mod:`.basins` -- which launch velocities reach which stable glide;
* :mod:`.linearize` -- the python-control check of the eigenvalue formulas.

Every public function accepts a species id, a Species or a coefficient model.
"""

import importlib

# Eager imports: several names (basins, equilibria) are also submodule names, and a submodule import would
# overwrite a lazily bound function. Only the python-control check is lazy (control takes 0.7 s to import).
from .basins import Basins, basins, launch_grid
from .bifurcation import BifurcationDiagram, Edge, Fold, critical_points
from .equilibria import (Equilibrium, EquilibriumBranch, EquilibriumTable, branch, equilibria, equilibria_at_pitches,
                         equilibrium_at, stability)
from .hopf import HopfPoint, hopf_point
from .manifolds import (ManifoldApproximation, ManifoldBranch, SaddleManifolds, approximate_manifold,
                        saddle_manifolds, slow_directions)
from .orbits import OrbitBranch, PeriodicOrbit, continue_orbits, orbits_at, shoot
from .vpd import VelocityPolarDiagram, velocity_polar_diagram

_LAZY = {"LinearizationCheck": "linearize", "glide_iosys": "linearize", "verify_linearization": "linearize"}

__all__ = ["Basins", "basins", "launch_grid", "BifurcationDiagram", "Edge", "Fold", "critical_points",
           "Equilibrium", "EquilibriumBranch", "EquilibriumTable", "branch", "equilibria", "equilibria_at_pitches",
           "equilibrium_at", "stability", "VelocityPolarDiagram", "velocity_polar_diagram", "orbits_at",
           "HopfPoint", "hopf_point", "ManifoldApproximation", "ManifoldBranch", "SaddleManifolds",
           "approximate_manifold", "saddle_manifolds", "slow_directions", "OrbitBranch", "PeriodicOrbit",
           "continue_orbits", "shoot", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'glidecore.analysis' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
