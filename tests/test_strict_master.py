"""Every FMU kind glide builds in a strict FMI master of glide's own (issue 19, tests/strict_master.py).

The master pre-sets every output argument of every FMI call to a wrong value (Boolean 42, a NaN with a
payload no arithmetic makes, size 42) and follows the standard's event iteration literally (call
``fmi3UpdateDiscreteStates`` / ``fmi2NewDiscreteStates`` until the needs-update flag is false, at most 100
times). Each FMU runs in a child process (a crash is a failed test, not a dead test run) for two 2 s snake
glides at 5 deg pitch: in the air, and launched 3 m above the ground (touchdown at 1.24 s). Required: no
output left unwritten (but the two pythonfmu3 never writes, see KNOWN_UNWRITTEN), no violation, one
event-iteration call per event, the end state of :func:`glidecore.simulate` to 1e-6 (relative, or absolute
below 1).
"""

import json
import math
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import glidecore as g
from glidecore.fmu.build import cached_fmu

pytest.importorskip("fmpy", reason="fmpy (pip install fmpy) runs the strict master")

MASTER = Path(__file__).with_name("strict_master.py")
PITCH = float(np.deg2rad(5.0))
STOP = 2.0
HEIGHT = 3.0
TOL = 1e-6
LAUNCH = {"vx0": 4.0, "vz0": -1.0, "pitch": PITCH}
SCENARIOS = {"air": LAUNCH, "landing": dict(LAUNCH, z0=HEIGHT)}
#: kind -> (Python or native FMU, FMI version)
KINDS = {"py2": ("py", 2), "py3cs": ("py", 3), "py3me": ("py", 3), "nat2cs": ("nat", 2), "nat2me": ("nat", 2),
         "nat3cs": ("nat", 3), "nat3me": ("nat", 3)}
#: outputs that pythonfmu3 0.3.4 leaves as the host set them, whatever the slave returns: its C++ fmi3DoStep
#: passes only terminateSimulation to the Python slave (PySlaveInstance::DoStep); eventHandlingNeeded and
#: earlyReturn are never written. The master reads them as false for this kind (a strict master that reads
#: them as set, 42, stops at the first step: "early return without earlyReturnAllowed")
KNOWN_UNWRITTEN = {"py3cs": {"fmi3DoStep.eventHandlingNeeded", "fmi3DoStep.earlyReturn"}}
#: how each kind ends the glide that lands
LANDING_END = {"py2": "fmi2DoStep discard, fmi2Terminated", "nat2cs": "fmi2DoStep discard, fmi2Terminated",
               "py3cs": "fmi3DoStep terminateSimulation", "nat3cs": "fmi3DoStep terminateSimulation",
               "py3me": "event: terminateSimulation", "nat3me": "event: terminateSimulation",
               # touchdown is a state event in FMI 2 too (issue 32: asked from fmi2CompletedIntegratorStep, the
               # host never recorded the touchdown row)
               "nat2me": "event: terminateSimulation"}


def _have_cc() -> bool:
    return shutil.which("cc") is not None or shutil.which("gcc") is not None


@pytest.fixture(scope="module")
def fmus():
    paths = {("py", v): cached_fmu("snake", v) for v in (2, 3)}
    if _have_cc():
        from glidecore.fmu.native import cached_native_fmu

        paths.update({("nat", v): cached_native_fmu("snake", v) for v in (2, 3)})
    return paths


def run_master(fmu, kind, start, stop=STOP, lenient=(), timeout=300, **extra) -> dict:
    """The strict master on ``fmu`` in a child process: its RESULT (asserting it was not killed); ``extra``
    goes into the master's argument (``token``, ``big_step``, ``rollback_at``, ``resume_at``)."""
    arg = json.dumps(dict({"fmu": str(fmu), "kind": kind, "start": start, "stop": stop, "lenient": sorted(lenient)},
                          **extra))
    try:
        r = subprocess.run([sys.executable, str(MASTER), arg], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{kind}: the strict master did not finish in {timeout} s (a hang): {extra}")
    assert r.returncode >= 0, f"{kind}: the strict master was killed by signal {-r.returncode}\n{r.stderr[-3000:]}"
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("RESULT ")]
    assert r.returncode == 0 and lines, (kind, r.returncode, r.stdout[-2000:], r.stderr[-3000:])
    return json.loads(lines[-1][7:])


