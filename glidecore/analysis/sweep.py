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
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..errors import DataFileError, GlideError, ParameterError
from .tasks import run_tasks

OUTPUTS = ("equilibria", "basins", "critical", "launch")
#: the swept dimensions, in the order of the index of :func:`open_sweep`
DIMS = ("species", "cl_scale", "cd_scale", "alpha_shift_deg", "user_value", "pitch_deg", "launch")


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

    def tasks(self) -> list[dict]:
        """One dict per (species, cl_scale, cd_scale, shift, user value) combination."""
        return [{"species": s, "cl_scale": a, "cd_scale": b, "alpha_shift_deg": c, "user_value": u}
                for s in self.species for a in self.cl_scale for b in self.cd_scale for c in self.alpha_shift_deg
                for u in self.user_values]

    def settings(self) -> dict:
        """What a task's result depends on besides its own combination."""
        return {"pitch_deg": self.pitch_deg, "launch": self.launch, "outputs": list(self.outputs),
                "user_function": self.user_function, "glide": __version__}


def _floats(where, name, value, positive=False) -> list:
    if isinstance(value, dict):
        try:
            vals = np.linspace(float(value["start"]), float(value["stop"]), int(value["num"])).tolist()
        except (KeyError, TypeError, ValueError):
            raise DataFileError(where, f"{name} = {value!r}: give a list or {{start, stop, num}}") from None
    elif isinstance(value, (list, tuple)):
        vals = value
    else:
        vals = [value]
    try:
        vals = [float(v) for v in vals]
    except (TypeError, ValueError):
        raise DataFileError(where, f"{name} must hold numbers, got {value!r}") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise DataFileError(where, f"{name} must be a non-empty list of finite numbers, got {value!r}")
    if positive and any(v <= 0 for v in vals):
        raise DataFileError(where, f"{name} must be positive, got {vals}")
    if len(set(vals)) != len(vals):
        raise DataFileError(where, f"{name} repeats a value: {vals}")
    return vals


def parse_sweep(text: str, where="sweep file") -> SweepSpec:
    """A SweepSpec from TOML text (see the module docstring); DataFileError names the bad entry."""
    try:
        t = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DataFileError(where, f"not valid TOML: {exc}") from None
    if "sweep" not in t or not isinstance(t["sweep"], dict):
        raise DataFileError(where, "no [sweep] table")
    s = t["sweep"]
    unknown = sorted(set(s) - {"species", "pitch_deg", "cl_scale", "cd_scale", "alpha_shift_deg", "launch", "user",
                                "outputs"})
    if unknown:
        raise DataFileError(where, f"unknown key(s) {unknown} in [sweep]")
    species = s.get("species")
    if isinstance(species, str):
        species = [species]
    if not species or not all(isinstance(x, str) for x in species):
        raise DataFileError(where, "species must be a species id or a list of them")
    if "pitch_deg" not in s:
        raise DataFileError(where, "pitch_deg is required")
    pitch = _floats(where, "pitch_deg", s["pitch_deg"])
    if any(abs(p) > 90 for p in pitch):
        raise DataFileError(where, f"pitch_deg must lie within +-90 deg, got {pitch}")
    spec = SweepSpec(species, pitch, _floats(where, "cl_scale", s.get("cl_scale", [1.0])),
                     _floats(where, "cd_scale", s.get("cd_scale", [1.0]), positive=True),
                     _floats(where, "alpha_shift_deg", s.get("alpha_shift_deg", [0.0])))
    launch = s.get("launch", [])
    try:
        spec.launch = [(float(a), float(b)) for a, b in launch]
    except (TypeError, ValueError):
        raise DataFileError(where, f"launch must be a list of [vx, vz] pairs, got {launch!r}") from None
    if any(not (math.isfinite(a) and math.isfinite(b)) or (a == 0 and b == 0) for a, b in spec.launch):
        raise DataFileError(where, "launch velocities must be finite and not zero")
    if "user" in s:
        u = s["user"]
        if not isinstance(u, dict) or "function" not in u or "values" not in u:
            raise DataFileError(where, "user must be {function = 'file.py:name', values = [...]}")
        fn = str(u["function"])
        if ":" in fn and not Path(fn.rsplit(":", 1)[0]).is_absolute() and isinstance(where, (str, Path)) \
                and Path(str(where)).is_file():
            fn = str(Path(str(where)).parent / fn)  # relative to the sweep file
        spec.user_function, spec.user_values = fn, _floats(where, "user.values", u["values"])
    outputs = s.get("outputs", list(OUTPUTS))
    bad = sorted(set(outputs) - set(OUTPUTS))
    if bad:
        raise DataFileError(where, f"unknown output(s) {bad}; the outputs are {list(OUTPUTS)}")
    spec.outputs = tuple(o for o in OUTPUTS if o in outputs)
    if "launch" in spec.outputs and not spec.launch:
        spec.outputs = tuple(o for o in spec.outputs if o != "launch")
    return spec


