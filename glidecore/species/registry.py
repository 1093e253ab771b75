"""The registry of species: the built-ins read from ``builtin.toml``, lookup by id or file, and one resolver.

Every analysis accepts a species id, a path to a species file, a
:class:`Species`, a coefficient model or a glide system; :func:`system_of`
turns any of them into the one rescaled :class:`~glidecore.runtime.system.GlideSystem`
of its coefficient model, and :func:`coefficients_of` into the coefficient
model.
"""

from __future__ import annotations

import difflib
import os
import tomllib
from dataclasses import replace
from importlib import resources

from ..aero.coefficients import CoefficientModel
from ..errors import ParameterError, UnknownSpeciesError
from ..runtime.system import GlideSystem
from .files import load_species_file, species_from_table
from .species import Species

BUILTIN_FILE = "builtin.toml"


def _load_builtins() -> dict[str, Species]:
    src = resources.files("glidecore.species") / BUILTIN_FILE
    table = tomllib.loads(src.read_text(encoding="utf-8"))
    out: dict[str, Species] = {}

    def add(sp: Species):
        if sp.id in out:
            raise ParameterError(f"{BUILTIN_FILE}: species id {sp.id!r} appears twice")
        out[sp.id] = sp

    for entry in table["species"]:
        entry = dict(entry)
        trials = entry.pop("trial_species", ())
        sp = species_from_table(entry, BUILTIN_FILE, None)
        add(sp)
        for n in trials:  # one species per filmed trial, with that trial's curves alone
            add(replace(sp, id=f"squirrel_trial_{n:02d}", name=f"Flying squirrel, trial {n}", trial=int(n),
                        note=f"spline of glide-angle bin means of trial {n} alone, pitch 0", _models={}))
    return out


REGISTRY: dict[str, Species] = _load_builtins()
#: trials kept by the recipe's start/end selection (data README); the tests check the selection gives these
SELECTED_TRIALS = tuple(sp.trial for sp in REGISTRY.values() if sp.trial is not None)


def species_ids() -> list[str]:
    """The registered species ids, in the order of ``builtin.toml``.

    Returns
    -------
    list of str
        The built-in species and one ``squirrel_trial_NN`` per selected filmed trial.
    """
    return list(REGISTRY)


def _looks_like_path(name: str) -> bool:
    return name.endswith((".csv", ".toml", ".pol", ".txt", ".dat")) or os.sep in name or os.path.lexists(name)


def get_species(name) -> Species:
    """Look up a species by id, or load it from a ``.csv`` / ``.toml`` path or a solver's polar (XFOIL, XFLR5).

    Parameters
    ----------
    name : str, path-like or Species
        A registered id (:func:`species_ids`), a path to a species file (:func:`load_species_file`), or a
        Species, returned as it is.

    Returns
    -------
    Species
        The registered species, or the one the file describes.

    Raises
    ------
    UnknownSpeciesError
        Naming the valid ids and the closest match (also for a ``name`` that is neither text nor a path).
    DataFileError
        From :func:`load_species_file`, for a path whose file is unreadable or malformed.
    """
    if isinstance(name, Species):
        return name
    if not isinstance(name, (str, os.PathLike)):
        raise UnknownSpeciesError(f"a species is an id, a file path or a Species, got {name!r}")
    name = os.fspath(name)
    if name in REGISTRY:
        return REGISTRY[name]
    if _looks_like_path(name):
        return load_species_file(name)
    close = difflib.get_close_matches(name, list(REGISTRY), n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise UnknownSpeciesError(
        f"unknown species {name!r}: valid ids are {', '.join(REGISTRY)}{hint} "
        "(or give a path to a .csv with columns alpha_deg,cl,cd, a species .toml file or an XFOIL/XFLR5 polar)"
    )


def coefficients_of(species, data_dir=None) -> CoefficientModel:
    """The coefficient model of ``species``: an id, a species file path, a :class:`Species`, a model or a
    :class:`~glidecore.runtime.system.GlideSystem` (its model).

    Parameters
    ----------
    species : str, path-like, Species, CoefficientModel or GlideSystem
        What to resolve; anything with ``clcd`` or ``derivatives`` counts as a model and is returned as it is.
    data_dir : path-like, optional
        The data folder of the species' files (:func:`~glidecore.resolve_data_dir`).

    Returns
    -------
    CoefficientModel
        CL(alpha), CD(alpha) with alpha in radians (built once per species and kept).

    Raises
    ------
    UnknownSpeciesError
        An unknown id (see :func:`get_species`).
    DataDirectoryError, DataFileError
        A missing data folder, or a data file that is missing or malformed.
    """
    if isinstance(species, GlideSystem):
        return species.coefficients
    if isinstance(species, CoefficientModel) or _duck_model(species):
        return species
    return get_species(species).coefficients(data_dir)


def _duck_model(x) -> bool:
    """Anything that evaluates CL and CD as a model does (``clcd`` or ``derivatives``), such as the FMUs'
    tables or a design's jet of derivatives, counts as a coefficient model."""
    return not isinstance(x, (str, os.PathLike, Species)) and (hasattr(x, "derivatives") or hasattr(x, "clcd"))


#: the attribute under which a coefficient model keeps its one rescaled system
_SYSTEM_ATTRIBUTE = "_glide_system"


def system_of(species, data_dir=None) -> GlideSystem:
    """The rescaled glide system (eq 2.5-2.6) of ``species``: whatever :func:`coefficients_of` accepts.

    One system per coefficient model: the model keeps it, so that the results an analysis keeps on the
    system (:meth:`~glidecore.runtime.system.GlideSystem.memo`: the branch's intervals, the critical
    points, the orbit branches) are shared by every analysis of that model and go with the model when
    it is garbage. A rescaled system is returned as it is; a physical one gives its model's rescaled
    system (the analyses are in rescaled units).

    Parameters
    ----------
    species : str, path-like, Species, CoefficientModel or GlideSystem
        What to resolve (see :func:`coefficients_of`).
    data_dir : path-like, optional
        The data folder of the species' files.

    Returns
    -------
    GlideSystem
        The rescaled system (``units == 'rescaled'``) of the species' coefficient model.

    Raises
    ------
    UnknownSpeciesError, DataDirectoryError, DataFileError
        As :func:`coefficients_of`.
    """
    if isinstance(species, GlideSystem) and species.units == "rescaled":
        return species
    model = coefficients_of(species, data_dir)
    system = getattr(model, _SYSTEM_ATTRIBUTE, None)
    if isinstance(system, GlideSystem) and system.coefficients is model:
        return system
    system = GlideSystem(model)
    try:
        object.__setattr__(model, _SYSTEM_ATTRIBUTE, system)
    except (AttributeError, TypeError):  # a model that takes no attributes (slots): a system per call
        pass
    return system


def species_name(species) -> str:
    """A display name for whatever :func:`coefficients_of` accepts."""
    if isinstance(species, GlideSystem):
        return species_name(species.coefficients)
    if isinstance(species, CoefficientModel):
        return species.name
    if isinstance(species, Species):
        return species.id
    return os.fspath(species) if isinstance(species, (str, os.PathLike)) else ""
