"""Ending a process that has run Python-based FMUs, around a teardown bug of pythonfmu's binaries.

pythonfmu's shared library (pythonfmu 0.7.0 for FMI 2, pythonfmu3 0.3.4 for
FMI 3; ``PySlaveInstance.cpp``) keeps the embedded-Python state in a static
``std::shared_ptr<PyState> pyState`` and resets it in a function marked
``__attribute__((destructor))`` (``finalizePythonInterpreter``). When the
library is unloaded with ``dlclose`` the destructor runs first and all is
well. But the library is never unloaded (it defines ``STB_GNU_UNIQUE``
symbols, from ``std::regex``, and glibc does not unload such a library; fmpy's
``freeLibrary`` leaves it mapped): at process
exit ``exit()`` first runs the static destructors, which free the
shared_ptr's control block, and then ``_dl_fini`` runs
``finalizePythonInterpreter``, which assigns to the destroyed shared_ptr and
so decrements a count inside the freed block (valgrind: "Invalid read of
size 4 ... finalizePythonInterpreter ... 8 bytes inside a block of size 128
free'd ... __run_exit_handlers"). When the freed block sits in one of
malloc's doubly linked bins, that word is a list pointer, and the process
aborts at exit with "corrupted double-linked list" (seen here in roughly
one of 6 to 25 test-suite runs that used libcosim; the output was complete,
the exit status was SIGABRT).

Every process that instantiates such an FMU carries the bug, whatever the
host (fmpy, libcosim). :func:`exit_process` avoids it: when an FMU binary is
mapped into the process, it flushes the standard streams and the logging
handlers and leaves with ``os._exit``, skipping the exit handlers of C and
of Python's ``atexit``, so call it only as the last step. The ``glide``
command and the test suite end this way; a script of your own that runs
these FMUs can do the same, or run them in a subprocess.
"""

from __future__ import annotations

import logging
import os
import sys

#: folder names of FMU binaries (FMI 2: linux64, FMI 3: x86_64-linux) in the paths of mapped libraries
_BINARY_FOLDERS = ("/binaries/linux64/", "/binaries/x86_64-linux/", "/binaries/aarch64-linux/")


def fmu_binaries_loaded(maps: str = "/proc/self/maps") -> list[str]:
    """Paths of FMU shared libraries mapped into this process (Linux; empty elsewhere).

    Parameters
    ----------
    maps : str
        The process's memory map (``/proc/self/maps``); a parameter for the tests.

    Returns
    -------
    list of str
        Each library once, in the order of the map; extracted FMUs whose folder was
        deleted keep their path (without the ``(deleted)`` mark).
    """
    try:
        with open(maps, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError:
        return []
    found: list[str] = []
    for line in lines:
        parts = line.split(maxsplit=5)
        if len(parts) < 6:
            continue
        path = parts[5].removesuffix(" (deleted)")
        if path.endswith(".so") and any(b in path for b in _BINARY_FOLDERS) and path not in found:
            found.append(path)
    return found


def exit_process(code: int) -> None:
    """Exit with ``code``; with ``os._exit`` after flushing when an FMU binary is loaded (see module docstring).

    Call it as the last thing a program does (``sys.exit`` semantics for the status: ``None`` is 0).
    """
    code = 0 if code is None else int(code)
    if not fmu_binaries_loaded():
        sys.exit(code)
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):  # closed or replaced streams
            pass
    os._exit(code)
