"""SSP 1.0 packages of the glide FMU, alone or in a loop with the PI pitch controller: a co-simulation system
in one file.

:func:`build_ssp` writes a System Structure and Parameterization package (SSP 1.0, the version libcosim reads
with ``CosimExecution.from_ssp_file``): a zip ``.ssp`` holding

* ``SystemStructure.ssd``: the system with the component ``glider`` (the species' FMI 2 co-simulation FMU,
  Python-based or, with ``native=True``, the generated-C one) and, with ``controller=True``, the component
  ``controller`` (the PI pitch controller FMU, designed by :func:`glidecore.fmu.controller.design_pi` as
  ``glide fmu build-controller`` does), their connectors (inputs and outputs, with units), the connections
  glider.gamma -> controller.gamma and controller.pitch -> glider.pitch (those of the closed-loop scenario),
  the units (``ssd:Units``, from the FMUs' unit definitions) and the default experiment, with the step in
  the Open Simulation Platform's annotation (``osp:FixedStepAlgorithm``) that libcosim reads;
* ``resources/glider.ssv`` (and ``resources/controller.ssv``): the parameter sets, bound to their
  component by an ``ssd:ParameterBinding``: the species' sizes (mass, area, chord, rho, g), the launch (x0,
  z0, vx0, vz0), ``rescaled``, ``strict``, the pitch (glider alone) and the gains (kp, ki, gamma_ref,
  pitch_trim, pitch_min, pitch_max), each with its unit, the units defined in ``ssv:Units``;
* ``resources/<species>_fmi2.fmu`` (or ``<species>_native_fmi2.fmu``) and ``resources/glide_pi_controller.fmu``.

What libcosim (libcosimpy 0.0.6) reads, from its sources (``src/cosim/ssp/ssp_parser.cpp``,
``ssp_loader.cpp``): element names with their literal prefixes ``ssd:``, ``ssc:``, ``ssv:``, ``osp:`` (so
glide writes exactly these); every child of ``ssd:Elements`` as an FMU component; connectors with a type
element; one parameter set per component (the first ``ssd:ParameterBinding``; ``prefix`` is ignored); a
parameter that the FMU does not have, or of another type, is skipped with only a logged warning; an
``ssv:Enumeration`` or ``ssv:Binary`` parameter aborts the process; FMI 2 co-simulation FMUs only.
:func:`read_ssp` checks all of this before a file is handed to libcosim.

FMI 3: SSP 1.0 (2019) predates FMI 3.0 (2022); FMI 3 components came with SSP 2.0, which libcosim 0.0.6
does not read, and libcosim runs FMI 2 co-simulation only. So ``fmi=3`` is refused with a message saying so,
rather than writing a package that no SSP 1.0 tool can run.

:func:`read_ssp` reads an ``.ssp`` (glide's or hand-edited) as untrusted data: the archive's size, its number
of members and their unpacked sizes are bounded; every member is resolved under a temporary folder with
:func:`glidecore.io.paths.under` (no absolute names, no ``..``, no links, no duplicates); XML with a DOCTYPE is
refused; every element libcosim reads is checked against the FMUs' model descriptions, and an error
(:class:`~glidecore.errors.DataFileError`) names the file, the member and the element.
"""

from __future__ import annotations

import io
import math
import os
import re
import stat
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from . import __version__
from .errors import DataFileError, GlideError, OutputError, ParameterError
from .io.escape import xml_text
from .io.names import is_identifier
from .io.output import output_folder, write_atomic
from .io.paths import regular_input_file, under

#: the SSP version glide writes (the one libcosim reads)
SSP_VERSION = "1.0"
#: SSP 1.0 namespaces and the Open Simulation Platform's annotation namespace, with the prefixes libcosim needs
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
OSP_ANNOTATION = "com.opensimulationplatform"
SSD_NAME = "SystemStructure.ssd"
FMU_TYPE = "application/x-fmu-sharedlibrary"
GLIDER, CONTROLLER = "glider", "controller"
#: the connections of the closed loop (those of glidecore.scenarios.closed_loop): (from, output) -> (to, input)
LOOP = (((GLIDER, "gamma"), (CONTROLLER, "gamma")), ((CONTROLLER, "pitch"), (GLIDER, "pitch")))

