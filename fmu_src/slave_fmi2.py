"""FMI 2.0 co-simulation slave of the glide model (pythonfmu).

``glide fmu build SPECIES`` writes this file into the FMU with ``GlideSlave``
replaced by the FMU's class name (its modelIdentifier) and ``GLIDE_RUNTIME``
by the name of the runtime package beside it in ``resources/`` (both unique
per species, glide version and content). Everything the model does is in
``core.py``; this file maps it onto pythonfmu's variables and calls.

FMI status mapping (pythonfmu can return only OK, Discard or Fatal):

* a step that cannot be taken (invalid parameter or pitch, strict and out of
  the data range) returns fmi2Discard with the reason logged as an error;
  the state does not change;
* after touchdown every step returns fmi2Discard (pythonfmu then reports
  fmi2Terminated = true): the glide has ended;
* invalid parameters at the end of initialization, or a Python without
  numpy: the reason is logged as an error and every step is refused
  (fmi2Discard). The slave never raises: pythonfmu would turn an exception
  into fmi2Fatal and then release its Python objects twice, crashing the
  host when the instance is freed;
* fmi2DoStep before fmi2ExitInitializationMode or after fmi2Terminate is
  refused (fmi2Discard, logged); so are a second initialization and any
  set after fmi2Terminate (logged; reset the FMU to start again);
* an unknown value reference, or one of another type, in fmi2GetXXX /
  fmi2SetXXX, setting an output, or a fixed parameter (x0, z0, vx0, vz0,
  rescaled) after initialization: logged as an error; a get returns NaN
  (false) there, a set changes nothing from that value reference on. The
  call returns fmi2Error through the C shim in front of pythonfmu's binary
  (glidecore/fmu/shim.py, which also refuses a wrong GUID); without it,
  fmi2OK: pythonfmu reports only fatal errors there;
* an FMU state holds the FMI mode too: set right after instantiation (a
  state file), the FMU goes on in step mode;
* a communication step beyond 1e4 (core.MAX_STEP) is refused (fmi2Discard);
* fmi2DeSerializeFMUstate checks the blob's signature (the FMU's model
  identifier, size, SHA-256): a state of another species or build, a
  truncated blob or garbage deserialises to a refused state, and
  fmi2SetFMUstate with it logs the reason and changes nothing.

Messages reach the master's logger only when the FMU is instantiated with
logging on (fmpy: ``debug_logging=True``; libcosim turns it on).
"""

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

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

_CAUSALITY = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter, "output": Fmi2Causality.output}
_VARIABILITY = {"continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete,
                "tunable": Fmi2Variability.tunable, "fixed": Fmi2Variability.fixed}


class GlideSlave(common.SlaveHooks, Fmi2Slave):  # the hooks first: they replace pythonfmu's defaults
    missing = _MISSING
    failure = core.StepFailed if core is not None else Exception
    author = "glide"
    description = "glide: non-equilibrium glide of an animal glider (Yeaton, Socha & Ross 2017), pitch as input"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        spec = common.load_spec(self.resources)
        de = spec["default_experiment"]
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=de["stop_time"],
                                                    step_size=de["step_size"])
        self.model = core.FmuModel(spec, log=self._log) if core is not None else None
        for var in spec["variables"]:
            self._register(var)

    def _log(self, level, message):
        self.log(message, Fmi2Status.warning if level == "warning" else Fmi2Status.error)

    def _register(self, var):
        getter, setter = common.accessors(self.model, var)
        if var["causality"] == "output":
            setter = None  # co-simulation only: nothing sets an output
        cls = Real if var["type"] == "Real" else Boolean
        v = cls(var["name"], causality=_CAUSALITY[var["causality"]], variability=_VARIABILITY[var["variability"]],
                description=var["description"], getter=getter, setter=setter)
        self.register_variable(v)
        self._expose(v, var["type"], var)

    def do_step(self, current_time, step_size):
        return self._step(current_time, step_size) in ("ok", "landed")  # else fmi2Discard

    # --- what pythonfmu calls for fmi2GetXXX / fmi2SetXXX: never raises (see slave_common) ---------------
    def get_real(self, vrs):
        return self._get_values(vrs, "Real", "Real", float, float("nan"))

    def get_boolean(self, vrs):
        return self._get_values(vrs, "Boolean", "Boolean", bool, False)

    def get_integer(self, vrs):
        self._refuse_all(vrs, "Integer")
        return [0] * self._count(vrs)

    def get_string(self, vrs):
        self._refuse_all(vrs, "String")
        return [""] * self._count(vrs)

    def set_real(self, vrs, values):
        self._set_values(vrs, values, "Real", "Real")

    def set_boolean(self, vrs, values):
        self._set_values(vrs, values, "Boolean", "Boolean")

    def set_integer(self, vrs, values):
        self._refuse_all(vrs, "Integer")

    def set_string(self, vrs, values):
        self._refuse_all(vrs, "String")
