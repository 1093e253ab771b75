"""glidecore.io.processes: an isolated call returns its value or raises its exception here, a call that dies or
hangs is an error with its exit status or time, and the pool helper stops its workers."""

import os
import time
from pathlib import Path

import pytest

from glidecore.errors import GlideError, ParameterError
from glidecore.io.processes import process_pool, run_in_pool, run_isolated, stop_pool


def _pid_and_square(x):
    return os.getpid(), x * x


def _raise(msg):
    raise ParameterError(msg)


def _die(code):
    os._exit(code)


def _sleep(seconds):
    time.sleep(seconds)
    return "woke"


def _unpicklable():
    return lambda: None


def _bad_file():
    from glidecore.errors import DataFileError

    raise DataFileError("trials.csv", "line 3: 'x' is not a number")


def _exit_call():
    raise SystemExit(4)


def _nested(pids_file, seconds):
    """An outer pool's task that starts a pool of its own and waits (its workers' pids into ``pids_file``)."""
    pool = process_pool(2)
    futures = [pool.submit(_pid_and_square, k) for k in range(2)]
    [f.result() for f in futures]
    pool.submit(_sleep, seconds)
    pids = sorted(pool._processes)  # every worker it started (one may have run both tasks)
    tmp = Path(str(pids_file) + ".tmp")
    tmp.write_text(" ".join(map(str, pids)))
    tmp.replace(pids_file)
    time.sleep(seconds)


def test_value_comes_from_another_process():
    pid, y = run_isolated(_pid_and_square, 7)
    assert y == 49 and pid != os.getpid()


def test_exception_keeps_its_type_and_message():
    with pytest.raises(ParameterError, match="pitch 99 deg is out of range"):
        run_isolated(_raise, "pitch 99 deg is out of range")


def test_a_process_that_dies_is_an_error_with_its_exit_status():
    with pytest.raises(GlideError, match=r"the scenarios of x ended without a result \(exit status 7\)"):
        run_isolated(_die, 7, what="the scenarios of x")


def test_a_process_that_hangs_is_killed_after_the_timeout():
    t0 = time.perf_counter()
    with pytest.raises(GlideError, match="did not finish within 1 s"):
        run_isolated(_sleep, 60, timeout=1.0)
    assert time.perf_counter() - t0 < 30  # killed, not waited for (generous: spawning takes seconds here)


def test_a_value_that_cannot_be_returned_is_an_error_naming_it():
    with pytest.raises(GlideError, match="could not be returned"):
        run_isolated(_unpicklable)


def test_pool_runs_in_workers_and_stop_pool_ends_them():
    pool = process_pool(2)
    try:
        pids = {f.result()[0] for f in [pool.submit(_pid_and_square, k) for k in range(4)]}
        assert pids and os.getpid() not in pids
        pool.submit(_sleep, 60)
        procs = list(pool._processes.values())
    finally:
        stop_pool(pool)
    for p in procs:
        p.join(10)
        assert not p.is_alive()


def _print_then_die():
    print("a line the call printed")
    os._exit(3)


def test_what_the_call_prints_goes_to_the_error_not_into_the_result():
    with pytest.raises(GlideError, match=r"exit status 3\): a line the call printed"):
        run_isolated(_print_then_die)


def test_a_script_without_a_main_guard_can_call_it(tmp_path):
    import subprocess
    import sys

    script = tmp_path / "plain_script.py"
    script.write_text("import os\nfrom glidecore.io.processes import run_isolated\n"
                      "print('child', run_isolated(os.getpid) != os.getpid())\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "child True", r.stderr[-2000:]


def test_an_exception_with_two_arguments_crosses_whole_with_the_child_traceback():
    from glidecore.errors import DataFileError
    from glidecore.io.processes import RemoteTraceback

    with pytest.raises(DataFileError, match="trials.csv: line 3: 'x' is not a number") as info:
        run_isolated(_bad_file)
    assert info.value.path == "trials.csv" and isinstance(info.value.__cause__, RemoteTraceback)
    assert "_bad_file" in str(info.value.__cause__)  # the child's frames, for GLIDE_DEBUG=1


def test_a_call_that_exits_does_not_end_the_caller():
    with pytest.raises(GlideError, match="SystemExit: 4"):
        run_isolated(_exit_call)


def test_a_function_of_the_running_script_is_refused_with_a_reason():
    def local():
        return 1

    local.__module__ = "__main__"
    with pytest.raises(GlideError, match="defined in the script being run"):
        run_isolated(local)


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is gone for our purposes
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


def test_a_pool_inside_a_stopped_pool_worker_ends_with_it(tmp_path):
    """stop_pool terminates the outer workers; the pool one of them started sees its parent gone and ends."""
    pids_file = tmp_path / "inner_pids"
    outer = process_pool(1)
    try:
        outer.submit(_nested, str(pids_file), 60)
        for _ in range(600):
            if pids_file.is_file() and pids_file.read_text():
                break
            time.sleep(0.1)
        inner = [int(p) for p in pids_file.read_text().split()]
        assert inner and all(_alive(p) for p in inner)
    finally:
        stop_pool(outer)
    for _ in range(150):
        if not any(_alive(p) for p in inner):
            break
        time.sleep(0.1)
    assert not any(_alive(p) for p in inner), inner


def test_run_in_pool_hands_every_result_to_its_key_from_other_processes():
    got = {}
    run_in_pool(2, _pid_and_square, [(k, (k,), {}) for k in range(5)], lambda k, f: got.__setitem__(k, f.result()))
    assert {k: v[1] for k, v in got.items()} == {k: k * k for k in range(5)}
    assert os.getpid() not in {v[0] for v in got.values()}


def test_run_in_pool_raises_the_calls_exception_and_stops_the_rest():
    start = time.perf_counter()
    with pytest.raises(ParameterError, match="bad call"):
        run_in_pool(2, _raise_or_sleep, [(0, (60,), {}), (1, ("bad call",), {})], lambda k, f: f.result())
    assert time.perf_counter() - start < 50  # the sleeping call was stopped, not waited for


def _raise_or_sleep(x):
    if isinstance(x, str):
        raise ParameterError(x)
    time.sleep(x)


def test_run_in_pool_says_what_a_dead_worker_means():
    with pytest.raises(GlideError, match=r"ended abruptly .*if __name__ == \"__main__\":"):
        run_in_pool(2, _die, [(0, (3,), {})], lambda k, f: f.result())


def test_a_script_without_a_main_guard_gets_the_reason_from_a_pool(tmp_path):
    """The spawned workers of a pool import the running script again; without a main guard they die starting:
    the script gets the reason in one message (the workers' own tracebacks go to stderr)."""
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text("import os\nfrom glidecore.io.processes import run_in_pool\n"
                      "run_in_pool(2, os.getpid, [(0, (), {})], lambda k, f: print('got', f.result()))\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "if __name__ == \"__main__\":" in r.stderr, r.stderr[-2000:]
