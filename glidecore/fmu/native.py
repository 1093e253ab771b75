"""Native FMUs: the glide model in C, compiled with the system C compiler (no Python inside).

:func:`build_native_fmu` writes ``<species>_native_fmi2.fmu`` (FMI 2.0) or ``<species>_native_fmi3.fmu``
(FMI 3.0), each for co-simulation and model exchange, whose binary (``binaries/linux64/<id>.so``, FMI 3
``binaries/x86_64-linux/``; with mingw-w64 installed also the win64 DLL) depends on libc and libm only.

**One binary per FMI version and platform, not per species.** The C is the same for every species; only the
tables differ. So the binary is compiled once (:func:`shared_binary`), kept in glide's cache under the hash of
its C sources, its generated header, the compiler and its flags and the platform, and every species' FMU
carries a copy of it under the species' model identifier (FMI 2 wants the file named so). The binary reads the
species' tables at instantiation from ``resources/glide_tables.bin`` (:func:`tables_file`; the format and the
checks are in ``fmu_src/native/glide_tables.h``): a species' FMU is a zip of the cached binary, its tables, the
modelDescription and the sources, made in milliseconds once the binary is cached.

**The tables are untrusted input.** The GUID (FMI 2) and the instantiation token (FMI 3) are the tables' hash
(:func:`token_of`: the first 16 bytes of the SHA-256 of the file, as a UUID): the binary computes the hash of
the file it reads and refuses to instantiate unless it equals the token the master passes from the
modelDescription, so an altered table, a table of another species or build, or a modelDescription of another
build is refused (fmi2Instantiate returns NULL, FMI 3's instantiate functions NULL, with the reason sent to the
logger). Then the size (at most 8 MiB; exactly the size its counts give), every count (1 to 4096 pieces, 1 to 64
coefficients a piece), the flags and every number (finite; breakpoints strictly increasing; a data range) are
checked before use.

The FMU holds:

* ``resources/glide_tables.bin``: the species' coefficient tables (the exact piecewise polynomials of
  :mod:`glidecore.runtime.tables`: breakpoints and coefficients, as IEEE doubles, evaluated in C by binary
  search and Horner's rule), the valid range and the defaults;
* ``sources/glide_model.h`` (generated once per FMI version: the value references, the order of
  :data:`glidecore.fmu.spec.VARIABLES` as in the Python FMU, then der(x), der(z), der(vx), der(vz); and the
  binary's id, which the tables name), ``glide_core.h``, ``glide_tables.h``, ``glide_values.h``,
  ``glide_instance.h`` and ``fmi2_glide.c`` or ``fmi3_glide.c`` (from ``fmu_src/native/``): the model, a C port
  of ``glidecore/runtime/core.py`` and ``glidecore/runtime/stepping.py`` operation for operation; the tables'
  reader and checks; the variables by value reference; the instance (modes, logging, values, FMU states) shared
  by both APIs; and the FMI 2 or FMI 3 C API written for glide (its signatures and the glue to the instance);
  with the FMI headers (from fmpy's ``c-code`` folder, the standard's release headers), so that any tool can
  compile the FMU's binary from ``sources/`` (FMI 2 ``<SourceFiles>`` in the modelDescription, FMI 3
  ``sources/buildDescription.xml``: the one source file, ``fmi<n>_glide.c``, which includes the headers from
  ``sources/``); the binary so built reads the same ``resources/``;
* ``modelDescription.xml`` with the variables, units and display units of the Python FMU, the model
  structure (outputs, derivatives, initial unknowns) and three event indicators (the ground, both ends
  of the data range); FMI 3 with the value references of the Python-based FMI 3 FMU.

The compiler is ``$CC`` or ``cc``, with ``-std=c99 -Wall -Wextra -Werror -O2 -ffp-contract=off`` (no
fused multiply-add, so that the C arithmetic is the Python arithmetic); the win64 DLL is cross-built with
``x86_64-w64-mingw32-gcc`` (Debian package ``gcc-mingw-w64-x86-64``) when it is installed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import struct
import subprocess
import tempfile
import uuid
import zipfile
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

from .. import __version__
from ..errors import OutputError, ParameterError
from ..io.jsonfile import canonical
from ..io.names import c_name
from ..kernels import find_compiler
from ..kernels.header import C_FLAGS
from .spec import VARIABLES, model_spec

STATES = ("x", "z", "vx", "vz")
CFLAGS = C_FLAGS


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


#: the C sources of the native FMU in fmu_src/native/, besides fmi<n>_glide.c
CORE_SOURCES = ("glide_core.h", "glide_tables.h", "glide_values.h", "glide_instance.h")
#: the tables file in the FMU's resources, and its format (fmu_src/native/glide_tables.h says the layout)
TABLES_FILE = "glide_tables.bin"
TABLES_FORMAT = 1
TABLES_MAGIC = b"GLIDETBL"


def _vr_lines(fmi: int) -> list[str]:
    return [f"#define VR_{name} {vr}" for name, vr in value_references(fmi).items()]


def _source_texts(fmi: int) -> list[str]:
    """Name and text of every C source the binary is compiled from (but glide_model.h)."""
    return [name + "\0" + (native_dir() / name).read_text(encoding="utf-8")
            for name in (*CORE_SOURCES, f"fmi{fmi}_glide.c")]


def binary_id(fmi: int) -> str:
    """16 hex digits naming the C of the FMI ``fmi`` binary: the hash of its sources, its value references and
    the tables format. The binary has it compiled in and refuses tables that name another."""
    from ..io.cache import content_hash

    return content_hash(f"glide native binary, tables format {TABLES_FORMAT}", str(fmi), *_source_texts(fmi),
                        *_vr_lines(fmi), digits=16)


def model_header(fmi: int = 2) -> str:
    """``glide_model.h`` of the shared binary (the same for every species): the tables are read at run time
    (``GLIDE_RUNTIME_TABLES``), the binary's id (:func:`binary_id`) and the value references."""
    return "\n".join([f"/* generated by glide {__version__}: the native FMU's value references (FMI {fmi}); the "
                      "species' tables are read at instantiation from resources/" + TABLES_FILE + " */",
                      "#ifndef GLIDE_MODEL_H", "#define GLIDE_MODEL_H", "", "#define GLIDE_RUNTIME_TABLES 1",
                      f'#define GLIDE_BINARY_ID "{binary_id(fmi)}"', *_vr_lines(fmi), "", "#endif", ""])


