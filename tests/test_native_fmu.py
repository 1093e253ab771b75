"""The native FMUs (generated C, FMI 2 and FMI 3, CS + ME): validation, no Python inside, the same numbers as
the Python FMUs and glidecore, a C master without Python, the tables against scipy's splines, FMU state, the
win64 cross-build, the scenarios on native FMUs."""

import ctypes
import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import glidecore as g
from glidecore.fmu.build import cached_fmu
from glidecore.fmu.host import FmuInstance
from glidecore.fmu.native import build_native_fmu

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                reason="no C compiler (apt-get install gcc)")
SNAKE = g.get_species("snake")
PITCH = float(np.deg2rad(5.0))
LAUNCH = {"vx0": 4.0, "vz0": -1.0}


SPECIES = ("snake", "chukar", "kinematic_squirrel", "constant")


@pytest.fixture(scope="module")
def native_both(tmp_path_factory):
    out = tmp_path_factory.mktemp("native")
    return {(sid, v): build_native_fmu(sid, v, out_dir=out, windows=False) for sid in SPECIES for v in (2, 3)}


@pytest.fixture(scope="module")
def native(native_both):
    """The FMI 2 ones by species id."""
    return {sid: native_both[sid, 2] for sid in SPECIES}


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def _library(fmu: Path, tmp: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        name = next(n for n in z.namelist() if n.startswith(("binaries/linux64/", "binaries/x86_64-linux/")))
        z.extract(name, tmp)
    return tmp / name


@pytest.mark.slow
def test_native_fmus_validate_and_carry_their_sources(native_both):
    for (sid, v), path in native_both.items():
        assert validate_fmu(str(path)) == [], (sid, v)
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            xml = z.read("modelDescription.xml").decode()
        assert {f"sources/fmi{v}_glide.c", "sources/glide_core.h", "sources/glide_model.h", "sources/glide_tables.h",
                "resources/glide_tables.bin"} <= set(names)
        assert "<ModelExchange" in xml and "<CoSimulation" in xml
        if v == 2:
            assert '<File name="fmi2_glide.c"' in xml
        else:
            with zipfile.ZipFile(path) as z:
                assert '<SourceFile name="fmi3_glide.c"' in z.read("sources/buildDescription.xml").decode()
        assert not any(n.endswith(".py") for n in names)


@pytest.mark.slow
def test_every_species_builds_native_fmus(tmp_path):
    from glidecore.species import REGISTRY

    for sid in REGISTRY:
        assert validate_fmu(str(build_native_fmu(sid, 3, out_dir=tmp_path, windows=False))) == [], sid


@pytest.mark.slow
def test_the_sources_compile_standalone_with_strict_flags(native_both, tmp_path):
    """A tool that compiles the FMU from sources/ alone (its own headers) with -std=c99 -Wall -Wextra -Werror."""
    cc = shutil.which("cc") or shutil.which("gcc")
    for v in (2, 3):
        d = tmp_path / f"fmi{v}"
        with zipfile.ZipFile(native_both["snake", v]) as z:
            z.extractall(d)
        r = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC", "-shared",
                            f"-I{d / 'sources'}", str(d / "sources" / f"fmi{v}_glide.c"), "-o", str(d / "x.so"),
                            "-lm"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr


@pytest.mark.skipif(shutil.which("x86_64-w64-mingw32-gcc") is None,
                    reason="no mingw-w64 (apt-get install gcc-mingw-w64-x86-64)")
@pytest.mark.slow
def test_win64_cross_build_exports_the_fmi_functions(tmp_path):
    for v, folder, sym in ((2, "win64", "fmi2DoStep"), (3, "x86_64-windows", "fmi3InstantiateCoSimulation")):
        path = build_native_fmu("snake", v, out_dir=tmp_path, windows=True)
        assert validate_fmu(str(path)) == []
        with zipfile.ZipFile(path) as z:
            dll = next(n for n in z.namelist() if n.startswith(f"binaries/{folder}/") and n.endswith(".dll"))
            z.extract(dll, tmp_path)
        dump = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(tmp_path / dll)], capture_output=True,
                              text=True).stdout
        assert sym in dump and "fmi%dGetVersion" % v in dump
        dlls = {line.split(":")[1].strip().lower() for line in dump.splitlines() if "DLL Name:" in line}
        assert dlls <= {"kernel32.dll", "msvcrt.dll"}, dlls  # no Python, nothing beyond the C runtime


