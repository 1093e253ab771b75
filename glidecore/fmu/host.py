"""A small master for one FMU, on fmpy's low-level API: set and get variables by name, step, save state.

:class:`FmuInstance` drives FMI 2.0 co-simulation, FMI 3.0 co-simulation or
FMI 3.0 model exchange (with an explicit caller-driven integration) of any FMU
and collects what the FMU logs. The tests, the scenarios and the closed-loop
master use it; for plain runs ``fmpy.simulate_fmu`` is the one call.

Status codes follow FMI (0 ok, 1 warning, 2 discard, 3 error, 4 fatal): :meth:`FmuInstance.step` returns
the status of ``doStep`` instead of raising, so that callers can test refusals.
"""

from __future__ import annotations

import shutil
from ctypes import c_double
from pathlib import Path

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


class FmuInstance:
    """One instance of an FMU in this process.

    Parameters
    ----------
    path : path-like
        The .fmu file.
    kind : {'cs', 'me'}
        Co-simulation, or model exchange (FMI 3 only).
    name : str
        Instance name.
    logging : bool
        Instantiate with logging on (pythonfmu forwards messages only then).
    start_values : dict
        Variables to set before initialization.
    """

    def __init__(self, path, kind: str = "cs", name: str = "glide", logging: bool = True, start_values=None,
                 start_time: float = 0.0, unzipdir=None, model_description=None):
        self.path = Path(path)
        self.md = read_model_description(str(self.path)) if model_description is None else model_description
        self.fmi = int(self.md.fmiVersion[0])
        self.kind = kind
        self.messages: list[tuple[str, str]] = []  # (status, message)
        self._own_dir = unzipdir is None
        self.unzipdir = extract(str(self.path)) if unzipdir is None else unzipdir
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.time = start_time
        if self.fmi == 2:
            from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

            if kind != "cs":
                raise ValueError("the FMI 2 glide FMUs are co-simulation only")
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir, instanceName=name,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier)
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(self._log2)
            cb.allocateMemory = fmpy.fmi2.defaultCallbacks.allocateMemory
            cb.freeMemory = fmpy.fmi2.defaultCallbacks.freeMemory
            # fmpy's addLoggerProxy would format printf-style messages, but it keeps one logger for the whole
            # process (the last instance's); without it each instance gets its own messages, unformatted
            self._callbacks = cb
            self.fmu.instantiate(callbacks=cb, loggingOn=logging)
            self.fmu.setupExperiment(startTime=start_time)
        else:
            from fmpy.fmi3 import FMU3Model, FMU3Slave

            cls, info = (FMU3Slave, self.md.coSimulation) if kind == "cs" else (FMU3Model, self.md.modelExchange)
            self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzipdir, instanceName=name,
                           modelIdentifier=info.modelIdentifier)
            self.fmu.instantiate(loggingOn=logging, logMessage=self._log3)
        try:
            if self.fmi == 3:
                self.fmu.enterInitializationMode(startTime=start_time)
            else:
                self.fmu.enterInitializationMode()
            for k, v in (start_values or {}).items():
                self.set(k, v)
            self.fmu.exitInitializationMode()
            if self.fmi == 3 and kind == "me":
                self.fmu.enterContinuousTimeMode()
        except BaseException:
            # a refused initialization: the instance is not freed, since pythonfmu's binaries free their Python
            # objects twice after a fatal error (its exception handler and its destructor both release them)
            if self._own_dir:
                shutil.rmtree(self.unzipdir, ignore_errors=True)
            raise

    # --- logging -------------------------------------------------------------------------------------------
    def _log2(self, env, instance, status, category, message):
        self.messages.append((STATUS[status] if 0 <= status < 6 else str(status), message.decode("utf-8")))

    def _log3(self, env, status, category, message):
        self.messages.append((STATUS[status] if 0 <= status < 6 else str(status), message.decode("utf-8")))

    # --- variables -----------------------------------------------------------------------------------------
    def _vr(self, name):
        return [self.vars[name].valueReference]

    def set(self, name: str, value) -> None:
        v = self.vars[name]
        if v.type in ("Real", "Float64"):
            (self.fmu.setReal if self.fmi == 2 else self.fmu.setFloat64)(self._vr(name), [float(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean(self._vr(name), [bool(value)])
        else:
            raise TypeError(f"{name}: type {v.type} not handled")

    def get(self, name: str):
        v = self.vars[name]
        if v.type in ("Real", "Float64"):
            return (self.fmu.getReal if self.fmi == 2 else self.fmu.getFloat64)(self._vr(name))[0]
        if v.type == "Boolean":
            return bool(self.fmu.getBoolean(self._vr(name))[0])
        raise TypeError(f"{name}: type {v.type} not handled")

    def values(self, names) -> dict:
        return {n: self.get(n) for n in names}

    # --- stepping ------------------------------------------------------------------------------------------
    def step(self, h: float) -> int:
        """One co-simulation step of ``h``; returns the FMI status (no exception for discard or error).

        The time advances only on ok/warning (FMI 3: also on ok with terminateSimulation, see
        :attr:`terminated`)."""
        self.terminated = False
        try:
            if self.fmi == 2:
                self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
            else:
                res = self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
                self.terminated = bool(res[1])
        except FMICallException as exc:
            status = int(str(exc).split("status ")[1].split(" ")[0])
            if self.fmi == 2 and status == 2:
                from fmpy.fmi2 import fmi2Terminated

                self.terminated = bool(self.fmu.getBooleanStatus(fmi2Terminated))
            return status
        self.time += h
        return 0

    # --- model exchange (FMI 3) ------------------------------------------------------------------------------
    def states(self) -> list[float]:
        n = self.md.numberOfContinuousStates
        buf = (c_double * n)()
        self.fmu.getContinuousStates(buf, n)
        return list(buf)

    def derivatives(self) -> list[float]:
        n = self.md.numberOfContinuousStates
        buf = (c_double * n)()
        self.fmu.getContinuousStateDerivatives(buf, n)
        return list(buf)

    def set_states(self, x) -> None:
        self.fmu.setContinuousStates((c_double * len(x))(*map(float, x)), len(x))

    def set_time(self, t: float) -> None:
        self.time = t
        self.fmu.setTime(t)

    def event_indicators(self) -> list[float]:
        n = self.md.numberOfEventIndicators
        buf = (c_double * n)()
        self.fmu.getEventIndicators(buf, n)
        return list(buf)

    def update_discrete_states(self) -> bool:
        """Event mode, updateDiscreteStates, back to continuous time; True when the FMU asks to stop."""
        self.fmu.enterEventMode()
        terminate = bool(self.fmu.updateDiscreteStates()[1])
        if not terminate:
            self.fmu.enterContinuousTimeMode()
        return terminate

    # --- state ---------------------------------------------------------------------------------------------
    def get_state(self):
        return self.fmu.getFMUState() if self.fmi == 3 else self.fmu.getFMUstate()

    def set_state(self, state) -> None:
        (self.fmu.setFMUState if self.fmi == 3 else self.fmu.setFMUstate)(state)

    def serialize(self, state) -> bytes:
        return bytes(self.fmu.serializeFMUState(state) if self.fmi == 3 else self.fmu.serializeFMUstate(state))

    def deserialize(self, data: bytes):
        return self.fmu.deserializeFMUState(data) if self.fmi == 3 else self.fmu.deSerializeFMUstate(data)

    def reset(self, start_values=None) -> None:
        self.fmu.reset()
        self.time = 0.0
        if self.fmi == 2:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        for k, v in (start_values or {}).items():
            self.set(k, v)
        self.fmu.exitInitializationMode()

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        self.fmu.freeInstance()
        if self._own_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


__all__ = ["FmuInstance", "STATUS"]
