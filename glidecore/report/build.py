"""HTML reports, one per species, rendered with jinja2 from the templates installed with glide.

:func:`build_reports` computes each species' page data
(:func:`glidecore.report.page_data.species_page`), in parallel processes
with ``jobs`` > 1, caches it by content, renders the templates and writes:

* ``<out>/<id>.html``: one page per species (its figures inline, except the 45 figures of the kinematic
  squirrel's pitch histories);
* ``<out>/<id>/``: the files the page links: its FMUs (FMI 2 and 3), its scenarios' CSVs and plots, and the
  pitch-history figures (``pitch_histories/*.svg``);
* ``<out>/index.html``, ``<out>/species.json``: the index and the headline numbers as JSON.

The cache (``$GLIDE_CACHE/reports``, else ``~/.cache/glide/reports``) is keyed by a SHA-256 of the
glide version and source code, the species' description and recipe, the bytes of its data files and
its scenario files; a second run with nothing changed only renders. A cached page is sealed by a
manifest of its files' hashes (:mod:`glidecore.io.cache`); one that does not match (a truncated or
edited file) is removed with a warning and computed again, never copied out. Every file is written to a
temporary name in the output folder and renamed into place, so an interrupted run never leaves a
half-written page; every path is resolved under ``out`` (:func:`glidecore.io.paths.under`). A species that fails is listed on the index with its error while the others are
written; then GlideError is raised after writing.

The templates live in the repository's top-level ``templates/`` folder, installed as the package data
``glidecore.templates`` (read with :mod:`importlib.resources`), so ``glide report`` works from a wheel
install in any directory.
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
import shutil
import tempfile
import traceback
from importlib import resources
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape

from .. import __version__
from ..errors import GlideError
from ..io.cache import cache_dir, entry, folder_verified, make_folder, seal_folder
from ..io.output import output_folder, write_atomic
from ..io.jsonfile import canonical, dumps
from ..io.names import safe_identifier
from ..io.paths import under

log = logging.getLogger(__name__)
PAGE_FILE = "page.json"


def template_dir() -> Path:
    """The folder of the installed report templates."""
    return Path(str(resources.files("glidecore.templates")))


def _env() -> Environment:
    env = Environment(loader=FileSystemLoader(str(template_dir())), autoescape=select_autoescape(["html", "j2"]),
                      undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["g"] = _value
    env.filters["capitalize_first"] = lambda s: s[:1].upper() + s[1:]  # a caption's first word, the rest kept
    return env


def _value(x, fmt: str = "%.6g") -> str:
    """A measured or expected value for a table: numbers with ``fmt``, lists item by item, None as a dash."""
    if x is None:
        return "\u2014"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return fmt % x
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(v, fmt) for v in x) + "]"
    if isinstance(x, dict):
        return "; ".join(f"{k} {_value(v, fmt)}" for k, v in x.items())
    return str(x)


def _source_hash() -> str:
    h = hashlib.sha256()
    root = Path(__file__).resolve().parents[1]
    for p in sorted(root.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def cache_key(sp, data_dir=None, source_hash: str | None = None, digitisation=None) -> str:
    """SHA-256 (16 hex digits) of what a species page depends on: glide's version and code, the species'
    description and recipe (and digitisation error), its data files' bytes, its scenario files and the
    report's own digitisation error."""
    from ..scenarios.spec import library

    h = hashlib.sha256()
    h.update(__version__.encode())
    h.update((source_hash or _source_hash()).encode())
    h.update(canonical(sp.as_dict(data_dir)).encode())
    h.update(repr((sp.digitisation, digitisation)).encode())
    for p in sp.data_files(data_dir):
        h.update(Path(p).read_bytes())
    for s in library().values():
        if s.species == sp.id:
            h.update(canonical(s.as_dict()).encode())
    return h.hexdigest()[:16]


#: names a species id may not have in a report: they are the index's own files
RESERVED_IDS = ("index",)


def report_cache() -> Path:
    """The folder of cached page data: ``<cache>/reports``."""
    return cache_dir() / "reports"


