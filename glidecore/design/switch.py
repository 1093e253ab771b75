"""The switch scenario of a design with a hysteresis window: the designed FMU in fmpy and libcosim.

For a bistable target with folds at p1 < p2, the two designed states are A, a stable equilibrium target at a
pitch pA <= p1 (else the lower branch at its ``lower_from_deg``), and B, one at pB >= p2 (else the upper
branch at ``upper_to_deg``). The generated scenario (:func:`switch_scenario`, a
:class:`~glidecore.scenarios.spec.Scenario` built as an object; written for the user as a scenario file of
the ordinary format, ``scenarios/switch_<id>.toml``, which ``glide scenarios run`` replays with its ``step``
check) launches the FMU on A, holds pA, steps the pitch to pB (beyond the window: A's branch has ended at the
fold p2, so the glide must move to B) and back to pA (B's branch ends at p1: back to A). :func:`run_switch` runs it on
every host and checks that the glide sits on A before the first step, on B before the second and on A at
the end, each to ``GAMMA_TOL_DEG``; it measures the settling time after each step (until the glide angle
stays within ``SETTLE_DEG`` of the state's) and the pitch actuation of the steps. A second run ramps the
pitch slowly from pA to pB and back: the glide angle jumps where it passes each fold (plus the slow-passage
delay of a saddle-node, ``lag = K rate^(2/3)``), which measures the actuation the switch really needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .output import _toml_string

DEG = 180.0 / math.pi
#: the glide must sit on the designed state to this much before each step and at the end (deg)
GAMMA_TOL_DEG = 0.05
#: settling: the glide angle stays within this much of the state's (deg)
SETTLE_DEG = 0.1
#: the ramp's jumps must lie this close to the folds: up to LAG_MAX_DEG past them, never before by more than
#: EARLY_DEG
LAG_MAX_DEG = 1.0
EARLY_DEG = 0.05


@dataclass
class SwitchResult:
    """The switch scenario on one host."""

    host: str
    fmu: str
    passed: bool
    expected: dict
    measured: dict
    runs: list = field(default_factory=list)  # (label, Run)
    note: str = ""

    def as_dict(self) -> dict:
        return {"host": self.host, "fmu": self.fmu, "passed": bool(self.passed), "expected": self.expected,
                "measured": self.measured, "note": self.note}


def states(spec, model) -> tuple[dict, dict] | None:
    """(A, B): the designed states either side of the first bistable target's window, as
    {name, pitch_deg, gamma_deg, vx, vz} from ``model``'s equilibria (None without a bistable target)."""
    from ..analysis.equilibria import equilibria

    t = spec.bistable()
    if t is None:
        return None
    p1, p2 = t.values["pitch_deg"]
    stable = [x for x in spec.targets if x.kind == "equilibrium" and x.values["type"].startswith("stable")]
    lo = sorted([x for x in stable if x.values["pitch_deg"] <= p1], key=lambda x: -x.values["pitch_deg"])
    hi = sorted([x for x in stable if x.values["pitch_deg"] >= p2], key=lambda x: x.values["pitch_deg"])

    def state(target, pitch, which):
        eqs = [e for e in equilibria(model, math.radians(pitch)) if e.type.startswith("stable")]
        if not eqs:
            return None
        if target is not None:
            e = min(eqs, key=lambda q: abs(q.gamma * DEG - target.values["gamma_deg"]))
            name = target.name
        else:
            e = min(eqs, key=lambda q: q.gamma) if which == "lower" else max(eqs, key=lambda q: q.gamma)
            name = f"{t.name} ({which} branch)"
        return {"name": name, "pitch_deg": float(pitch), "gamma_deg": e.gamma * DEG, "vx": e.vx, "vz": e.vz,
                "type": e.type}

    a = state(lo[0] if lo else None, lo[0].values["pitch_deg"] if lo else t.values["lower_from_deg"], "lower")
    b = state(hi[0] if hi else None, hi[0].values["pitch_deg"] if hi else t.values["upper_to_deg"], "upper")
    if a is None or b is None:
        return None
    return a, b


def _launch(a: dict) -> dict:
    """The launch of the switch scenarios: on state A (as a scenario file's parsed [initial] table)."""
    return {"kind": "velocity", "vx": float(a["vx"]), "vz": float(a["vz"]), "x": 0.0, "z": 0.0}


def _scenario(name: str, description: str, species_ref: str, spec, a: dict, stop: float, hosts, pitch):
    """A Scenario object of the designed FMU (FMI 2 co-simulation, rescaled units) launched on A, with the step
    check; the name and the number of steps checked as a scenario file's would be."""
    from ..errors import ParameterError
    from ..io.names import check_identifier
    from ..scenarios.spec import HOSTS, Scenario, check_steps

    path = f"{name}.toml"
    check_identifier(name, path, "name")
    bad = [h for h in hosts if h not in HOSTS]
    if bad:
        raise ParameterError(f"switch scenario: unknown host(s) {bad}; the hosts are {list(HOSTS)}")
    step = float(spec.scenario["step"])
    check_steps(path, 0.0, float(stop), step)
    return Scenario(name, path, description, species_ref, "fmi2-cs", "rescaled", 0.0, float(stop), step,
                    tuple(hosts), _launch(a), pitch, {}, {"kind": "step", "tolerance": 1e-6})


