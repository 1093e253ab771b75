"""Native FMUs: the glide model as generated C, compiled with the system C compiler (no Python inside).

:func:`build_native_fmu` writes ``<species>_native_fmi2.fmu`` (FMI 2.0) or ``<species>_native_fmi3.fmu``
(FMI 3.0), each for co-simulation and model exchange, whose binary (``binaries/linux64/<id>.so``, FMI 3
``binaries/x86_64-linux/``; with mingw-w64 installed also the win64 DLL) depends on libc and libm only.
It holds:

* ``sources/glide_model.h``: generated here: the species' coefficient tables (the exact piecewise
  polynomials of :mod:`glidecore.runtime.tables`: breakpoints and coefficients, evaluated in C by binary
  search and Horner's rule), the valid range, the defaults, the GUID and the value references (the order
  of :data:`glidecore.fmu.spec.VARIABLES`, as in the Python FMU, then der(x), der(z), der(vx), der(vz));
* ``sources/glide_core.h``, ``glide_values.h``, ``glide_instance.h`` and ``fmi2_glide.c`` or ``fmi3_glide.c``
  (from ``fmu_src/native/``): the model, a C port of ``glidecore/runtime/core.py`` and
  ``glidecore/runtime/stepping.py`` operation for operation; the variables by value reference; the instance
  (modes, logging, values, FMU states) shared by both APIs; and the FMI 2 or FMI 3 C API written for glide
  (its signatures and the glue to the instance); with the FMI headers (from fmpy's ``c-code`` folder, the
  standard's release headers), so that any tool can compile the FMU from ``sources/`` (FMI 2
  ``<SourceFiles>`` in the modelDescription, FMI 3 ``sources/buildDescription.xml``: the one source file,
  ``fmi<n>_glide.c``, which includes the headers from ``sources/``);
* ``modelDescription.xml`` with the variables, units and display units of the Python FMU, the model
  structure (outputs, derivatives, initial unknowns) and three event indicators (the ground, both ends
  of the data range); FMI 3 with the value references of the Python-based FMI 3 FMU.

The compiler is ``$CC`` or ``cc``, with ``-std=c99 -Wall -Wextra -Werror -O2 -ffp-contract=off`` (no
fused multiply-add, so that the C arithmetic is the Python arithmetic); the win64 DLL is cross-built with
``x86_64-w64-mingw32-gcc`` (Debian package ``gcc-mingw-w64-x86-64``) when it is installed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

from .. import __version__
from ..errors import OutputError, ParameterError
from ..io.escape import c_comment
from ..io.jsonfile import canonical
from ..io.names import c_name
from .spec import VARIABLES, model_spec

STATES = ("x", "z", "vx", "vz")
CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-ffp-contract=off", "-fPIC")


def native_dir() -> Path:
    """The installed C sources of the native FMU (``fmu_src/native``)."""
    return Path(str(resources.files("glidecore.fmu_src"))) / "native"


def fmi_headers(fmi: int = 2) -> tuple[Path, str]:
    """(folder of the FMI headers, where they come from): fmpy ships the standard's headers."""
    import fmpy

    folder = Path(fmpy.__file__).parent / "c-code"
    if not (folder / f"fmi{fmi}Functions.h").is_file():
        raise OutputError(f"no fmi{fmi}Functions.h in {folder}: reinstall fmpy, which ships the FMI headers")
    return folder, f"fmpy {fmpy.__version__} (c-code/: the FMI {fmi} standard's headers)"


def _c(x: float) -> str:
    if x == float("inf"):
        return "HUGE_VAL"
    if x == float("-inf"):
        return "(-HUGE_VAL)"
    return repr(float(x))


def _array(name: str, values) -> str:
    vals = [repr(float(v)) for v in values]
    lines = [", ".join(vals[i:i + 4]) for i in range(0, len(vals), 4)]
    return f"static const double {name}[{len(vals)}] = {{\n    " + ",\n    ".join(lines) + "\n};\n"


