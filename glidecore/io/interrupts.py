"""Ctrl-C that Python swallowed: noticed, kept and raised where glide can act on it.

A KeyboardInterrupt that arrives while Python runs a weakref callback, a finalizer or a garbage-collector
callback (matplotlib's transform tree has many) is not raised: Python prints "Exception ignored in ..." with a
traceback and goes on, so a Ctrl-C would be lost and the job would run to its end. :func:`install` (the glide
command does it) takes such an interrupt from :data:`sys.unraisablehook` silently and keeps it;
:func:`check` raises it again as a KeyboardInterrupt at the next point that checks: the loop waiting for a
process pool (several times a second) and the end of every command, so that the command stops and exits
with 130 like any other Ctrl-C.
"""

from __future__ import annotations

import sys

_pending = False
_installed = False


def install() -> None:
    """Keep a KeyboardInterrupt that Python could not raise (see the module docstring); other unraisable
    exceptions go to the hook that was there before. Idempotent."""
    global _installed
    if _installed:
        return
    previous = sys.unraisablehook

    def hook(unraisable):
        global _pending
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            _pending = True
            return
        previous(unraisable)

    sys.unraisablehook = hook
    _installed = True


def check() -> None:
    """Raise KeyboardInterrupt if a Ctrl-C was swallowed since the last check (and forget it)."""
    global _pending
    if _pending:
        _pending = False
        raise KeyboardInterrupt