def load_sweep(path) -> SweepSpec:
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"sweep file {str(path)!r} does not exist")
    return parse_sweep(p.read_text(encoding="utf-8"), p)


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
                    "folds_deg": json.dumps([round(math.degrees(f.pitch), 10) for f in d.folds]),
                    "hopf_deg": json.dumps([round(math.degrees(h.pitch), 10) for h in d.hopf])}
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
    text = json.dumps({"task": task, "settings": settings}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_sweep(spec: SweepSpec, out_dir, executor: str = "dask", workers=None, scheduler=None,
              progress: bool = False) -> dict:
    """Compute every task of ``spec`` not yet in ``out_dir`` and write one Parquet file per task.

    Returns {'out': folder, 'tasks': total, 'computed': newly computed, 'reused': already there, 'failed':
    tasks whose model or analysis failed (their error is in the rows' ``error`` column)}.
    """
    import pandas as pd

    from ..io.output import output_folder, write_atomic

    out = output_folder(out_dir)
    settings = spec.settings()
    tasks = spec.tasks()
    ids = [task_id(t, settings) for t in tasks]
    todo = [(i, t) for i, t in zip(ids, tasks) if not (out / f"part-{i}.parquet").is_file()]
    failed = []

    def write(k, result):
        for (i, _), rows in zip(todo[k:k + 1], result):
            df = pd.DataFrame(rows)
            if (df["error"] != "").any():
                failed.append(i)
            import io

            buf = io.BytesIO()
            df.to_parquet(buf, index=False)
            write_atomic(out / f"part-{i}.parquet", buf.getvalue())

    if todo:
        run_tasks(_task_chunk, [t for _, t in todo], settings, executor, workers, scheduler, progress, chunk=1,
                  on_result=write, desc="sweep")
    write_atomic(out / "sweep.json", json.dumps({"settings": settings, "tasks": tasks, "ids": ids}, indent=1,
                                                 default=str))
    return {"out": str(out), "tasks": len(tasks), "computed": len(todo), "reused": len(tasks) - len(todo),
            "failed": len(failed)}


def open_sweep(path):
    """The results of a sweep folder as one pandas DataFrame indexed by the swept dimensions (only the tasks
    of its current sweep.json): species, cl_scale, cd_scale, alpha_shift_deg, pitch_deg, and user_value and
    launch (its number in the sweep file; columns launch_vx, launch_vz) when the sweep has them.
    ``.to_xarray()`` gives the labelled arrays. Tasks that
    failed are left out of the frame and listed in ``df.attrs['errors']`` (also logged)."""
    import logging

    import pandas as pd

    p = Path(path)
    meta = p / "sweep.json"
    if not meta.is_file():
        raise ParameterError(f"{str(path)!r} is not a sweep folder (no sweep.json): run `glide sweep` first")
    info = json.loads(meta.read_text())
    parts = [p / f"part-{i}.parquet" for i in info["ids"] if (p / f"part-{i}.parquet").is_file()]
    if not parts:
        raise ParameterError(f"{str(path)!r} holds no results yet")
    df = pd.concat([pd.read_parquet(f) for f in parts], ignore_index=True)
    bad = df[df["error"] != ""]
    errors = [dict(r) for _, r in bad[["species", "cl_scale", "cd_scale", "alpha_shift_deg", "user_value",
                                       "error"]].iterrows()]
    for e in errors:
        logging.getLogger(__name__).warning("sweep task failed: %s", e)
    df = df[df["error"] == ""].drop(columns=["error"])
    settings = info["settings"]
    dims = ["species", "cl_scale", "cd_scale", "alpha_shift_deg"]
    if settings.get("user_function"):
        dims.append("user_value")
    else:
        df = df.drop(columns=["user_value"])
    dims.append("pitch_deg")
    if settings.get("launch"):
        dims.append("launch")  # the launch's number in the sweep file; launch_vx, launch_vz are its velocity
    else:
        df = df.drop(columns=["launch", "launch_vx", "launch_vz"])
    out = df.set_index(dims).sort_index()
    out.attrs["errors"] = errors
    return out
