"""Exception classes of glidecore.

Every error the package raises on bad input is a :class:`GlideError`, so a
caller (and the CLI, which turns them into one line and exit status 2) can
catch them all at once; each subclass also derives from the matching builtin
exception so that generic ``except ValueError`` code keeps working.
"""

from __future__ import annotations


class GlideError(Exception):
    """Base class of every error raised by glidecore on bad input."""


class DataDirectoryError(GlideError, FileNotFoundError):
    """The data folder could not be found."""


class DataFileError(GlideError, ValueError):
    """A data file is missing, unreadable or malformed.

    The message names the file and what is wrong with it.
    """

    def __init__(self, path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class UnknownSpeciesError(GlideError, LookupError):
    """A species id that is not in the registry."""


class ParameterError(GlideError, ValueError):
    """An impossible or non-finite physical or numerical parameter."""


class OutOfRangeError(GlideError, ValueError):
    """An angle of attack outside the measured range of a coefficient model."""


class OutputError(GlideError, OSError):
    """An output path that cannot be written (a file where a folder is needed, no permission, ...)."""