def _cached_folder(sid: str, key: str) -> Path:
    """``<cache>/reports/<sid>-<key>``, checked for links and foreign folders (:func:`glidecore.io.cache.entry`)."""
    return entry("reports", f"{sid}-{key}")


def _older_entries(sid: str, keep: Path) -> list[Path]:
    """This species' cached pages of older code or data: entries ``<sid>-<key>`` by exact name, no glob."""
    root = report_cache()
    if not root.is_dir():
        return []
    return [e for e in root.iterdir() if not e.is_symlink() and e.is_dir() and e != keep
            and e.name.rpartition("-")[0] == sid]


def _compute(spec, data_dir, key, scenario_hosts, digitisation=None) -> tuple[dict | None, str | None, str]:
    """One species' page data (in a worker process): (page, error, folder of its files)."""
    from ..species import get_species
    from .page_data import species_page

    sp = get_species(spec)
    folder = _cached_folder(sp.id, key)
    make_folder(folder.parent)
    # a fresh folder of this process (never a name someone could have put a link at)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".partial", dir=folder.parent))
    try:
        page = species_page(sp, tmp, data_dir, scenario_hosts, digitisation)
        write_atomic(tmp / PAGE_FILE, dumps(page, indent=None, nonfinite="keep"))  # read back only by glide
        seal_folder(tmp)
        for old in _older_entries(sp.id, tmp):
            shutil.rmtree(old, ignore_errors=True)
        tmp.rename(folder)
        return page, None, str(folder)
    except Exception as exc:  # noqa: BLE001  one species' failure is reported on the index, not raised here
        log.debug("species %s failed:\n%s", sp.id, traceback.format_exc())
        shutil.rmtree(tmp, ignore_errors=True)
        msg = str(exc) if isinstance(exc, GlideError) else f"{type(exc).__name__}: {exc}"
        return None, msg, ""


def _copy_files(folder: Path, dest: Path) -> None:
    from ..io.cache import MANIFEST

    output_folder(dest)
    for p in folder.rglob("*"):
        if p.is_file() and p.name not in (PAGE_FILE, MANIFEST):
            target = under(dest, p.relative_to(folder))
            output_folder(target.parent)
            write_atomic(target, p.read_bytes())


def build_reports(out_dir="reports", data_dir=None, species=None, progress: bool = True, jobs: int = 1,
                  use_cache: bool = True, scenario_hosts=None, digitisation_error=None) -> list[Path]:
    """Write ``<id>.html`` (and ``<id>/``) per species, ``index.html`` and ``species.json`` into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    data_dir : path-like, optional
        Data folder (default: ``$GLIDE_DATA``, else the data installed with glide).
    species : list of str, optional
        Species ids or species files (default: every registered species).
    progress : bool
        A progress bar over the species.
    jobs : int
        Species computed in parallel processes (1: in this process).
    use_cache : bool
        Reuse page data cached by content (see the module docstring).
    scenario_hosts : sequence of str, optional
        Run each scenario on the first of these hosts it names (default: its first host).
    digitisation_error : float or (float, float), optional
        The digitisation check's error for every species fitted to digitised points: a fraction of each
        point's magnitude, or absolute (CL, CD) errors (default: each species file's ``[uncertainty]``, else
        2 %).

    Returns
    -------
    list of Path
        The written pages, index.html and species.json.
    """
    if not (isinstance(jobs, int) and jobs >= 1):
        raise GlideError(f"jobs must be a whole number >= 1, got {jobs!r}")
    digitisation = None
    if digitisation_error is not None:
        from ..analysis.uncertainty import digitisation_error as error_model

        digitisation = (error_model(absolute=digitisation_error) if isinstance(digitisation_error, (tuple, list))
                        else error_model(digitisation_error))
    from tqdm import tqdm

    from ..species import REGISTRY

    out = output_folder(out_dir)
    env = _env()
    src = _source_hash()
    given = list(species or list(REGISTRY))
    # the bar from the first second: loading the species and checking the cache takes 10-80 s cold (issue 34)
    bar = tqdm(total=len(given), desc="reports: loading species", unit="species", disable=not progress)
    try:
        chosen, specs, keys, broken = _chosen_species(given, data_dir, src, digitisation, bar)
        results = _pages(chosen, specs, keys, use_cache, jobs, bar, data_dir, scenario_hosts, digitisation)
    finally:
        bar.close()
    return _write_pages(out, env, chosen, results, broken, data_dir)


