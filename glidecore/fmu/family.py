"""The FMI 2.0 co-simulation FMU of a Reynolds family (issue 33): its model file and its build.

The FMU is the species FMU (:mod:`glidecore.fmu.build`: pythonfmu, the runtime package copied whole, the C shim,
the completed modelDescription) with three differences:

* its model file ``resources/glide_model.json`` holds, instead of one pair of curves, the family's
  two-dimensional tables (``family``: each member's exact pieces in alpha and the weights' exact pieces in
  ln Re, :func:`glidecore.aero.reynolds_tables.family_tables`), their SHA-256 (``family_sha256``) and the
  animal's size (``size``: mass, area, chord, rho, mu, g); the FMU checks all three when it loads them
  (:meth:`glidecore.runtime.reynolds.ReynoldsTables.from_dict`, :func:`glidecore.runtime.reynolds.check_size`);
* its slave runs :class:`glidecore.runtime.reynolds.ReynoldsFmuModel` (CL, CD at Re = rho |v| c / mu, which
  is Re* |v-hat| in rescaled units): ``fmu_src/slave_fmi2.py`` with that one class named instead of
  ``core.FmuModel`` (:func:`family_script`);
* one more output, ``reynolds``; mass, area, chord, rho and g keep their meaning and set Re also when
  ``rescaled`` is true (mu is the model file's).
"""

from __future__ import annotations

import math

from .. import __version__
from ..errors import OutputError, ParameterError
from ..io.cache import content_hash
from ..io.jsonfile import dumps
from ..io.names import c_name
from ..io.output import output_folder
from .build import BuildPlan, _build, _fmu_src_dir, runtime_name
from .shim import shim_key
from .spec import UNITS, VARIABLES, _round, default_launch

#: the slave's lines that name the model class, and what a family's slave names instead
_IMPORT = "    from GLIDE_RUNTIME import core\n"
_MODEL = "core.FmuModel(spec, log=self._log)"
_DESCRIPTION = ('description = "glide: non-equilibrium glide of an animal glider (Yeaton, Socha & Ross 2017), pitch '
                'as input"')

#: the family FMU's variables: the species FMU's, CL and CD said to depend on Re, and the Reynolds number
FAMILY_VARIABLES = tuple(
    v if v[0] not in ("cl", "cd") else v[:6] + (f"{'lift' if v[0] == 'cl' else 'drag'} coefficient "
                                                f"{v[0].upper()}(alpha, Re) at the speed's Reynolds number",)
    for v in VARIABLES) + (("reynolds", "Real", "output", "continuous", None, None,
                            "chord Reynolds number rho |v| c / mu at which CL and CD are taken"),)


def family_script(fmi: int = 2) -> str:
    """The slave template of a family FMU: ``slave_fmi2.py`` running the family's model (each line it changes
    checked to be there exactly once, so that a changed template fails the build, not the FMU)."""
    if fmi != 2:
        raise ParameterError(f"a Reynolds family's FMU is FMI 2.0 co-simulation only, got fmi {fmi!r}")
    text = (_fmu_src_dir() / "slave_fmi2.py").read_text(encoding="utf-8")
    for anchor in (_IMPORT, _MODEL, _DESCRIPTION):
        if text.count(anchor) != 1:
            raise OutputError(f"fmu_src/slave_fmi2.py no longer has the line {anchor.strip()!r} once: the family "
                              "FMU's slave (glidecore/fmu/family.py) must follow it")
    return (text.replace(_IMPORT, _IMPORT + "    from GLIDE_RUNTIME import reynolds as glide_family\n")
            .replace(_MODEL, "glide_family.ReynoldsFmuModel(spec, log=self._log)")
            .replace(_DESCRIPTION, 'description = "glide: glide of an animal glider whose curves depend on the '
                                   'Reynolds number (a family of polars), pitch as input"'))


