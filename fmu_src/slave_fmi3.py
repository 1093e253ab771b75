"""FMI 3.0 co-simulation and model-exchange slave of the glide model (pythonfmu3).

``glide fmu build SPECIES --fmi 3`` writes this file into the FMU with
``GlideSlave`` replaced by the FMU's class name (its instantiationToken's
model) and ``GLIDE_RUNTIME`` by the runtime package beside it in
``resources/``. Everything the model does is in ``core.py``.

Co-simulation: a step that cannot be taken returns fmi3Error with the reason
logged (the state does not change); after touchdown the next step returns
OK with ``terminateSimulation`` set. Model exchange: the continuous states
are x, z, vx, vz with derivatives ``der(x)`` ...; three event indicators
(``ground_indicator`` = z when ``z0 > 0``, ``alpha_above_min``,
``alpha_below_max``) locate touchdown and the data-range edges; at touchdown
``updateDiscreteStates`` asks the master to stop. Derivatives requested with
an invalid parameter or pitch, or in a Python without numpy, are NaN and the
reason is logged (the slave never raises: pythonfmu3 would report fmi3Fatal
and release its Python objects twice, crashing the host).

Output arguments: pythonfmu3 copies into the host's output arguments what the slave's return values carry.
fmi3UpdateDiscreteStates gets all six (see ``_UpdateDiscreteStatesResult``: pythonfmu3's own result class
spells two of them differently from what its C++ reads, which left them unwritten), the getters one value
per value reference, the state calls their state and size. fmi3DoStep is the exception no slave can fix:
pythonfmu3 0.3.4 writes its terminateSimulation and lastSuccessfulTime but never eventHandlingNeeded and
earlyReturn (its C++ does not pass them to Python), which keep what the host put there; a host should
pre-set them to false (fmpy and the standard's reference simulator do), or use the native FMU.

Misuse (slave_common): fmi3DoStep before fmi3ExitInitializationMode or
after fmi3Terminate returns fmi3Error (logged); a second initialization,
any set after fmi3Terminate, an unknown value reference or one of another
type, setting an output, the time or a fixed parameter after
initialization are logged as errors (a get returns NaN / false there, a
set changes nothing from there on; the call returns fmi3Error through the C
shim in front of pythonfmu3's binary, glidecore/fmu/shim.py, which also
refuses a wrong instantiationToken; without it fmi3OK, as pythonfmu3 reports
only fatal errors there); an FMU state holds the FMI mode too (a state file
set right after instantiation goes on in step mode); a serialized state of another species
or build, truncated or garbage, is refused when set (logged, the state
unchanged).
"""

import ctypes
from dataclasses import dataclass

from pythonfmu3 import (Boolean, CoSimulation, DefaultExperiment, Fmi3Causality, Fmi3SlaveBase, Fmi3Status,
                        Fmi3StepResult, Fmi3UpdateDiscreteStatesResult, Fmi3Variability, Float64, ModelExchange,
                        Unit)

from GLIDE_RUNTIME import slave_common as common

try:
    from GLIDE_RUNTIME import core
    # every module of the runtime now: FMUs share one GLIDE_RUNTIME per glide version in a process, and a
    # later FMU that imported a module lazily would look for it in this FMU's folder, gone once a host
    # such as fmpy removes it
    from GLIDE_RUNTIME import errors, reynolds, stepping, system, tables  # noqa: F401
    _MISSING = None
except ImportError as _exc:  # numpy is missing in the Python that runs the FMU
    core = None
    _MISSING = common.missing_message(_exc)

_CAUSALITY = {"input": Fmi3Causality.input, "parameter": Fmi3Causality.parameter, "output": Fmi3Causality.output,
              "local": Fmi3Causality.local}
_VARIABILITY = {"continuous": Fmi3Variability.continuous, "discrete": Fmi3Variability.discrete,
                "tunable": Fmi3Variability.tunable, "fixed": Fmi3Variability.fixed}


@dataclass
class _UpdateDiscreteStatesResult(Fmi3UpdateDiscreteStatesResult):
    """pythonfmu3's result of updateDiscreteStates with the names its C++ reads as well.

    pythonfmu3 0.3.4's ``PySlaveInstance::UpdateDiscreteStates`` copies into the host's output arguments
    only the attributes the result has, named ``discreteStatesNeedUpdate``, ``terminateSimulation``,
    ``nominalContinuousStatesChanged`` (the FMI argument nominalsOfContinuousStatesChanged),
    ``valuesOfContinuousStatesChanged``, ``nextEventTimeDefined`` (and ``nextEventTime`` when that is
    true), while its Python class names two of them ``discreteStateNeedsUpdate`` and
    ``nominalsOfContinuousStatesChanged``: with the class alone those
    two outputs keep whatever the host put there, and a host that pre-sets ``discreteStatesNeedUpdate`` to
    true (as the FMI standard's reference simulator does) iterates for ever. Both spellings carry the same
    values here. ``nextEventTime`` is written only with ``nextEventTimeDefined`` true, which glide never
    sets (it has no time events); the standard gives it no meaning then.
    """

    discreteStatesNeedUpdate: bool = False
    nominalContinuousStatesChanged: bool = False


