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
"""

from pythonfmu3 import (Boolean, CoSimulation, DefaultExperiment, Fmi3Causality, Fmi3SlaveBase, Fmi3Status,
                        Fmi3StepResult, Fmi3UpdateDiscreteStatesResult, Fmi3Variability, Float64, ModelExchange,
                        Unit)

from GLIDE_RUNTIME import slave_common as common

try:
    from GLIDE_RUNTIME import core
    _MISSING = None
except ImportError as _exc:  # numpy is missing in the Python that runs the FMU
    core = None
    _MISSING = common.missing_message(_exc)

_CAUSALITY = {"input": Fmi3Causality.input, "parameter": Fmi3Causality.parameter, "output": Fmi3Causality.output,
              "local": Fmi3Causality.local}
_VARIABILITY = {"continuous": Fmi3Variability.continuous, "discrete": Fmi3Variability.discrete,
                "tunable": Fmi3Variability.tunable, "fixed": Fmi3Variability.fixed}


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
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous, description="time"))
        for var in spec["variables"]:
            self._register(var)
        vr = {v.name: v.value_reference for v in self.vars.values()}
        for name, (getter_name, unit, description) in {
                "ground_indicator": (0, "m", "event indicator of touchdown: z when z0 > 0, else 1"),
                "alpha_above_min": (1, "rad", "event indicator: alpha - alpha_min of the data"),
                "alpha_below_max": (2, "rad", "event indicator: alpha_max - alpha of the data")}.items():
            self.register_variable(Float64(name, causality=Fmi3Causality.local, variability=Fmi3Variability.continuous,
                                           unit=unit, description=description,
                                           getter=lambda i=getter_name: self.get_event_indicators()[i]),
                                   has_event_indicator=True)
        units = {v["name"]: v["unit"] for v in spec["variables"]}
        for i, name in enumerate(common.STATES):
            d_unit = {"x": "m/s", "z": "m/s", "vx": "m/s2", "vz": "m/s2"}[name]
            self.register_variable(Float64(f"der({name})", causality=Fmi3Causality.local,
                                           variability=Fmi3Variability.continuous, derivative=vr[name], unit=d_unit,
                                           description=f"time derivative of {name} ({units[name]} per s)",
                                           getter=lambda i=i: self.get_continuous_state_derivatives()[i]))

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

    def do_step(self, current_time, step_size):
        result = self._step(current_time, step_size)
        if result == "refused":
            return Fmi3StepResult(status=Fmi3Status.error)
        return Fmi3StepResult(status=Fmi3Status.ok, terminateSimulation=result == "stop")

    # --- model exchange --------------------------------------------------------------------------------------
    def get_continuous_state_derivatives(self):
        return self._derivatives()

    def get_event_indicators(self):
        return self.model.event_indicators() if self.model is not None else [1.0, 1.0, 1.0]

    def update_discrete_states(self):
        return Fmi3UpdateDiscreteStatesResult(terminateSimulation=self._update_discrete())