def switch_scenario(spec, species_ref: str, a: dict, b: dict, hosts=None):
    """The switch scenario as a :class:`~glidecore.scenarios.spec.Scenario`: launched on A, pitch pA held,
    stepped to pB after ``hold`` and back after ``2 hold`` (written as a scenario file by :func:`scenario_text`)."""
    from ..scenarios.spec import PitchInput

    hold = spec.scenario["hold"]
    desc = (f"{spec.name}: the designed switch: launched on {a['name']} ({a['gamma_deg']:.2f} deg at pitch "
            f"{a['pitch_deg']:g} deg), pitch stepped to {b['pitch_deg']:g} deg ({b['name']}, {b['gamma_deg']:.2f} deg) "
            f"and back (generated by glide design)")
    pitch = PitchInput((0.0, float(hold), float(2 * hold)),
                       (float(a["pitch_deg"]), float(b["pitch_deg"]), float(a["pitch_deg"])), "hold")
    return _scenario(f"switch_{spec.name}", desc, species_ref, spec, a, 3 * hold, hosts or spec.scenario["hosts"],
                     pitch)


def scenario_text(spec, species_ref: str, a: dict, b: dict, hosts=None) -> str:
    """The switch scenario (:func:`switch_scenario`) as a scenario file of the ordinary format, which
    :func:`glidecore.scenarios.spec.parse_scenario` reads back as the same Scenario."""
    sc = switch_scenario(spec, species_ref, a, b, hosts)
    return "\n".join([
        "# Generated by `glide design`: the switch between the two designed glides. `glide scenarios run` replays it",
        "# with its step check when run from the folder of the species file (cd OUT/NAME; glide scenarios run",
        "# scenarios/THIS.toml); `glide design` checks it more strictly.",
        f"name = {_toml_string(sc.name)}",
        f"description = {_toml_string(sc.description)}",
        f"species = {_toml_string(sc.species)}",
        f"fmu = {_toml_string(sc.fmu)}",
        f"units = {_toml_string(sc.units)}",
        f"stop_time = {sc.stop_time!r}",
        f"step = {sc.step!r}",
        "hosts = [" + ", ".join(_toml_string(h) for h in sc.hosts) + "]",
        "",
        "[initial]",
        f"vx = {sc.initial['vx']!r}",
        f"vz = {sc.initial['vz']!r}",
        "",
        "[pitch]",
        'kind = "steps"',
        "times = [" + ", ".join(repr(t) for t in sc.pitch.times) + "]",
        "deg = [" + ", ".join(repr(d) for d in sc.pitch.deg) + "]",
        "",
        "[expect]",
        f"kind = {_toml_string(sc.expect['kind'])}",
        "tolerance = 1e-6",  # = sc.expect['tolerance'] (the test checks that the file reads back as ``sc``)
        "",
    ])


def ramp_scenario(spec, species_ref: str, a: dict, b: dict):
    """The slow ramp out and back (a Scenario object, not written): pA held, ramped to pB, held, ramped back;
    returns (the Scenario, its breakpoints)."""
    from ..scenarios.spec import PitchInput

    sc = spec.scenario
    rate = sc["ramp_rate_deg"]
    hold = sc["hold"]
    tr = abs(b["pitch_deg"] - a["pitch_deg"]) / rate
    times = [0.0, hold, hold + tr, 2 * hold + tr, 2 * hold + 2 * tr, 3 * hold + 2 * tr]
    deg = [a["pitch_deg"], a["pitch_deg"], b["pitch_deg"], b["pitch_deg"], a["pitch_deg"], a["pitch_deg"]]
    pitch = PitchInput(tuple(float(t) for t in times), tuple(float(d) for d in deg), "linear")
    return _scenario(f"switch_ramp_{spec.name}", "", species_ref, spec, a, times[-1], ("fmpy",), pitch), times


def _settling(t, gamma_deg, target_deg, t_from, t_to) -> float:
    """Time from ``t_from`` after which the glide angle stays within SETTLE_DEG of ``target_deg`` until ``t_to``."""
    sel = (t >= t_from) & (t < t_to)
    tt, g = t[sel], gamma_deg[sel]
    far = np.flatnonzero(np.abs(g - target_deg) > SETTLE_DEG)
    if far.size == 0:
        return 0.0
    if far[-1] + 1 >= tt.size:
        return math.inf
    return float(tt[far[-1] + 1] - t_from)


def _at(run, time_):
    i = int(np.searchsorted(run.t, time_ - 1e-9, side="right")) - 1
    return float(run["gamma"][max(i, 0)] * DEG)


def _jump(run, t0, t1):
    sel = (run.t >= t0) & (run.t <= t1)
    if sel.sum() < 3:
        return math.nan
    dg = np.abs(np.gradient(run["gamma"], run.t))
    i = np.flatnonzero(sel)[int(np.argmax(dg[sel]))]
    return float(run["pitch"][i] * DEG)