@pytest.mark.parametrize("v", [2, 3])
def test_the_binary_needs_only_libc_and_libm(native_both, tmp_path, v):
    lib = _library(native_both["snake", v], tmp_path)
    ldd = subprocess.run(["ldd", str(lib)], capture_output=True, text=True).stdout
    needed = {line.split()[0] for line in ldd.splitlines() if "=>" in line}
    assert needed <= {"libm.so.6", "libc.so.6"}, needed
    assert "python" not in ldd.lower()
    nm = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True).stdout
    symbols = {2: ("fmi2Instantiate", "fmi2DoStep", "fmi2GetDerivatives", "fmi2GetEventIndicators",
                   "fmi2SerializeFMUstate"),
               3: ("fmi3InstantiateCoSimulation", "fmi3InstantiateModelExchange", "fmi3DoStep",
                   "fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators", "fmi3SerializeFMUState",
                   "fmi3UpdateDiscreteStates")}[v]
    for sym in symbols:
        assert f" T {sym}\n" in nm + "\n", sym


@pytest.mark.parametrize("v, kind", [(2, "CoSimulation"), (3, "CoSimulation"), (3, "ModelExchange")])
def test_native_equals_the_python_fmu_and_the_library(native_both, v, kind):
    """The C port is the Python FMU operation for operation (identical states here), and glidecore.simulate
    to 1e-6; in model exchange both run in the same CVode."""
    start = dict(LAUNCH, pitch=PITCH, z0=10.0)
    out = ["x", "z", "vx", "vz", "gamma", "lift", "landing_time"]
    extra = {"solver": "CVode", "relative_tolerance": 1e-10} if kind == "ModelExchange" else {}
    rn = simulate_fmu(str(native_both["snake", v]), fmi_type=kind, start_values=start, stop_time=6.0,
                      output_interval=0.01, output=out, **extra)
    rp = simulate_fmu(str(cached_fmu("snake", v)), fmi_type=kind, start_values=start, stop_time=6.0,
                      output_interval=0.01, output=out, **extra)
    assert len(rn) == len(rp)
    for k in out:
        assert _rel(rn[k], rp[k]) <= 1e-12, k
    if kind == "ModelExchange":
        return
    ref = g.simulate(SNAKE, (4.0, -1.0), PITCH, physical=True, height=10.0, t_max=60.0)
    assert rn["landing_time"][-1] == pytest.approx(ref.t[-1], rel=1e-7)  # as the Python FMU (test_fmu.py)


@pytest.mark.parametrize("v", [2, 3])
@pytest.mark.parametrize("h", [0.001, 0.01, 0.5])
def test_any_communication_step_matches_simulate(native_both, h, v):
    t_end = 2.0 if h == 0.001 else 10.0
    ref = g.simulate(SNAKE, (4.0, -1.0), PITCH, physical=True, t_max=t_end, dt=h)
    with FmuInstance(native_both["snake", v], start_values=dict(LAUNCH, pitch=PITCH)) as f:
        rows = [f.values(("x", "z", "vx", "vz"))]
        while f.time < t_end - h / 2:
            assert f.step(h) == 0
            rows.append(f.values(("x", "z", "vx", "vz")))
    for k in ("x", "z", "vx", "vz"):
        assert _rel([r[k] for r in rows], getattr(ref, k)) < 1e-6, k


@pytest.mark.parametrize("v", [2, 3])
def test_model_exchange_in_cvode_matches_simulate(native_both, v):
    ref = g.simulate(SNAKE, (4.0, -1.0), PITCH, physical=True, t_max=10.0, dt=0.1)
    r = simulate_fmu(str(native_both["snake", v]), fmi_type="ModelExchange", stop_time=10.0, output_interval=0.1,
                     start_values=dict(LAUNCH, pitch=PITCH), output=["x", "z", "vx", "vz"], solver="CVode",
                     relative_tolerance=1e-10)
    assert len(r) == ref.t.size
    for k in ("x", "z", "vx", "vz"):
        assert _rel(r[k], getattr(ref, k)) < 1e-6, k


def test_model_exchange_derivatives_are_the_equations_of_motion(native, tmp_path):
    lib = ctypes.CDLL(str(_library(native["kinematic_squirrel"], tmp_path)))
    c = g.get_species("kinematic_squirrel").coefficients()
    system = g.GlideSystem(c)
    # through fmpy's model-exchange wrapper: rescaled by default (the kinematic squirrel has sizes, so ask)
    with FmuInstance(native["kinematic_squirrel"], start_values={"rescaled": True, "vx0": 0.8, "vz0": -0.4,
                                                                  "pitch": math.radians(2.0)}) as f:
        vals = f.values(("ax", "az", "vx", "vz"))
    ax, az = system.accelerations(0.8, -0.4, math.radians(2.0), outside="extend")
    assert vals["ax"] == pytest.approx(ax, rel=1e-14) and vals["az"] == pytest.approx(az, rel=1e-14)
    assert lib.fmi2GetDerivatives  # exported