#: the controller's pitch limits (rad; those of glidecore.fmu.controller.build_controller)
PITCH_LIMITS = (-math.pi / 4, math.pi / 4)

#: bounds on an .ssp that glide reads
MAX_MEMBERS = 1000
MAX_UNPACKED_BYTES = 256 * 2**20
#: the largest compression ratio of a member over 1 MiB (an FMU's binaries and XML pack 2-10x; a bomb 1000x)
MAX_RATIO = 100
MAX_XML_BYTES = 16 * 2**20

FMI3_REFUSED = ("--fmi 3: glide writes SSP 1.0, the version libcosim reads, and SSP 1.0 predates FMI 3.0 "
                "(FMI 3 components came with SSP 2.0); libcosim also runs FMI 2 co-simulation FMUs only. Use "
                "--fmi 2 (the default; --native for the generated-C FMU); the FMI 3 FMUs themselves are built by "
                "`glide fmu build SPECIES --fmi 3`")

_TYPES = ("Real", "Integer", "Boolean", "String")


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _short(tag: str) -> str:
    """``{uri}Tag`` as ``prefix:Tag`` for messages."""
    if tag.startswith("{"):
        uri, local = tag[1:].split("}", 1)
        for p, u in NS.items():
            if u == uri:
                return f"{p}:{local}"
        return local
    return tag


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _an(word: str) -> str:
    """``word`` with its article: 'an input', 'a parameter'."""
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def _mib(n: float) -> str:
    return f"{n / 2**20:.3g} MiB"


def _num(x: float) -> str:
    """A float as the shortest text that reads back as the same double (``repr``)."""
    return repr(float(x))


# ---------------------------------------------------------------------------------------------------------------
# FMU model descriptions (read from the FMUs glide builds, and from those inside an .ssp it reads)


@dataclass(frozen=True)
class Variable:
    name: str
    type: str  # Real | Integer | Boolean | String | Enumeration
    causality: str
    variability: str
    unit: str | None
    description: str | None


@dataclass(frozen=True)
class FmuModel:
    """What an SSP needs of an FMU's modelDescription.xml."""

    fmi_version: str
    model_identifier: str
    model_name: str
    variables: dict  # name -> Variable
    units: dict  # name -> {exponent name: int, 'factor'/'offset': float}
    platforms: tuple  # binaries/<platform>/ folders holding the model identifier's library


def _parse_xml(data: bytes, where, member: str) -> ET.Element:
    """Parse untrusted XML: size-bounded, no DOCTYPE (no entities), errors naming the member and position."""
    if len(data) > MAX_XML_BYTES:
        raise DataFileError(where, f"{member} is {_mib(len(data))}, more than the {_mib(MAX_XML_BYTES)} glide "
                                   "reads of an XML file")
    from .io.xmlsafe import parse_untrusted

    return parse_untrusted(data, where, member)  # a DOCTYPE refused in any encoding (expat decodes first)


def _fmu_model(fmu_bytes: bytes, where, member: str) -> FmuModel:
    """The model description of an FMU (the archive given as bytes)."""
    try:
        with zipfile.ZipFile(io.BytesIO(fmu_bytes)) as z:
            try:
                info = z.getinfo("modelDescription.xml")
            except KeyError:
                raise DataFileError(where, f"{member} has no modelDescription.xml: it is not an FMU") from None
            if info.file_size > MAX_XML_BYTES:
                raise DataFileError(where, f"{member}: modelDescription.xml is larger than {_mib(MAX_XML_BYTES)}")
            data = z.read(info)
            names = z.namelist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError, NotImplementedError):
        raise DataFileError(where, f"{member} is not a readable zip archive: it is not an FMU") from None
    root = _parse_xml(data, where, f"{member}/modelDescription.xml")
    md = f"{member}/modelDescription.xml"
    if root.tag != "fmiModelDescription":
        raise DataFileError(where, f"{md}: the root element is <{_short(root.tag)}>, not <fmiModelDescription>")
    version = root.get("fmiVersion", "")
    if not version.startswith("2."):
        what = "an FMI 3.0 FMU" if version.startswith("3.") else f"fmiVersion {_shown(version)}"
        raise DataFileError(where, f"{md}: {what}; SSP 1.0 and libcosim run FMI 2.0 co-simulation FMUs only")
    cs = root.find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        raise DataFileError(where, f"{md}: no <CoSimulation modelIdentifier=...>: libcosim runs co-simulation "
                                   "FMUs only")
    model_id = cs.get("modelIdentifier")
    platforms = tuple(sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") == 2
                              and n.rsplit("/", 1)[1] in (f"{model_id}.so", f"{model_id}.dll", f"{model_id}.dylib")}))
    if not platforms:
        raise DataFileError(where, f"{member} has no binaries/<platform>/{model_id}.so, .dll or .dylib: no host can "
                                   "load it")
    units = {}
    for u in root.iterfind("UnitDefinitions/Unit"):
        base = u.find("BaseUnit")
        units[u.get("name", "")] = {} if base is None else dict(base.attrib)
    variables = {}
    for sv in root.iterfind("ModelVariables/ScalarVariable"):
        kind = next((c for c in sv if c.tag in _TYPES + ("Enumeration",)), None)
        name = sv.get("name")
        if not name or kind is None:
            raise DataFileError(where, f"{md}: a <ScalarVariable> without a name or a type element")
        variables[name] = Variable(name, kind.tag, sv.get("causality", "local"), sv.get("variability", "continuous"),
                                   kind.get("unit"), sv.get("description"))
    return FmuModel(version, model_id, root.get("modelName", ""), variables, units, platforms)


