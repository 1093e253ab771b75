"""One glider: where its coefficients come from, how they are fitted, and its physical size.

A :class:`Species` is plain data (the built-ins are listed in
``builtin.toml``; users write the same keys in their own ``.toml`` file). It
builds its coefficient model on demand, from one of four sources:

``recipe``
    data files fitted by a :class:`~glidecore.aero.fitting.Recipe` (splines);
``constant``
    constant (CL, CD);
``kinematics``
    filmed glides (:mod:`glidecore.aero.kinematics`): all selected trials
    pooled, or one trial alone (``trial``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from ..aero.coefficients import CoefficientModel, ConstantCoefficients
from ..aero.fitting import Recipe, build_model
from ..errors import DataDirectoryError, ParameterError
from ..io.datadir import relative_name, resolve_data_dir
from ..io.sizes import SizeRecord, read_sizes
from ..scaling import Scales

log = logging.getLogger(__name__)

#: what the points of a species' curves are (their error model, :class:`glidecore.analysis.evidence.PointErrors`)
POINT_KINDS = ("measured", "digitised", "computed")
#: what the curves of a species were measured on (paper table 1)
DATA_KINDS = ("airfoil", "whole animal", "kinematics", "constant", "user data")


@dataclass(frozen=True)
class PhysicalDefaults:
    """Physical size of a glider. SI units: kg, m, m^2, N/m^2; epsilon dimensionless.

    Parameters
    ----------
    epsilon : float
        The glide scaling parameter epsilon = rho c S / (2 m) = rho g c / (2 W_S) (paper section 2.2; SI
        eq 2.4), dimensionless.
    chord : float
        The chord c in m.
    mass : float or None
        Mass in kg (None: not known).
    area : float or None
        Projected surface area S in m^2 (None: not known).
    wing_loading : float or None
        W_S = m g / S in N/m^2 (None: not known).
    source : str
        Where the numbers come from (a row of scaling/epsilon.csv, a species file, a recipe).
    """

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

    def as_dict(self) -> dict:
        """JSON-ready, SI units in the key names."""
        return {"epsilon": self.epsilon, "chord_m": self.chord, "mass_kg": self.mass, "area_m2": self.area,
                "wing_loading_N_m2": self.wing_loading, "source": self.source}


@dataclass(frozen=True)
class TableRow:
    """Selects one row of ``scaling/epsilon.csv``: by common name (case-insensitive) and, if given, Notes."""

    common_name: str
    notes: str | None = None

    def matches(self, rec: SizeRecord) -> bool:
        return (rec.common_name.strip().lower() == self.common_name.strip().lower()
                and (self.notes is None or rec.notes.strip() == self.notes))


@dataclass
class Species:
    """One glider: its data, fitting recipe and physical defaults.

    Exactly one of ``recipe``, ``constant`` and ``kinematics`` is the source of its coefficients.

    Parameters
    ----------
    id, name, latin, citation : str
        The species id (as in ``glide --species``), its common and Latin names, and the source of its curves.
    kind : str
        What the curves were measured on, one of :data:`DATA_KINDS`.
    recipe : Recipe or None
        Data files and spline fit (files relative to the data folder, or to ``base_dir``).
    constant : (float, float) or None
        (CL, CD) of a constant-coefficient species.
    kinematics : str or None
        The spreadsheet of filmed glides (relative to the data folder) of a kinematic species.
    trial : int or None
        For a kinematic species: one trial alone instead of the pooled selection.
    physical : PhysicalDefaults or None
        Sizes given directly.
    size_row : TableRow or None
        Sizes from this row of scaling/epsilon.csv in the data folder.
    base_dir : Path or None
        Where the relative files of a user species live (None: the data folder).
    note : str
        Free text shown in reports.
    file : Path or None
        The species file a user species was read from (None for a built-in).
    digitisation : tuple or None
        The digitisation error of its points for the digitisation check, ``('relative', fraction)`` or
        ``('absolute', (cl_error, cd_error))`` (None: the check's default, 2 % of each point's magnitude).
    metadata : dict
        Plain data on where the points come from; a solver's polar has ``data_kind = "computed"`` (issue
        29's vocabulary). The solver's conditions (Reynolds number, Mach, Ncrit) and its gaps are read
        from the polar itself (:meth:`solver_polar`, :meth:`curves`).
    points : str or None
        What the points are, one of :data:`POINT_KINDS`: 'measured' (with standard deviations ``point_sd``),
        'digitised' (the digitisation error above) or 'computed' (a solver's polar: no noise, but
        convergence artefacts). None: the default of the source (:meth:`point_errors`).
    point_sd : tuple or None
        For measured points: (sd of CL, sd of CD), each a number for the whole curve, or ``'columns'``: the
        table's columns ``cl_sd`` and ``cd_sd``, one per point.

    Raises
    ------
    ParameterError
        Not exactly one source, an unknown ``kind`` or ``points``, or measured points without ``point_sd``.
    """

    id: str
    name: str
    latin: str
    citation: str
    kind: str = "user data"
    recipe: Recipe | None = None
    constant: tuple | None = None
    kinematics: str | None = None
    trial: int | None = None
    physical: PhysicalDefaults | None = None
    size_row: TableRow | None = None
    base_dir: Path | None = None
    note: str = ""
    file: Path | None = None
    digitisation: tuple | None = None
    metadata: dict = field(default_factory=dict, compare=False)
    points: str | None = None
    point_sd: tuple | str | None = None
    _models: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        sources = [x is not None for x in (self.recipe, self.constant, self.kinematics)]
        if sum(sources) != 1:
            raise ParameterError(f"species {self.id!r} needs exactly one of recipe, constant or kinematics")
        if self.kind not in DATA_KINDS:
            raise ParameterError(f"species {self.id!r}: kind must be one of {DATA_KINDS}, got {self.kind!r}")
        if self.points is not None and self.points not in POINT_KINDS:
            raise ParameterError(f"species {self.id!r}: points must be one of {POINT_KINDS}, got {self.points!r}")
        if self.points == "measured" and self.point_sd is None:
            raise ParameterError(f"species {self.id!r}: measured points need their standard deviations (sd)")

    def point_errors(self, data_dir=None):
        """The error model of the points (:class:`glidecore.analysis.evidence.PointErrors`): what the species
        file states; else the default of the source: a built-in's published points are digitised (the data
        README, 2 % of each point's magnitude), a kinematic species' are measured (its bootstrap), and a
        user's points are computed when they have no scatter (:func:`glidecore.aero.errormodel.is_clean`)
        and digitised otherwise."""
        from ..aero.errormodel import PointErrors, is_clean

        stated = "stated in " + (self.file.name if self.file is not None else "the species table")
        if self.points == "computed":
            return PointErrors("computed", None, stated)
        if self.points == "measured":
            if self.point_sd == "columns":
                from ..io.datafiles import read_table_csv
                from ..aero.fitting import ALPHA_NAMES

                t = read_table_csv(self.data_files(data_dir)[0], {"alpha_deg": ALPHA_NAMES, "cl_sd": ("cl_sd",),
                                                                  "cd_sd": ("cd_sd",)})
                return PointErrors("measured", (t["cl_sd"], t["cd_sd"]), stated + " (columns cl_sd, cd_sd)")
            return PointErrors("measured", tuple(self.point_sd), stated)
        if self.points == "digitised" or self.digitisation is not None:
            kind, size = self.digitisation or ("relative", 0.02)
            return PointErrors("digitised", size if kind == "relative" else tuple(size),
                               stated if self.digitisation is not None else stated + " (default error 2 %)")
        if self.kinematics is not None:
            from ..aero.fitting import noise_sigma

            m = self.coefficients(data_dir)
            sd = (noise_sigma(m.lift.alpha, m.lift.values), noise_sigma(m.drag.alpha, m.drag.values))
            return PointErrors("measured", sd, "glide-angle bin means of filmed glides: sd from their own scatter "
                                               "(the bootstrap over the trials is in the uncertainty section)")
        if self.metadata.get("data_kind") == "computed":  # a solver's polar, recognised by its header
            return PointErrors("computed", None, "a solver's polar (XFOIL, XFLR5 or a solver's CSV): no noise, "
                                                 "but convergence artefacts")
        if self.base_dir is None:
            return PointErrors("digitised", 0.02, "default for the shipped published data (digitised, data README)")
        model = self.coefficients(data_dir)
        if hasattr(model, "lift") and is_clean(model.lift) and is_clean(model.drag):
            return PointErrors("computed", None, "assumed: the points have no scatter (say points = ... in "
                                                 "[uncertainty] of a species file)")
        return PointErrors("digitised", 0.02, "assumed: the points scatter (say points = ... in [uncertainty] "
                                              "of a species file)")

    @property
    def model_kind(self) -> str:
        """How the coefficient model is built: 'spline', 'constant' or 'kinematic'."""
        return "spline" if self.recipe is not None else "constant" if self.constant is not None else "kinematic"

    def _base(self, data_dir=None) -> Path | None:
        if self.constant is not None:
            return None
        return self.base_dir if self.base_dir is not None else resolve_data_dir(data_dir)

    def data_files(self, data_dir=None) -> list[Path]:
        """Absolute paths of the files the species reads (none for constant coefficients)."""
        base = self._base(data_dir)
        if self.kinematics is not None:
            return [base / self.kinematics]
        if self.recipe is None:
            return []
        return [Path(f) if Path(f).is_absolute() else base / f for f in self.recipe.files]

    def coefficients(self, data_dir=None) -> CoefficientModel:
        """The fitted coefficient model (cached per data folder)."""
        key = self._base(data_dir)
        if key not in self._models:
            self._models[key] = self._build(key)
        return self._models[key]

    def fit_points(self, raw, data_dir=None) -> CoefficientModel:
        """The fitted coefficient model of a species with a recipe from its points held in memory (``raw``, a
        :class:`~glidecore.aero.fitting.RawCurves`: what its files hold, e.g. files a program has just written
        from these points), kept as :meth:`coefficients` keeps the model it fits from the files: the files
        are not read again."""
        if self.recipe is None:
            raise ParameterError(f"species {self.id!r} has no data files to fit: its coefficients are not points")
        from ..aero.fitting import model_from_raw

        self._models[self._base(data_dir)] = model = self._checked_fit(model_from_raw(self.recipe, raw, self.name))
        return model

    def _checked_fit(self, model):
        if self.base_dir is not None:  # a user's curves: say when the fit moves max L/D or the best glide
            from ..aero.fitquality import fit_quality

            for w in fit_quality(model).warnings:
                log.warning("species %s: %s", self.id, w)
        return model

    def _build(self, base: Path | None) -> CoefficientModel:
        if self.constant is not None:
            return ConstantCoefficients(*self.constant, name=self.name)
        if self.recipe is not None:
            return self._checked_fit(build_model(self.recipe, base, name=self.name))
        from ..aero.kinematics import kinematic_squirrel_model, trial_model

        path = base / self.kinematics
        if self.trial is None:
            return kinematic_squirrel_model(path=path)
        return trial_model(self.trial, path=path)

    def solver_polar(self, data_dir=None):
        """The :class:`~glidecore.io.polars.SolverPolar` the species is fitted to (None unless its recipe
        reads a solver's polar)."""
        if self.recipe is None or self.recipe.kind != "polar":
            return None
        from ..io.polars import polar_member

        return polar_member(self.data_files(data_dir)[0], self.recipe.reynolds)

    def curves(self, data_dir=None) -> dict:
        """Which curves are analysed, as plain data: ``analysed`` ('finite wing', 'section polar' or 'as given'),
        ``wing`` (aspect ratio, Oswald factor, stall angles, the lifting-line range and its validity sentence),
        ``gaps`` (a solver polar's non-converged stretches: the file's angles and, ``model_deg``, the angles of
        the curves analysed, across which the spline interpolates) and ``notes`` (sentences saying so)."""
        pol = self.solver_polar(data_dir)
        wing = None if self.recipe is None else self.recipe.wing
        out = {"analysed": "finite wing" if wing else "section polar" if pol is not None else "as given",
               "wing": None, "gaps": [], "notes": []}
        info = None
        if wing:
            from ..aero.fitting import read_raw, wing_curves
            from ..aero.wing import FiniteWing

            w = FiniteWing(*wing)
            raw = read_raw(self.recipe, self._base(data_dir))
            _, info = wing_curves(self.recipe, raw)
            out["wing"] = dict(w.describe(), **info, validity=w.validity(info),
                               equations="alpha = alpha_2d + CL/(pi e AR); CD = cd + CL^2/(pi e AR)")
            out["notes"].append(f"The curves analysed are a finite wing's, made from the section polar's: "
                                f"{w.validity(info)}.")
        if pol is not None:
            shift = None
            if wing:
                w = FiniteWing(*wing)
                aw = w.transform(pol.alpha_deg, pol.cl, pol.cd, pol.path)[0]
                shift = dict(zip(pol.alpha_deg.tolist(), aw.tolist()))
            for g in pol.gaps:
                lo, hi = (g.lo_deg, g.hi_deg) if shift is None else (shift[g.lo_deg], shift[g.hi_deg])
                out["gaps"].append(dict(g.as_dict(), model_deg=[lo, hi]))
                where = "" if shift is None else f" (the wing's {lo:.2f} to {hi:.2f} deg)"
                out["notes"].append(f"{pol.path.name}: {g.text()}{where}, not converged in {pol.tool}; the spline "
                                    "interpolates across it: results there are not backed by solver points.")
        return out

    def physical_defaults(self, data_dir=None) -> PhysicalDefaults:
        """Physical sizes of this species, or ParameterError saying what to supply."""
        if self.physical is not None:
            return self.physical
        if self.kinematics is not None:
            from ..aero.kinematics import KinematicsRecipe

            r = KinematicsRecipe()
            return PhysicalDefaults(r.scales().epsilon, r.chord, r.mass, r.area, r.mass * r.g / r.area,
                                    source="kinematics recipe of the data README (average squirrel, rho = 1.204)")
        if self.size_row is not None:
            folder = self.base_dir if self.base_dir is not None else resolve_data_dir(data_dir)
            for rec in read_sizes(folder):
                if self.size_row.matches(rec):
                    return PhysicalDefaults.from_record(rec)
            raise ParameterError(f"species {self.id!r}: no row of scaling/epsilon.csv has common name "
                                 f"{self.size_row.common_name!r}" + (f" and notes {self.size_row.notes!r}"
                                                                     if self.size_row.notes else ""))
        raise ParameterError(
            f"species {self.id!r} has no physical sizes in scaling/epsilon.csv; supply them: "
            "epsilon and chord, or mass, chord and area, or wing loading and chord "
            "(CLI: --epsilon E --chord M, or --mass KG --chord M --area M2)"
        )

    def recipe_dict(self) -> dict | None:
        """The fit recipe as plain data (None for constant coefficients)."""
        if self.recipe is not None:
            return self.recipe.describe()
        if self.kinematics is None:
            return None
        from ..aero.kinematics import KinematicsRecipe

        r = KinematicsRecipe()
        return {"kind": "kinematic", "files": [self.kinematics], "degree": r.degree, "smoothing": r.smoothing,
                "window": r.window, "pitch_deg": r.pitch_deg, "bin_edges_deg": list(r.bin_edges_deg),
                "trial": self.trial, "range_deg": None, "keep_deg": None, "resample_deg": None}

    def as_dict(self, data_dir=None) -> dict:
        """Plain-data description: sources, files (relative to the data folder), fitted range, physical sizes."""
        out = {"id": self.id, "name": self.name, "latin": self.latin, "citation": self.citation,
               "data_kind": self.kind, "kind": self.model_kind, "note": self.note}
        if self.constant is not None:
            out.update(cl=self.constant[0], cd=self.constant[1], files=[], recipe=None, alpha_range_deg=None)
        else:
            model = self.coefficients(data_dir)
            base = self._base(data_dir)
            out.update(files=[relative_name(p, base) for p in self.data_files(data_dir)],
                       recipe=self.recipe_dict(), alpha_range_deg=list(model.alpha_range_deg),
                       n_points=[int(model.lift.alpha.size), int(model.drag.alpha.size)])
            if out["recipe"] is not None:
                out["recipe"]["files"] = list(out["files"])
        if self.metadata:
            out["metadata"] = dict(self.metadata)
        pol = self.solver_polar(data_dir)
        if pol is not None:
            out["polar"] = pol.metadata()
        if pol is not None or (self.recipe is not None and self.recipe.wing):
            out["curves"] = self.curves(data_dir)
        try:
            out["physical"] = self.physical_defaults(data_dir).as_dict()
        except (ParameterError, DataDirectoryError) as exc:
            out["physical"] = None
            out["physical_missing"] = str(exc)
        return out