def tables_file(spec: dict, fmi: int) -> bytes:
    """The species' ``resources/glide_tables.bin`` for the FMI ``fmi`` binary: the header (magic, format, FMI
    version, binary id, the counts, the flags, the data range, the defaults) and the tables' doubles, all
    little-endian (layout: ``fmu_src/native/glide_tables.h``). The doubles are the Python tables' bit for bit."""
    co, d = spec["coefficients"], spec["defaults"]
    lift, drag = co["lift"], co["drag"]
    lo = float("-inf") if co["alpha_min"] is None else float(co["alpha_min"])
    hi = float("inf") if co["alpha_max"] is None else float(co["alpha_max"])
    head = TABLES_MAGIC + struct.pack("<II", TABLES_FORMAT, fmi) + binary_id(fmi).encode("ascii")
    head += struct.pack("<4I", len(lift["coeffs"]), len(lift["coeffs"][0]), len(drag["coeffs"]),
                        len(drag["coeffs"][0]))
    head += struct.pack("<4I", 0 if spec["physical"] is None else 1, int(bool(d["rescaled"])),
                        int(bool(d["strict"])), 0)
    head += struct.pack("<2d", lo, hi)
    head += struct.pack("<9d", *(float(d[n]) for n in ("mass", "area", "chord", "rho", "g", "x0", "z0", "vx0",
                                                         "vz0")))
    values = []
    for table in (lift, drag):
        values += [float(b) for b in table["breaks"]] + [float(c) for row in table["coeffs"] for c in row]
    return head + struct.pack(f"<{len(values)}d", *values)


