"""fmpy's process-wide logger proxy after glide's own fmpy runs (the crash that got the shared native binary
reverted, issue 34).

fmpy formats FMI 2 messages in a small C library (``fmpy/logging/<platform>/logging``): ``addLoggerProxy``
stores the logger of the callbacks it is given in that library's one static pointer (``s_logger``) and puts its
proxy in their place; every FMI 2 FMU instantiated with fmpy's default callbacks calls the proxy, which calls
``s_logger``. ``simulate_fmu(logger=...)`` on an FMI 2 FMU calls ``addLoggerProxy`` with a callback that is
freed when the run returns, so the pointer dangles: the next FMU of fmpy's defaults that logs a message jumps
into freed memory (SIGSEGV or SIGILL inside fmi2DoStep / fmi2NewDiscreteStates). glide's scenario host
(:func:`glidecore.scenarios.hosts.run_fmpy`) runs so; :func:`glidecore.fmu.host.restore_fmpy_logger` puts back a
callback that lives as long as the process after each such run.

The sequence runs in a child process, so that a crash is this test's failure, not a dead test process.
"""

import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                reason="no C compiler (apt-get install gcc)")

CHILD = r"""
import gc, sys
from pathlib import Path
from fmpy import simulate_fmu
from glidecore.fmu.native import build_native_fmu
from glidecore.scenarios.hosts import run_fmpy
from glidecore.scenarios.spec import parse_scenario

fmu = str(build_native_fmu("snake", 2, Path(sys.argv[1]), windows=False))
# pitch 60 deg: the angle of attack is outside the snake's data range from the start, so the FMU logs a warning
scenario = parse_scenario('''species = "snake"
fmu = "fmi2-cs"
units = "physical"
stop_time = 0.2
step = 0.05
[initial]
vx = 4.0
vz = -1.0
z = 3.0
[pitch]
kind = "constant"
deg = 60.0
[expect]
kind = "landing"
''', "probe.toml")
run = run_fmpy(fmu, scenario, {"vx": 4.0, "vz": -1.0, "z": 3.0})
print("FIRST", sum("outside the data range" in m for _, m in run.messages), flush=True)
gc.collect()  # the first run's callback is gone
# fmpy's default callbacks: the FMU's warning goes through fmpy's proxy to whatever it points at
simulate_fmu(fmu, stop_time=0.1, start_values={"pitch": 1.2, "vx0": 4.0, "vz0": -1.0, "z0": 3.0})
print("SECOND DONE", flush=True)
"""


def test_an_fmpy_run_with_its_own_logger_leaves_fmpys_default_logger_working(tmp_path):
    """glide's fmpy host, then an FMU on fmpy's default callbacks that logs: no crash, the run's own logger got
    its warning, and the second FMU's warning is printed by fmpy's default logger ("[WARNING] ...")."""
    r = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.returncode, r.stdout[-2000:], r.stderr[-3000:])
    lines = r.stdout.splitlines()
    assert "FIRST 1" in lines, r.stdout[-2000:]  # the run's logger saw its one warning
    assert "SECOND DONE" in lines
    second = lines[lines.index("FIRST 1") + 1:lines.index("SECOND DONE")]
    warned = [ln for ln in second if ln.startswith("[WARNING] angle of attack") and "outside the data range" in ln]
    assert len(warned) == 1, second
