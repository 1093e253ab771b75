"""What the FMI 2 and FMI 3 slaves share; importable without numpy (so that a missing numpy can be reported).

Copied into the FMU's runtime package beside ``core.py``.

pythonfmu (FMI 2) and pythonfmu3 (FMI 3) call the slave's methods from C++ (``PySlaveInstance.cpp``): the
value references go to ``get_real`` / ``set_real`` (FMI 3: ``get_float64`` / ``set_float64``) ... as Python
ints (converted with ``"i"``: a value reference of 2^31 or more arrives negative), the FMU state is the
Python object ``_get_fmu_state`` returns, and the class's ``_fmu_state_to_bytes`` /
``_fmu_state_from_bytes`` serialise it. Only ``do_step`` can give the host a status of the slave's choosing
(FMI 2: OK or Discard, FMI 3: any). Every other call returns OK unless a Python exception escapes, which the
C++ turns into a fatal error after releasing the instance's Python objects (its exception handler does
``Py_XDECREF`` on the class, the instance and the log queue without clearing the pointers), so that the
next call, or freeing the instance, uses freed objects and crashes the host. Hence :class:`SlaveHooks`:
every method the C++ calls answers every argument, refuses what it cannot do with a message logged at
error status (``logStatusError``; FMI 2 masters see it only with logging on), and never raises.

The C++ writes the host's output arguments from what the methods return: one value per value reference in
the getters, the attributes of the result objects (FMI 3 ``update_discrete_states``: see slave_fmi3.py), the
state objects and bytes. So every return carries every value the C++ reads; tests/test_strict_master.py
checks it with outputs pre-set to wrong values.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import sys

STATES = ("x", "z", "vx", "vz")
#: the fixed initial values: setting one before initialization ends also moves the state there
INITIAL = ("x0", "z0", "vx0", "vz0")

#: what the slave sees of the FMI state machine (pythonfmu passes enter/exit initialization and terminate)
INSTANTIATED, INITIALIZATION, RUNNING, TERMINATED = "instantiated", "initialization", "running", "terminated"

#: serialised FMU states: JSON with a signature (format, the FMU's model identifier, size and SHA-256 of the
#: rest); the model identifier carries a hash of the species' model, the slave and glide's version
STATE_FORMAT = 2  # 2: the state carries the FMI mode (issue 32)
STATE_MAX_BYTES = 1 << 20
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,127}\Z")
_NAN = float("nan")


def missing_message(exc: BaseException) -> str:
    """The message of an FMU whose model cannot be loaded (numpy missing in the host's Python)."""
    return (f"glide FMU: the Python that runs this FMU ({sys.executable}, {sys.version.split()[0]}) cannot load "
            f"the glide model: {exc}. Install numpy into that Python (pip install numpy).")


def load_spec(resources) -> dict:
    """The FMU's ``glide_model.json`` (variables, defaults, coefficient tables) from its resources folder."""
    with open(os.path.join(resources, "glide_model.json"), encoding="utf-8") as fh:
        return json.load(fh)


def accessors(model, var: dict):
    """(getter, setter) of one variable of the spec on the model (``None`` model: the start value, inert)."""
    name, kind = var["name"], var["type"]
    if model is None:  # no model (missing numpy): the variables exist and keep their start values
        value = var["start"]
        return (lambda: value), (lambda x: None)
    if var["causality"] == "output" and name not in STATES:
        return (lambda: model.outputs()[name]), None
    cast = float if kind == "Real" else bool

    if name in INITIAL:  # (settable only before initialization ends) the state follows, as in the native FMU
        def setter(value):
            setattr(model, name, cast(value))
            model.reset_state()
            model.changed()
    else:
        def setter(value):
            setattr(model, name, cast(value))
            model.changed()

    return (lambda: getattr(model, name)), setter


def vr_text(vr) -> str:
    """A value reference as the host sent it (pythonfmu converts it to a signed int)."""
    return str(vr & 0xFFFFFFFF) if isinstance(vr, int) and not isinstance(vr, bool) else "(not a number)"


def _canonical(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode("utf-8")


def encode_state(fmu_id: str, state: dict) -> bytes:
    """A state of :meth:`SlaveHooks._get_fmu_state` as bytes: its JSON with the key ``glide_state`` added,
    the signature {format, fmu (model identifier), size and sha256 of the JSON of the rest}."""
    body = _canonical(state)
    sig = {"format": STATE_FORMAT, "fmu": fmu_id, "size": len(body), "sha256": hashlib.sha256(body).hexdigest()}
    return _canonical(dict(state, glide_state=sig))


def decode_state(fmu_id: str, blob) -> dict:
    """The state in ``blob`` (bytes of :func:`encode_state`), or ``{"glide_refused": why}``; never raises."""
    try:
        got = _decode_state(fmu_id, blob)
    except BaseException as exc:  # noqa: BLE001 - the C++ caller must never see an exception
        got = f"it cannot be read ({type(exc).__name__})"
    return got if isinstance(got, dict) else {"glide_refused": got}


def _decode_state(fmu_id, blob):
    if not isinstance(blob, (bytes, bytearray)):
        return "it is not a byte string"
    n = len(blob)
    if n == 0:
        return "the serialized state is empty"
    if n > STATE_MAX_BYTES:
        return f"the serialized state has {n} bytes, more than a glide FMU state ({STATE_MAX_BYTES})"
    try:
        d = json.loads(bytes(blob).decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return f"the {n} bytes are not a glide FMU state (garbage, or truncated)"
    sig = d.get("glide_state") if isinstance(d, dict) else None
    if not isinstance(sig, dict):
        return f"the {n} bytes carry no glide FMU state signature"
    if sig.get("format") != STATE_FORMAT:
        return "its format is not the one of this FMU"
    writer = sig.get("fmu")
    if writer != fmu_id:
        who = writer if isinstance(writer, str) and _NAME.match(writer) else "another FMU"
        return f"it was written by {who}, not by this FMU ({fmu_id}): another species or build"
    body = {k: v for k, v in d.items() if k != "glide_state"}
    text = _canonical(body)
    if sig.get("size") != len(text) or sig.get("sha256") != hashlib.sha256(text).hexdigest():
        return "its content does not match its signature (size or checksum): altered or truncated"
    return body


_SHIMS: dict = {}


def _shim_refuse(resources):
    """The shim's ``glide_shim_refuse`` of the FMU whose resources folder is ``resources`` (None without one):
    the FMU's Linux binary that exports it, opened by the path the host loaded it from (the same library, so
    the same thread-local flag)."""
    if not resources:
        return None
    if resources not in _SHIMS:
        found = None
        try:
            import ctypes

            root = os.path.join(os.path.dirname(os.path.abspath(resources)), "binaries")
            for sub in ("linux64", "x86_64-linux"):
                folder = os.path.join(root, sub)
                if not os.path.isdir(folder):
                    continue
                for name in sorted(os.listdir(folder)):
                    if name.endswith(".so") and not name.endswith(".pythonfmu.so"):
                        lib = ctypes.CDLL(os.path.join(folder, name))
                        if hasattr(lib, "glide_shim_refuse"):
                            found = lib.glide_shim_refuse
                            found.restype = None
                            found.argtypes = []
        except BaseException:  # noqa: BLE001
            found = None
        _SHIMS[resources] = found
    return _SHIMS[resources]


class SlaveHooks:
    """The FMI calls of both slaves that pythonfmu(3) make; ``self.model`` is the core model or None.

    The slaves never raise (see the module docstring): problems are logged as errors; refused steps report
    a status (FMI 2 Discard, FMI 3 Error); refused gets return NaN (Boolean false); refused sets and refused
    FMU states change nothing. The FMI 2 and FMI 3 getters and setters (``get_real``, ``get_float64`` ...)
    are thin methods of the slaves over :meth:`_get_values` and :meth:`_set_values`.
    """

    missing = None  # the message when the model could not be loaded
    failure = Exception  # core.StepFailed when the model is there
    _mode = INSTANTIATED
    _start_failure = None

    # --- the variables the host can reach ----------------------------------------------------------------
    def _expose(self, var, kind: str, spec: dict | None = None):
        """Make a registered variable (its getter; its setter when ``spec`` says input or parameter)
        reachable through :meth:`_get_values` / :meth:`_set_values`; ``kind`` is 'Real' or 'Boolean'."""
        settable = spec is not None and spec["causality"] in ("input", "parameter") and var.setter is not None
        fixed = spec is not None and spec["variability"] == "fixed"
        table = self.__dict__.setdefault("_exposed", {})
        table[var.value_reference] = (kind, var.name, var.getter, var.setter if settable else None, fixed)

    def _entry(self, vr):
        if isinstance(vr, bool) or not isinstance(vr, int):
            return None
        return self.__dict__.get("_exposed", {}).get(vr)

    def _get_values(self, vrs, kind: str, label: str, cast, fallback) -> list:
        """Values of ``vrs`` (a list as long as ``vrs``); an unknown value reference or one of another type
        gives ``fallback`` there and a logged error."""
        try:
            vrs = list(vrs)
        except BaseException:  # noqa: BLE001
            self._refuse(f"get {label}: the value references are not a list")
            return []
        out, bad = [], None
        for vr in vrs:
            e = self._entry(vr)
            if e is None or e[0] != kind:
                bad = bad or f"no {label} variable has value reference {vr_text(vr)}"
                out.append(fallback)
                continue
            try:
                out.append(cast(e[2]()))
            except BaseException as exc:  # noqa: BLE001
                bad = bad or f"{e[1]} cannot be read: {exc}"
                out.append(fallback)
        if bad:
            self._refuse(bad)
        return out

    def _set_values(self, vrs, values, kind: str, label: str) -> None:
        """Set ``vrs`` to ``values`` in order; the first that cannot be set is refused with a logged error,
        and it and the rest are not set (as the native FMU)."""
        try:
            vrs, values = list(vrs), list(values)
        except BaseException:  # noqa: BLE001
            self._refuse(f"set {label}: the value references or values are not lists")
            return
        if self._mode == TERMINATED:
            self._refuse(f"set {label} refused: the FMU has been terminated (reset it first)")
            return
        if len(values) != len(vrs):
            self._refuse(f"set {label} refused: {len(vrs)} value references but {len(values)} values")
            return
        for vr, value in zip(vrs, values):
            e = self._entry(vr)
            if e is None or e[0] != kind:
                why = f"no {label} variable has value reference {vr_text(vr)}"
            elif e[3] is None:
                why = f"value reference {vr_text(vr)}: {e[1]} is not a settable {label} (inputs and parameters are)"
            elif e[4] and self._mode not in (INSTANTIATED, INITIALIZATION):
                why = (f"value reference {vr_text(vr)}: {e[1]} is a fixed parameter: set it before initialization "
                       "ends")
            else:
                try:
                    e[3](value)
                    continue
                except BaseException as exc:  # noqa: BLE001
                    why = f"value reference {vr_text(vr)}: {e[1]} cannot be set to {value!r}: {exc}"
            self._refuse(why)
            return

    def _refuse_all(self, vrs, label: str) -> None:
        """A get or set of a type the glide FMU has no variables of."""
        try:
            first = next(iter(vrs), None)
        except BaseException:  # noqa: BLE001
            first = None
        if first is not None:
            self._refuse(f"no {label} variable has value reference {vr_text(first)} (the glide FMU has "
                        "Real/Float64 and Boolean variables)")

    @staticmethod
    def _count(vrs) -> int:
        try:
            return len(vrs)
        except BaseException:  # noqa: BLE001
            return 0

    # --- the FMI state machine ---------------------------------------------------------------------------
    def problem(self):
        """Why no step can be taken now (None when one can): a missing model or a failed start."""
        if self.model is None:
            return self.missing
        return self._start_failure

    def setup_experiment(self, *args, **kwargs):
        pass

    def enter_initialization_mode(self):
        if self._mode != INSTANTIATED:
            self._refuse(f"enterInitializationMode refused: {self._where()}")
            return
        self._mode = INITIALIZATION

    def exit_initialization_mode(self):
        if self._mode != INITIALIZATION:
            self._refuse(f"exitInitializationMode refused: {self._where()}")
            return
        self._mode = RUNNING
        if self.model is None:
            self._error(self.missing)
            return
        try:
            self.model.start()
            self._start_failure = None
        except BaseException as exc:  # noqa: BLE001 - StepFailed, or a bug: the same refusal
            self._start_failure = f"glide FMU: cannot initialize: {exc}"
            self._error(self._start_failure)

    def terminate(self):
        self._mode = TERMINATED

    def _where(self) -> str:
        return {INSTANTIATED: "initialization has not begun (enterInitializationMode)",
                INITIALIZATION: "the FMU is in initialization mode (exitInitializationMode ends it)",
                RUNNING: "initialization has ended (reset the FMU to initialize it again)",
                TERMINATED: "the FMU has been terminated (reset it first)"}[self._mode]

    def _error(self, message):
        try:
            self._log("error", str(message))
        except BaseException:  # noqa: BLE001 - nothing may escape, not even from logging
            pass

    def _refuse(self, message):
        """Log ``message`` as an error and make the call in progress return fmiError: through the shim in
        front of pythonfmu's binary (glidecore/fmu/shim.py), where the FMU has one; else the call returns OK
        (pythonfmu's C++ gives get, set and state calls no other status)."""
        self._error(message)
        try:
            refuse = _shim_refuse(getattr(self, "resources", None))
            if refuse is not None:
                refuse()
        except BaseException:  # noqa: BLE001 - never raise (see the module docstring)
            pass

    # --- co-simulation, model exchange -------------------------------------------------------------------
    def _step(self, current_time, step_size) -> str:
        """One co-simulation step: 'ok', 'stop' (the glide has ended) or 'refused' (the reason is logged)."""
        try:
            t = f"{current_time:g}"
        except BaseException:  # noqa: BLE001
            t = repr(current_time)
        if self._mode != RUNNING:
            self._error(f"step at t = {t} refused: doStep outside step mode: {self._where()}")
            return "refused"
        why = self.problem()
        if why is None:
            try:
                return self.model.do_step(current_time, step_size)
            except self.failure as exc:
                why = str(exc)
            except BaseException as exc:  # noqa: BLE001
                why = f"glide FMU: internal error: {exc!r}"
        self._error(f"step at t = {t} refused: {why}")
        return "refused"

    def _derivatives(self):
        """Model exchange: (x', z', vx', vz'); NaN, with the reason logged once, when they cannot be had."""
        why = self.problem()
        if why is None:
            try:
                return self.model.derivatives()
            except self.failure as exc:
                why = f"glide FMU: {exc}"
            except BaseException as exc:  # noqa: BLE001
                why = f"glide FMU: internal error: {exc!r}"
        if why != getattr(self, "_last_error", None):
            self._last_error = why
            self._error(f"derivatives are NaN: {why}")
        return [_NAN, _NAN, _NAN, _NAN]

    def _event_indicators(self):
        try:
            return self.model.event_indicators() if self.model is not None else [1.0, 1.0, 1.0]
        except BaseException as exc:  # noqa: BLE001
            self._error(f"event indicators are NaN: glide FMU: internal error: {exc!r}")
            return [_NAN, _NAN, _NAN]

    def _update_discrete(self) -> bool:
        """Model exchange, after an event: True asks the master to stop (touchdown, or strict and out of range)."""
        if self._mode == TERMINATED:
            self._refuse(f"updateDiscreteStates refused: {self._where()}")
            return True
        if self.problem() is not None:
            self._error(self.problem())
            return True
        try:
            return self.model.update_discrete()
        except self.failure as exc:
            self._error(f"glide FMU: {exc}; stopping")
        except BaseException as exc:  # noqa: BLE001
            self._error(f"glide FMU: internal error: {exc!r}; stopping")
        return True

    def _nominals(self, size) -> list:
        """Model exchange: the nominal values of the continuous states (1), as many as the host asks for."""
        try:
            n = int(size)
        except BaseException:  # noqa: BLE001
            n = len(STATES)
        return [1.0] * max(0, min(n, 1 << 20))

    def _set_states(self, values) -> None:
        """Model exchange: the master sets x, z, vx, vz."""
        try:
            values = [float(v) for v in values]
        except BaseException:  # noqa: BLE001
            self._refuse("setContinuousStates refused: the values are not numbers")
            return
        if self._mode == TERMINATED:
            self._refuse(f"setContinuousStates refused: {self._where()}")
            return
        if len(values) != len(STATES):
            self._refuse(f"setContinuousStates refused: the glide model has {len(STATES)} continuous states "
                        f"(x, z, vx, vz), not {len(values)}")
            return
        if self.model is None:
            return
        try:
            for name, value in zip(STATES, values):
                setattr(self.model, name, value)
            self.model.changed()
        except BaseException as exc:  # noqa: BLE001
            self._refuse(f"setContinuousStates failed: {exc!r}")

    def _get_states(self) -> list:
        if self.model is None:
            return [_NAN] * len(STATES)
        try:
            return [float(getattr(self.model, name)) for name in STATES]
        except BaseException as exc:  # noqa: BLE001
            self._refuse(f"getContinuousStates failed: {exc!r}")
            return [_NAN] * len(STATES)

    # --- FMU state ---------------------------------------------------------------------------------------
    def _get_fmu_state(self):
        try:
            # the mode too (as the native FMUs' states): a state set right after instantiation, as a simulator
            # resumes from a state file, goes on in step mode (issue 32)
            state = {"fmu": type(self).__name__, "mode": self._mode, "start_failure": self._start_failure}
            if self.model is not None:
                state["model"] = self.model.state_dict()
            return state
        except BaseException as exc:  # noqa: BLE001
            self._refuse(f"getFMUState failed: {exc!r}")
            return {"glide_refused": f"the state could not be taken ({type(exc).__name__})"}

    def _set_fmu_state(self, state):
        try:
            why = self._state_problem(state)
            if why is None:
                if self.model is not None:
                    self.model.load_state(state["model"])
                self._mode, self._start_failure = state["mode"], state["start_failure"]
        except BaseException as exc:  # noqa: BLE001
            why = f"it cannot be loaded ({exc!r})"
        if why is not None:
            self._refuse(f"FMU state refused: {why}; the FMU's state is unchanged")

    def _state_problem(self, state):
        if not isinstance(state, dict):
            return "it is not an FMU state of glide"
        if "glide_refused" in state:
            return str(state["glide_refused"])
        if state.get("fmu") != type(self).__name__:
            writer = state.get("fmu")
            who = writer if isinstance(writer, str) and _NAME.match(writer) else "another FMU"
            return f"it was made by {who}, not by this FMU ({type(self).__name__}): another species or build"
        if state.get("mode") not in (INSTANTIATED, INITIALIZATION, RUNNING, TERMINATED):
            return "it holds no FMI mode of this FMU"
        failure = state.get("start_failure")
        if failure is not None and not (isinstance(failure, str) and len(failure) <= 4000):
            return "its initialization failure is not a message"
        if self.model is None:
            return None
        if "model" not in state:
            return "it holds no model state"
        return self.model.state_problem(state["model"])

    @classmethod
    def _fmu_state_to_bytes(cls, state) -> bytes:
        try:
            if isinstance(state, dict) and "glide_refused" not in state:
                return encode_state(cls.__name__, state)
        except BaseException:  # noqa: BLE001
            pass
        return b""  # deserialises as a refused state

    @classmethod
    def _fmu_state_from_bytes(cls, blob):
        return decode_state(cls.__name__, blob)
