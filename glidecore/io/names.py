"""Identifiers in user files: names, never paths or code.

A species id, a scenario name or a sweep name becomes part of file names (reports, caches, FMUs, CSVs)
and of generated code (the FMU's model identifier). So it is checked where the file is read against one
pattern: a letter, then letters, digits, ``_`` or ``-``, at most :data:`MAX_LENGTH` characters in all.
Nothing else (no ``/``, ``.``, spaces, quotes or non-ASCII letters) can then reach a path or a program.
"""

from __future__ import annotations

import re

from ..errors import DataFileError, ParameterError

#: the longest identifier accepted (file systems allow 255 bytes per name; glide adds suffixes)
MAX_LENGTH = 64
PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
RULE = (f"a letter, then letters, digits, '_' or '-' (at most {MAX_LENGTH} characters; no '/', '.', spaces "
        "or other characters)")


def is_identifier(value) -> bool:
    """True when ``value`` is a string that :func:`check_identifier` accepts."""
    return (isinstance(value, str) and len(value) <= MAX_LENGTH
            and PATTERN.fullmatch(value) is not None)


def _shown(value) -> str:
    """A short, printable form of a rejected value for an error message (never the whole of a long text)."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def listed(items, n: int = 10) -> str:
    """``items`` for an error message: the first ``n`` (each shortened), then how many more (a file with 60,000
    unknown keys once made a 589 kB message)."""
    items = list(items)
    shown = ", ".join(_shown(x) for x in items[:n])
    return f"[{shown}" + (f", ... and {len(items) - n:,} more]" if len(items) > n else "]")


def check_identifier(value, where=None, key: str = "id") -> str:
    """Return ``value`` if it is a valid identifier, else raise a clear error.

    Parameters
    ----------
    value : object
        The identifier as read from a file or given to the API.
    where : path-like or None
        The file it comes from: DataFileError naming that file and ``key``; None gives ParameterError.
    key : str
        The key it was read from, for the message (``id``, ``name``, ...).
    """
    if is_identifier(value):
        return value
    problem = f"{key} {_shown(value)} is not a valid name: use {RULE}"
    if where is None:
        raise ParameterError(problem)
    raise DataFileError(where, problem)


def safe_identifier(text: str, fallback: str = "x") -> str:
    """A valid identifier made from any ``text`` (invalid characters become ``_``), for names glide derives
    itself (e.g. from a file's stem), never to accept a user's invalid name silently."""
    name = re.sub(r"[^A-Za-z0-9_-]", "_", str(text))[:MAX_LENGTH]
    if not name or not name[0].isalpha():
        name = (fallback + "_" + name)[:MAX_LENGTH]
    return name


def c_name(name: str) -> str:
    """A C identifier (and FMI model identifier) from a checked name: ``-`` becomes ``_``; anything else
    outside ``[A-Za-z0-9_]`` too, and a leading ``s_`` if it would not start with a letter."""
    s = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
    return s if s[:1].isalpha() else f"s_{s}"