# ---------------------------------------------------------------------------------------------------------------
# writing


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
    from .analysis.equilibria import equilibria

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
    from .checks import launch_velocity, positive
    from .fmu.build import build_fmu
    from .fmu.spec import model_spec
    from .species import get_species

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
    sp = get_species(species)
    sid = sp.id  # a checked name: safe in file and component names
    spec = model_spec(sp, data_dir)
    defaults, experiment = spec["defaults"], spec["default_experiment"]
    physical = not defaults["rescaled"]
    step = step if step is not None else (0.01 if controller else float(experiment["step_size"]))
    stop_time = stop_time if stop_time is not None else float(experiment["stop_time"])
    if controller and data_dir is not None and sp.base_dir is None:
        from .io.datadir import resolve_data_dir

        if resolve_data_dir(data_dir).resolve() != resolve_data_dir(None).resolve():
            raise ParameterError("--data with --controller: the PI design (glidecore.fmu.controller.design_pi) "
                                 "reads the default data folder only; give the folder as GLIDE_DATA=DIR instead")
    if launch is None:
        vx0, vz0 = (_held_launch(sp, data_dir, pitch, equilibrium, physical) if controller
                    else (defaults["vx0"], defaults["vz0"]))
    else:
        vx0, vz0 = launch
    target = ssp_target(out, ssp_filename(sid, controller, native))

    values = {}
    if physical:
        values.update({k: float(defaults[k]) for k in ("mass", "area", "chord")})
    values.update({"rho": float(defaults["rho"]), "g": float(defaults["g"]), "x0": 0.0, "z0": z0,
                   "vx0": vx0, "vz0": vz0, "rescaled": not physical, "strict": False})
    units = "SI units" if physical else "the paper's rescaled units"
    what = f"{sp.name}, {sp.latin}; data: {sp.citation}" if sp.latin else f"{sp.name}; data: {sp.citation}"
    with tempfile.TemporaryDirectory(prefix="glide_ssp_") as tmp:
        tmp = Path(tmp)
        # the package's glider carries the package's parameter values as its defaults (the .ssv and its
        # ParameterBinding say the same): importers that do not apply the binding (fmpy.ssp, ecospy without a
        # parameter set) run the same system as libcosim, which does (issue 32)
        overrides = dict(values)
        if native:
            from .fmu.native import build_native_fmu

            glider_fmu = build_native_fmu(sp, 2, tmp, data_dir, overrides=overrides)
        else:
            glider_fmu = build_fmu(sp, 2, tmp, data_dir, overrides=overrides)
        parts = []
        glider_data = glider_fmu.read_bytes()
        gmodel = _fmu_model(glider_data, glider_fmu, glider_fmu.name)
        if not controller:
            values["pitch"] = pitch
        gpart = _Part(GLIDER, f"resources/{glider_fmu.name}", glider_data, gmodel, values,
                      f"glide FMU of {what} ({'native, generated C' if native else 'Python-based'}, FMI 2 "
                      f"co-simulation), in {units}")
        parts.append(gpart)
        connections = ()
        description = f"glide {sid}: one glider with pitch {math.degrees(pitch):g} deg, in {units}"
        if controller:
            from .fmu.controller import build_controller, design_pi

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
            parts.append(_Part(CONTROLLER, f"resources/{ctl_fmu.name}", cdata, cmodel, cvalues,
                               f"PI pitch controller holding {hold}: pitch = trim + kp e + ki integral e, "
                               f"e = gamma - gamma_ref; designed with python-control, closed-loop poles "
                               + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in design.closed_loop_poles)
                               + f"; co-simulated at step {step:g}, largest |z| {max(design.discrete_poles_abs):.6f}"))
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
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            for member, data in members.items():
                kind = zipfile.ZIP_STORED if member.endswith(".fmu") else zipfile.ZIP_DEFLATED
                z.writestr(zipfile.ZipInfo(member, date_time=(1980, 1, 1, 0, 0, 0)), data, compress_type=kind)
        archive = buf.getvalue()
        _read_archive(archive, target, tmp / "check")  # what glide writes passes glide's own check
    return write_atomic(target, archive)


