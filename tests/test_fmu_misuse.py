"""Misusing the glide FMUs never takes the host down (issue 17): every kind (Python FMI 2 CS, Python FMI 3 CS
and ME, native FMI 2 CS, native FMI 3 CS and ME) runs every misuse in a child process on fmpy's low-level API
and must answer with an orderly status and a logged message, never a signal.

pythonfmu and pythonfmu3 return fmiOK for every get, set and FMU-state call that does not raise (a Python
exception there is fmiFatal, after which their C++ uses freed Python objects): the Python FMUs log the
error (status error in the logger callback), return NaN / change nothing, and the C shim in front of
pythonfmu's binary (glidecore/fmu/shim.py) makes the call return fmiError; the native FMUs return fmiError
with the message. doStep can say more: Python FMI 2 discard, every other kind error.
"""

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from glidecore.fmu.build import cached_fmu

KINDS = ("py2", "py3cs", "py3me", "nat2", "nat3cs", "nat3me")
CS = ("py2", "py3cs", "nat2", "nat3cs")
OK, DISCARD, ERROR = 0, 2, 3
ERR = 3  # the status of an error message in the logger callback


def _native(kind):
    return kind.startswith("nat")


def _refused(kind):
    """The status of a refused get/set/state call: fmiError; pythonfmu(3) alone can only return OK there, and
    the Python FMUs answer fmiError through the C shim in front of its binary (glidecore/fmu/shim.py: Linux
    x86-64 with a C compiler at build time)."""
    from glidecore.fmu import shim

    return ERROR if _native(kind) or shim.available() else OK


def _refused_step(kind):
    """A step the model refuses (invalid parameters): FMI 2 discard, FMI 3 error (tests/test_fmu.py)."""
    return DISCARD if kind.endswith("2") else ERROR


def _wrong_mode_step(kind):
    """doStep outside step mode: error, but pythonfmu (FMI 2) can only discard."""
    return DISCARD if kind == "py2" else ERROR


@pytest.fixture(scope="module")
def fmu_paths():
    """The snake's and the squirrel's FMUs of every kind, built once (in the session's GLIDE_CACHE)."""
    import shutil

    paths = {}
    have_cc = shutil.which("cc") is not None or shutil.which("gcc") is not None
    for sid in ("snake", "squirrel"):
        for v in (2, 3):
            paths[sid, f"py{v}"] = str(cached_fmu(sid, v))
            if have_cc:
                from glidecore.fmu.native import cached_native_fmu

                paths[sid, f"nat{v}"] = str(cached_native_fmu(sid, v))
    return paths


