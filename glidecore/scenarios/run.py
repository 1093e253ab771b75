"""Run scenarios on the glide FMUs in fmpy and libcosim, compare with the analysis, write CSVs and plots."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..fmu.build import cached_fmu
from ..io.jsonfile import plain as _plain
from ..io.output import output_folder, write_atomic
from ..io.paths import under
from .checks import CHECKS, Outcome
from .hosts import HOST_RUNNERS, Run
from .spec import Scenario, library, load_scenario


@dataclass
class ScenarioResult:
    """One scenario on one host: passed or not, expected vs measured, and the files written."""

    name: str
    species: str
    host: str
    fmi: str
    passed: bool
    expected: dict
    measured: dict
    tolerance: dict
    csv: list = field(default_factory=list)
    plot: list = field(default_factory=list)
    note: str = ""

    def as_dict(self) -> dict:
        """JSON-ready (one item of ``glide scenarios run --json``)."""
        return {"name": self.name, "species": self.species, "host": self.host, "fmi": self.fmi,
                "passed": self.passed, "expected": _plain(self.expected), "measured": _plain(self.measured),
                "tolerance": _plain(self.tolerance), "csv": self.csv, "plot": self.plot, "note": self.note}


class _Launcher:
    """What a check calls to run one launch: the FMU, the host, and the scenario's units for the launch."""

    def __init__(self, scenario: Scenario, host: str, fmu: Path):
        self.scenario, self.host, self.fmu = scenario, host, fmu
        self.runs: list[Run] = []

    def __call__(self, launch: dict, stop_time=None) -> Run:
        run = HOST_RUNNERS[self.host](self.fmu, self.scenario, launch, stop_time)
        self.runs.append(run)
        return run


def _plot_png(scenario: Scenario, runs: list[Run], outcome: Outcome) -> bytes:
    from matplotlib.figure import Figure

    from ..io.output import figure_png

    units = "rescaled" if scenario.units == "rescaled" else "s"
    vunit = "rescaled" if scenario.units == "rescaled" else "m/s"
    fig = Figure(figsize=(10, 3.6))
    a1, a2, a3 = fig.subplots(1, 3)
    for k, r in enumerate(runs):
        lab = r.label or (f"run {chr(97 + k)}" if len(runs) > 1 else "FMU")
        lw = 1.2 + 1.6 * (len(runs) - 1 - k)  # earlier runs wider, underneath: runs that coincide all show
        line, = a1.plot(r.t, np.degrees(r["gamma"]), lw=lw, label=f"glide angle, {lab}", zorder=2 + k)
        a1.plot(r.t, np.degrees(r["pitch"]), "--", lw=max(1.0, lw - 0.2), color=line.get_color(),
                label=f"pitch, {lab}", zorder=2 + k)
        a2.plot(r.t, r["v"], lw=lw, color=line.get_color(), label=lab, zorder=2 + k)
        a3.plot(r["vx"], r["vz"], lw=lw, color=line.get_color(), label=lab, zorder=2 + k)
        a3.plot(r["vx"][0], r["vz"][0], "o", ms=4, color=line.get_color())
    for key in ("gamma_deg", "final_gamma_deg", "end_gamma_deg"):
        if isinstance(outcome.expected.get(key), float):
            a1.axhline(outcome.expected[key], color="0.3", lw=0.8, ls=":", label=f"expected ({key})")
    a1.set_xlabel(f"time ({units})")
    a1.set_ylabel("angle (deg)")
    a2.set_xlabel(f"time ({units})")
    a2.set_ylabel(f"speed ({vunit})")
    a3.set_xlabel(f"horizontal velocity vx ({vunit})")
    a3.set_ylabel(f"vertical velocity vz ({vunit})")
    a3.set_title("velocity polar diagram (o: launch)", fontsize=9)
    for a in (a1, a2, a3):
        a.grid(alpha=0.3)
        a.legend(fontsize=7, frameon=False)
    fig.suptitle(f"{scenario.name}: {'passed' if outcome.passed else 'FAILED'}", fontsize=10)
    fig.tight_layout()
    return figure_png(fig)


def run_scenario(scenario: Scenario, host: str, out_dir=None, fmu_folder=None, native: bool = False) -> ScenarioResult:
    """Build (or reuse) the FMU, run the scenario's check on ``host``, write its CSVs and plot into ``out_dir``.

    ``native``: run it on the native FMU (generated C, :mod:`glidecore.fmu.native`) of the same FMI version
    instead of the Python-based one."""
    if native:
        from ..fmu.native import cached_native_fmu

        fmu = cached_native_fmu(scenario.species, scenario.fmi, folder=fmu_folder)
    else:
        fmu = cached_fmu(scenario.species, scenario.fmi, folder=fmu_folder)
    launcher = _Launcher(scenario, host, fmu)
    outcome = CHECKS[scenario.expect["kind"]](scenario, launcher)
    res = ScenarioResult(scenario.name, scenario.species, host, scenario.fmu, outcome.passed, outcome.expected,
                         outcome.measured, outcome.tolerance, note=outcome.note)
    if out_dir is not None and launcher.runs:
        out = output_folder(out_dir)
        for k, r in enumerate(launcher.runs):
            suffix = "" if len(launcher.runs) == 1 else f"_{chr(97 + k)}"
            p = write_atomic(under(out, f"{scenario.name}__{host}{suffix}.csv"), r.csv_text())
            res.csv.append(p.name)
        p = write_atomic(under(out, f"{scenario.name}__{host}.png"), _plot_png(scenario, launcher.runs, outcome))
        res.plot.append(p.name)
    return res


def select(names=None) -> list[Scenario]:
    """Scenarios by name from the library, or from .toml paths; all of the library by default."""
    lib = library()
    if not names:
        return list(lib.values())
    out = []
    for n in names:
        if n in lib:
            out.append(lib[n])
        elif str(n).endswith(".toml"):
            out.append(load_scenario(n))
        else:
            from ..errors import ParameterError

            raise ParameterError(f"unknown scenario {n!r}: see `glide scenarios list` (or give a .toml file)")
    return out


def run_scenarios(names=None, hosts=("fmpy", "libcosim"), out_dir=None, progress: bool = False,
                  fmu_folder=None, native: bool = False) -> list[ScenarioResult]:
    """Every selected scenario on every requested host it names."""
    from tqdm import tqdm

    jobs = [(s, h) for s in select(names) for h in s.hosts if h in hosts]
    return [run_scenario(s, h, out_dir, fmu_folder, native)
            for s, h in tqdm(jobs, desc="scenarios", unit="run", disable=not progress)]


def run_scenarios_as_dicts(names, host: str, out_dir=None) -> list[dict]:
    """:func:`run_scenarios` of ``names`` on one ``host``, as JSON-ready dicts (the items of ``glide scenarios
    run --json``): what the report's worker process returns (:func:`glidecore.io.processes.run_isolated`)."""
    return [r.as_dict() for r in run_scenarios(names, hosts=(host,), out_dir=out_dir)]
