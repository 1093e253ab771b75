"""Parameter sweeps: a grid of species, coefficient transformations, pitches and launch velocities.

A sweep file (TOML) names the grid and the outputs::

    [sweep]
    species = ["squirrel", "snake"]                 # ids or species files
    pitch_deg = {start = -4.0, stop = 4.0, num = 9}  # or a list of values
    cl_scale = [0.9, 1.0, 1.1]                       # optional, default [1.0]
    cd_scale = [1.0]                                 # optional
    alpha_shift_deg = [0.0, 2.0]                     # optional
    launch = [[0.5, 0.0], [1.0, -0.2]]               # optional (vx, vz) rescaled launch velocities
    user = {function = "my_curves.py:flatten", values = [0.0, 0.5]}   # optional user transform
    outputs = ["equilibria", "basins", "critical", "launch"]           # default: all that apply

Every combination of species and transformation is one task (:mod:`glidecore.analysis.tasks`): its
coefficient model (:mod:`glidecore.aero.transform`), folds and Hopf points once, then every pitch and launch.
Results go to a folder of Parquet files, one per task, written as each task completes, named by a hash of
the task and of the sweep settings it used: an interrupted sweep keeps every finished task, and a rerun
computes only the missing ones. :func:`open_sweep` reads the folder into one pandas DataFrame indexed by the
swept dimensions (``.to_xarray()`` gives the labelled arrays).

Why Parquet (pandas + pyarrow) rather than an xarray Dataset in Zarr: every task appends a file of its own,
so partial results need no locking or region writes and survive any interruption; the folder opens in one
call from pandas, xarray (via ``to_xarray``), R, DuckDB or Spark; and the format has no on-disk version churn.

Hostile and broken input (docs, *Security and limits*):

* sizes: every dimension, the number of tasks and the rows (tasks x pitches x launches, with the memory
  they take) are counted before anything is allocated (:meth:`SweepSpec.estimate`) and refused beyond
  :mod:`glidecore.io.limits` unless ``force=True`` (``--force``, ``GLIDE_FORCE=1``); ``num`` of a range is
  a whole number >= 1 (an int, or an integral float such as ``1e3``);
* tasks: each has a timeout (``timeout_s`` in [sweep], default :data:`TIMEOUT_S`; ``--task-timeout``). A
  task that times out, raises, or kills its process or Dask worker is a *failed* task with its reason
  (:attr:`SweepRun.failures`); the others go on. Tasks with a user function run each in a process of
  their own (:func:`glidecore.analysis.tasks.run_tasks`, ``isolate``), serially and on Dask, so that a
  function that sleeps is stopped at its timeout and one that calls ``os._exit`` loses only its process.
  A failure of the analysis itself (unknown species, CD <= 0) is written as the task's result (the
  ``error`` column) and is the same on a rerun; a timeout or a crash is not written and is retried by
  the next run;
* files: each ``part-<id>.parquet`` is written atomically (temporary file, then rename) and followed by
  ``part-<id>.parquet.sha256`` (``sha256sum -c`` reads it), written the same way; an interrupt between
  the two is deferred until both are written. A file whose checksum is missing or does not match
  (truncated, altered) is recomputed by the next run (with a warning naming it) and left out by
  :func:`open_sweep` (with a warning, in ``df.attrs['errors']``). File names are made by glide from
  hashes, never from the sweep file's text; species files and user functions are only read.

Outputs per row (angles in degrees, velocities rescaled): ``n_equilibria``, ``n_stable``, ``stable_gamma_deg``
and ``stable_v`` (the stable equilibrium of lowest glide angle, NaN if none), ``types`` (the types, by
glide angle); ``basin_stable`` (fraction of the 12 x 5 take-off grid that reaches a stable glide, t_max 60);
``n_folds``, ``n_hopf``, ``folds_deg``, ``hopf_deg`` (JSON lists of pitches; the same on every row of a
task); ``launch_gamma_deg`` (the glide angle of the stable equilibrium the launch reaches, NaN if it falls
or is undecided) and ``launch_outcome`` ('stable glide', 'fell', 'undecided', 'outside the data at launch'),
with ``launch_vx``, ``launch_vz`` (rescaled).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.names import listed
from .. import __version__
from ..errors import DataFileError, GlideError, ParameterError
from ..io.limits import MAX_BYTES, MAX_SWEEP_TASKS, MAX_SWEEP_VALUES, check_size
from ..io.jsonfile import canonical, dumps
# the folder of a sweep; open_sweep, read_part and part_name are imported from here too
from .sweep_store import (TASK_DIMS, _errors_of, _rows_of, _warn_corrupt, open_sweep, part_name,  # noqa: F401
                          read_part, write_part)
from .tasks import check_executor, check_timeout, run_tasks


OUTPUTS = ("equilibria", "basins", "critical", "launch")
#: the swept dimensions, in the order of the index of :func:`open_sweep`
DIMS = ("species", "cl_scale", "cd_scale", "alpha_shift_deg", "user_value", "pitch_deg", "launch")
#: the default timeout of one task, seconds (``timeout_s`` in [sweep], ``--task-timeout``)
TIMEOUT_S = 600.0
#: estimated memory of one row of the opened sweep (a pandas row of ~22 columns is ~270 bytes; concat doubles)
ROW_BYTES = 512
#: the most rows a sweep may have without force: what :data:`glidecore.io.limits.MAX_BYTES` holds
MAX_ROWS = MAX_BYTES // ROW_BYTES
#: how the limits are lifted, for the messages
FORCE_HOW = "--force (force=True in Python)"
#: modules an isolated task's process imports before its timeout counts
PRELOAD = ("glidecore.analysis.sweep", "glidecore.aero.transform", "glidecore.species",
           "glidecore.analysis.bifurcation", "glidecore.analysis.equilibria", "glidecore.analysis.basins",
           "glidecore.trajectories")
_KEYS = {"species", "pitch_deg", "cl_scale", "cd_scale", "alpha_shift_deg", "launch", "user", "outputs",
         "timeout_s"}


@dataclass
class SweepSpec:
    """A parsed sweep file (angles in degrees as written)."""

    species: list
    pitch_deg: list
    cl_scale: list = field(default_factory=lambda: [1.0])
    cd_scale: list = field(default_factory=lambda: [1.0])
    alpha_shift_deg: list = field(default_factory=lambda: [0.0])
    launch: list = field(default_factory=list)
    user_function: str | None = None
    user_values: list = field(default_factory=lambda: [math.nan])
    outputs: tuple = OUTPUTS
    timeout_s: float = TIMEOUT_S  # not a setting of the results: changing it recomputes nothing

    def tasks(self) -> list[dict]:
        """One dict per (species, cl_scale, cd_scale, shift, user value) combination."""
        return [{"species": s, "cl_scale": a, "cd_scale": b, "alpha_shift_deg": c, "user_value": u}
                for s in self.species for a in self.cl_scale for b in self.cd_scale for c in self.alpha_shift_deg
                for u in self.user_values]

    def settings(self) -> dict:
        """What a task's result depends on besides its own combination."""
        return {"pitch_deg": self.pitch_deg, "launch": self.launch, "outputs": list(self.outputs),
                "user_function": self.user_function, "glide": __version__}

    def estimate(self) -> dict:
        """The size of the sweep, counted without building anything: {tasks, pitches, launches, rows, bytes}
        (rows = tasks x pitches x max(1, launches); bytes: their estimated memory in :func:`open_sweep`)."""
        tasks = 1
        for dim in (self.species, self.cl_scale, self.cd_scale, self.alpha_shift_deg, self.user_values):
            tasks *= len(dim)
        rows = tasks * len(self.pitch_deg) * max(1, len(self.launch))
        return {"tasks": tasks, "pitches": len(self.pitch_deg), "launches": len(self.launch), "rows": rows,
                "bytes": rows * ROW_BYTES}

    def check(self, force: bool = False, where="the sweep") -> dict:
        """:meth:`estimate`, or ParameterError if a dimension, the tasks or the rows are beyond the limits
        (:mod:`glidecore.io.limits`) and neither ``force`` nor ``GLIDE_FORCE=1`` lifts them."""
        for name, dim in (("species", self.species), ("pitch_deg", self.pitch_deg), ("cl_scale", self.cl_scale),
                          ("cd_scale", self.cd_scale), ("alpha_shift_deg", self.alpha_shift_deg),
                          ("user.values", self.user_values), ("launch", self.launch)):
            check_size(f"{where}: values of {name}", len(dim), MAX_SWEEP_VALUES, force=force, how=FORCE_HOW)
        e = self.estimate()
        check_size(f"{where}: tasks (species x cl_scale x cd_scale x alpha_shift_deg x user values)", e["tasks"],
                   MAX_SWEEP_TASKS, force=force, how=FORCE_HOW, seconds_each=1.0)  # a refit and its rows: ~1 s
        check_size(f"{where}: rows (tasks x pitches x launches)", e["rows"], MAX_ROWS, bytes_each=ROW_BYTES,
                   force=force, how=FORCE_HOW)
        return e