# ---------------------------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True)
class SspComponent:
    name: str
    source: str
    fmi_version: str
    model_identifier: str
    platforms: tuple  # the FMU's binaries: linux64, win64, ...
    connectors: dict  # name -> (kind, type, unit)
    parameters: dict  # name -> value (float, int, bool or str)
    parameter_set: str | None  # the .ssv member (None: inline)

    def as_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "fmi_version": self.fmi_version,
                "model_identifier": self.model_identifier, "platforms": list(self.platforms),
                "parameter_set": self.parameter_set,
                "connectors": {k: {"kind": a, "type": b, "unit": c} for k, (a, b, c) in self.connectors.items()},
                "parameters": dict(self.parameters)}


@dataclass(frozen=True)
class SspInfo:
    """An .ssp as glide read and checked it."""

    path: str
    name: str
    version: str
    components: tuple
    connections: tuple  # ((start element, start connector), (end element, end connector)), ...
    start_time: float
    stop_time: float | None
    step: float | None  # from the OSP annotation; None: give from_ssp_file a step size

    def component(self, name: str) -> SspComponent:
        return next(c for c in self.components if c.name == name)

    def as_dict(self) -> dict:
        return {"path": self.path, "name": self.name, "ssp_version": self.version,
                "components": [c.as_dict() for c in self.components],
                "connections": [{"from": f"{a}.{b}", "to": f"{c}.{d}"} for (a, b), (c, d) in self.connections],
                "start_time": self.start_time, "stop_time": self.stop_time, "step": self.step}


def read_ssp(path) -> SspInfo:
    """Read and check an ``.ssp`` file as libcosim would run it; DataFileError naming the element if it is not
    one glide (and libcosim) can run as written."""
    path = regular_input_file(path, "SSP package")
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise DataFileError(path, f"SSP package cannot be read ({exc.strerror or type(exc).__name__})") from None
    with tempfile.TemporaryDirectory(prefix="glide_ssp_read_") as tmp:
        return _read_archive(data, path, Path(tmp))


