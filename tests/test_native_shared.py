"""One native FMU binary per FMI version and platform (issue 34): the FMUs of the shared binary, which reads the
species' tables from its resources, against the per-species FMUs glide built before (benchmarks/per_species_native.py:
the old C sources, read from git history at the commit before the change, and the old header), bit for bit in fmpy and in the strict master; the binary compiled once
and cached; and the tables refused, with an FMI error and a logged message, when they are missing, altered,
truncated, oversized or out of bounds."""

import json
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from benchmarks.per_species_native import OldSourcesMissing, build_per_species_fmu, old_sources
from glidecore.fmu import native as N
from glidecore.fmu.spec import model_spec

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                reason="no C compiler (apt-get install gcc)")
MASTER = Path(__file__).with_name("strict_master.py")
PITCH = float(np.deg2rad(5.0))
#: the species: physical sizes (snake), none (chukar: rescaled by default), unbounded range (constant), 6 coefficients
#: a piece (squirrel), a launch below the ground's edge of the data range (kinematic squirrel)
SPECIES = ("snake", "chukar", "constant", "squirrel", "kinematic_squirrel")
#: one scenario per species (the FMU's own units): a glide from 3 m with landing, or in the air
START = {"snake": {"vx0": 4.0, "vz0": -1.0, "pitch": PITCH, "z0": 3.0},
         "chukar": {"vx0": 1.2, "vz0": -0.3, "pitch": 0.1},
         "constant": {"vx0": 6.0, "vz0": -0.5, "pitch": 0.0, "z0": 5.0},
         "squirrel": {"vx0": 9.0, "vz0": -1.0, "pitch": 0.05, "z0": 4.0},
         "kinematic_squirrel": {"vx0": 9.7, "vz0": -2.06, "pitch": 0.3}}
OUTPUTS = ["x", "z", "vx", "vz", "v", "gamma", "alpha", "ax", "az", "lift", "drag", "cl", "cd", "landed", "in_range",
           "landing_time"]


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    """(species, FMI version) -> (the FMU of the shared binary, the per-species FMU of before)."""
    out = tmp_path_factory.mktemp("shared")
    try:
        old_sources(out / "probe")
    except OldSourcesMissing as exc:  # a clone without history: the comparison with the old build cannot run
        pytest.skip(str(exc))
    return {(sid, v): (N.build_native_fmu(sid, v, out / "new", windows=False),
                       build_per_species_fmu(sid, v, out / "old"))
            for sid in SPECIES for v in (2, 3)}


@pytest.fixture(scope="module")
def snake(tmp_path_factory):
    """FMI version -> the snake's FMU of the shared binary (no per-species compile: for the quick tests)."""
    out = tmp_path_factory.mktemp("snake")
    return {v: N.build_native_fmu("snake", v, out, windows=False) for v in (2, 3)}


