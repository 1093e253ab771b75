"""Build the Python-based glide FMUs: FMI 2.0 co-simulation (pythonfmu) and FMI 3.0 CS + ME (pythonfmu3).

An FMU holds, in ``resources/``:

* the slave script (``fmu_src/slave_fmi2.py`` or ``slave_fmi3.py``) as a
  module named ``glide_<species>[_fmi3]_<hash>``, with a class of the same
  name (the modelIdentifier);
* the runtime package ``glide_rt_<hash>``: a copy of the package :mod:`glidecore.runtime` as it is
  (core, slave_common, system, tables, stepping; numpy only). Both names carry a hash of the glide version and the content, so
  that two FMUs in one process never load each other's code (Python caches
  modules by name);
* ``glide_model.json``: the species' coefficient tables, valid range,
  physical defaults, provenance and variables (:func:`glidecore.fmu.spec.model_spec`).

The modelDescription written by the builders is then completed
(:mod:`glidecore.fmu.xml`): units with display units, descriptions, initial
values and ModelStructure, so that ``fmpy.validate_fmu`` finds nothing.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .. import __version__
from ..errors import OutputError, ParameterError
from ..io.cache import content_hash, entry, make_folder, seal, verified
from ..io.jsonfile import dumps
from ..io.names import c_name
from ..io.output import output_folder
from ..species import get_species
from .builder_imports import installed_builder
from .shim import shim_key, wrap_binary
from .spec import model_spec
from .xml import complete_model_description

FMI_VERSIONS = (2, 3)


def _glidecore_dir() -> Path:
    return Path(str(resources.files("glidecore")))


def _fmu_src_dir() -> Path:
    return Path(str(resources.files("glidecore.fmu_src")))


def runtime_sources() -> dict[str, str]:
    """The runtime package's files (name -> text): every module of :mod:`glidecore.runtime`, copied whole."""
    folder = _glidecore_dir() / "runtime"
    return {p.name: p.read_text(encoding="utf-8") for p in sorted(folder.glob("*.py"))}


def runtime_name() -> str:
    """Name of the runtime package of this glide version: ``glide_rt_<hash of version and sources>``."""
    src = runtime_sources()
    return f"glide_rt_{content_hash(__version__, *(k + v for k, v in sorted(src.items())))}"


def write_runtime_package(folder: Path) -> Path:
    """Write the runtime package into ``folder`` and return its path (``folder / runtime_name()``)."""
    pkg = Path(folder) / runtime_name()
    pkg.mkdir(parents=True, exist_ok=True)
    for name, text in runtime_sources().items():
        (pkg / name).write_text(text, encoding="utf-8")
    return pkg


def fmu_filename(species_id: str, fmi: int) -> str:
    """``<species>_fmi2.fmu`` or ``<species>_fmi3.fmu``: the names the reports use too (the native FMUs are
    ``<species>_native_fmi2.fmu`` and ``..._fmi3.fmu``)."""
    return f"{species_id}_fmi{fmi}.fmu"


@dataclass(frozen=True)
class BuildPlan:
    """What an FMU of a species will contain: its spec, slave script and names (decided before building)."""

    species_id: str
    fmi: int
    spec: dict
    spec_text: str
    runtime: str
    model_id: str
    script: str

    @property
    def filename(self) -> str:
        return fmu_filename(self.species_id, self.fmi)


def plan_fmu(species, fmi: int = 2, data_dir=None, overrides: dict | None = None) -> BuildPlan:
    """The FMU of ``species`` as it would be built: the model identifier hashes version, code and data, so a
    cache keyed on it is rebuilt exactly when the source or the data change."""
    if fmi not in FMI_VERSIONS:
        raise ParameterError(f"fmi must be 2 or 3, got {fmi!r}")
    sp = get_species(species)
    spec = model_spec(sp, data_dir, overrides)
    template = (_fmu_src_dir() / f"slave_fmi{fmi}.py").read_text(encoding="utf-8")
    rt = runtime_name()
    try:
        spec_text = dumps(spec, indent=1, nonfinite="error")
    except ValueError as exc:  # an override that is not a finite number
        raise ParameterError(f"the FMU of {sp.id}: {exc}") from None
    tag = content_hash(rt, template, spec_text, shim_key())
    model_id = f"glide_{c_name(sp.id)}{'_fmi3' if fmi == 3 else ''}_{tag}"
    script = template.replace("GLIDE_RUNTIME", rt).replace("GlideSlave", model_id)
    return BuildPlan(sp.id, fmi, spec, spec_text, rt, model_id, script)