CHILD = textwrap.dedent(r'''
    import json, math, sys, traceback
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from glidecore.fmu.process_exit import exit_process

    args = json.loads(sys.argv[1])
    KIND = args["kind"]
    FMI = 2 if KIND.endswith("2") else 3
    ME = KIND.endswith("me")
    LAUNCH = {"vx0": 4.0, "vz0": -1.0, "pitch": 0.05}
    _dirs = {}


    def out(name, **result):
        print("RESULT " + json.dumps(dict(result, scenario=name)), flush=True)


    class Fmu:
        """One instance on fmpy's low-level API; calls return (status, result) instead of raising."""

        def __init__(self, path, name="glide"):
            self.md = read_model_description(path)
            if path not in _dirs:
                _dirs[path] = extract(path)
            self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
            self.log = []
            self.t = 0.0
            if FMI == 2:
                import fmpy.fmi2
                from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
                self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=_dirs[path], instanceName=name,
                                     modelIdentifier=self.md.coSimulation.modelIdentifier)
                cb = fmi2CallbackFunctions()
                cb.logger = fmi2CallbackLoggerTYPE(lambda env, n, s, c, m: self.log.append((s, m.decode())))
                cb.allocateMemory = fmpy.fmi2.defaultCallbacks.allocateMemory
                cb.freeMemory = fmpy.fmi2.defaultCallbacks.freeMemory
                self._cb = cb
                self.fmu.instantiate(callbacks=cb, loggingOn=True)
                self.fmu.setupExperiment(startTime=0.0)
            else:
                from fmpy.fmi3 import FMU3Model, FMU3Slave
                cls, info = (FMU3Model, self.md.modelExchange) if ME else (FMU3Slave, self.md.coSimulation)
                self.fmu = cls(guid=self.md.guid, unzipDirectory=_dirs[path], instanceName=name,
                               modelIdentifier=info.modelIdentifier)
                self.fmu.instantiate(loggingOn=True, logMessage=lambda env, s, c, m: self.log.append((s, m.decode())))

        def call(self, fn, *a):
            try:
                return 0, getattr(self.fmu, fn)(*a)
            except FMICallException as exc:
                return exc.status, None

        def errors(self, since=0):
            return [m for s, m in self.log[since:] if s == 3]

        # the calls by FMI version
        def enter(self):
            return self.call("enterInitializationMode") if FMI == 2 else self.call("enterInitializationMode", None, 0.0)

        def exit(self):
            st = self.call("exitInitializationMode")[0]
            if ME and st == 0:
                self.call("enterContinuousTimeMode")
            return st

        def init(self, values=LAUNCH):
            self.enter()
            for k, v in values.items():
                self.set(k, v)
            return self.exit()

        def get_real(self, vrs):
            return self.call("getReal" if FMI == 2 else "getFloat64", vrs)

        def set_real(self, vrs, values):
            return self.call("setReal" if FMI == 2 else "setFloat64", vrs, values)[0]

        def set(self, name, value):
            if isinstance(value, bool):
                return self.call("setBoolean", [self.vr[name]], [value])[0]
            return self.set_real([self.vr[name]], [float(value)])

        def get(self, name):
            v = next(v for v in self.md.modelVariables if v.name == name)
            st, r = self.call("getBoolean" if v.type == "Boolean" else "getReal" if FMI == 2 else "getFloat64",
                              [v.valueReference])
            if st != 0:
                return ("status", st)
            return bool(r[0]) if v.type == "Boolean" else r[0]

        def states(self):
            return [self.get(n) for n in ("x", "z", "vx", "vz")]

        def step(self, h=0.1):
            st = self.call("doStep", self.t, h)[0]
            if st == 0:
                self.t += h
            return st

        def derivatives(self):
            from ctypes import c_double
            buf = (c_double * 4)()
            st = self.call("getContinuousStateDerivatives", buf, 4)[0]
            return st, list(buf)

        def set_states(self, x):
            from ctypes import c_double
            return self.call("setContinuousStates", (c_double * len(x))(*x), len(x))[0]

        def advance(self):
            """Change the state: a step (co-simulation) or new continuous states and time (model exchange)."""
            if not ME:
                return self.step(0.1)
            x = self.states()
            self.t += 0.1
            st = self.call("setTime", self.t)[0]
            return st or self.set_states([x[0] + 0.4, x[1] - 0.1, x[2], x[3] - 0.05])

        def get_state(self):
            return self.call("getFMUstate" if FMI == 2 else "getFMUState")

        def set_state(self, state):
            return self.call("setFMUstate" if FMI == 2 else "setFMUState", state)[0]

        def serialize(self, state):
            st, blob = self.call("serializeFMUstate" if FMI == 2 else "serializeFMUState", state)
            return st, bytes(blob) if blob is not None else None

        def deserialize(self, blob):
            return self.call("deSerializeFMUstate" if FMI == 2 else "deserializeFMUState", blob)

        def close(self):
            self.call("terminate")
            self.fmu.freeInstance()


    def unknown_value_references():
        f = Fmu(args["fmu"])
        f.init()
        n0 = len(f.log)
        real = [f.get_real([999]) for _ in range(10)]
        huge = [f.get_real([2 ** 32 - 1]) for _ in range(10)]
        mixed = [f.get_real([f.vr["x"], 999, f.vr["z"]]) for _ in range(10)]
        boolean = [f.call("getBoolean", [999]) for _ in range(10)]
        wrong_type = [f.get_real([f.vr["landed"]]) for _ in range(10)]
        x0 = f.states()
        set_real = [f.set_real([999], [1.0]) for _ in range(10)]
        set_bool = [f.call("setBoolean", [999], [True])[0] for _ in range(10)]
        set_output = [f.set("x", 123.0) for _ in range(10)]
        set_fixed = [f.set("x0", 5.0) for _ in range(10)]
        errors = f.errors(n0)
        unchanged = f.states() == x0
        after = f.advance()
        alive = all(math.isfinite(v) for v in f.states())
        f.close()

        def split(results):
            return [st for st, _ in results], [r for st, r in results if st == 0]

        out("vr", real=split(real), huge=split(huge), mixed=split(mixed), boolean=split(boolean),
            wrong_type=split(wrong_type), set_real=set_real, set_bool=set_bool, set_output=set_output,
            set_fixed=set_fixed, errors=errors, unchanged=unchanged, after=after, alive=alive,
            x_vr=f.vr["x"])


    def bad_states():
        f = Fmu(args["fmu"])
        f.init()
        f.advance()
        st, state = f.get_state()
        st2, blob = f.serialize(state)
        good = f.states()
        foreign = Fmu(args["foreign"], name="foreign")
        foreign.init()
        foreign.advance()
        st3, foreign_state = foreign.get_state()
        foreign_blob = foreign.serialize(foreign_state)[1]
        altered = bytearray(blob)
        if blob[:1] == b"{":  # JSON (Python FMUs): another digit in the last number, still valid JSON
            i = max(blob.rfind(d) for d in (b"1", b"2", b"3", b"4", b"5", b"6", b"7", b"8"))
            altered[i] += 1
        else:  # native: a byte of the snapshot
            altered[-12] ^= 0x01
        blobs = {"garbage": bytes((37 * i + 11) % 256 for i in range(len(blob))), "truncated": blob[:len(blob) // 2],
                 "altered": bytes(altered), "foreign": foreign_blob, "empty": b""}
        cases = {}
        for label, data in blobs.items():
            runs = []
            for _ in range(3):
                n0 = len(f.log)
                st_d, s = f.deserialize(data)
                st_s = f.set_state(s) if st_d == 0 else None
                runs.append({"deserialize": st_d, "set": st_s, "errors": f.errors(n0), "unchanged": f.states() == good})
            cases[label] = runs
        runs = []
        for _ in range(3):  # a state of the other FMU, in memory
            n0 = len(f.log)
            runs.append({"set": f.set_state(foreign_state), "errors": f.errors(n0), "unchanged": f.states() == good})
        cases["foreign_memory"] = runs
        # the FMU's own state still works, after all that
        f.advance()
        moved = f.states() != good
        st_d, s = f.deserialize(blob)
        restored = {"status": [st, st2, st3, st_d, f.set_state(s)], "moved": moved, "equal": f.states() == good}
        foreign.close()
        f.close()
        out("state", cases=cases, restored=restored)


    def step_outside_step_mode():
        f = Fmu(args["fmu"])
        n0 = len(f.log)
        before = f.step()
        f.enter()
        for k, v in LAUNCH.items():
            f.set(k, v)
        during = f.step()
        x_init = f.states()
        exit_status = f.exit()
        first = f.step()
        x_first = f.states()
        errors = f.errors(n0)
        n1 = len(f.log)
        term = f.call("terminate")[0]
        after = [f.step() for _ in range(3)]
        x_after = f.states()
        set_after = f.set("pitch", 0.1)
        enter_after = f.enter()[0]
        errors_after = f.errors(n1)
        reset = f.call("reset")[0]
        f.t = 0.0
        again = f.init()
        revived = f.step()
        f.close()
        out("steps", before=before, during=during, x_init=x_init, exit=exit_status, first=first, x_first=x_first,
            errors=errors, terminate=term, after=after, x_after=x_after, set_after=set_after, enter_after=enter_after,
            errors_after=errors_after, reset=reset, again=again, revived=revived)


    def model_exchange_after_terminate():
        f = Fmu(args["fmu"])
        f.init()
        x = f.states()
        term = f.call("terminate")[0]
        n0 = len(f.log)
        set_states = [f.set_states([1.0, 2.0, 3.0, 4.0]) for _ in range(3)]
        set_time = [f.call("setTime", 5.0)[0] for _ in range(3)]
        set_pitch = f.set("pitch", 0.1)
        enter = f.enter()[0]
        errors = f.errors(n0)
        unchanged = f.states() == x
        derivatives = f.derivatives()[0]
        reset = f.call("reset")[0]
        again = f.init()
        st, d = f.derivatives()
        f.close()
        out("me_terminate", terminate=term, set_states=set_states, set_time=set_time, set_pitch=set_pitch,
            enter=enter, errors=errors, unchanged=unchanged, derivatives=derivatives, reset=reset, again=again,
            revived=[st, all(math.isfinite(v) for v in d)])


    NAMES = ("x", "z", "vx", "vz", "v", "gamma", "alpha", "ax", "az", "lift", "drag", "cl", "cd", "landing_time",
             "landed", "in_range", "mass", "x0", "z0", "vx0", "vz0", "pitch")


    def refused_initialization():
        res = {}
        for label, values in {"mass": {"x0": 1.5, "z0": 10.0, "vx0": 4.0, "vz0": -1.0, "pitch": 0.05, "mass": -1.0},
                              "at_rest": {"x0": 2.0, "z0": 3.0, "vx0": 0.0, "vz0": 0.0}}.items():
            f = Fmu(args["fmu"])
            f.enter()
            sets = [f.set(k, v) for k, v in values.items()]
            n0 = len(f.log)
            exit_status = f.exit()
            errors = f.errors(n0)
            got = {n: f.get(n) for n in NAMES}
            step = f.step() if not ME else None
            derivatives = f.derivatives() if ME else None
            states = got_states = None
            if ME:
                from ctypes import c_double
                buf = (c_double * 4)()
                st = f.call("getContinuousStates", buf, 4)[0]
                got_states = [st, list(buf)]
            again = {n: f.get(n) for n in NAMES}
            f.close()
            res[label] = {"sets": sets, "exit": exit_status, "errors": errors, "values": got, "step": step,
                          "derivatives": derivatives, "states": got_states, "again": again}
        out("refused_init", **res)


    scenarios = [unknown_value_references, bad_states, refused_initialization]
    scenarios += [model_exchange_after_terminate] if ME else [step_outside_step_mode]
    for scenario in scenarios:
        try:
            scenario()
        except Exception:
            out(scenario.__name__, crashed_in_python=traceback.format_exc())
    print("DONE", flush=True)
    exit_process(0)
''')