def _number(where, name, v) -> float:
    """A finite TOML number (not a boolean, not a string)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise DataFileError(where, f"{name} must hold numbers, got {v!r}")
    x = float(v)
    if not math.isfinite(x):
        raise DataFileError(where, f"{name} must be finite, got {v!r}")
    return x


def _count(where, name, v):
    """``num`` of a range: a whole number >= 1, an int or an integral float (1e3), not yet an allocation."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or \
            (isinstance(v, float) and not (math.isfinite(v) and v.is_integer())) or v < 1:
        raise DataFileError(where, f"{name}.num = {v!r}: give a whole number >= 1 (the number of values)")
    return v


def _floats(where, name, value, positive=False, force=False) -> list:
    if isinstance(value, dict):
        if set(value) != {"start", "stop", "num"}:
            raise DataFileError(where, f"{name} = {value!r}: give a list or {{start, stop, num}}")
        start, stop = _number(where, f"{name}.start", value["start"]), _number(where, f"{name}.stop", value["stop"])
        n = check_size(f"{where}: values of {name}", _count(where, name, value["num"]), MAX_SWEEP_VALUES,
                       bytes_each=8, force=force, how=FORCE_HOW)  # counted before np.linspace allocates
        try:
            vals = np.linspace(start, stop, n).tolist()
        except MemoryError:
            raise DataFileError(where, f"{name}: {n} values do not fit in memory") from None
    elif isinstance(value, (list, tuple)):
        check_size(f"{where}: values of {name}", len(value), MAX_SWEEP_VALUES, force=force, how=FORCE_HOW)
        vals = value
    else:
        vals = [value]
    vals = [_number(where, name, v) for v in vals]
    if not vals:
        raise DataFileError(where, f"{name} must be a non-empty list of finite numbers, got {value!r}")
    if positive and any(v <= 0 for v in vals):
        raise DataFileError(where, f"{name} must be positive, got {vals}")
    if len(set(vals)) != len(vals):
        raise DataFileError(where, f"{name} repeats a value: {vals if len(vals) <= 20 else str(vals[:20]) + '...'}")
    return vals