def _extract(data: bytes, where, folder: Path) -> dict:
    """Unpack the zip ``data`` into ``folder`` (every member resolved under it); returns member name -> path."""
    try:
        z = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError):
        raise DataFileError(where, "is not a zip archive (an .ssp is a zip with SystemStructure.ssd at its top)") \
            from None
    folder.mkdir(parents=True, exist_ok=True)
    out, total = {}, 0
    with z:
        infos = z.infolist()
        if len(infos) > MAX_MEMBERS:
            raise DataFileError(where, f"has {len(infos)} zip members, more than the {MAX_MEMBERS} glide reads")
        declared = sum(i.file_size for i in infos)
        if declared > MAX_UNPACKED_BYTES:  # counted before anything is unpacked
            raise DataFileError(where, f"unpacks to {_mib(declared)}, more than the {_mib(MAX_UNPACKED_BYTES)} glide "
                                       "unpacks")
        for info in infos:
            name = info.filename
            shown = _shown(name)
            if name in out or name.rstrip("/") in out:
                raise DataFileError(where, f"zip member {shown} appears twice")
            if "\\" in name or not name or name.startswith("/") or re.match(r"^[A-Za-z]:", name) \
                    or ".." in name.split("/"):
                raise DataFileError(where, f"zip member {shown} is not a relative name inside the package")
            if stat.S_ISLNK(info.external_attr >> 16):
                raise DataFileError(where, f"zip member {shown} is a symbolic link")
            try:
                dest = under(folder, name)
            except OutputError:
                raise DataFileError(where, f"zip member {shown} resolves outside the package's folder") from None
            total += info.file_size
            if info.file_size > 2**20 and info.file_size > MAX_RATIO * max(info.compress_size, 1):
                ratio = info.file_size / max(info.compress_size, 1)
                raise DataFileError(where, f"zip member {shown} unpacks {ratio:.0f} times its packed size, more than "
                                           f"the {MAX_RATIO}x glide unpacks (a zip bomb?)")
            if total > MAX_UNPACKED_BYTES:
                raise DataFileError(where, f"unpacks to more than {_mib(MAX_UNPACKED_BYTES)}")
            n = 0
            try:
                if info.is_dir():
                    dest.mkdir(parents=True, exist_ok=True)
                    out[name.rstrip("/")] = dest
                    continue
                dest.parent.mkdir(parents=True, exist_ok=True)
                with z.open(info) as src, open(dest, "xb") as dst:
                    while chunk := src.read(1 << 20):
                        n += len(chunk)
                        if n > info.file_size or total - info.file_size + n > MAX_UNPACKED_BYTES:
                            raise DataFileError(where, f"zip member {shown} unpacks to more than it declares")
                        dst.write(chunk)
            except (FileExistsError, NotADirectoryError, IsADirectoryError):
                raise DataFileError(where, f"zip member {shown} clashes with another member (a file and a folder "
                                           "of one name, or twice)") from None
            except (zipfile.BadZipFile, EOFError, ValueError, NotImplementedError, OSError) as exc:
                if isinstance(exc, GlideError):
                    raise
                raise DataFileError(where, f"zip member {shown} cannot be unpacked (corrupt or an unsupported "
                                           "compression)") from None
            out[name] = dest
    return out


class _Where:
    """The element path of a message: ``SystemStructure.ssd: ssd:System/ssd:Elements/ssd:Component 'glider'``."""

    def __init__(self, file, member: str, steps=()):
        self.file, self.member, self.steps = file, member, tuple(steps)

    def __truediv__(self, step: str) -> "_Where":
        return _Where(self.file, self.member, self.steps + (step,))

    def error(self, problem: str) -> DataFileError:
        return DataFileError(self.file, f"{self.member}: {'/'.join(self.steps)}: {problem}")


def _label(el: ET.Element, index: int | None = None) -> str:
    """``prefix:Tag 'name'`` (the name shown only when it is a plain identifier), else ``prefix:Tag #k``."""
    name = el.get("name")
    if name is not None and is_identifier(name):
        return f"{_short(el.tag)} {name!r}"
    return f"{_short(el.tag)}" + (f" #{index + 1}" if index is not None else "")


def _prefixes(data: bytes, where, member: str) -> None:
    """libcosim matches element names with their prefixes: SSP namespaces must be bound to ssd/ssc/ssv/osp."""
    try:
        for _, (prefix, uri) in ET.iterparse(io.BytesIO(data), events=("start-ns",)):
            for p, u in NS.items():
                if uri == u and prefix != p:
                    label = f"prefix {prefix!r}" if prefix else "the default namespace"
                    raise DataFileError(where, f"{member}: {label} is bound to the {p} namespace; libcosim reads "
                                               f"element names with their prefixes: write {p}:")
    except ET.ParseError as exc:
        line, col = getattr(exc, "position", (0, 0))
        raise DataFileError(where, f"{member} is not well-formed XML (line {line}, column {col})") from None


def _required(el: ET.Element, attr: str, at: _Where) -> str:
    value = el.get(attr)
    if value is None or value == "":
        raise at.error(f"the attribute {attr} is missing")
    return value


def _double(text: str, what: str, at: _Where) -> float:
    try:
        x = float(text)
    except (TypeError, ValueError):
        raise at.error(f"{what} {_shown(text)} is not a number") from None
    if not math.isfinite(x):
        raise at.error(f"{what} {_shown(text)} is not finite")
    return x


