"""FMI 2.0 co-simulation PI controller of the glide angle (pythonfmu), for closed loops with a glide FMU.

``glide fmu build-controller`` writes this file into the FMU with
``GlideController`` replaced by a class name unique to the gains and glide
version. Pure Python: it needs nothing beyond pythonfmu's own copy.

At each step from t to t + h, with the glide angle ``gamma`` measured at t::

    e        = gamma - gamma_ref
    integral = integral + e h
    pitch    = pitch_trim + kp e + ki integral     (clipped to [pitch_min, pitch_max])

and ``pitch`` (rad) is the output for the next step. Conditional integration
(anti-windup): the integral keeps its value in a step whose unclipped pitch
is beyond a limit while ki e pushes it further (a host such as fmpy.ssp
feeds 0.0 to every input in the first step). The state (the integral)
is saved with the FMU state. Like the glide FMU (glidecore/runtime/slave_common.py), it never raises: a
non-finite measurement refuses the step (fmi2Discard) with a logged message;
so do fmi2DoStep before fmi2ExitInitializationMode or after fmi2Terminate.
An unknown value reference (or setting the output, or any set after
fmi2Terminate) is logged as an error: a get gives NaN there, a set changes
nothing from there on (the call returns fmi2OK: pythonfmu reports only
fatal errors there). The serialised FMU state is signed (this FMU's model
identifier, which carries the gains, its size and SHA-256): another FMU's
state, a truncated blob or garbage is refused when set, logged, and
changes nothing.
"""

import hashlib
import json
import math
import os
import re

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

_NAN = float("nan")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,127}\Z")
_STATE_FORMAT = 1


