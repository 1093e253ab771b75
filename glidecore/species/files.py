"""Species definitions as data: the TOML tables of the built-ins and of users' own species files.

A species table (the built-ins' ``[[species]]`` entries in ``builtin.toml``,
or the top level of a user's ``.toml`` file) has these keys::

    id = "my_glider"            # optional in a user file: default the file stem
    name = "My glider"
    latin = "Glaucus exemplaris"
    source = "Me et al. 2026"
    kind = "airfoil"            # optional: airfoil | whole animal | kinematics | constant | user data
    note = "..."                # optional
    [data]                      # exactly one of:
    table = "coeffs.csv"        #   CSV with header alpha_deg,cl,cd (aoa/ca/cw and other names accepted)
    lift = "cl.csv"             #   two header-less CSVs alpha_deg,value: lift = ... and drag = ...
    drag = "cd.csv"
    mat = "coeffs.mat"          #   MATLAB file with alpha (rad), C_lift, C_drag
    polar = "naca0012.pol"      #   a solver's polar (XFOIL, XFLR5, a solver CSV), or a folder of polars
    reynolds = 2e5              #     with polar: the member of a family (a folder, a CSV of several Re)
    constant = [0.54, 0.29]     #   constant CL, CD
    [fit]                       # optional (spline recipe; defaults degree 3, smoothing "auto", the data's span)
    degree = 3
    smoothing = "auto"          #   "auto" (from the scatter of the points), "interpolate", or an absolute s
    range_deg = [-10, 60]
    keep_deg = [-12, 61]
    resample_deg = [-10, 0, 10, 20, 30, 40, 50, 60]
    [wing]                      # optional: the curves are a section's; analyse the finite wing's
    aspect_ratio = 6.0          #   (lifting-line theory, glidecore.aero.wing; pre-stall, held past stall)
    oswald = 0.9                #   span efficiency e in (0, 1], default 1
    [uncertainty]               # optional: what the points are and their errors (glide uncertainty, reports)
    points = "digitised"        #   measured | digitised | computed (default: computed for points without
                                #   scatter, else digitised)
    sd = [0.01, 0.0005]         #   measured: sd of CL and CD, or sd = "columns" (the table's cl_sd, cd_sd)
    digitisation_error = 0.02   #   digitised: a fraction of each point's magnitude, or
                                #   digitisation_error_absolute = [0.01, 0.002] (CL, CD)
    [physical]                  # optional; chord_cm plus one of epsilon | mass_g + area_cm2 | wing_loading,
    chord_cm = 10.0             #   or epsilon_table = { common_name = "...", notes = "..." } (a row of
    epsilon = 0.02              #   scaling/epsilon.csv in the data folder)

Relative file names are relative to the TOML file for a user species (and must stay in its folder or
below: a user species file is untrusted data, :func:`_inside`) and to
the data folder for a built-in one. A CSV file alone (header ``alpha_deg,cl,cd``)
is a species too: spline degree 3, smoothing "auto" over the span of its data. The built-in species keep
the paper's absolute s (their recipes in ``builtin.toml``); users' files choose it from the data
(:mod:`glidecore.aero.fitting`).
Unknown keys, wrong types and impossible values raise
:class:`~glidecore.errors.DataFileError` naming the file and the key.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.names import listed
from ..aero.digitisation import digitisation_error
from ..aero.fitting import SMOOTHING_RULES, Recipe
from ..errors import DataFileError, ParameterError
from ..io.names import check_identifier, safe_identifier
from ..io.paths import regular_input_file, shown_path
from ..io.tomlfile import read_toml
from ..scaling import RHO_AIR, Scales
from .species import DATA_KINDS, POINT_KINDS, PhysicalDefaults, Species, TableRow

_TOP_KEYS = {"id", "name", "latin", "source", "kind", "note", "data", "fit", "physical", "trial_species",
             "uncertainty", "wing"}
_WING_KEYS = {"aspect_ratio", "oswald"}
_UNCERTAINTY_KEYS = {"digitisation_error", "digitisation_error_absolute", "points", "sd"}
_DATA_KEYS = {"table", "lift", "drag", "mat", "constant", "kinematics", "polar", "reynolds"}
_FIT_KEYS = {"degree", "smoothing", "range_deg", "keep_deg", "resample_deg"}
_PHYSICAL_KEYS = {"chord_cm", "epsilon", "mass_g", "area_cm2", "wing_loading", "rho", "epsilon_table"}


def _check_keys(where, section: str, table, known: set) -> dict:
    if not isinstance(table, dict):
        raise DataFileError(where, f"{section} must be a table, got {table!r}")
    unknown = sorted(set(table) - known)
    if unknown:
        raise DataFileError(where, f"{section} has unknown key(s) {listed(unknown)}; known keys are {sorted(known)}")
    return table


#: the longest free text (name, source, note) a species file may give
MAX_TEXT = 4000


def _text(where, key: str, value) -> str:
    if not isinstance(value, str):
        raise DataFileError(where, f"{key} must be a string, got a {type(value).__name__}")
    if len(value) > MAX_TEXT:
        raise DataFileError(where, f"{key} has {len(value)} characters, more than the {MAX_TEXT} allowed")
    return value


def _number(where, key: str, value, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DataFileError(where, f"{key} must be a number, got {value!r}")
    if not np.isfinite(value) or (positive and value <= 0):
        raise DataFileError(where, f"{key} must be finite{' and positive' if positive else ''}, got {value!r}")
    return float(value)


def _angles(where, key: str, value) -> tuple:
    if not isinstance(value, list):
        raise DataFileError(where, f"{key} must be a list of angles in degrees, got {value!r}")
    return tuple(_number(where, f"{key}[{i}]", v) for i, v in enumerate(value))


def _smoothing(where, value):
    if isinstance(value, str):
        if value not in SMOOTHING_RULES:
            raise DataFileError(where, f"[fit] smoothing must be a number >= 0 or one of {list(SMOOTHING_RULES)}, "
                                       f"got {value[:40]!r}")
        return value
    return _number(where, "[fit] smoothing", value)


def _wing(where, t) -> tuple | None:
    if t is None:
        return None
    w = _check_keys(where, "[wing]", t, _WING_KEYS)
    if "aspect_ratio" not in w:
        raise DataFileError(where, "[wing] needs aspect_ratio (span^2 / area), and optionally oswald (e, default 1)")
    ar = _number(where, "[wing] aspect_ratio", w["aspect_ratio"], positive=True)
    e = _number(where, "[wing] oswald", w.get("oswald", 1.0), positive=True)
    if e > 1:
        raise DataFileError(where, f"[wing] oswald is the span efficiency e, in (0, 1]; got {e!r}")
    return (ar, e)


def _recipe(where, data: dict, fit: dict, default_smoothing="auto", wing=None) -> Recipe:
    reynolds = None
    if "polar" in data:
        kind, files = "polar", (_text(where, "[data] polar", data["polar"]),)
        if "reynolds" in data:
            reynolds = _number(where, "[data] reynolds", data["reynolds"], positive=True)
    elif "table" in data:
        kind, files = "table", (_text(where, "[data] table", data["table"]),)
    elif "mat" in data:
        kind, files = "mat", (_text(where, "[data] mat", data["mat"]),)
    else:
        kind, files = "xy", (_text(where, "[data] lift", data["lift"]), _text(where, "[data] drag", data["drag"]))
    degree = fit.get("degree", 3)
    if isinstance(degree, bool) or not isinstance(degree, int):
        raise DataFileError(where, f"[fit] degree must be a whole number from 1 to 5, got {degree!r}")
    try:
        return Recipe(kind, files, degree=degree, smoothing=_smoothing(where, fit.get("smoothing", default_smoothing)),
                      range_deg=_angles(where, "[fit] range_deg", fit["range_deg"]) if "range_deg" in fit else None,
                      keep_deg=_angles(where, "[fit] keep_deg", fit["keep_deg"]) if "keep_deg" in fit else None,
                      resample_deg=(_angles(where, "[fit] resample_deg", fit["resample_deg"])
                                    if "resample_deg" in fit else None), wing=wing, reynolds=reynolds)
    except ParameterError as exc:
        raise DataFileError(where, f"[fit]: {exc}") from None


def _points(where, u: dict, recipe) -> dict:
    """The [uncertainty] table: points (measured | digitised | computed), sd, the digitisation error."""
    out = {}
    points = u.get("points")
    if points is not None and points not in POINT_KINDS:
        raise DataFileError(where, f"[uncertainty] points must be one of {list(POINT_KINDS)}, got {str(points)[:40]!r}")
    digit = "digitisation_error" in u or "digitisation_error_absolute" in u
    if digit and points not in (None, "digitised"):
        raise DataFileError(where, f"[uncertainty]: a digitisation error is for digitised points, not {points}")
    if "sd" in u and points != "measured":
        raise DataFileError(where, '[uncertainty]: sd is for measured points: add points = "measured"')
    if points == "measured":
        sd = u.get("sd")
        if sd == "columns":
            if recipe.kind != "table":
                raise DataFileError(where, '[uncertainty] sd = "columns" needs a table file with columns cl_sd, cd_sd')
            out["point_sd"] = "columns"
        elif isinstance(sd, list) and len(sd) == 2:
            vals = tuple(_number(where, f"[uncertainty] sd[{i}]", v) for i, v in enumerate(sd))
            if min(vals) < 0 or max(vals) == 0:
                raise DataFileError(where, f"[uncertainty] sd must be >= 0 and not both 0, got {sd!r}")
            out["point_sd"] = vals
        else:
            raise DataFileError(where, '[uncertainty]: measured points need sd = [sd of CL, sd of CD] or sd = '
                                       f'"columns", got {str(sd)[:40]!r}')
    if digit:
        try:
            out["digitisation"] = digitisation_error(u.get("digitisation_error"), u.get("digitisation_error_absolute"))
        except ParameterError as exc:
            raise DataFileError(where, f"[uncertainty]: {exc}") from None
    if points is not None:
        out["points"] = points
    return out


def _physical(where, t: dict) -> tuple[PhysicalDefaults | None, TableRow | None]:
    if "epsilon_table" in t:
        row = _check_keys(where, "[physical] epsilon_table", t["epsilon_table"], {"common_name", "notes"})
        if "common_name" not in row:
            raise DataFileError(where, "[physical] epsilon_table needs common_name")
        others = sorted(set(t) - {"epsilon_table"})
        if others:
            raise DataFileError(where, f"[physical] epsilon_table excludes the other keys {others}")
        notes = row.get("notes")
        return None, TableRow(_text(where, "common_name", row["common_name"]),
                              None if notes is None else _text(where, "notes", notes))

    def num(key):
        return None if key not in t else _number(where, f"[physical] {key}", t[key], positive=True)

    chord_cm, eps = num("chord_cm"), num("epsilon")
    mass_g, area_cm2, ws = num("mass_g"), num("area_cm2"), num("wing_loading")
    rho = num("rho") or RHO_AIR
    if chord_cm is None:
        raise DataFileError(where, "[physical] needs chord_cm (or epsilon_table)")
    c = chord_cm / 100.0
    if eps is None:
        if mass_g is not None and area_cm2 is not None:
            eps = Scales.from_mass_area(mass_g / 1000.0, c, area_cm2 / 1e4, rho).epsilon
        elif ws is not None:
            eps = Scales.from_wing_loading(ws, c, rho).epsilon
        else:
            raise DataFileError(where, "[physical] needs epsilon, or mass_g and area_cm2, or wing_loading (N/m^2)")
    return PhysicalDefaults(eps, c, None if mass_g is None else mass_g / 1000.0,
                            None if area_cm2 is None else area_cm2 / 1e4, ws,
                            source=f"[physical] of {Path(str(where)).name}"), None


def species_from_table(t: dict, where, base_dir: Path | None, default_id: str | None = None) -> Species:
    """One :class:`Species` from a parsed TOML table (see the module docstring for the keys).

    ``where`` names the file in error messages; ``base_dir`` is where relative files live (None: the
    data folder, for built-ins, whose default smoothing is the paper's s = 1e-4; a user's file defaults
    to ``"auto"``).
    """
    _check_keys(where, "the species table", t, _TOP_KEYS)
    data = _check_keys(where, "[data]", t.get("data", {}), _DATA_KEYS)
    given = [k for k in ("table", "mat", "constant", "kinematics", "polar") if k in data]
    if "reynolds" in data and "polar" not in data:
        raise DataFileError(where, "[data] reynolds chooses a member of a polar family: it goes with 'polar = FILE "
                                   "or FOLDER'")
    if ("lift" in data) != ("drag" in data):
        raise DataFileError(where, "[data] needs both 'lift = FILE' and 'drag = FILE'")
    if "lift" in data:
        given.append("lift/drag")
    if len(given) != 1:
        raise DataFileError(where, "[data] needs exactly one of 'table = FILE', 'lift = FILE' with 'drag = FILE', "
                                   f"'mat = FILE', 'polar = FILE', 'constant = [CL, CD]' or 'kinematics = FILE'; found "
                                   f"{given or 'none'}")
    fit = _check_keys(where, "[fit]", t.get("fit", {}), _FIT_KEYS)
    if "id" in t:
        sid = check_identifier(t["id"], where, "id")
    elif default_id is not None:
        sid = default_id
    else:
        raise DataFileError(where, "a species needs an id")
    kind = _text(where, "kind", t.get("kind", "user data"))
    if kind not in DATA_KINDS:
        raise DataFileError(where, f"kind must be one of {list(DATA_KINDS)}, got {kind!r}")
    fields = dict(id=sid, name=_text(where, "name", t.get("name", sid)),
                  latin=_text(where, "latin", t.get("latin", "")),
                  citation=_text(where, "source", t.get("source", Path(str(where)).name)),
                  kind=kind, note=_text(where, "note", t.get("note", "")), base_dir=base_dir)
    if "constant" in data:
        c = data["constant"]
        if not (isinstance(c, list) and len(c) == 2):
            raise DataFileError(where, f"[data] constant must be [CL, CD], got {c!r}")
        cl, cd = (_number(where, f"[data] constant[{i}]", v) for i, v in enumerate(c))
        if cd <= 0:
            raise DataFileError(where, f"[data] constant: the drag coefficient must be positive, got {cd!r}")
        fields["constant"] = (cl, cd)
    elif "kinematics" in data:
        fields["kinematics"] = _text(where, "[data] kinematics", data["kinematics"])
    else:
        fields["recipe"] = _recipe(where, data, fit, 1e-4 if base_dir is None else "auto", _wing(where, t.get("wing")))
    if "wing" in t and "recipe" not in fields:
        raise DataFileError(where, "[wing] applies only to a section's data files (table, lift/drag, mat or polar)")
    if fit and "recipe" not in fields:
        raise DataFileError(where, "[fit] applies only to data files (table, lift/drag or mat)")
    if "uncertainty" in t:
        u = _check_keys(where, "[uncertainty]", t["uncertainty"], _UNCERTAINTY_KEYS)
        if "recipe" not in fields:
            raise DataFileError(where, "[uncertainty] applies only to data files (table, lift/drag or mat)")
        fields.update(_points(where, u, fields["recipe"]))
    if "physical" in t:
        fields["physical"], fields["size_row"] = _physical(where, _check_keys(where, "[physical]", t["physical"],
                                                                               _PHYSICAL_KEYS))
    if base_dir is not None:
        named = fields["recipe"].files if "recipe" in fields else (fields.get("kinematics"),)
        for name in filter(None, named):
            _inside(where, base_dir, name)
    return Species(**fields)


def _inside(where, base_dir: Path, name: str) -> None:
    """DataFileError unless the data file ``name`` of a user's species file lies in the file's folder or below.

    A species file is data from someone else (docs/guide/security.md): it names data files, never paths out
    of its folder, so it cannot make glide read ``/etc/passwd``, ``../secret.csv`` or, through a link, a file
    elsewhere. Absolute names are accepted only when they lie under the folder too.
    """
    base = Path(base_dir).resolve()
    p = Path(name)
    target = (p if p.is_absolute() else base / p).resolve()
    if target != base and base not in target.parents:
        how = "an absolute path" if p.is_absolute() else "a link" if ".." not in p.parts else "'..'"
        raise DataFileError(where, f"data file {shown_path(name)!r} lies outside the species file's folder ({how}): "
                                   "a species file reads data only from its own folder and below; move or copy the "
                                   "data file there, or the species file beside it")


def load_species_file(path) -> Species:
    """Define a species from a file, without editing the package.

    ``*.csv``
        One table with header ``alpha_deg,cl,cd``; spline degree 3, smoothing ``'auto'`` (s = n sigma^2
        with each curve's noise sigma estimated from its own points,
        :func:`glidecore.aero.fitting.resolve_smoothing`); valid range = the span of the data.
    ``*.toml``
        A species table (see :mod:`glidecore.species.files`); relative file
        names are relative to the TOML file.
    a solver's polar, whatever its suffix (``.pol``, ``.txt``, ``.dat``, ``.csv``)
        XFOIL or XFLR5 output, or a solver CSV (:mod:`glidecore.io.polars`), recognised by its content:
        the section's curves, smoothing "auto", data kind "computed".

    The coefficients are fitted at once, so that a bad file fails here, with the file named. A folder of
    polars (a Reynolds family) is refused with the Reynolds numbers it holds and how to choose one.

    Parameters
    ----------
    path : path-like
        The species file (a regular file; no code in it runs, and its content is never echoed in an error).

    Returns
    -------
    Species
        The species, with its coefficient model already fitted and ``file`` set to the resolved path.

    Raises
    ------
    DataFileError
        A folder of polars, a file that cannot be opened, a suffix that is none of the three kinds, a TOML
        without ``[data]`` or with keys glide does not know, data files that do not fit (one line naming
        the file and what is wrong).
    """
    from ..io.polars import polar_files, read_polar_family, sniff_polar

    given = Path(path).expanduser()
    if given.is_dir() and polar_files(given):
        family = read_polar_family(given)
        raise DataFileError(given, f"is a folder of {len(family)} polars (a Reynolds family: Re "
                                   + ", ".join(f"{m.reynolds:g}" for m in family) + "); glide analyses one curve "
                                   "per species: give one file, or a species .toml with [data] polar = FOLDER and "
                                   "reynolds = RE; `glide equilibria`, `bifurcation` and `sizes` analyse the whole "
                                   "family with --mass KG --area M2 --chord M")
    p = regular_input_file(given, "species file")
    try:
        p = p.resolve()
    except (OSError, RuntimeError) as exc:  # a symbolic link loop
        raise DataFileError(path, f"species file cannot be opened ({exc})") from None
    sid = safe_identifier(p.stem, "species")  # a name made from the file's stem (an explicit id is checked)
    polar = None if p.suffix == ".toml" else sniff_polar(p)
    if polar is not None:
        sp = Species(sid, p.stem, "", p.name, kind="airfoil", base_dir=p.parent,
                     recipe=Recipe("polar", (p.name,), smoothing="auto"))
    elif p.suffix == ".csv":
        sp = Species(sid, p.stem, "", p.name, recipe=Recipe("table", (p.name,), smoothing="auto"), base_dir=p.parent)
    elif p.suffix == ".toml":
        t = read_toml(p, "species file")
        if "data" not in t:
            raise DataFileError(p, "missing [data] table with 'table = FILE' or 'lift = FILE' and 'drag = FILE'")
        if "trial_species" in t:
            raise DataFileError(p, "trial_species is for the built-in kinematic species only")
        sp = species_from_table(t, p, p.parent, default_id=sid)
        if sp.recipe is not None and sp.recipe.kind == "polar":
            sp = _polar_member_file(sp, p)
            if "kind" not in t:
                sp.kind = "airfoil"
    else:
        raise DataFileError(p, "a species file must be a .csv (alpha_deg,cl,cd), a .toml file or a solver's polar "
                               "(XFOIL or XFLR5 output, recognised by its header)")
    if sp.recipe is not None and sp.recipe.kind == "polar":
        sp.metadata["data_kind"] = "computed"
    sp.file = p
    sp.coefficients()
    return sp


def _polar_member_file(sp: Species, where: Path) -> Species:
    """A species whose ``[data] polar`` is a folder: the recipe names the member file at ``reynolds``."""
    from dataclasses import replace

    from ..io.polars import polar_member

    target = sp.data_files()[0]
    if not target.is_dir():
        return sp
    if sp.recipe.reynolds is None:
        raise DataFileError(where, "[data] polar names a folder (a Reynolds family): choose its member with "
                                   "[data] reynolds = RE")
    member = polar_member(target, sp.recipe.reynolds)
    name = str(Path(sp.recipe.files[0]) / member.path.name)
    return replace(sp, recipe=replace(sp.recipe, files=(name,)), _models={})


#: the keys a species file of a Reynolds family may have (its curves are the family's, fitted as polars are)
_FAMILY_TOP_KEYS = {"id", "name", "latin", "source", "kind", "note", "data", "physical"}


def family_file(path):
    """The Reynolds family a command-line SPECIES names, or None if it names one pair of curves.

    A family is a folder of solver polars, a solver CSV whose ``Re`` column takes several values, or a species
    ``.toml`` whose ``[data] polar`` names one of those without choosing a member (no ``reynolds``). Its size
    comes from the TOML's ``[physical]`` table (``chord_cm`` with ``mass_g`` and ``area_cm2``, or
    ``epsilon``, or ``wing_loading``; ``rho``), when there is one.

    Returns
    -------
    None or dict
        {"source": the folder or file of polars, "name": str, "physical": PhysicalDefaults or None,
        "rho": float, "file": the path given}.

    Raises
    ------
    DataFileError
        A family's TOML with keys a family does not take ([fit], [wing], [uncertainty]), a [data] polar
        outside the TOML's folder, a bad [physical].
    """
    from ..io.polars import polar_files, read_polar_family, sniff_polar

    given = Path(str(path)).expanduser()
    if given.is_dir():
        return {"source": given, "name": "", "physical": None, "rho": RHO_AIR, "file": given} \
            if polar_files(given) else None
    if not given.is_file():
        return None
    if given.suffix != ".toml":
        if sniff_polar(given) != "csv":
            return None
        try:
            several = len(read_polar_family(given)) > 1
        except DataFileError:
            return None
        return {"source": given, "name": "", "physical": None, "rho": RHO_AIR, "file": given} \
            if several else None
    t = read_toml(given, "species file")
    data = t.get("data") if isinstance(t.get("data"), dict) else {}
    if "polar" not in data or "reynolds" in data:
        return None
    base = given.resolve().parent
    name = _text(given, "[data] polar", data["polar"])
    _inside(given, base, name)
    target = base / name
    if target.is_dir():
        if not polar_files(target):
            return None
    elif not target.is_file() or sniff_polar(target) != "csv" or len(read_polar_family(target)) < 2:
        return None
    _check_keys(given, "a Reynolds family's species file (fit, wing and uncertainty do not apply to a family "
                       "yet)", t, _FAMILY_TOP_KEYS)
    _check_keys(given, "[data]", data, {"polar"})
    physical, rho = None, RHO_AIR
    if "physical" in t:
        phys = _check_keys(given, "[physical]", t["physical"], _PHYSICAL_KEYS)
        physical, row = _physical(given, phys)
        if physical is None:
            raise DataFileError(given, "[physical] of a Reynolds family needs chord_cm with mass_g and area_cm2 "
                                       "(or epsilon, or wing_loading), not epsilon_table")
        if "rho" in phys:
            rho = _number(given, "[physical] rho", phys["rho"], positive=True)
    return {"source": target, "name": _text(given, "name", t.get("name", given.stem)), "physical": physical,
            "rho": rho, "file": given}
