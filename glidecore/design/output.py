"""The designed curves as a species of their own: a TOML species file and its CSV, with provenance.

The CSV holds ``alpha_deg,cl,cd`` every ``[curves] sample_step_deg`` over the design range (17 significant
digits); the species file fits them as a quintic interpolating spline (``smoothing = "interpolate"``), so
every glide command reads the design as it reads any user species, and the verification analyses that
spline, not the optimiser's curves. The species file carries the design's provenance as TOML comments (the
design file's name and SHA-256, the base, the solver's numbers and the verification table) and in its
``source`` and ``note``; ``<id>_design.json`` beside it has all of it as data, and ``design.toml`` is the
design file itself.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

from .. import __version__
from ..io.output import output_folder, write_atomic
from ..io.paths import under
from .curves import sample_grid

DEG = 180.0 / math.pi


def _toml_string(text: str) -> str:
    """A TOML basic string of ``text`` (quotes, backslashes and control characters escaped)."""
    out = []
    for ch in text:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _comment(text: str) -> str:
    """Text as TOML comment lines (one '# ' per line; nothing of it can end the comment)."""
    lines = str(text).replace("\r", "").split("\n")
    return "\n".join("# " + "".join(c if c >= " " or c == "\t" else " " for c in ln) for ln in lines)


def curves_points(model, step_deg: float, path=None):
    """The points of :func:`curves_csv` (``alpha_deg``, ``cl``, ``cd``) as glide reads them from that CSV, without
    the file: 17 significant digits give every number back exactly. A
    :class:`~glidecore.aero.fitting.RawCurves` (``path``, the CSV, names it in messages)."""
    import numpy as np

    from ..aero.fitting import RawCurves

    a = sample_grid(model.alpha_min, model.alpha_max, step_deg)
    cl, cd = model.clcd(a)
    alpha = np.array([float(x) for x in a * DEG])
    return RawCurves(alpha, np.array([float(y) for y in cl]), alpha, np.array([float(z) for z in cd]),
                     [] if path is None else [Path(path)])


def curves_csv(model, step_deg: float) -> str:
    """``alpha_deg,cl,cd`` of ``model`` every ``step_deg`` over its range, exact to 17 digits."""
    raw = curves_points(model, step_deg)
    buf = io.StringIO()
    buf.write("alpha_deg,cl,cd\n")
    for x, y, z in zip(raw.lift_alpha_deg, raw.lift, raw.drag):
        buf.write(f"{x:.17g},{y:.17g},{z:.17g}\n")
    return buf.getvalue()


def physical_table(base_species) -> dict | None:
    """The base species' physical sizes as a species file's [physical] table (None if it has none)."""
    if base_species is None:
        return None
    try:
        ph = base_species.physical_defaults()
    except Exception:  # noqa: BLE001  no sizes: the design is rescaled only
        return None
    out = {"chord_cm": ph.chord * 100.0, "epsilon": ph.epsilon}
    if ph.mass is not None and ph.area is not None:
        out["mass_g"] = ph.mass * 1000.0
        out["area_cm2"] = ph.area * 1e4
    return out


def species_table(spec, model, base_species) -> dict:
    """The species table of a design (the keys of a species file, :mod:`glidecore.species.files`): what
    :func:`species_toml` writes and :func:`designed_species` builds the Species from."""
    lo, hi = model.alpha_range_deg
    note = (f"Designed by glide {__version__} (glide design) from the design file {Path(spec.path).name} (SHA-256 "
            f"{spec.sha256[:16]}...), base {spec.base_label()}: {spec.description}"[:3900])
    t = {"id": spec.name, "name": spec.name.replace('_', ' ') + ' (designed)',
         "source": 'glide design, ' + Path(spec.path).name, "kind": "user data", "note": note,
         "data": {"table": spec.name + '.csv'},
         "fit": {"degree": 5, "smoothing": "interpolate", "range_deg": [lo, hi]}}
    ph = physical_table(base_species)
    if ph:
        t["physical"] = ph
    return t


def species_toml(spec, model, base_species, summary_lines: list[str]) -> str:
    """The species file of a design (see the module docstring): :func:`species_table` with the provenance."""
    t = species_table(spec, model, base_species)
    fit = t["fit"]
    lines = [
        _comment(f"A glider designed by `glide design` (glide {__version__}). Its curves are the base's plus smooth "
                 f"B-spline corrections\nthat place the design's targets; {spec.name}.csv holds them every "
                 f"{spec.curves['sample_step_deg']:g} deg, fitted below as an\ninterpolating quintic spline. "
                 f"Provenance: design.toml (the design file) and {spec.name}_design.json (all numbers)."),
        "#",
        _comment("design file: " + Path(spec.path).name + f"  sha256 {spec.sha256}"),
        _comment("base: " + spec.base_label()),
        *[_comment(s) for s in summary_lines],
        "",
        *[f"{k} = {_toml_string(t[k])}" for k in ("id", "name", "source", "kind", "note")],
        "",
        "[data]",
        f"table = {_toml_string(t['data']['table'])}",
        "",
        "[fit]",
        f"degree = {fit['degree']:d}",
        f"smoothing = {_toml_string(fit['smoothing'])}",
        f"range_deg = [{fit['range_deg'][0]!r}, {fit['range_deg'][1]!r}]",
    ]
    if "physical" in t:
        lines += ["", "[physical]"] + [f"{k} = {v!r}" for k, v in t["physical"].items()]
    return "\n".join(lines) + "\n"


def write_species(folder: Path, spec, model, base_species, summary_lines: list[str]) -> Path:
    """Write ``<id>.csv``, ``<id>.toml`` and ``design.toml`` into ``folder``; returns the species file."""
    folder = output_folder(folder)
    write_atomic(under(folder, f"{spec.name}.csv"), curves_csv(model, spec.curves["sample_step_deg"]))
    if spec.text:
        write_atomic(under(folder, "design.toml"), spec.text)
    return write_atomic(under(folder, f"{spec.name}.toml"), species_toml(spec, model, base_species, summary_lines))


def designed_species(path, spec, model, base_species, points=None):
    """The Species of the design that :func:`write_species` writes at ``path``, made in memory: from
    :func:`species_table` and the points of :func:`curves_points` (or ``points``, the same), fitted as loading
    the file (:func:`glidecore.species.load_species_file`) fits them; no file is read (nor need it exist)."""
    from ..species.files import species_from_table

    p = Path(path).resolve()
    sp = species_from_table(species_table(spec, model, base_species), p, p.parent)
    sp.file = p
    if points is None:
        points = curves_points(model, spec.curves["sample_step_deg"], p.parent / sp.recipe.files[0])
    sp.fit_points(points)
    return sp


def fold_summary(rows) -> list[str]:
    """The verification table as comment lines (target: achieved, met)."""
    return [f"  {r.target}: {r.what}: wanted {r.wanted}, achieved {r.achieved}, {'met' if r.met else 'NOT MET'}"
            for r in rows]


def as_table(rows) -> str:
    """The verification rows as a plain-text table: target | what | wanted | achieved | met."""
    cols = [("target", [r.target for r in rows]), ("check", [r.what for r in rows]),
            ("wanted", [r.wanted for r in rows]), ("achieved", [r.achieved for r in rows]),
            ("met", ["yes" if r.met else "NO" for r in rows])]
    widths = [min(max(len(h), *(len(x) for x in v)) if v else len(h), 60) for h, v in cols]
    out = ["  ".join(h.ljust(w) for (h, _), w in zip(cols, widths))]
    out.append("  ".join("-" * w for w in widths))
    for i in range(len(rows)):
        out.append("  ".join(str(v[i])[:w].ljust(w) for (_, v), w in zip(cols, widths)))
    return "\n".join(out)


def extras_lines(extras: list[dict]) -> list[str]:
    return [f"  {e['name']}: {e['value']:.4f} {e['unit']}" for e in extras]


__all__ = ["curves_csv", "curves_points", "species_table", "species_toml", "write_species",
           "designed_species", "as_table", "physical_table"]
