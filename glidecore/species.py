"""The species registry: which data, which recipe, which physical sizes.

Built-in ids: ``squirrel``, ``snake``, ``chukar``, ``sugar_glider``,
``dragonfly``, ``flying_fish``, ``constant``. Users define their own species
without editing the package, from a CSV with header ``alpha_deg,cl,cd`` or a
TOML file (see :func:`load_species_file`); anywhere a species id is accepted,
a path to such a file is accepted too.
"""

from __future__ import annotations

import difflib
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .coefficients import CoefficientModel, ConstantCoefficients
from .datadir import resolve_data_dir
from .errors import DataFileError, ParameterError, UnknownSpeciesError
from .fitting import Recipe, build_model
from .scaling import RHO_AIR, Scales
from .sizes import SizeRecord, read_sizes


@dataclass(frozen=True)
class PhysicalDefaults:
    """Physical size of a glider. SI units: kg, m, m^2, N/m^2; epsilon dimensionless."""

    epsilon: float
    chord: float
    mass: float | None = None
    area: float | None = None
    wing_loading: float | None = None
    source: str = ""

    def scales(self) -> Scales:
        """The unit conversions these sizes imply."""
        return Scales(self.epsilon, self.chord)

    @classmethod
    def from_record(cls, rec: SizeRecord) -> "PhysicalDefaults":
        if rec.epsilon is None or rec.chord_cm is None:
            raise ParameterError(f"epsilon.csv row {rec.row} ({rec.common_name}) lacks epsilon or chord")
        return cls(
            epsilon=rec.epsilon,
            chord=rec.chord_cm / 100.0,
            mass=None if rec.mass_g is None else rec.mass_g / 1000.0,
            area=None if rec.area_cm2 is None else rec.area_cm2 / 1e4,
            wing_loading=rec.wing_loading,
            source=f"scaling/epsilon.csv row {rec.row}: {rec.common_name}, {rec.latin_name.strip()}, {rec.reference}"
            + (f" ({rec.notes})" if rec.notes else ""),
        )


@dataclass
class Species:
    """One glider: its data, fitting recipe and physical defaults.

    Attributes
    ----------
    id, name, latin, citation : str
    recipe : Recipe or None
        None for a species with constant coefficients.
    constant : (float, float) or None
        (CL, CD) of a constant-coefficient species.
    size_match : callable or None
        Picks this species' row of scaling/epsilon.csv.
    physical : PhysicalDefaults or None
        Sizes given directly (user species); otherwise looked up via size_match.
    """

    id: str
    name: str
    latin: str
    citation: str
    recipe: Recipe | None = None
    constant: tuple | None = None
    size_match: Callable[[SizeRecord], bool] | None = None
    physical: PhysicalDefaults | None = None
    base_dir: Path | None = None  # where relative files of a user species live
    note: str = ""
    builder: Callable | None = None  # data_dir -> CoefficientModel, for derived (kinematic) species
    files: tuple = ()  # files a builder reads, relative to the data folder
    _models: dict = field(default_factory=dict, repr=False)

    @property
    def needs_data(self) -> bool:
        return self.recipe is not None and self.base_dir is None

    def data_files(self, data_dir=None) -> list[Path]:
        """Absolute paths of the files the recipe reads."""
        if self.builder is not None:
            return [resolve_data_dir(data_dir) / f for f in self.files]
        if self.recipe is None:
            return []
        base = self.base_dir if self.base_dir is not None else resolve_data_dir(data_dir)
        return [Path(f) if Path(f).is_absolute() else base / f for f in self.recipe.files]

    def coefficients(self, data_dir=None) -> CoefficientModel:
        """The fitted coefficient model (cached per data folder)."""
        if self.constant is not None:
            key = None
        else:
            key = self.base_dir if self.base_dir is not None else resolve_data_dir(data_dir)
        if key not in self._models:
            if self.constant is not None:
                self._models[key] = ConstantCoefficients(*self.constant, name=self.name)
            elif self.builder is not None:
                self._models[key] = self.builder(Path(key))
            else:
                self._models[key] = build_model(self.recipe, Path(key), name=self.name)
        return self._models[key]

    def physical_defaults(self, data_dir=None) -> PhysicalDefaults:
        """Physical sizes of this species, or ParameterError saying what to supply."""
        if self.physical is not None:
            return self.physical
        if self.size_match is not None:
            for rec in read_sizes(resolve_data_dir(data_dir)):
                if self.size_match(rec):
                    return PhysicalDefaults.from_record(rec)
        raise ParameterError(
            f"species {self.id!r} has no physical sizes in scaling/epsilon.csv; supply them: "
            "epsilon and chord, or mass, chord and area, or wing loading and chord "
            "(CLI: --epsilon E --chord M, or --mass KG --chord M --area M2)"
        )

    def _builder_recipe(self) -> dict:
        from .kinematics import KinematicsRecipe

        r = KinematicsRecipe()
        return {"kind": "kinematic", "files": list(self.files), "degree": r.degree, "smoothing": r.smoothing,
                "window": r.window, "pitch_deg": r.pitch_deg, "bin_edges_deg": list(r.bin_edges_deg),
                "range_deg": None, "keep_deg": None, "resample_deg": None}

    def summary(self, data_dir=None) -> dict:
        """Plain-data description: sources, files, fitted ranges, physical sizes."""
        out = {"id": self.id, "name": self.name, "latin": self.latin, "citation": self.citation, "note": self.note}
        if self.constant is not None:
            out.update(kind="constant", cl=self.constant[0], cd=self.constant[1], files=[], alpha_range_deg=None)
        else:
            model = self.coefficients(data_dir)
            out.update(
                kind="spline" if self.recipe is not None else "kinematic",
                files=[str(p) for p in self.data_files(data_dir)],
                recipe=self.recipe.describe() if self.recipe is not None else self._builder_recipe(),
                alpha_range_deg=list(model.alpha_range_deg),
                n_points=[int(model.lift.alpha.size), int(model.drag.alpha.size)],
            )
        try:
            p = self.physical_defaults(data_dir)
            out["physical"] = {"epsilon": p.epsilon, "chord_m": p.chord, "mass_kg": p.mass,
                               "area_m2": p.area, "wing_loading_N_m2": p.wing_loading, "source": p.source}
        except ParameterError as exc:
            out["physical"] = None
            out["physical_missing"] = str(exc)
        return out