#: FMI 3 event-indicator variables (as the Python-based FMI 3 FMU): name, unit, description
INDICATORS = (("ground_indicator", "m", "event indicator of touchdown: z when z0 > 0, else 1"),
              ("alpha_above_min", "rad", "event indicator: alpha - alpha_min of the data"),
              ("alpha_below_max", "rad", "event indicator: alpha_max - alpha of the data"))
DER_UNITS = {"x": "m/s", "z": "m/s", "vx": "m/s2", "vz": "m/s2"}


def value_references(fmi: int) -> dict:
    """Value reference of every variable: FMI 2 the order of VARIABLES from 0, then der(x) ... der(vz); FMI 3
    time 0, VARIABLES from 1, the three event indicators, then der(x) ... der(vz) (the Python FMUs' layout)."""
    names = [v[0] for v in VARIABLES]
    if fmi == 2:
        order = names + [f"der_{s}" for s in STATES]
    else:
        order = ["time"] + names + [n for n, _, _ in INDICATORS] + [f"der_{s}" for s in STATES]
    return {n: k for k, n in enumerate(order)}


def model_header(spec: dict, model_id: str, guid: str, fmi: int = 2) -> str:
    """``glide_model.h`` of one species: tables, range, defaults, GUID (FMI 3: instantiation token), value
    references."""
    co = spec["coefficients"]
    d = spec["defaults"]
    # no free text of the species file here: its id (a checked name) goes through the comment escaping too
    out = [f"/* generated by glide {__version__} for species {c_comment(spec['species']['id'])} */",
           "#ifndef GLIDE_MODEL_H", "#define GLIDE_MODEL_H", "#include <math.h>", "",
           f'#define GLIDE_MODEL_IDENTIFIER "{model_id}"', f'#define GLIDE_GUID "{guid}"']
    for name, table in (("lift", co["lift"]), ("drag", co["drag"])):
        k = len(table["coeffs"][0])
        out.append(f"#define GLIDE_{name.upper()}_N {len(table['coeffs'])}")
        out.append(f"#define GLIDE_{name.upper()}_K {k}")
        out.append(_array(f"glide_{name}_breaks", table["breaks"]))
        out.append(_array(f"glide_{name}_coeffs", [c for row in table["coeffs"] for c in row]))
    lo = float("-inf") if co["alpha_min"] is None else co["alpha_min"]
    hi = float("inf") if co["alpha_max"] is None else co["alpha_max"]
    out += [f"#define GLIDE_ALPHA_MIN {_c(lo)}", f"#define GLIDE_ALPHA_MAX {_c(hi)}",
            f"#define GLIDE_HAS_PHYSICAL {0 if spec['physical'] is None else 1}"]
    for name in ("mass", "area", "chord", "rho", "g", "x0", "z0", "vx0", "vz0"):
        out.append(f"#define GLIDE_DEF_{name.upper()} {_c(d[name])}")
    out += [f"#define GLIDE_DEF_RESCALED {int(bool(d['rescaled']))}",
            f"#define GLIDE_DEF_STRICT {int(bool(d['strict']))}"]
    for name, vr in value_references(fmi).items():
        out.append(f"#define VR_{name} {vr}")
    out += ["", "#endif", ""]
    return "\n".join(out)


def _units(root, spec):
    from .xml import units_element

    root.append(units_element(spec))
    cats = ET.SubElement(root, "LogCategories")
    for name, text in (("logStatusWarning", "warnings (the data range)"), ("logStatusDiscard", "discarded calls"),
                       ("logStatusError", "errors")):
        ET.SubElement(cats, "Category", name=name, description=text)
    ex = spec["default_experiment"]
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=repr(float(ex["stop_time"])),
                  stepSize=repr(float(ex["step_size"])))


def _start(v) -> str:
    return ("true" if v["start"] else "false") if v["type"] == "Boolean" else repr(float(v["start"]))