_RUNS: dict = {}


def result(fmus, kind, scenario) -> dict:
    where = KINDS[kind]
    if where not in fmus:
        pytest.skip("no C compiler (apt-get install gcc)")
    if (kind, scenario) not in _RUNS:
        _RUNS[kind, scenario] = run_master(fmus[where], kind, SCENARIOS[scenario],
                                           lenient=KNOWN_UNWRITTEN.get(kind, ()))
    return _RUNS[kind, scenario]


def reference(scenario):
    height = HEIGHT if scenario == "landing" else None
    return g.simulate("snake", (LAUNCH["vx0"], LAUNCH["vz0"]), PITCH, physical=True, height=height, t_max=STOP)


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.slow
def test_strict_master_runs_every_fmu_kind(fmus, kind, scenario):
    r = result(fmus, kind, scenario)
    assert "error" not in r, r["error"]
    assert set(r["unwritten"]) == KNOWN_UNWRITTEN.get(kind, set()), \
        f"{kind}: outputs left as the master set them: {r['unwritten']}"
    assert r["violations"] == [], r["violations"]
    assert r["errors"] == [], r["errors"]  # nothing logged at error status
    # the literal event iteration: one call per event (model exchange: after initialization, and touchdown)
    assert all(n == 1 for n in r["iterations"]), r["iterations"]
    if kind.endswith("me"):
        want = 2 if scenario == "landing" else 1
        assert len(r["iterations"]) == want, r["iterations"]
    else:
        assert r["iterations"] == []
    ref = reference(scenario)
    end = [ref.x[-1], ref.z[-1], ref.vx[-1], ref.vz[-1]]
    assert _rel(r["state"], end) < TOL, (r["state"], end)
    if scenario == "air":
        assert r["ended"] == "stop time" and r["t"] == pytest.approx(STOP, abs=1e-9)
        assert r["outputs"]["landed"] is False
    else:
        assert r["ended"] == LANDING_END[kind]
        assert r["outputs"]["landed"] is True
        assert r["outputs"]["landing_time"] == pytest.approx(ref.t[-1], abs=TOL)


def test_known_unwritten_outputs_are_pythonfmu3s_not_the_slaves(fmus):
    """Without leniency the strict master stops the Python FMI 3 co-simulation at its first step, as the
    standard's reference simulator would if it pre-set earlyReturn to true: pythonfmu3's fmi3DoStep never
    writes earlyReturn or eventHandlingNeeded (a fix must go into pythonfmu3's C++). The test fails when a
    pythonfmu3 release writes them: then drop KNOWN_UNWRITTEN."""
    r = run_master(fmus["py", 3], "py3cs", LAUNCH, stop=0.1)
    assert r["ended"] == "fmi3DoStep returned early without earlyReturnAllowed"
    assert r["unwritten"] == {"fmi3DoStep.eventHandlingNeeded": 1, "fmi3DoStep.earlyReturn": 1}


def test_the_master_catches_pythonfmu3s_own_result_class(fmus, tmp_path):
    """The regression this guards against (issue 19): a slave returning pythonfmu3's own
    Fmi3UpdateDiscreteStatesResult leaves discreteStatesNeedUpdate and nominalContinuousStatesChanged
    unwritten; the literal event iteration then never ends, and the master stops it after 100 calls."""
    src = Path(fmus["py", 3])
    bad = tmp_path / "snake_fmi3_stock_result.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as zout:
        slave = zin.read("resources/slavemodule.txt").decode().strip()
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == f"resources/{slave}.py":
                text = data.decode()
                assert "_UpdateDiscreteStatesResult(terminateSimulation" in text
                data = text.replace("_UpdateDiscreteStatesResult(terminateSimulation",
                                    "Fmi3UpdateDiscreteStatesResult(terminateSimulation").encode()
            zout.writestr(item, data)
    r = run_master(bad, "py3me", LAUNCH, stop=0.1)
    assert r["iterations"] == [100]
    assert "event iteration did not converge in 100 calls" in r["violations"]
    assert r["unwritten"] == {"fmi3UpdateDiscreteStates.discreteStatesNeedUpdate": 100,
                              "fmi3UpdateDiscreteStates.nominalsOfContinuousStatesChanged": 100}
    assert r["seconds"] < 30


