"""The folder of a sweep (:mod:`glidecore.analysis.sweep`): one verified Parquet file per task, its checksum
beside it, and ``sweep.json``; :func:`open_sweep` reads the folder back into one pandas DataFrame.

Each ``part-<id>.parquet`` is written atomically (temporary file, then rename) and followed by
``part-<id>.parquet.sha256`` (``sha256sum -c`` reads it), written the same way; an interrupt between the two is
deferred until both are written. A file whose checksum is missing or does not match (truncated, altered) is
reported by :func:`read_part`, recomputed by the next run (with a warning naming it) and left out by
:func:`open_sweep` (with a warning, in ``df.attrs['errors']``). File names are made by glide from hashes
(:data:`_ID`), never from the sweep file's text.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import os
import re
import signal
import stat
import threading
from contextlib import contextmanager
from pathlib import Path

from ..errors import OutputError, ParameterError


#: one logger for everything a sweep warns of, whichever of its modules says it
log = logging.getLogger("glidecore.analysis.sweep")

#: the dimensions that make a task (one coefficient model, one result file)
TASK_DIMS = ("species", "cl_scale", "cd_scale", "alpha_shift_deg", "user_value")
#: a task's id: 16 hex digits of a hash (:func:`glidecore.analysis.sweep.task_id`)
_ID = re.compile(r"[0-9a-f]{16}")


def part_name(i: str) -> str:
    """The result file of task ``i`` (its checksum is ``<name>.sha256`` beside it)."""
    return f"part-{i}.parquet"


def read_part(folder, i: str):
    """``(data, None)`` when task ``i``'s file is in ``folder`` and matches its checksum file; ``(None, None)``
    when there is no such file; ``(None, why)`` when it is incomplete, altered or cannot be verified."""
    part = Path(folder) / part_name(i)
    try:
        st = os.stat(part)
    except FileNotFoundError:
        return None, None
    except OSError as exc:
        return None, f"it cannot be read ({exc.strerror or exc})"
    if not stat.S_ISREG(st.st_mode):
        return None, "it is not a regular file"
    try:
        want = (Path(folder) / (part_name(i) + ".sha256")).read_text(encoding="ascii").split()[0].lower()
    except (OSError, UnicodeDecodeError, IndexError):
        return None, f"it has no checksum file {part_name(i)}.sha256 (it may be incomplete)"
    try:
        data = part.read_bytes()
    except OSError as exc:
        return None, f"it cannot be read ({exc.strerror or exc})"
    if hashlib.sha256(data).hexdigest() != want:
        return None, "its checksum does not match (a truncated or altered file)"
    return data, None


@contextmanager
def _interrupt_deferred():
    """Ctrl-C (SIGINT) waits until the block is done: a result file and its checksum are written together."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        if got:
            if callable(old):
                old(signal.SIGINT, None)  # Python's handler: KeyboardInterrupt now
            elif old == signal.SIG_DFL:
                signal.raise_signal(signal.SIGINT)


def write_part(folder, i: str, df) -> None:
    """Task ``i``'s rows as Parquet, then its checksum file, each written atomically, together."""
    from ..io.output import write_atomic

    buf = io.BytesIO()
    df.to_parquet(buf, index=False)
    data = buf.getvalue()
    folder = Path(folder)
    with _interrupt_deferred():
        write_atomic(folder / part_name(i), data)
        write_atomic(folder / (part_name(i) + ".sha256"), f"{hashlib.sha256(data).hexdigest()}  {part_name(i)}\n")


def _warn_corrupt(items, doing: str) -> None:
    """One warning line per corrupt file (the first five, then one line for the rest)."""
    for path, why in items[:5]:
        log.warning("%s is incomplete or corrupt: %s; %s", path, why, doing)
    if len(items) > 5:
        log.warning("%d more files of the sweep are incomplete or corrupt; %s", len(items) - 5, doing)


