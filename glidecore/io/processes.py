"""Work in other processes: the one pool of the reports, figure sets and pitch histories, and one isolated call.

* :func:`run_in_pool`: calls shared out between the workers of a :func:`process_pool`, each result handed to
  the caller as it comes; every parallel job of glide runs this way.
* :func:`process_pool`: a pool of ``spawn`` worker processes that leave Ctrl-C to the parent and end
  themselves when the parent is gone (killed, or stopped by :func:`stop_pool` of its own parent): a pool
  started inside another pool's worker never outlives it. With :func:`stop_pool` the parent stops its workers
  at once when it is interrupted (finished work is kept by the caller). ``spawn``, never ``fork``: the parent
  may hold threads (Dask, BLAS) and loaded FMUs.
* :func:`run_isolated`: one call in a fresh Python process, its value or its exception returned as if
  called here (with the child's traceback as the cause). The process ends with ``os._exit`` after flushing
  its streams, so that a Python-based FMU loaded there never aborts it at exit (pythonfmu's teardown bug,
  :mod:`glidecore.fmu.process_exit`) and never enters this process (the report runs its scenarios this way);
  it ends itself too when this process is gone.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import threading

from ..errors import GlideError

#: seconds between two looks of an isolated child at its parent
_PARENT_POLL_S = 1.0


class RemoteTraceback(Exception):
    """The traceback of an exception raised in another process (the ``__cause__`` of the one raised here)."""

    def __str__(self):
        return "\n" + self.args[0] if self.args else ""


def _exit_when(wait_for_parent) -> None:
    """A daemon thread that ends this process (``os._exit(1)``) once ``wait_for_parent()`` returns."""
    def watch():
        wait_for_parent()
        os._exit(1)

    threading.Thread(target=watch, name="glide-parent-watch", daemon=True).start()


def ignore_interrupts() -> None:
    """A pool worker's initializer: Ctrl-C is the parent's to handle (it stops the pool and says so in one
    line), and the worker ends itself when its parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is not None:
        _exit_when(parent.join)


def process_pool(jobs: int, initializer=ignore_interrupts):
    """A :class:`concurrent.futures.ProcessPoolExecutor` of ``jobs`` spawned workers (each runs
    ``initializer``, default :func:`ignore_interrupts`)."""
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=jobs, initializer=initializer,
                               mp_context=multiprocessing.get_context("spawn"))


#: how often the loop waiting for a pool looks for a swallowed Ctrl-C (s)
POLL_S = 0.2


