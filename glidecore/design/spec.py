"""Design files: what a glider's dynamics should be, as TOML checked like every other glide input.

::

    name = "squirrel_switch"            # the designed species' id (a name: letters, digits, _ or -)
    description = "..."                 # optional

    [base]                              # the curves to start from: exactly one of
    species = "squirrel"                #   a species id, or a species file (.toml/.csv, relative to this file)
    # constant = [0.54, 0.29]           #   constant CL, CD (range_deg needed)
    # family = "plate"                  #   CL = lift sin 2a, CD = cd0 + 2 lift sin^2 a (range_deg needed)
    # lift = 1.0, cd0 = 0.05            #   the family's parameters
    range_deg = [-20, 60]               # optional: the design range (within the base's valid range)

    [curves]                            # optional: the corrections
    knot_spacing_deg = 5.0              # B-spline knots about this far apart
    degree = 5                          # 5 (C4, default) or 3 (C2)
    sample_step_deg = 0.25              # spacing of the written species' points

    [limits]                            # optional: how far the curves may move, and what they must keep
    cl_change = 0.3                     # |Delta CL| <= 0.3 (or cl_change_relative = 0.2: of |CL|, floor 10 % max)
    cd_change_relative = 0.5            # |Delta CD| <= 0.5 CD (or cd_change = 0.1)
    cd_min = 0.05                       # CD >= 0.05 (default: half the base's smallest CD)
    max_ld = 4.0                        # CL/CD <= 4
    cl_slope = [-5.0, 5.0]              # bounds of d CL/d alpha (per rad); cd_slope likewise
    cl_curvature = 50.0                 # |d2 CL/d alpha2| <= 50 (per rad^2); cd_curvature likewise
    roughness = 1e-4                    # weight of the corrections' curvature in the objective (smoothness)
    step_deg = 1.0                      # max_ld, slopes and curvatures hold on a grid this fine

    [[target]]                          # any number, each with a kind and its keys (see TARGET_KEYS)
    name = "glide"                      # optional (default kind_N)
    kind = "equilibrium"                # equilibrium | bistable | sensitivity | hopf | no_saddle | basin
    pitch_deg = 0.0
    gamma_deg = 20.0
    type = "stable node"                # stable node | stable focus | stable | saddle
    tolerance_deg = 0.1                 # of the glide angle, for the verification
    max_real = -0.1                     # optional: Re(lambda) <= -0.1 (stable types)
    damping = [0.2, 0.9]                # optional: damping ratio range (stable focus)
    alone = true                        # optional: the only stable glide at its pitch

    [objective]                         # optional
    kind = "change"                     # change (default) | actuation | margin
    target = "switch"                   # actuation: the bistable target whose window is minimised
    min_width_deg = 0.5                 # actuation: the narrowest window allowed

    [solve]                             # optional
    starts = 8                          # multi-start (Dask tasks, or serial)
    seed = 0
    max_iterations = 300                # SLSQP iterations per start
    method = "SLSQP"                    # SLSQP | trust-constr
    timeout_s = 300                     # per start

    [robustness]                        # optional: random smooth perturbations of the written curves
    size = 0.01                         # relative size (CL: of |CL| with a 10 % floor; CD multiplicative)
    samples = 40
    seed = 0
    correlation_deg = 8.0               # correlation length of the perturbations

    [scenario]                          # optional: the switch scenario of a bistable target
    hosts = ["fmpy", "libcosim"]
    hold = 80.0                         # rescaled time at each pitch
    step = 0.05                         # communication step
    ramp_rate_deg = 0.02                # of the slow ramp that measures the switching pitches (deg per time)

Unknown keys, wrong types and impossible values raise :class:`~glidecore.errors.DataFileError` naming the
file and the key. Angles are degrees in the file and radians inside.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import GlideError, ParameterError
from ..io.names import check_identifier
from ..io.tables import file_error as _err
from ..io.tables import kind_of, known_keys
from ..io.tomlfile import parse_toml, read_toml

TARGET_KINDS = ("equilibrium", "bistable", "sensitivity", "hopf", "no_saddle", "basin")
EQ_TYPES = ("stable node", "stable focus", "stable", "saddle")
OBJECTIVES = ("change", "actuation", "margin")
METHODS = ("SLSQP", "trust-constr")
HOSTS = ("fmpy", "libcosim")

#: keys of each target kind (besides name and kind): required, optional
TARGET_KEYS = {
    "equilibrium": ({"pitch_deg", "gamma_deg", "type"}, {"tolerance_deg", "max_real", "damping", "alone"}),
    "bistable": ({"pitch_deg"}, {"tolerance_deg", "lower_from_deg", "upper_to_deg"}),
    "sensitivity": ({"pitch_deg", "gamma_deg"}, {"min", "max"}),
    "hopf": ({"pitch_deg"}, {"count", "criticality"}),
    "no_saddle": ({"pitch_deg"}, set()),
    "basin": ({"pitch_deg", "fraction_min"}, {"gamma_deg", "vx", "vz"}),
}
_TOP = {"name", "description", "base", "curves", "limits", "target", "objective", "solve", "robustness", "scenario"}
_BASE = {"species", "constant", "family", "lift", "cd0", "range_deg"}
_CURVES = {"knot_spacing_deg", "degree", "sample_step_deg"}
_LIMITS = {"cl_change", "cl_change_relative", "cd_change", "cd_change_relative", "cd_min", "max_ld", "cl_slope",
           "cd_slope", "cl_curvature", "cd_curvature", "roughness", "step_deg"}
_OBJECTIVE = {"kind", "target", "min_width_deg"}
_SOLVE = {"starts", "seed", "max_iterations", "method", "timeout_s"}
_ROBUST = {"size", "samples", "seed", "correlation_deg"}
_SCENARIO = {"hosts", "hold", "step", "ramp_rate_deg"}
#: the basin target's default launch grid: the report's take-off grid (vx 0.1-1.2, vz -0.3-0.1, 12 x 5)
BASIN_GRID = ((0.1, 1.2, 12), (-0.3, 0.1, 5))
MAX_TEXT = 4000
#: the most targets one design may have (each adds constraints and verification work)
MAX_TARGETS = 50


@dataclass(frozen=True)
class Target:
    """One target of a design: ``kind`` and its values (angles in degrees, as in the file)."""

    name: str
    kind: str
    values: dict

    def get(self, key, default=None):
        return self.values.get(key, default)

    def describe(self) -> str:
        """The target in words (for tables and messages)."""
        v = self.values
        if self.kind == "equilibrium":
            extra = ""
            if v.get("max_real") is not None:
                extra += f", Re(lambda) <= {v['max_real']:g}"
            if v.get("damping") is not None:
                extra += f", damping ratio {v['damping'][0]:g} to {v['damping'][1]:g}"
            if v.get("alone"):
                extra += ", the only stable glide there"
            return f"{v['type']} at pitch {v['pitch_deg']:g} deg, glide angle {v['gamma_deg']:g} deg{extra}"
        if self.kind == "bistable":
            p1, p2 = v["pitch_deg"]
            return f"two stable glides between pitch {p1:g} and {p2:g} deg, folds there"
        if self.kind == "sensitivity":
            rng = f"{v.get('min', -math.inf):g} to {v.get('max', math.inf):g}"
            return (f"d gamma*/d theta in [{rng}] from pitch {v['pitch_deg'][0]:g} to {v['pitch_deg'][1]:g} deg on "
                    f"the branch through {v['gamma_deg']:g} deg")
        if self.kind == "hopf":
            a, b = v["pitch_deg"]
            if v["count"] == 0:
                return f"no Hopf point between pitch {a:g} and {b:g} deg"
            return f"one {v.get('criticality') or ''} Hopf point between pitch {a:g} and {b:g} deg".replace("  ", " ")
        if self.kind == "no_saddle":
            a, b = v["pitch_deg"]
            return f"no saddle at any pitch from {a:g} to {b:g} deg"
        to = f"the stable glide near {v['gamma_deg']:g} deg" if v.get("gamma_deg") is not None else "a stable glide"
        return f"at least {100 * v['fraction_min']:g} % of the take-off launches reach {to} at pitch {v['pitch_deg']:g} deg"


@dataclass(frozen=True)
class DesignSpec:
    """A parsed design file (see the module docstring). ``base`` is ('species', id or path), ('constant', (CL,
    CD)) or ('family', {...}); angles in degrees as in the file."""

    name: str
    description: str
    path: str
    text: str
    base: tuple
    range_deg: tuple | None
    curves: dict
    limits: dict
    targets: tuple
    objective: dict
    solve: dict
    robustness: dict
    scenario: dict

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    def target(self, name: str) -> Target:
        for t in self.targets:
            if t.name == name:
                return t
        raise ParameterError(f"design {self.name}: no target named {name!r}")

    def bistable(self) -> Target | None:
        """The first bistable target (the one the switch scenario shows), or None."""
        return next((t for t in self.targets if t.kind == "bistable"), None)

    def base_label(self) -> str:
        kind, value = self.base
        if kind == "species":
            return Path(value).name if isinstance(value, Path) else str(value)
        if kind == "constant":
            return f"constant CL {value[0]:g}, CD {value[1]:g}"
        return f"plate family (lift {value['lift']:g}, cd0 {value['cd0']:g})"


# --- checked values -----------------------------------------------------------------------------------------
def _keys(where, section, table, known):
    return known_keys(where, section, table, known, shown=kind_of)


def _num(where, key, value, lo=None, hi=None, positive=False, integer=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _err(where, f"{key} must be a number, got {_shown(value)}")
    if integer and not isinstance(value, int):
        _err(where, f"{key} must be a whole number, got {_shown(value)}")
    if not math.isfinite(value):
        _err(where, f"{key} must be finite, got {value!r}")
    if positive and value <= 0:
        _err(where, f"{key} must be positive, got {value!r}")
    if lo is not None and value < lo:
        _err(where, f"{key} must be >= {lo:g}, got {value!r}")
    if hi is not None and value > hi:
        _err(where, f"{key} must be <= {hi:g}, got {value!r}")
    return int(value) if integer else float(value)


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _pair(where, key, value, increasing=True, lo=None, hi=None):
    if not (isinstance(value, list) and len(value) == 2):
        _err(where, f"{key} must be two numbers [low, high], got {_shown(value)}")
    a, b = (_num(where, f"{key}[{i}]", v, lo, hi) for i, v in enumerate(value))
    if increasing and not a < b:
        _err(where, f"{key} must be [low, high] with low < high, got [{a:g}, {b:g}]")
    return (a, b)


def _pitch(where, key, value):
    return _num(where, key, value, -89.0, 89.0)


def _interval(where, key, value):
    """A pitch interval [a, b] (a <= b), or one pitch as [p, p]."""
    if isinstance(value, list):
        if len(value) != 2:
            _err(where, f"{key} must be a pitch or two pitches [low, high] in degrees, got {_shown(value)}")
        a, b = (_pitch(where, f"{key}[{i}]", v) for i, v in enumerate(value))
        if a > b:
            _err(where, f"{key} must be [low, high] with low <= high, got [{a:g}, {b:g}]")
        return (a, b)
    p = _pitch(where, key, value)
    return (p, p)


def _text(where, key, value, limit=MAX_TEXT):
    if not isinstance(value, str):
        _err(where, f"{key} must be a string, got {_shown(value)}")
    if len(value) > limit:
        _err(where, f"{key} has {len(value)} characters, more than the {limit} allowed")
    return value


def _grid(where, key, value):
    if not (isinstance(value, list) and len(value) == 3):
        _err(where, f"{key} must be [start, stop, count], got {_shown(value)}")
    a = _num(where, f"{key}[0]", value[0])
    b = _num(where, f"{key}[1]", value[1])
    n = _num(where, f"{key}[2]", value[2], 1, 10_000, integer=True)
    return (a, b, n)


def _target(where, i: int, t) -> Target:
    label = f"[[target]] {i + 1}"
    if not isinstance(t, dict):
        _err(where, f"{label} must be a table")
    if "kind" not in t:
        _err(where, f"{label} needs kind = " + " | ".join(TARGET_KINDS))
    kind = t["kind"]
    if kind not in TARGET_KINDS:
        _err(where, f"{label} kind must be one of {list(TARGET_KINDS)}, got {_shown(kind)}")
    name = check_identifier(t["name"], where, f"{label} name") if "name" in t else f"{kind}_{i + 1}"
    label = f"[[target]] {name!r}"
    required, optional = TARGET_KEYS[kind]
    _keys(where, label, t, required | optional | {"name", "kind"})
    missing = sorted(required - set(t))
    if missing:
        _err(where, f"{label} (kind {kind}) needs {missing}")
    v: dict = {}
    if kind == "equilibrium":
        v["pitch_deg"] = _pitch(where, f"{label} pitch_deg", t["pitch_deg"])
        v["gamma_deg"] = _num(where, f"{label} gamma_deg", t["gamma_deg"], 0.5, 85.0)
        typ = t["type"]
        if typ not in EQ_TYPES:
            _err(where, f"{label} type must be one of {list(EQ_TYPES)}, got {_shown(typ)}")
        v["type"] = typ
        v["tolerance_deg"] = _num(where, f"{label} tolerance_deg", t.get("tolerance_deg", 0.1), positive=True, hi=10.0)
        if "max_real" in t:
            if typ == "saddle":
                _err(where, f"{label} max_real (a stability margin) applies to stable types, not a saddle")
            v["max_real"] = _num(where, f"{label} max_real", t["max_real"], hi=-1e-6)
        if "alone" in t:
            if not isinstance(t["alone"], bool):
                _err(where, f"{label} alone must be true or false, got {_shown(t['alone'])}")
            if t["alone"] and not typ.startswith("stable"):
                _err(where, f"{label} alone (the only stable glide at its pitch) applies to stable types")
        v["alone"] = bool(t.get("alone", False))
        if "damping" in t:
            if typ != "stable focus":
                _err(where, f"{label} damping (a damping ratio) applies to type = 'stable focus' only")
            v["damping"] = _pair(where, f"{label} damping", t["damping"], lo=0.0, hi=1.0)
    elif kind == "bistable":
        v["pitch_deg"] = _pair(where, f"{label} pitch_deg", t["pitch_deg"], lo=-89.0, hi=89.0)
        v["tolerance_deg"] = _num(where, f"{label} tolerance_deg", t.get("tolerance_deg", 0.1), positive=True, hi=10.0)
        p1, p2 = v["pitch_deg"]
        v["lower_from_deg"] = _pitch(where, f"{label} lower_from_deg", t.get("lower_from_deg", p1))
        v["upper_to_deg"] = _pitch(where, f"{label} upper_to_deg", t.get("upper_to_deg", p2))
        if v["lower_from_deg"] > p1:
            _err(where, f"{label} lower_from_deg ({v['lower_from_deg']:g}) must be at most the window's low pitch "
                        f"{p1:g}: the lower branch is stable from there up to the fold at {p2:g}")
        if v["upper_to_deg"] < p2:
            _err(where, f"{label} upper_to_deg ({v['upper_to_deg']:g}) must be at least the window's high pitch "
                        f"{p2:g}: the upper branch is stable from the fold at {p1:g} up to there")
    elif kind == "sensitivity":
        v["pitch_deg"] = _pair(where, f"{label} pitch_deg", t["pitch_deg"], lo=-89.0, hi=89.0)
        v["gamma_deg"] = _num(where, f"{label} gamma_deg", t["gamma_deg"], 0.5, 85.0)
        if "min" not in t and "max" not in t:
            _err(where, f"{label} needs min or max (bounds of d gamma*/d theta)")
        for k in ("min", "max"):
            if k in t:
                v[k] = _num(where, f"{label} {k}", t[k], -100.0, 100.0)
        if "min" in v and "max" in v and not v["min"] < v["max"]:
            _err(where, f"{label} min ({v['min']:g}) must be below max ({v['max']:g})")
    elif kind == "hopf":
        v["pitch_deg"] = _interval(where, f"{label} pitch_deg", t["pitch_deg"])
        v["count"] = _num(where, f"{label} count", t.get("count", 0), 0, 1, integer=True)
        if "criticality" in t:
            if t["criticality"] not in ("subcritical", "supercritical"):
                _err(where, f"{label} criticality must be 'subcritical' or 'supercritical', got "
                            f"{_shown(t['criticality'])}")
            if "count" in t and v["count"] != 1:
                _err(where, f"{label} criticality needs count = 1")
            v["count"] = 1
            v["criticality"] = t["criticality"]
        else:
            v["criticality"] = None
    elif kind == "no_saddle":
        v["pitch_deg"] = _interval(where, f"{label} pitch_deg", t["pitch_deg"])
    else:  # basin
        v["pitch_deg"] = _pitch(where, f"{label} pitch_deg", t["pitch_deg"])
        v["fraction_min"] = _num(where, f"{label} fraction_min", t["fraction_min"], 0.0, 1.0)
        v["gamma_deg"] = (_num(where, f"{label} gamma_deg", t["gamma_deg"], 0.5, 85.0) if "gamma_deg" in t
                          else None)
        v["vx"] = _grid(where, f"{label} vx", t["vx"]) if "vx" in t else BASIN_GRID[0]
        v["vz"] = _grid(where, f"{label} vz", t["vz"]) if "vz" in t else BASIN_GRID[1]
        if v["vx"][2] * v["vz"][2] > 10_000:
            _err(where, f"{label} has {v['vx'][2] * v['vz'][2]} launches, more than the 10000 a design's basin "
                        "target may check")
    return Target(name, kind, v)


def _base(where, folder: Path | None, b: dict):
    _keys(where, "[base]", b, _BASE)
    given = [k for k in ("species", "constant", "family") if k in b]
    if len(given) != 1:
        _err(where, f"[base] needs exactly one of species = ID or FILE, constant = [CL, CD], family = 'plate'; "
                    f"found {given or 'none'}")
    rng = _pair(where, "[base] range_deg", b["range_deg"], lo=-89.0, hi=89.0) if "range_deg" in b else None
    extra = sorted({"lift", "cd0"} & set(b))
    if given[0] != "family" and extra:
        _err(where, f"[base] {extra} belong to family = 'plate'")
    if given[0] == "species":
        s = _text(where, "[base] species", b["species"], 1000)
        looks_path = s.endswith((".toml", ".csv")) or "/" in s or os.sep in s
        if looks_path:
            p = Path(s).expanduser()
            if not p.is_absolute() and folder is not None:
                p = folder / p
            return ("species", p), rng
        from ..species import REGISTRY

        if s not in REGISTRY:
            _err(where, f"[base] species {_shown(s)} is not a registered species id (see `glide species`) nor a "
                        ".toml/.csv file")
        return ("species", s), rng
    if rng is None:
        _err(where, f"[base] {given[0]} needs range_deg = [low, high] (the design range of the curves)")
    if given[0] == "constant":
        c = b["constant"]
        if not (isinstance(c, list) and len(c) == 2):
            _err(where, f"[base] constant must be [CL, CD], got {_shown(c)}")
        cl = _num(where, "[base] constant[0]", c[0])
        cd = _num(where, "[base] constant[1]", c[1], positive=True)
        return ("constant", (cl, cd)), rng
    if b["family"] != "plate":
        _err(where, f"[base] family must be 'plate', got {_shown(b['family'])}")
    return ("family", {"name": "plate", "lift": _num(where, "[base] lift", b.get("lift", 1.0), positive=True, hi=5.0),
                       "cd0": _num(where, "[base] cd0", b.get("cd0", 0.05), positive=True, hi=5.0)}), rng


def parse_design(text, where, folder: Path | None = None) -> DesignSpec:
    """Parse and check a design: TOML ``text``; ``where`` names it in errors, ``folder`` is where relative
    species files live."""
    t = parse_toml(text, where)
    _keys(where, "the design", t, _TOP)
    if "name" not in t:
        _err(where, "a design needs name = ID (the designed species' id)")
    name = check_identifier(t["name"], where, "name")
    desc = _text(where, "description", t.get("description", ""))
    if "base" not in t:
        _err(where, "a design needs [base] (species = ID or FILE, constant = [CL, CD] or family = 'plate')")
    base, rng = _base(where, folder, t["base"])
    c = _keys(where, "[curves]", t.get("curves", {}), _CURVES)
    curves = {"knot_spacing_deg": _num(where, "[curves] knot_spacing_deg", c.get("knot_spacing_deg", 5.0), 0.5, 90.0),
              "degree": _num(where, "[curves] degree", c.get("degree", 5), integer=True),
              "sample_step_deg": _num(where, "[curves] sample_step_deg", c.get("sample_step_deg", 0.25), 0.01, 5.0)}
    if curves["degree"] not in (3, 5):
        _err(where, f"[curves] degree must be 3 (C2) or 5 (C4), got {curves['degree']}")
    lim = _keys(where, "[limits]", t.get("limits", {}), _LIMITS)
    limits: dict = {}
    for a, b in (("cl_change", "cl_change_relative"), ("cd_change", "cd_change_relative")):
        if a in lim and b in lim:
            _err(where, f"[limits] give {a} (absolute) or {b} (relative), not both")
    for k in ("cl_change", "cd_change", "cl_curvature", "cd_curvature"):
        if k in lim:
            limits[k] = _num(where, f"[limits] {k}", lim[k], positive=True)
    for k in ("cl_change_relative", "cd_change_relative"):
        if k in lim:
            limits[k] = _num(where, f"[limits] {k}", lim[k], positive=True, hi=10.0)
    if "cd_min" in lim:
        limits["cd_min"] = _num(where, "[limits] cd_min", lim["cd_min"], positive=True)
    if "max_ld" in lim:
        limits["max_ld"] = _num(where, "[limits] max_ld", lim["max_ld"], positive=True)
    for k in ("cl_slope", "cd_slope"):
        if k in lim:
            limits[k] = _pair(where, f"[limits] {k}", lim[k])
    limits["roughness"] = _num(where, "[limits] roughness", lim.get("roughness", 1e-4), 0.0, 1e6)
    limits["step_deg"] = _num(where, "[limits] step_deg", lim.get("step_deg", 1.0), 0.05, 10.0)
    raw_targets = t.get("target", [])
    if not isinstance(raw_targets, list) or not raw_targets:
        _err(where, "a design needs at least one [[target]]")
    if len(raw_targets) > MAX_TARGETS:
        _err(where, f"{len(raw_targets)} targets, more than the {MAX_TARGETS} a design may have")
    targets = tuple(_target(where, i, x) for i, x in enumerate(raw_targets))
    names = [x.name for x in targets]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        _err(where, f"target names must differ; {dup} appear more than once")
    o = _keys(where, "[objective]", t.get("objective", {}), _OBJECTIVE)
    kind = o.get("kind", "change")
    if kind not in OBJECTIVES:
        _err(where, f"[objective] kind must be one of {list(OBJECTIVES)}, got {_shown(kind)}")
    objective = {"kind": kind}
    if kind == "actuation":
        tname = o.get("target")
        if tname is None:
            bi = [x for x in targets if x.kind == "bistable"]
            if len(bi) != 1:
                _err(where, "[objective] kind = 'actuation' needs target = NAME of a bistable target")
            tname = bi[0].name
        tname = check_identifier(tname, where, "[objective] target")
        if tname not in names or next(x for x in targets if x.name == tname).kind != "bistable":
            _err(where, f"[objective] target {tname!r} must name a bistable target")
        objective["target"] = tname
        objective["min_width_deg"] = _num(where, "[objective] min_width_deg", o.get("min_width_deg", 0.5),
                                          positive=True, hi=90.0)
        width = next(x for x in targets if x.name == tname).values["pitch_deg"]
        if objective["min_width_deg"] > width[1] - width[0]:
            _err(where, f"[objective] min_width_deg {objective['min_width_deg']:g} is wider than the target's "
                        f"window {width[0]:g} to {width[1]:g} deg")
    else:
        extra = sorted({"target", "min_width_deg"} & set(o))
        if extra:
            _err(where, f"[objective] {extra} belong to kind = 'actuation'")
    if kind == "margin":
        if not any(x.kind == "equilibrium" and x.values["type"] != "saddle" for x in targets):
            _err(where, "[objective] kind = 'margin' needs a target of a stable equilibrium (whose margin it raises)")
        if not ({"cl_change", "cl_change_relative"} & set(limits) and {"cd_change", "cd_change_relative"} & set(limits)):
            _err(where, "[objective] kind = 'margin' needs [limits] on the change of both curves (cl_change or "
                        "cl_change_relative, and cd_change or cd_change_relative): else the margin grows without end")
    s = _keys(where, "[solve]", t.get("solve", {}), _SOLVE)
    method = s.get("method", "SLSQP")
    if method not in METHODS:
        _err(where, f"[solve] method must be one of {list(METHODS)}, got {_shown(method)}")
    from ..analysis.uncertainty import SEED_LIMIT

    solve = {"starts": _num(where, "[solve] starts", s.get("starts", 8), 1, integer=True),
             "seed": _num(where, "[solve] seed", s.get("seed", 0), 0, SEED_LIMIT - 1, integer=True),
             "max_iterations": _num(where, "[solve] max_iterations", s.get("max_iterations", 300), 1, integer=True),
             "method": method,
             "timeout_s": _num(where, "[solve] timeout_s", s.get("timeout_s", 300.0), positive=True, hi=86400.0)}
    r = _keys(where, "[robustness]", t.get("robustness", {}), _ROBUST)
    robustness = {"size": _num(where, "[robustness] size", r.get("size", 0.01), positive=True, hi=0.5),
                  "samples": _num(where, "[robustness] samples", r.get("samples", 40), 0, integer=True),
                  "seed": _num(where, "[robustness] seed", r.get("seed", 0), 0, SEED_LIMIT - 1, integer=True),
                  "correlation_deg": _num(where, "[robustness] correlation_deg", r.get("correlation_deg", 8.0),
                                          0.5, 90.0)}
    sc = _keys(where, "[scenario]", t.get("scenario", {}), _SCENARIO)
    hosts = sc.get("hosts", list(HOSTS))
    if not isinstance(hosts, list) or not hosts or any(h not in HOSTS for h in hosts):
        _err(where, f"[scenario] hosts must be a non-empty list of {list(HOSTS)}, got {_shown(hosts)}")
    scenario = {"hosts": tuple(dict.fromkeys(hosts)),
                "hold": _num(where, "[scenario] hold", sc.get("hold", 80.0), 1.0, 10_000.0),
                "step": _num(where, "[scenario] step", sc.get("step", 0.05), 1e-3, 10.0),
                "ramp_rate_deg": _num(where, "[scenario] ramp_rate_deg", sc.get("ramp_rate_deg", 0.02), 1e-4, 10.0)}
    if scenario["hold"] / scenario["step"] > 200_000:
        _err(where, "[scenario] hold / step is more than 200000 communication steps at one pitch")
    return DesignSpec(name, desc, str(where), text if isinstance(text, str) else "", base, rng, curves, limits,
                      targets, objective, solve, robustness, scenario)


def load_design(path) -> DesignSpec:
    """A design from a ``.toml`` file (species files it names are relative to it)."""
    p = Path(path).expanduser()
    t = read_toml(p, "design file")  # checks the file (regular, bounded, UTF-8, TOML)
    del t
    text = p.read_text(encoding="utf-8")
    return parse_design(text, p, p.resolve().parent)


def examples() -> dict[str, str]:
    """The example designs shipped with glide: name -> TOML text."""
    folder = resources.files("glidecore.design") / "examples"
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            out[entry.name[:-5]] = entry.read_text(encoding="utf-8")
    return out


def example(name: str) -> DesignSpec:
    """One shipped example design by name (``glide design --examples`` lists them)."""
    ex = examples()
    if name not in ex:
        raise ParameterError(f"no example design {name!r}; the examples are {sorted(ex)}")
    return parse_design(ex[name], f"examples/{name}.toml", None)


def resolve(spec_or_path) -> DesignSpec:
    """A DesignSpec from a DesignSpec, a file path, or the name of a shipped example."""
    if isinstance(spec_or_path, DesignSpec):
        return spec_or_path
    s = os.fspath(spec_or_path)
    if not s.endswith(".toml") and s in examples():
        return example(s)
    try:
        return load_design(s)
    except GlideError:
        raise
