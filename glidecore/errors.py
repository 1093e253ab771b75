"""Exception classes of glidecore.

Every error the package raises on bad input is a :class:`GlideError`, so a
caller (and the CLI, which turns them into one line and exit status 2) can
catch them all at once; each subclass also derives from the matching builtin
exception so that generic ``except ValueError`` code keeps working.
"""

from __future__ import annotations

# the root classes live in the runtime package, which the FMUs carry: the model raises the same classes
from .runtime.errors import GlideError, OutOfRangeError, ParameterError

__all__ = ["GlideError", "DataDirectoryError", "DataFileError", "UnknownSpeciesError", "ParameterError",
           "OutOfRangeError", "OutputError", "RunFailedError"]


class DataDirectoryError(GlideError, FileNotFoundError):
    """The data folder could not be found."""


class DataFileError(GlideError, ValueError):
    """A data file is missing, unreadable or malformed.

    The message, ``"<path>: <problem>"``, names the file and what is wrong with it (never its content).

    Parameters
    ----------
    path : path-like
        The file (kept as text in ``self.path``).
    problem : str
        What is wrong and, where one exists, the fix (kept in ``self.problem``).
    """

    def __init__(self, path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    def __reduce__(self):  # pickled with its two arguments, so that it crosses process boundaries whole
        return (type(self), (self.path, self.problem))


class UnknownSpeciesError(GlideError, LookupError):
    """A species id that is not in the registry."""


class OutputError(GlideError, OSError):
    """An output path that cannot be written (a file where a folder is needed, no permission, ...)."""


class RunFailedError(GlideError, RuntimeError):
    """A run that started and failed on its way (a task timed out, crashed its process or lost its worker):
    not bad input, so the command line exits with status 1 (``exit_status``), not 2.

    Raised by the command line around a :class:`glidecore.analysis.tasks.TaskError`; ``glide``'s one error exit
    (:func:`glidecore.cli.main.main`) prints it as every other error, one ``glide: error:`` line.
    """

    #: the exit status of the ``glide`` command (2, bad input, for every other GlideError)
    exit_status = 1
