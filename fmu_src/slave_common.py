"""What the FMI 2 and FMI 3 slaves share; importable without numpy (so that a missing numpy can be reported).

Copied into the FMU's runtime package beside ``core.py``.
"""

from __future__ import annotations

import json
import os
import sys

STATES = ("x", "z", "vx", "vz")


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

    def setter(value):
        setattr(model, name, cast(value))
        model.changed()

    return (lambda: getattr(model, name)), setter


class SlaveHooks:
    """Initialization and FMU-state hooks of both slaves; ``self.model`` is the core model or None.

    The slaves never raise: pythonfmu turns a Python exception into a fatal error and then releases its
    Python objects twice (in its exception handler and again when the instance is freed), which crashes the
    host. Problems are logged as errors and refused steps report a status instead (:meth:`problem`).
    """

    missing = None  # the message when the model could not be loaded
    failure = Exception  # core.StepFailed when the model is there

    def problem(self):
        """Why no step can be taken now (None when one can): a missing model or a failed start."""
        if self.model is None:
            return self.missing
        return getattr(self, "_start_failure", None)

    def exit_initialization_mode(self):
        if self.model is None:
            self._error(self.missing)
            return
        try:
            self.model.start()
            self._start_failure = None
        except self.failure as exc:
            self._start_failure = f"glide FMU: cannot initialize: {exc}"
            self._error(self._start_failure)

    def _error(self, message):
        self._log("error", message)

    def _step(self, current_time, step_size) -> str:
        """One co-simulation step: 'ok', 'stop' (the glide has ended) or 'refused' (the reason is logged)."""
        why = self.problem()
        if why is None:
            try:
                return self.model.do_step(current_time, step_size)
            except self.failure as exc:
                why = str(exc)
        self._error(f"step at t = {current_time:g} refused: {why}")
        return "refused"

    def _derivatives(self):
        """Model exchange: (x', z', vx', vz'); NaN, with the reason logged once, when they cannot be had."""
        why = self.problem()
        if why is None:
            try:
                return self.model.derivatives()
            except self.failure as exc:
                why = f"glide FMU: {exc}"
        if why != getattr(self, "_last_error", None):
            self._last_error = why
            self._error(f"derivatives are NaN: {why}")
        nan = float("nan")
        return [nan, nan, nan, nan]

    def _update_discrete(self) -> bool:
        """Model exchange, after an event: True asks the master to stop (touchdown, or strict and out of range)."""
        if self.problem() is not None:
            self._error(self.problem())
            return True
        try:
            return self.model.update_discrete()
        except self.failure as exc:
            self._error(f"glide FMU: {exc}; stopping")
            return True

    def _get_fmu_state(self):
        return {"model": self.model.state_dict()} if self.model is not None else {}

    def _set_fmu_state(self, state):
        if self.model is not None and "model" in state:
            self.model.load_state(state["model"])
