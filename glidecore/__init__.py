"""glidecore: non-equilibrium glide dynamics of animal gliders (Yeaton, Socha & Ross 2017).

The public API of every layer, from the bottom up:

* io and errors: :func:`resolve_data_dir`, the exception classes; :func:`read_polar`, :func:`read_polar_family`,
  :class:`SolverPolar` (solvers' polars: XFOIL, XFLR5, NeuralFoil);
* aero: :class:`CoefficientModel`, :class:`SplineCoefficients`, :class:`ConstantCoefficients`, :class:`Recipe`,
  :class:`FiniteWing`;
* species: :func:`get_species`, :func:`species_ids`, :func:`load_species_file`, :func:`coefficients_of`,
  :func:`system_of`,
  :class:`Species`, :class:`Scales`;
* system: :class:`GlideSystem` and the equations of motion; :func:`simulate`, :func:`integrate_many`;
  :class:`Stop`, why an integration ended (the integration layer: :mod:`glidecore.integrate`);
* analysis: :func:`equilibria`, :func:`branch`, :func:`critical_points`, :func:`continue_orbits`,
  :func:`saddle_manifolds`, :func:`basins`, :func:`verify_linearization` (each accepts a species id, a
  Species or a coefficient model).

Angles are radians throughout; velocities and times are rescaled unless a function says otherwise.
"""

__version__ = "0.2.0"

import importlib

#: public name -> module that defines it (imported on first use, so ``import glidecore`` and the ``glide``
#: command stay quick: python-control and the analyses load only when asked for)
_EXPORTS = {
    # io, errors
    "resolve_data_dir": "io.datadir", "DataDirectoryError": "errors", "DataFileError": "errors",
    "GlideError": "errors", "OutOfRangeError": "errors", "OutputError": "errors", "ParameterError": "errors",
    "UnknownSpeciesError": "errors",
    "read_polar": "io.polars", "read_polar_family": "io.polars", "SolverPolar": "io.polars",
    # aero, species
    "CoefficientModel": "aero.coefficients", "ConstantCoefficients": "aero.coefficients",
    "SplineCoefficients": "aero.coefficients", "Recipe": "aero.fitting", "FiniteWing": "aero.wing",
    "PhysicalDefaults": "species",
    "Species": "species", "Scales": "scaling", "coefficients_of": "species", "system_of": "species",
    "get_species": "species",
    "load_species_file": "species", "species_ids": "species",
    # system
    "GlideSystem": "runtime.system", "acceleration_magnitude": "runtime.system", "angle_of_attack": "runtime.system",
    "cartesian_rhs": "runtime.system", "glide_angle": "runtime.system", "polar_rhs": "runtime.system", "to_cartesian": "runtime.system",
    "to_polar": "runtime.system", "GlideResult": "simulation", "simulate": "simulation", "Ensemble": "trajectories",
    "integrate_many": "trajectories", "Paths": "trajectories", "integrate_paths": "trajectories",
    "Stop": "integrate",
    # analysis
    **{name: "analysis" for name in (
        "Basins", "BifurcationDiagram", "Equilibrium", "EquilibriumBranch", "HopfPoint", "LinearizationCheck",
        "OrbitBranch", "PeriodicOrbit", "SaddleManifolds", "basins", "branch", "continue_orbits",
        "critical_points", "equilibria", "saddle_manifolds", "slow_directions", "verify_linearization",
        "EquilibriumTable", "equilibria_at_pitches", "VelocityPolarDiagram", "velocity_polar_diagram",
        "orbits_at")},
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'glidecore' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