def test_tables_match_scipy_splines_and_derivatives(native):
    """10^5 random angles, CL and CD and their first three derivatives in the tables an instance read from its
    resources, against the fitted scipy splines."""
    model = SNAKE.coefficients()
    rng = np.random.default_rng(12)
    a = rng.uniform(model.alpha_min, model.alpha_max, 100_000)
    cl, cd = model.derivatives(a, order=3)
    with FmuInstance(native["snake"], start_values=LAUNCH) as inst:
        lib = inst.fmu.dll
        lib.glide_coefficient.restype = ctypes.c_double
        lib.glide_coefficient.argtypes = (ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_double)
        comp = inst.fmu.component
        f = np.vectorize(lambda w, nu, x: lib.glide_coefficient(comp, w, nu, x), otypes=[float])
        for nu in range(4):
            for which, want in ((0, cl[nu]), (1, cd[nu])):
                got = f(which, nu, a)
                scale = np.max(np.abs(want))
                assert np.max(np.abs(got - want)) <= 1e-14 * max(scale, 1.0) * 10 ** nu, (which, nu)
        assert math.isnan(lib.glide_coefficient(None, 0, 0, 0.1))  # no instance, no tables


def test_a_c_master_without_python_runs_a_10_s_glide(native, tmp_path):
    """glidecore.fmu.c_master (the benchmarks' timer too): the native FMU in a C program with PATH as its whole
    environment, 1000 steps of 0.01 s, against simulate."""
    from glidecore.fmu.c_master import run_c_master
    from glidecore.fmu.spec import model_spec

    spec = model_spec("snake")["defaults"]
    run = run_c_master(native["snake"], tmp_path, 0.0, (spec["vx0"], spec["vz0"]), 0.01, 1000)
    x = run.state
    assert run.seconds_per_step > 0.0
    d = SNAKE.physical_defaults()
    ref = g.simulate(SNAKE, (spec["vx0"], spec["vz0"]), 0.0, physical=True, t_max=10.0, dt=0.01)
    assert d.mass and _rel(x, [ref.x[-1], ref.z[-1], ref.vx[-1], ref.vz[-1]]) < 1e-6


@pytest.mark.parametrize("v", [2, 3])
def test_state_rollback_is_bit_identical_and_instances_are_independent(native_both, v):
    path = native_both["snake", v]
    with FmuInstance(path, start_values=dict(LAUNCH, pitch=PITCH)) as a, \
            FmuInstance(path, start_values={"vx0": 6.0, "vz0": 0.0, "pitch": 0.0}) as b:
        for _ in range(10):
            a.step(0.05)
            b.step(0.05)
        get, ser, deser, put = (("getFMUstate", "serializeFMUstate", "deSerializeFMUstate", "setFMUstate") if v == 2
                                else ("getFMUState", "serializeFMUState", "deserializeFMUState", "setFMUState"))
        saved = getattr(a.fmu, get)()
        blob = getattr(a.fmu, ser)(saved)
        t_saved = a.time
        first = [a.values(("x", "z", "vx", "vz"))]
        for _ in range(10):
            a.step(0.05)
        first.append(a.values(("x", "z", "vx", "vz")))
        getattr(a.fmu, put)(getattr(a.fmu, deser)(blob))
        a.time = t_saved  # (the same communication points as the first time)
        assert a.values(("x", "z", "vx", "vz")) == first[0]
        for _ in range(10):
            a.step(0.05)
        assert a.values(("x", "z", "vx", "vz")) == first[1]  # bit-identical after the rollback
        alone = b.values(("x", "vz"))
    with FmuInstance(path, start_values={"vx0": 6.0, "vz0": 0.0, "pitch": 0.0}) as c:
        for _ in range(10):
            c.step(0.05)
        assert c.values(("x", "vz")) == alone  # the other instance changed nothing


