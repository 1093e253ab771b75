"""Writing an SSP 1.0 package: the system structure (``SystemStructure.ssd``), the parameter sets (``.ssv``)
and the FMUs, zipped into one ``.ssp`` that passes :func:`glidecore.ssp.read.read_ssp`'s check before it is
written (:func:`build_ssp`)."""

from __future__ import annotations

import io
import math
import os
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from .. import __version__
from ..errors import OutputError, ParameterError
from ..io.escape import xml_text
from ..io.output import output_folder, write_atomic
from ..io.paths import under
from .names import (CONTROLLER, FMI3_REFUSED, FMU_TYPE, GLIDER, LOOP, NS, OSP_ANNOTATION, PITCH_LIMITS, SSD_NAME,
                    SSP_VERSION, _num, _q, _shown)
from .read import FmuModel, _fmu_model, _read_archive


def _sub(parent, prefix: str, tag: str, **attrs) -> ET.Element:
    return ET.SubElement(parent, _q(prefix, tag), {k: v for k, v in attrs.items() if v is not None})


def _xml_bytes(root: ET.Element) -> bytes:
    """UTF-8 XML with the SSP prefixes (ssd:, ssc:, ssv:, osp:) that libcosim matches literally."""
    for prefix, uri in NS.items():
        ET.register_namespace(prefix, uri)
    ET.indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode").encode("utf-8") + b"\n"


def _units_element(parent, prefix: str, tag: str, names, units: dict) -> None:
    names = sorted({n for n in names if n})
    if not names:
        return
    holder = _sub(parent, prefix, tag)
    for n in names:
        u = _sub(holder, "ssc", "Unit", name=n)
        _sub(u, "ssc", "BaseUnit", **{k: str(v) for k, v in units.get(n, {}).items()})


@dataclass
class _Part:
    """One component as written: its FMU (member name and bytes), model, parameter values and description."""

    name: str
    member: str
    data: bytes
    model: FmuModel
    values: dict  # parameter name -> float | bool
    description: str
    connectors: list = field(default_factory=list)


def _parameter_set(part: _Part) -> bytes:
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": SSP_VERSION, "name": part.name,
                                                  "description": xml_text(part.description)})
    params = _sub(root, "ssv", "Parameters")
    used_units = []
    for name, value in part.values.items():
        var = part.model.variables[name]
        if var.type == "Boolean":
            # not in the set: the FMU copy carries the value as its default (build_ssp); fmpy's SSP reader
            # keeps an ssv:Boolean as its text, and its setter reads 'false' as true
            continue
        p = _sub(params, "ssv", "Parameter", name=name,
                 description=None if var.description is None else xml_text(var.description))
        _sub(p, "ssv", "Real", value=_num(value), unit=var.unit)
        used_units.append(var.unit)
    _units_element(root, "ssv", "Units", used_units, part.model.units)
    return _xml_bytes(root)


def _system_description(name: str, description: str, parts: list[_Part], connections, step: float,
                        stop_time: float) -> bytes:
    root = ET.Element(_q("ssd", "SystemStructureDescription"),
                      {"version": SSP_VERSION, "name": name, "description": xml_text(description),
                       "generationTool": f"glide {__version__}"})
    system = _sub(root, "ssd", "System", name=name, description=xml_text(description))
    elements = _sub(system, "ssd", "Elements")
    used_units = []
    for part in parts:
        comp = _sub(elements, "ssd", "Component", name=part.name, type=FMU_TYPE, source=part.member,
                    implementation="CoSimulation", description=xml_text(part.description))
        conns = _sub(comp, "ssd", "Connectors")
        for var in part.connectors:
            c = _sub(conns, "ssd", "Connector", name=var.name, kind=var.causality,
                     description=None if var.description is None else xml_text(var.description))
            _sub(c, "ssc", var.type, unit=var.unit if var.type == "Real" else None)
            used_units.append(var.unit if var.type == "Real" else None)
        bindings = _sub(comp, "ssd", "ParameterBindings")
        _sub(bindings, "ssd", "ParameterBinding", source=f"resources/{part.name}.ssv")
    if connections:
        holder = _sub(system, "ssd", "Connections")
        for (a, out), (b, inp) in connections:
            _sub(holder, "ssd", "Connection", startElement=a, startConnector=out, endElement=b, endConnector=inp)
    units = {}
    for part in parts:
        units.update(part.model.units)
    _units_element(root, "ssd", "Units", used_units, units)
    exp = _sub(root, "ssd", "DefaultExperiment", startTime="0.0", stopTime=_num(stop_time))
    ann = _sub(_sub(exp, "ssd", "Annotations"), "ssc", "Annotation", type=OSP_ANNOTATION)
    _sub(_sub(ann, "osp", "Algorithm"), "osp", "FixedStepAlgorithm", baseStepSize=_num(step))
    return _xml_bytes(root)