def token_of(tables: bytes) -> str:
    """The GUID / instantiation token of an FMU with these tables: the first 16 bytes of their SHA-256 as a UUID
    (what the binary computes from the file it reads, glide_tables.h's glide_token_of)."""
    return str(uuid.UUID(bytes=hashlib.sha256(tables).digest()[:16]))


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
    cc = find_compiler()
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
SUFFIX = {"linux": ".so", "windows": ".dll"}


def write_sources(folder: Path, fmi: int) -> Path:
    """The FMU's ``sources/`` into ``folder`` (created): the C sources, the generated ``glide_model.h``, the FMI
    headers and, FMI 3, ``buildDescription.xml`` (whose model identifier is that of the FMU: written by the
    build)."""
    include, _ = fmi_headers(fmi)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "glide_model.h").write_text(model_header(fmi), encoding="utf-8")
    for name in (*CORE_SOURCES, f"fmi{fmi}_glide.c"):
        shutil.copyfile(native_dir() / name, folder / name)
    for h in HEADERS[fmi]:
        shutil.copyfile(include / h, folder / h)
    return folder


def _compiler_id(cc: str) -> str:
    """The compiler as the cache key sees it: its path, and the size and time of the file it resolves to (a
    reinstalled compiler is another key)."""
    path = shutil.which(cc) or cc
    try:
        st = os.stat(path)
        return f"{os.path.realpath(path)}:{st.st_size}:{st.st_mtime_ns}"
    except OSError:
        return path


def binary_key(fmi: int, platform: str = "linux") -> str:
    """The cache key of the shared binary: the hash of its C sources and generated header, the FMI headers,
    the compiler and its flags, and the platform."""
    from ..io.cache import content_hash

    include, _ = fmi_headers(fmi)
    cc = compiler() if platform == "linux" else MINGW
    return content_hash(__version__, model_header(fmi), *_source_texts(fmi),
                        *((include / h).read_text(encoding="utf-8") for h in HEADERS[fmi]), " ".join(CFLAGS),
                        _compiler_id(cc), platform, digits=16)


def shared_binary(fmi: int = 2, platform: str = "linux") -> Path:
    """The native FMU binary of FMI ``fmi`` for ``platform`` ("linux", or "windows": cross-built with mingw-w64),
    compiled once and kept in glide's cache (``$GLIDE_CACHE/native-binary``, sealed like every cached file,
    :mod:`glidecore.io.cache`) under :func:`binary_key`: the one binary every species' FMU carries. Its seal is
    checked on every call (a binary replaced in the cache is refused with one warning and compiled again), not
    remembered. Raises OutputError when no compiler is found or compilation fails."""
    from ..io.cache import entry, make_folder, seal, verified
    from ..io.output import write_atomic

    if fmi not in (2, 3):
        raise ParameterError(f"fmi must be 2 or 3, got {fmi!r}")
    if platform not in SUFFIX:
        raise ParameterError(f"platform must be linux or windows, got {platform!r}")
    key = binary_key(fmi, platform)
    path = entry("native-binary", f"glide_fmi{fmi}_{platform}_{key}{SUFFIX[platform]}")
    if not verified(path):  # missing, corrupt or not sealed by glide (then removed with a warning): compile it
        include, _ = fmi_headers(fmi)
        with tempfile.TemporaryDirectory(prefix="glide_native_") as tmp:
            src = write_sources(Path(tmp) / "sources", fmi)
            out = Path(tmp) / f"glide{SUFFIX[platform]}"
            compile_shared(src, out, include, fmi, cc=None if platform == "linux" else MINGW)
            make_folder(path.parent)
            write_atomic(path, out.read_bytes())
        seal(path)
    return path


