"""Run one launch of a scenario on an FMU in a host: fmpy (``simulate_fmu``) or libcosim (libcosimpy).

Both hosts feed the pitch input the same way: at each communication point the
value of :meth:`PitchInput.rad_at` (right-continuous at steps, as fmpy's
``after_event``), held by the FMU during the step. The outputs are recorded at
every communication point.
"""

from __future__ import annotations

import gc
from dataclasses import dataclass, field

import numpy as np

#: outputs recorded in every run
OUTPUTS = ("x", "z", "vx", "vz", "v", "gamma", "alpha", "pitch", "cl", "cd", "in_range", "landed", "landing_time")
_BOOLEAN = ("in_range", "landed")


@dataclass
class Run:
    """One run of an FMU: ``t`` and the outputs (arrays), how it ended and what the FMU logged."""

    host: str
    t: np.ndarray
    data: dict
    ended: str  # 'stop time', 'terminated' (the FMU asked to stop: after touchdown) or 'refused'
    messages: list = field(default_factory=list)
    label: str = ""  # what the run is within its scenario (e.g. 'open loop', 'inside the orbit')

    def __getitem__(self, key):
        return self.data[key]

    def columns(self) -> dict:
        out = {"t": self.t}
        out.update({k: self.data[k].astype(float) for k in OUTPUTS if k in self.data})
        return out

    def csv_text(self) -> str:
        """The run as CSV text: a header of the :meth:`columns`, then a row a communication point (12 digits)."""
        import csv
        import io

        buf = io.StringIO()
        cols = self.columns()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(list(cols))
        for row in zip(*cols.values()):
            w.writerow([f"{float(v):.12g}" for v in row])
        return buf.getvalue()


def start_values(scenario, launch: dict) -> dict:
    """The FMU's start values for one launch: initial state, units and parameters."""
    sv = {"x0": launch.get("x", 0.0), "z0": launch.get("z", 0.0), "vx0": launch["vx"], "vz0": launch["vz"],
          "rescaled": scenario.units == "rescaled", "pitch": scenario.pitch.rad_at(scenario.start_time)}
    sv.update(scenario.parameters)
    return sv


def pitch_signal(scenario) -> np.ndarray:
    """The pitch input as fmpy's input table (time, pitch in rad); steps as repeated times."""
    p = scenario.pitch
    t0, t1 = scenario.start_time, scenario.stop_time
    rows = [(t0, p.rad_at(t0))]
    for i, (t, d) in enumerate(zip(p.times, p.deg)):
        if not t0 < t < t1:
            continue
        if p.interpolation == "hold" and i > 0:
            rows.append((t, np.deg2rad(p.deg[i - 1])))
        rows.append((t, np.deg2rad(d)))
    rows.append((t1, p.rad_at(t1)))
    return np.array(rows, dtype=[("time", float), ("pitch", float)])


def run_fmpy(fmu_path, scenario, launch: dict, stop_time: float | None = None) -> Run:
    """One launch with ``fmpy.simulate_fmu`` (CS, or ME with CVode at rtol 1e-10)."""
    from fmpy import simulate_fmu

    from ..fmu.fmpy_logger import restore_fmpy_logger

    messages = []
    if scenario.fmi == 2:
        def logger(env, instance, status, category, message):
            messages.append((int(status), message.decode("utf-8")))
    else:
        def logger(env, status, category, message):
            messages.append((int(status), message.decode("utf-8")))
    extra = {"solver": "CVode", "relative_tolerance": 1e-10} if scenario.kind == "me" else {}
    stop = scenario.stop_time if stop_time is None else stop_time
    try:
        res = simulate_fmu(str(fmu_path), fmi_type="ModelExchange" if scenario.kind == "me" else "CoSimulation",
                           start_time=scenario.start_time, stop_time=stop, output_interval=scenario.step,
                           input=pitch_signal(scenario), start_values=start_values(scenario, launch),
                           output=list(OUTPUTS), debug_logging=True, logger=logger, **extra)
    finally:
        if scenario.fmi == 2:
            # fmpy keeps this run's logger in its one process-wide proxy pointer, and the callback is freed when
            # simulate_fmu returns: the next FMU on fmpy's default callbacks that logs would call freed memory
            # (SIGSEGV / SIGILL in fmi2DoStep; glidecore/fmu/fmpy_logger.py, tests/test_fmpy_logger.py)
            restore_fmpy_logger()
    data = {k: np.asarray(res[k], dtype=bool if k in _BOOLEAN else float) for k in OUTPUTS}
    t = np.asarray(res["time"], float)
    ended = "stop time" if t[-1] >= stop - 1e-9 * max(1.0, abs(stop)) else "terminated"
    if any(s >= 2 and "refused" in m for s, m in messages):
        ended = "refused"
    return Run("fmpy", t, data, ended, messages)


def run_libcosim(fmu_path, scenario, launch: dict, stop_time: float | None = None) -> Run:
    """One launch in libcosim (FMI 2 co-simulation), the pitch set through an override manipulator each step."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ns = 1_000_000_000
    h = int(round(scenario.step * ns))
    ex = CosimExecution.from_step_size(step_size=h)
    if scenario.start_time != 0.0:
        raise ValueError("the libcosim host runs from t = 0")
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_path), instance_name="glider"))
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    manip = CosimManipulator.create_override()
    ex.add_manipulator(manipulator=manip)
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    for k, v in start_values(scenario, launch).items():
        if isinstance(v, bool):
            ex.boolean_initial_value(idx, vr[k], v)
        else:
            ex.real_initial_value(idx, vr[k], float(v))
    reals = [k for k in OUTPUTS if k not in _BOOLEAN]
    rows, t, ended = [], [], "stop time"
    stop = scenario.stop_time if stop_time is None else stop_time
    n = int(round(stop / scenario.step))

    def record(time):
        r = dict(zip(reals, obs.last_real_values(idx, [vr[k] for k in reals])))
        r.update(zip(_BOOLEAN, obs.last_boolean_values(idx, [vr[k] for k in _BOOLEAN])))
        rows.append(r)
        t.append(time)

    try:
        for i in range(n):
            manip.slave_real_values(idx, [vr["pitch"]], [scenario.pitch.rad_at(i * scenario.step)])
            if not ex.step(1):
                ended = "terminated"
                break
            record((i + 1) * scenario.step)
        data = {k: np.array([r[k] for r in rows], dtype=bool if k in _BOOLEAN else float) for k in OUTPUTS}
    finally:
        del ex, manip, obs
        gc.collect()
    return Run("libcosim", np.array(t), data, ended)


HOST_RUNNERS = {"fmpy": run_fmpy, "libcosim": run_libcosim}