def ssp_filename(species_id: str, controller: bool = False, native: bool = False) -> str:
    """``<species>[_native][_closed_loop].ssp``: the default file name of :func:`build_ssp`."""
    return f"{species_id}{'_native' if native else ''}{'_closed_loop' if controller else ''}.ssp"


def ssp_target(out, name: str) -> Path:
    """Where :func:`build_ssp` writes: ``out`` itself when it names a ``.ssp`` file (its folder is created), or
    ``name`` under the folder ``out`` (an existing folder, a path ending in ``/`` or a name without a suffix:
    created); the current folder when ``out`` is None. Any other suffix is refused. A derived name never leaves
    its folder (:func:`glidecore.io.paths.under`)."""
    if out is None:
        return under(output_folder("."), name)
    text = os.fspath(out)
    p = Path(text)
    if p.is_dir() or text.endswith(("/", os.sep)) or not p.suffix:
        return under(output_folder(p), name)
    if p.suffix.lower() != ".ssp":
        raise OutputError(f"--out {text!r}: an SSP package is a file ending in .ssp (or give a folder, where "
                          f"{name} is written)")
    output_folder(p.parent if str(p.parent) else ".")
    return p


def _pitch(pitch) -> float:
    try:
        x = float(pitch)
    except (TypeError, ValueError):
        raise ParameterError(f"pitch must be a number of radians, got {_shown(pitch)}") from None
    if not math.isfinite(x) or abs(x) > math.pi / 2:
        raise ParameterError(f"pitch {x:g} rad is not a pitch angle: give radians within +-pi/2 (+-90 deg)")
    return x


def _held_launch(sp, data_dir, pitch: float, equilibrium: str, physical: bool) -> tuple[float, float]:
    """The equilibrium the controller holds (the one design_pi picks), as a launch velocity in the FMU's units."""
    from ..analysis.equilibria import equilibria

    eqs = equilibria(sp.coefficients(data_dir), pitch)
    pick = [e for e in eqs if e.type.startswith(equilibrium)]
    if not pick:
        raise ParameterError(f"no {equilibrium} equilibrium of {sp.id} at pitch {math.degrees(pitch):g} deg; "
                             f"there are: {[e.type for e in eqs]}")
    V = sp.physical_defaults(data_dir).scales().velocity if physical else 1.0
    return float(pick[0].vx * V), float(pick[0].vz * V)