_RESULTS: dict = {}


def child(kind, fmu_paths) -> dict:
    """Run every misuse of ``kind`` in one child process (once per module): its results by scenario."""
    base = ("nat" if _native(kind) else "py") + ("2" if kind.endswith("2") else "3")
    if ("snake", base) not in fmu_paths:
        pytest.skip("no C compiler (apt-get install gcc)")
    if kind not in _RESULTS:
        arg = json.dumps({"kind": kind, "fmu": fmu_paths["snake", base], "foreign": fmu_paths["squirrel", base]})
        r = subprocess.run([sys.executable, "-c", CHILD, arg], capture_output=True, text=True, timeout=600)
        results = {}
        for line in r.stdout.splitlines():
            if line.startswith("RESULT "):
                d = json.loads(line[7:])
                results[d.pop("scenario")] = d
        _RESULTS[kind] = (r, results)
    r, results = _RESULTS[kind]
    assert r.returncode >= 0, f"{kind}: the child was killed by signal {-r.returncode}; got {sorted(results)}\n" \
                              f"{r.stderr[-3000:]}"
    assert r.returncode == 0 and r.stdout.rstrip().endswith("DONE"), (r.returncode, r.stdout[-2000:], r.stderr[-3000:])
    for name, d in results.items():
        assert "crashed_in_python" not in d, d["crashed_in_python"]
    return results


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.slow
def test_unknown_value_references_are_refused_without_a_crash(fmu_paths, kind):
    d = child(kind, fmu_paths)["vr"]
    refused = _refused(kind)
    real = "Real" if kind.endswith("2") else "Float64"
    for key in ("real", "huge", "boolean", "wrong_type", "mixed"):
        statuses, values = d[key]
        assert statuses == [refused] * 10, key
        if not _native(kind):  # NaN (false) in place of the unknown one, the others as they are
            want = {"real": [math.nan], "huge": [math.nan], "boolean": [False], "wrong_type": [math.nan]}.get(key)
            for got in values:
                if key == "mixed":
                    assert math.isfinite(got[0]) and math.isnan(got[1]) and math.isfinite(got[2])
                elif key == "boolean":
                    assert got == want
                else:
                    assert len(got) == 1 and math.isnan(got[0])
    for key in ("set_real", "set_bool", "set_output", "set_fixed"):
        assert d[key] == [refused] * 10, key
    errors = d["errors"]
    assert len(errors) == 90, errors[:5]  # one logged error per refused call
    assert errors[0].startswith(f"no {real} variable has value reference 999")
    assert f"no {real} variable has value reference 4294967295" in errors[10]
    assert sum("value reference 999" in m for m in errors) == 50
    assert any("fixed parameter" in m or "fixed parameters" in m for m in errors)
    assert d["unchanged"], "a refused set changed the state"
    assert d["after"] == OK and d["alive"]  # the instance goes on


