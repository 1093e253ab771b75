"""A strict FMI master of glide's own, for tests/test_strict_master.py (run as a child process).

    python tests/strict_master.py '{"fmu": PATH, "kind": "py2|py3cs|py3me|nat2cs|nat2me|nat3cs|nat3me",
                                     "start": {...}, "stop": 2.0}'

It drives one FMU on fmpy's low-level API (``fmpy.fmi2.FMU2Slave`` / ``FMU2Model``, ``fmpy.fmi3.FMU3Slave`` /
``FMU3Model``: fmpy loads the binary and instantiates; every other call is the raw FMI function with ctypes
output arguments made here) and is strict in two ways:

* **every output argument is pre-set to a wrong value** before each call: Booleans to the byte 42 (neither
  false nor the true an FMU writes), Float64 / Real to a NaN with the payload ``0x7FF8DEADBEEF0042`` (no
  arithmetic makes it), sizes and statuses to 42, FMU-state pointers to NULL (the standard gives a non-NULL
  one a meaning). After an OK call each one must have been overwritten; one that was not is counted under
  ``"<function>.<argument>"`` in ``unwritten``. An unwritten Boolean reads as C reads it: 42 is true.
* **the call sequence is the standard's, literally**: in Event Mode, ``fmi3UpdateDiscreteStates`` /
  ``fmi2NewDiscreteStates`` again and again until ``discreteStatesNeedUpdate`` / ``newDiscreteStatesNeeded``
  is false (at most :data:`MAX_ITERATIONS`, so that a regression fails quickly instead of hanging); in
  co-simulation ``earlyReturn`` true without ``earlyReturnAllowed`` ends the run with an error (as the
  standard's reference simulator fmusim does), and ``eventHandlingNeeded`` true without ``eventModeUsed`` is
  a violation. ``"lenient": ["fmi3DoStep.earlyReturn", ...]`` reads the named outputs as false when they
  were left unwritten (they are counted all the same), to check the rest of a run of an FMU whose
  framework is known not to write them.

Model exchange is integrated by the master: classical Runge-Kutta 4 with a fixed step ``h`` (default 1e-3 s),
states and time set before every derivative evaluation, ``completedIntegratorStep`` after each accepted step,
state events located by bisection on the step (to 1e-13 s) from the sign changes of the event indicators.

Like a host writing its result file, the master records a row (every output, read back) after every
co-simulation step that returned OK, after every completed integrator step and after every handled event;
terminateSimulation from ``CompletedIntegratorStep`` ends the run before that step's row. The end state
reported is the last row's. fmi2Discard must come with ``fmi2Terminated`` true (else a violation: a host
would retry the step for ever); fmi2Error / fmi3Error end the run. :func:`main` also saves and restores
states (``rollback_at``), resumes from a serialized state in a new instance (``resume_at``), takes one huge
step (``big_step``) and instantiates with a given token (``token``).

The last line printed is ``RESULT {json}``: end time and state, the event-iteration count of every event,
unwritten outputs, violations, notes and how the run ended.
"""

from __future__ import annotations

import ctypes
import json
import math
import struct
import sys
import time as _clock
from ctypes import POINTER, byref, c_bool, c_double, c_int, c_size_t, c_uint, c_uint8, c_void_p

MAX_ITERATIONS = 100
BOOL_SENTINEL = 42
_NAN_BITS = 0x7FF8DEADBEEF0042
REAL_SENTINEL = struct.unpack("<d", struct.pack("<Q", _NAN_BITS))[0]
SIZE_SENTINEL = 42
STATES = ("x", "z", "vx", "vz")


def _is_real_sentinel(x: float) -> bool:
    return struct.pack("<d", x) == struct.pack("<Q", _NAN_BITS)


