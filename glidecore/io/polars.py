"""Readers of aerodynamic solvers' polars: XFOIL (6.9x), XFLR5 (6.x) and the CSV of AeroSandbox / NeuralFoil.

A polar file is recognised by its content, whatever its suffix (``.pol``, ``.txt``, ``.dat``, ``.csv``):

XFOIL and XFLR5 (:func:`read_polar`)
    A header of a dozen lines (the program and version, ``Calculated polar for: NAME``, the polar type
    ``1 1 Reynolds number fixed``, ``xtrf``, and ``Mach = M  Re = R e 6  Ncrit = N``), a line of column
    names starting with ``alpha``, a line of dashes, and one row of numbers per converged angle. XFOIL
    names its columns in single words (``Top_Xtr``); XFLR5 6.x in ten names of which two have two words
    (``Top Xtr``, ``Bot Xtr``), and XFLR5 6.4x-6.6x write 12 numbers under them: the columns are found by
    name (``alpha``, ``CL``, ``CD`` are the first three in every version) and every row must have as many
    numbers as the first row, and at least as many as the header names.
CSV (:func:`read_polar`)
    A header row naming ``alpha`` (degrees), ``CL`` and ``CD`` (any case) and at least one column a
    solver writes (``analysis_confidence``, ``Top_Xtr``, ``Bot_Xtr``, ``CDp``, ``Re``): what users of
    AeroSandbox / NeuralFoil save with pandas (an unnamed index column is ignored). ``Re``, ``mach``
    and ``n_crit`` columns, when present, give the conditions; several Reynolds numbers in one file are
    a family (:func:`read_polar_family`).

The angles are sorted (XFOIL appends its sweeps in the order they were run, e.g. 0 to 15 and then 0 to
-5 deg); a row repeated with the same numbers is dropped, two different rows at one angle are an error.

**Non-converged angles.** XFOIL and XFLR5 leave out the angles where the boundary layer did not converge.
Such a gap is found where two neighbouring angles lie more than 1.5 steps apart (the step being the
median spacing of the polar) and kept: :attr:`SolverPolar.gaps` gives each with its angles and the number
of missing angles; nothing here fills it. (The spline fitted to the points interpolates across it; the
species, the CLI and the report say so, naming the angles.)

Every error is a :class:`~glidecore.errors.DataFileError` of one line naming the file and the line, and
never showing the file's content.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DataFileError
from .paths import regular_input_file

#: the most polar files one family (a folder or a list) may hold
MAX_FAMILY_FILES = 200
#: the longest airfoil name kept from a header (characters)
MAX_NAME = 120
#: a gap: neighbouring angles more than this many median steps apart
GAP_STEPS = 1.5

_ALPHA = ("alpha", "alpha_deg", "aoa")
_CL = ("cl",)
_CD = ("cd",)
_SOLVER_CSV_COLUMNS = ("analysis_confidence", "top_xtr", "bot_xtr", "cdp", "re", "reynolds")
_RE_COLUMNS = ("re", "reynolds")
_MACH_COLUMNS = ("mach", "ma")
_NCRIT_COLUMNS = ("n_crit", "ncrit")
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_CONDITIONS = re.compile(rf"Mach\s*=\s*({_NUM})\s+Re\s*=\s*({_NUM})\s*(?:e\s*([-+]?\d+))?\s+Ncrit\s*=\s*({_NUM})"
                         rf"(?:\s+({_NUM}))?", re.IGNORECASE)
_TYPE_LINE = re.compile(r"^\s*([123])\s+([123])\s+Reynolds", re.IGNORECASE)
_XFOIL = re.compile(r"XFOIL\s+Version\s+(\d+(?:\.\d+)*)", re.IGNORECASE)
_XFLR5 = re.compile(r"xflr5\s+v\s*(\d+(?:\.\d+)*)", re.IGNORECASE)
#: what the Reynolds number of a header means, by polar type
REYNOLDS_MEANING = {1: "Re (fixed)", 2: "Re sqrt(CL) (fixed: Re varies as 1/sqrt(CL))", 3: "Re CL (fixed)"}


@dataclass(frozen=True)
class PolarGap:
    """Angles a solver left out (not converged) inside a polar: no point between ``lo_deg`` and ``hi_deg``.

    Attributes
    ----------
    lo_deg, hi_deg : float
        The converged angles on either side of the gap (degrees, as in the file).
    missing : int
        How many angles at the polar's step are missing between them.
    """

    lo_deg: float
    hi_deg: float
    missing: int

    def as_dict(self) -> dict:
        return {"lo_deg": self.lo_deg, "hi_deg": self.hi_deg, "missing": self.missing}

    def text(self) -> str:
        return (f"no converged point between {self.lo_deg:g} and {self.hi_deg:g} deg "
                f"({self.missing} angle{'s' if self.missing != 1 else ''} missing)")


@dataclass(frozen=True)
class SolverPolar:
    """One solver polar: its points (angles in degrees, sorted) and the conditions of its header.

    Made by :func:`read_polar` and :func:`read_polar_family`, not by hand.

    Parameters
    ----------
    path : Path
        The file read.
    tool : str
        'XFOIL', 'XFLR5', 'XFOIL format' (the layout without the program line) or 'CSV'.
    version : str or None
        The program's version from the first line ('6.99', '6.61').
    airfoil : str
        The name after ``Calculated polar for:`` (CSV: the file's stem).
    reynolds, mach, ncrit : float or None
        The chord Reynolds number, Mach number and e^N transition amplification of the header (None: not
        stated). For a type-2 polar ``reynolds`` is Re sqrt(CL) (see :data:`REYNOLDS_MEANING`).
    polar_type : int or None
        1 fixed Re, 2 fixed Re sqrt(CL), 3 fixed Re CL (the ``1 1 Reynolds number fixed`` line).
    alpha_deg, cl, cd : ndarray
        The converged points, strictly increasing in angle.
    step_deg : float or None
        The median spacing of the angles.
    gaps : tuple of PolarGap
        The non-converged stretches inside the polar.
    duplicates_dropped : int
        Rows repeated with the same numbers (a sweep run twice through one angle), dropped.
    extra : dict
        Further header facts the reader kept (merged into :meth:`metadata`).
    """

    path: Path
    tool: str
    version: str | None
    airfoil: str
    reynolds: float | None
    mach: float | None
    ncrit: float | None
    polar_type: int | None
    alpha_deg: np.ndarray = field(repr=False)
    cl: np.ndarray = field(repr=False)
    cd: np.ndarray = field(repr=False)
    step_deg: float | None = None
    gaps: tuple = ()
    duplicates_dropped: int = 0
    extra: dict = field(default_factory=dict, repr=False)

    #: the kind of data a solver's polar is (issue 29's vocabulary): no noise, but convergence artefacts
    data_kind = "computed"

    def metadata(self) -> dict:
        """JSON-ready: the file's name (never its folder), the tool and the conditions, the gaps."""
        out = {"file": self.path.name, "tool": self.tool, "version": self.version, "airfoil": self.airfoil,
               "reynolds": self.reynolds, "mach": self.mach, "ncrit": self.ncrit, "polar_type": self.polar_type,
               "reynolds_meaning": REYNOLDS_MEANING.get(self.polar_type or 1),
               "data_kind": self.data_kind, "n_points": int(self.alpha_deg.size),
               "alpha_range_deg": [float(self.alpha_deg[0]), float(self.alpha_deg[-1])],
               "step_deg": self.step_deg, "gaps": [g.as_dict() for g in self.gaps],
               "duplicates_dropped": self.duplicates_dropped}
        out.update(self.extra)
        return out


# --- reading ---------------------------------------------------------------------------------------------
def _text_of(path: Path) -> str:
    regular_input_file(path, "polar file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DataFileError(path, f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    if b"\x00" in raw[:65536]:
        raise DataFileError(path, "not a text file (it has NUL bytes): give the polar as XFOIL or XFLR5 wrote it")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")  # XFLR5 on Windows writes airfoil names in the local code page


def _clean_name(text: str) -> str:
    name = "".join(ch for ch in text if ch.isprintable()).strip()
    return name[:MAX_NAME]


def sniff_polar(path) -> str | None:
    """What kind of polar ``path`` holds, from its first lines: 'xfoil' (XFOIL, XFLR5 or their layout), 'csv'
    (a solver CSV) or None (not a solver polar: a plain ``alpha_deg,cl,cd`` table, an airfoil's
    coordinates, anything else). Reads at most 64 kB; never raises for content (a file that cannot be read
    at all raises DataFileError)."""
    p = Path(path)
    regular_input_file(p, "polar file")
    try:
        with open(p, "rb") as fh:
            head = fh.read(65536)
    except OSError as exc:
        raise DataFileError(p, f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    if b"\x00" in head:
        return None
    text = head.decode("latin-1")
    lines = text.splitlines()
    for i, line in enumerate(lines[:60]):
        if _XFOIL.search(line) or _XFLR5.search(line) or "calculated polar for" in line.lower():
            return "xfoil"
        words = line.split()
        if words and words[0].lower() == "alpha" and any(set(n.strip()) <= set("- ") and "-" in n
                                                         for n in lines[i + 1:i + 2]):
            return "xfoil"
    first = next((ln for ln in lines if ln.strip()), "")
    if "," in first:
        names = {c.strip().strip('"').lower() for c in first.split(",")}
        if names & set(_ALPHA) and names & set(_CL) and names & set(_CD) and names & set(_SOLVER_CSV_COLUMNS):
            return "csv"
    return None


def read_polar(path) -> SolverPolar:
    """Read one solver polar (XFOIL, XFLR5 or a solver CSV; see the module docstring).

    A CSV holding several Reynolds numbers is a family: read it with :func:`read_polar_family`.

    Parameters
    ----------
    path : path-like
        The polar file (a regular file; its content is never echoed in an error).

    Returns
    -------
    SolverPolar
        The converged points (angles in degrees, strictly increasing) and the header's conditions.

    Raises
    ------
    DataFileError
        One line naming the file and the line: not a polar, a header without ``alpha``/``CL``/``CD``, a
        header line that does not parse, a row that is not numbers or has too few, a truncated file, no
        data, a non-positive drag, two different rows at one angle.
    """
    p = Path(path)
    kind = sniff_polar(p)
    if kind is None:
        raise DataFileError(p, "not a solver polar: expected XFOIL or XFLR5 output (a header with 'Calculated "
                               "polar for', a line of column names starting with 'alpha' and a line of dashes) "
                               "or a CSV with columns alpha, CL, CD and a solver's columns (Re, "
                               "analysis_confidence, Top_Xtr)")
    if kind == "csv":
        members = _read_csv(p)
        if len(members) != 1:
            res = ", ".join(f"{m.reynolds:g}" for m in members)
            raise DataFileError(p, f"holds polars at {len(members)} Reynolds numbers ({res}): a family; read it "
                                   "with read_polar_family, or choose one with 'reynolds = ...' in a species file")
        return members[0]
    return _read_xfoil(p)


def _read_xfoil(p: Path) -> SolverPolar:
    lines = _text_of(p).splitlines()
    tool, version, airfoil, ptype = "XFOIL format", None, p.stem, None
    re_, mach, ncrit = None, None, None
    header = None
    for i, line in enumerate(lines):
        m = _XFOIL.search(line)
        if m and tool == "XFOIL format":
            tool, version = "XFOIL", m.group(1)
        m = _XFLR5.search(line)
        if m and tool == "XFOIL format":
            tool, version = "XFLR5", m.group(1)
        low = line.lower()
        if "calculated polar for" in low:
            airfoil = _clean_name(line.split(":", 1)[1] if ":" in line else "") or p.stem
        m = _TYPE_LINE.match(line)
        if m:
            ptype = int(m.group(1))
        if "ncrit" in low and "mach" in low:
            m = _CONDITIONS.search(line)
            if m is None:
                raise DataFileError(p, f"line {i + 1}: the conditions line does not read as 'Mach = M  Re = R e E  "
                                       "Ncrit = N' (a damaged header?)")
            exponent = m.group(3) or "0"
            if len(exponent.lstrip("+-")) > 2:
                raise DataFileError(p, f"line {i + 1}: the Reynolds number's exponent has more than 2 digits")
            mach = float(m.group(1))
            re_ = float(m.group(2)) * 10.0 ** int(exponent)
            ncrit = float(m.group(4))
            if not all(math.isfinite(v) for v in (mach, re_, ncrit)) or re_ <= 0:
                raise DataFileError(p, f"line {i + 1}: Mach, Re and Ncrit must be finite numbers, Re > 0")
        words = line.split()
        if words and words[0].lower() == "alpha":
            header = i
            break
    if header is None:
        raise DataFileError(p, f"ends at line {len(lines)} before a line of column names starting with 'alpha' (a "
                               "truncated file?)")
    names = re.sub(r"\b(Top|Bot)\s+(Xtr|Itr)\b", r"\1_\2", lines[header], flags=re.IGNORECASE).lower().split()
    for need in ("cl", "cd"):
        if need not in names:
            raise DataFileError(p, f"line {header + 1}: the column names lack {need.upper()!r} (expected 'alpha CL "
                                   "CD ...')")
    ia, il, idr = 0, names.index("cl"), names.index("cd")
    start = header + 1
    if start < len(lines) and set(lines[start].strip()) <= set("- ") and "-" in lines[start]:
        start += 1
    rows, line_no, width = [], [], None
    for j in range(start, len(lines)):
        # a Fortran field too narrow for its value is all asterisks, run into its neighbour: split it off
        words = re.sub(r"\*+", lambda m: f" {m.group(0)} ", lines[j]).split()
        if not words:
            continue
        if width is None:
            width = len(words)
            if width < len(names):
                raise DataFileError(p, f"line {j + 1}: {width} numbers where the header names {len(names)} columns "
                                       "(a truncated line?)")
        if len(words) != width:
            raise DataFileError(p, f"line {j + 1}: {len(words)} numbers where the rows above have {width} (a "
                                   "truncated or damaged line?)")
        vals = []
        for k in (ia, il, idr):
            try:
                v = float(words[k])
            except ValueError:
                what = "asterisks: a value too large for its field" if set(words[k]) <= {"*"} else "not a number"
                raise DataFileError(p, f"line {j + 1}, column {names[k]!r}: {what}") from None
            if not np.isfinite(v):
                raise DataFileError(p, f"line {j + 1}, column {names[k]!r}: not finite")
            vals.append(v)
        for k, w in enumerate(words):  # every other cell must still be a number: a damaged row is refused
            if k not in (ia, il, idr):
                try:
                    float(w)
                except ValueError:
                    raise DataFileError(p, f"line {j + 1}: cell {k + 1} is not a number (a damaged line?)") from None
        rows.append(vals)
        line_no.append(j + 1)
    if not rows:
        raise DataFileError(p, f"no data rows after the column names (line {header + 1}): a truncated file, or a "
                               "polar with no converged angle")
    a, cl, cd = (np.array(c) for c in zip(*rows))
    return _finish(p, tool, version, airfoil, re_, mach, ncrit, ptype, a, cl, cd, np.array(line_no))


def _finish(p, tool, version, airfoil, re_, mach, ncrit, ptype, a, cl, cd, line_no, extra=None) -> SolverPolar:
    bad = np.flatnonzero(cd <= 0)
    if bad.size:
        raise DataFileError(p, f"line {line_no[bad[0]]}: the drag coefficient is not positive")
    order = np.argsort(a, kind="stable")
    a, cl, cd, line_no = a[order], cl[order], cd[order], line_no[order]
    keep = np.ones(a.size, bool)
    dropped = 0
    for i in np.flatnonzero(np.diff(a) == 0):
        if cl[i] == cl[i + 1] and cd[i] == cd[i + 1]:
            keep[i + 1] = False
            dropped += 1
        else:
            lo, hi = sorted((int(line_no[i]), int(line_no[i + 1])))
            raise DataFileError(p, f"lines {lo} and {hi}: two different results at alpha = {a[i]:g} deg (two runs "
                                   "in one file?); keep one of them")
    a, cl, cd = a[keep], cl[keep], cd[keep]
    if a.size < 2:
        raise DataFileError(p, f"only {a.size} converged angle: a polar needs several")
    step, gaps = find_gaps(a)
    return SolverPolar(p, tool, version, airfoil, re_, mach, ncrit, ptype, a, cl, cd, step, gaps, dropped,
                       extra or {})


def find_gaps(alpha_deg) -> tuple[float | None, tuple]:
    """(median step, gaps) of sorted angles: a gap where neighbours lie more than :data:`GAP_STEPS` median
    steps apart, with round(spacing / step) - 1 angles missing (at least 1)."""
    a = np.asarray(alpha_deg, float)
    d = np.diff(a)
    if d.size == 0:
        return None, ()
    step = float(np.median(d))
    if d.size < 3:
        return step, ()
    gaps = tuple(PolarGap(float(a[i]), float(a[i + 1]), max(1, int(round(d[i] / step)) - 1))
                 for i in np.flatnonzero(d > GAP_STEPS * step))
    return step, gaps


def _read_csv(p: Path) -> list[SolverPolar]:
    text = _text_of(p)
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error as exc:
        raise DataFileError(p, f"not a readable CSV file ({type(exc).__name__})") from None
    numbered = [(i + 1, r) for i, r in enumerate(rows) if any(c.strip() for c in r)]
    if not numbered:
        raise DataFileError(p, "file is empty")
    head_no, head = numbered[0]
    names = [c.strip().strip('"').lower() for c in head]

    def col(options, required):
        for n in options:
            if n in names:
                return names.index(n)
        if required:
            raise DataFileError(p, f"line {head_no}: no column named one of {list(options)}")
        return None

    ia, il, idr = col(_ALPHA, True), col(_CL, True), col(_CD, True)
    ire, ima, inc = col(_RE_COLUMNS, False), col(_MACH_COLUMNS, False), col(_NCRIT_COLUMNS, False)
    ico = col(("analysis_confidence",), False)
    cols = [c for c in (ia, il, idr, ire, ima, inc, ico) if c is not None]
    values, line_no = [], []
    for n, r in numbered[1:]:
        if len(r) < len(names):
            raise DataFileError(p, f"line {n}: {len(r)} cells where the header has {len(names)} (a truncated line?)")
        row = []
        for c in cols:
            try:
                v = float(r[c])
            except ValueError:
                raise DataFileError(p, f"line {n}, column {names[c]!r}: not a number") from None
            if not np.isfinite(v):
                raise DataFileError(p, f"line {n}, column {names[c]!r}: not finite")
            row.append(v)
        values.append(row)
        line_no.append(n)
    if not values:
        raise DataFileError(p, f"no data rows after the header (line {head_no})")
    table = dict(zip(cols, np.array(values).T))
    lines = np.array(line_no)
    res = table[ire] if ire is not None else np.full(lines.size, np.nan)
    out = []
    for r in (np.unique(res) if ire is not None else [np.nan]):
        sel = res == r if ire is not None else np.ones(lines.size, bool)

        def const(c, what):
            if c is None:
                return None
            v = np.unique(table[c][sel])
            if v.size != 1:
                raise DataFileError(p, f"column {names[c]!r} takes {v.size} values at one Reynolds number: one {what} "
                                       "per polar")
            return float(v[0])

        extra = {}
        if ico is not None:
            extra["min_analysis_confidence"] = float(np.min(table[ico][sel]))
        out.append(_finish(p, "CSV", None, p.stem, None if ire is None else float(r), const(ima, "Mach number"),
                           const(inc, "Ncrit"), 1, table[ia][sel], table[il][sel], table[idr][sel], lines[sel],
                           extra))
    return out


# --- families --------------------------------------------------------------------------------------------
def _norm(name: str) -> str:
    return re.sub(r"[\s_\-]", "", name.lower())


def polar_files(folder) -> list[Path]:
    """The files of ``folder`` that are solver polars (:func:`sniff_polar`), sorted by name (empty or unreadable
    files are none); DataFileError if the folder holds more than :data:`MAX_FAMILY_FILES` files."""
    p = Path(folder)
    files = sorted(f for f in p.iterdir() if f.is_file() and not f.name.startswith("."))
    if len(files) > MAX_FAMILY_FILES:
        raise DataFileError(p, f"holds {len(files)} files, more than the {MAX_FAMILY_FILES} a polar family may have")
    out = []
    for f in files:
        try:
            if sniff_polar(f) is not None:
                out.append(f)
        except DataFileError:  # an empty or unreadable file is no polar of the family
            continue
    return out


def read_polar_family(source) -> tuple[SolverPolar, ...]:
    """The polars of one airfoil at several Reynolds numbers, sorted by Re.

    Parameters
    ----------
    source : path or list of paths
        A folder (its files that are solver polars are read; other files, such as an airfoil's coordinates,
        are skipped), a list of polar files, or one CSV with a ``Re`` column taking several values.

    Returns
    -------
    tuple of SolverPolar
        The members in increasing Reynolds number (all type-1 polars, one per Re).

    Raises
    ------
    DataFileError
        A member without a Reynolds number, a type-2 or type-3 polar, two members at the same Re, members of different airfoils or
        at different Ncrit, no polar at all, more than :data:`MAX_FAMILY_FILES` files.
    """
    if isinstance(source, (str, os.PathLike)):
        p = Path(source)
        if p.is_dir():
            files = polar_files(p)
            if not files:
                raise DataFileError(p, "holds no solver polar (XFOIL, XFLR5 or a solver CSV)")
            where = p
        else:
            files, where = [p], p
    else:
        files = [Path(f) for f in source]
        if not files:
            raise DataFileError("(no file)", "a polar family needs at least one polar file")
        if len(files) > MAX_FAMILY_FILES:
            raise DataFileError(files[0], f"a family of {len(files)} files, more than the {MAX_FAMILY_FILES} allowed")
        where = files[0].parent
    members = []
    for f in files:
        if sniff_polar(f) == "csv":
            members.extend(_read_csv(f))
        else:
            members.append(read_polar(f))
    for m in members:
        if m.reynolds is None:
            raise DataFileError(m.path, "states no Reynolds number: each polar of a family needs one (the 'Re =' "
                                        "of the header, or a Re column)")
        if m.polar_type not in (None, 1):  # its 'Re' is Re sqrt(CL) or Re CL: no chord Reynolds number to order by
            raise DataFileError(m.path, f"is a type {m.polar_type} polar (fixed lift, not fixed speed): a Reynolds "
                                        "family takes type 1 polars (fixed Re)")
    members.sort(key=lambda m: m.reynolds)
    for a, b in zip(members[:-1], members[1:]):
        if a.reynolds == b.reynolds:
            raise DataFileError(b.path, f"is at the same Reynolds number {b.reynolds:g} as {a.path.name}: one polar "
                                        "per Reynolds number")
    if len({_norm(m.airfoil) for m in members if m.tool != "CSV"}) > 1:
        raise DataFileError(where, "holds polars of different airfoils: a family is one airfoil at several "
                                   "Reynolds numbers")
    if len({m.ncrit for m in members if m.ncrit is not None}) > 1:
        raise DataFileError(where, "holds polars at different Ncrit: a Reynolds family keeps the transition "
                                   "criterion fixed")
    return tuple(members)


def polar_member(source, reynolds: float | None = None) -> SolverPolar:
    """One polar: :func:`read_polar` of ``source`` (``reynolds`` None), or the member of the family
    ``source`` (a folder, a list or a CSV of several Reynolds numbers) at ``reynolds`` (to a relative
    1e-6), or DataFileError listing the Reynolds numbers there are."""
    if reynolds is None:
        return read_polar(source)
    family = read_polar_family(source)
    for m in family:
        if abs(m.reynolds - reynolds) <= 1e-6 * abs(reynolds):
            return m
    where = source if isinstance(source, (str, os.PathLike)) else family[0].path.parent
    raise DataFileError(where, f"has no polar at Re = {reynolds:g}; its Reynolds numbers are "
                               + ", ".join(f"{m.reynolds:g}" for m in family))
