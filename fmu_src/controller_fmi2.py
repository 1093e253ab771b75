"""FMI 2.0 co-simulation PI controller of the glide angle (pythonfmu), for closed loops with a glide FMU.

``glide fmu build-controller`` writes this file into the FMU with
``GlideController`` replaced by a class name unique to the gains and glide
version. Pure Python: it needs nothing beyond pythonfmu's own copy.

At each step from t to t + h, with the glide angle ``gamma`` measured at t::

    e        = gamma - gamma_ref
    integral = integral + e h
    pitch    = pitch_trim + kp e + ki integral     (clipped to [pitch_min, pitch_max])

and ``pitch`` (rad) is the output for the next step. The state (the integral)
is saved with the FMU state. Like the glide FMU, it never raises: a
non-finite measurement refuses the step (fmi2Discard) with a logged message.
"""

import json
import math
import os

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status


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
        for var in spec["variables"]:
            causality = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter,
                         "output": Fmi2Causality.output}[var["causality"]]
            variability = {"continuous": Fmi2Variability.continuous, "tunable": Fmi2Variability.tunable,
                           "fixed": Fmi2Variability.fixed}[var["variability"]]
            self.register_variable(Real(var["name"], causality=causality, variability=variability,
                                        description=var["description"]))

    def exit_initialization_mode(self):
        self.integral = 0.0
        self.pitch = min(max(self.pitch_trim, self.pitch_min), self.pitch_max)

    def do_step(self, current_time, step_size):
        e = self.gamma - self.gamma_ref
        if not (math.isfinite(e) and math.isfinite(step_size) and step_size > 0):
            self.log(f"controller step at t = {current_time:g} refused: gamma = {self.gamma!r}, "
                     f"step = {step_size!r}", Fmi2Status.error)
            return False
        self.integral += e * step_size
        u = self.pitch_trim + self.kp * e + self.ki * self.integral
        self.pitch = min(max(u, self.pitch_min), self.pitch_max)
        return True

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["integral"] = self.integral
        return state