@pytest.mark.parametrize("v", [2, 3])
@pytest.mark.parametrize("name, value", [("mass", 0.0), ("area", -1.0), ("g", float("nan"))])
def test_impossible_parameters_are_refused_naming_the_variable(native_both, name, value, v):
    """As the Python FMUs (tests/test_fmu.py): logged at initialization, every step refused (FMI 2 discard,
    FMI 3 error), the state unchanged, the dependent outputs NaN."""
    refused = 2 if v == 2 else 3
    with FmuInstance(native_both["snake", v], start_values={name: value}) as f:
        assert any(s == "error" and f"cannot initialize: parameter {name} = " in m for s, m in f.messages)
        assert f.step(0.1) == refused
    with FmuInstance(native_both["snake", v], start_values=LAUNCH) as f:
        assert f.step(0.1) == 0
        before = f.values(("x", "z", "vx", "vz"))
        f.set(name, value)
        assert f.step(0.1) == refused
        assert any(f"parameter {name} = " in m for _, m in f.messages)
        assert f.values(("x", "z", "vx", "vz")) == before
        assert math.isnan(f.get("lift"))


def test_pitch_beyond_90_deg_is_refused(native):
    with FmuInstance(native["snake"], start_values=LAUNCH) as f:
        f.set("pitch", 2.0)
        assert f.step(0.1) == 2
        assert any(s == "error" and "beyond +-90 deg" in m for s, m in f.messages)


@pytest.mark.slow
def test_cli_builds_native_fmus(cli, tmp_path):
    import json

    r = cli("fmu", "build", "--native", "sugar_glider", "constant", "--out", tmp_path, "--json")
    assert r.returncode == 0, r.stderr
    paths = json.loads(r.stdout)
    assert [Path(p).name for p in paths] == ["sugar_glider_native_fmi2.fmu", "sugar_glider_native_fmi3.fmu",
                                             "constant_native_fmi2.fmu", "constant_native_fmi3.fmu"]
    assert all(validate_fmu(p) == [] for p in paths)
    r = cli("fmu", "build", "--native", "--fmi", "3", "snake", "--out", tmp_path, "--json")
    assert r.returncode == 0 and [Path(p).name for p in json.loads(r.stdout)] == ["snake_native_fmi3.fmu"]


def _numbers(d, prefix=""):
    """Every number of a nested expected/measured dict, by its path."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_numbers(v, f"{prefix}{k}."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[prefix + k] = float(v)
    return out


@pytest.mark.slow
def test_every_scenario_passes_on_the_native_fmus_as_on_the_python_ones(tmp_path, library_runs):
    """The scenario library (fmpy and libcosim, FMI 2 and 3, CS and ME, the closed loop) on native FMUs: every
    run passes, and every measured number equals the Python-based FMU's run (the session's library_runs) to 1e-9
    relative."""
    from glidecore.scenarios.run import run_scenarios

    native = run_scenarios(native=True, fmu_folder=tmp_path / "native")
    python = [library_runs[(r.name, r.host)] for r in native]
    assert len(native) == len(library_runs) >= 80
    assert [(r.name, r.host, r.note) for r in native if not r.passed] == []
    for a, b in zip(native, python):
        assert (a.name, a.host) == (b.name, b.host)
        ma, mb = _numbers(a.measured), _numbers(b.measured)
        assert ma.keys() == mb.keys(), a.name
        for k in ma:
            assert abs(ma[k] - mb[k]) <= 1e-9 * max(1.0, abs(mb[k])), (a.name, a.host, k, ma[k], mb[k])


def test_a_native_fmu_is_built_once_per_content_and_win64_choice(tmp_path, monkeypatch):
    """cached_native_fmu (what the report, the scenarios and the tests use): a second call with the same
    content is served from the cache without compiling; the win64 binary is part of the key (a build without
    it is another entry, and carries only the Linux binary); the cached file equals a fresh build's model."""
    import glidecore.fmu.native as N

    first = N.cached_native_fmu("constant", 2, folder=tmp_path, windows=False)
    monkeypatch.setattr(N, "build_native_fmu", lambda *a, **k: pytest.fail("rebuilt although cached"))
    assert N.cached_native_fmu("constant", 2, folder=tmp_path, windows=False) == first
    monkeypatch.undo()
    names = zipfile.ZipFile(first).namelist()
    assert any(n.startswith("binaries/linux64/") for n in names) and not any("win64" in n for n in names)
    if shutil.which(N.MINGW):
        both = N.cached_native_fmu("constant", 2, folder=tmp_path, windows=True)
        assert both != first and any(n.startswith("binaries/win64/") for n in zipfile.ZipFile(both).namelist())
        assert N.cached_native_fmu("constant", 2, folder=tmp_path) == both  # the default: with mingw, win64 too
    fresh = build_native_fmu("constant", 2, out_dir=tmp_path / "fresh", windows=False)
    assert zipfile.ZipFile(fresh).read("modelDescription.xml") == zipfile.ZipFile(first).read("modelDescription.xml")
