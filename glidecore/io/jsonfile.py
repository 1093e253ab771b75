"""glide's one JSON writer: one policy for numpy types and for numbers that are not finite.

* numpy scalars become Python numbers, numpy arrays and tuples become lists, paths become strings;
* NaN and +-infinity become ``null``: every file and every ``--json`` output glide writes is strict JSON,
  which any reader (JavaScript, pandas, jq) accepts; a reader of glide's JSON treats null as "undefined"
  (an orbit's missing period, a bin without enough samples);
* :func:`canonical` is the text that content hashes are taken of (sorted keys, anything else
  by its ``str``): the same object always gives the same text.

Files only glide reads back keep Python's NaN tokens (``nonfinite='keep'``): the report's cache file
``page.json`` (a page renders from its cache exactly as it did when computed), a sweep's ``sweep.json`` (its
NaN values stay NaN in :func:`glidecore.analysis.sweep.open_sweep`) and the PI controller's specification
(unbounded pitch limits).

Two writers stay outside it, as they cannot import glidecore: the FMU runtime's state encoding
(:mod:`glidecore.runtime.slave_common`, carried by every FMU, which imports nothing outside the runtime) and
the Modelica runner (:mod:`glidecore.modelica.modelica_runner`, run by another Python without glide).
"""

from __future__ import annotations

import json
import math
from pathlib import PurePath

import numpy as np


NONFINITE = ("null", "error", "keep")


def plain(obj, nonfinite: str = "null", _where: str = ""):
    """``obj`` with only JSON's types: dicts (keys as str), lists, str, int, float, bool, None.

    ``nonfinite``: what a NaN or infinity becomes: 'null' (None, the default), 'error' (a ValueError naming
    where it is: the specifications built into the glide FMUs, where such a number is a bug) or 'keep' (left
    as it is, for JSON that only glide reads back: a PI controller's unbounded pitch limits)."""
    if nonfinite not in NONFINITE:
        raise ValueError(f"nonfinite must be one of {NONFINITE}, got {nonfinite!r}")
    if isinstance(obj, dict):
        return {str(k): plain(v, nonfinite, f"{_where}.{k}") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v, nonfinite, f"{_where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist(), nonfinite, _where)
    if isinstance(obj, np.generic):
        return plain(obj.item(), nonfinite, _where)
    if isinstance(obj, float) and not math.isfinite(obj):
        if nonfinite == "error":
            raise ValueError(f"{obj} at {_where.lstrip('.') or 'the top'}: only finite numbers are allowed here")
        return None if nonfinite == "null" else obj
    if isinstance(obj, PurePath):
        return str(obj)
    return obj


def dumps(obj, indent: int | None = 2, default=None, nonfinite: str = "null") -> str:
    """JSON text of ``obj`` by :func:`plain`: strict JSON (non-finite numbers as null) unless ``nonfinite`` is
    'keep' (then Python's NaN and Infinity tokens) or 'error'.

    ``default``: what to write for an object JSON has no type for (e.g. ``str``); without it such an object
    is an error.

    Raises
    ------
    TypeError
        For an object JSON has no type for, without ``default`` (a bug in the caller: it names the type).
    ValueError
        With ``nonfinite='error'``, for a NaN or infinity (the message says where).
    """
    return json.dumps(plain(obj, nonfinite), indent=indent, allow_nan=nonfinite == "keep", default=default)


def canonical(obj) -> str:
    """The text a content hash is taken of: sorted keys, unknown types by ``str``."""
    return json.dumps(obj, sort_keys=True, default=str)
