"""Scenario files: what to run on a glide FMU and what glidecore's analysis says should come out.

One TOML file per scenario::

    description = "The flying snake settles on its stable node at pitch 0 deg (paper figure 5bi)"
    species = "snake"               # an id or a species file
    fmu = "fmi2-cs"                 # fmi2-cs | fmi3-cs | fmi3-me
    units = "rescaled"              # rescaled (the paper's units) | physical (SI, the species' sizes)
    start_time = 0.0                # optional, default 0
    stop_time = 40.0                # rescaled time units, or s
    step = 0.05                     # communication step
    hosts = ["fmpy", "libcosim"]    # optional, default ["fmpy"]; libcosim runs FMI 2 co-simulation only

    [initial]                       # the launch: velocities (rescaled or m/s), positions (default 0)
    vx = 0.8
    vz = -0.1
    z = 0.0                         # z > 0: a launch height, the ground at z = 0
    # or a launch the analysis computes: kind = "separatrix" (two launches across a saddle's stable
    # manifold, offset apart) or kind = "around_orbit" (just inside and just outside the unstable periodic
    # orbit around the focus at this pitch, offset relative to its size)

    [pitch]                         # the input, in degrees
    kind = "constant"               # constant | steps | ramp | table
    deg = 0.0                       # constant
    # steps: times = [0, 20], deg = [0, 2]          held between the times
    # ramp:  times = [0, 50, 100], deg = [0, 3, 0]  linear between the times
    # table: times = [...], deg = [...], interpolation = "linear" | "hold"

    [parameters]                    # optional: FMU parameters by name (mass, area, chord, rho, g, strict)
    strict = false

    [expect]                        # what to compare, computed by glidecore's analysis
    kind = "settle"                 # see :data:`EXPECT_KINDS`
    tolerance = 1e-6                # and the kind's own keys (rate_tolerance, ...)

Unknown keys, missing fields and wrong types raise
:class:`~glidecore.errors.DataFileError` naming the file and the key.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..checks import launch_velocity, pitch_deg
from ..errors import ParameterError
from ..io.limits import MAX_POINTS, check_size
from ..io.names import check_identifier, safe_identifier
from ..io.tables import file_error as _err
from ..io.tables import known_keys
from ..io.tomlfile import parse_toml, read_toml

FMU_KINDS = ("fmi2-cs", "fmi3-cs", "fmi3-me")
UNITS = ("rescaled", "physical")
HOSTS = ("fmpy", "libcosim")
PITCH_KINDS = ("constant", "steps", "ramp", "table")
#: expectation kind -> (required keys, optional keys with defaults)
EXPECT_KINDS = {
    # final state on the stable equilibrium (eq 2.9), decay rate Re(lambda) and, for a focus, Im(lambda) (eq 2.10)
    "settle": ((), {"tolerance": 1e-6, "rate_tolerance": 0.02}),
    # after the pitch input's last change, on the stable equilibrium at the final pitch
    "step": ((), {"tolerance": 1e-6}),
    # a slow ramp over the folds: the jumps happen at the fold pitches, the way back follows another branch
    "hysteresis": ((), {"tolerance_deg": None}),
    # two launches across a saddle's stable manifold end in different fates
    "separatrix": ((), {}),
    # a stable cycle: its period and glide-angle extremes equal the continued orbit's
    "limit_cycle": ((), {"tolerance": 0.01}),
    # inside the unstable orbit the glide converges to the focus, outside it does not
    "unstable_orbit": ((), {}),
    # touchdown time and distance equal glidecore.simulate with the ground event
    "landing": ((), {"tolerance": 1e-6}),
    # the FMU linearised by central differences (model exchange): poles (eq 2.10) and static gain
    "linearization": ((), {"pole_tolerance": 1e-6, "gain_tolerance": 1e-5, "pitches_deg": None}),
    # a PI controller FMU (designed with python-control) holds an equilibrium unstable at fixed pitch
    "closed_loop": ((), {"tolerance": 1e-4, "equilibrium": "saddle"}),
}
_TEXT_KEYS = {"equilibrium": ("saddle", "stable")}
_TOP = {"description", "species", "fmu", "units", "start_time", "stop_time", "step", "hosts", "initial", "pitch",
        "parameters", "expect", "name"}
_INITIAL = {"kind", "vx", "vz", "x", "z", "offset"}
_INITIAL_KINDS = ("velocity", "separatrix", "around_orbit")
_PITCH = {"kind", "deg", "times", "interpolation"}
_PARAMETERS = {"mass", "area", "chord", "rho", "g", "strict"}


@dataclass(frozen=True)
class PitchInput:
    """The pitch input: breakpoints ``times`` and values ``deg`` with ``interpolation`` 'linear' or 'hold'.

    A constant is one breakpoint. 'hold' keeps each value from its time until the next (right-continuous).
    """

    times: tuple
    deg: tuple
    interpolation: str = "hold"

    def rad_at(self, t: float) -> float:
        """The pitch at time ``t`` in radians (before the first breakpoint: its value; after the last: its value)."""
        ts, vs = self.times, self.deg
        i = bisect_right(ts, t) - 1
        if i < 0:
            return math.radians(vs[0])
        if i >= len(ts) - 1 or self.interpolation == "hold":
            return math.radians(vs[i])
        w = (t - ts[i]) / (ts[i + 1] - ts[i])
        return math.radians(vs[i] + w * (vs[i + 1] - vs[i]))

    def final_rad(self) -> float:
        return math.radians(self.deg[-1])

    def last_change(self) -> float:
        """The time after which the pitch no longer changes."""
        return float(self.times[-1])


@dataclass(frozen=True)
class Scenario:
    """One parsed scenario file (angles in the file in degrees; ``pitch`` works in radians)."""

    name: str
    path: str
    description: str
    species: str
    fmu: str
    units: str
    start_time: float
    stop_time: float
    step: float
    hosts: tuple
    initial: dict
    pitch: PitchInput
    parameters: dict
    expect: dict = field(default_factory=dict)

    @property
    def fmi(self) -> int:
        return 2 if self.fmu == "fmi2-cs" else 3

    @property
    def kind(self) -> str:
        """'cs' or 'me'."""
        return "me" if self.fmu.endswith("me") else "cs"

    def as_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "species": self.species, "fmu": self.fmu,
                "units": self.units, "stop_time": self.stop_time, "step": self.step, "hosts": list(self.hosts),
                "expect": dict(self.expect)}


def _num(path, key, value, positive=False, allow_none=False):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _err(path, f"{key} must be a finite number, got {value!r}")
    if positive and value <= 0:
        _err(path, f"{key} must be positive, got {value!r}")
    return float(value)


def _choice(path, key, value, choices):
    if value not in choices:
        _err(path, f"{key} must be one of {list(choices)}, got {value!r}")
    return value


def _numbers(path, key, value):
    if not isinstance(value, list) or not value:
        _err(path, f"{key} must be a non-empty list of numbers, got {value!r}")
    return tuple(_num(path, f"{key}[{i}]", v) for i, v in enumerate(value))


def _checked(path, fn, *args, **kwargs):
    """A validator of the command line (glidecore.checks) applied to a file's value: its message, the file named."""
    try:
        return fn(*args, **kwargs)
    except ParameterError as exc:
        _err(path, str(exc))