def _same(a, b) -> bool:
    """Bit for bit: equal arrays, NaN where NaN."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("v", [2, 3])
def test_shared_binary_fmus_equal_the_per_species_fmus_in_fmpy(pairs, v, kind):
    for sid in SPECIES:
        new, old = pairs[sid, v]
        kw = dict(fmi_type=kind, start_values=START[sid], stop_time=3.0, output_interval=0.01, output=OUTPUTS)
        rn, ro = simulate_fmu(str(new), **kw), simulate_fmu(str(old), **kw)
        assert rn.dtype.names == ro.dtype.names and len(rn) == len(ro) > 10, sid
        for name in rn.dtype.names:
            assert _same(rn[name], ro[name]), (sid, v, kind, name)


def _master(fmu, kind, start, **extra) -> dict:
    arg = json.dumps(dict({"fmu": str(fmu), "kind": kind, "start": start, "stop": 3.0}, **extra))
    r = subprocess.run([sys.executable, str(MASTER), arg], capture_output=True, text=True, timeout=300)
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("RESULT ")]
    assert r.returncode == 0 and lines, (kind, r.returncode, r.stdout[-2000:], r.stderr[-3000:])
    return json.loads(lines[-1][7:])


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["nat2cs", "nat2me", "nat3cs", "nat3me"])
def test_shared_binary_fmus_equal_the_per_species_fmus_in_the_strict_master(pairs, kind):
    """The strict master (every output argument pre-set, the standard's call sequence, a state round trip, FMU
    states serialized and resumed in a new instance): the same end, state, outputs and event iterations."""
    v = int(kind[3])
    for sid in ("snake", "chukar"):
        new, old = pairs[sid, v]
        for extra in ({}, {"resume_at": 1.0}):
            rn, ro = _master(new, kind, START[sid], **extra), _master(old, kind, START[sid], **extra)
            assert "error" not in rn and "error" not in ro, (rn.get("error"), ro.get("error"))
            assert rn["unwritten"] == {} and rn["violations"] == ro["violations"] == [], (sid, kind)
            for key in ("t", "ended", "iterations"):
                assert rn[key] == ro[key], (sid, kind, key, rn[key], ro[key])
            assert _same(rn["state"], ro["state"]), (sid, kind)
            assert rn["outputs"].keys() == ro["outputs"].keys()
            for k in rn["outputs"]:
                assert _same([rn["outputs"][k]], [ro["outputs"][k]]), (sid, kind, k)


@pytest.mark.slow
def test_every_species_fmu_carries_the_one_cached_binary_and_validates(tmp_path, monkeypatch):
    """Every species' FMU (FMI 2 and 3) holds the cached binary's bytes under its own model identifier, its
    tables, and a token that is their hash; after the first build of a version nothing is compiled."""
    from glidecore.species import REGISTRY

    for v in (2, 3):
        N.shared_binary(v)  # compiled (or found in the cache) once
    monkeypatch.setattr(N, "compile_shared", lambda *a, **k: pytest.fail("compiled again although cached"))
    for v in (2, 3):
        binary = N.shared_binary(v).read_bytes()
        for sid in REGISTRY:
            path = N.build_native_fmu(sid, v, tmp_path / str(v), windows=False)
            assert validate_fmu(str(path)) == [], (sid, v)
            spec = model_spec(sid)
            with zipfile.ZipFile(path) as z:
                model_id = f"glide_{sid}_native" + ("_fmi3" if v == 3 else "")
                folder = N.PLATFORMS[v]["linux"]
                assert z.read(f"binaries/{folder}/{model_id}.so") == binary, sid
                tables = z.read("resources/glide_tables.bin")
                xml = z.read("modelDescription.xml").decode()
            assert tables == N.tables_file(spec, v)
            assert f'"{N.token_of(tables)}"' in xml, sid
    assert len({N.token_of(N.tables_file(model_spec(s), 2)) for s in REGISTRY}) == len(REGISTRY)


def test_the_tables_file_holds_the_python_tables_exactly():
    """Decoded independently of the C reader: the counts, the doubles bit for bit, the range and defaults."""
    spec = model_spec("snake")
    data = N.tables_file(spec, 2)
    co, d = spec["coefficients"], spec["defaults"]
    assert data[:8] == b"GLIDETBL" and struct.unpack_from("<II", data, 8) == (1, 2)
    assert data[16:32].decode() == N.binary_id(2)
    ln, lk, dn, dk = struct.unpack_from("<4I", data, 32)
    assert (ln, lk, dn, dk) == (len(co["lift"]["coeffs"]), len(co["lift"]["coeffs"][0]), len(co["drag"]["coeffs"]),
                                len(co["drag"]["coeffs"][0]))
    assert struct.unpack_from("<4I", data, 48) == (1, 0, 0, 0)
    assert struct.unpack_from("<2d", data, 64) == (co["alpha_min"], co["alpha_max"])
    assert struct.unpack_from("<9d", data, 80) == tuple(d[n] for n in ("mass", "area", "chord", "rho", "g", "x0",
                                                                       "z0", "vx0", "vz0"))
    m = (ln + 1) + ln * lk + (dn + 1) + dn * dk
    assert len(data) == 152 + 8 * m
    values = struct.unpack_from(f"<{m}d", data, 152)
    want = [*co["lift"]["breaks"], *(c for r in co["lift"]["coeffs"] for c in r), *co["drag"]["breaks"],
            *(c for r in co["drag"]["coeffs"] for c in r)]
    assert list(values) == want


# --- the tables as untrusted input ------------------------------------------------------------------------------
HEADER = 152


def _tables_of(spec_id="snake", v=2) -> bytes:
    return N.tables_file(model_spec(spec_id), v)


def _retoken(xml: str, old: str, new: str) -> str:
    assert xml.count(f'"{old}"') == 1
    return xml.replace(f'"{old}"', f'"{new}"')


def _variant(src: Path, dst: Path, tables: bytes | None, consistent: bool) -> Path:
    """A copy of the FMU ``src`` with ``tables`` in its resources (None: none), and the modelDescription's token
    the new tables' hash (``consistent``, so only the reader's checks can refuse them) or left as it was."""
    with zipfile.ZipFile(src) as z:
        items = {n: z.read(n) for n in z.namelist()}
    old = N.token_of(items["resources/glide_tables.bin"])
    if tables is None:
        del items["resources/glide_tables.bin"]
    else:
        items["resources/glide_tables.bin"] = tables
        if consistent:
            items["modelDescription.xml"] = _retoken(items["modelDescription.xml"].decode(), old,
                                                     N.token_of(tables)).encode()
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as z:
        for n, b in items.items():
            z.writestr(n, b)
    return dst


def _u32(data: bytes, offset: int, value: int) -> bytes:
    return data[:offset] + struct.pack("<I", value) + data[offset + 4:]


def _f64(data: bytes, offset: int, value: float) -> bytes:
    return data[:offset] + struct.pack("<d", value) + data[offset + 8:]


def _cases(v: int) -> dict:
    t = _tables_of("snake", v)
    flipped = bytearray(t)
    flipped[HEADER + 8 * 3] ^= 1  # one bit of one lift breakpoint
    return {  # name -> (tables, token consistent, what the message says)
        "altered byte": (bytes(flipped), False, "does not match the tables"),
        "missing": (None, False, "cannot be opened"),
        "truncated": (t[:-8], False, "does not match the tables"),
        "truncated, token recomputed": (t[:-8], True, "truncated"),
        "header only, token recomputed": (t[:100], True, "fewer than its 152-byte header"),
        "empty, token recomputed": (b"", True, "fewer than its 152-byte header"),
        "extra bytes, token recomputed": (t + b"\0" * 8, True, "extra bytes"),
        "huge count": (_u32(t, 32, 0xFFFFFFFF), True, "4294967295 lift pieces: must be 1 to 4096"),
        "huge k": (_u32(t, 36, 1 << 20), True, "coefficients per piece: must be 1 to 64"),
        "zero count": (_u32(t, 40, 0), True, "0 drag pieces"),
        "oversized": (t + b"\0" * (9 << 20), True, "more than 8388608 bytes"),
        "NaN coefficient": (_f64(t, HEADER + 8 * 20, float("nan")), True, "lift coefficients must be finite"),
        "breaks out of order": (_f64(t, HEADER + 8, -10.0), True, "strictly increasing"),
        "empty range": (_f64(t, 64, 2.0), True, "is not a range"),
        "infinite default": (_f64(t, 80, float("inf")), True, "defaults (mass ... vz0) must be finite"),
        "flag not 0 or 1": (_u32(t, 52, 7), True, "must be 0 or 1"),
        "bad magic": (b"X" + t[1:], True, "does not begin with GLIDETBL"),
        "other format": (_u32(t, 8, 99), True, "format 99"),
        "other FMI version": (_u32(t, 12, 5 - v), True, f"is for FMI {5 - v}"),
        "other build": (t[:16] + b"0123456789abcdef" + t[32:], True, "another build of the glide binary"),
        "another species' tables": (_tables_of("chukar", v), False, "does not match the tables"),
    }


PROBE = r"""
import json, sys
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
    fmi2CallbackFreeMemoryTYPE
