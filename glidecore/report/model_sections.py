"""The sections of a species page on the model outside glide's analysis: its FMUs (Python and native C) with
the results of its scenarios, and its physical units (the scales of eq 2.5-2.8, figure 8 with epsilon)."""

from __future__ import annotations

import shutil
from pathlib import Path

from ..errors import GlideError
from . import species_figures as sf


#: the scaled speeds and times converted to physical units on every page
UNIT_SPEEDS = (0.25, 0.5, 1.0, 1.5)

UNIT_TIMES = (1.0, 10.0, 30.0)

#: seconds the scenarios of one species on one host may take in their worker process
SCENARIO_TIMEOUT = 900.0


def fmu_section(sp, files_dir: Path, data_dir=None, hosts=None) -> dict:
    """The species' FMUs (FMI 2 and 3) copied into ``files_dir``, their variables, and its scenarios' results
    (run by the scenario library in a worker process: an FMU's Python runtime is never loaded into this
    process)."""
    from fmpy import read_model_description

    from ..fmu.build import cached_fmu
    from ..io.processes import run_isolated
    from ..scenarios.run import run_scenarios_as_dicts
    from ..scenarios.spec import library

    def entry(fmi, dst, extra=()):
        md = read_model_description(str(dst))
        return {"fmi": fmi, "file": dst.name, "bytes": dst.stat().st_size, "version": md.fmiVersion,
                "kinds": [k for k, v in (("co-simulation", md.coSimulation), ("model exchange", md.modelExchange))
                          if v] + list(extra),
                "variables": [{"name": v.name, "causality": v.causality, "unit": v.unit or "",
                               "description": v.description or "", "start": v.start} for v in md.modelVariables]}

    fmus = []
    for fmi in (2, 3):
        dst = files_dir / f"{sp.id}_fmi{fmi}.fmu"
        shutil.copyfile(cached_fmu(sp, fmi, data_dir), dst)
        fmus.append(entry(fmi, dst))
    from ..errors import OutputError
    from ..fmu.native import cached_native_fmu

    native_note = ""
    try:  # the same model as generated C (CS + ME), for hosts without Python; built once per content hash
        for fmi in (2, 3):
            dst = files_dir / f"{sp.id}_native_fmi{fmi}.fmu"
            shutil.copyfile(cached_native_fmu(sp, fmi, data_dir), dst)
            fmus.append(entry(fmi, dst, ["native C, no Python needed"]))
    except OutputError as exc:  # no C compiler here: the page says so
        native_note = f"No native FMU: {exc}"
    scen = [s for s in library().values() if s.species == sp.id]
    results = []
    if scen:
        out = files_dir / "scenarios"
        out.mkdir(exist_ok=True)
        first = {s.name: (hosts or s.hosts)[0] for s in scen}
        runs = {}
        for host in sorted(set(first.values())):
            names = [n for n, h in first.items() if h == host]
            for r in run_isolated(run_scenarios_as_dicts, names, host, str(out), timeout=SCENARIO_TIMEOUT,
                                  what=f"the scenarios of {sp.id} on {host}"):
                runs[r["name"]] = r
        for s in scen:
            r = runs[s.name]
            plots = [sf_png(out / p) for p in r["plot"]]
            for p in r["plot"]:  # embedded in the page: the file would only double its weight
                (out / p).unlink()
            csv = [f"scenarios/{gzipped(out / c).name}" for c in r["csv"]]
            results.append({"name": s.name, "description": s.description, "host": r["host"], "fmi": r["fmi"],
                            "passed": r["passed"], "expected": r["expected"], "measured": r["measured"],
                            "tolerance": r["tolerance"], "csv": csv, "plots": plots})
    return {"fmus": fmus, "scenarios": results, "native_note": native_note}


def gzipped(path: Path) -> Path:
    """``path`` replaced by ``path.gz`` (gzip level 6, no time stamp: the same CSV gives the same bytes), about
    a third of a scenario CSV's size; pandas.read_csv and numpy.loadtxt read it as it is."""
    import gzip

    dst = path.with_name(path.name + ".gz")
    with open(path, "rb") as src, open(dst, "wb") as raw, gzip.GzipFile(filename="", mode="wb", compresslevel=6,
                                                                        fileobj=raw, mtime=0) as gz:
        shutil.copyfileobj(src, gz)
    path.unlink()
    return dst


def sf_png(path: Path) -> str:
    import base64

    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def epsilon_plot(epsilon, name, key, data_dir=None) -> dict:
    """Figure 8 with ``epsilon`` marked, or {'na': why} when the scaling table cannot be read."""
    try:
        return sf.embed(sf.epsilon_figure(epsilon, name, data_dir), key)
    except GlideError as exc:
        return {"na": f"Figure 8 needs the scaling table: {exc}", "html": ""}


def units_section(sp, model, data_dir=None) -> dict:
    try:
        phys = sp.physical_defaults(data_dir)
    except GlideError as exc:
        return {"na": str(exc), "figure": epsilon_plot(None, sp.name, f"{sp.id}-eps", data_dir)}
    sc = phys.scales()
    from ..analysis.equilibria import equilibria

    eqs = equilibria(model, 0.0)
    speeds = [{"what": f"{v:g}", "rescaled": v, "physical": float(sc.to_physical("velocity", v))} for v in UNIT_SPEEDS]
    speeds += [{"what": f"{e.type} at pitch 0 (speed {e.v:.4f})", "rescaled": e.v,
                "physical": float(sc.to_physical("velocity", e.v))} for e in eqs]
    times = [{"what": f"{t:g}", "rescaled": t, "physical": float(sc.to_physical("time", t))} for t in UNIT_TIMES]
    return {"physical": phys.as_dict(), "velocity_scale": sc.velocity, "time_scale": sc.time,
            "length_scale": sc.length, "speeds": speeds, "times": times,
            "figure": epsilon_plot(phys.epsilon, sp.name, f"{sp.id}-eps", data_dir)}