def parse_sweep(text: str, where="sweep file", force: bool = False) -> SweepSpec:
    """A SweepSpec from TOML text (see the module docstring); DataFileError names the bad entry,
    ParameterError a sweep beyond the size limits (unless ``force``)."""
    from ..io.tomlfile import parse_toml

    return _spec_of(parse_toml(text, where), where, force)


def load_sweep(path, force: bool = False) -> SweepSpec:
    """:func:`parse_sweep` of a sweep file (a regular UTF-8 file of at most 1 MiB,
    :func:`glidecore.io.tomlfile.read_toml`)."""
    from ..io.tomlfile import read_toml

    p = Path(path)
    if not p.exists():
        raise ParameterError(f"sweep file {str(path)!r} does not exist")
    return _spec_of(read_toml(p, "sweep file"), p, force)


def _spec_of(t: dict, where, force: bool) -> SweepSpec:
    if "sweep" not in t or not isinstance(t["sweep"], dict):
        raise DataFileError(where, "no [sweep] table")
    s = t["sweep"]
    unknown = sorted(set(s) - _KEYS)
    if unknown:
        raise DataFileError(where, f"unknown key(s) {listed(unknown)} in [sweep]")
    species = s.get("species")
    if isinstance(species, str):
        species = [species]
    if not species or not isinstance(species, list) or not all(isinstance(x, str) and x for x in species):
        raise DataFileError(where, "species must be a species id or a list of them")
    check_size(f"{where}: values of species", len(species), MAX_SWEEP_VALUES, force=force, how=FORCE_HOW)
    if len(set(species)) != len(species):
        raise DataFileError(where, "species repeats a species")
    if "pitch_deg" not in s:
        raise DataFileError(where, "pitch_deg is required")
    pitch = _floats(where, "pitch_deg", s["pitch_deg"], force=force)
    if any(abs(p) > 90 for p in pitch):
        raise DataFileError(where, f"pitch_deg must lie within +-90 deg, got {pitch if len(pitch) <= 20 else '...'}")
    spec = SweepSpec(species, pitch, _floats(where, "cl_scale", s.get("cl_scale", [1.0]), force=force),
                     _floats(where, "cd_scale", s.get("cd_scale", [1.0]), positive=True, force=force),
                     _floats(where, "alpha_shift_deg", s.get("alpha_shift_deg", [0.0]), force=force))
    launch = s.get("launch", [])
    if not isinstance(launch, list) or not all(isinstance(v, list) and len(v) == 2 for v in launch):
        raise DataFileError(where, f"launch must be a list of [vx, vz] pairs, got {launch!r}"[:300])
    check_size(f"{where}: values of launch", len(launch), MAX_SWEEP_VALUES, force=force, how=FORCE_HOW)
    spec.launch = [(_number(where, "launch", a), _number(where, "launch", b)) for a, b in launch]
    if any(a == 0 and b == 0 for a, b in spec.launch):
        raise DataFileError(where, "launch velocities must be finite and not zero")
    if "user" in s:
        u = s["user"]
        if not isinstance(u, dict) or set(u) != {"function", "values"} or not isinstance(u["function"], str):
            raise DataFileError(where, "user must be {function = 'file.py:name', values = [...]}")
        fn = u["function"]
        if ":" in fn and not Path(fn.rsplit(":", 1)[0]).is_absolute() and isinstance(where, (str, Path)) \
                and Path(str(where)).is_file():
            fn = str(Path(str(where)).parent / fn)  # relative to the sweep file
        spec.user_function, spec.user_values = fn, _floats(where, "user.values", u["values"], force=force)
    outputs = s.get("outputs", list(OUTPUTS))
    if isinstance(outputs, str):
        outputs = [outputs]
    if not isinstance(outputs, list) or not all(isinstance(o, str) for o in outputs):
        raise DataFileError(where, f"outputs must be a list of {list(OUTPUTS)}")
    bad = sorted(set(outputs) - set(OUTPUTS))
    if bad:
        raise DataFileError(where, f"unknown output(s) {bad}; the outputs are {list(OUTPUTS)}")
    spec.outputs = tuple(o for o in OUTPUTS if o in outputs)
    if "launch" in spec.outputs and not spec.launch:
        spec.outputs = tuple(o for o in spec.outputs if o != "launch")
    if "timeout_s" in s:
        try:
            spec.timeout_s = check_timeout(s["timeout_s"], "timeout_s")
        except ParameterError as exc:
            raise DataFileError(where, str(exc)) from None
    spec.check(force, where)
    return spec


