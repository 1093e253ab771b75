"""The native FMI 3 FMU's sources build with tools glide did not write (issue 19): ``fmi-bd2cmake`` turns
``sources/buildDescription.xml`` into a CMakeLists.txt, CMake builds and installs the binary, and the FMU
so rebuilt validates in fmpy and gives bit-identical results to glide's own build, in co-simulation and in
model exchange. The buildDescription declares libm (``<Library name="m" external="true">``), so that the
generated build links it (the library's NEEDED entries name libm)."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmi_bd2cmake", reason="fmi-bd2cmake (pip install fmi-bd2cmake) generates the CMake build")
if shutil.which("cmake") is None:
    pytest.skip("cmake (Debian: apt-get install cmake) builds the generated CMakeLists.txt", allow_module_level=True)
if shutil.which("cc") is None and shutil.which("gcc") is None:
    pytest.skip("no C compiler (apt-get install gcc)", allow_module_level=True)

from fmpy import simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from glidecore.fmu.native import cached_native_fmu  # noqa: E402

START = {"vx0": 4.0, "vz0": -1.0, "pitch": 0.0873, "z0": 3.0}  # touchdown at about 1.24 s
OUTPUTS = ["x", "z", "vx", "vz", "v", "gamma", "alpha", "lift", "drag", "landing_time"]


def _run(cmd, cwd):
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (cmd, r.stdout[-3000:], r.stderr[-3000:])
    return r


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory):
    """glide's native FMI 3 FMU, and the same FMU (its modelDescription, its resources: the tables the binary reads,
    and its sources) with its binary rebuilt by fmi-bd2cmake + CMake."""
    original = cached_native_fmu("snake", 3)
    tree = tmp_path_factory.mktemp("bd2cmake") / "fmu"
    with zipfile.ZipFile(original) as z:
        z.extractall(tree)
    shutil.rmtree(tree / "binaries")  # only the sources are kept
    _run([sys.executable, "-m", "fmi_bd2cmake.cli", "-i", "sources/buildDescription.xml", "-o", "CMakeLists.txt"],
         tree)
    _run(["cmake", "-B", "build", "-S", "."], tree)
    _run(["cmake", "--build", "build"], tree)
    _run(["cmake", "--install", "build"], tree)
    fmu = tree.parent / "snake_native_fmi3_bd2cmake.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted(tree.rglob("*")):
            rel = path.relative_to(tree).as_posix()
            if path.is_file() and (rel == "modelDescription.xml" or rel.startswith(("binaries/", "resources/", "sources/"))):
                z.write(path, rel)
    return {"original": original, "rebuilt": fmu, "tree": tree}


@pytest.mark.slow
def test_the_build_description_declares_libm_and_the_generated_build_links_it(rebuilt):
    tree = rebuilt["tree"]
    bd = (tree / "sources" / "buildDescription.xml").read_text()
    assert '<Library name="m" external="true"' in bd and 'language="C99"' in bd
    cmake = (tree / "CMakeLists.txt").read_text()
    assert "target_link_libraries(glide_snake_native_fmi3 PRIVATE\n    m\n)" in cmake
    assert "-ffp-contract=off" in cmake and "set(CMAKE_C_STANDARD 99)" in cmake
    lib = tree / "binaries" / "x86_64-linux" / "glide_snake_native_fmi3.so"
    assert lib.is_file()
    if shutil.which("readelf"):
        needed = subprocess.run(["readelf", "-d", str(lib)], capture_output=True, text=True).stdout
        assert "[libm.so" in needed, needed


def test_the_rebuilt_fmu_validates_and_gives_bit_identical_results(rebuilt):
    assert validate_fmu(str(rebuilt["rebuilt"])) == []
    for kind, extra in (("CoSimulation", {}), ("ModelExchange", {"solver": "CVode", "relative_tolerance": 1e-10})):
        runs = [simulate_fmu(str(rebuilt[k]), fmi_type=kind, start_values=START, stop_time=4.0,
                             output_interval=0.01, output=OUTPUTS, **extra) for k in ("original", "rebuilt")]
        assert len(runs[0]) == len(runs[1]) > 100
        for name in ["time", *OUTPUTS]:
            assert np.array_equal(runs[0][name], runs[1][name]), (kind, name)
        # the glide reached the ground, an event, before the stop time (fmpy's model exchange records the
        # touchdown state before updateDiscreteStates sets landing_time)
        assert abs(runs[0]["z"][-1]) < 1e-9 and runs[0]["time"][-1] < 1.3