def _only(parent: ET.Element, prefix: str, tag: str, at: _Where, required: bool = True):
    found = parent.findall(_q(prefix, tag))
    if len(found) > 1:
        raise at.error(f"more than one {prefix}:{tag}")
    if not found and required:
        raise at.error(f"no {prefix}:{tag}")
    return found[0] if found else None


def _parameters(ps: ET.Element, model: FmuModel, at: _Where) -> dict:
    """The values of an ssv:ParameterSet, checked against the FMU the set is bound to."""
    if ps.tag != _q("ssv", "ParameterSet"):
        raise at.error(f"the parameter set is <{_short(ps.tag)}>, not <ssv:ParameterSet>")
    version = ps.get("version", "")
    if not re.fullmatch(r"1[.][0-9]+(-.*)?", version):
        raise at.error(f"ssv:ParameterSet version {_shown(version)}: glide and libcosim read SSP 1.0")
    _required(ps, "name", at / "ssv:ParameterSet")
    holder = _only(ps, "ssv", "Parameters", at / "ssv:ParameterSet")
    values = {}
    for i, p in enumerate(holder):
        here = at / "ssv:ParameterSet/ssv:Parameters" / _label(p, i)
        if p.tag != _q("ssv", "Parameter"):
            raise here.error("only ssv:Parameter elements belong in ssv:Parameters")
        name = _required(p, "name", here)
        var = model.variables.get(name)
        if var is None:
            raise here.error(f"the FMU has no variable {_shown(name)} (libcosim would skip it with only a warning)")
        if var.causality not in ("parameter", "input"):
            raise here.error(f"{var.name} is {_an(var.causality)} of the FMU, not a parameter or input (libcosim "
                             "would skip it with only a warning)")
        if name in values:
            raise here.error(f"{var.name} is set twice")
        kinds = [c for c in p if c.tag.startswith(f"{{{NS['ssv']}}}")]
        if len(kinds) != 1:
            raise here.error("needs exactly one value element (ssv:Real, ssv:Integer, ssv:Boolean or ssv:String)")
        kind = _short(kinds[0].tag).split(":", 1)[1]
        if kind not in _TYPES:
            raise here.error(f"ssv:{kind} values are not read by libcosim (it aborts on them)")
        if kind != var.type:
            raise here.error(f"ssv:{kind} for {var.name}, a {var.type} variable of the FMU (libcosim would skip it "
                             "with only a warning)")
        text = kinds[0].get("value")
        if text is None:
            raise (here / f"ssv:{kind}").error("the attribute value is missing")
        if kind == "Real":
            value = _double(text, "value", here / "ssv:Real")
            unit = kinds[0].get("unit")
            if unit is not None and var.unit is not None and unit != var.unit:
                raise (here / "ssv:Real").error(f"unit {_shown(unit)}, but the FMU's {var.name} is in {var.unit} "
                                                "(libcosim does not convert units)")
        elif kind == "Boolean":
            if text.strip() not in ("true", "false", "1", "0"):
                raise (here / "ssv:Boolean").error(f"value {_shown(text)} is not true, false, 1 or 0")
            value = text.strip() in ("true", "1")
        elif kind == "Integer":
            if not re.fullmatch(r"[+-]?[0-9]{1,10}", text.strip()):
                raise (here / "ssv:Integer").error(f"value {_shown(text)} is not a whole number")
            value = int(text)
        else:
            value = text
        values[name] = value
    return values