def build_native_fmu(species, fmi: int = 2, out_dir=".", data_dir=None, overrides: dict | None = None,
                     windows: bool | None = None) -> Path:
    """Package the native FMU of ``species`` around the shared binary (:func:`shared_binary`, compiled on the
    first call for this FMI version and platform) and the species' tables; returns its path.

    ``fmi`` is 2 or 3; ``out_dir`` is created; the FMU is ``<id>_native_fmi<fmi>.fmu``. ``windows``: also
    carry the win64 binary, cross-built with mingw-w64 (``x86_64-w64-mingw32-gcc``; default: when it is
    installed). Raises OutputError when no compiler is found or compilation fails.
    """
    if fmi not in (2, 3):
        raise ParameterError(f"fmi must be 2 or 3, got {fmi!r}")
    from ..io.output import output_folder

    spec = model_spec(species, data_dir, overrides)
    sid = spec["species"]["id"]
    model_id = f"glide_{c_name(sid)}_native" + ("_fmi3" if fmi == 3 else "")
    tables = tables_file(spec, fmi)
    token = token_of(tables)
    if windows is None:
        windows = shutil.which(MINGW) is not None
    binaries = {f"binaries/{PLATFORMS[fmi]['linux']}/{model_id}.so": shared_binary(fmi, "linux")}
    if windows:
        binaries[f"binaries/{PLATFORMS[fmi]['windows']}/{model_id}.dll"] = shared_binary(fmi, "windows")
    out = output_folder(out_dir)
    target = out / f"{sid}_native_fmi{fmi}.fmu"
    xml = model_description(spec, model_id, token) if fmi == 2 else model_description_fmi3(spec, model_id, token)
    with tempfile.TemporaryDirectory(prefix="glide_native_") as tmp:
        src = write_sources(Path(tmp) / "sources", fmi)
        if fmi == 3:
            (src / "buildDescription.xml").write_bytes(build_description(model_id))
        fd, part = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=out)
        os.close(fd)
        try:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", xml)
                for name, path in binaries.items():  # the cached binary under the species' model identifier
                    # (deflate's fastest level: most of a build's time is compressing the binaries, and level 6
                    # saves only 7 % more of their size at 2.7 times the time)
                    z.write(path, name, compresslevel=1)
                z.writestr(f"resources/{TABLES_FILE}", tables)
                for p in sorted(src.iterdir()):
                    z.write(p, f"sources/{p.name}")
            os.chmod(part, 0o644)
            os.replace(part, target)
        except BaseException:
            Path(part).unlink(missing_ok=True)
            raise
    return target


def cached_native_fmu(species, fmi: int = 2, data_dir=None, folder=None, windows: bool | None = None) -> Path:
    """The native FMU of ``species``, built once per content (glide version, the binary's key, the species'
    model and defaults, whether it carries the win64 binary) in ``folder`` (default ``$GLIDE_CACHE/native`` or
    ``~/.cache/glide/native``): the one build that the report, the scenarios, the design switch and the tests
    share. ``windows``: as :func:`build_native_fmu` (default: with the win64 binary when mingw-w64 is
    installed)."""
    from ..io.cache import content_hash, entry, make_folder, seal, verified

    if windows is None:
        windows = shutil.which(MINGW) is not None
    spec = model_spec(species, data_dir)
    platforms = ("linux", "windows") if windows else ("linux",)
    key = content_hash(__version__, *(binary_key(fmi, p) for p in platforms), canonical(spec),
                       build_description("").decode("utf-8"), "win64" if windows else "")
    sid = spec["species"]["id"]
    name = (f"{sid}_fmi{fmi}_{key}", f"{sid}_native_fmi{fmi}.fmu")
    # in the cache: no link, no foreign folder on the way (else the private cache, one warning)
    target = Path(folder).joinpath(*name) if folder is not None else entry("native", *name)
    if not verified(target):  # missing, corrupt or not sealed by glide (then removed with a warning): build it
        if folder is None:
            make_folder(target.parent)
        seal(build_native_fmu(species, fmi, target.parent, data_dir, windows=windows))
    return target
