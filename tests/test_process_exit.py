"""Ending a process around pythonfmu's exit-time use-after-free (glidecore/fmu/process_exit.py)."""

import json
import subprocess
import sys
import textwrap

import pytest

from glidecore.fmu import build_fmu
from glidecore.fmu.process_exit import fmu_binaries_loaded


@pytest.fixture(scope="module")
def constant_fmu(tmp_path_factory):
    return build_fmu("constant", 2, tmp_path_factory.mktemp("fmu"))


def _python(code, *args):
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], capture_output=True,
                          text=True, timeout=300)


def test_finds_fmu_binaries_in_a_memory_map(tmp_path):
    maps = tmp_path / "maps"
    maps.write_text(
        "7f00-7f10 r--p 00000000 fe:00 1 /tmp/tmpa/binaries/linux64/glide_snake_ab.so (deleted)\n"
        "7f10-7f20 r-xp 00001000 fe:00 1 /tmp/tmpa/binaries/linux64/glide_snake_ab.so (deleted)\n"
        "7f20-7f30 r-xp 00000000 fe:00 2 /tmp/x/binaries/x86_64-linux/glide_snake_fmi3_cd.so\n"
        "7f30-7f40 r-xp 00000000 fe:00 3 /usr/lib/x86_64-linux-gnu/libc.so.6\n"
        "7f40-7f50 rw-p 00000000 00:00 0 \n"
        "7f50-7f60 r-xp 00000000 fe:00 4 /opt/fmpy/logging/linux64/logging.so\n")
    assert fmu_binaries_loaded(str(maps)) == ["/tmp/tmpa/binaries/linux64/glide_snake_ab.so",
                                              "/tmp/x/binaries/x86_64-linux/glide_snake_fmi3_cd.so"]
    assert fmu_binaries_loaded(str(tmp_path / "no_such_file")) == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/maps")
def test_an_fmu_binary_stays_loaded_and_the_exit_keeps_status_and_output(constant_fmu):
    # the premise: after fmpy has freed the instance and the library, pythonfmu's binary is still mapped
    r = _python("""
        import sys
        from fmpy import simulate_fmu
        from glidecore.fmu.process_exit import exit_process, fmu_binaries_loaded
        res = simulate_fmu(sys.argv[1], stop_time=1.0, output_interval=0.5)
        loaded = fmu_binaries_loaded()
        print(len(loaded), loaded[0].rsplit("/", 1)[-1], end="")   # no newline: the flush must write it
        sys.stderr.write("last words")
        exit_process(3)
        """, constant_fmu)
    assert r.returncode == 3, r.stderr
    n, name = r.stdout.split()
    assert int(n) == 1 and name.startswith("glide_constant_") and name.endswith(".so")
    assert r.stderr.endswith("last words")


def test_exit_without_an_fmu_is_sys_exit():
    r = _python("""
        import atexit
        from glidecore.fmu.process_exit import exit_process
        atexit.register(lambda: print("atexit ran"))
        exit_process(None)
        """)
    assert (r.returncode, r.stdout) == (0, "atexit ran\n")  # a normal exit: Python's atexit handlers run


@pytest.mark.slow
def test_glide_command_exits_with_its_status_after_an_fmu_ran(tmp_path, run_cli):
    r = run_cli("scenarios", "run", "settle_constant", "--host", "fmpy", "--json", "--out", tmp_path,
                env={"GLIDE_CACHE": str(tmp_path / "cache")})
    assert r.returncode == 0, r.stderr
    (item,) = json.loads(r.stdout)["scenarios"]
    assert item["passed"] and item["name"] == "settle_constant"
    bad = tmp_path / "fail.toml"
    bad.write_text(textwrap.dedent("""
        species = "constant"
        fmu = "fmi2-cs"
        units = "rescaled"
        stop_time = 5.0
        step = 0.05
        [initial]
        vx = 1.0
        vz = -0.2
        [pitch]
        kind = "constant"
        deg = 0.0
        [expect]
        kind = "settle"
        tolerance = 1e-300
        """))
    r = run_cli("scenarios", "run", bad, "--host", "fmpy", "--out", tmp_path,
                env={"GLIDE_CACHE": str(tmp_path / "cache")})
    assert r.returncode == 1 and "FAIL" in r.stdout and "runs passed" in r.stdout