def _read_archive(data: bytes, where, folder: Path) -> SspInfo:
    files = _extract(data, where, folder)
    if SSD_NAME not in files:
        raise DataFileError(where, f"has no {SSD_NAME} at the top of the archive (the system structure libcosim "
                                   "reads)")

    def member_bytes(name: str) -> bytes:
        return files[name].read_bytes()

    ssd_bytes = member_bytes(SSD_NAME)
    root = _parse_xml(ssd_bytes, where, SSD_NAME)
    _prefixes(ssd_bytes, where, SSD_NAME)
    at = _Where(where, SSD_NAME, ["ssd:SystemStructureDescription"])
    if root.tag != _q("ssd", "SystemStructureDescription"):
        raise _Where(where, SSD_NAME).error(f"the root element is <{_short(root.tag)}>, not "
                                            "<ssd:SystemStructureDescription> of SSP 1.0")
    version = _required(root, "version", at)
    if not re.fullmatch(r"1[.][0-9]+(-.*)?", version):
        raise at.error(f"version {_shown(version)}: glide and libcosim read SSP 1.0 (version 1.x)")
    name = _required(root, "name", at)
    system = _only(root, "ssd", "System", at)
    sat = at / "ssd:System"
    _required(system, "name", sat)
    elements = _only(system, "ssd", "Elements", sat)
    components, models = [], {}
    for i, comp in enumerate(elements):
        cat = sat / "ssd:Elements" / _label(comp, i)
        if comp.tag != _q("ssd", "Component"):
            raise cat.error("libcosim reads FMU components only here (no nested systems or signal dictionaries)")
        cname = _required(comp, "name", cat)
        if not is_identifier(cname):
            raise cat.error(f"component name {_shown(cname)} is not a valid name: a letter, then letters, digits, "
                            "'_' or '-'")
        if cname in models:
            raise cat.error(f"a second component named {cname!r}")
        ctype = comp.get("type", FMU_TYPE)
        if ctype != FMU_TYPE:
            raise cat.error(f"type {_shown(ctype)}: libcosim runs FMUs ({FMU_TYPE}) only")
        if comp.get("implementation", "any") == "ModelExchange":
            raise cat.error("implementation ModelExchange: libcosim runs co-simulation FMUs only")
        source = _required(comp, "source", cat)
        if source not in files or not source.endswith(".fmu") or files[source].is_dir():
            raise cat.error(f"source {_shown(source)} is not an .fmu inside the package (give its path relative to "
                            f"{SSD_NAME}, e.g. resources/NAME.fmu)")
        model = _fmu_model(member_bytes(source), where, source)
        models[cname] = model
        connectors = {}
        holder = _only(comp, "ssd", "Connectors", cat, required=False)
        for j, c in enumerate([] if holder is None else holder):
            kat = cat / "ssd:Connectors" / _label(c, j)
            if c.tag != _q("ssd", "Connector"):
                raise kat.error("only ssd:Connector elements belong in ssd:Connectors")
            kname = _required(c, "name", kat)
            var = model.variables.get(kname)
            if var is None:
                raise kat.error(f"the FMU {source!r} has no variable {_shown(kname)}")
            kind = _required(c, "kind", kat)
            if kind != var.causality:
                raise kat.error(f"kind {_shown(kind)}, but {var.name} is {_an(var.causality)} of the FMU")
            types = [t for t in c if t.tag.startswith(f"{{{NS['ssc']}}}")]
            if len(types) != 1:
                raise kat.error("needs one type element (ssc:Real, ssc:Integer, ssc:Boolean or ssc:String): "
                                "libcosim refuses a connector without one")
            ttype = _short(types[0].tag).split(":", 1)[1]
            if ttype != var.type:
                raise kat.error(f"ssc:{ttype}, but {var.name} is a {var.type} variable of the FMU")
            if kname in connectors:
                raise kat.error(f"a second connector {var.name}")
            connectors[kname] = (kind, ttype, types[0].get("unit"))
        params, pset = {}, None
        bindings = _only(comp, "ssd", "ParameterBindings", cat, required=False)
        if bindings is not None:
            found = list(bindings)
            if len(found) > 1:
                raise (cat / "ssd:ParameterBindings").error("more than one ssd:ParameterBinding: libcosim applies "
                                                            "only the first; merge them into one parameter set")
            for b in found:
                bat = cat / "ssd:ParameterBindings" / _short(b.tag)
                if b.tag != _q("ssd", "ParameterBinding"):
                    raise bat.error("only ssd:ParameterBinding elements belong in ssd:ParameterBindings")
                if b.get("prefix"):
                    raise bat.error("a prefix: libcosim ignores prefixes and would apply the names as they are")
                if b.get("type", "application/x-ssp-parameter-set") != "application/x-ssp-parameter-set":
                    raise bat.error("type: only parameter sets (application/x-ssp-parameter-set) are read")
                src = b.get("source")
                if src is not None:
                    if src not in files or files[src].is_dir():
                        raise bat.error(f"source {_shown(src)} is not a file inside the package (give its path "
                                        f"relative to {SSD_NAME}, e.g. resources/NAME.ssv)")
                    ssv_bytes = member_bytes(src)
                    ps = _parse_xml(ssv_bytes, where, src)
                    _prefixes(ssv_bytes, where, src)
                    params, pset = _parameters(ps, model, _Where(where, src)), src
                else:
                    inline = _only(b, "ssd", "ParameterValues", bat)
                    sets = list(inline)
                    if len(sets) != 1:
                        raise (bat / "ssd:ParameterValues").error("needs one inline ssv:ParameterSet")
                    params = _parameters(sets[0], model, bat / "ssd:ParameterValues")
        components.append(SspComponent(cname, source, model.fmi_version, model.model_identifier, model.platforms,
                                       connectors, params, pset))
    if not components:
        raise (sat / "ssd:Elements").error("no component")
    by_name = {c.name: c for c in components}
    connections, fed = [], set()
    holder = _only(system, "ssd", "Connections", sat, required=False)
    for i, c in enumerate([] if holder is None else holder):
        cat = sat / "ssd:Connections" / f"ssd:Connection #{i + 1}"
        if c.tag != _q("ssd", "Connection"):
            raise cat.error("only ssd:Connection elements belong in ssd:Connections")
        ends = []
        for role, want in (("start", "output"), ("end", "input")):
            el = _required(c, f"{role}Element", cat)
            if el not in by_name:
                raise cat.error(f"{role}Element {_shown(el)} is not a component of the system")
            conn = _required(c, f"{role}Connector", cat)
            if conn not in by_name[el].connectors:
                raise cat.error(f"{role}Connector {_shown(conn)} is not a connector of {el!r} (libcosim needs every "
                                "connected variable declared as an ssd:Connector)")
            kind = by_name[el].connectors[conn][0]
            if kind != want:
                raise cat.error(f"{el}.{conn} is {_an(kind)}; a connection runs from an output to an input")
            ends.append((el, conn))
        (a, ca), (b, cb) = ends
        if by_name[a].connectors[ca][1] != by_name[b].connectors[cb][1]:
            raise cat.error(f"{a}.{ca} and {b}.{cb} have different types")
        if (b, cb) in fed:
            raise cat.error(f"{b}.{cb} is already fed by another connection")
        fed.add((b, cb))
        connections.append(((a, ca), (b, cb)))
    start, stop, step = 0.0, None, None
    exp = _only(root, "ssd", "DefaultExperiment", at, required=False)
    if exp is not None:
        eat = at / "ssd:DefaultExperiment"
        if exp.get("startTime") is not None:
            start = _double(exp.get("startTime"), "startTime", eat)
        if exp.get("stopTime") is not None:
            stop = _double(exp.get("stopTime"), "stopTime", eat)
            if stop <= start:
                raise eat.error(f"stopTime {stop:g} is not after startTime {start:g}")
        anns = _only(exp, "ssd", "Annotations", eat, required=False)
        for ann in [] if anns is None else anns:
            aat = eat / "ssd:Annotations/ssc:Annotation"
            if ann.tag != _q("ssc", "Annotation") or not ann.get("type"):
                raise aat.error("an annotation is an ssc:Annotation with a type")
            if ann.get("type") != OSP_ANNOTATION:
                continue
            alg = _only(ann, "osp", "Algorithm", aat)
            for a in alg:
                if a.tag != _q("osp", "FixedStepAlgorithm"):
                    raise (aat / "osp:Algorithm").error(f"<{_short(a.tag)}>: libcosim knows osp:FixedStepAlgorithm "
                                                        "only")
                step = _double(_required(a, "baseStepSize", aat / "osp:Algorithm/osp:FixedStepAlgorithm"),
                               "baseStepSize", aat / "osp:Algorithm/osp:FixedStepAlgorithm")
                if step <= 0:
                    raise (aat / "osp:Algorithm/osp:FixedStepAlgorithm").error(f"baseStepSize {step:g} is not "
                                                                               "positive")
    return SspInfo(str(where), name, version, tuple(components), tuple(connections), start, stop, step)


__all__ = ["build_ssp", "read_ssp", "ssp_filename", "ssp_target", "SspInfo", "SspComponent", "SSP_VERSION",
           "FMI3_REFUSED", "NS"]
