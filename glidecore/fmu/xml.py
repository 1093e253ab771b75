"""Complete the modelDescription.xml that pythonfmu and pythonfmu3 write, inside the built FMU.

The builders cannot express everything the FMI standard and ``fmpy.validate_fmu`` expect: pythonfmu has
no units at all and never writes ``ModelStructure/InitialUnknowns``; pythonfmu3 has units but no display
units. This module adds, from the variable table of :mod:`glidecore.fmu.spec`: the unit definitions (with
``deg`` as display unit of ``rad``), each variable's unit and display unit, and (FMI 2) the initial
unknowns. The FMU is rewritten through a temporary file.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path


def units_element(spec: dict) -> ET.Element:
    """The ``<UnitDefinitions>`` of an FMU's modelDescription from its spec's units (FMI 2 and 3 alike; the
    native FMUs' modelDescription uses it too)."""
    defs = ET.Element("UnitDefinitions")
    for u in spec["units"]:
        unit = ET.SubElement(defs, "Unit", name=u["name"])
        ET.SubElement(unit, "BaseUnit", {k: str(v) for k, v in u["base"].items()})
        for dname, factor in u["display"].items():
            ET.SubElement(unit, "DisplayUnit", name=dname, factor=repr(factor))
    return defs


def _fmi2(root: ET.Element, spec: dict) -> None:
    table = {v["name"]: v for v in spec["variables"]}
    old = root.find("UnitDefinitions")
    if old is not None:
        root.remove(old)
    anchor = root.find("CoSimulation")
    root.insert(list(root).index(anchor) + 1, units_element(spec))
    variables = list(root.find("ModelVariables"))
    unknowns = []
    for index, sv in enumerate(variables, start=1):
        v = table.get(sv.get("name"))
        if v is None:
            continue
        typed = sv[0]
        if v["unit"]:
            typed.set("unit", v["unit"])
            if v["display_unit"]:
                typed.set("displayUnit", v["display_unit"])
        if v["causality"] == "output":
            sv.attrib.pop("initial", None)  # calculated: the outputs follow from the parameters
            typed.attrib.pop("start", None)
            unknowns.append(index)
    structure = root.find("ModelStructure")
    for tag in ("Derivatives", "InitialUnknowns"):
        node = structure.find(tag)
        if node is not None:
            structure.remove(node)
    if unknowns:
        init = ET.SubElement(structure, "InitialUnknowns")
        for i in unknowns:
            ET.SubElement(init, "Unknown", index=str(i))


def _fmi3(root: ET.Element, spec: dict) -> None:
    table = {v["name"]: v for v in spec["variables"]}
    defs = root.find("UnitDefinitions")
    if defs is not None:
        for unit in defs.findall("Unit"):
            u = next((x for x in spec["units"] if x["name"] == unit.get("name")), None)
            if u is not None:
                for dname, factor in u["display"].items():
                    ET.SubElement(unit, "DisplayUnit", name=dname, factor=repr(factor))
    for var in root.find("ModelVariables"):
        v = table.get(var.get("name"))
        if v is not None and v["display_unit"]:
            var.set("displayUnit", v["display_unit"])


def deflated(item: zipfile.ZipInfo) -> zipfile.ZipInfo:
    """A copy of a zip member's header that deflates its data (pythonfmu stores its binaries and sources
    uncompressed: deflating halves a Python FMU; FMI allows deflate and store alike)."""
    out = zipfile.ZipInfo(item.filename, date_time=item.date_time)
    out.external_attr, out.create_system = item.external_attr, item.create_system
    out.compress_type = zipfile.ZIP_DEFLATED
    return out


def complete_model_description(fmu: Path, spec: dict, fmi: int) -> None:
    """Rewrite ``fmu``'s modelDescription.xml with units, display units and initial unknowns."""
    fmu = Path(fmu)
    with zipfile.ZipFile(fmu) as zin:
        root = ET.fromstring(zin.read("modelDescription.xml"))
        (_fmi2 if fmi == 2 else _fmi3)(root, spec)
        ET.indent(root, "  ")
        xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
        fd, tmp = tempfile.mkstemp(suffix=".fmu", dir=fmu.parent)
        os.close(fd)
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = xml if item.filename == "modelDescription.xml" else zin.read(item.filename)
                zout.writestr(deflated(item), data)
    os.chmod(tmp, 0o644)  # mkstemp makes it private; an FMU is an ordinary file to share
    shutil.move(tmp, fmu)
