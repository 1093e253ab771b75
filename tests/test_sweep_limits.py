"""Sweeps (and the uncertainty command) against hostile and broken input (issue 17): sizes counted before
anything is allocated, tasks that hang, raise or kill their process, the exit status, corrupt result
files, Ctrl-C, seeds and executor options, and paths."""

import glob
import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from glidecore.analysis import sweep as sw
from glidecore.analysis.sweep import SweepSpec, load_sweep, open_sweep, parse_sweep, read_part, run_sweep
from glidecore.analysis.tasks import TaskError, run_tasks
from glidecore.errors import DataFileError, ParameterError

REPO = Path(__file__).resolve().parent.parent
SMALL = '[sweep]\nspecies = ["constant"]\npitch_deg = [0.0, 2.0]\ncl_scale = [1.0, 1.2]\noutputs = ["equilibria"]\n'
#: a user function that misbehaves for some values: 1 sleeps, 2 calls os._exit, 3 raises
BAD_USER = """import os, time
def f(alpha, cl, cd, value):
    if value == 1.0:
        time.sleep(120)
    if value == 2.0:
        os._exit(3)
    if value == 3.0:
        raise RuntimeError("boom")
    return cl * (1 + 0.01 * value), cd
"""


def _sigint_default():
    """In the child before exec: SIGINT to its default, so that Python installs its Ctrl-C handler even when the
    tests run where SIGINT is ignored (a background job of a shell without job control ignores it, and so would
    every child it starts)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def user_sweep(tmp_path, values, timeout_s=2, body=BAD_USER):
    (tmp_path / "f.py").write_text(body)
    toml = tmp_path / "s.toml"
    toml.write_text(f'[sweep]\nspecies = ["constant"]\npitch_deg = [0.0, 5.0]\noutputs = ["equilibria"]\n'
                    f'user = {{function = "f.py:f", values = {values}}}\ntimeout_s = {timeout_s}\n')
    return toml


def files_under(root: Path) -> set:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")}


# --- 1. sizes ------------------------------------------------------------------------------------------------
def test_sizes_are_counted_and_refused_before_anything_is_allocated(tmp_path, monkeypatch):
    monkeypatch.delenv("GLIDE_FORCE", raising=False)
    base = '[sweep]\nspecies = ["constant"]\n'
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match=r"values of pitch_deg: 1e\+09 .* limit of 100,000.*--force"):
        parse_sweep(base + "pitch_deg = {start = -4.0, stop = 4.0, num = 1000000000}\n")
    with pytest.raises(ParameterError, match=r"values of pitch_deg: 1e\+11"):  # a float num: no traceback
        parse_sweep(base + "pitch_deg = {start = -4.0, stop = 4.0, num = 1e11}\n")
    with pytest.raises(ParameterError, match="values of pitch_deg: 1e\\+06"):  # 1e6 pitches
        parse_sweep(base + "pitch_deg = {start = -4.0, stop = 4.0, num = 1000000}\n")
    with pytest.raises(ParameterError, match=r"tasks \(species x cl_scale.*1e\+06.*limit of 100,000"):  # 1e6 tasks
        parse_sweep(base + "pitch_deg = [0.0]\ncl_scale = {start = 0.5, stop = 2, num = 1000}\n"
                           "cd_scale = {start = 0.5, stop = 2, num = 1000}\n")
    with pytest.raises(ParameterError, match=r"rows \(tasks x pitches x launches\): 2e\+07 .*GiB"):
        parse_sweep(base + "pitch_deg = {start = -4.0, stop = 4.0, num = 100000}\n"
                           "launch = [" + ", ".join(f"[{0.1 + 0.01 * k}, 0.0]" for k in range(200)) + "]\n")
    assert time.perf_counter() - t0 < 10  # counted, not allocated
    for num in ("2.5", "0", "-3", "true", '"9"', "inf", "nan"):
        with pytest.raises(DataFileError, match="num = .*whole number >= 1"):
            parse_sweep(base + f"pitch_deg = {{start = -4.0, stop = 4.0, num = {num}}}\n")
    assert parse_sweep(base + "pitch_deg = {start = -4.0, stop = 4.0, num = 9.0}\n").pitch_deg[4] == 0.0
    # beyond the limits only with force=True or GLIDE_FORCE=1 (parsed, not run here)
    big = base + "pitch_deg = [0.0]\ncl_scale = {start = 0.5, stop = 2, num = 1000}\n" \
                 "cd_scale = {start = 0.5, stop = 2, num = 200}\n"
    assert parse_sweep(big, force=True).estimate()["tasks"] == 200_000
    monkeypatch.setenv("GLIDE_FORCE", "1")
    assert parse_sweep(big).estimate()["rows"] == 200_000
    monkeypatch.delenv("GLIDE_FORCE")
    # a spec made in Python is checked by run_sweep before the folder is even made
    spec = SweepSpec(["constant"], [0.0], cl_scale=[1.0 + k * 1e-6 for k in range(100_001)])
    with pytest.raises(ParameterError, match="values of cl_scale"):
        run_sweep(spec, tmp_path / "api", executor="serial")
    assert not (tmp_path / "api").exists()


def test_cli_prints_the_estimate_refuses_a_huge_sweep_and_force_lifts_the_limit(cli, tmp_path, monkeypatch):
    monkeypatch.delenv("GLIDE_FORCE", raising=False)
    (tmp_path / "big.toml").write_text('[sweep]\nspecies = "constant"\n'
                                       'pitch_deg = {start = -4.0, stop = 4.0, num = 1000000000}\n')
    r = cli("sweep", tmp_path / "big.toml", "--out", tmp_path / "big", "--serial")
    assert r.returncode == 2 and r.stderr.startswith("glide: error: ") and "--force" in r.stderr
    assert "1e+09" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "big").exists()
    (tmp_path / "s.toml").write_text(SMALL)
    r = cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "out", "--serial")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0].startswith("sweep: 2 tasks x 2 pitches = 4 rows (about ")
    # with the limits lowered, --force runs what is refused without it
    monkeypatch.setattr(sw, "MAX_SWEEP_VALUES", 1)
    r = cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "forced", "--serial")
    assert r.returncode == 2 and "values of pitch_deg: 2 is more than the limit of 1" in r.stderr
    r = cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "forced", "--serial", "--force", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["rows"] == 4 and "sweep: 2 tasks" in r.stderr  # the estimate on stderr with --json


# --- 2. timeouts, exceptions, processes that die ---------------------------------------------------------------
@pytest.mark.slow
def test_serial_tasks_that_hang_exit_or_raise_fail_alone_and_a_rerun_retries_the_hung_one(cli, tmp_path):
    toml = user_sweep(tmp_path, "[0.0, 1.0, 2.0, 3.0]", timeout_s=2)
    t0 = time.perf_counter()
    r = cli("sweep", toml, "--out", tmp_path / "out", "--serial")
    assert time.perf_counter() - t0 < 60  # the sleeping task (120 s) was stopped at 2 s
    assert r.returncode == 1 and "Traceback" not in r.stderr
    err = r.stderr
    assert "3 of 4 tasks failed" in err, err
    assert "user_value=1: timed out after 2 s" in err
    assert "user_value=2: its process exited with status 3" in err
    assert "user_value=3: user transform failed at value 3.0: RuntimeError: boom" in err
    df = open_sweep(tmp_path / "out")
    assert sorted(set(df.index.get_level_values("user_value"))) == [0.0]
    assert {e["user_value"] for e in df.attrs["errors"]} == {1.0, 2.0, 3.0}
    # the timeout and the crash are not stored: a rerun (here with a function that behaves) retries them;
    # the analysis error is stored and stays a failure
    (tmp_path / "f.py").write_text(BAD_USER.replace("time.sleep(120)", "pass").replace("os._exit(3)", "pass"))
    r = cli("sweep", toml, "--out", tmp_path / "out", "--serial", "--json")
    d = json.loads(r.stdout)
    assert r.returncode == 1 and (d["computed"], d["reused"], d["failed"]) == (2, 2, 1)
    assert [f["user_value"] for f in d["failures"]] == [3.0]


@pytest.mark.slow
def test_task_timeout_option_overrides_the_file(cli, tmp_path):
    toml = user_sweep(tmp_path, "[1.0]", timeout_s=600)
    t0 = time.perf_counter()
    r = cli("sweep", toml, "--out", tmp_path / "out", "--serial", "--task-timeout", "2")
    assert r.returncode == 1 and "timed out after 2 s" in r.stderr and time.perf_counter() - t0 < 60
    for bad in ("0", "-1", "nan", "inf"):
        r = cli("sweep", toml, "--out", tmp_path / "out", "--serial", "--task-timeout", bad)
        assert r.returncode == 2 and "--task-timeout" in r.stderr
    with pytest.raises(DataFileError, match="timeout_s"):
        parse_sweep(SMALL + "timeout_s = -5\n")


@pytest.mark.slow
def test_dask_tasks_that_hang_exit_or_raise_fail_alone(tmp_path):
    pytest.importorskip("dask.distributed")
    # 20 s: a healthy task in a fresh Dask worker takes seconds on a loaded machine (2 s timed out the healthy
    # one there, seen in a random-order run); the sleeping task's 120 s is still cut, as its reason says
    spec = load_sweep(user_sweep(tmp_path, "[0.0, 1.0, 2.0, 3.0]", timeout_s=20))
    r = run_sweep(spec, tmp_path / "out", executor="dask", workers=2)
    reasons = {f["user_value"]: f["reason"] for f in r.failures}
    assert (r["tasks"], r["failed"], r.rows) == (4, 3, 2), reasons
    assert reasons[1.0] == "timed out after 20 s" and reasons[2.0].startswith("its process exited with status 3")
    assert "boom" in reasons[3.0]


def _exit_on_one(chunk, shared):
    """A task that kills the process it runs in (a Dask worker) for item 1."""
    if chunk[0] == 1:
        os._exit(5)
    return [x * 10 for x in chunk]


def _sleep_on_one(chunk, shared):
    if chunk[0] == 1:
        time.sleep(60)
    return list(chunk)


@pytest.mark.slow
def test_a_dask_worker_killed_by_its_task_is_a_failed_task_not_a_hang():
    pytest.importorskip("dask.distributed")
    failed = {}
    t0 = time.perf_counter()
    out = run_tasks(_exit_on_one, [0, 1, 2, 3], None, "dask", workers=1, chunk=1,
                    on_failure=lambda k, why: failed.setdefault(k, why), scatter=False)
    assert time.perf_counter() - t0 < 90
    assert out == [0, 20, 30] and list(failed) == [1] and "worker running it died" in failed[1]
    with pytest.raises(TaskError, match="2 of 2 failed: the Dask worker running it died"):
        run_tasks(_exit_on_one, [0, 1], None, "dask", workers=1, chunk=1, scatter=False)


def test_serial_timeout_in_this_process():
    failed = {}
    t0 = time.perf_counter()
    out = run_tasks(_sleep_on_one, [0, 1, 2], None, "serial", chunk=1, timeout=1,
                    on_failure=lambda k, why: failed.setdefault(k, why))
    assert time.perf_counter() - t0 < 10
    assert out == [0, 2] and failed == {1: "timed out after 1 s"}


# --- 3. the exit status -------------------------------------------------------------------------------------
def test_failed_tasks_exit_1_and_are_listed_on_stderr(cli, tmp_path):
    (tmp_path / "s.toml").write_text('[sweep]\nspecies = ["constant", "no_such_species"]\npitch_deg = [0.0]\n'
                                     'outputs = ["equilibria"]\n')
    r = cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "out", "--serial")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert "glide: 1 of 2 tasks failed:" in r.stderr
    line = [ln for ln in r.stderr.splitlines() if "no_such_species" in ln]
    assert len(line) == 1 and line[0].startswith("  species='no_such_species' cl_scale=1")
    assert "1 failed" in r.stdout
    # a rerun reuses the stored failure and still exits 1; --json lists it
    r = cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "out", "--serial", "--json")
    d = json.loads(r.stdout)
    assert r.returncode == 1 and d["reused"] == 2 and d["failures"][0]["species"] == "no_such_species"
    # every task failing: exit 1, not a traceback from opening an empty result
    (tmp_path / "all.toml").write_text('[sweep]\nspecies = ["no_such_species"]\npitch_deg = [0.0]\n')
    r = cli("sweep", tmp_path / "all.toml", "--out", tmp_path / "all", "--serial")
    assert r.returncode == 1 and "1 of 1 tasks failed" in r.stderr and "0 rows" in r.stdout


# --- 4. corrupt result files ---------------------------------------------------------------------------------
def test_a_truncated_or_unverifiable_result_is_skipped_on_open_and_recomputed_on_rerun(run_cli, tmp_path, caplog):
    spec = parse_sweep(SMALL)
    out = tmp_path / "out"
    assert run_sweep(spec, out, executor="serial")["failed"] == 0
    whole = open_sweep(out)
    parts = sorted(out.glob("part-*.parquet"))
    assert len(parts) == 2 and all(Path(f"{p}.sha256").is_file() for p in parts)
    first = parts[0].read_bytes()
    parts[0].write_bytes(first[:len(first) // 2])  # truncated
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="glidecore.analysis.sweep"):
        df = open_sweep(out)
    assert len(df) == len(whole) // 2
    assert any(parts[0].name in m and "incomplete or corrupt" in m and "rerun" in m for m in caplog.messages)
    assert any(parts[0].name in e["error"] for e in df.attrs["errors"])
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="glidecore.analysis.sweep"):
        r = run_sweep(spec, out, executor="serial")
    assert (r["computed"], r["reused"], r["failed"]) == (1, 1, 0)
    assert [m for m in caplog.messages if parts[0].name in m][0].endswith("recomputing it")
    assert open_sweep(out).equals(whole) and parts[0].read_bytes() == first  # results are deterministic
    # a file without its checksum (an older glide, or altered): unverifiable, recomputed with one warning line
    Path(f"{parts[1]}.sha256").unlink()
    r = run_cli("sweep", _write(tmp_path / "s.toml", SMALL), "--out", out, "--serial")
    warnings = [ln for ln in r.stderr.splitlines() if ln.startswith("glide: warning:")]
    assert r.returncode == 0 and len(warnings) == 1 and parts[1].name in warnings[0]
    assert "1 computed, 1 already in" in r.stdout
    data, why = read_part(out, parts[1].name[5:-8])
    assert data == parts[1].read_bytes() and why is None


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_an_altered_sweep_json_is_an_error_naming_it(tmp_path):
    out = tmp_path / "out"
    run_sweep(parse_sweep(SMALL), out, executor="serial")
    meta = json.loads((out / "sweep.json").read_text())
    meta["ids"][0] = "../../../../etc/passwd"
    (out / "sweep.json").write_text(json.dumps(meta))
    with pytest.raises(ParameterError, match="sweep.json.*rerun `glide sweep`"):
        open_sweep(out)
    (out / "sweep.json").write_text('{"ids": [')  # truncated
    with pytest.raises(ParameterError, match="sweep.json"):
        open_sweep(out)


# --- 5. Ctrl-C -------------------------------------------------------------------------------------------------
SLOW_USER = "import time\ndef f(alpha, cl, cd, value):\n    time.sleep(1.0)\n    return cl * (1 + 0.01 * value), cd\n"


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT are POSIX")
@pytest.mark.parametrize("executor", ["serial", "dask"])
@pytest.mark.slow
def test_ctrl_c_stops_with_one_line_exit_130_and_complete_files_only(tmp_path, executor):
    if executor == "dask":
        pytest.importorskip("dask.distributed")
    toml = user_sweep(tmp_path, "[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]", timeout_s=600, body=SLOW_USER)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "glidecore.cli", "sweep", str(toml), "--out", str(out)]
    cmd += ["--serial"] if executor == "serial" else ["--workers", "2"]
    # its own process group: the signal goes to every process of it, as Ctrl-C in a terminal does
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO,
                            start_new_session=True,
                            preexec_fn=_sigint_default)
    try:
        t0 = time.monotonic()
        while not glob.glob(str(out / "*.sha256")) and time.monotonic() - t0 < 120 and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    last = [ln for ln in stderr.splitlines() if ln.startswith("glide:")]
    assert len(last) == 1 and last[0].startswith("glide: interrupted; ") and "of 8 tasks are saved in" in last[0]
    assert last[0].endswith("rerun to finish")
    saved = int(last[0].split("; ")[1].split()[0])
    parts = sorted(out.glob("part-*.parquet"))
    assert 1 <= saved == len(parts) < 8
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]  # no partial files
    for p in parts:
        data, why = read_part(out, p.name[5:-8])
        assert why is None and data is not None
    import pandas as pd

    for p in parts:
        pd.read_parquet(p)
    assert len(open_sweep(out).attrs["missing"]) == 8 - saved  # the interrupted sweep opens


# --- 6. seeds and executor options --------------------------------------------------------------------------
def test_seed_is_checked(cli):
    from glidecore.analysis.uncertainty import bootstrap_kinematic

    for seed in ("-1", "4294967296"):
        r = cli("uncertainty", "kinematic_squirrel", "--resamples", "4", "--seed", seed, "--serial")
        assert r.returncode == 2 and f"--seed {seed}: give a whole number from 0 to 4294967295" in r.stderr
        assert "Traceback" not in r.stderr
    with pytest.raises(ParameterError, match="seed -1"):
        bootstrap_kinematic(4, seed=-1)
    with pytest.raises(ParameterError, match="seed True"):
        bootstrap_kinematic(4, seed=True)


def test_workers_or_a_scheduler_with_serial_are_refused(cli, tmp_path):
    (tmp_path / "s.toml").write_text(SMALL)
    for cmd in (("uncertainty", "kinematic_squirrel", "--resamples", "4"),
                ("sweep", tmp_path / "s.toml", "--out", tmp_path / "out")):
        r = cli(*cmd, "--serial", "--workers", "2")
        assert r.returncode == 2 and "--workers" in r.stderr and "cannot go with --serial" in r.stderr
        r = cli(*cmd, "--serial", "--scheduler", "tcp://127.0.0.1:1")
        assert r.returncode == 2 and "--scheduler" in r.stderr and "cannot go with --serial" in r.stderr
        r = cli(*cmd, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1")
        assert r.returncode == 2 and "leave out --workers" in r.stderr
    assert not (tmp_path / "out").exists()
    with pytest.raises(ParameterError, match="cannot go with executor='serial'"):
        run_sweep(parse_sweep(SMALL), tmp_path / "api", executor="serial", workers=2)


# --- 7. paths --------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_nothing_is_written_outside_the_output_folder(cli, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    (work / "s.toml").write_text('[sweep]\nspecies = ["../../outside", "/tmp/../outside.toml"]\n'
                                 'pitch_deg = [0.0]\nuser = {function = "../../evil.py:f", values = [0.0]}\n')
    before = files_under(tmp_path)
    r = cli("sweep", work / "s.toml", "--out", work / "out", "--serial")
    assert r.returncode == 1 and "Traceback" not in r.stderr and "2 of 2 tasks failed" in r.stderr
    written = files_under(tmp_path) - before
    assert written and all(w.startswith("work/out") for w in written)
    names = {p.name for p in (work / "out").iterdir()}
    assert all(n == "sweep.json" or n.startswith("part-") for n in names)