def _pitch_deg(path, key, value) -> float:
    return _checked(path, pitch_deg, _num(path, key, value), key)


def _pitch(path, t) -> PitchInput:
    known_keys(path, "[pitch]", t, _PITCH)
    if "kind" not in t:
        _err(path, "[pitch] needs kind = " + " | ".join(PITCH_KINDS))
    kind = _choice(path, "[pitch] kind", t["kind"], PITCH_KINDS)
    if "deg" not in t:
        _err(path, "[pitch] needs deg (degrees)")
    if kind == "constant":
        if "times" in t or "interpolation" in t:
            _err(path, "[pitch] kind = 'constant' takes only deg")
        return PitchInput((0.0,), (_pitch_deg(path, "[pitch] deg", t["deg"]),))
    if "times" not in t:
        _err(path, f"[pitch] kind = {kind!r} needs times (and deg at those times)")
    times, deg = _numbers(path, "[pitch] times", t["times"]), _numbers(path, "[pitch] deg", t["deg"])
    if len(times) != len(deg):
        _err(path, f"[pitch] times and deg differ in length ({len(times)} and {len(deg)})")
    if any(b <= a for a, b in zip(times, times[1:])):
        _err(path, "[pitch] times must be strictly increasing")
    deg = tuple(_pitch_deg(path, f"[pitch] deg[{i}]", d) for i, d in enumerate(deg))
    interpolation = {"steps": "hold", "ramp": "linear"}.get(kind)
    if kind == "table":
        interpolation = _choice(path, "[pitch] interpolation", t.get("interpolation", "linear"), ("linear", "hold"))
    elif "interpolation" in t:
        _err(path, f"[pitch] kind = {kind!r} implies its interpolation; give kind = 'table' to choose one")
    return PitchInput(times, deg, interpolation)


def _expect(path, t) -> dict:
    if "kind" not in t:
        _err(path, "[expect] needs kind = " + " | ".join(EXPECT_KINDS))
    kind = _choice(path, "[expect] kind", t["kind"], EXPECT_KINDS)
    required, optional = EXPECT_KINDS[kind]
    known_keys(path, "[expect]", t, {"kind", *required, *optional})
    out = {"kind": kind}
    for k in required:
        if k not in t:
            _err(path, f"[expect] kind = {kind!r} needs {k}")
    for k, default in optional.items():
        v = t.get(k, default)
        if k == "pitches_deg":
            out[k] = None if v is None else _numbers(path, f"[expect] {k}", v)
        elif k in _TEXT_KEYS:
            out[k] = _choice(path, f"[expect] {k}", v, _TEXT_KEYS[k])
        else:
            out[k] = _num(path, f"[expect] {k}", v, positive=True, allow_none=True)
    return out