def test_the_sentinels_are_not_values_an_fmu_writes():
    sys.path.insert(0, str(MASTER.parent))
    try:
        import strict_master as sm
    finally:
        sys.path.remove(str(MASTER.parent))
    assert math.isnan(sm.REAL_SENTINEL) and sm._is_real_sentinel(sm.REAL_SENTINEL)
    assert not sm._is_real_sentinel(float("nan")) and not sm._is_real_sentinel(0.0)
    assert sm.BOOL_SENTINEL not in (0, 1) and sm.MAX_ITERATIONS == 100


ERROR_PATHS = r'''
import json, sys
from ctypes import byref, c_char_p, c_double, c_int, c_int32, c_uint
sys.path.insert(0, sys.argv[3])
from strict_master import REAL_SENTINEL, StrictMaster, _is_real_sentinel
from glidecore.fmu.process_exit import exit_process

m = StrictMaster(sys.argv[1], sys.argv[2])
m.initialize({"vx0": 4.0, "vz0": -1.0}, 1.0)
v = m.fmi
vrs = (c_uint * 3)(m.vr["x"], 999, m.vr["z"])
buf = (c_double * 3)(REAL_SENTINEL, REAL_SENTINEL, REAL_SENTINEL)
st = m.call("fmi2GetReal", vrs, 3, buf) if v == 2 else m.call("fmi3GetFloat64", vrs, 3, buf, 3)
out = {"get": [st, [("unwritten" if _is_real_sentinel(x) else repr(x)) for x in buf]]}
ints = (c_int32 * 1)(42)
one = (c_uint * 1)(999)
out["int"] = [m.call("fmi2GetInteger", one, 1, ints) if v == 2 else m.call("fmi3GetInt32", one, 1, ints, 1), ints[0]]
strs = (c_char_p * 1)(b"sentinel")
out["string"] = [m.call("fmi2GetString", one, 1, strs) if v == 2 else m.call("fmi3GetString", one, 1, strs, 1),
                 strs[0].decode()]
sens = (c_double * 1)(REAL_SENTINEL)
known = (c_uint * 1)(m.vr["pitch"])
seed = (c_double * 1)(1.0)
st = (m.call("fmi2GetDirectionalDerivative", one, 1, known, 1, seed, sens) if v == 2 else
      m.call("fmi3GetDirectionalDerivative", one, 1, known, 1, seed, 1, sens, 1))
out["directional"] = [st, "unwritten" if _is_real_sentinel(sens[0]) else repr(sens[0])]
if v == 2:
    r = c_double(REAL_SENTINEL)
    st = m.call("fmi2GetRealStatus", 0, byref(r))  # fmi2DoStepStatus: not a Real status
    out["real_status"] = [st, "unwritten" if _is_real_sentinel(r.value) else repr(r.value)]
    s = c_int(42)
    out["status"] = [m.call("fmi2GetStatus", 0, byref(s)), s.value]
print("RESULT " + json.dumps(out), flush=True)
m.finish()
exit_process(0)
'''


