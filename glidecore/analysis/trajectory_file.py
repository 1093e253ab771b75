"""A user's own glide trajectory: a CSV of t, x, z with units in its header and the animal's sizes, read strictly.

Format (UTF-8 text; ``#`` lines are comments, except the ``name = value`` lines of the animal's sizes)::

    # mass_kg = 0.0927
    # area_m2 = 0.0154
    # chord_m = 0.169
    # rho_kg_m3 = 1.204        (optional, default 1.204)
    # g_m_s2 = 9.81            (optional, default 9.81)
    t_s,x_m,z_m
    0.000,3.3276,-1.5244
    0.008,3.3786,-1.5724
    ...

* The header names the three columns with their units: ``t_s`` or ``t_ms`` (also ``time_s``, or the unit in
  brackets: ``t (s)``, ``t [ms]``); ``x_m``, ``x_cm``, ``x_mm`` and the same for ``z`` (z up, any origin).
  The columns may come in any order; other columns are not allowed (a typo would be silently dropped).
* Sizes may also be given in g, cm2 and cm (``mass_g``, ``area_cm2``, ``chord_cm``), or passed to
  :func:`read_trajectory_csv` (``glide pitch-history --mass --area --chord``), which then take precedence.
* Times strictly increasing; at least :data:`glidecore.analysis.pitch_history.WINDOW` rows (the moving window
  of the kinematics).

A bad file is refused with :class:`~glidecore.errors.DataFileError` naming the file, the line and what was
expected; no message shows the file's content (the style of :mod:`glidecore.io.datafiles`), and only regular
files of bounded size are opened (:func:`glidecore.io.paths.regular_input_file`).
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

from ..checks import positive
from ..errors import DataFileError
from ..io.datafiles import is_number
from ..io.paths import regular_input_file
from ..scaling import RHO_AIR, G

#: unit -> factor to SI, per column kind
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
#: the sizes: name -> {unit: factor to SI}
SIZES = {"mass": {"kg": 1.0, "g": 1e-3}, "area": {"m2": 1.0, "cm2": 1e-4}, "chord": {"m": 1.0, "cm": 1e-2},
         "rho": {"kg_m3": 1.0}, "g": {"m_s2": 1.0}}
REQUIRED_SIZES = ("mass", "area", "chord")
#: the most rows read (a glide filmed at 125 Hz for 80 s; the filmed trials have 100-250); the fit's own limit
MAX_ROWS = 10_000
#: the largest |t| (s) and |x|, |z| (m) read: a filmed glide spans metres and seconds; 1e300 overflowed later
MAX_ABS = 1e5
#: the largest trajectory file read (10,000 rows of 100 characters), refused by its size before it is opened
MAX_BYTES = 1024 * 1024

_HEADER = re.compile(r"^\s*(t|time|x|z)\s*(?:_\s*([a-z0-9]+)|[\(\[]\s*([a-z0-9]+)\s*[\)\]])?\s*$", re.IGNORECASE)
_SIZE = re.compile(r"^#\s*([a-z]+)_([a-z0-9_]+)\s*[=:]\s*(\S+)\s*$", re.IGNORECASE)


def _column(path, line_no: int, col: int, text: str):
    """(kind, factor) of a header cell, or DataFileError (the cell's text is not shown)."""
    m = _HEADER.match(text)
    where = f"line {line_no} (the header), column {col + 1}"
    if not m:
        raise DataFileError(path, f"{where}: expected one of t_s, t_ms, x_m, x_cm, x_mm, z_m, z_cm, z_mm (a column "
                                  "name with its unit)")
    kind = "t" if m.group(1).lower() in ("t", "time") else m.group(1).lower()
    unit = (m.group(2) or m.group(3) or "").lower()
    units = TIME_UNITS if kind == "t" else LENGTH_UNITS
    if not unit:
        raise DataFileError(path, f"{where}: the {kind} column has no unit: write "
                                  + " or ".join(f"{kind}_{u}" for u in units) + " (or the unit in brackets)")
    if unit not in units:
        raise DataFileError(path, f"{where}: the unit of the {kind} column is not one of {', '.join(units)}")
    return kind, units[unit]


def _size_value(path, line_no: int, name: str, text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise DataFileError(path, f"line {line_no}: the {name} is not a number") from None
    if not np.isfinite(v) or v <= 0:
        raise DataFileError(path, f"line {line_no}: the {name} must be a finite positive number")
    return v


def read_trajectory_csv(path, mass: float | None = None, area: float | None = None, chord: float | None = None,
                        rho: float | None = None, g: float | None = None, label: str | None = None):
    """Read a trajectory file (module docstring) into a :class:`~glidecore.analysis.pitch_history.Trajectory`
    (SI units). ``mass`` (kg), ``area`` (m^2), ``chord`` (m), ``rho`` (kg/m^3), ``g`` (m/s^2) override the
    file's size lines; mass, area and chord must come from one or the other."""
    from .pitch_history import WINDOW, Trajectory

    path = Path(path)
    regular_input_file(path, "trajectory file")
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise DataFileError(path, f"{size / 2**20:.1f} MiB, more than the {MAX_BYTES // 2**20} MiB of a trajectory "
                                  f"file ({MAX_ROWS:,} rows): cut or downsample the file")
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            lines = fh.read(MAX_BYTES + 1).splitlines()
    except UnicodeDecodeError:
        raise DataFileError(path, "not a CSV text file (not UTF-8 text)") from None
    except OSError as exc:
        raise DataFileError(path, f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    sizes: dict[str, float] = {}
    header, data = None, []
    for no, line in enumerate(lines, start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _SIZE.match(s)
            if m and m.group(1).lower() in SIZES:
                name, unit = m.group(1).lower(), m.group(2).lower()
                if unit not in SIZES[name]:
                    raise DataFileError(path, f"line {no}: the unit of the {name} is not one of "
                                              f"{', '.join(SIZES[name])} (write {name}_{next(iter(SIZES[name]))} = ...)")
                if name in sizes:
                    raise DataFileError(path, f"line {no}: the {name} is given twice")
                sizes[name] = _size_value(path, no, name, m.group(3)) * SIZES[name][unit]
            continue
        if header is None:
            header = (no, s)
            continue
        data.append((no, s))
        if len(data) > MAX_ROWS:
            raise DataFileError(path, f"more than {MAX_ROWS:,} data rows: a glide of this package is at most "
                                      f"{MAX_ROWS:,} samples (cut or downsample the file)")
    if header is None:
        raise DataFileError(path, "no header row: the first line that is not a comment must name the columns, "
                                  "e.g. t_s,x_m,z_m")
    try:
        cells = next(csv.reader([header[1]]))
    except csv.Error:
        raise DataFileError(path, f"line {header[0]}: not a readable CSV header") from None
    if len(cells) != 3:
        raise DataFileError(path, f"line {header[0]}: expected 3 columns (t, x, z with units), found {len(cells)}")
    if is_number(cells[0]):
        raise DataFileError(path, f"line {header[0]}: expected a header naming the columns (t_s,x_m,z_m); this line "
                                  "is numeric")
    kinds = [_column(path, header[0], j, c) for j, c in enumerate(cells)]
    names = [k for k, _ in kinds]
    for k in ("t", "x", "z"):
        if names.count(k) != 1:
            raise DataFileError(path, f"line {header[0]}: the header must have exactly one {k} column "
                                      f"(found {names.count(k)})")
    if len(data) < WINDOW:
        raise DataFileError(path, f"{len(data)} data rows: at least {WINDOW} are needed (the moving window of the "
                                  "kinematics, paper SI section 4)")
    cols = {k: np.empty(len(data)) for k in ("t", "x", "z")}
    for i, (no, s) in enumerate(data):
        try:
            row = next(csv.reader([s]))
        except csv.Error:
            raise DataFileError(path, f"line {no}: not a readable CSV row") from None
        if len(row) != 3:
            raise DataFileError(path, f"line {no}: expected 3 columns (t, x, z), found {len(row)}")
        for j, (k, f) in enumerate(kinds):
            try:
                v = float(row[j])
            except ValueError:
                raise DataFileError(path, f"line {no}, column {k}: not a number") from None
            if not np.isfinite(v):
                raise DataFileError(path, f"line {no}, column {k}: not finite (NaN or infinite values are not "
                                          "allowed)")
            if abs(v * f) > MAX_ABS:
                raise DataFileError(path, f"line {no}, column {k}: {abs(v * f):.3g} {'s' if k == 't' else 'm'} is "
                                          f"beyond the {MAX_ABS:.0e} {'s' if k == 't' else 'm'} of a filmed glide "
                                          "(check the units in the header)")
            cols[k][i] = v * f
    dt = np.diff(cols["t"])
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise DataFileError(path, f"line {data[i + 1][0]}: the time is not later than on line {data[i][0]}; times "
                                  "must increase strictly (sort the file by time, remove repeated rows)")
    units = {"mass": "kg", "area": "m^2", "chord": "m", "rho": "kg/m^3", "g": "m/s^2"}
    for k, v in {"mass": mass, "area": area, "chord": chord, "rho": rho, "g": g}.items():
        if v is not None:
            sizes[k] = positive(k, v, units[k])
    missing = [k for k in REQUIRED_SIZES if k not in sizes]
    if missing:
        raise DataFileError(path, "the animal's " + ", ".join(missing) + " missing: add lines such as "
                            + "; ".join(f"'# {k}_{next(iter(SIZES[k]))} = ...'" for k in missing)
                            + " to the file, or pass them (--mass KG --area M2 --chord M)")
    return Trajectory(cols["t"], cols["x"], cols["z"], sizes["mass"], sizes["area"], sizes["chord"],
                      sizes.get("rho", RHO_AIR), sizes.get("g", G), label or path.name, None)


def write_trajectory_csv(path, traj) -> Path:
    """Write a :class:`~glidecore.analysis.pitch_history.Trajectory` in the format :func:`read_trajectory_csv`
    reads (SI units), atomically."""
    from ..io.output import write_atomic

    out = [f"# mass_kg = {traj.mass:.10g}", f"# area_m2 = {traj.area:.10g}", f"# chord_m = {traj.chord:.10g}",
           f"# rho_kg_m3 = {traj.rho:.10g}", f"# g_m_s2 = {traj.g:.10g}", "t_s,x_m,z_m"]
    out += [f"{t:.10g},{x:.10g},{z:.10g}" for t, x, z in zip(traj.t, traj.x, traj.z)]
    return write_atomic(Path(path), "\n".join(out) + "\n")