@pytest.mark.parametrize("kind", KINDS)
def test_bad_serialized_states_are_refused_without_a_crash(fmu_paths, kind):
    d = child(kind, fmu_paths)["state"]
    why = {"garbage": ("not written by a glide native FMU" if _native(kind) else "not a glide FMU state"),
           "truncated": ("truncated" if _native(kind) else "truncated"),
           "altered": ("checksum" if _native(kind) else "signature"),
           "foreign": "another species or build",
           "empty": ("too few" if _native(kind) else "empty"),
           "foreign_memory": "another"}
    for label, runs in d["cases"].items():
        assert len(runs) == 3, label
        for run in runs:
            if label == "foreign_memory":
                assert run["set"] == _refused(kind)
            elif _native(kind):
                assert run["deserialize"] == ERROR and run["set"] is None, (label, run)
            else:  # pythonfmu: deserialize returns OK; the set is refused (logged), and nothing changes
                assert run["deserialize"] == OK and run["set"] == _refused(kind), (label, run)
            assert len(run["errors"]) == 1 and why[label] in run["errors"][0], (label, run["errors"])
            assert "refused" in run["errors"][0]
            assert run["unchanged"], label
    assert d["restored"] == {"status": [OK] * 5, "moved": True, "equal": True}


@pytest.mark.parametrize("kind", CS)
def test_do_step_only_in_step_mode(fmu_paths, kind):
    d = child(kind, fmu_paths)["steps"]
    refused = _wrong_mode_step(kind)
    assert d["before"] == refused and d["during"] == refused  # before exitInitializationMode
    assert d["x_init"] == [0.0, 0.0, 4.0, -1.0]  # the refused steps did not integrate
    assert d["exit"] == OK and d["first"] == OK and d["x_first"][0] > 0.3
    assert len(d["errors"]) == 2 and all("outside step mode" in m for m in d["errors"]), d["errors"]
    assert "initialization has not begun" in d["errors"][0] and "initialization mode" in d["errors"][1]
    # after terminate: every step and set refused, the state kept, until a reset
    assert d["terminate"] == OK and d["after"] == [refused] * 3 and d["x_after"] == d["x_first"]
    assert d["set_after"] == _refused(kind) and d["enter_after"] == _refused(kind)
    errors = d["errors_after"]
    assert len(errors) == 5 and all("terminated" in m for m in errors), errors
    assert d["reset"] == OK and d["again"] == OK and d["revived"] == OK


