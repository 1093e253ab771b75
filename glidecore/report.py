"""HTML reports, one per species, rendered with jinja2 from ``templates/``.

Figures are embedded as base64 PNG so that each report is one self-contained
file.
"""

from __future__ import annotations

import base64
import json
import logging
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape

from .datadir import REPO_ROOT
from .errors import GlideError
from .plotting import bifurcation_figure, coefficient_figure, figure_png
from .species import REGISTRY, get_species

log = logging.getLogger(__name__)
TEMPLATE_DIR = REPO_ROOT / "templates"


def _env() -> Environment:
    return Environment(loader=FileSystemLoader(str(TEMPLATE_DIR)), autoescape=select_autoescape(["html", "j2"]),
                       undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)


def _png_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def species_context(sp, data_dir=None) -> dict:
    """Everything a species report shows, as plain data."""
    from .bifurcation import critical_points

    summary = sp.summary(data_dir)
    model = sp.coefficients(data_dir)
    bd = critical_points(model)
    return {"summary": summary, "coefficient_plot": _png_uri(figure_png(coefficient_figure(model, sp.name))),
            "bifurcation_plot": _png_uri(figure_png(bifurcation_figure(bd, sp.name))),
            "folds": [f.as_dict() for f in bd.folds], "hopf": [h.as_dict() for h in bd.hopf],
            "edges": [e.as_dict() for e in bd.edges]}


def build_reports(out_dir="reports", data_dir=None, species=None, progress: bool = True) -> list[Path]:
    """Write ``<id>.html`` per species, ``index.html`` and ``species.json`` into ``out_dir``.

    Returns the written paths.
    """
    from tqdm import tqdm

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env = _env()
    ids = list(species) if species else list(REGISTRY)
    items, written = [], []
    for sid in tqdm(ids, desc="reports", unit="species", disable=not progress):
        sp = get_species(sid)
        try:
            ctx = species_context(sp, data_dir)
        except GlideError as exc:  # one bad species does not stop the others; it is listed with its error
            log.error("species %s: %s", sp.id, exc)
            items.append({"id": sp.id, "name": sp.name, "error": str(exc)})
            continue
        path = out / f"{sp.id}.html"
        path.write_text(env.get_template("species.html.j2").render(**ctx), encoding="utf-8")
        written.append(path)
        items.append({"id": sp.id, "name": sp.name, "error": None,
                      "summary": dict(ctx["summary"], folds=ctx["folds"], hopf=ctx["hopf"], edges=ctx["edges"])})
    idx = out / "index.html"
    idx.write_text(env.get_template("index.html.j2").render(items=items), encoding="utf-8")
    js = out / "species.json"
    js.write_text(json.dumps([i.get("summary", i) for i in items], indent=2), encoding="utf-8")
    if any(i["error"] for i in items):
        bad = ", ".join(i["id"] for i in items if i["error"])
        raise GlideError(f"reports written to {out}, but these species failed: {bad} (see index.html)")
    return written + [idx, js]
