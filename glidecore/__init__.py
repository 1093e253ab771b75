"""glidecore: non-equilibrium glide dynamics of animal gliders (Yeaton, Socha & Ross 2017)."""

from .coefficients import CoefficientModel, ConstantCoefficients, SplineCoefficients
from .datadir import resolve_data_dir
from .errors import (DataDirectoryError, DataFileError, GlideError, OutOfRangeError, ParameterError,
                     UnknownSpeciesError)
from .model import acceleration_magnitude, angle_of_attack, cartesian_rhs, glide_angle, polar_rhs
from .scaling import Scales
from .simulate import GlideResult, simulate
from .species import Species, get_species, load_species_file, species_ids

__all__ = [
    "CoefficientModel", "ConstantCoefficients", "SplineCoefficients", "resolve_data_dir",
    "DataDirectoryError", "DataFileError", "GlideError", "OutOfRangeError", "ParameterError",
    "UnknownSpeciesError", "acceleration_magnitude", "angle_of_attack", "cartesian_rhs", "glide_angle",
    "polar_rhs", "Scales", "GlideResult", "simulate", "Species", "get_species", "load_species_file",
    "species_ids",
]