@pytest.mark.parametrize("kind", ("py3me", "nat3me"))
def test_model_exchange_after_terminate(fmu_paths, kind):
    d = child(kind, fmu_paths)["me_terminate"]
    refused = _refused(kind)
    assert d["terminate"] == OK
    assert d["set_states"] == [refused] * 3 and d["set_time"] == [refused] * 3
    assert d["set_pitch"] == refused and d["enter"] == refused
    assert len(d["errors"]) == 8 and all("terminated" in m for m in d["errors"]), d["errors"]
    assert d["unchanged"] and d["derivatives"] == OK  # reading stays allowed
    assert d["reset"] == OK and d["again"] == OK and d["revived"] == [OK, True]


@pytest.mark.parametrize("kind", KINDS)
def test_outputs_after_a_refused_initialization_are_the_set_values_or_nan(fmu_paths, kind):
    d = child(kind, fmu_paths)["refused_init"]
    # an impossible mass: the states are the initial values set, what depends on the parameters is NaN
    m = d["mass"]
    assert m["sets"] == [OK] * 6 and m["exit"] == OK
    assert len(m["errors"]) == 1 and "cannot initialize: parameter mass = -1" in m["errors"][0], m["errors"]
    for values in (m["values"], m["again"]):
        assert [values[k] for k in ("x", "z", "vx", "vz")] == [1.5, 10.0, 4.0, -1.0]
        assert [values[k] for k in ("x0", "z0", "vx0", "vz0", "mass", "pitch")] == [1.5, 10.0, 4.0, -1.0, -1.0, 0.05]
        assert values["v"] == pytest.approx(math.hypot(4.0, -1.0), rel=1e-15)
        assert values["gamma"] == pytest.approx(-math.atan2(-1.0, 4.0), rel=1e-15)
        for k in ("alpha", "ax", "az", "lift", "drag", "cl", "cd"):
            assert math.isnan(values[k]), k
        assert values["landing_time"] == 0.0 and values["landed"] is False and values["in_range"] is False
    if kind.endswith("me"):
        st, der = m["derivatives"]
        assert st == OK and all(math.isnan(v) for v in der)  # NaN, with the reason logged
        assert m["states"] == [OK, [1.5, 10.0, 4.0, -1.0]]
    else:
        assert m["step"] == _refused_step(kind)
    # no launch speed: refused too; the state is where it was set, at rest
    r = d["at_rest"]
    assert r["exit"] == OK and len(r["errors"]) == 1 and "launch speed" in r["errors"][0]
    assert [r["values"][k] for k in ("x", "z", "vx", "vz", "v")] == [2.0, 3.0, 0.0, 0.0, 0.0]
    if not kind.endswith("me"):
        assert r["step"] == _refused_step(kind)