def build_ssp(species, out=None, controller: bool = False, native: bool = False, fmi: int = 2, data_dir=None, *,
              pitch: float = 0.0, launch=None, height: float | None = None, equilibrium: str = "saddle",
              step: float | None = None, stop_time: float | None = None) -> Path:
    """Write the SSP 1.0 package of ``species`` and return its path.

    Parameters
    ----------
    species : str or Species
        A species id or a species file (.csv / .toml).
    out : path-like, optional
        The ``.ssp`` file, or a folder for ``<species>[_native][_closed_loop].ssp`` (default: the current
        folder). Its folder is created; nothing else is written there (the file is written atomically).
    controller : bool
        Add the PI pitch controller (designed by :func:`glidecore.fmu.controller.design_pi` to hold
        ``equilibrium`` at ``pitch``, checked in discrete time at ``step``) and connect it in a loop.
    native : bool
        The glider is the native FMI 2 FMU (generated C, no Python in the host for it) instead of the
        Python-based one. The controller FMU is Python-based either way.
    fmi : int
        2. FMI 3 is refused (:data:`FMI3_REFUSED`: SSP 1.0 and libcosim have no FMI 3).
    data_dir : path-like, optional
        Data folder of the built-in species.
    pitch : float
        Pitch in rad: the constant pitch input of the glider alone, or the controller's trim pitch.
    launch : (vx, vz), optional
        Launch velocity in the FMU's units (m/s; rescaled for species without sizes). Default: the FMU's
        default launch for the glider alone, the held equilibrium with the controller.
    height : float, optional
        Launch height z0 (> 0 puts the ground at z = 0).
    equilibrium : {'saddle', 'stable'}
        What the controller holds.
    step, stop_time : float, optional
        The communication step (default: the FMU's default experiment; 0.01 with the controller) and the
        default experiment's stop time.
    """
    from ..species import get_species

    pitch, step, stop_time, z0, launch = _checked(fmi, equilibrium, pitch, step, stop_time, height, launch)
    sp = get_species(species)
    sid = sp.id  # a checked name: safe in file and component names
    values, physical, step, stop_time = _glider_values(sp, controller, data_dir, pitch, launch, z0, equilibrium,
                                                       step, stop_time)
    target = ssp_target(out, ssp_filename(sid, controller, native))
    units = "SI units" if physical else "the paper's rescaled units"
    with tempfile.TemporaryDirectory(prefix="glide_ssp_") as tmp:
        tmp = Path(tmp)
        parts = [_glider_part(sp, native, data_dir, values, controller, pitch, units, tmp)]
        connections = ()
        description = f"glide {sid}: one glider with pitch {math.degrees(pitch):g} deg, in {units}"
        if controller:
            part, hold = _controller_part(species, sp, pitch, equilibrium, physical, step, stop_time, tmp)
            parts.append(part)
            connections = LOOP
            description = f"glide {sid}: the glider in a loop with a PI pitch controller holding {hold}, in {units}"
        for part in parts:
            for name in part.values:
                var = part.model.variables.get(name)
                if var is None or var.causality not in ("parameter", "input"):
                    raise OutputError(f"the {part.name} FMU has no parameter or input {name!r}: glide's FMU and "
                                      "its SSP writer disagree (a bug)")
            part.connectors = [v for v in part.model.variables.values() if v.causality in ("input", "output")]
        name = Path(ssp_filename(sid, controller, native)).stem
        members = {SSD_NAME: _system_description(name, description, parts, connections, step, stop_time)}
        for part in parts:
            members[f"resources/{part.name}.ssv"] = _parameter_set(part)
            members[part.member] = part.data
        archive = _zipped(members)
        _read_archive(archive, target, tmp / "check")  # what glide writes passes glide's own check
    return write_atomic(target, archive)


def _checked(fmi, equilibrium, pitch, step, stop_time, height, launch):
    """:func:`build_ssp`'s arguments checked: (pitch, step, stop_time, z0, launch), numbers or None."""
    from ..checks import launch_velocity, positive

    if fmi == 3:
        raise ParameterError(FMI3_REFUSED)
    if fmi != 2:
        raise ParameterError(f"fmi must be 2 (SSP 1.0, libcosim), got {_shown(fmi)}")
    if equilibrium not in ("saddle", "stable"):
        raise ParameterError(f"equilibrium must be 'saddle' or 'stable', got {_shown(equilibrium)}")
    pitch = _pitch(pitch)
    step = None if step is None else positive("step", step)
    stop_time = None if stop_time is None else positive("stop_time", stop_time)
    z0 = 0.0 if height is None else positive("height", height)
    if launch is not None:
        launch = tuple(float(v) for v in launch_velocity(launch, "launch"))
    return pitch, step, stop_time, z0, launch


def _glider_values(sp, controller: bool, data_dir, pitch: float, launch, z0: float, equilibrium: str,
                   step, stop_time) -> tuple[dict, bool, float, float]:
    """The glider's parameter values (sizes, launch, rescaled, strict), whether they are physical, and the step
    and stop time (the FMU's default experiment unless given)."""
    from ..fmu.spec import model_spec

    spec = model_spec(sp, data_dir)
    defaults, experiment = spec["defaults"], spec["default_experiment"]
    physical = not defaults["rescaled"]
    step = step if step is not None else (0.01 if controller else float(experiment["step_size"]))
    stop_time = stop_time if stop_time is not None else float(experiment["stop_time"])
    if controller and data_dir is not None and sp.base_dir is None:
        from ..io.datadir import resolve_data_dir

        if resolve_data_dir(data_dir).resolve() != resolve_data_dir(None).resolve():
            raise ParameterError("--data with --controller: the PI design (glidecore.fmu.controller.design_pi) "
                                 "reads the default data folder only; give the folder as GLIDE_DATA=DIR instead")
    if launch is None:
        vx0, vz0 = (_held_launch(sp, data_dir, pitch, equilibrium, physical) if controller
                    else (defaults["vx0"], defaults["vz0"]))
    else:
        vx0, vz0 = launch
    values = {}
    if physical:
        values.update({k: float(defaults[k]) for k in ("mass", "area", "chord")})
    values.update({"rho": float(defaults["rho"]), "g": float(defaults["g"]), "x0": 0.0, "z0": z0,
                   "vx0": vx0, "vz0": vz0, "rescaled": not physical, "strict": False})
    return values, physical, step, stop_time