def run_in_pool(jobs: int, func, calls, on_result) -> None:
    """Run ``func(*args, **kwargs)`` for every ``(key, args, kwargs)`` of ``calls`` in a :func:`process_pool`
    of at most ``jobs`` workers (submitted in the order given: put the heaviest first), and hand each finished
    call to ``on_result(key, future)`` as it completes (``future.result()`` returns its value or raises its
    exception). Ctrl-C, or an exception escaping ``on_result``, stops the workers at once (:func:`stop_pool`).

    A pool whose workers died (killed, or before they could start: a script that starts the pool at import
    time, whose spawned workers import the script again) is a :class:`GlideError` naming both causes.
    """
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    from .interrupts import check

    calls = list(calls)
    pool = process_pool(max(1, min(jobs, len(calls))))
    try:
        futures = {pool.submit(func, *args, **kwargs): key for key, args, kwargs in calls}
        submitted = {fut: i for i, fut in enumerate(futures)}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
            check()  # a Ctrl-C that Python swallowed meanwhile (io.interrupts) stops the pool as one raised here
            for fut in sorted(done, key=submitted.get):  # (in the order submitted, when several finish)
                try:
                    on_result(futures[fut], fut)
                except BrokenProcessPool as exc:
                    raise GlideError(
                        f"a worker process ended abruptly ({exc}): killed (out of memory?), or, when glide's "
                        "parallel work (jobs > 1) is started from a script, the call is not under `if __name__ == "
                        "\"__main__\":` (the workers are spawned and import the script); or use jobs=1") from exc
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def stop_pool(pool) -> None:
    """Terminate the workers of ``pool`` now and drop the work not started (after Ctrl-C or an error)."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _returnable(exc: BaseException) -> Exception:
    """``exc`` if it survives pickling whole and is an ordinary exception, else a GlideError with its text
    (a SystemExit or KeyboardInterrupt of the call must not end the caller)."""
    import pickle

    if isinstance(exc, Exception):
        try:
            pickle.loads(pickle.dumps(exc))
            return exc
        except Exception:  # noqa: BLE001  an exception class that does not pickle: its text
            pass
    return GlideError(f"{type(exc).__name__}: {exc}")


def _child() -> None:
    """``python -m glidecore.io.processes``: read (sys.path, call) from stdin, run the call, write the
    pickled ('ok', value) or ('error', exception, traceback text) to the original stdout; anything the call
    prints goes to stderr; end with ``os._exit``."""
    import pickle
    import traceback

    ignore_interrupts()
    parent = os.getppid()

    def parent_gone():
        import time

        while os.getppid() == parent:
            time.sleep(_PARENT_POLL_S)

    _exit_when(parent_gone)
    result_out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # the call's own prints go to stderr; stdout carries the result only
    try:
        path, blob = pickle.loads(sys.stdin.buffer.read())
        sys.path[:] = path
        func, args, kwargs = pickle.loads(blob)
        result = ("ok", func(*args, **kwargs))
    except BaseException as exc:  # noqa: BLE001  sent to the parent, which raises it
        result = ("error", _returnable(exc), traceback.format_exc())
    try:
        data = pickle.dumps(result)
        pickle.loads(data)  # what the parent will do: a value that does not come back whole is an error here
    except Exception as exc:  # noqa: BLE001
        data = pickle.dumps(("error", GlideError(f"the result of the call could not be returned to the caller "
                                                 f"({type(exc).__name__}: {exc})"), ""))
    result_out.write(data)
    result_out.flush()
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(0)


def run_isolated(func, *args, timeout: float | None = None, what: str = "the worker", **kwargs):
    """``func(*args, **kwargs)`` in a fresh Python process: its return value, or its exception raised here.

    The process is ``python -m glidecore.io.processes`` (not a ``multiprocessing`` child, so a script that
    calls this needs no ``if __name__ == "__main__"`` guard); it gets this process's ``sys.path`` (also as
    its PYTHONPATH, so that it imports the same glidecore) and environment, and what the call prints goes to
    its stderr, shown in the error when it fails. The function must be importable by name: a function of a
    module, not of the script being run (``__main__``).

    Parameters
    ----------
    func : callable
        A module-level function (it is pickled by name); its arguments and value must pickle.
    timeout : float, optional
        Seconds to wait for the value; the process is then killed and GlideError raised.
    what : str
        What the call does, for the error messages.

    Raises
    ------
    GlideError
        The process timed out or ended without a value (with its exit status and the end of its stderr).
    Exception
        What the call raised (its class kept when it pickles, else a GlideError with its text), with the
        child's traceback as ``__cause__`` (:class:`RemoteTraceback`).
    """
    import pickle
    import subprocess

    if getattr(func, "__module__", None) == "__main__":
        raise GlideError(f"{what}: {getattr(func, '__name__', func)!r} is defined in the script being run "
                         "(__main__); an isolated process can only call a function of an importable module")
    payload = pickle.dumps((list(sys.path), pickle.dumps((func, args, kwargs))))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    proc = subprocess.Popen([sys.executable, "-m", "glidecore.io.processes"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        out, err = proc.communicate(payload, timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise GlideError(f"{what} did not finish within {timeout:g} s") from None
    except BaseException:  # Ctrl-C: the child ignores it; stop it here
        proc.kill()
        proc.communicate()
        raise
    tail = err.decode("utf-8", "replace").strip()[-400:]
    try:
        result = pickle.loads(out)
    except Exception:  # noqa: BLE001  no (complete) result: the process died
        raise GlideError(f"{what} ended without a result (exit status {proc.returncode})"
                         + (f": {tail}" if tail else "")) from None
    if result[0] == "ok":
        return result[1]
    _, exc, remote = result
    raise exc from (RemoteTraceback(remote) if remote else None)


if __name__ == "__main__":
    _child()
