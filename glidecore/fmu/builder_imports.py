"""pythonfmu's and pythonfmu3's builders, run apart from the FMUs that ran in this process.

Every Python FMU carries a copy of pythonfmu (FMI 2) or pythonfmu3 (FMI 3) and its slave module, and their C++
wrappers import both into the host's interpreter: once an FMU has run in fmpy or libcosim, ``sys.modules`` holds
the FMU's copies (often from a folder the host has deleted since) and ``sys.path`` the FMU's ``resources``
folders. pythonfmu's builder finds the slave class with ``importlib.import_module(<script stem>)`` and keeps the
classes that have *its own* ``Fmi2Slave`` in their MRO. So a build in such a process could

- import a slave module of the same name that a host left in ``sys.modules``, bound to another copy's
  ``Fmi2Slave``: "No child class of Fmi2Slave found in module ..." (issue 37: a controller FMU built again for
  the second host of a closed loop, or in Jupyter after a run);
- import a copy of pythonfmu that has no prebuilt binaries, and write an FMU without them.

:func:`installed_builder` sets all of that aside for the length of one build: every ``pythonfmu`` and
``pythonfmu3`` module, the slave module and the runtime package are taken out of ``sys.modules`` and the folders
that carry a copy of pythonfmu(3) out of ``sys.path``; the builder is imported afresh from the installed
distribution; afterwards the modules the build imported are dropped and ``sys.modules`` and ``sys.path`` are put
back as they were. A build thus neither depends on what the process ran before nor changes it (the instances
still alive keep running on their own copies). One build at a time per process (a lock): the import state is
process-wide.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

from ..errors import OutputError

#: the packages whose copies FMUs carry
PACKAGES = ("pythonfmu", "pythonfmu3")
_LOCK = threading.RLock()


def installed_package(name: str) -> Path:
    """The folder of the installed distribution ``name`` (pythonfmu or pythonfmu3), with its prebuilt binaries.

    Found from the distribution's own record (``importlib.metadata``), not from ``sys.path``, so that a copy
    carried by an FMU can never stand in for it.

    Raises
    ------
    OutputError
        The distribution is not installed, or has no prebuilt binaries (``resources/binaries``).
    """
    try:
        folder = Path(str(importlib.metadata.distribution(name).locate_file(name)))
    except importlib.metadata.PackageNotFoundError:
        raise OutputError(f"{name} is not installed; install it with: pip install {name}") from None
    if not (folder / "__init__.py").is_file() or not (folder / "resources" / "binaries").is_dir():
        raise OutputError(f"{name} at {folder} has no prebuilt binaries; reinstall {name}")
    return folder


def _set_aside(name: str, own: tuple) -> bool:
    top = name.split(".")[0]
    return top in PACKAGES or any(name == o or name.startswith(o + ".") for o in own)


def _carries_copy(entry: str, installed: Path) -> bool:
    """Whether the ``sys.path`` entry holds a pythonfmu(3) other than the installed one (an FMU's resources)."""
    try:
        here = Path(entry or ".")
        return any((here / p).is_dir() and (here / p).resolve() != (installed.parent / p).resolve()
                   for p in PACKAGES)
    except OSError:
        return False


@contextmanager
def installed_builder(fmi: int, own_modules=(), build_dirs=()):
    """pythonfmu's (``fmi`` 2) or pythonfmu3's (3) ``FmuBuilder`` from the installed package, for one build.

    Parameters
    ----------
    fmi : {2, 3}
        The FMI version: pythonfmu for 2, pythonfmu3 for 3.
    own_modules : iterable of str
        Modules the build imports from its own folders (the slave module, the runtime package): set aside
        before, dropped after, whatever the process held under those names.
    build_dirs : iterable of path-like
        Folders put first on ``sys.path`` for the build (the script's folder, the runtime package's).

    Yields
    ------
    type
        The ``FmuBuilder`` class, bound to the installed ``Fmi2Slave`` / ``Fmi3Slave``.

    Raises
    ------
    OutputError
        As :func:`installed_package`.
    """
    name = "pythonfmu" if fmi == 2 else "pythonfmu3"
    own = tuple(own_modules)
    with _LOCK:
        installed = installed_package(name)
        saved_modules = {k: sys.modules.pop(k) for k in list(sys.modules) if _set_aside(k, own)}
        saved_path = list(sys.path)
        sys.path[:] = ([str(d) for d in build_dirs] + [str(installed.parent)]
                       + [p for p in saved_path if not _carries_copy(p, installed)])
        try:
            importlib.invalidate_caches()
            mod = importlib.import_module(name)
            if Path(mod.__file__).resolve().parent != installed.resolve():
                raise OutputError(f"{name} was imported from {mod.__file__}, not from the installed {installed}; "
                                  f"reinstall {name}")
            yield importlib.import_module(f"{name}.builder").FmuBuilder
        finally:
            for k in [k for k in sys.modules if _set_aside(k, own)]:
                del sys.modules[k]
            sys.modules.update(saved_modules)
            sys.path[:] = saved_path


__all__ = ["installed_builder", "installed_package", "PACKAGES"]
