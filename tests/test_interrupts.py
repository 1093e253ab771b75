"""A Ctrl-C that Python swallows (raised inside a finalizer or weakref callback) is kept and raised again
(glidecore.io.interrupts): by the loop waiting for a process pool and at the end of every glide command."""

import gc
import io
import sys
import weakref

import pytest

from glidecore.io import interrupts


class _Thing:
    pass


def _swallow_an_interrupt():
    """A KeyboardInterrupt raised in a weakref callback: Python cannot raise it, it goes to sys.unraisablehook."""
    def callback(_):
        raise KeyboardInterrupt

    t = _Thing()
    ref = weakref.ref(t, callback)  # noqa: F841  (kept alive until t dies)
    del t
    gc.collect()


def test_a_swallowed_interrupt_is_kept_silently_and_raised_at_the_next_check(monkeypatch, capsys):
    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)  # restored after the test
    monkeypatch.setattr(interrupts, "_installed", False)
    monkeypatch.setattr(interrupts, "_pending", False)
    interrupts.check()  # nothing pending: no effect
    interrupts.install()
    _swallow_an_interrupt()
    assert "Exception ignored" not in capsys.readouterr().err  # not printed as a traceback
    with pytest.raises(KeyboardInterrupt):
        interrupts.check()
    interrupts.check()  # raised once, then forgotten


def test_other_unraisable_exceptions_still_reach_the_previous_hook(monkeypatch):
    seen = []
    monkeypatch.setattr(sys, "unraisablehook", lambda u: seen.append(type(u.exc_value)))
    monkeypatch.setattr(interrupts, "_installed", False)
    interrupts.install()

    def callback(_):
        raise ValueError("not an interrupt")

    t = _Thing()
    ref = weakref.ref(t, callback)  # noqa: F841
    del t
    gc.collect()
    assert seen == [ValueError]


def _swallow_then(x):
    return x


def test_the_pool_loop_and_the_command_stop_on_a_swallowed_interrupt(monkeypatch, capsys):
    """run_in_pool raises KeyboardInterrupt at its next poll after a swallowed Ctrl-C (the work not started is
    dropped), and glide's main turns one swallowed during a command into exit 130 with its one line."""
    from glidecore.cli import main as cli_main
    from glidecore.io.processes import run_in_pool

    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)
    monkeypatch.setattr(interrupts, "_installed", False)
    monkeypatch.setattr(interrupts, "_pending", False)
    interrupts.install()
    got = []

    def on_result(key, fut):
        got.append(fut.result())
        _swallow_an_interrupt()  # as if Ctrl-C landed in a finalizer while the page was handled

    with pytest.raises(KeyboardInterrupt):
        run_in_pool(1, _swallow_then, [(k, (k,), {}) for k in range(6)], on_result)
    assert 1 <= len(got) < 6

    import importlib

    M = importlib.import_module("glidecore.cli.main")

    real = M.build_parser

    def parser_with_a_swallowed_interrupt():
        p = real()
        sub = next(a for a in p._actions if a.__class__.__name__ == "_SubParsersAction")
        sp = sub.choices["species"]
        sp.set_defaults(func=lambda args: (_swallow_an_interrupt(), 0)[1])
        return p

    monkeypatch.setattr(M, "build_parser", parser_with_a_swallowed_interrupt)
    capsys.readouterr()
    assert cli_main(["species"]) == 130
    err = capsys.readouterr().err
    assert "glide: interrupted; files written so far are complete" in err and "Traceback" not in err