class GlideSlave(common.SlaveHooks, Fmi3SlaveBase, ModelExchange, CoSimulation):  # hooks first: they override
    missing = _MISSING
    failure = core.StepFailed if core is not None else Exception

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "glide"
        self.description = ("glide: non-equilibrium glide of an animal glider (Yeaton, Socha & Ross 2017), "
                            "pitch as input")
        spec = common.load_spec(self.resources)
        de = spec["default_experiment"]
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=de["stop_time"],
                                                    step_size=de["step_size"])
        self.model = core.FmuModel(spec, log=self._log) if core is not None else None
        self._time = 0.0
        self.register_units([Unit(u["name"], **u["base"]) for u in spec["units"]])
        time = Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous,
                       description="time")
        self.register_variable(time)
        self._expose(time, "Real")  # readable; the master sets it with fmi3SetTime only
        for var in spec["variables"]:
            self._register(var)
        vr = {v.name: v.value_reference for v in self.vars.values()}
        for name, (getter_name, unit, description) in {
                "ground_indicator": (0, "m", "event indicator of touchdown: z when z0 > 0, else 1"),
                "alpha_above_min": (1, "rad", "event indicator: alpha - alpha_min of the data"),
                "alpha_below_max": (2, "rad", "event indicator: alpha_max - alpha of the data")}.items():
            v = Float64(name, causality=Fmi3Causality.local, variability=Fmi3Variability.continuous, unit=unit,
                        description=description, getter=lambda i=getter_name: self.get_event_indicators()[i])
            self.register_variable(v, has_event_indicator=True)
            self._expose(v, "Real")
        units = {v["name"]: v["unit"] for v in spec["variables"]}
        for i, name in enumerate(common.STATES):
            d_unit = {"x": "m/s", "z": "m/s", "vx": "m/s2", "vz": "m/s2"}[name]
            v = Float64(f"der({name})", causality=Fmi3Causality.local, variability=Fmi3Variability.continuous,
                        derivative=vr[name], unit=d_unit,
                        description=f"time derivative of {name} ({units[name]} per s)",
                        getter=lambda i=i: self.get_continuous_state_derivatives()[i])
            self.register_variable(v)
            self._expose(v, "Real")

    # time: the model keeps it (landing time in model exchange)
    @property
    def time(self):
        return self._time if self.model is None else self.model.time

    @time.setter
    def time(self, value):
        if self.model is None:
            self._time = value
        else:
            self.model.time = value
            self.model.changed()

    def set_time(self, time):
        if self._mode == common.TERMINATED:
            self._refuse("setTime refused: the FMU has been terminated (reset it first)")
            return
        try:
            self.time = float(time)
        except BaseException as exc:  # noqa: BLE001 - never raise (slave_common)
            self._refuse(f"setTime refused: {exc!r}")

    def _log(self, level, message):
        self.log(message, Fmi3Status.warning if level == "warning" else Fmi3Status.error)

    def _register(self, var):
        getter, setter = common.accessors(self.model, var)  # states keep a setter: model exchange sets them
        causality, variability = _CAUSALITY[var["causality"]], _VARIABILITY[var["variability"]]
        if var["type"] == "Real":
            extra = {"unit": var["unit"]} if var["unit"] else {}
            v = Float64(var["name"], causality=causality, variability=variability, description=var["description"],
                        getter=getter, setter=setter, **extra)
        else:
            v = Boolean(var["name"], causality=causality, variability=variability, description=var["description"],
                        getter=getter, setter=setter)
        self.register_variable(v)
        self._expose(v, var["type"], var)

    def do_step(self, current_time, step_size):
        result = self._step(current_time, step_size)
        if result == "refused":
            return Fmi3StepResult(status=Fmi3Status.error)
        return Fmi3StepResult(status=Fmi3Status.ok, terminateSimulation=result == "stop")

    # --- model exchange --------------------------------------------------------------------------------------
    def get_continuous_state_derivatives(self):
        return self._derivatives()

    def get_event_indicators(self):
        return self._event_indicators()

    def update_discrete_states(self):
        """Every output of fmi3UpdateDiscreteStates is written (see :class:`_UpdateDiscreteStatesResult`)."""
        return _UpdateDiscreteStatesResult(terminateSimulation=bool(self._update_discrete()))

    def get_nominals_of_continuous_states(self, size):
        return self._nominals(size)

    def get_number_of_continuous_states(self):
        return len(common.STATES)

    def get_number_of_event_indicators(self):
        return 3

    def get_continuous_states(self):
        return self._get_states()

    def set_continuous_states(self, values):
        self._set_states(values)

    # --- what pythonfmu3 calls for fmi3GetXXX / fmi3SetXXX: never raises (see slave_common) ---------------
    def get_float64(self, vrs):
        return self._get_values(vrs, "Real", "Float64", float, float("nan"))

    def get_boolean(self, vrs):
        return self._get_values(vrs, "Boolean", "Boolean", bool, False)

    def get_int32(self, vrs):
        self._refuse_all(vrs, "Int32")
        return [0] * self._count(vrs)

    def get_int64(self, vrs):
        self._refuse_all(vrs, "Int64")
        return [0] * self._count(vrs)

    def get_uint64(self, vrs):
        self._refuse_all(vrs, "UInt64")
        return [ctypes.c_uint64(0) for _ in range(self._count(vrs))]  # the C++ reads their .value

    def get_string(self, vrs):
        self._refuse_all(vrs, "String")
        return [""] * self._count(vrs)

    def set_float64(self, vrs, values):
        self._set_values(vrs, values, "Real", "Float64")

    def set_boolean(self, vrs, values):
        self._set_values(vrs, values, "Boolean", "Boolean")

    def set_int32(self, vrs, values):
        self._refuse_all(vrs, "Int32")

    def set_int64(self, vrs, values):
        self._refuse_all(vrs, "Int64")

    def set_uint64(self, vrs, values):
        self._refuse_all(vrs, "UInt64")

    def set_string(self, vrs, values):
        self._refuse_all(vrs, "String")
