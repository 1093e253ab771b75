"""``glide design``: the whole pipeline of one design file.

1. **solve** the design (:mod:`glidecore.design.solve`: every start a task, serial or on Dask), keeping the best
   start whose curves glide's analysis finds meet every target;
2. the designed curves as a **species** of their own (:mod:`glidecore.design.output`), made in memory as
   loading its file makes any user species (the points it writes, the same fit), never written and read back;
3. **verify** every target and limit with glide's ordinary analysis of that species
   (:mod:`glidecore.design.verify`), then write it (the species file, its CSV and the design file);
4. **robustness**: how often each target survives smooth random perturbations of the written curves;
5. **FMUs** of the design (Python-based FMI 2 and 3, native FMI 2 and 3) -- with an output folder;
6. the **switch scenario** of a bistable design in fmpy and libcosim (:mod:`glidecore.design.switch`);
7. the **report**: the species' ordinary report page (:func:`glidecore.report.build.build_reports`) and the
   design's own page (curves before and after, the bifurcation diagram and the VPDs with the targets wanted
   and achieved, the tables) -- with an output folder.

Everything is written under a staging folder ``OUT/.NAME.XXXXXXXX.staging`` (made by ``mkdtemp``: a link
planted at a staging name is never followed or deleted) and moved to ``OUT/NAME`` at the end,
which then holds the last run's outcome: the species, its provenance and the results when every target is
met; only ``NAME_FAILED.json`` when the design is infeasible or its verification or switch fails (nothing
that looks like a success). Without an output folder nothing is kept (the FMU cache apart).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from .. import __version__
from ..errors import OutputError
from ..io.output import output_folder, write_atomic
from ..io.paths import under
from . import output as O
from .solve import Infeasible, extras_report, infeasibility, prepare, solve
from .spec import resolve
from .curves import curve_change
from .verify import all_met, robustness, verify

STAGES = ("solve", "verify", "robustness", "fmu", "switch", "report")
#: stages that make files and so run only with an output folder
NEED_OUT = ("fmu", "report")
MARKERS = ("_design.json", "_FAILED.json")


@dataclass
class DesignResult:
    """What :func:`run_design` found and wrote. ``status``: 'met'; 'infeasible' (proved: a certificate names
    the conflicting rows); 'not found' (no start met the constraints, no proof that none exists); 'not met'
    (the verification by glide's analysis failed, after the refinement rounds); or 'switch failed'."""

    name: str
    status: str
    spec_path: str
    sha256: str
    solver: dict = field(default_factory=dict)
    extras: list = field(default_factory=list)
    change: dict = field(default_factory=dict)
    verification: list = field(default_factory=list)
    robustness: dict | None = None
    switch: list = field(default_factory=list)
    infeasible: Infeasible | None = None
    files: list = field(default_factory=list)
    folder: str | None = None
    seconds: dict = field(default_factory=dict)
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "met"

    def _repr_html_(self) -> str:
        """The status, the solver's counts, the change of the curves, the verification rows, robustness and the
        switch scenario (what Jupyter shows; :mod:`glidecore.design.html`)."""
        from .html import design_html

        return design_html(self)

    def as_dict(self) -> dict:
        return {"name": self.name, "status": self.status, "design_file": Path(self.spec_path).name,
                "design_sha256": self.sha256, "glide_version": __version__, "solver": self.solver,
                "extras": self.extras, "change": self.change,
                "verification": [r.as_dict() for r in self.verification],
                "robustness": self.robustness, "switch": [s.as_dict() for s in self.switch],
                "infeasible": None if self.infeasible is None else self.infeasible.as_dict(),
                "files": self.files, "seconds": self.seconds, "message": self.message}


def _stage_bar(stages, progress):
    from tqdm import tqdm

    return tqdm(total=len(stages), desc="design", unit="stage", disable=not progress, leave=False)


def _own_folder(path: Path, name: str) -> bool:
    """Whether ``path`` is a folder a previous ``glide design`` of ``name`` made (it holds one of its markers)."""
    return path.is_dir() and any((path / f"{name}{m}").is_file() for m in MARKERS)


def run_design(design, out=None, executor: str = "serial", workers=None, scheduler=None, progress: bool = False,
               skip=(), starts: int | None = None, force: bool = False, robustness_samples: int | None = None,
               data_dir=None) -> DesignResult:
    """Run the pipeline (module docstring) on ``design`` (a DesignSpec, a path or an example's name)."""
    spec = resolve(design)
    skip = set(skip)
    unknown = skip - set(STAGES)
    if unknown:
        from ..errors import ParameterError

        raise ParameterError(f"unknown stage(s) to skip {sorted(unknown)}; the stages are {list(STAGES)}")
    stages = [s for s in STAGES if s not in skip and (out is not None or s not in NEED_OUT)]
    if spec.bistable() is None and "switch" in stages:
        stages.remove("switch")
    res = DesignResult(spec.name, "met", spec.path, spec.sha256)
    out_dir = final = None
    if out is not None:
        out_dir = output_folder(out)
        if (Path(out_dir) / spec.name).is_symlink():
            raise OutputError(f"{str(Path(out_dir) / spec.name)!r} is a symbolic link: glide design never writes "
                              "through or deletes a link; give another --out or remove the link")
        final = under(out_dir, spec.name)
        if final.exists() and not _own_folder(final, spec.name):
            raise OutputError(f"{str(final)!r} exists and was not made by glide design for {spec.name!r}: give "
                              "another --out or remove it")
        # a fresh folder of this run (mkdtemp: a name nobody could have put a link at; a link found is left alone)
        staging = Path(tempfile.mkdtemp(prefix=f".{spec.name}.", suffix=".staging", dir=out_dir))
        mask = os.umask(0)
        os.umask(mask)
        staging.chmod(0o777 & ~mask)  # mkdtemp makes 0700; the design's folder gets the usual permissions
        tmp = None
    else:
        tmp = tempfile.TemporaryDirectory(prefix="glide_design_")
        staging = Path(tmp.name)
    bar = _stage_bar(stages, progress)
    try:
        _pipeline(spec, res, staging, stages, executor, workers, scheduler, progress, starts, force,
                  robustness_samples, data_dir, bar)
        if out is not None:
            _finish(spec, res, staging, final)
    finally:
        bar.close()
        if tmp is not None:
            tmp.cleanup()
        elif staging.exists():
            shutil.rmtree(staging)
    return res


def _tick(bar, res, stage, t0):
    res.seconds[stage] = time.perf_counter() - t0
    bar.update(1)


def _pipeline(spec, res, folder, stages, executor, workers, scheduler, progress, starts, force, samples, data_dir,
              bar):
    from .solve import base_model

    t0 = time.perf_counter()
    bar.set_description("design: solve")
    problem = prepare(spec, data_dir, force)
    base, base_sp = base_model(spec, data_dir)
    rejected_rows = {}

    def accept(model):
        """A feasible start is kept only if glide's analysis of its curves meets every target (basins too)."""
        rows = verify(spec, model, base)
        if all_met(rows):
            return True, []
        rejected_rows["last"] = rows
        return False, [(r.target, f"{r.what}: wanted {r.wanted}, achieved {r.achieved}", None, "") for r in rows
                       if not r.met]

    sol = solve(spec, problem, executor, workers, scheduler, progress, data_dir, force, starts, accept)
    res.solver = sol.stats()
    res.solver.update(method=spec.solve["method"], max_iterations=spec.solve["max_iterations"],
                      seed=spec.solve["seed"], failures=[f"start {k}: {w}" for k, w in sol.failures],
                      rejected=[f"start {k}: " + "; ".join(x[1] for x in w) for k, w in sol.rejected])
    _tick(bar, res, "solve", t0)
    if sol.best is None:
        _no_design(sol, res, rejected_rows)
        return
    best = sol.best
    res.solver.update(chosen_start=best.index, objective=best.objective, iterations=best.iterations,
                      start_evaluations=best.evaluations, start_seconds_chosen=best.seconds,
                      solver_message=best.message)
    res.extras = extras_report(problem, best.x)
    t0 = time.perf_counter()
    bar.set_description("design: verify")
    path, species, points = _verified_species(spec, res, folder, sol, base, base_sp)
    _tick(bar, res, "verify", t0)
    if path is None:
        return
    written = species.coefficients()
    if "robustness" in stages:
        t0 = time.perf_counter()
        bar.set_description("design: robustness")
        n = spec.robustness["samples"] if samples is None else samples
        if n > 0:
            res.robustness = robustness(spec, species, n, executor=executor, workers=workers, scheduler=scheduler,
                                        progress=progress, force=force, points=points)
        _tick(bar, res, "robustness", t0)
    if "fmu" in stages:
        t0 = time.perf_counter()
        bar.set_description("design: FMUs")
        from ..fmu.build import build_fmu
        from ..fmu.native import build_native_fmu

        fmus = output_folder(folder / "fmus")
        for fmi in (2, 3):
            build_fmu(path, fmi, fmus)
            build_native_fmu(path, fmi, fmus)
        _tick(bar, res, "fmu", t0)
    if "switch" in stages:
        t0 = time.perf_counter()
        bar.set_description("design: switch scenario")
        _switch(spec, res, folder, path, written)
        _tick(bar, res, "switch", t0)
    if "report" in stages and res.status == "met":
        t0 = time.perf_counter()
        bar.set_description("design: report")
        from ..report.build import build_reports
        from .page import design_page

        build_reports(folder / "report", species=[str(path)], progress=False, jobs=1)
        design_page(folder, spec, res, base, written)
        _tick(bar, res, "report", t0)


def _no_design(sol, res, rejected_rows) -> None:
    """The status and message of a solve without a design: not met (glide's analysis rejected every feasible
    start, after the refinement rounds), else infeasible or not found."""
    if not sol.rejected:
        res.infeasible = infeasibility(sol)
        res.status = res.infeasible.verdict
        res.message = res.infeasible.message
        return
    res.status = "not met"
    res.verification = rejected_rows["last"]
    bad = [r for r in res.verification if not r.met]
    rounds = sol.refinement
    ref = ""
    if rounds:
        angles = sorted({round(a, 2) for r in rounds for a in r["alpha_deg"]})
        segs = {k: n for r in rounds for k, n in r["segments"].items()}
        ref = (f"; {len(rounds)} refinement round(s) added {len(angles)} angle(s) of attack"
               + (f" ({', '.join(f'{a:g}' for a in angles[:10])}{', ...' if len(angles) > 10 else ''} deg)"
                  if angles else "")
               + (f" and points of the segments {sorted(segs)}" if segs else "")
               + (f"; {rounds[-1]['note']}" if rounds[-1].get("note") else ""))
    res.message = (f"{len(sol.rejected)} start(s) solved the design's constraints but glide's analysis of their "
                   "curves misses: " + "; ".join(f"{r.target}: {r.what} (wanted {r.wanted}, achieved {r.achieved})"
                                                for r in bad[:5]) + ref)


def _verified_species(spec, res, folder, sol, base, base_sp):
    """The designed curves as a species, made in memory (:func:`glidecore.design.output.designed_species`: the
    one the written file gives) and verified by glide's analysis; when every check is met, written (with the
    verification in its provenance comments). Returns (the species file, the Species, its points), or
    (None, None, None) with the status 'not met'."""
    best = sol.best
    designed = sol.model(spec.name)
    summary = [f"solver: {spec.solve['method']}, start {best.index} of {len(sol.starts)}, {best.iterations} "
               f"iterations, objective ({spec.objective['kind']}) {best.objective:.6g}"]
    path = Path(folder) / f"{spec.name}.toml"
    points = O.curves_points(designed, spec.curves["sample_step_deg"], Path(folder).resolve() / f"{spec.name}.csv")
    species = O.designed_species(path, spec, designed, base_sp, points)
    written = species.coefficients()
    res.change = curve_change(base, written)
    res.verification = verify(spec, written, base)
    if not all_met(res.verification):
        res.status = "not met"
        bad = [r for r in res.verification if not r.met]
        res.message = (f"{len(bad)} check(s) of the written species fail: "
                       + "; ".join(f"{r.target}: {r.what} (wanted {r.wanted}, achieved {r.achieved})" for r in bad[:5]))
        return None, None, None
    # the species file, with the verification in its provenance comments
    summary += ["verification by glide's analysis of this species (target: check: wanted, achieved):",
                *O.fold_summary(res.verification), "extras of the solution:", *O.extras_lines(res.extras)]
    return O.write_species(folder, spec, designed, base_sp, summary), species, points


def _switch(spec, res, folder, path, written) -> None:
    """The switch scenario of a bistable design (:mod:`glidecore.design.switch`): run, and written as a scenario
    file and the runs' CSVs."""
    from .switch import run_switch, scenario_text, states, write_runs

    res.switch = run_switch(spec, path, written)
    scen = output_folder(folder / "scenarios")
    st = states(spec, written)
    if st is not None:
        write_atomic(under(scen, f"switch_{spec.name}.toml"), scenario_text(spec, f"{spec.name}.toml", *st))
    write_runs(scen, spec, res.switch)
    if not res.switch or not all(s.passed for s in res.switch):
        res.status = "switch failed"
        res.message = "the switch scenario failed: " + ("; ".join(f"{s.host}: {s.note}" for s in res.switch
                                                                  if not s.passed) or "no designed states")


def _finish(spec, res, staging: Path, final: Path):
    """Move the staging folder into place (a failure keeps only NAME_FAILED.json)."""


    if res.status != "met":
        for p in list(staging.iterdir()):
            if p.is_dir():
                shutil.rmtree(p)
            else:
                p.unlink()
        write_atomic(under(staging, f"{spec.name}_FAILED.json"), _json(res))
    else:
        res.files = sorted(str(p.relative_to(staging)) for p in staging.rglob("*") if p.is_file())
        res.files.append(f"{spec.name}_design.json")
        res.folder = final.name
        write_atomic(under(staging, f"{spec.name}_design.json"), _json(res))
    if final.exists():
        shutil.rmtree(final)
    staging.replace(final)
    res.folder = final.name


def _json(res) -> str:
    from ..io.jsonfile import dumps

    return dumps(res.as_dict(), indent=1)