def build_fmu(species, fmi: int = 2, out_dir=".", data_dir=None, overrides: dict | None = None,
              filename: str | None = None) -> Path:
    """Build the FMU of ``species`` and return its path.

    Parameters
    ----------
    species : str or Species
        A species id, or a species file (.csv / .toml) as accepted everywhere in glide.
    fmi : {2, 3}
        FMI 2.0 co-simulation (pythonfmu) or FMI 3.0 co-simulation and model exchange in one FMU
        (pythonfmu3).
    out_dir : path-like
        Folder for ``<species>_fmi2.fmu`` / ``<species>_fmi3.fmu`` (created if needed).
    data_dir : path-like, optional
        Data folder (default: the data installed with glide).
    overrides : dict, optional
        Start values of parameters to build in (names as in the FMU: vx0, z0, rescaled, ...).
    filename : str, optional
        Name of the FMU file (default ``<species>_fmi2.fmu`` or ``<species>_fmi3.fmu``).
    """
    plan = plan_fmu(species, fmi, data_dir, overrides)
    out = output_folder(out_dir)
    return _build(plan, out / (filename or plan.filename))


def _build(plan: BuildPlan, target: Path) -> Path:
    model_id, rt, fmi, spec = plan.model_id, plan.runtime, plan.fmi, plan.spec
    with tempfile.TemporaryDirectory(prefix="glide_fmu_") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        src.mkdir()
        (src / f"{model_id}.py").write_text(plan.script, encoding="utf-8")
        files = tmp / "files"
        files.mkdir()
        pkg = write_runtime_package(files)
        (files / "glide_model.json").write_text(plan.spec_text, encoding="utf-8")
        built = tmp / f"{model_id}.fmu"
        # apart from the pythonfmu(3) copies and slave modules of FMUs that ran in this process (builder_imports)
        with installed_builder(fmi, own_modules=(model_id, rt), build_dirs=(src, files)) as FmuBuilder:
            if fmi == 2:
                FmuBuilder.build_FMU(src / f"{model_id}.py", dest=built, project_files=[pkg, files / "glide_model.json"],
                                     canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                     canHandleVariableCommunicationStepSize=True, needsExecutionTool=True)
            else:
                FmuBuilder.build_FMU(src / f"{model_id}.py", dest=tmp, project_files=[pkg, files / "glide_model.json"],
                                     canGetAndSetFMUState=True, canSerializeFMUState=True,
                                     canHandleVariableCommunicationStepSize=True, needsExecutionTool=True)
        complete_model_description(built, spec, fmi)
        wrap_binary(built, fmi)  # the token check and error statuses in C (glidecore/fmu/shim.py)
        with zipfile.ZipFile(built) as z:
            if not any(n.startswith("binaries/") for n in z.namelist()):
                raise OutputError(f"the FMU built for {plan.species_id} has no binaries: pythonfmu's builder did "
                                  "not find its own; reinstall pythonfmu / pythonfmu3")
        # a fresh name of this build (mkstemp), never one a link could have been planted at (issue 30)
        fd, tmp_target = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.close(fd)
        shutil.move(str(built), tmp_target)  # onto a regular file of ours: replaced, nothing followed
        os.replace(tmp_target, target)
    return target


def build_all(fmi_versions=FMI_VERSIONS, out_dir=".", data_dir=None, species=None, progress: bool = False):
    """Build the FMUs of every built-in species (or of ``species``) for each FMI version; returns the paths."""
    from tqdm import tqdm

    from ..species import species_ids

    ids = list(species) if species else species_ids()
    jobs = [(s, v) for s in ids for v in fmi_versions]
    return [build_fmu(s, v, out_dir, data_dir) for s, v in tqdm(jobs, desc="FMUs", unit="FMU", disable=not progress)]


def cached_fmu(species, fmi: int = 2, data_dir=None, folder=None) -> Path:
    """The FMU of ``species``, built once per content (glide version, code, species data) and then reused."""
    plan = plan_fmu(species, fmi, data_dir)
    # in the cache: no link, no foreign folder on the way (else the private cache, one warning)
    target = (output_folder(folder) / plan.model_id / plan.filename if folder is not None
              else entry("fmus", plan.model_id, plan.filename))
    where = target.parent
    if not verified(target):  # missing, corrupt or not sealed by glide (then removed with a warning): build it
        output_folder(make_folder(where) if folder is None else where)
        seal(_build(plan, target))
    return target


__all__ = ["build_fmu", "build_all", "cached_fmu", "plan_fmu", "fmu_filename", "runtime_name",
           "write_runtime_package", "FMI_VERSIONS"]