class StrictMaster:
    """One FMU instance, every call recorded (see the module docstring)."""

    def __init__(self, path: str, kind: str, h: float = 1e-3, lenient=(), token: str | None = None):
        from fmpy import extract, read_model_description

        self.kind, self.h = kind, h
        #: the GUID / instantiationToken passed to instantiate (None: the model description's)
        self.token = token
        #: outputs known to be left unwritten (counted all the same), read as false instead of as C reads 42
        self.lenient = set(lenient)
        self.fmi = 2 if kind in ("py2", "nat2cs", "nat2me") else 3
        self.me = kind.endswith("me")
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.unwritten: dict[str, int] = {}
        self.violations: list[str] = []
        self.notes: list[str] = []
        self.iterations: list[int] = []  # event-iteration count of each event
        self.calls: dict[str, int] = {}
        self.log: list[tuple[int, str]] = []
        self.ended = ""
        self.t = 0.0
        #: the last row the master recorded (:meth:`record`): what a host's result file ends with
        self.row: dict | None = None
        #: (time, state) at the point of a rollback (``rollback_at``), and how the rollback went
        self.rollback: dict = {}
        self._load()

    # --- loading ---------------------------------------------------------------------------------------
    def _load(self):
        if self.fmi == 2:
            import fmpy.fmi2 as f2

            info = self.md.modelExchange if self.me else self.md.coSimulation
            cls = f2.FMU2Model if self.me else f2.FMU2Slave
            guid = self.md.guid if self.token is None else self.token
            self.fmu = cls(guid=guid, unzipDirectory=self.dir, instanceName="strict", modelIdentifier=info.modelIdentifier)
            cb = f2.fmi2CallbackFunctions()
            cb.logger = f2.fmi2CallbackLoggerTYPE(lambda env, n, s, c, m: self.log.append((s, m.decode())))
            cb.allocateMemory = f2.defaultCallbacks.allocateMemory
            cb.freeMemory = f2.defaultCallbacks.freeMemory
            self._cb = cb
            self.fmu.instantiate(callbacks=cb, loggingOn=True)
        else:
            import fmpy.fmi3 as f3

            info = self.md.modelExchange if self.me else self.md.coSimulation
            cls = f3.FMU3Model if self.me else f3.FMU3Slave
            guid = self.md.guid if self.token is None else self.token
            self.fmu = cls(guid=guid, unzipDirectory=self.dir, instanceName="strict", modelIdentifier=info.modelIdentifier)
            logger = lambda env, s, c, m: self.log.append((s, m.decode()))  # noqa: E731
            if self.me:
                self.fmu.instantiate(loggingOn=True, logMessage=logger)
            else:  # no event mode, no early return: the simplest contract, and the one checked here
                self.fmu.instantiate(loggingOn=True, logMessage=logger, eventModeUsed=False, earlyReturnAllowed=False)
        self.c = self.fmu.component

    # --- raw calls -------------------------------------------------------------------------------------
    def call(self, name: str, *args) -> int:
        """The FMI function ``name`` of the binary (fmpy's argument types), its status; never raises."""
        self.calls[name] = self.calls.get(name, 0) + 1
        return int(self.fmu._functions[name](self.c, *args))

    def _bools(self, n: int = 1):
        """``n`` Booleans pre-set to 42: (storage, pointer of the FMI's Boolean type)."""
        if self.fmi == 2:
            buf = (c_int * n)(*([BOOL_SENTINEL] * n))
            return buf, buf
        buf = (c_uint8 * n)(*([BOOL_SENTINEL] * n))
        return buf, ctypes.cast(buf, POINTER(c_bool))

    def _reals(self, n: int):
        buf = (c_double * n)(*([REAL_SENTINEL] * n))
        return buf

    def _check_bools(self, where: str, buf, names=None) -> list[bool]:
        out = []
        for i, raw in enumerate(buf):
            label = f"{where}.{names[i] if names else i}"
            if raw == BOOL_SENTINEL:
                self.unwritten[label] = self.unwritten.get(label, 0) + 1
                if label in self.lenient:
                    out.append(False)
                    continue
            elif raw not in (0, 1):
                self.violations.append(f"{label} = {raw} (neither false nor true)")
            out.append(raw != 0)  # as C reads it: 42 is true
        return out

    def _check_reals(self, where: str, buf, names=None) -> list[float]:
        out = []
        for i, x in enumerate(buf):
            if _is_real_sentinel(x):
                label = f"{where}.{names[i] if names else i}"
                self.unwritten[label] = self.unwritten.get(label, 0) + 1
            out.append(x)
        return out

    def _check_size(self, where: str, value: int) -> int:
        if value == SIZE_SENTINEL:
            self.unwritten[where] = self.unwritten.get(where, 0) + 1
        return value

    # --- values ------------------------------------------------------------------------------------------
    def set_values(self, values: dict) -> None:
        for name, value in values.items():
            vr = (c_uint * 1)(self.vr[name])
            if self.types[name] == "Boolean":
                if self.fmi == 2:
                    st = self.call("fmi2SetBoolean", vr, 1, (c_int * 1)(int(bool(value))))
                else:
                    st = self.call("fmi3SetBoolean", vr, 1, (c_bool * 1)(bool(value)), 1)
            elif self.fmi == 2:
                st = self.call("fmi2SetReal", vr, 1, (c_double * 1)(float(value)))
            else:
                st = self.call("fmi3SetFloat64", vr, 1, (c_double * 1)(float(value)), 1)
            if st != 0:
                raise RuntimeError(f"setting {name} = {value!r}: status {st}")

    def get_reals(self, names) -> list[float]:
        n = len(names)
        vrs = (c_uint * n)(*[self.vr[k] for k in names])
        buf = self._reals(n)
        fn = "fmi2GetReal" if self.fmi == 2 else "fmi3GetFloat64"
        st = self.call(fn, vrs, n, buf) if self.fmi == 2 else self.call(fn, vrs, n, buf, n)
        if st != 0:
            raise RuntimeError(f"{fn}: status {st}")
        return self._check_reals(fn, buf, names)

    def get_bools(self, names) -> list[bool]:
        n = len(names)
        vrs = (c_uint * n)(*[self.vr[k] for k in names])
        store, ptr = self._bools(n)
        fn = "fmi2GetBoolean" if self.fmi == 2 else "fmi3GetBoolean"
        st = self.call(fn, vrs, n, ptr) if self.fmi == 2 else self.call(fn, vrs, n, ptr, n)
        if st != 0:
            raise RuntimeError(f"{fn}: status {st}")
        return self._check_bools(fn, store, names)

    def snapshot(self) -> dict:
        """Every Real/Float64 and Boolean output read back (each pre-set wrong)."""
        reals = [v.name for v in self.md.modelVariables
                 if v.type in ("Real", "Float64") and v.causality in ("output", "parameter", "input")]
        bools = [v.name for v in self.md.modelVariables if v.type == "Boolean"]
        out = dict(zip(reals, self.get_reals(reals)))
        out.update(zip(bools, self.get_bools(bools)))
        return out

    # --- the FMU state: get, size, serialize, deserialize, free (outputs pre-set) -------------------------
    def state_round_trip(self) -> None:
        v = "2" if self.fmi == 2 else "3"
        suffix = "state" if self.fmi == 2 else "State"
        state = c_void_p(None)  # NULL: a non-NULL pointer would mean "overwrite this state"
        if self.call(f"fmi{v}GetFMU{suffix}", byref(state)) != 0 or not state.value:
            self.violations.append(f"fmi{v}GetFMU{suffix} gave no state")
            return
        size = c_size_t(SIZE_SENTINEL)
        self.call(f"fmi{v}SerializedFMU{suffix}Size", state, byref(size))
        n = self._check_size(f"fmi{v}SerializedFMU{suffix}Size.size", size.value)
        blob = (ctypes.c_char if self.fmi == 2 else c_uint8) * n  # fmi2Byte is char, fmi3Byte uint8_t
        blob = blob()
        if self.call(f"fmi{v}SerializeFMU{suffix}", state, blob, n) != 0:
            self.violations.append(f"fmi{v}SerializeFMU{suffix} failed")
        back = c_void_p(None)
        name = "fmi2DeSerializeFMUstate" if self.fmi == 2 else "fmi3DeserializeFMUState"
        if self.call(name, blob, n, byref(back)) != 0 or not back.value:
            self.violations.append(f"{name} gave no state")
        else:
            self.call(f"fmi{v}SetFMU{suffix}", back)
            self.call(f"fmi{v}FreeFMU{suffix}", byref(back))
        self.call(f"fmi{v}FreeFMU{suffix}", byref(state))

    def get_state(self) -> c_void_p:
        """A new FMU state of the instance (fmi2GetFMUstate / fmi3GetFMUState with a NULL pointer)."""
        v, suffix = ("2", "state") if self.fmi == 2 else ("3", "State")
        state = c_void_p(None)
        st = self.call(f"fmi{v}GetFMU{suffix}", byref(state))
        if st != 0 or not state.value:
            raise RuntimeError(f"fmi{v}GetFMU{suffix}: status {st}; log: {self.log[-3:]}")
        return state

    def set_state(self, state: c_void_p) -> None:
        v, suffix = ("2", "state") if self.fmi == 2 else ("3", "State")
        self._ok(f"fmi{v}SetFMU{suffix}", state)

    def free_state(self, state: c_void_p) -> None:
        v, suffix = ("2", "state") if self.fmi == 2 else ("3", "State")
        self._ok(f"fmi{v}FreeFMU{suffix}", byref(state))

    def serialize(self, state: c_void_p) -> bytes:
        """The serialized bytes of ``state`` (a state file's content)."""
        v, suffix = ("2", "state") if self.fmi == 2 else ("3", "State")
        size = c_size_t(SIZE_SENTINEL)
        self._ok(f"fmi{v}SerializedFMU{suffix}Size", state, byref(size))
        n = self._check_size(f"fmi{v}SerializedFMU{suffix}Size.size", size.value)
        blob = ((ctypes.c_char if self.fmi == 2 else c_uint8) * n)()
        self._ok(f"fmi{v}SerializeFMU{suffix}", state, blob, n)
        return bytes(blob)

    def deserialize(self, data: bytes) -> c_void_p:
        n = len(data)
        blob = ((ctypes.c_char if self.fmi == 2 else c_uint8) * n).from_buffer_copy(data)
        back = c_void_p(None)
        name = "fmi2DeSerializeFMUstate" if self.fmi == 2 else "fmi3DeserializeFMUState"
        self._ok(name, blob, n, byref(back))
        if not back.value:
            raise RuntimeError(f"{name} gave no state")
        return back

    def record(self) -> None:
        """Record a row, as a host writes its result file: every output, read back (pre-set wrong)."""
        self.row = dict(self.snapshot(), time=self.t)

    # --- initialization ----------------------------------------------------------------------------------
    def initialize(self, start: dict, stop: float) -> None:
        if self.fmi == 2:
            self._ok("fmi2SetupExperiment", False, 0.0, 0.0, True, stop)
            self._ok("fmi2EnterInitializationMode")
            self.set_values(start)
            self._ok("fmi2ExitInitializationMode")
        else:
            self._ok("fmi3EnterInitializationMode", False, 0.0, 0.0, True, stop)
            self.set_values(start)
            self._ok("fmi3ExitInitializationMode")

    def _ok(self, name, *args):
        st = self.call(name, *args)
        if st != 0:
            raise RuntimeError(f"{name}: status {st}; log: {self.log[-3:]}")

    # --- event mode: the literal event iteration -----------------------------------------------------------
    def event_iteration(self) -> bool:
        """Iterate until the FMU needs no update; True when the FMU asks to terminate."""
        for n in range(1, MAX_ITERATIONS + 1):
            if self.fmi == 2:
                import fmpy.fmi2 as f2

                info = f2.fmi2EventInfo(BOOL_SENTINEL, BOOL_SENTINEL, BOOL_SENTINEL, BOOL_SENTINEL, BOOL_SENTINEL,
                                        REAL_SENTINEL)
                self._ok("fmi2NewDiscreteStates", byref(info))
                names = ("newDiscreteStatesNeeded", "terminateSimulation", "nominalsOfContinuousStatesChanged",
                         "valuesOfContinuousStatesChanged", "nextEventTimeDefined")
                need, terminate, _nominals, values_changed, time_defined = self._check_bools(
                    "fmi2NewDiscreteStates", [getattr(info, k) for k in names], names)
                next_time = info.nextEventTime
                fn = "fmi2NewDiscreteStates"
            else:
                store, ptr = self._bools(5)
                next_time_buf = self._reals(1)
                p = [ctypes.cast(ctypes.byref(store, i), POINTER(c_bool)) for i in range(5)]
                self._ok("fmi3UpdateDiscreteStates", p[0], p[1], p[2], p[3], p[4], next_time_buf)
                names = ("discreteStatesNeedUpdate", "terminateSimulation", "nominalsOfContinuousStatesChanged",
                         "valuesOfContinuousStatesChanged", "nextEventTimeDefined")
                need, terminate, _nominals, values_changed, time_defined = self._check_bools(
                    "fmi3UpdateDiscreteStates", store, names)
                next_time = next_time_buf[0]
                fn = "fmi3UpdateDiscreteStates"
            if time_defined:  # nextEventTime means something only then
                self._check_reals(fn, [next_time], ["nextEventTime"])
                self.notes.append(f"{fn}: time event at {next_time!r} (glide has none)")
            elif not _is_real_sentinel(next_time):
                pass  # written although meaningless: fine
            if terminate:
                self.iterations.append(n)
                return True
            if values_changed:
                self.notes.append(f"{fn}: valuesOfContinuousStatesChanged")
            if not need:
                self.iterations.append(n)
                return False
        self.iterations.append(MAX_ITERATIONS)
        self.violations.append(f"event iteration did not converge in {MAX_ITERATIONS} calls")
        return True

    # --- co-simulation ---------------------------------------------------------------------------------------
    def run_cs(self, stop: float, step: float, start: float = 0.0, rollback_at=None, rollback_steps: int = 5) -> None:
        """Steps of ``step`` from ``start`` to ``stop``. With ``rollback_at``: save the FMU state there, take
        ``rollback_steps`` steps, restore it and go on from there (the result must not show it)."""
        n_steps = int(round(stop / step))
        i = int(round(start / step))
        saved = None
        while i < n_steps:
            if rollback_at is not None and not self.rollback and i * step >= rollback_at - 1e-12:
                saved = (i, self.get_state())
                self.rollback = {"at": i * step}
            elif saved is not None and i == saved[0] + rollback_steps:
                self.set_state(saved[1])
                self.free_state(saved[1])
                self.rollback["went_to"] = i * step
                i, saved = saved[0], None
                self.t = i * step
                self.rollback["restored"] = self.get_reals(STATES)
                continue
            if not self._cs_step(i * step, step):
                return
            i += 1
        self.ended = "stop time"

    def _cs_step(self, t: float, h: float) -> bool:
        """One doStep from ``t`` by ``h`` with the standard's reading of its outcome; False ends the run."""
        if self.fmi == 2:
            st = self.call("fmi2DoStep", t, h, True)
            last = c_double(REAL_SENTINEL)
            if self.call("fmi2GetRealStatus", 2, byref(last)) == 0:  # fmi2LastSuccessfulTime
                self._check_reals("fmi2GetRealStatus.fmi2LastSuccessfulTime", [last.value], [""])
                if st == 0 and last.value != t + h and not _is_real_sentinel(last.value):
                    self.violations.append(f"fmi2LastSuccessfulTime {last.value!r} after a step to {t + h!r}")
            if st == 0:
                self.t = t + h
                self.record()
                return True
            if st == 2:  # discard: does the slave want to terminate?
                term = c_int(BOOL_SENTINEL)
                bst = self.call("fmi2GetBooleanStatus", 3, byref(term))  # fmi2Terminated
                if bst == 0:
                    if self._check_bools("fmi2GetBooleanStatus.fmi2Terminated", [term.value], [""])[0]:
                        self.ended = "fmi2DoStep discard, fmi2Terminated"
                        return False
                    self.violations.append("fmi2DoStep discarded, and the slave does not want to terminate")
                else:
                    self.notes.append(f"fmi2GetBooleanStatus(fmi2Terminated) returned status {bst}: the "
                                      "slave cannot say why it discarded; the run ends")
                self.ended = "fmi2DoStep discard"
                return False
            self.ended = f"fmi2DoStep status {st}"
            if st != 3:  # fmi2Error ends the run; warning (1), fatal (4) or pending (5) are not glide's answers
                self.violations.append(self.ended)
            return False
        store, _ = self._bools(3)
        last = self._reals(1)
        p = [ctypes.cast(ctypes.byref(store, k), POINTER(c_bool)) for k in range(3)]
        st = self.call("fmi3DoStep", t, h, True, p[0], p[1], p[2], last)
        event, terminate, early = self._check_bools("fmi3DoStep", store,
                                                    ("eventHandlingNeeded", "terminateSimulation", "earlyReturn"))
        (last_t,) = self._check_reals("fmi3DoStep", last, ["lastSuccessfulTime"])
        if st != 0:
            self.ended = f"fmi3DoStep status {st}"
            if st != 3:  # fmi3Error ends the run (a refused step); anything else is not glide's answer
                self.violations.append(self.ended)
            return False
        if event:
            self.violations.append("fmi3DoStep: eventHandlingNeeded true although eventModeUsed is false")
        if early:
            # as fmusim: "The FMU returned early from fmi3DoStep() but early return is not allowed."
            self.violations.append("fmi3DoStep: earlyReturn true although earlyReturnAllowed is false")
            self.ended = "fmi3DoStep returned early without earlyReturnAllowed"
            return False
        if last_t != t + h and not _is_real_sentinel(last_t):
            self.violations.append(f"fmi3DoStep: lastSuccessfulTime {last_t!r} after a step to {t + h!r}")
        self.t = t + h
        self.record()
        if terminate:
            self.ended = "fmi3DoStep terminateSimulation"
            return False
        return True

    # --- model exchange ------------------------------------------------------------------------------------
    def _set_time_states(self, t: float, x) -> None:
        v = self.fmi
        self._ok(f"fmi{v}SetTime", t)
        self._ok(f"fmi{v}SetContinuousStates", (c_double * self.nx)(*x), self.nx)

    def _derivatives(self, t: float, x) -> list[float]:
        self._set_time_states(t, x)
        buf = self._reals(self.nx)
        name = "fmi2GetDerivatives" if self.fmi == 2 else "fmi3GetContinuousStateDerivatives"
        self._ok(name, buf, self.nx)
        return self._check_reals(name, buf)

    def _indicators(self) -> list[float]:
        buf = self._reals(self.nz)
        name = f"fmi{self.fmi}GetEventIndicators"
        self._ok(name, buf, self.nz)
        return self._check_reals(name, buf)

    def _states(self) -> list[float]:
        buf = self._reals(self.nx)
        name = f"fmi{self.fmi}GetContinuousStates"
        self._ok(name, buf, self.nx)
        return self._check_reals(name, buf)

    def _rk4(self, t: float, x, h: float) -> list[float]:
        k1 = self._derivatives(t, x)
        k2 = self._derivatives(t + h / 2, [a + h / 2 * b for a, b in zip(x, k1)])
        k3 = self._derivatives(t + h / 2, [a + h / 2 * b for a, b in zip(x, k2)])
        k4 = self._derivatives(t + h, [a + h * b for a, b in zip(x, k3)])
        return [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]

    def _completed(self) -> tuple[bool, bool]:
        store, ptr = self._bools(2)
        p = [ctypes.cast(ctypes.byref(store, k), POINTER(c_bool)) for k in range(2)] if self.fmi == 3 else None
        if self.fmi == 2:
            a, b = c_int(BOOL_SENTINEL), c_int(BOOL_SENTINEL)
            self._ok("fmi2CompletedIntegratorStep", True, byref(a), byref(b))
            return tuple(self._check_bools("fmi2CompletedIntegratorStep", [a.value, b.value],
                                           ("enterEventMode", "terminateSimulation")))
        self._ok("fmi3CompletedIntegratorStep", True, p[0], p[1])
        return tuple(self._check_bools("fmi3CompletedIntegratorStep", store, ("enterEventMode", "terminateSimulation")))

    def _enter_event_mode(self) -> bool:
        self._ok(f"fmi{self.fmi}EnterEventMode")
        if self.event_iteration():
            return True
        self._ok(f"fmi{self.fmi}EnterContinuousTimeMode")
        return False

    def _me_sizes(self) -> None:
        if self.fmi == 2:
            self.nx, self.nz = 4, self.md.numberOfEventIndicators
        else:
            n = c_size_t(SIZE_SENTINEL)
            self._ok("fmi3GetNumberOfContinuousStates", byref(n))
            self.nx = self._check_size("fmi3GetNumberOfContinuousStates.nContinuousStates", n.value)
            n = c_size_t(SIZE_SENTINEL)
            self._ok("fmi3GetNumberOfEventIndicators", byref(n))
            self.nz = self._check_size("fmi3GetNumberOfEventIndicators.nEventIndicators", n.value)

    def run_me(self, stop: float, start: float = 0.0, rollback_at=None, rollback_steps: int = 50,
               resumed: bool = False) -> None:
        """Integrate from ``start`` (the FMU in event mode after initialization, or, ``resumed``, in the mode of
        the FMU state just set) to ``stop``. A row is recorded after every completed integrator step and after
        every event handled, as a host writes its result: terminateSimulation from
        ``CompletedIntegratorStep`` ends the run before that step's row, from the event iteration after the
        event's row. ``rollback_at``: as :meth:`run_cs`, ``rollback_steps`` integrator steps."""
        self._me_sizes()
        if not resumed:
            if self.event_iteration():
                self.ended = "terminated at initialization"
                return
            self._ok(f"fmi{self.fmi}EnterContinuousTimeMode")
        nominal = self._reals(self.nx)
        self._ok(f"fmi{self.fmi}GetNominalsOfContinuousStates", nominal, self.nx)
        self._check_reals(f"fmi{self.fmi}GetNominalsOfContinuousStates", nominal)
        x = self._states()
        t = start
        self.t = t
        self._set_time_states(t, x)
        z = self._indicators()
        self.record()
        n_steps = int(round(stop / self.h))
        i = int(round(start / self.h))
        saved = None
        while i < n_steps:
            if rollback_at is not None and not self.rollback and t >= rollback_at - 1e-12:
                saved = (i, t, list(x), list(z), self.get_state())
                self.rollback = {"at": t}
            elif saved is not None and i == saved[0] + rollback_steps:
                self.rollback["went_to"] = t
                i, t, x, z, state = saved
                saved = None
                self.set_state(state)
                self.free_state(state)
                self.t = t
                self.rollback["restored"] = self._states()
                x = self._states()
                self._set_time_states(t, x)
                continue
            h = (i + 1) * self.h - t
            x_new = self._rk4(t, x, h)
            self._set_time_states(t + h, x_new)
            z_new = self._indicators()
            crossed = [k for k in range(self.nz) if (z[k] > 0) != (z_new[k] > 0)]
            if crossed:  # locate the first sign change on this step: bisection on the step size
                lo, hi, x_hi = 0.0, h, x_new
                while hi - lo > 1e-13:
                    mid = 0.5 * (lo + hi)
                    x_mid = self._rk4(t, x, mid)
                    self._set_time_states(t + mid, x_mid)
                    z_mid = self._indicators()
                    if any((z[k] > 0) != (z_mid[k] > 0) for k in range(self.nz)):
                        hi, x_hi = mid, x_mid
                    else:
                        lo = mid
                h, x_new = hi, x_hi
                self._set_time_states(t + h, x_new)
                z_new = self._indicators()
            t, x = t + h, x_new
            self.t = t
            enter, terminate = self._completed()
            if terminate:
                self.ended = f"fmi{self.fmi}CompletedIntegratorStep terminateSimulation"
                return
            if not (crossed or enter):
                self.record()
            else:
                stop_now = self._enter_event_mode()
                self.record()
                if stop_now:
                    self.ended = "event: terminateSimulation"
                    return
                x = self._states()
                self._set_time_states(t, x)
                z_new = self._indicators()
            z = z_new
            i += 1
        self.ended = "stop time"

    def finish(self) -> None:
        self.call(f"fmi{self.fmi}Terminate")
        self.fmu.freeInstance()