def _glider_part(sp, native: bool, data_dir, values: dict, controller: bool, pitch: float, units: str,
                 tmp: Path) -> _Part:
    """The component 'glider': the species' FMU built into ``tmp``, carrying ``values`` as its defaults."""
    from ..fmu.build import build_fmu

    what = f"{sp.name}, {sp.latin}; data: {sp.citation}" if sp.latin else f"{sp.name}; data: {sp.citation}"
    # the package's glider carries the package's parameter values as its defaults (the .ssv and its
    # ParameterBinding say the same): importers that do not apply the binding (fmpy.ssp, ecospy without a
    # parameter set) run the same system as libcosim, which does (issue 32)
    overrides = dict(values)
    if native:
        from ..fmu.native import build_native_fmu

        glider_fmu = build_native_fmu(sp, 2, tmp, data_dir, overrides=overrides)
    else:
        glider_fmu = build_fmu(sp, 2, tmp, data_dir, overrides=overrides)
    glider_data = glider_fmu.read_bytes()
    gmodel = _fmu_model(glider_data, glider_fmu, glider_fmu.name)
    if not controller:
        values["pitch"] = pitch
    return _Part(GLIDER, f"resources/{glider_fmu.name}", glider_data, gmodel, values,
                 f"glide FMU of {what} ({'native, generated C' if native else 'Python-based'}, FMI 2 "
                 f"co-simulation), in {units}")


def _controller_part(species, sp, pitch: float, equilibrium: str, physical: bool, step: float, stop_time: float,
                     tmp: Path) -> tuple[_Part, str]:
    """The component 'controller' (the PI pitch controller designed to hold ``equilibrium`` at ``pitch``, its FMU
    built into ``tmp``) and the words for what it holds."""
    from ..fmu.controller import build_controller, design_pi

    sid = sp.id
    # design_pi names its species argument in its messages: the id or file name, not the Species object
    design = design_pi(species if isinstance(species, (str, os.PathLike)) else sp, pitch, equilibrium,
                       "physical" if physical else "rescaled", step)
    ctl_fmu = build_controller(design, tmp, pitch_limits=PITCH_LIMITS, stop_time=stop_time)
    cdata = ctl_fmu.read_bytes()
    cmodel = _fmu_model(cdata, ctl_fmu, ctl_fmu.name)
    cvalues = {"kp": design.kp, "ki": design.ki, "gamma_ref": design.gamma_ref,
               "pitch_trim": design.pitch_trim, "pitch_min": PITCH_LIMITS[0], "pitch_max": PITCH_LIMITS[1]}
    hold = (f"the {design.equilibrium_type} of {sid} at glide angle {math.degrees(design.gamma_ref):.6g} deg "
            f"and pitch {math.degrees(design.pitch_trim):g} deg")
    part = _Part(CONTROLLER, f"resources/{ctl_fmu.name}", cdata, cmodel, cvalues,
                 f"PI pitch controller holding {hold}: pitch = trim + kp e + ki integral e, "
                 f"e = gamma - gamma_ref; designed with python-control, closed-loop poles "
                 + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in design.closed_loop_poles)
                 + f"; co-simulated at step {step:g}, largest |z| {max(design.discrete_poles_abs):.6f}")
    return part, hold


def _zipped(members: dict) -> bytes:
    """The .ssp archive of ``members`` (name -> bytes): FMUs stored, the XML deflated, every date 1980-01-01 (the
    same package is the same bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for member, data in members.items():
            kind = zipfile.ZIP_STORED if member.endswith(".fmu") else zipfile.ZIP_DEFLATED
            z.writestr(zipfile.ZipInfo(member, date_time=(1980, 1, 1, 0, 0, 0)), data, compress_type=kind)
    return buf.getvalue()