def test_python_and_native_fmus_report_the_same_refused_initialization(fmu_paths):
    got = {k: child(k, fmu_paths)["refused_init"]["mass"]["values"] for k in ("py2", "py3cs", "nat2", "nat3cs")}

    def same(a, b):
        if isinstance(a, float) and isinstance(b, float):
            return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-15 * abs(b)
        return a == b

    for k, values in got.items():
        assert all(same(values[n], got["nat2"][n]) for n in values), (k, values, got["nat2"])


CONTROLLER_CHILD = textwrap.dedent(r'''
    import json, math, sys
    import fmpy.fmi2
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from glidecore.fmu.process_exit import exit_process


    class Ctl:
        def __init__(self, path, name):
            self.md = read_model_description(path)
            self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
            self.log = []
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(path), instanceName=name,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier)
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(lambda env, n, s, c, m: self.log.append((s, m.decode())))
            cb.allocateMemory = fmpy.fmi2.defaultCallbacks.allocateMemory
            cb.freeMemory = fmpy.fmi2.defaultCallbacks.freeMemory
            self._cb = cb
            self.fmu.instantiate(callbacks=cb, loggingOn=True)

        def call(self, fn, *a):
            try:
                return 0, getattr(self.fmu, fn)(*a)
            except FMICallException as exc:
                return exc.status, None

        def errors(self):
            return [m for s, m in self.log if s == 3]


    paths = json.loads(sys.argv[1])
    c = Ctl(paths["ctl"], "ctl")
    res = {"before": c.call("doStep", 0.0, 0.1)[0]}
    c.call("enterInitializationMode")
    c.call("setReal", [c.vr["gamma"]], [0.6])
    c.call("exitInitializationMode")
    res["gets"] = [c.call("getReal", [999, c.vr["pitch"]]) for _ in range(10)]
    res["sets"] = [c.call("setReal", [999], [1.0])[0] for _ in range(10)]
    res["set_output"] = c.call("setReal", [c.vr["pitch"]], [1.0])[0]
    res["booleans"] = [c.call("getBoolean", [0])[0] for _ in range(10)]
    res["step"] = c.call("doStep", 0.0, 0.1)[0]
    res["pitch"] = c.call("getReal", [c.vr["pitch"]])[1][0]
    state = c.call("getFMUstate")[1]
    blob = bytes(c.call("serializeFMUstate", state)[1])
    other = Ctl(paths["other"], "other")
    other.call("enterInitializationMode")
    other.call("exitInitializationMode")
    foreign = bytes(other.call("serializeFMUstate", other.call("getFMUstate")[1])[1])
    bad = []
    for data in (b"garbage" * 20, blob[: len(blob) // 2], foreign):
        for _ in range(3):
            st, s = c.call("deSerializeFMUstate", data)
            bad.append([st, c.call("setFMUstate", s)[0]])
    res["bad_states"] = bad
    res["pitch_after_bad"] = c.call("getReal", [c.vr["pitch"]])[1][0]
    c.call("doStep", 0.1, 0.1)
    res["restore"] = c.call("setFMUstate", c.call("deSerializeFMUstate", blob)[1])[0]
    res["pitch_restored"] = c.call("getReal", [c.vr["pitch"]])[1][0]
    c.call("terminate")
    res["after"] = c.call("doStep", 0.2, 0.1)[0]
    res["errors"] = c.errors()
    other.fmu.freeInstance()
    c.fmu.freeInstance()
    print("RESULT " + json.dumps(res), flush=True)
    exit_process(0)
''')


