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
  numpy, raise: pythonfmu reports fmi2Fatal with the message.

Messages reach the master's logger only when the FMU is instantiated with
logging on (fmpy: ``debug_logging=True``; libcosim turns it on).
"""

import sys

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

try:
    from GLIDE_RUNTIME import core
    _MISSING = None
except ImportError as _exc:  # numpy (or the runtime package) is missing in the Python that runs the FMU
    core = None
    _MISSING = (f"glide FMU: the Python that runs this FMU ({sys.executable}, {sys.version.split()[0]}) cannot "
                f"load the glide model: {_exc}. Install numpy into that Python (pip install numpy).")

_CAUSALITY = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter, "output": Fmi2Causality.output}
_VARIABILITY = {"continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete,
                "tunable": Fmi2Variability.tunable, "fixed": Fmi2Variability.fixed}


def _load_spec(resources):
    import json
    import os

    with open(os.path.join(resources, "glide_model.json"), encoding="utf-8") as fh:
        return json.load(fh)


class GlideSlave(Fmi2Slave):
    author = "glide"
    description = "glide: non-equilibrium glide of an animal glider (Yeaton, Socha & Ross 2017), pitch as input"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        spec = _load_spec(self.resources)
        de = spec["default_experiment"]
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=de["stop_time"],
                                                    step_size=de["step_size"])
        self.model = core.FmuModel(spec, log=self._log) if core is not None else None
        for var in spec["variables"]:
            self._register(var)

    def _log(self, level, message):
        self.log(message, Fmi2Status.warning if level == "warning" else Fmi2Status.error)

    def _register(self, var):
        name, kind = var["name"], var["type"]
        m = self.model
        if m is None:  # no model (missing numpy): the variables exist, their values are the start values
            value = var["start"]
            getter, setter = (lambda v=value: v), (lambda x: None)
        elif var["causality"] == "output" and name not in core.STATES:
            getter, setter = (lambda n=name: m.outputs()[n]), None
        else:
            def setter(value, n=name, cast=float if kind == "Real" else bool):
                setattr(m, n, cast(value))
                m.changed()

            getter = lambda n=name: getattr(m, n)  # noqa: E731
            if var["causality"] == "output":
                setter = None
        cls = Real if kind == "Real" else Boolean
        self.register_variable(cls(name, causality=_CAUSALITY[var["causality"]],
                                   variability=_VARIABILITY[var["variability"]], description=var["description"],
                                   getter=getter, setter=setter))

    def _need_model(self):
        if self.model is None:
            raise RuntimeError(_MISSING)

    def exit_initialization_mode(self):
        self._need_model()
        try:
            self.model.start()
        except core.StepFailed as exc:
            raise ValueError(f"glide FMU: cannot initialize: {exc}") from None

    def do_step(self, current_time, step_size):
        self._need_model()
        try:
            status = self.model.do_step(current_time, step_size)
        except core.StepFailed as exc:
            self.log(f"step at t = {current_time:g} refused: {exc}", Fmi2Status.error)
            return False
        return status != "stop"

    def _get_fmu_state(self):
        return {"model": self.model.state_dict()} if self.model is not None else {}

    def _set_fmu_state(self, state):
        if self.model is not None and "model" in state:
            self.model.load_state(state["model"])