def _row(common: str, notes: str | None = None):
    def match(r: SizeRecord) -> bool:
        return r.common_name.strip().lower() == common and (notes is None or r.notes.strip() == notes)

    return match


REGISTRY: dict[str, Species] = {}


def register(sp: Species) -> Species:
    """Add a species to the registry (ids are unique)."""
    if sp.id in REGISTRY:
        raise ParameterError(f"species id {sp.id!r} is already registered")
    REGISTRY[sp.id] = sp
    return sp


register(Species(
    "squirrel", "Flying squirrel (airfoil)", "Glaucomys sabrinus (membrane model)",
    "Song et al. 2008, latex membrane wing 0.25 mm, wind tunnel",
    Recipe("xy", ("coefficients/Song2008/cl_025mm.csv", "coefficients/Song2008/cd_025mm.csv"),
           degree=5, smoothing=0.03, range_deg=(-20.0, 60.0)),
    size_match=_row("northern flying squirrel"),
))
register(Species(
    "snake", "Flying snake (airfoil)", "Chrysopelea paradisi",
    "Holden et al. 2014, printed cross-section, Re = 11000",
    Recipe("mat", ("coefficients/Holden2014/aero_data_mod360.mat",), degree=2, smoothing=1e-4,
           keep_deg=(-12.0, 61.0), range_deg=(-10.0, 60.0)),
    size_match=_row("flying snake (average)"),
))
register(Species(
    "chukar", "Chukar partridge, 20 d.p.h. (airfoil)", "Alectoris chukar",
    "Heers et al. 2011, juvenile wing 20 days post hatch",
    Recipe("xy", ("coefficients/Heers2011/cl_alpha_20.csv", "coefficients/Heers2011/cd_alpha_20.csv"),
           degree=3, smoothing=1e-4, range_deg=(-10.0, 80.0),
           resample_deg=tuple(float(a) for a in range(-10, 81, 10))),
    note="epsilon.csv has no chukar row: physical units need epsilon and chord from the user",
))
register(Species(
    "sugar_glider", "Sugar glider (whole animal)", "Petaurus breviceps papuanus",
    "Nachtigall 1974, taxidermically prepared animal, 10.1 m/s",
    Recipe("table", ("coefficients/Nachtigall1974/F1_polar_10.1ms.csv",), degree=3, smoothing=1e-4,
           range_deg=(-38.0, 42.0)),
    size_match=_row("sugar glider"),
))
register(Species(
    "dragonfly", "Dragonfly (whole animal)", "Calopteryx splendens",
    "Wakeling & Ellington 1997, body and wings",
    Recipe("xy", ("coefficients/Wakeling1997/wakeling1997_cl.csv", "coefficients/Wakeling1997/wakeling1997_cd.csv"),
           degree=3, smoothing=1e-4, range_deg=(-20.0, 70.0),
           resample_deg=(-20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 50.0, 70.0)),
    size_match=_row("dragonfly"),
    note="physical sizes are epsilon.csv's first dragonfly row (Sympetrum sanguine, same study)",
))
register(Species(
    "flying_fish", "Flying fish (whole animal)", "Cypselurus hiraii",
    "Park & Choi 2010, model L2",
    Recipe("xy", ("coefficients/Park2010/park2010_cl_L2.csv", "coefficients/Park2010/park2010_cd_L2.csv"),
           degree=3, smoothing=1e-4, range_deg=(-15.0, 45.0),
           resample_deg=tuple(float(a) for a in range(-15, 46, 5))),
    size_match=_row("flying fish", "L2"),
))
register(Species(
    "constant", "Constant coefficients", "-",
    "Socha et al. 2010, 'Case 6: Average' (paper SI section 3)",
    constant=(0.54, 0.29),
    size_match=_row("flying snake (average)"),
    note="CL = 0.54, CD = 0.29 are flying-snake averages, so the snake's sizes are used for physical units",
))


