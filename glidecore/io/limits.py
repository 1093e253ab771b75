"""Size limits of the jobs glide starts: estimated before the work, refused beyond a limit unless forced.

A job that a typo can make enormous (``num = 1000000000`` pitches in a sweep, ``--step 1e-9`` on a
coefficient table, ``--n 1e8`` equilibria) is counted first. Beyond its limit it is refused with a
message that gives the count, the memory it would take and how to lift the limit: ``--force`` on the
command line, ``force=True`` in the API, or the environment variable ``GLIDE_FORCE=1`` for everything.

The limits (see the docs, *Security and limits*, docs/guide/security.md):

=======================  ===============  ===================================================
limit                    value            what it bounds
=======================  ===============  ===================================================
``MAX_POINTS``           1 000 000        points of a table or time series (coefficients, scenario steps)
``MAX_EQUILIBRIA``       100 000          equilibria linearised by ``glide linearize``
``MAX_LAUNCHES``         1 000 000        trajectories integrated together (basins grids)
``MAX_SWEEP_TASKS``      100 000          tasks of one sweep
``MAX_SWEEP_VALUES``     100 000          values along one dimension of a sweep
``MAX_BYTES``            4 GiB            estimated memory of one job
=======================  ===============  ===================================================
"""

from __future__ import annotations

import logging
import os

from ..errors import ParameterError

log = logging.getLogger(__name__)

MAX_POINTS = 1_000_000
MAX_EQUILIBRIA = 100_000
MAX_LAUNCHES = 1_000_000
MAX_SWEEP_TASKS = 100_000
MAX_SWEEP_VALUES = 100_000
MAX_BYTES = 4 * 2**30
#: a job estimated to take longer than this (s, on one core) is announced, with its estimate, before it starts
SHOW_ESTIMATE_S = 60.0

FORCE_ENV = "GLIDE_FORCE"


def forced(force: bool = False) -> bool:
    """True when the limits are lifted: ``force`` or ``GLIDE_FORCE=1`` in the environment."""
    return bool(force) or os.environ.get(FORCE_ENV, "") not in ("", "0")


def _size(nbytes: float) -> str:
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("kiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.1f} {unit}"
    return f"{nbytes:.0f} B"


def _duration(seconds: float) -> str:
    if seconds >= 86400:
        return f"{seconds / 86400:.1f} days"
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} hours"
    return f"{seconds / 60:.0f} minutes"


def announce(what: str, count: float, seconds_each: float, bytes_each: float = 0.0) -> float:
    """The estimated time (s, one core) of ``count`` items of ``seconds_each``; logged as one warning line with
    the count and memory when it is over :data:`SHOW_ESTIMATE_S`."""
    seconds = float(count) * float(seconds_each)
    if seconds > SHOW_ESTIMATE_S:
        memory = f", about {_size(count * bytes_each)} of memory" if bytes_each else ""
        log.warning("%s: %s%s: estimated about %s on one core before it starts (Ctrl-C stops it)", what,
                    f"{float(count):,.0f}", memory, _duration(seconds))
    return seconds


def check_size(what: str, count, limit: int, *, bytes_each: float = 0.0, force: bool = False,
               how: str | None = "--force", seconds_each: float = 0.0) -> int:
    """Return ``count`` as an int if the job is within ``limit`` (and :data:`MAX_BYTES`), else raise.

    Parameters
    ----------
    what : str
        What is counted, for the message ("pitches of the sweep", "table points").
    count : number
        The estimated size (may be a float such as 1e11; NaN and infinity are refused).
    limit : int
        The largest count accepted without ``force``.
    bytes_each : float
        Memory per counted item, for the estimate in the message and the memory limit.
    force : bool
        Lift the limit (``--force``); ``GLIDE_FORCE=1`` does the same.
    how : str or None
        How the user lifts the limit, for the message (None: only ``GLIDE_FORCE=1``, e.g. for a file).
    seconds_each : float
        Time per item (s, one core, measured on the development machine): a job estimated over
        :data:`SHOW_ESTIMATE_S` is announced with its estimate (:func:`announce`) when it is accepted.
    """
    try:
        n = float(count)
    except (TypeError, ValueError):
        raise ParameterError(f"{what}: {count!r} is not a count") from None
    if n != n or n in (float("inf"), float("-inf")):
        raise ParameterError(f"{what}: {count!r} is not a finite count")
    if n < 0:
        raise ParameterError(f"{what}: a count cannot be negative ({count!r})")
    memory = n * bytes_each
    if not forced(force) and (n > limit or memory > MAX_BYTES):
        estimate = f" (about {_size(memory)} of memory)" if bytes_each else ""
        raise ParameterError(
            f"{what}: {n:.4g}{estimate} is more than the limit of {limit:,}"
            + (f" and {_size(MAX_BYTES)}" if bytes_each else "")
            + (f"; reduce it, or pass {how} (or set {FORCE_ENV}=1) to run it anyway" if how else
               f"; reduce it, or set {FORCE_ENV}=1 to run it anyway"))
    if seconds_each:
        announce(what, n, seconds_each, bytes_each)
    return int(n)