def check_steps(path, start: float, stop: float, step: float) -> None:
    """Raise DataFileError naming ``path`` if the scenario has more communication steps than glide's limit
    (``MAX_POINTS``, :mod:`glidecore.io.limits`); for scenario files and the scenarios glide builds itself."""
    _checked(path, check_size, f"communication steps of the scenario ((stop_time - start_time) / step = "
                               f"{(stop - start) / step:.4g})", (stop - start) / step, MAX_POINTS, how=None)


def parse_scenario(text: str, path) -> Scenario:
    """Parse and check one scenario: TOML ``text`` (or its parsed table); ``path`` names it in errors and gives
    the default name."""
    t = parse_toml(text, path) if isinstance(text, str) else text
    known_keys(path, "the scenario", t, _TOP)
    for key in ("species", "fmu", "units", "stop_time", "step", "pitch", "expect"):
        if key not in t:
            _err(path, f"missing key {key!r}")
    if not isinstance(t["species"], str):
        _err(path, f"species must be a species id or file, got {t['species']!r}")
    fmu = _choice(path, "fmu", t["fmu"], FMU_KINDS)
    units = _choice(path, "units", t["units"], UNITS)
    start = _num(path, "start_time", t.get("start_time", 0.0))
    stop = _num(path, "stop_time", t["stop_time"], positive=True)
    step = _num(path, "step", t["step"], positive=True)
    if stop <= start:
        _err(path, f"stop_time {stop:g} must be after start_time {start:g}")
    check_steps(path, start, stop, step)
    hosts = t.get("hosts", ["fmpy"])
    if not isinstance(hosts, list) or not hosts:
        _err(path, f"hosts must be a list of {list(HOSTS)}, got {hosts!r}")
    hosts = tuple(_choice(path, "hosts", h, HOSTS) for h in hosts)
    if "libcosim" in hosts and fmu != "fmi2-cs":
        _err(path, "hosts: libcosim runs FMI 2 co-simulation only (fmu = 'fmi2-cs')")
    initial = dict(known_keys(path, "[initial]", t.get("initial", {}), _INITIAL))
    ikind = _choice(path, "[initial] kind", initial.pop("kind", "velocity"), _INITIAL_KINDS)
    init = {"kind": ikind}
    if ikind == "velocity":
        for k in ("vx", "vz"):
            if k not in initial:
                _err(path, f"[initial] needs {k} (velocity, {'rescaled' if units == 'rescaled' else 'm/s'})")
        for k in ("vx", "vz", "x", "z"):
            init[k] = _num(path, f"[initial] {k}", initial.get(k, 0.0))
        _checked(path, launch_velocity, (init["vx"], init["vz"]), "[initial] (vx, vz)")
        if "offset" in initial:
            _err(path, "[initial] offset belongs to kind = 'separatrix' or 'around_orbit'")
    else:
        extra = sorted(set(initial) - {"offset"})
        if extra:
            _err(path, f"[initial] kind = {ikind!r} computes the launch; remove {extra}")
        init["offset"] = _num(path, "[initial] offset", initial.get("offset", 1e-4), positive=True)
    params = dict(known_keys(path, "[parameters]", t.get("parameters", {}), _PARAMETERS))
    for k, v in params.items():
        if k == "strict":
            if not isinstance(v, bool):
                _err(path, f"[parameters] strict must be true or false, got {v!r}")
        else:
            params[k] = _num(path, f"[parameters] {k}", v, positive=True)
    if units == "rescaled" and set(params) - {"strict"}:
        _err(path, "[parameters] sizes (mass, area, ...) apply to units = 'physical' only")
    name = (check_identifier(t["name"], path, "name") if "name" in t
            else safe_identifier(Path(str(path)).stem, "scenario"))
    desc = t.get("description", "")
    if not isinstance(desc, str) or len(desc) > 4000:
        _err(path, "description must be a string of at most 4000 characters")
    return Scenario(name, str(path), desc, t["species"], fmu, units, start, stop, step, hosts, init,
                    _pitch(path, known_keys(path, "[pitch]", t["pitch"], _PITCH)),
                    params, _expect(path, t["expect"] if isinstance(t["expect"], dict) else
                                    _err(path, "[expect] must be a table")))


def load_scenario(path) -> Scenario:
    """A scenario from a ``.toml`` file."""
    return parse_scenario(read_toml(path, "scenario file"), Path(path))


def library() -> dict[str, Scenario]:
    """The scenarios shipped with glide (``glidecore/scenarios/library/*.toml``), by name."""
    folder = resources.files("glidecore.scenarios") / "library"
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            sc = parse_scenario(entry.read_text(encoding="utf-8"), f"scenarios/library/{entry.name}")
            out[sc.name] = sc
    return out