def _chosen_species(given, data_dir, src: str, digitisation, bar):
    """The species of a report and their cache keys; a species that does not load (or whose id is reserved or
    given twice) goes into ``broken``, listed on the index with its error. ``bar`` counts the species loaded.
    Returns (chosen, specs, keys, broken)."""
    from ..species import get_species

    chosen, specs, keys, broken = [], [], [], []
    for spec in given:
        bar.update(1)
        try:  # a species file that does not load is listed on the index like a species that fails later
            sp = get_species(spec)
            if sp.id in RESERVED_IDS:
                raise GlideError(f"species id {sp.id!r} is the name of the report's own {sp.id}.html: give the "
                                 "species another id")
            if any(sp.id == other.id for other in chosen):
                raise GlideError(f"species id {sp.id!r} is given twice (two species files with the same id): "
                                 "give each its own id")
            keys.append(cache_key(sp, data_dir, src, digitisation))
        except GlideError as exc:
            label = safe_identifier(Path(str(spec)).stem, "species")
            log.error("species %s: %s", label, exc)
            broken.append({"id": label, "name": Path(str(spec)).name, "error": str(exc), "trial": False})
            continue
        chosen.append(sp)
        specs.append(spec)
    return chosen, specs, keys, broken


def _pages(chosen, specs, keys, use_cache: bool, jobs: int, bar, data_dir, scenario_hosts,
           digitisation) -> dict:
    """Each chosen species' (page data, error, cache folder): from the cache, else computed (in ``jobs``
    processes); ``bar`` (the report's tqdm bar) counts the pages."""
    results: dict[str, tuple] = {}
    todo = []
    for spec, sp, key in zip(specs, chosen, keys):
        folder = _cached_folder(sp.id, key)
        page = _cached_page(folder) if use_cache else None
        if page is not None:
            results[sp.id] = (page, None, str(folder))
        else:
            todo.append((str(spec) if not isinstance(spec, str) else spec, sp.id, key))
    from ..io.limits import announce

    # a cold page takes 5-60 s (30 species: 8.8 minutes on two cores): announced when over a minute
    announce("species pages to compute", len(todo), 20.0 / min(jobs, max(len(todo), 1)))
    bar.reset(total=len(chosen))
    bar.set_description("reports")
    bar.update(len(results))
    if jobs == 1 or len(todo) <= 1:
        for spec, sid, key in todo:
            results[sid] = _compute(spec, data_dir, key, scenario_hosts, digitisation)
            bar.update(1)
    else:
        from ..io.processes import run_in_pool

        def done(sid, fut):
            try:
                results[sid] = fut.result()
            except Exception as exc:  # noqa: BLE001  a worker that died: listed like any failure
                results[sid] = (None, f"the worker process failed: {type(exc).__name__}: {exc}", "")
            bar.update(1)

        # Ctrl-C stops the workers now (finished pages stay in the cache)
        run_in_pool(jobs, _compute, [(sid, (spec, data_dir, key, scenario_hosts, digitisation), {})
                                     for spec, sid, key in todo], done)
    return results