from fmpy.fmi3 import FMU3Slave
out = []
for path, v in json.loads(sys.argv[1]):
    md = read_model_description(path)
    d = extract(path)
    messages = []
    if v == 2:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier)
        def log(env, name, status, category, message):
            messages.append((status, category.decode(), message.decode()))
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(lambda n, s: None)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(lambda p: None)
        try:
            fmu.instantiate(callbacks=cb)
            ok = True
        except Exception as e:
            ok = False
    else:
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier)
        def log3(env, status, category, message):
            messages.append((status, category.decode(), message.decode()))
        try:
            fmu.instantiate(logMessage=log3)
            ok = True
        except Exception as e:
            ok = False
    out.append({"instantiated": ok, "messages": messages})
print("PROBE " + json.dumps(out))
"""


@pytest.mark.parametrize("v", [2, 3])
def test_bad_tables_are_refused_with_an_fmi_error_and_a_message(snake, tmp_path, v):
    """Each case in fmpy, in one child process that must survive them all: instantiation fails (FMI 2
    fmi2Instantiate NULL, FMI 3 fmi3InstantiateCoSimulation NULL; fmpy raises), with one error message (status
    fmi<v>Error, category logStatusError) saying why; the untouched FMU instantiates in the same process."""
    good = snake[v]
    cases = _cases(v)
    paths = [str(_variant(good, tmp_path / f"case{i}.fmu", t, c)) for i, (t, c, _) in enumerate(cases.values())]
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps([(p, v) for p in [*paths, str(good)]])],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.returncode, r.stderr[-3000:])  # no crash: the process survived every case
    got = json.loads(next(ln for ln in r.stdout.splitlines() if ln.startswith("PROBE "))[6:])
    for (name, (_, _, says)), res in zip(cases.items(), got):
        assert res["instantiated"] is False, name
        assert len(res["messages"]) == 1, (name, res["messages"])
        status, category, text = res["messages"][0]
        assert status == 3 and category == "logStatusError", (name, status, category)  # fmi2Error / fmi3Error: 3
        assert text.startswith(f"fmi{v}Instantiate refused: ") and says in text, (name, text)
    assert got[-1] == {"instantiated": True, "messages": []}


@pytest.mark.parametrize("kind", ["nat2cs", "nat3cs"])
def test_the_strict_master_sees_an_altered_table_refused(snake, tmp_path, kind):
    """The strict master instantiating an FMU whose tables were altered: no instance (and no crash)."""
    v = int(kind[3])
    t = bytearray(_tables_of("snake", v))
    t[-1] ^= 0x80  # the sign of the last drag coefficient
    bad = _variant(snake[v], tmp_path / "bad.fmu", bytes(t), False)
    md = zipfile.ZipFile(bad).read("modelDescription.xml").decode()
    token = N.token_of(_tables_of("snake", v))
    assert token in md
    r = _master(bad, kind, START["snake"], token=token)
    assert r["instantiated"] is False, r
    assert _master(snake[v], kind, START["snake"], token=token)["instantiated"] is True


def test_the_resource_location_may_be_any_local_file_uri(snake, tmp_path):
    """FMI 2's resource location as masters write it: file:///path, file:/path, file://localhost/path, with
    %-escapes and a trailing slash; a URI naming a host, or none, is refused."""
    import ctypes

    new = snake[2]
    d = tmp_path / "unzipped dir%"
    with zipfile.ZipFile(new) as z:
        z.extractall(d)
        guid = N.token_of(z.read("resources/glide_tables.bin")).encode()
    lib = ctypes.CDLL(str(d / "binaries" / "linux64" / "glide_snake_native.so"))
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = (ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p,
                                    ctypes.c_int, ctypes.c_int)
    lib.fmi2FreeInstance.argtypes = (ctypes.c_void_p,)

    class Callbacks(ctypes.Structure):
        _fields_ = [("logger", ctypes.c_void_p), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                    ("step", ctypes.c_void_p), ("env", ctypes.c_void_p)]

    cb = Callbacks()  # no logger: refusals are silent here
    res = (d / "resources").as_posix()
    escaped = res.replace("%", "%25").replace(" ", "%20")
    for uri, ok in ((f"file://{escaped}", True), (f"file://{escaped}/", True), (f"file:{escaped}", True),
                    (f"file://localhost{escaped}", True), (f"FILE://{escaped}", True),
                    (f"file://{res}", False),  # unescaped: '%/' is no escape
                    (f"file://otherhost{escaped}", False), (f"http://{escaped}", False), ("", False),
                    (f"file://{escaped}%00/x", False), (res, False), ("file:relative/resources", False)):
        c = lib.fmi2Instantiate(b"probe", 1, guid, uri.encode(), ctypes.byref(cb), 0, 0)
        assert bool(c) is ok, uri
        if c:
            lib.fmi2FreeInstance(c)
    assert lib.fmi2Instantiate(b"probe", 1, guid, None, ctypes.byref(cb), 0, 0) is None