def _kinematic_species():
    from .kinematics import KinematicsRecipe, kinematic_squirrel_model, trial_model
    from .trials import BAHLMAN_FILE

    r = KinematicsRecipe()
    sc = r.scales()
    phys = PhysicalDefaults(sc.epsilon, r.chord, r.mass, r.area, r.mass * r.g / r.area,
                            source="kinematics recipe of the data README (average squirrel, rho = 1.204)")
    cite = "Bahlman et al. 2013, filmed glides of wild squirrels (paper SI section 4)"
    register(Species(
        "kinematic_squirrel", "Kinematic flying squirrel", "Glaucomys sabrinus", cite,
        builder=lambda d: kinematic_squirrel_model(d), files=(str(BAHLMAN_FILE),), physical=phys,
        note="spline of glide-angle bin means of the 15 selected trials, pitch 0 (paper figure 7)",
    ))
    for n in SELECTED_TRIALS:
        register(Species(
            f"squirrel_trial_{n:02d}", f"Flying squirrel, trial {n}", "Glaucomys sabrinus", cite,
            builder=lambda d, n=n: trial_model(n, d), files=(str(BAHLMAN_FILE),), physical=phys,
            note=f"spline of glide-angle bin means of trial {n} alone, pitch 0",
        ))


#: trials kept by the recipe's start/end selection (data README); the tests check the selection gives these
SELECTED_TRIALS = (8, 15, 17, 19, 22, 23, 27, 29, 33, 34, 45, 46, 50, 54, 59)
_kinematic_species()


def species_ids() -> list[str]:
    """The registered species ids."""
    return list(REGISTRY)


def _looks_like_path(name: str) -> bool:
    return name.endswith((".csv", ".toml")) or os.sep in name