def family_spec(family, size, name: str | None = None, overrides: dict | None = None) -> dict:
    """Everything the FMU of ``family`` at ``size`` carries besides code, JSON-ready.

    Parameters
    ----------
    family : ReynoldsFamily
    size : glidecore.analysis.reynolds_glide.GliderSize
    name : str, optional
        The FMU's name (default the family's).
    overrides : dict, optional
        Start values of parameters (x0, z0, vx0, vz0, rescaled, strict, mass, ...), as :func:`glidecore.fmu.build_fmu`.
    """
    from ..aero.reynolds_tables import family_tables
    from ..analysis.reynolds_glide import GliderSize
    from ..runtime.reynolds import ReynoldsTables, check_size, tables_digest

    if not isinstance(size, GliderSize):
        raise ParameterError(f"size must be a GliderSize(mass, area, chord, rho, mu, g), got {type(size).__name__}")
    name = name or family.name or "family"
    tables = family_tables(family)
    table_dict = tables.as_dict()
    digest = tables_digest(table_dict)
    ReynoldsTables.from_dict(table_dict, digest)  # what the FMU will check, checked now
    sc = size.scales
    T, V = sc.time, sc.velocity
    lo, hi = tables.reynolds_range
    re_star = size.re_star
    speed = V if lo <= re_star <= hi else math.sqrt(lo * hi) / size.re_per_m_s  # a launch inside the Re range
    vx0, vz0 = default_launch(tables, speed)
    defaults = {"mass": size.mass, "area": size.area, "chord": size.chord, "rho": size.rho, "g": size.g, "x0": 0.0,
                "z0": 0.0, "vx0": vx0, "vz0": vz0, "rescaled": False, "strict": False}
    parameters = [v[0] for v in FAMILY_VARIABLES if v[2] == "parameter"]
    unknown = sorted(set(overrides or {}) - set(parameters))
    if unknown:
        raise ParameterError(f"no parameter named {unknown}; the parameters are {parameters}")
    defaults.update(overrides or {})
    variables = [{"name": n, "type": k, "causality": c, "variability": va, "unit": u, "display_unit": d,
                  "description": text, "start": defaults.get(n, 0.0 if k == "Real" else False)}
                 for n, k, c, va, u, d, text in FAMILY_VARIABLES]
    return {
        "glide_version": __version__,
        "species": {"id": name, "name": name, "latin": "", "citation": "", "kind": "reynolds family",
                    "note": f"Reynolds family of {len(family.reynolds)} members, Re "
                            + ", ".join(f"{r:g}" for r in family.reynolds)},
        "files": [], "recipe": None, "physical": None,
        "alpha_range_deg": [math.degrees(tables.alpha_min), math.degrees(tables.alpha_max)],
        "reynolds_range": [lo, hi],
        "family": table_dict,
        "family_sha256": digest,
        "size": check_size(size.as_dict()),
        "defaults": defaults,
        "default_experiment": {"stop_time": _round(30.0 * T), "step_size": 10.0 ** math.floor(math.log10(T / 20.0))},
        "variables": variables,
        "units": [{"name": n, "base": b, "display": d} for n, (b, d) in UNITS.items()],
    }


def fmu_filename(name: str) -> str:
    """``<name>_family_fmi2.fmu``."""
    return f"{c_name(name)}_family_fmi2.fmu"


def plan_family_fmu(family, size, name: str | None = None, overrides: dict | None = None) -> BuildPlan:
    """The family FMU as it would be built; its model identifier hashes version, code, tables and size."""
    spec = family_spec(family, size, name, overrides)
    rt = runtime_name()
    try:
        spec_text = dumps(spec, indent=1, nonfinite="error")
    except ValueError as exc:  # an override that is not a finite number
        raise ParameterError(f"the FMU of {spec['species']['id']}: {exc}") from None
    template = family_script(2)
    tag = content_hash(rt, template, spec_text, shim_key())
    model_id = f"glide_{c_name(spec['species']['id'])}_re_{tag}"
    script = template.replace("GLIDE_RUNTIME", rt).replace("GlideSlave", model_id)
    return BuildPlan(spec["species"]["id"], 2, spec, spec_text, rt, model_id, script)


def build_family_fmu(family, size, out_dir=".", name: str | None = None, overrides: dict | None = None,
                     filename: str | None = None):
    """Build the FMI 2.0 co-simulation FMU of ``family`` at ``size`` and return its path.

    Parameters
    ----------
    family : ReynoldsFamily
        CL(alpha, Re), CD(alpha, Re) (:func:`glidecore.analysis.reynolds.family_of` reads one from polars).
    size : glidecore.analysis.reynolds_glide.GliderSize
        Mass, area, chord, rho, mu, g: the parameters' defaults and the model file's size.
    out_dir : path-like
        Folder for ``<name>_family_fmi2.fmu`` (created if needed).
    name, overrides, filename
        The FMU's name (default the family's), start values of parameters, the file's name.
    """
    plan = plan_family_fmu(family, size, name, overrides)
    out = output_folder(out_dir)
    return _build(plan, out / (filename or fmu_filename(plan.species_id)))


__all__ = ["build_family_fmu", "family_spec", "plan_family_fmu", "family_script", "FAMILY_VARIABLES"]
