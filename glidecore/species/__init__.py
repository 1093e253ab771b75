"""The species layer: which data, which recipe, which physical size.

* :mod:`.species` -- :class:`Species` and :class:`PhysicalDefaults` (plain data that builds its model);
* :mod:`.registry` -- the built-ins of ``builtin.toml``, lookup, and the resolvers :func:`system_of` and
  :func:`coefficients_of`;
* :mod:`.files` -- species tables (TOML) and users' species files.
"""

from .files import load_species_file, species_from_table
from .registry import (REGISTRY, SELECTED_TRIALS, coefficients_of, get_species, species_ids, species_name,
                       system_of)
from .species import DATA_KINDS, PhysicalDefaults, Species, TableRow

__all__ = ["load_species_file", "species_from_table", "REGISTRY", "SELECTED_TRIALS", "coefficients_of",
           "get_species", "species_ids", "species_name", "system_of", "DATA_KINDS", "PhysicalDefaults", "Species", "TableRow"]