def _write_pages(out: Path, env, chosen, results: dict, broken: list, data_dir) -> list[Path]:
    """Render and write the species pages (with their files), index.html and species.json; GlideError naming
    the species that failed, after everything else is written."""
    from ..io.docs_links import docs_links

    docs = docs_links(from_dir=out)  # links into the built docs site when the report is written in its clone
    items, written = list(broken), []
    for sp in chosen:
        page, error, folder = results[sp.id]
        if error is not None:
            log.error("species %s: %s", sp.id, error)
            items.append({"id": sp.id, "name": sp.name, "error": error, "trial": False})
            continue
        _copy_files(Path(folder), under(out, sp.id))
        html = env.get_template("species.html.j2").render(p=page, version=__version__, docs=docs,
                                                          user_file=page["provenance"].get("user_file"))
        written.append(write_atomic(under(out, f"{sp.id}.html"), html))
        items.append({"id": sp.id, "name": sp.name, "error": None, "trial": page["trial"], "page": page,
                      "bytes": len(html.encode("utf-8"))})
    idx = write_atomic(out / "index.html", env.get_template("index.html.j2").render(
        footer_docs=docs, user_files=[i["page"]["provenance"]["user_file"] for i in items if i.get("page")
                                      and i["page"]["provenance"].get("user_file")],
        **index_context(items, data_dir)))
    js = write_atomic(out / "species.json", dumps([_summary(i) for i in items], indent=2))
    if any(i["error"] for i in items):
        bad = ", ".join(i["id"] for i in items if i["error"])
        raise GlideError(f"reports written to {out}, but these species failed: {bad} (see index.html)")
    return written + [idx, js]


def _cached_page(folder: Path) -> dict | None:
    """The page data of a cached folder that matches its manifest, else None (a corrupt one is removed)."""
    if not folder_verified(folder):
        return None
    try:
        page = json.loads((folder / PAGE_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        log.warning("cached page %s is not readable; it is computed again", folder)
        shutil.rmtree(folder, ignore_errors=True)
        return None
    bad = _active_markup(page)
    if bad:
        log.warning("cached page %s holds active markup (%s) in a figure; it is not used and is computed again",
                    folder, bad)
        shutil.rmtree(folder, ignore_errors=True)
        return None
    return page


#: what a figure glide draws never holds (matplotlib's SVG and PNG <img>): scripts, handlers, frames, links out
_ACTIVE = re.compile(r"<\s*/?\s*(script|iframe|object|embed|foreignobject|link|meta|base|form|animate|set|"
                     r"handler)\b|\son[a-z]+\s*=|javascript\s*:|(?:href|src)\s*=\s*[\"']?\s*(?!#|data:image/)"
                     r"[a-z][a-z0-9+.-]*:", re.IGNORECASE)


def _active_markup(page) -> str | None:
    """The first active construct in a figure's markup of cached page data (the only text the templates put
    on a page unescaped), else None: the cache's seal is checked first, this is the second line."""
    stack = [page]
    while stack:
        x = stack.pop()
        if isinstance(x, dict):
            for k, v in x.items():
                if isinstance(v, str) and k in ("html", "svg"):
                    m = _ACTIVE.search(v)
                    if m:
                        return m.group(0)[:40]
                else:
                    stack.append(v)
        elif isinstance(x, list):
            stack.extend(x)
    return None


def _summary(item) -> dict:
    if item["error"]:
        return {"id": item["id"], "name": item["name"], "error": item["error"]}
    p = item["page"]
    return {"id": p["id"], "name": p["name"], "summary": p["summary"], "headline": p["headline"],
            "folds": p["bifurcation"]["folds"], "hopf": p["bifurcation"]["hopf"], "edges": p["bifurcation"]["edges"],
            "page_bytes": item["bytes"],
            # the profile of the page's computation (s per section; from the cache, when the page was computed)
            "seconds": p["provenance"].get("seconds"), "seconds_total": p["provenance"].get("seconds_total")}


def index_context(items, data_dir=None) -> dict:
    """The index: one card per species (trial species grouped under the kinematic squirrel), figure 8."""
    from .page_data import epsilon_plot

    trials = [i for i in items if i.get("trial")]
    main = [i for i in items if not i.get("trial")]
    if not any(i["id"] == "kinematic_squirrel" for i in main):
        main, trials = main + trials, []
    return {"items": main, "trials": trials, "version": __version__,
            "figure8": epsilon_plot(None, "", "index-figure-8", data_dir)}
