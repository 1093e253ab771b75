"""glide as a Modelica library: one package per species, equations instead of binaries.

:func:`write_modelica` writes ``<out_dir>/Glide_<id>/package.mo``, a Modelica package (plain Modelica 3,
no Modelica Standard Library) with

* ``Coefficients.CL``, ``CD`` (held at the ends of the data range) and ``dCL``, ``dCD``, ``d2CL``,
  ``d2CD``: the exact piecewise polynomials of the native FMU (:mod:`glidecore.modelica.generate`);
* ``glideAngle(vx, vz)`` = -atan2(vz, vx), from ``atan``;
* ``Glider``: ``pitch`` as input; the FMU's parameters (mass, area, chord, rho, g, x0, z0, vx0, vz0,
  rescaled) and outputs (x, z, vx, vz, v, gamma, alpha, cl, cd, ax, az, lift, drag, in_range), SI units;
* ``Examples.Glide`` (constant pitch) and ``Examples.ClosedLoop`` (glide's PI pitch controller holding an
  equilibrium, :mod:`glidecore.modelica.design`).

:mod:`glidecore.modelica.compilers` drives two pure-Python Modelica compilers on such a package: pymoca
with CasADi (in this Python) and the ``modelica`` package (Python >= 3.12, in a virtual environment of its
own, through :mod:`glidecore.modelica.modelica_runner`).
"""

from __future__ import annotations

from pathlib import Path

from .generate import package_name, package_text

__all__ = ["write_modelica", "package_name", "package_text", "modelica_package"]


def modelica_package(species, data_dir=None) -> tuple[str, str]:
    """(package name, text of its ``package.mo``) of ``species`` (an id, a species file or a Species)."""
    from ..fmu.spec import model_spec
    from ..species import get_species
    from .design import closed_loop_design

    sp = get_species(species)
    spec = model_spec(sp, data_dir)
    loop = closed_loop_design(sp, data_dir, sized=not spec["defaults"]["rescaled"])
    return package_name(spec["species"]["id"]), package_text(spec, loop)


def write_modelica(species, out_dir, data_dir=None) -> Path:
    """Write the Modelica package of ``species`` as ``<out_dir>/Glide_<id>/package.mo``; returns that path.

    ``out_dir`` is created if needed; the file is written atomically (a temporary name, then renamed) and
    always lies under ``out_dir``.
    """
    from ..io.output import output_folder, write_atomic
    from ..io.paths import under

    from ..errors import OutputError
    from .generate import ID_LINE

    name, text = modelica_package(species, data_dir)
    out = output_folder(out_dir)
    folder = under(out, name)
    folder.mkdir(exist_ok=True)
    target = under(out, name, "package.mo")
    mine = next(ln for ln in text.splitlines() if ln.startswith(ID_LINE))[len(ID_LINE):]
    other = _written_for(target, ID_LINE)
    if other is not None and other != mine:
        import re

        # the file's own line is shown only when it reads as a species id: never another file's content
        shown = repr(other) if re.fullmatch(r"[A-Za-z0-9_\-]{1,64}", other) else "another species"
        raise OutputError(f"{str(target)!r} is the package of species {shown}, and species {mine!r} maps to the "
                          f"same Modelica name {name}: give one of them another id, or use another --out")
    return write_atomic(target, text)


def _written_for(path: Path, marker: str) -> str | None:
    """The species id an existing package.mo was written for (its first lines), or None."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            for _ in range(5):
                line = fh.readline()
                if line.startswith(marker):
                    return line[len(marker):].strip()
    except OSError:
        pass
    return None
