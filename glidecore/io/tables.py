"""The checks every TOML input file's tables get (design files, scenario files): an error naming the file, and
a section that must be a table of known keys.

Each file format keeps its own keys and values; what they share is here, so that a section with an unknown
key reads the same in every format: ``FILE: [section] has unknown key(s) [...]; known keys are [...]``.
"""

from __future__ import annotations

from typing import NoReturn

from ..errors import DataFileError
from .names import listed


def file_error(where, msg: str) -> NoReturn:
    """Raise :class:`~glidecore.errors.DataFileError` naming the file ``where``."""
    raise DataFileError(where, msg)


def kind_of(value) -> str:
    """What a value is, without its content (``a list``): for messages that must not echo a file."""
    return f"a {type(value).__name__}"


def known_keys(where, section: str, table, known, shown=repr) -> dict:
    """Return ``table`` if it is a table (a dict) whose keys are all in ``known``, else raise DataFileError
    naming the file ``where`` and the ``section``; ``shown(table)`` says in the message what was given
    instead of a table."""
    if not isinstance(table, dict):
        file_error(where, f"{section} must be a table, got {shown(table)}")
    unknown = sorted(set(table) - set(known))
    if unknown:
        file_error(where, f"{section} has unknown key(s) {listed(unknown)}; known keys are {sorted(known)}")
    return table
