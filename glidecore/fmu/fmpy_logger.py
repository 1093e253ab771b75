"""fmpy's process-wide FMI 2 logger, put back after a run that gave ``simulate_fmu`` a logger of its own.

fmpy formats the messages of FMI 2 (and FMI 1) FMUs in a small C library
(``fmpy/logging/<platform>/logging.so``) because ctypes cannot read C
varargs: ``addLoggerProxy(callbacks)`` keeps ``callbacks.logger`` in the
library's one static pointer (``s_logger``, disassembly of fmpy 0.3's
``logging.so``) and puts its own ``logMessage`` in its place; ``logMessage``
formats the text and calls ``s_logger``. fmpy calls ``addLoggerProxy`` at
import for its default callbacks (every FMU instantiated without callbacks
of its own: ``simulate_fmu`` without ``logger``, ``FMU2Slave.instantiate()``)
and again in ``simulate_fmu(logger=...)`` with a ctypes callback made for that
run. The run's callback is freed when ``simulate_fmu`` returns, and
``s_logger`` still points at it: the next FMU on fmpy's default callbacks that
logs a message calls freed memory (SIGSEGV, or SIGILL when the freed
trampoline holds other bytes), inside whatever FMI call logged
(``fmi2DoStep``, ``fmi2NewDiscreteStates``). One process, any FMU that logs
(the native FMUs of the shared binary and the per-species ones of before
alike; tests/test_fmpy_logger.py).

:func:`restore_fmpy_logger` points ``s_logger`` again at a callback that
prints as fmpy's default logger does and lives as long as the process; glide's
fmpy host (:func:`glidecore.scenarios.hosts.run_fmpy`) calls it after every
FMI 2 run with a logger. While such a run lasts, the messages of other FMUs
on fmpy's default callbacks go to the run's logger (fmpy has one pointer);
glide's own masters (:class:`glidecore.fmu.host.FmuInstance`) give each
instance callbacks of its own, without the proxy.
"""

from __future__ import annotations

#: fmpy's printing logger as an FMI 2 callback, made once and kept for the whole process: what
#: :func:`restore_fmpy_logger` gives fmpy's proxy, so that it never points at freed memory
_PRINTER = []


def restore_fmpy_logger() -> bool:
    """Point fmpy's logger proxy (``s_logger``, see the module docstring) at a callback that prints as fmpy's
    default logger (``fmpy.fmi1.printLogMessage``: ``[WARNING] text``) and is never freed.

    Call it after every ``simulate_fmu(..., logger=...)`` of an FMI 2 (or FMI 1) FMU, in a ``finally``.

    Returns
    -------
    bool
        True when fmpy has the proxy library and it was reset; False when it has none (then fmpy calls the
        loggers directly and nothing dangles).
    """
    from ctypes import byref

    try:
        from fmpy.fmi1 import printLogMessage
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        from fmpy.logging import addLoggerProxy
    except (ImportError, OSError, AttributeError):  # no proxy library for this platform: nothing to restore
        return False
    if not _PRINTER:
        _PRINTER.append(fmi2CallbackLoggerTYPE(printLogMessage))
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _PRINTER[0]
    addLoggerProxy(byref(callbacks))  # s_logger = the printer; callbacks (discarded) get the proxy
    return True