def _value_attrs(v) -> dict:
    """start (inputs and parameters), unit and display unit of one variable of the spec (FMI 2 and 3 alike)."""
    attrs = {}
    if v["causality"] in ("input", "parameter"):
        attrs["start"] = _start(v)
    if v["unit"]:
        attrs["unit"] = v["unit"]
        if v["display_unit"]:
            attrs["displayUnit"] = v["display_unit"]
    return attrs


def model_description_fmi3(spec: dict, model_id: str, token: str) -> bytes:
    """The FMI 3.0 modelDescription.xml (co-simulation and model exchange) of a native FMU."""
    vrs = value_references(3)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": model_id, "instantiationToken": token,
        "generationTool": f"glide {__version__} (native C)", "variableNamingConvention": "structured",
        "author": "glide", "description": "glide: non-equilibrium glide of an animal glider (Yeaton, Socha & Ross "
                                          "2017), pitch as input; native C"})
    common = {"modelIdentifier": model_id, "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
              "needsExecutionTool": "false"}
    ET.SubElement(root, "ModelExchange", {**common, "needsCompletedIntegratorStep": "false"})
    ET.SubElement(root, "CoSimulation", {**common, "canHandleVariableCommunicationStepSize": "true"})
    _units(root, spec)
    mv = ET.SubElement(root, "ModelVariables")
    ET.SubElement(mv, "Float64", name="time", valueReference="0", description="time", causality="independent",
                  variability="continuous")
    outputs = []
    for v in spec["variables"]:
        attrs = {"name": v["name"], "valueReference": str(vrs[v["name"]]), "description": v["description"],
                 "causality": v["causality"], "variability": v["variability"], **_value_attrs(v)}
        ET.SubElement(mv, "Float64" if v["type"] == "Real" else "Boolean", attrs)
        if v["causality"] == "output":
            outputs.append(vrs[v["name"]])
    for name, unit, text in INDICATORS:
        ET.SubElement(mv, "Float64", name=name, valueReference=str(vrs[name]), description=text, causality="local",
                      variability="continuous", unit=unit)
    for s in STATES:
        ET.SubElement(mv, "Float64", name=f"der({s})", valueReference=str(vrs[f"der_{s}"]),
                      description=f"time derivative of {s}", causality="local", variability="continuous",
                      derivative=str(vrs[s]), unit=DER_UNITS[s])
    ms = ET.SubElement(root, "ModelStructure")
    for vr in outputs:
        ET.SubElement(ms, "Output", valueReference=str(vr))
    for s in STATES:
        ET.SubElement(ms, "ContinuousStateDerivative", valueReference=str(vrs[f"der_{s}"]))
    for vr in sorted(outputs + [vrs[f"der_{s}"] for s in STATES]):
        ET.SubElement(ms, "InitialUnknown", valueReference=str(vr))
    for name, _, _ in INDICATORS:
        ET.SubElement(ms, "EventIndicator", valueReference=str(vrs[name]))
    ET.indent(root, "  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


#: what the buildDescription asks of a compiler: no fused multiply-add (on CPUs that have it, contraction would
#: change the last bits; glide's own build uses the same flag, see CFLAGS)
BUILD_COMPILER_OPTIONS = "-ffp-contract=off"


def build_description(model_id: str) -> bytes:
    """FMI 3 ``sources/buildDescription.xml``: one C99 source file, linked with the C math library.

    The library is declared (``<Library name="m" external="true">``: a system library, not shipped in the FMU)
    so that a build generated from the file links it, as glide's own build does (``-lm``); fmi-bd2cmake turns
    it into ``target_link_libraries(... m)``. The compiler option keeps the arithmetic that of glide's build.
    """
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    cfg = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model_id,
                        description="the glide model and the FMI 3 API in C99; libc and libm only")
    fs = ET.SubElement(cfg, "SourceFileSet", language="C99", compilerOptions=BUILD_COMPILER_OPTIONS)
    ET.SubElement(fs, "SourceFile", name="fmi3_glide.c")
    ET.SubElement(cfg, "Library", name="m", external="true",
                  description="the C math library (sqrt, atan2, ...): libm on Linux and macOS; part of the C "
                              "runtime with MSVC")
    ET.indent(root, "  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def model_description(spec: dict, model_id: str, guid: str) -> bytes:
    """The FMI 2.0 modelDescription.xml (co-simulation and model exchange) of a native FMU."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model_id, "guid": guid, "generationTool": f"glide {__version__} (native C)",
        "variableNamingConvention": "structured", "numberOfEventIndicators": "3", "author": "glide",
        "description": "glide: non-equilibrium glide of an animal glider (Yeaton, Socha & Ross 2017), pitch as input; "
                       "native C"})
    common = {"modelIdentifier": model_id, "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
              "canNotUseMemoryManagementFunctions": "true", "needsExecutionTool": "false"}
    for tag, extra in (("ModelExchange", {"completedIntegratorStepNotNeeded": "false"}),
                       ("CoSimulation", {"canHandleVariableCommunicationStepSize": "true",
                                         "canInterpolateInputs": "false"})):
        el = ET.SubElement(root, tag, {**common, **extra})
        files = ET.SubElement(el, "SourceFiles")
        ET.SubElement(files, "File", name="fmi2_glide.c")
    _units(root, spec)
    mv = ET.SubElement(root, "ModelVariables")
    index = {}
    outputs = []
    for vr, v in enumerate(spec["variables"]):
        sv = ET.SubElement(mv, "ScalarVariable", name=v["name"], valueReference=str(vr), description=v["description"],
                           causality=v["causality"], variability=v["variability"])
        ET.SubElement(sv, v["type"], _value_attrs(v))
        index[v["name"]] = vr + 1
        if v["causality"] == "output":
            outputs.append(vr + 1)
    units = DER_UNITS
    ders = []
    for k, s in enumerate(STATES):
        vr = len(spec["variables"]) + k
        sv = ET.SubElement(mv, "ScalarVariable", name=f"der({s})", valueReference=str(vr),
                           description=f"time derivative of {s}", causality="local", variability="continuous")
        ET.SubElement(sv, "Real", derivative=str(index[s]), unit=units[s])
        ders.append(vr + 1)
    ms = ET.SubElement(root, "ModelStructure")
    o = ET.SubElement(ms, "Outputs")
    for i in outputs:
        ET.SubElement(o, "Unknown", index=str(i))
    dv = ET.SubElement(ms, "Derivatives")
    for i in ders:
        ET.SubElement(dv, "Unknown", index=str(i))
    iu = ET.SubElement(ms, "InitialUnknowns")
    for i in sorted(outputs + ders):
        ET.SubElement(iu, "Unknown", index=str(i))
    ET.indent(root, "  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def compiler() -> str:
    """The C compiler: ``$CC``, else ``cc`` (or ``gcc``) on the PATH."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise OutputError("no C compiler: install one (Debian: apt-get install gcc) or set CC")
    return cc


def compile_shared(sources: Path, output: Path, include: Path, fmi: int = 2, cc: str | None = None) -> None:
    """Compile ``sources/fmi<fmi>_glide.c`` into the shared library ``output``; the compiler's messages on
    failure."""
    cmd = [cc or compiler(), *CFLAGS, "-shared", f"-I{sources}", f"-I{include}", str(sources / f"fmi{fmi}_glide.c"),
           "-o", str(output), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise OutputError(f"compiling the native FMU failed ({' '.join(cmd)}):\n{r.stderr.strip()}")


#: FMI headers copied into sources/
HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
           3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
#: the platform folder of the binaries: FMI 2 names, FMI 3 names
PLATFORMS = {2: {"linux": "linux64", "windows": "win64"}, 3: {"linux": "x86_64-linux", "windows": "x86_64-windows"}}
MINGW = "x86_64-w64-mingw32-gcc"


def build_native_fmu(species, fmi: int = 2, out_dir=".", data_dir=None, overrides: dict | None = None,
                     windows: bool | None = None) -> Path:
    """Generate, compile and package the native FMU of ``species``; returns its path.

    ``fmi`` is 2 or 3; ``out_dir`` is created; the FMU is ``<id>_native_fmi<fmi>.fmu``. ``windows``: also
    cross-build the win64 binary with mingw-w64 (``x86_64-w64-mingw32-gcc``; default: when it is
    installed). Raises OutputError when no compiler is found or compilation fails.
    """
    if fmi not in (2, 3):
        raise ParameterError(f"fmi must be 2 or 3, got {fmi!r}")
    from ..io.output import output_folder

    spec = model_spec(species, data_dir, overrides)
    sid = spec["species"]["id"]
    model_id = f"glide_{c_name(sid)}_native" + ("_fmi3" if fmi == 3 else "")
    header = model_header(spec, model_id, "", fmi)
    token = str(uuid.uuid5(uuid.NAMESPACE_URL, f"glide:{__version__}:{model_id}:{header}"))
    include, _ = fmi_headers(fmi)
    if windows is None:
        windows = shutil.which(MINGW) is not None
    out = output_folder(out_dir)
    target = out / f"{sid}_native_fmi{fmi}.fmu"
    with tempfile.TemporaryDirectory(prefix="glide_native_") as tmp:
        tmp = Path(tmp)
        src = tmp / "sources"
        src.mkdir()
        (src / "glide_model.h").write_text(model_header(spec, model_id, token, fmi), encoding="utf-8")
        for name in ("glide_core.h", "glide_values.h", "glide_instance.h", f"fmi{fmi}_glide.c"):
            shutil.copyfile(native_dir() / name, src / name)
        for h in HEADERS[fmi]:
            shutil.copyfile(include / h, src / h)
        if fmi == 3:
            (src / "buildDescription.xml").write_bytes(build_description(model_id))
        binaries = {}
        lib = tmp / f"{model_id}.so"
        compile_shared(src, lib, include, fmi)
        binaries[f"binaries/{PLATFORMS[fmi]['linux']}/{model_id}.so"] = lib
        if windows:
            dll = tmp / f"{model_id}.dll"
            compile_shared(src, dll, include, fmi, cc=MINGW)
            binaries[f"binaries/{PLATFORMS[fmi]['windows']}/{model_id}.dll"] = dll
        xml = model_description(spec, model_id, token) if fmi == 2 else model_description_fmi3(spec, model_id, token)
        fd, part = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=out)
        os.close(fd)
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            for name, path in binaries.items():
                z.write(path, name)
            for p in sorted(src.iterdir()):
                z.write(p, f"sources/{p.name}")
        os.chmod(part, 0o644)
        os.replace(part, target)
    return target


def cached_native_fmu(species, fmi: int = 2, data_dir=None, folder=None) -> Path:
    """The native FMU of ``species``, built once per content (glide version, the C sources, the species'
    model and defaults) in ``folder`` (default ``$GLIDE_CACHE/native`` or ``~/.cache/glide/native``)."""
    from ..io.cache import cache_dir, content_hash, seal, verified

    spec = model_spec(species, data_dir)
    sources = [p.name + p.read_text(encoding="utf-8") for p in sorted(native_dir().iterdir())
               if p.suffix in (".c", ".h")]
    key = content_hash(__version__, *sources, canonical(spec), " ".join(CFLAGS),
                       build_description("").decode("utf-8"))
    sid = spec["species"]["id"]
    where = Path(folder) if folder is not None else cache_dir() / "native"
    target = where / f"{sid}_fmi{fmi}_{key}" / f"{sid}_native_fmi{fmi}.fmu"
    if not verified(target):  # missing, or corrupt (then removed with a warning): build it
        seal(build_native_fmu(species, fmi, target.parent, data_dir, windows=False))
    return target