@pytest.mark.parametrize("kind", ["nat2cs", "nat3cs"])
def test_native_fmus_write_their_outputs_on_errors_too(fmus, kind):
    """Refused calls of the native FMUs write every output all the same: NaN at an unknown value reference
    (the others their values), 0 and "" for types the FMU has none of, NaN for what it does not provide."""
    if ("nat", KINDS[kind][1]) not in fmus:
        pytest.skip("no C compiler (apt-get install gcc)")
    fmu = fmus["nat", KINDS[kind][1]]
    r = subprocess.run([sys.executable, "-c", ERROR_PATHS, str(fmu), kind, str(MASTER.parent)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (r.stdout[-2000:], r.stderr[-2000:])
    d = json.loads(next(ln for ln in r.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    st, values = d["get"]
    assert st == 3 and values[1] == "nan" and values[0] == "0.0" and values[2] != "unwritten", d
    assert d["int"] == [3, 0] and d["string"] == [3, ""] and d["directional"] == [3, "nan"], d
    if kind == "nat2cs":
        assert d["real_status"] == [2, "nan"] and d["status"] == [0, 0], d


# --- issue 32: the second round of strict hosts -------------------------------------------------------------
CS_KINDS = [k for k in KINDS if not k.endswith("me")]
#: the snake launched slowly at 5 deg stalls past the data's 60 deg (tests/test_fmu.py); strict refuses it
STALL = {"vx0": 0.3 * g.get_species("snake").physical_defaults().scales().velocity, "vz0": 0.0, "pitch": PITCH,
         "strict": True}
#: how a CS kind ends the strict glide that leaves the data range: FMI 2 discard with fmi2Terminated true
#: (FMI 2 section 4.2.3: the slave wants to end; false lets a strict host retry the same step for ever), FMI 3
#: error
STALL_END = {"py2": "fmi2DoStep discard, fmi2Terminated", "nat2cs": "fmi2DoStep discard, fmi2Terminated",
             "py3cs": "fmi3DoStep status 3", "nat3cs": "fmi3DoStep status 3"}


def _kind_fmu(fmus, kind):
    where = KINDS[kind]
    if where not in fmus:
        pytest.skip("no C compiler (apt-get install gcc)")
    return fmus[where]


@pytest.mark.parametrize("kind", CS_KINDS)
def test_strict_and_out_of_range_ends_the_run(fmus, kind):
    """Issue 32, a hang: the step that would leave the data range is refused, and the host is told to stop."""
    r = run_master(_kind_fmu(fmus, kind), kind, STALL, stop=3.0, lenient=KNOWN_UNWRITTEN.get(kind, ()))
    assert "error" not in r, r["error"]
    assert r["violations"] == [], r["violations"]
    assert r["ended"] == STALL_END[kind]
    assert any("edge of the data range" in m for m in r["errors"]), r["errors"]
    ref = g.simulate("snake", (STALL["vx0"], 0.0), PITCH, physical=True, t_max=3.0)
    assert ref.status == "alpha_range"
    # the last row is where the refused step began: the reference leaves the range inside that step
    assert r["row_time"] < ref.t[-1] <= r["row_time"] + 0.01 + 1e-12
    assert r["outputs"]["in_range"] is True


#: a saved state's time, inside the glide that lands at 1.24 s
PAUSE = 1.0


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.slow
def test_a_state_file_resumes_in_a_new_instance(fmus, kind):
    """Issue 32: the state saved at t = 1 s, serialized, deserialized and set in a new instance right after
    instantiation (how a simulator resumes from a state file) runs on as the uninterrupted glide, to 1e-12."""
    fmu = _kind_fmu(fmus, kind)
    r = run_master(fmu, kind, SCENARIOS["landing"], lenient=KNOWN_UNWRITTEN.get(kind, ()), resume_at=PAUSE)
    assert "error" not in r, (r["error"], r["errors"])
    assert r["paused"]["t"] == pytest.approx(PAUSE, abs=1e-12) and r["paused"]["ended"] == "stop time"
    assert r["violations"] == [] and r["errors"] == [], (r["violations"], r["errors"])
    whole = result(fmus, kind, "landing")
    assert r["ended"] == whole["ended"] == LANDING_END[kind]
    assert _rel(r["state"], whole["state"]) < 1e-12, (r["state"], whole["state"])
    assert r["outputs"]["landed"] is True
    assert r["outputs"]["landing_time"] == pytest.approx(whole["outputs"]["landing_time"], abs=1e-12)


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.slow
def test_rollback_leaves_no_trace(fmus, kind):
    """Issue 32: save the FMU state at t = 0.5 s, step on (5 communication steps; 50 integrator steps in model
    exchange), restore it and run to the end: the glide that lands equals the one without the rollback."""
    fmu = _kind_fmu(fmus, kind)
    r = run_master(fmu, kind, SCENARIOS["landing"], lenient=KNOWN_UNWRITTEN.get(kind, ()), rollback_at=0.5)
    assert "error" not in r, (r["error"], r["errors"])
    assert r["violations"] == [] and r["errors"] == [], (r["violations"], r["errors"])
    rb = r["rollback"]
    assert rb["at"] == pytest.approx(0.5, abs=1e-12) and rb["went_to"] > rb["at"], rb
    ref = g.simulate("snake", (LAUNCH["vx0"], LAUNCH["vz0"]), PITCH, physical=True, height=HEIGHT, t_max=0.5)
    assert _rel(rb["restored"], [ref.x[-1], ref.z[-1], ref.vx[-1], ref.vz[-1]]) < TOL  # the state at 0.5 s
    whole = result(fmus, kind, "landing")
    assert r["ended"] == whole["ended"]
    assert _rel(r["state"], whole["state"]) < 1e-12, (r["state"], whole["state"])
    assert r["outputs"]["landing_time"] == pytest.approx(whole["outputs"]["landing_time"], abs=1e-12)


@pytest.mark.parametrize("kind", CS_KINDS)
@pytest.mark.parametrize("h", [1e300, 2e4])
def test_a_step_beyond_the_bound_is_refused_at_once(fmus, kind, h):
    """Issue 30: doStep with h = 1e300 never returned; every CS kind refuses a step beyond the stated bound
    (glidecore.runtime.core.MAX_STEP = 1e4 in the FMU's time unit) with FMI 2 discard and fmi2Terminated true
    (pythonfmu can answer nothing else), FMI 3 error, and a logged reason."""
    from glidecore.runtime.core import MAX_STEP

    assert h > MAX_STEP == 1e4
    r = run_master(_kind_fmu(fmus, kind), kind, LAUNCH, stop=1.0, timeout=120, big_step=h)
    assert "error" not in r, r["error"]
    b = r["big_step"]
    if KINDS[kind][1] == 2:
        assert b["status"] == 2 and b["terminated_status"] == 0 and b["terminated"] == 1, b
    else:
        assert b["status"] == 3, b
    assert any("at most 10000" in m for m in r["errors"]), r["errors"]


ZERO_GUID = "{00000000-0000-0000-0000-000000000000}"


@pytest.mark.parametrize("kind", list(KINDS))
def test_a_wrong_token_is_refused(fmus, kind, request):
    """FMI: an FMU instantiated with a GUID / instantiationToken that is not its own returns NULL."""
    fmu = _kind_fmu(fmus, kind)
    from glidecore.fmu import shim

    if KINDS[kind][0] == "py" and not shim.available():  # strict: fails when the check is there after all
        request.node.add_marker(pytest.mark.xfail(strict=True, reason=(
            "pythonfmu 0.7 / pythonfmu3 0.3.4 never pass the token to the Python slave (their "
            "CppfmuInstantiateSlave ignores it); the C shim in front of their binary checks it, and it needs "
            "Linux x86-64 and a C compiler: see glidecore/fmu/shim.py")))
    r = run_master(fmu, kind, {}, token=ZERO_GUID)
    assert r["instantiated"] is False, r
    ok = run_master(fmu, kind, {}, token=_model_token(fmu))
    assert ok["instantiated"] is True, ok


def _model_token(fmu) -> str:
    from fmpy import read_model_description

    return read_model_description(str(fmu)).guid


PY_ERRORS = r'''
import json, sys
from ctypes import c_double, c_uint
sys.path.insert(0, sys.argv[3])
from strict_master import REAL_SENTINEL, StrictMaster, _is_real_sentinel
from glidecore.fmu.process_exit import exit_process

m = StrictMaster(sys.argv[1], sys.argv[2])
m.initialize({"vx0": 4.0, "vz0": -1.0}, 1.0)
v = m.fmi
get = "fmi2GetReal" if v == 2 else "fmi3GetFloat64"
setr = "fmi2SetReal" if v == 2 else "fmi3SetFloat64"
def get3(vrs):
    buf = (c_double * 3)(REAL_SENTINEL, REAL_SENTINEL, REAL_SENTINEL)
    ids = (c_uint * 3)(*vrs)
    st = m.call(get, ids, 3, buf) if v == 2 else m.call(get, ids, 3, buf, 3)
    return [st, [("unwritten" if _is_real_sentinel(x) else repr(x)) for x in buf]]
out = {"bad_get": get3([m.vr["x"], 999, m.vr["z"]]), "good_get": get3([m.vr["x"], m.vr["vx"], m.vr["z"]])}
one, val = (c_uint * 1)(999), (c_double * 1)(1.0)
out["bad_set"] = m.call(setr, one, 1, val) if v == 2 else m.call(setr, one, 1, val, 1)
known = (c_uint * 1)(m.vr["pitch"])
out["good_set"] = m.call(setr, known, 1, val) if v == 2 else m.call(setr, known, 1, val, 1)
out["errors"] = [msg for s, msg in m.log if s >= 3]
m.finish()
print("RESULT " + json.dumps(out), flush=True)
exit_process(0)
'''


@pytest.mark.parametrize("kind", ["py2", "py3cs", "py3me"])
def test_python_fmus_answer_error_for_an_unknown_value_reference(fmus, kind):
    """Issue 30: pythonfmu's getters and setters return OK whatever the slave does (or fatal on a Python
    exception, after which freeing the instance crashes the host); the shim in front of its binary turns the
    slave's refusal into fmiError. The known values are still written, the next valid call is OK, and the
    instance frees cleanly (the child exits 0)."""
    from glidecore.fmu import shim

    if not shim.available():
        pytest.skip("the shim needs Linux x86-64 and a C compiler")
    r = subprocess.run([sys.executable, "-c", PY_ERRORS, str(_kind_fmu(fmus, kind)), kind, str(MASTER.parent)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (r.stdout[-2000:], r.stderr[-2000:])
    d = json.loads(next(ln for ln in r.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    st, values = d["bad_get"]
    assert st == 3 and values[0] == "0.0" and values[1] == "nan" and values[2] == "0.0", d
    assert d["good_get"][0] == 0 and "nan" not in d["good_get"][1], d
    assert d["bad_set"] == 3 and d["good_set"] == 0, d
    assert any("value reference 999" in m for m in d["errors"]), d["errors"]


EXIT_RUN = r'''
import sys
from fmpy import simulate_fmu
simulate_fmu(sys.argv[1], stop_time=0.1, output_interval=0.01)
'''


@pytest.mark.slow
@pytest.mark.parametrize("v", [2, 3])
def test_the_shim_runs_pythonfmus_finalizer_before_the_static_destructors(fmus, v):
    """pythonfmu's ELF destructor writes into its freed static state at exit (glidecore/fmu/process_exit.py);
    the shim runs it from an atexit handler first. valgrind sees no access of finalizePythonInterpreter to
    freed memory in a process that exits normally after running the Python FMU (it did before the shim)."""
    from glidecore.fmu import shim

    if shutil.which("valgrind") is None or not shim.available():
        pytest.skip("needs valgrind (apt-get install valgrind) and the shim (Linux x86-64, a C compiler)")
    r = subprocess.run(["valgrind", "--error-limit=no", sys.executable, "-c", EXIT_RUN, str(fmus["py", v])],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "ERROR SUMMARY" in r.stderr
    assert "finalizePythonInterpreter" not in r.stderr, r.stderr[-3000:]