def task_model(task: dict, user_function: str | None):
    """The coefficient model of one task."""
    from ..aero.transform import TransformedCoefficients, load_function, user_transformed
    from ..species import coefficients_of

    model = coefficients_of(task["species"])
    if user_function is not None:
        model = user_transformed(model, load_function(user_function), task["user_value"])
    if (task["cl_scale"], task["cd_scale"], task["alpha_shift_deg"]) != (1.0, 1.0, 0.0):
        model = TransformedCoefficients(model, task["cl_scale"], task["cd_scale"],
                                        math.radians(task["alpha_shift_deg"]))
    return model


def _rows(task: dict, settings: dict) -> list[dict]:
    """Every row of one task (one coefficient model): all pitches, all launches."""
    from ..analysis.basins import basins_at_pitches, launch_grid
    from ..analysis.bifurcation import critical_points
    from ..analysis.equilibria import equilibria
    from ..trajectories import integrate_many

    outputs = settings["outputs"]
    base = dict(task)
    try:
        model = task_model(task, settings["user_function"])
        pitches = [math.radians(p) for p in settings["pitch_deg"]]
        crit = {}
        if "critical" in outputs:
            d = critical_points(model)
            crit = {"n_folds": len(d.folds), "n_hopf": len(d.hopf),
                    "folds_deg": dumps([round(math.degrees(f.pitch), 10) for f in d.folds], indent=None,
                                       nonfinite="keep"),
                    "hopf_deg": dumps([round(math.degrees(h.pitch), 10) for h in d.hopf], indent=None,
                                      nonfinite="keep")}
        eqs = [equilibria(model, p) for p in pitches]
        basin = {}
        if "basins" in outputs:
            vx, vz = launch_grid((0.1, 1.2, 12), (-0.3, 0.1, 5))
            for p, b in zip(settings["pitch_deg"], basins_at_pitches(model, pitches, vx, vz)):
                fr = b.fractions()
                basin[p] = sum(fr[f"equilibrium_{k}"] for k in range(len(b.attractors)))
        launches = settings["launch"] or [(math.nan, math.nan)]
        launch_out = {}
        if "launch" in outputs:
            for p, e_list in zip(pitches, eqs):
                att = [e for e in e_list if e.type.startswith("stable")]
                lv = np.array([a for a, _ in launches])
                lz = np.array([b for _, b in launches])
                ens = integrate_many(model, lv, lz, p, t_max=60.0, targets=[(e.vx, e.vz) for e in att], n_out=2)
                for k, (st, tg, t_stop) in enumerate(zip(ens.status, ens.target, ens.stop_time)):
                    g = math.degrees(att[tg].gamma) if st == "captured" else math.nan
                    if st == "captured":
                        what = "stable glide"
                    elif st == "alpha_range":
                        what = "outside the data at launch" if t_stop == 0 else "fell"
                    else:
                        what = "undecided"
                    launch_out[(p, k)] = (g, what)
    except GlideError as exc:
        return [dict(base, pitch_deg=math.nan, launch=-1, launch_vx=math.nan, launch_vz=math.nan, error=str(exc))]
    rows = []
    for p_deg, p, e_list in zip(settings["pitch_deg"], pitches, eqs):
        st = sorted((e for e in e_list if e.type.startswith("stable")), key=lambda e: e.gamma)
        per_pitch = {"pitch_deg": p_deg, "error": ""}
        if "equilibria" in outputs:
            per_pitch.update(n_equilibria=len(e_list), n_stable=len(st),
                             stable_gamma_deg=math.degrees(st[0].gamma) if st else math.nan,
                             stable_v=st[0].v if st else math.nan,
                             types=", ".join(e.type for e in sorted(e_list, key=lambda e: e.gamma)))
        if "basins" in outputs:
            per_pitch["basin_stable"] = basin[p_deg]
        for k, (lvx, lvz) in enumerate(launches):
            row = dict(base, **per_pitch, **crit, launch=k, launch_vx=lvx, launch_vz=lvz)
            if "launch" in outputs:
                row["launch_gamma_deg"], row["launch_outcome"] = launch_out[(p, k)]
            rows.append(row)
    return rows