def get_species(name: str) -> Species:
    """Look up a species by id, or load it from a ``.csv`` / ``.toml`` path.

    Raises
    ------
    UnknownSpeciesError
        Naming the valid ids and the closest match.
    """
    if isinstance(name, Species):
        return name
    if name in REGISTRY:
        return REGISTRY[name]
    if _looks_like_path(name):
        return load_species_file(name)
    close = difflib.get_close_matches(name, list(REGISTRY), n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise UnknownSpeciesError(
        f"unknown species {name!r}: valid ids are {', '.join(REGISTRY)}{hint} "
        "(or give a path to a .csv with columns alpha_deg,cl,cd or a species .toml file)"
    )


def _physical_from_table(path: Path, t: dict) -> PhysicalDefaults:
    def num(key):
        v = t.get(key)
        if v is None:
            return None
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            raise DataFileError(path, f"[physical] {key} must be a number, got {v!r}")
        if not v > 0 or v != v or v == float("inf"):
            raise DataFileError(path, f"[physical] {key} must be finite and positive, got {v!r}")
        return float(v)

    chord_cm = num("chord_cm")
    eps, mass_g, area_cm2, ws = num("epsilon"), num("mass_g"), num("area_cm2"), num("wing_loading")
    rho = num("rho") or RHO_AIR
    if chord_cm is None:
        raise DataFileError(path, "[physical] needs chord_cm")
    c = chord_cm / 100.0
    if eps is None:
        if mass_g is not None and area_cm2 is not None:
            eps = Scales.from_mass_area(mass_g / 1000.0, c, area_cm2 / 1e4, rho).epsilon
        elif ws is not None:
            eps = Scales.from_wing_loading(ws, c, rho).epsilon
        else:
            raise DataFileError(path, "[physical] needs epsilon, or mass_g and area_cm2, or wing_loading (N/m^2)")
    return PhysicalDefaults(eps, c, None if mass_g is None else mass_g / 1000.0,
                            None if area_cm2 is None else area_cm2 / 1e4, ws, source=str(path))


def load_species_file(path) -> Species:
    """Define a species from a file, without editing the package.

    ``*.csv``
        One table with header ``alpha_deg,cl,cd``; spline degree 3, s = 1e-4;
        valid range = the span of the data.
    ``*.toml``
        ::

            id = "my_glider"            # optional, default the file stem
            name = "My glider"
            latin = "Glaucus exemplaris"
            source = "Me et al. 2026"
            [data]
            table = "coeffs.csv"        # alpha_deg,cl,cd with header; or
            # lift = "cl.csv"  and  drag = "cd.csv"  (alpha_deg, value; no header)
            [fit]                       # all optional
            degree = 3
            smoothing = 1e-4
            range_deg = [-10, 60]
            keep_deg = [-12, 61]
            resample_deg = [-10, 0, 10, 20, 30, 40, 50, 60]
            [physical]                  # optional; chord_cm plus one of:
            chord_cm = 10.0             # epsilon | mass_g + area_cm2 | wing_loading
            epsilon = 0.02

        Relative file names are relative to the TOML file.
    """
    p = Path(path).expanduser().resolve()
    if not p.is_file():
        raise DataFileError(p, "species file does not exist")
    if p.suffix == ".csv":
        sp = Species(p.stem, p.stem, "", str(p), Recipe("table", (str(p),)), base_dir=p.parent)
        sp.coefficients()  # validate now: bad files fail at load time with the file named
        return sp
    if p.suffix != ".toml":
        raise DataFileError(p, "a species file must be a .csv (alpha_deg,cl,cd) or a .toml file")
    try:
        t = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise DataFileError(p, f"not valid TOML ({exc})") from None
    data = t.get("data")
    if not isinstance(data, dict):
        raise DataFileError(p, "missing [data] table with 'table = FILE' or 'lift = FILE' and 'drag = FILE'")
    if "table" in data:
        kind, files = "table", (str(data["table"]),)
    elif "lift" in data and "drag" in data:
        kind, files = "xy", (str(data["lift"]), str(data["drag"]))
    else:
        raise DataFileError(p, "[data] needs 'table = FILE' or both 'lift = FILE' and 'drag = FILE'")
    fit = t.get("fit", {})
    known = {"degree", "smoothing", "range_deg", "keep_deg", "resample_deg"}
    unknown = set(fit) - known
    if unknown:
        raise DataFileError(p, f"[fit] has unknown key(s) {sorted(unknown)}; known keys are {sorted(known)}")
    try:
        recipe = Recipe(
            kind, files,
            degree=fit.get("degree", 3), smoothing=float(fit.get("smoothing", 1e-4)),
            range_deg=tuple(fit["range_deg"]) if "range_deg" in fit else None,
            keep_deg=tuple(fit["keep_deg"]) if "keep_deg" in fit else None,
            resample_deg=tuple(fit["resample_deg"]) if "resample_deg" in fit else None,
        )
    except (ParameterError, TypeError, ValueError) as exc:
        raise DataFileError(p, f"[fit]: {exc}") from None
    phys = _physical_from_table(p, t["physical"]) if "physical" in t else None
    sp = Species(str(t.get("id", p.stem)), str(t.get("name", p.stem)), str(t.get("latin", "")),
                 str(t.get("source", p)), recipe, physical=phys, base_dir=p.parent)
    sp.coefficients()
    return sp