def _errors_of(data: bytes) -> list[str]:
    """The errors of a task's verified file (empty when the task succeeded)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    col = pq.read_table(pa.BufferReader(data), columns=["error"]).column("error").to_pylist()
    return [e for e in col if e]


def _rows_of(data: bytes) -> int:
    import pyarrow as pa
    import pyarrow.parquet as pq

    return pq.read_metadata(pa.BufferReader(data)).num_rows


def _sweep_info(meta: Path) -> dict:
    """sweep.json, checked: its ids must be glide's (16 hex digits) and match its tasks."""
    bad = ParameterError(f"{str(meta)!r} is not a sweep.json written by glide sweep (unreadable or altered): "
                         f"rerun `glide sweep` into this folder")
    try:
        info = json.loads(meta.read_text(encoding="utf-8"))
        ids, tasks, settings = info["ids"], info["tasks"], info["settings"]
        failures = info.get("failures", {})
        ok = (isinstance(ids, list) and isinstance(tasks, list) and len(ids) == len(tasks)
              and all(isinstance(i, str) and _ID.fullmatch(i) for i in ids)
              and all(isinstance(t, dict) and set(TASK_DIMS) <= set(t) for t in tasks)
              and isinstance(settings, dict) and isinstance(failures, dict))
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        raise bad from None
    if not ok:
        raise bad
    return info


def open_sweep(path):
    """The results of a sweep folder as one pandas DataFrame indexed by the swept dimensions (only the tasks
    of its current sweep.json): species, cl_scale, cd_scale, alpha_shift_deg, pitch_deg, and user_value and
    launch (its number in the sweep file; columns launch_vx, launch_vz) when the sweep has them.
    ``.to_xarray()`` gives the labelled arrays. Tasks that
    failed are left out of the frame and listed in ``df.attrs['errors']`` (also logged), with the files
    that are incomplete or corrupt (a warning names each: rerun ``glide sweep`` to recompute them) and the
    tasks that timed out or lost their process in the last run. Tasks not computed yet (an interrupted
    sweep) are listed in ``df.attrs['missing']`` (one warning line)."""
    import pandas as pd

    from ..io.paths import under

    p = Path(path)
    meta = p / "sweep.json"
    if not meta.is_file():
        raise ParameterError(f"{str(path)!r} is not a sweep folder (no sweep.json): run `glide sweep` first")
    info = _sweep_info(meta)
    frames, corrupt, errors, missing = [], [], [], []
    for i, t in zip(info["ids"], info["tasks"]):
        label = {k: t[k] for k in TASK_DIMS}
        try:
            under(p, part_name(i))  # a file name of glide's own (checked above) and no link out of the folder
            data, why = read_part(p, i)
        except OutputError as exc:
            data, why = None, str(exc)
        if data is not None:
            try:
                frames.append(pd.read_parquet(io.BytesIO(data)))
                continue
            except Exception as exc:  # noqa: BLE001  verified but unreadable: written by something else
                why = f"it is not a Parquet file of a sweep ({type(exc).__name__})"
        if why:
            corrupt.append((str(p / part_name(i)), why))
            errors.append(dict(label, error=f"{part_name(i)} is incomplete or corrupt: {why}"))
        elif i in info["failures"]:
            errors.append(dict(label, error=str(info["failures"][i])))
        else:
            missing.append(label)
    _warn_corrupt(corrupt, "left out (rerun `glide sweep` to recompute it)")
    if missing:
        log.warning("%d of %d tasks of %s have no results yet (an interrupted sweep): rerun `glide sweep` to "
                    "finish", len(missing), len(info["ids"]), str(path))
    if not frames:
        raise ParameterError(f"{str(path)!r} holds no results yet"
                             + (f" ({len(corrupt)} incomplete or corrupt files: rerun `glide sweep`)" if corrupt
                                else ""))
    df = pd.concat(frames, ignore_index=True)
    bad = df[df["error"] != ""]
    errors = [dict(r) for _, r in bad[list(TASK_DIMS) + ["error"]].iterrows()] + errors
    for e in errors:
        log.warning("sweep task failed: %s", e)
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
    out.attrs["missing"] = missing
    return out
