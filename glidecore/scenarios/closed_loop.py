"""The glide FMU with the PI controller FMU in a loop: in libcosim (an OSP system structure file) and in a small
fmpy master of our own; both pass values between the FMUs once per step (Jacobi: each FMU sees the other's
outputs of the previous communication point)."""

from __future__ import annotations

import gc
import math
import shutil
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

RECORD = ("gamma", "pitch", "vx", "vz", "v", "x", "z")


def osp_system_structure(glider: str, controller: str, glider_values: dict, controller_values: dict,
                         step: float) -> str:
    """An ``OspSystemStructure.xml`` (Open Simulation Platform) connecting glider.gamma -> controller.gamma and
    controller.pitch -> glider.pitch; FMU sources relative to the file."""

    def initial(values):
        rows = []
        for k, v in values.items():
            tag = "Boolean" if isinstance(v, bool) else "Real"
            val = ("true" if v else "false") if isinstance(v, bool) else repr(float(v))
            rows.append(f'        <InitialValue variable={quoteattr(k)}><{tag} value="{val}"/></InitialValue>')
        return "\n".join(rows)

    return f"""<?xml version="1.0" encoding="UTF-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>{step!r}</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="glider" source={quoteattr(glider)} stepSize="{step!r}">
      <InitialValues>
{initial(glider_values)}
      </InitialValues>
    </Simulator>
    <Simulator name="controller" source={quoteattr(controller)} stepSize="{step!r}">
      <InitialValues>
{initial(controller_values)}
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="glider" name="gamma"/>
      <Variable simulator="controller" name="gamma"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller" name="pitch"/>
      <Variable simulator="glider" name="pitch"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
"""


def run_libcosim_pair(folder: Path, glider_fmu: Path, controller_fmu: Path, glider_values: dict,
                      controller_values: dict, stop: float, step: float) -> dict:
    """Write the system structure beside copies of the FMUs in ``folder`` and run it in libcosim."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(glider_fmu, folder / "glider.fmu")
    shutil.copy(controller_fmu, folder / "controller.fmu")
    xml = folder / "OspSystemStructure.xml"
    xml.write_text(osp_system_structure("glider.fmu", "controller.fmu", glider_values, controller_values, step))
    ex = CosimExecution.from_osp_config_file(osp_path=str(xml.resolve()))
    idx = {i.name.decode(): i.index for i in ex.slave_infos()}
    vr = {name: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for name, i in idx.items()}
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    rows, t = [], []
    try:
        for k in range(int(round(stop / step))):
            if not ex.step(1):
                break
            g = dict(zip(RECORD[:1] + RECORD[2:], obs.last_real_values(
                idx["glider"], [vr["glider"][n] for n in RECORD if n != "pitch"])))
            g["pitch"] = obs.last_real_values(idx["glider"], [vr["glider"]["pitch"]])[0]
            rows.append(g)
            t.append((k + 1) * step)
    finally:
        del ex, obs
        gc.collect()
    return {"t": np.array(t), **{n: np.array([r[n] for r in rows]) for n in RECORD}}


def run_fmpy_pair(glider_fmu: Path, controller_fmu: Path, glider_values: dict, controller_values: dict,
                  stop: float, step: float) -> dict:
    """The same loop with two fmpy instances: each step, the glider gets the controller's last pitch and the
    controller the glider's last glide angle, then both step."""
    from ..fmu.host import FmuInstance

    rows, t = [], []
    with FmuInstance(glider_fmu, start_values=glider_values, name="glider") as gl, \
            FmuInstance(controller_fmu, start_values=controller_values, name="controller") as ct:
        for k in range(int(round(stop / step))):
            gamma, pitch = gl.get("gamma"), ct.get("pitch")
            gl.set("pitch", pitch)
            ct.set("gamma", gamma)
            if gl.step(step) or ct.step(step):
                break
            rows.append({n: gl.get(n) for n in RECORD})
            t.append((k + 1) * step)
    return {"t": np.array(t), **{n: np.array([r[n] for r in rows]) for n in RECORD}}


def settling_time(t, err, tol) -> float:
    """The time after which |err| stays below ``tol`` (inf if it never does)."""
    above = np.flatnonzero(np.abs(err) >= tol)
    if above.size == 0:
        return float(t[0])
    return float(t[above[-1] + 1]) if above[-1] + 1 < t.size else math.inf