def _canonical(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode("utf-8")


def _vr_text(vr) -> str:
    return str(vr & 0xFFFFFFFF) if isinstance(vr, int) and not isinstance(vr, bool) else "(not a number)"


class GlideController(Fmi2Slave):
    author = "glide"
    description = "PI controller of the glide angle (glide), output pitch"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, "glide_controller.json"), encoding="utf-8") as fh:
            spec = json.load(fh)
        d = spec["defaults"]
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=spec["stop_time"],
                                                    step_size=spec["step_size"])
        self.gamma = d["gamma_ref"]
        self.kp, self.ki = d["kp"], d["ki"]
        self.gamma_ref, self.pitch_trim = d["gamma_ref"], d["pitch_trim"]
        self.pitch_min, self.pitch_max = d["pitch_min"], d["pitch_max"]
        self.integral = 0.0
        self.pitch = self.pitch_trim
        self._mode = "instantiated"  # then "initialization", "running", "terminated"
        self._names = {}  # value reference -> (name, settable)
        for var in spec["variables"]:
            causality = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter,
                         "output": Fmi2Causality.output}[var["causality"]]
            variability = {"continuous": Fmi2Variability.continuous, "tunable": Fmi2Variability.tunable,
                           "fixed": Fmi2Variability.fixed}[var["variability"]]
            v = Real(var["name"], causality=causality, variability=variability, description=var["description"])
            self.register_variable(v)
            self._names[v.value_reference] = (var["name"], var["causality"] != "output")

    def _error(self, message):
        try:
            self.log(str(message), Fmi2Status.error)
        except BaseException:  # noqa: BLE001 - nothing may escape to pythonfmu's C++
            pass

    # --- the FMI state machine ---------------------------------------------------------------------------
    def setup_experiment(self, *args, **kwargs):
        pass

    def enter_initialization_mode(self):
        if self._mode != "instantiated":
            self._error(f"enterInitializationMode refused: the controller is {self._mode} (reset it first)")
            return
        self._mode = "initialization"

    def exit_initialization_mode(self):
        if self._mode != "initialization":
            self._error(f"exitInitializationMode refused: the controller is {self._mode}, not in initialization")
            return
        self._mode = "running"
        try:
            self.integral = 0.0
            self.pitch = min(max(self.pitch_trim, self.pitch_min), self.pitch_max)
        except BaseException as exc:  # noqa: BLE001
            self._error(f"controller: cannot initialize: {exc!r}")

    def terminate(self):
        self._mode = "terminated"

    def do_step(self, current_time, step_size):
        try:
            if self._mode != "running":
                why = {"instantiated": "initialization has not begun", "initialization": "it is in initialization "
                       "mode (exitInitializationMode ends it)", "terminated": "it has been terminated (reset it "
                       "first)"}[self._mode]
                self._error(f"controller step at t = {current_time!r} refused: doStep outside step mode: {why}")
                return False
            e = self.gamma - self.gamma_ref
            if not (math.isfinite(e) and math.isfinite(step_size) and step_size > 0):
                self.log(f"controller step at t = {current_time:g} refused: gamma = {self.gamma!r}, "
                         f"step = {step_size!r}", Fmi2Status.error)
                return False
            integral = self.integral + e * step_size
            u = self.pitch_trim + self.kp * e + self.ki * integral
            if not ((u > self.pitch_max and self.ki * e > 0) or (u < self.pitch_min and self.ki * e < 0)):
                self.integral = integral  # conditional integration: no wind-up beyond a pitch limit
            u = self.pitch_trim + self.kp * e + self.ki * self.integral
            self.pitch = min(max(u, self.pitch_min), self.pitch_max)
            return True
        except BaseException as exc:  # noqa: BLE001
            self._error(f"controller step refused: {exc!r}")
            return False

    # --- fmi2GetXXX / fmi2SetXXX: never raise ------------------------------------------------------------
    def get_real(self, vrs):
        try:
            out, bad = [], None
            for vr in vrs:
                entry = self._names.get(vr) if isinstance(vr, int) and not isinstance(vr, bool) else None
                if entry is None:
                    bad = bad or f"no Real variable has value reference {_vr_text(vr)}"
                    out.append(_NAN)
                else:
                    out.append(float(getattr(self, entry[0])))
            if bad:
                self._error(bad)
            return out
        except BaseException as exc:  # noqa: BLE001
            self._error(f"get Real failed: {exc!r}")
            return [_NAN] * self._count(vrs)

    def set_real(self, vrs, values):
        try:
            vrs, values = list(vrs), list(values)
            if self._mode == "terminated":
                self._error("set Real refused: the controller has been terminated (reset it first)")
                return
            if len(vrs) != len(values):
                self._error(f"set Real refused: {len(vrs)} value references but {len(values)} values")
                return
            for vr, value in zip(vrs, values):
                entry = self._names.get(vr) if isinstance(vr, int) and not isinstance(vr, bool) else None
                if entry is None:
                    self._error(f"no Real variable has value reference {_vr_text(vr)}")
                    return
                if not entry[1]:
                    self._error(f"value reference {_vr_text(vr)}: {entry[0]} is an output, not settable")
                    return
                setattr(self, entry[0], value)
        except BaseException as exc:  # noqa: BLE001
            self._error(f"set Real failed: {exc!r}")

    @staticmethod
    def _count(vrs):
        try:
            return len(vrs)
        except BaseException:  # noqa: BLE001
            return 0

    def _none_of(self, vrs, label):
        try:
            first = next(iter(vrs), None)
        except BaseException:  # noqa: BLE001
            first = None
        if first is not None:
            self._error(f"no {label} variable has value reference {_vr_text(first)} (the controller has Real "
                        "variables only)")

    def get_integer(self, vrs):
        self._none_of(vrs, "Integer")
        return [0] * self._count(vrs)

    def get_boolean(self, vrs):
        self._none_of(vrs, "Boolean")
        return [False] * self._count(vrs)

    def get_string(self, vrs):
        self._none_of(vrs, "String")
        return [""] * self._count(vrs)

    def set_integer(self, vrs, values):
        self._none_of(vrs, "Integer")

    def set_boolean(self, vrs, values):
        self._none_of(vrs, "Boolean")

    def set_string(self, vrs, values):
        self._none_of(vrs, "String")

    # --- FMU state: the variables and the integral, signed when serialised ---------------------------------
    def _get_fmu_state(self):
        try:
            values = {name: float(getattr(self, name)) for name, _ in self._names.values()}
            return {"fmu": type(self).__name__, "values": values, "integral": float(self.integral)}
        except BaseException as exc:  # noqa: BLE001
            self._error(f"getFMUstate failed: {exc!r}")
            return {"glide_refused": "the state could not be taken"}

    def _set_fmu_state(self, state):
        why = None
        try:
            names = {name for name, _ in self._names.values()}
            if not isinstance(state, dict):
                why = "it is not an FMU state of this controller"
            elif "glide_refused" in state:
                why = str(state["glide_refused"])
            elif state.get("fmu") != type(self).__name__:
                who = state.get("fmu") if isinstance(state.get("fmu"), str) and _NAME.match(state["fmu"]) else None
                why = f"it was made by {who or 'another FMU'}, not by this controller ({type(self).__name__})"
            elif not (isinstance(state.get("values"), dict) and set(state["values"]) == names
                      and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                              for v in list(state["values"].values()) + [state.get("integral")])):
                why = "it does not hold this controller's variables"
            else:
                for name, value in state["values"].items():
                    setattr(self, name, value)
                self.integral = state["integral"]
        except BaseException as exc:  # noqa: BLE001
            why = f"it cannot be loaded ({exc!r})"
        if why is not None:
            self._error(f"FMU state refused: {why}; the controller's state is unchanged")

    @classmethod
    def _fmu_state_to_bytes(cls, state):
        try:
            if isinstance(state, dict) and "glide_refused" not in state:
                body = _canonical(state)
                sig = {"format": _STATE_FORMAT, "fmu": cls.__name__, "size": len(body),
                       "sha256": hashlib.sha256(body).hexdigest()}
                return _canonical(dict(state, glide_state=sig))
        except BaseException:  # noqa: BLE001
            pass
        return b""

    @classmethod
    def _fmu_state_from_bytes(cls, blob):
        try:
            n = len(blob)
            if n == 0 or n > (1 << 20):
                return {"glide_refused": f"the serialized state has {n} bytes"}
            try:
                d = json.loads(bytes(blob).decode("utf-8"))
            except (UnicodeDecodeError, ValueError, RecursionError):
                return {"glide_refused": f"the {n} bytes are not a controller FMU state (garbage, or truncated)"}
            sig = d.get("glide_state") if isinstance(d, dict) else None
            if not isinstance(sig, dict) or sig.get("format") != _STATE_FORMAT:
                return {"glide_refused": f"the {n} bytes carry no controller FMU state signature"}
            if sig.get("fmu") != cls.__name__:
                who = sig.get("fmu") if isinstance(sig.get("fmu"), str) and _NAME.match(sig["fmu"]) else None
                return {"glide_refused": f"it was written by {who or 'another FMU'}, not by this controller "
                                         f"({cls.__name__})"}
            body = {k: v for k, v in d.items() if k != "glide_state"}
            text = _canonical(body)
            if sig.get("size") != len(text) or sig.get("sha256") != hashlib.sha256(text).hexdigest():
                return {"glide_refused": "its content does not match its signature: altered or truncated"}
            return body
        except BaseException as exc:  # noqa: BLE001
            return {"glide_refused": f"it cannot be read ({type(exc).__name__})"}
