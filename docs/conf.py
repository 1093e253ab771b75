"""Sphinx configuration of glide's documentation: ``make docs`` (docs/build.py) builds it into docs/_build/html.

Offline: no intersphinx, no CDN; warnings are errors (-W --keep-going) and every cross-reference must
resolve (nitpicky), except those into other projects' documentation (see ``nitpick_ignore_regex``).
"""

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))
# the gallery's worker processes (sphinx-gallery's parallel runs) import the scraper from docs/_ext too
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(DOCS / "_ext"), os.environ.get("PYTHONPATH")) if p)
os.environ.setdefault("MPLBACKEND", "agg")

import glidecore  # noqa: E402

project = "glide"
author = "the glide developers"
copyright = "the glide developers"  # noqa: A001
version = release = glidecore.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
    "glide_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "auto_gallery/*.ipynb", "auto_gallery/*.py", "auto_gallery/*.zip",
                    "gallery/README.rst", "**/*.codeobj.json", "sg_execution_times.rst"]
templates_path = ["_templates"]

# --- cross-references: every one must resolve ---------------------------------------------------------------
nitpicky = True
#: other projects' names (no intersphinx offline) and the plain-language types of numpydoc parameter lists
nitpick_ignore_regex = [
    ("py:.*", r"(numpy|np|scipy|pandas|pd|matplotlib|mpl|control|dask|distributed|pathlib|typing|collections"
              r"|concurrent|os|io|datetime|xarray|fmpy|libcosimpy|pyarrow|jinja2|argparse|subprocess|enum"
              r"|dataclasses|abc|types|tomllib)(\..*)?"),
    ("py:.*", r"(str|int|float|bool|complex|bytes|dict|list|tuple|set|frozenset|object|type|callable|None"
              r"|Callable|Iterable|Iterator|Sequence|Mapping|Any|Path|PathLike|ndarray|DataFrame|Figure|Axes"
              r"|Exception|ValueError|OSError|RuntimeError|KeyError|TypeError|SystemExit|NotImplemented"
              r"|Ellipsis|array_like|array-like|path-like|optional|default|\.\.\.)"),
]

# --- autodoc, autosummary, numpydoc -----------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "undoc-members": True}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_inherit_docstrings = False
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

# --- MyST (the user guide is markdown moved from the README) ---------------------------------------------------
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# --- the gallery: example scripts run when the docs are built -------------------------------------------------
#: gallery worker processes (GLIDE_DOCS_JOBS=1 runs every example in the sphinx process)
_jobs = int(os.environ.get("GLIDE_DOCS_JOBS", "2"))
sphinx_gallery_conf = {
    "examples_dirs": ["gallery"],
    "gallery_dirs": ["auto_gallery"],
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": ("glide_docs.figure_scraper", "matplotlib"),
    "capture_repr": ("_repr_html_", "__repr__"),
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "min_reported_time": 0,
    "parallel": _jobs if _jobs > 1 else False,
    "reset_modules": ("matplotlib",),
    "default_thumb_file": str(DOCS / "fig6.png"),
    "show_signature": False,
}

# --- HTML -------------------------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"glide {release}"
html_static_path = ["_static"]
html_css_files = ["glide.css"]
html_show_sourcelink = False
html_theme_options = {
    "navigation_with_keys": False,
    # the icon-only search button: the field variant's aria-label ("Search") differs from its visible text
    # ("Search Ctrl+K"), which axe-core reports (label-content-name-mismatch)
    "navbar_persistent": ["search-button"],
    "show_toc_level": 2,
    "header_links_before_dropdown": 7,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["theme-version"],
}
html_sidebars = {"index": [], "paper-notes": [], "benchmarks": []}
# the theme's colour mode to start in: without it every page logs "Got invalid theme mode: . Resetting to
# auto." in the browser's console (the theme's script reads an empty data-mode); light is what the
# accessibility tests check (the theme's switcher still offers dark and auto)
html_context = {"default_mode": "light"}
