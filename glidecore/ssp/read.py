"""Reading an ``.ssp`` (glide's or hand-edited) as untrusted data, and the FMUs' model descriptions inside it.

:func:`read_ssp` bounds the archive's number of members and their unpacked sizes, resolves every member under a
temporary folder (:func:`glidecore.io.paths.under`: no absolute names, no ``..``, no links, no duplicates),
refuses XML with a DOCTYPE, and checks every element libcosim reads against the FMUs' model descriptions
(:func:`_fmu_model`, also used by the writer on the FMUs it packs); an error
(:class:`~glidecore.errors.DataFileError`) names the file, the member and the element.
"""

from __future__ import annotations

import io
import math
import re
import stat
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import DataFileError, GlideError, OutputError
from ..io.names import is_identifier
from ..io.paths import regular_input_file, under
from .names import FMU_TYPE, NS, OSP_ANNOTATION, SSD_NAME, _TYPES, _an, _mib, _q, _short, _shown


#: bounds on an .ssp that glide reads
MAX_MEMBERS = 1000
MAX_UNPACKED_BYTES = 256 * 2**20
#: the largest compression ratio of a member over 1 MiB (an FMU's binaries and XML pack 2-10x; a bomb 1000x)
MAX_RATIO = 100
MAX_XML_BYTES = 16 * 2**20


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
    from ..io.xmlsafe import parse_untrusted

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


@dataclass(frozen=True)
class SspComponent:
    """One component of an .ssp as glide read and checked it: its FMU (``source``, the member) and what that FMU
    is, its connectors and the parameter values bound to it (from ``parameter_set``, or inline)."""

    name: str
    source: str
    fmi_version: str
    model_identifier: str
    platforms: tuple  # the FMU's binaries: linux64, win64, ...
    connectors: dict  # name -> (kind, type, unit)
    parameters: dict  # name -> value (float, int, bool or str)
    parameter_set: str | None  # the .ssv member (None: inline)

    def as_dict(self) -> dict:
        """JSON-ready (``glide ssp check --json``)."""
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
        """The component named ``name`` (StopIteration if there is none)."""
        return next(c for c in self.components if c.name == name)

    def as_dict(self) -> dict:
        """JSON-ready (``glide ssp build --json``, ``glide ssp check --json``)."""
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
    """Unpack ``data`` (an .ssp read from ``where``) into ``folder`` and check it as libcosim would run it."""
    files = _extract(data, where, folder)
    if SSD_NAME not in files:
        raise DataFileError(where, f"has no {SSD_NAME} at the top of the archive (the system structure libcosim "
                                   "reads)")
    ssd_bytes = files[SSD_NAME].read_bytes()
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
    components = []
    for i, comp in enumerate(elements):
        components.append(_component(comp, sat / "ssd:Elements" / _label(comp, i), files, where,
                                     {c.name for c in components}))
    if not components:
        raise (sat / "ssd:Elements").error("no component")
    connections = _connections(system, sat, {c.name: c for c in components})
    start, stop, step = _experiment(root, at)
    return SspInfo(str(where), name, version, tuple(components), tuple(connections), start, stop, step)


def _component(comp: ET.Element, cat: _Where, files: dict, where, taken: set) -> SspComponent:
    """One ssd:Component (at ``cat``), its FMU read from the unpacked ``files``; ``taken``: the names before it."""
    if comp.tag != _q("ssd", "Component"):
        raise cat.error("libcosim reads FMU components only here (no nested systems or signal dictionaries)")
    cname = _required(comp, "name", cat)
    if not is_identifier(cname):
        raise cat.error(f"component name {_shown(cname)} is not a valid name: a letter, then letters, digits, "
                        "'_' or '-'")
    if cname in taken:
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
    model = _fmu_model(files[source].read_bytes(), where, source)
    connectors = _connectors(comp, cat, model, source)
    params, pset = _binding(comp, cat, model, files, where)
    return SspComponent(cname, source, model.fmi_version, model.model_identifier, model.platforms, connectors,
                        params, pset)


def _connectors(comp: ET.Element, cat: _Where, model: FmuModel, source: str) -> dict:
    """A component's ssd:Connectors, checked against its FMU: name -> (kind, type, unit)."""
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
    return connectors


def _binding(comp: ET.Element, cat: _Where, model: FmuModel, files: dict, where) -> tuple[dict, str | None]:
    """A component's parameter values and their .ssv member (None: inline, or no binding)."""
    params, pset = {}, None
    bindings = _only(comp, "ssd", "ParameterBindings", cat, required=False)
    if bindings is None:
        return params, pset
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
            ssv_bytes = files[src].read_bytes()
            ps = _parse_xml(ssv_bytes, where, src)
            _prefixes(ssv_bytes, where, src)
            params, pset = _parameters(ps, model, _Where(where, src)), src
        else:
            inline = _only(b, "ssd", "ParameterValues", bat)
            sets = list(inline)
            if len(sets) != 1:
                raise (bat / "ssd:ParameterValues").error("needs one inline ssv:ParameterSet")
            params = _parameters(sets[0], model, bat / "ssd:ParameterValues")
    return params, pset


def _connections(system: ET.Element, sat: _Where, by_name: dict) -> list:
    """The system's ssd:Connections, each from an output to an input of the same type, no input fed twice."""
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
    return connections


def _experiment(root: ET.Element, at: _Where) -> tuple[float, float | None, float | None]:
    """(start, stop, step) of the ssd:DefaultExperiment: the step from the OSP annotation (None: none given)."""
    start, stop, step = 0.0, None, None
    exp = _only(root, "ssd", "DefaultExperiment", at, required=False)
    if exp is None:
        return start, stop, step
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
        fat = aat / "osp:Algorithm/osp:FixedStepAlgorithm"
        for a in alg:
            if a.tag != _q("osp", "FixedStepAlgorithm"):
                raise (aat / "osp:Algorithm").error(f"<{_short(a.tag)}>: libcosim knows osp:FixedStepAlgorithm "
                                                    "only")
            step = _double(_required(a, "baseStepSize", fat), "baseStepSize", fat)
            if step <= 0:
                raise fat.error(f"baseStepSize {step:g} is not positive")
    return start, stop, step
