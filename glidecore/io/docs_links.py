"""Where glide's documentation is: the pages that ``--help`` epilogs and the reports' provenance point at.

``make docs`` builds the site from the repository's ``docs/`` folder into ``docs/_build/html``. A clone with
a built site has it beside the package; ``GLIDE_DOCS`` names another built site (a folder holding its
``index.html``, or an ``http(s)://`` address). Where there is none (an installed wheel), a reference names
the page by its title and its path in the site, so that it can be found in any copy of the documentation.

Reports written inside a clone (``make report`` writes ``reports/``) link every page, relatively, so that no
path of the machine shows: into the built site (``../docs/_build/html/guide/reports.html``), or, before
``make docs`` has built it, to the page's source (``../docs/guide/reports.md``, readable as it is); elsewhere
(an installed wheel) a report names the page without a link.
"""

from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = "GLIDE_DOCS"

#: page key -> (path in the built site, title)
PAGES = {
    "index": ("index.html", "Front page"),
    "install": ("guide/install.html", "Set-up"),
    "reports": ("guide/reports.html", "Reports"),
    "cli": ("guide/cli.html", "Command line"),
    "python": ("guide/python-api.html", "Python API"),
    "species": ("guide/species.html", "Species"),
    "reynolds": ("guide/reynolds.html", "Reynolds-number-dependent gliders"),
    "kinematics": ("guide/kinematics.html", "Kinematic coefficients"),
    "dynamics": ("guide/dynamics.html", "Dynamics analysis"),
    "vpd": ("guide/vpd.html", "Velocity polar diagrams"),
    "figures": ("guide/figures.html", "Figures of the paper"),
    "fmu": ("guide/fmu.html", "Using the FMU"),
    "toolchains": ("guide/toolchains.html", "glide in Modelica, SSP and FMI tools"),
    "scenarios": ("guide/scenarios.html", "Scenarios"),
    "uncertainty": ("guide/uncertainty.html", "Uncertainty"),
    "sweeps": ("guide/sweeps.html", "Sweeps"),
    "pitch-history": ("guide/pitch-history.html", "Pitch histories"),
    "design": ("guide/design.html", "Designing a glider"),
    "data": ("guide/data.html", "Data"),
    "security": ("guide/security.html", "Security and limits"),
    "numerics": ("guide/numerics.html", "Numerics"),
    "api": ("api.html", "API reference"),
    "paper-notes": ("paper-notes.html", "Notes on the paper"),
    "gallery": ("auto_gallery/index.html", "Gallery"),
}

#: the pages a species report's provenance points at, in this order
REPORT_PAGES = ("reports", "species", "dynamics", "vpd", "uncertainty", "fmu", "scenarios", "paper-notes")


def _clone_site() -> Path:
    """``docs/_build/html`` of the clone the package runs from (it may not exist)."""
    return Path(__file__).resolve().parents[2] / "docs" / "_build" / "html"


def docs_root() -> str | Path | None:
    """The built site: ``$GLIDE_DOCS`` (a folder with ``index.html``, or an http(s) address), else the
    clone's ``docs/_build/html`` when it holds ``index.html``; None when there is none."""
    env = os.environ.get(ENV_VAR, "").strip()
    if env.startswith(("http://", "https://")):
        return env.rstrip("/")
    for folder in ([Path(env).expanduser()] if env else []) + [_clone_site()]:
        try:
            if (folder / "index.html").is_file():
                return folder.resolve()
        except OSError:
            continue
    return None


def _page(key: str) -> tuple[str, str]:
    if key not in PAGES:
        raise KeyError(f"no documentation page {key!r}; the pages are {', '.join(PAGES)}")
    return PAGES[key]


def docs_location(key: str) -> str:
    """Where page ``key`` is: its file or address in the built site, else its path within the site."""
    path, _ = _page(key)
    root = docs_root()
    if root is None:
        return path
    return f"{root}/{path}" if isinstance(root, str) else str(root / path)


def docs_epilog(*keys: str) -> str:
    """The ``--help`` epilog naming the documentation pages ``keys`` (the first is the main one).

    The pages are named by title and path within the site, the same on every machine: ``--help`` shows no
    path of a clone's build tree, which a user of the installed wheel does not have. Only a site named in
    ``$GLIDE_DOCS`` (an address, or a folder with ``index.html``) is given as a location."""
    env = os.environ.get(ENV_VAR, "").strip()
    root = docs_root() if env else None  # $GLIDE_DOCS only: never the clone's docs/_build/html by itself
    named = "; ".join(f"{_page(k)[1]} ({docs_location(k) if root is not None else _page(k)[0]})" for k in keys)
    if root is None:
        return (f"Documentation: {named} in glide's documentation site (`make docs` in a clone of glide builds "
                "it; the pages' sources are readable as they are in the clone's docs/ folder).")
    return f"Documentation: {named}."


def docs_links(keys=REPORT_PAGES, from_dir=None) -> list[dict]:
    """The pages ``keys`` for a report written into ``from_dir``: ``{'key', 'title', 'page', 'href'}`` each,
    with ``href`` relative to ``from_dir`` when the built site lies in the same clone as ``from_dir`` (or is
    an address), else None (the page is named without a link)."""
    root = docs_root()
    base = sources = None
    site = _clone_site()
    clone = site.parents[2]  # docs/_build/html -> the clone (or, for an installed wheel, no clone)
    inside = False
    if from_dir is not None and (clone / "docs" / "guide").is_dir():
        here = Path(from_dir).resolve()
        inside = here == clone.resolve() or clone.resolve() in here.parents
    if inside and isinstance(root, Path) and root == site.resolve():
        base = Path(os.path.relpath(root, here)).as_posix()
    elif inside and not isinstance(root, str):  # the site not built yet: the pages' sources, readable as they are
        sources = Path(os.path.relpath(clone.resolve() / "docs", here)).as_posix()
    out = []
    for k in keys:
        path, title = _page(k)
        if isinstance(root, str):
            href = f"{root}/{path}"
        elif base is not None:
            href = f"{base}/{path}"
        elif sources is not None:
            href = _source_href(sources, path)
        else:
            href = None
        out.append({"key": k, "title": title, "page": path, "href": href})
    return out


def _source_href(sources: str, path: str) -> str | None:
    """The relative link to the source of the page at ``path`` in the clone's docs/ (``sources``), or None
    when it has no such file (the gallery's index is generated by the build)."""
    stem = path.removesuffix(".html")
    for ext in (".md", ".rst"):
        if (_clone_site().parents[1] / f"{stem}{ext}").is_file():
            return f"{sources}/{stem}{ext}"
    return None
