"""Readers for the coefficient data files, with strict validation.

Every reader returns plain float arrays with angles in **degrees** as stored
(conversion to radians happens in :mod:`glidecore.fitting`), and raises
:class:`~glidecore.errors.DataFileError` naming the file, the row and the
problem for anything malformed: a non-numeric cell, a missing column, NaN or
infinite values, unsorted or duplicate angles.

A data file is untrusted (a species file from a colleague may name any file): only regular, non-empty
files of bounded size are opened (:func:`glidecore.io.paths.regular_input_file`), and no message ever
shows a file's content: errors give the file, the row and column, and what was expected.
"""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np

from ..errors import DataFileError
from .paths import regular_input_file

log = logging.getLogger(__name__)


def _cell(path, row_no: int, col_name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DataFileError(path, f"row {row_no}, column {col_name!r}: not a number") from None
    if not np.isfinite(value):
        raise DataFileError(
            path, f"row {row_no}, column {col_name!r}: not finite (NaN or infinite values are not allowed)"
        )
    return value


def is_number(text: str) -> bool:
    """Whether ``text`` reads as a number (``float`` accepts it): how the readers of glide's CSV files (here and
    :mod:`glidecore.analysis.trajectory_file`) tell a header line from a first row of data."""
    try:
        float(text)
    except ValueError:
        return False
    return True


#: the most rows of a coefficient table read (the published tables have tens, a fine polar hundreds; the spline
#: fit of 1e6 rows took over 300 s): counted while reading, before anything is fitted (GLIDE_FORCE=1 lifts it)
MAX_TABLE_ROWS = 20_000


def _read_rows(path: Path) -> list[list[str]]:
    from .limits import forced

    regular_input_file(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = []
            for r in csv.reader(fh):
                if any(c.strip() for c in r):
                    rows.append(r)
                    if len(rows) > MAX_TABLE_ROWS + 1 and not forced():
                        raise DataFileError(path, f"more than {MAX_TABLE_ROWS:,} rows, more than a coefficient table "
                                                  "has (thin the table, or set GLIDE_FORCE=1 to read it anyway)")
    except UnicodeDecodeError:
        raise DataFileError(path, "not a CSV text file (not UTF-8 text)") from None
    except csv.Error as exc:
        raise DataFileError(path, f"not a readable CSV text file ({type(exc).__name__})") from None
    except OSError as exc:
        raise DataFileError(path, f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    if not rows:
        raise DataFileError(path, "file is empty")
    return rows


def hint_radians(path, alpha_deg: np.ndarray) -> None:
    """Log a warning when angles said to be degrees look like radians (all within +-pi/2 rad and spanning
    less than 3.2 'degrees'): read as degrees they give a model of a sliver of angles and no equilibria."""
    a = np.asarray(alpha_deg, dtype=float)
    if a.size >= 2 and np.all(np.abs(a) <= np.pi / 2 + 1e-9) and np.ptp(a) < 3.2:
        log.warning("%s: the angles of attack span only %.3g to %.3g deg; if this column holds radians, convert "
                    "it to degrees (glide reads angles of attack in degrees)", path, a.min(), a.max())


def check_angles(path, alpha_deg: np.ndarray, what: str = "angle of attack") -> None:
    """Raise DataFileError unless ``alpha_deg`` is strictly increasing."""
    d = np.diff(alpha_deg)
    if np.any(d == 0):
        i = int(np.flatnonzero(d == 0)[0])
        raise DataFileError(path, f"duplicate {what} {alpha_deg[i]:g} deg (data rows {i + 1} and {i + 2}); remove one")
    if np.any(d < 0):
        i = int(np.flatnonzero(d < 0)[0])
        raise DataFileError(
            path, f"{what} not sorted: {alpha_deg[i]:g} deg is followed by {alpha_deg[i + 1]:g} deg (data rows {i + 1}-{i + 2}); sort the file by angle"
        )


def read_xy_csv(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a two-column CSV without header: angle of attack (deg), coefficient.

    Returns
    -------
    alpha_deg, value : ndarray
        Strictly increasing angles in degrees and the coefficient at each.
    """
    path = Path(path)
    rows = _read_rows(path)
    if not is_number(rows[0][0]):
        raise DataFileError(
            path, "expected two numeric columns (alpha_deg, coefficient) without header; row 1 is not numeric"
        )
    a, y = [], []
    for i, r in enumerate(rows, start=1):
        if len(r) != 2:
            raise DataFileError(path, f"row {i}: expected 2 columns (alpha_deg, coefficient), found {len(r)}")
        a.append(_cell(path, i, "alpha_deg", r[0]))
        y.append(_cell(path, i, "coefficient", r[1]))
    alpha, value = np.array(a), np.array(y)
    check_angles(path, alpha)
    hint_radians(path, alpha)
    return alpha, value


def read_table_csv(path, columns: dict[str, tuple[str, ...]]) -> dict[str, np.ndarray]:
    """Read a CSV with a header row and pick columns by name.

    Parameters
    ----------
    path : path-like
    columns : dict
        Output key -> accepted header names (case-insensitive, first match
        wins), e.g. ``{"alpha_deg": ("aoa",), "cd": ("cw", "cw1")}``.

    Returns
    -------
    dict of ndarray
        The requested columns; the first requested column is taken to be the
        angle of attack in degrees and must be strictly increasing.
    """
    path = Path(path)
    rows = _read_rows(path)
    header = [h.strip().lower() for h in rows[0]]
    if is_number(header[0]):
        raise DataFileError(path, "expected a header row naming the columns; row 1 is numeric")
    index = {}
    for key, names in columns.items():
        for n in names:
            if n.lower() in header:
                index[key] = header.index(n.lower())
                break
        else:
            raise DataFileError(
                path, f"missing column {key!r}: expected a header named one of {list(names)} in row 1 "
                      f"(it has {len(header)} column{'s' if len(header) != 1 else ''})"
            )
    if len(rows) < 2:
        raise DataFileError(path, "no data rows after the header")
    out = {k: [] for k in columns}
    for i, r in enumerate(rows[1:], start=2):
        if len(r) < len(header):
            raise DataFileError(path, f"row {i}: expected {len(header)} columns, found {len(r)}")
        for key, j in index.items():
            out[key].append(_cell(path, i, key, r[j]))
    arrays = {k: np.array(v) for k, v in out.items()}
    first = next(iter(columns))
    check_angles(path, arrays[first])
    if first.endswith("_deg"):
        hint_radians(path, arrays[first])
    return arrays


def read_mat(path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Read row or column vectors from a MATLAB .mat file.

    Raises DataFileError if the file is not a .mat file, an expected array is
    missing, the arrays differ in length, or any value is not finite.
    """
    from scipy.io import loadmat

    path = regular_input_file(Path(path))
    try:
        mat = loadmat(path)
    except Exception as exc:  # scipy raises several unrelated types for a bad file
        raise DataFileError(path, f"not a readable MATLAB .mat file ({type(exc).__name__})") from None
    found = sum(1 for k in mat if not k.startswith("__"))
    out = {}
    for k in keys:
        if k not in mat:
            raise DataFileError(path, f"missing array {k!r}: expected arrays {list(keys)} ({found} other arrays "
                                      "found)")
        try:
            arr = np.asarray(mat[k], dtype=float).ravel()
        except (TypeError, ValueError):
            raise DataFileError(path, f"array {k!r} is not numeric") from None
        bad = ~np.isfinite(arr)
        if bad.any():
            raise DataFileError(path, f"array {k!r} has a non-finite value at index {int(np.flatnonzero(bad)[0])}")
        out[k] = arr
    sizes = {k: v.size for k, v in out.items()}
    if len(set(sizes.values())) != 1:
        raise DataFileError(path, f"arrays differ in length: {sizes}")
    return out
