"""HTML reports, one per species, rendered with jinja2 from the templates installed with glide.

The templates live in the repository's top-level ``templates/`` folder, which
is installed as the package data ``glidecore.templates`` (read with
:mod:`importlib.resources`), so ``glide report`` works from a wheel install in
any directory. Figures are embedded as base64 PNG so that each report is one
self-contained file. Every file is written to a temporary name in the output
folder and renamed into place, so an interrupted run never leaves a
half-written page.
"""

from __future__ import annotations

import base64
import json
import logging
from importlib import resources
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape

from ..analysis.bifurcation import critical_points
from ..errors import GlideError
from ..io.output import output_folder, write_atomic
from ..species import REGISTRY, get_species
from .plotting import bifurcation_figure, coefficient_figure, figure_png

log = logging.getLogger(__name__)


def template_dir() -> Path:
    """The folder of the installed report templates."""
    return Path(str(resources.files("glidecore.templates")))


def _env() -> Environment:
    return Environment(loader=FileSystemLoader(str(template_dir())), autoescape=select_autoescape(["html", "j2"]),
                       undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)


def _png_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def species_context(sp, data_dir=None) -> dict:
    """Everything a species report shows, as plain data (the same ``as_dict`` output as the CLI's JSON)."""
    summary = sp.as_dict(data_dir)
    model = sp.coefficients(data_dir)
    bd = critical_points(model)
    d = bd.as_dict()
    return {"summary": summary, "coefficient_plot": _png_uri(figure_png(coefficient_figure(model, sp.name))),
            "bifurcation_plot": _png_uri(figure_png(bifurcation_figure(bd, sp.name))),
            "folds": d["folds"], "hopf": d["hopf"], "edges": d["edges"]}


def build_reports(out_dir="reports", data_dir=None, species=None, progress: bool = True) -> list[Path]:
    """Write ``<id>.html`` per species, ``index.html`` and ``species.json`` into ``out_dir``.

    ``species`` is a list of ids or species files (default: every registered species). A species that
    fails is listed on the index with its error while the others are written; then GlideError is raised
    after writing. Returns the written paths.
    """
    from tqdm import tqdm

    out = output_folder(out_dir)
    env = _env()
    chosen = [get_species(s) for s in (species or list(REGISTRY))]
    items, written = [], []
    for sp in tqdm(chosen, desc="reports", unit="species", disable=not progress):
        try:
            ctx = species_context(sp, data_dir)
        except GlideError as exc:  # one bad species does not stop the others; it is listed with its error
            log.error("species %s: %s", sp.id, exc)
            items.append({"id": sp.id, "name": sp.name, "error": str(exc)})
            continue
        written.append(write_atomic(out / f"{sp.id}.html", env.get_template("species.html.j2").render(**ctx)))
        items.append({"id": sp.id, "name": sp.name, "error": None,
                      "summary": dict(ctx["summary"], folds=ctx["folds"], hopf=ctx["hopf"], edges=ctx["edges"])})
    idx = write_atomic(out / "index.html", env.get_template("index.html.j2").render(items=items))
    js = write_atomic(out / "species.json", json.dumps([i.get("summary", i) for i in items], indent=2))
    if any(i["error"] for i in items):
        bad = ", ".join(i["id"] for i in items if i["error"])
        raise GlideError(f"reports written to {out}, but these species failed: {bad} (see index.html)")
    return written + [idx, js]