def run_switch(spec, species_path, model, hosts=None, folder=None, kinds=("python", "native")) -> list[SwitchResult]:
    """The switch scenario (and its slow ramp) on every host, for each FMU kind: the Python-based FMI 2 FMU
    ('python') and the native one ('native'); one result per (kind, host)."""
    from ..fmu.build import cached_fmu
    from ..scenarios.hosts import HOST_RUNNERS

    st = states(spec, model)
    if st is None:
        return []
    a, b = st
    from ..analysis.bifurcation import critical_points
    from .verify import bistable_folds

    pair = bistable_folds(spec, spec.bistable(), critical_points(model))
    if pair is None:
        return []
    p2, p1 = pair[0].pitch * DEG, pair[1].pitch * DEG  # the written species' folds (the wanted ones, or free)
    ref = str(species_path)
    sc = switch_scenario(spec, ref, a, b, hosts)
    ramp, times = ramp_scenario(spec, ref, a, b)
    hold = spec.scenario["hold"]
    out = []
    for kind in kinds:
        if kind == "native":
            from ..fmu.native import cached_native_fmu

            fmu = cached_native_fmu(ref, 2, folder=folder)
        else:
            fmu = cached_fmu(ref, 2, folder=folder)
        for host in hosts or spec.scenario["hosts"]:
            out.append(_one(HOST_RUNNERS[host], host, fmu, sc, ramp, times, hold, a, b, p1, p2, spec))
    return out


def _one(runner, host, fmu, sc, ramp, times, hold, a, b, p1, p2, spec) -> SwitchResult:
    run = runner(fmu, sc, sc.initial)
    rr = runner(fmu, ramp, ramp.initial)
    g = run["gamma"] * DEG
    before1, before2, end = _at(run, hold), _at(run, 2 * hold), float(g[-1])
    up, down = _jump(rr, times[1], times[2]), _jump(rr, times[3], times[4])
    settle_up = _settling(run.t, g, b["gamma_deg"], hold, 2 * hold)
    settle_down = _settling(run.t, g, a["gamma_deg"], 2 * hold, 3 * hold + 1.0)
    ok_states = (abs(before1 - a["gamma_deg"]) <= GAMMA_TOL_DEG and abs(before2 - b["gamma_deg"]) <= GAMMA_TOL_DEG
                 and abs(end - a["gamma_deg"]) <= GAMMA_TOL_DEG)
    ok_ramp = (p2 - EARLY_DEG <= up <= p2 + LAG_MAX_DEG) and (p1 - LAG_MAX_DEG <= down <= p1 + EARLY_DEG)
    ok = (ok_states and ok_ramp and run.ended == "stop time" and rr.ended == "stop time"
          and bool(np.all(run["in_range"])) and math.isfinite(settle_up) and math.isfinite(settle_down))
    expected = {"state_a": a["name"], "gamma_a_deg": a["gamma_deg"], "pitch_a_deg": a["pitch_deg"],
                "state_b": b["name"], "gamma_b_deg": b["gamma_deg"], "pitch_b_deg": b["pitch_deg"],
                "fold_up_deg": p2, "fold_down_deg": p1, "gamma_tolerance_deg": GAMMA_TOL_DEG,
                "settle_deg": SETTLE_DEG, "ramp_rate_deg_per_time": spec.scenario["ramp_rate_deg"]}
    measured = {"gamma_before_step_up_deg": before1, "gamma_before_step_down_deg": before2,
                "gamma_end_deg": end, "actuation_up_deg": b["pitch_deg"] - a["pitch_deg"],
                "actuation_down_deg": a["pitch_deg"] - b["pitch_deg"],
                "settling_time_up": settle_up, "settling_time_down": settle_down,
                "ramp_switch_up_at_pitch_deg": up, "ramp_switch_down_at_pitch_deg": down,
                "ramp_actuation_up_deg": up - a["pitch_deg"], "ramp_actuation_down_deg": b["pitch_deg"] - down,
                "left_data_range": not bool(np.all(run["in_range"]) and np.all(rr["in_range"]))}
    note = "" if ok else ("the glide did not reach the designed states" if not ok_states else
                          "the ramp's switches are not at the folds" if not ok_ramp else "the run did not finish")
    return SwitchResult(host, Path(fmu).name, bool(ok), expected, measured, [("steps", run), ("ramp", rr)], note)


def write_runs(folder: Path, spec, results: list[SwitchResult]) -> list[str]:
    """Each run's outputs as CSV (``switch_<id>__<host>_<steps|ramp>.csv``); returns the file names."""
    from ..io.output import output_folder, write_atomic
    from ..io.paths import under

    out = output_folder(folder)
    names = []
    for r in results:
        for label, run in r.runs:
            kind = "native" if "_native_" in r.fmu else "python"
            p = write_atomic(under(out, f"switch_{spec.name}__{kind}_{r.host}_{label}.csv"), run.csv_text())
            names.append(p.name)
    return names