def _task_chunk(tasks, settings):
    return [_rows(t, settings) for t in tasks]


def task_id(task: dict, settings: dict) -> str:
    text = canonical({"task": task, "settings": settings})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class SweepRun(dict):
    """What :func:`run_sweep` did: the dict {out, tasks, computed, reused, failed} with

    * ``failures``: one dict per failed task of the sweep (computed now or stored): its dimensions (without
      ``user_value`` when the sweep has no user function), ``id`` and ``reason``;
    * ``rows``: the rows of the tasks that succeeded (what :func:`open_sweep` returns);
    * ``estimate``: :meth:`SweepSpec.estimate`.
    """

    def __init__(self, summary: dict, failures: list, rows: int, estimate: dict):
        super().__init__(summary)
        self.failures, self.rows, self.estimate = failures, rows, estimate

    def _repr_html_(self) -> str:
        """A table of what the run did and of its failed tasks (what Jupyter shows)."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        about = key_value_table([("folder", str(self.get("out", "")), ""), ("tasks", self.get("tasks"), ""),
                                 ("computed now", self.get("computed"), ""), ("reused", self.get("reused"), ""),
                                 ("failed", self.get("failed"), ""), ("rows", self.rows, "")])
        parts = [about]
        if self.failures:
            keys = [k for k in self.failures[0] if k != "reason"]
            parts.append(html_table([(k, "deg" if k.endswith("_deg") else "") for k in keys] + [("reason", "")],
                                    [[f.get(k) for k in keys] + [f.get("reason")] for f in self.failures],
                                    caption=f"{len(self.failures)} failed task(s)"))
        return repr_block("Sweep run", *parts, notes=["open_sweep(folder) gives the rows as a DataFrame"])


def run_sweep(spec: SweepSpec, out_dir, executor: str = "dask", workers=None, scheduler=None,
              progress: bool = False, force: bool = False, timeout: float | None = None) -> SweepRun:
    """Compute every task of ``spec`` not yet in ``out_dir`` and write one Parquet file per task.

    Parameters
    ----------
    force : bool
        Lift the size limits (:meth:`SweepSpec.check`; ``GLIDE_FORCE=1`` does the same).
    timeout : float, optional
        Seconds one task may take (default ``spec.timeout_s``, :data:`TIMEOUT_S` unless the sweep file
        says ``timeout_s``).

    Returns a :class:`SweepRun`: {'out': folder, 'tasks': total, 'computed': computed (or attempted) now,
    'reused': verified files already there, 'failed': failed tasks of the sweep, stored or new (the
    analysis failed: the error is in the rows' ``error`` column; or the task timed out, raised or lost its
    process: not written, retried by the next run)}, with ``.failures``, ``.rows`` and ``.estimate``.
    A file that is there but incomplete or corrupt is recomputed (with a warning naming it).
    """
    import pandas as pd

    from ..io.output import output_folder, write_atomic

    check_executor(executor, workers, scheduler)
    timeout = check_timeout(spec.timeout_s if timeout is None else timeout)
    estimate = spec.check(force)
    settings = spec.settings()
    tasks = spec.tasks()
    ids = [task_id(t, settings) for t in tasks]
    out = output_folder(out_dir)
    user = spec.user_function is not None

    def labelled(t, i, reason):
        d = {k: t[k] for k in TASK_DIMS if user or k != "user_value"}
        return dict(d, id=i, reason=reason)

    def write_meta(lost):
        write_atomic(out / "sweep.json", dumps({"settings": settings, "tasks": tasks, "ids": ids,
                                                "failures": lost}, indent=1, default=str, nonfinite="keep"))

    write_meta({})  # first, so that an interrupted sweep opens with what it finished
    failures, todo, corrupt, rows = [], [], [], 0
    for i, t in zip(ids, tasks):
        data, why = read_part(out, i)
        if data is not None:
            try:
                errs = _errors_of(data)
                n = _rows_of(data)
            except Exception as exc:  # noqa: BLE001  verified but unreadable: written by something else
                why = f"it is not a Parquet file of a sweep ({type(exc).__name__})"
            else:
                if errs:
                    failures.append(labelled(t, i, errs[0]))
                else:
                    rows += n
                continue
        if why:
            corrupt.append((str(out / part_name(i)), why))
            # removed (glide's own names), so that if the recomputation fails open_sweep gives its reason
            for name in (part_name(i), part_name(i) + ".sha256"):
                try:
                    (out / name).unlink(missing_ok=True)
                except OSError:
                    pass
        todo.append((i, t))
    _warn_corrupt(corrupt, "recomputing it")
    lost = {}

    def write(k, result):
        nonlocal rows
        i, t = todo[k]
        df = pd.DataFrame(result[0])
        errs = [e for e in df["error"] if e]
        if errs:
            failures.append(labelled(t, i, errs[0]))
        else:
            rows += len(df)
        write_part(out, i, df)

    def fail(k, reason):
        i, t = todo[k]
        lost[i] = reason
        failures.append(labelled(t, i, reason))

    if todo:
        run_tasks(_task_chunk, [t for _, t in todo], settings, executor, workers, scheduler, progress, chunk=1,
                  on_result=write, on_failure=fail, desc="sweep", timeout=timeout, isolate=user, preload=PRELOAD,
                  scatter=False, keep=False)
    write_meta(lost)
    order = {i: n for n, i in enumerate(ids)}
    failures.sort(key=lambda f: order[f["id"]])
    return SweepRun({"out": str(out), "tasks": len(tasks), "computed": len(todo), "reused": len(tasks) - len(todo),
                     "failed": len(failures)}, failures, rows, estimate)


def saved_tasks(spec: SweepSpec, out_dir) -> int:
    """How many tasks of ``spec`` have a verified result file in ``out_dir``."""
    settings = spec.settings()
    return sum(read_part(out_dir, task_id(t, settings))[0] is not None for t in spec.tasks())