def test_the_controller_fmu_refuses_misuse_without_a_crash(tmp_path):
    from glidecore.fmu.controller import build_controller

    ctl = build_controller(None, tmp_path / "a", kp=-2.0, ki=-5.0, gamma_ref=0.5)
    other = build_controller(None, tmp_path / "b", kp=-1.0, ki=-5.0, gamma_ref=0.5)
    r = subprocess.run([sys.executable, "-c", CONTROLLER_CHILD, json.dumps({"ctl": str(ctl), "other": str(other)})],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode >= 0, f"killed by signal {-r.returncode}: {r.stderr[-3000:]}"
    assert r.returncode == 0, r.stderr[-3000:]
    d = json.loads(next(line[7:] for line in r.stdout.splitlines() if line.startswith("RESULT ")))
    assert d["before"] == DISCARD and d["after"] == DISCARD  # doStep outside step mode
    for st, values in d["gets"]:
        assert st == OK and math.isnan(values[0]) and values[1] == 0.0
    assert d["sets"] == [OK] * 10 and d["set_output"] == OK and d["booleans"] == [OK] * 10
    assert d["step"] == OK and d["pitch"] == pytest.approx(-2.0 * 0.1 - 5.0 * 0.1 * 0.1, rel=1e-14)
    assert d["bad_states"] == [[OK, OK]] * 9 and d["pitch_after_bad"] == d["pitch"]
    assert d["restore"] == OK and d["pitch_restored"] == d["pitch"]
    errors = d["errors"]
    assert errors[0].startswith("controller step at t = 0.0 refused: doStep outside step mode")
    assert sum("no Real variable has value reference 999" in m for m in errors) == 20
    assert sum("no Boolean variable" in m for m in errors) == 10
    assert sum(m.startswith("FMU state refused") for m in errors) == 9
    assert sum("not by this controller" in m for m in errors) == 3
    assert "terminated" in errors[-1] and len(errors) == 1 + 20 + 1 + 10 + 9 + 1


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_shim_compiles_without_a_warning(tmp_path, fmi):
    """The shim is built on the user's machine without -Werror (a new compiler's warning must not break every
    Python FMU build); here it must compile without a warning, with a hostile token escaped into C."""
    import shutil
    import subprocess

    from glidecore.fmu import shim
    from glidecore.fmu.native import fmi_headers

    if not shim.available():
        pytest.skip("no C compiler on Linux x86-64: the Python FMUs run without the shim here")
    include, _ = fmi_headers(fmi)
    header = (Path(include) / f"fmi{fmi}FunctionTypes.h").read_text(encoding="utf-8")
    src = tmp_path / "shim.c"
    src.write_text(shim.shim_source(fmi, '{"quote" \\ and */ /* ??=}', "m.pythonfmu.so", header), encoding="utf-8")
    cc = shutil.which("cc") or shutil.which("gcc")
    r = subprocess.run([cc, "-std=c99", "-O2", "-shared", "-fPIC", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter",
                        "-I", str(include), str(src), "-o", str(tmp_path / "shim.so"), "-ldl"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