def _run(m: StrictMaster, args: dict, stop: float, start: float = 0.0, resumed: bool = False) -> None:
    if m.me:
        m.run_me(stop, start=start, rollback_at=args.get("rollback_at"), resumed=resumed)
    else:
        m.run_cs(stop, args.get("step", 0.01), start=start, rollback_at=args.get("rollback_at"))


def _big_step(m: StrictMaster, h: float) -> dict:
    """One doStep of ``h`` right after initialization: its status (and fmi2Terminated after a discard)."""
    out = {}
    if m.fmi == 2:
        out["status"] = m.call("fmi2DoStep", 0.0, h, True)
        term = c_int(BOOL_SENTINEL)
        out["terminated_status"] = m.call("fmi2GetBooleanStatus", 3, byref(term))
        out["terminated"] = term.value
    else:
        store, _ = m._bools(3)
        last = m._reals(1)
        p = [ctypes.cast(ctypes.byref(store, k), POINTER(c_bool)) for k in range(3)]
        out["status"] = m.call("fmi3DoStep", 0.0, h, True, p[0], p[1], p[2], last)
    return out


def main(argv) -> int:
    """Run one FMU as the JSON argument says (see the module docstring); print ``RESULT {json}``.

    Beyond ``fmu``, ``kind``, ``start``, ``stop`` (and ``h``, ``step``, ``lenient``):

    * ``"token": "..."``: only instantiate, with this GUID / instantiationToken; ``instantiated`` says whether
      the FMU accepted it;
    * ``"big_step": h``: one doStep of ``h`` after initialization (co-simulation); its status;
    * ``"rollback_at": t``: save the FMU state at ``t``, go on a few steps, restore it and run on;
    * ``"resume_at": t``: run to ``t``, serialize the FMU state, free the instance; then a new instance,
      right after instantiation, deserializes and sets that state and runs on to ``stop`` (a state file).
    """
    args = json.loads(argv[1])
    started = _clock.perf_counter()
    kw = dict(h=args.get("h", 1e-3), lenient=args.get("lenient", ()))
    result = {"kind": args["kind"]}
    if "token" in args:
        try:
            m = StrictMaster(args["fmu"], args["kind"], token=args["token"], **kw)
            result["instantiated"] = bool(m.c)
            m.fmu.freeInstance()
        except Exception as exc:  # noqa: BLE001 - fmpy raises when the FMU gives no instance
            result.update(instantiated=False, refusal=f"{type(exc).__name__}: {exc}")
        print("RESULT " + json.dumps(result), flush=True)
        from glidecore.fmu.process_exit import exit_process

        exit_process(0)
    m = StrictMaster(args["fmu"], args["kind"], **kw)
    masters = [m]
    try:
        m.initialize(args.get("start", {}), args["stop"])
        if "big_step" in args:
            result["big_step"] = _big_step(m, float(args["big_step"]))
            m.ended = "big step"
        elif "resume_at" in args:
            _run(m, args, args["resume_at"])
            state = m.get_state()
            data = m.serialize(state)
            m.free_state(state)
            result["paused"] = {"t": m.t, "ended": m.ended, "bytes": len(data)}
            m.finish()
            m = StrictMaster(args["fmu"], args["kind"], **kw)  # a new instance, right after instantiation
            masters.append(m)
            state = m.deserialize(data)
            m.set_state(state)
            m.free_state(state)
            m.t = args["resume_at"]
            _run(m, args, args["stop"], start=args["resume_at"], resumed=True)
        else:
            m.state_round_trip()
            _run(m, args, args["stop"])
            m.state_round_trip()
        row = m.row if m.row is not None else dict(m.snapshot(), time=m.t)
        result.update(t=m.t, state=[row[k] for k in STATES], outputs={k: v for k, v in row.items() if k != "time"},
                      row_time=row["time"], rollback=m.rollback)
        m.finish()
    except Exception as exc:  # noqa: BLE001 - reported to the test, which fails with it
        result["error"] = f"{type(exc).__name__}: {exc}"
    unwritten: dict = {}
    for x in masters:
        for k, n in x.unwritten.items():
            unwritten[k] = unwritten.get(k, 0) + n
    result.update(ended=m.ended, iterations=sum((x.iterations for x in masters), []), unwritten=unwritten,
                  violations=sum((x.violations for x in masters), []), notes=sum((x.notes for x in masters), []),
                  calls=m.calls, errors=[msg for x in masters for s, msg in x.log if s >= 3],
                  seconds=_clock.perf_counter() - started)
    print("RESULT " + json.dumps(result, allow_nan=True), flush=True)
    from glidecore.fmu.process_exit import exit_process

    exit_process(0)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
