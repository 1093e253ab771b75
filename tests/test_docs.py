"""The documentation: every exported name in the API reference, docstrings, the result objects' HTML in
Jupyter, and (slow) a strict Sphinx build of docs/ (skipped with one line without sphinx: ``pip install
'.[docs]'``)."""

import dataclasses
import importlib
import importlib.util
import inspect
import pkgutil
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import glidecore
from glidecore.io.html_repr import fmt, html_table, key_value_table

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"
sys.path.insert(0, str(DOCS / "_ext"))
from glide_docs import DOCSTRING_PENDING, PUBLIC_SUBPACKAGES  # noqa: E402


# --- the API reference --------------------------------------------------------------------------------------

def documented_names(path: Path = DOCS / "api.rst") -> set:
    """Dotted names the API reference documents: autosummary entries (under their ``currentmodule``) and
    ``py:data`` / ``py:function`` / ``py:class`` directives."""
    names, module, in_summary = set(), "glidecore", False
    for line in path.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\.\. (?:py:)?currentmodule:: (\S+)", line)
        if m:
            module, in_summary = m.group(1), False
            continue
        m = re.match(r"\.\. py:(?:data|function|class|attribute):: ([\w.]+)", line)
        if m:
            names.add(f"{module}.{m.group(1)}")
            in_summary = False
            continue
        if line.startswith(".. autosummary::"):
            in_summary = True
            continue
        if in_summary:
            if line.strip() == "" or line.strip().startswith(":"):
                continue
            if not line.startswith(" "):
                in_summary = False
                continue
            name = line.strip().lstrip("~")
            names.add(name if name.startswith("glidecore.") else f"{module}.{name}")
    return names


def public_subpackages() -> list[str]:
    """glidecore's subpackages that export names (an ``__all__``)."""
    out = []
    for info in pkgutil.iter_modules(glidecore.__path__):
        if info.ispkg and not info.name.startswith("_"):
            mod = importlib.import_module(f"glidecore.{info.name}")
            if getattr(mod, "__all__", None):
                out.append(info.name)
    return sorted(out)


def test_the_reference_covers_every_subpackage_that_exports_names():
    assert set(public_subpackages()) <= set(PUBLIC_SUBPACKAGES), \
        "a subpackage with an __all__ that docs/api.rst does not cover: add a section for it and its name to " \
        "PUBLIC_SUBPACKAGES in docs/_ext/glide_docs.py"


def test_every_name_of_glidecore_all_is_in_the_api_reference():
    documented = documented_names()
    missing = [n for n in glidecore.__all__ if f"glidecore.{n}" not in documented]
    assert not missing, f"names of glidecore.__all__ missing from docs/api.rst: {missing}"


@pytest.mark.parametrize("sub", PUBLIC_SUBPACKAGES)
def test_every_name_a_subpackage_exports_is_in_the_api_reference(sub):
    documented = documented_names()
    mod = importlib.import_module(f"glidecore.{sub}")
    missing = []
    for n in mod.__all__:
        if f"glidecore.{sub}.{n}" in documented:
            continue
        same = n in glidecore.__all__ and getattr(glidecore, n) is getattr(mod, n)
        if same and f"glidecore.{n}" in documented:
            continue  # documented once, where glidecore exports it
        missing.append(n)
    assert not missing, f"names of glidecore.{sub}.__all__ missing from docs/api.rst: {missing}"


def test_every_documented_name_exists():
    bad = []
    for name in documented_names():
        mod, _, attr = name.rpartition(".")
        try:
            getattr(importlib.import_module(mod), attr)
        except (ImportError, AttributeError):
            bad.append(name)
    assert not bad, f"docs/api.rst documents names that do not exist: {bad}"


def test_every_exported_function_and_class_has_a_docstring():
    missing = []
    for pkg in ["glidecore"] + [f"glidecore.{s}" for s in PUBLIC_SUBPACKAGES]:
        mod = importlib.import_module(pkg)
        for n in (glidecore.__all__ if pkg == "glidecore" else mod.__all__):
            obj = getattr(mod, n)
            if (inspect.isclass(obj) or inspect.isfunction(obj)) and not inspect.getdoc(obj) \
                    and f"{pkg}.{n}" not in DOCSTRING_PENDING:
                missing.append(f"{pkg}.{n}")
    assert not missing, f"exported without a docstring: {missing}"


def test_the_readme_keeps_the_set_up_commands_near_its_top_and_points_at_the_docs():
    head = "\n".join((REPO / "README.md").read_text(encoding="utf-8").splitlines()[:40])
    assert "make report" in head and "make test" in head
    assert "make docs" in (REPO / "README.md").read_text(encoding="utf-8")


# --- the result objects in Jupyter ----------------------------------------------------------------------------

HOSTILE = '<script>alert("x")</script> & <b>'


def well_formed(html: str) -> ET.Element:
    """The HTML parsed as XML (every tag closed, every text escaped), or an AssertionError."""
    return ET.fromstring(html.replace("&nbsp;", " "))


def texts(html: str) -> list[str]:
    return ["".join(el.itertext()) for el in well_formed(html).iter() if el.tag in ("td", "th", "caption", "p")]


def test_fmt_and_tables_escape_and_format():
    assert fmt(None) == "\u2014" and fmt(True) == "yes" and fmt(float("nan")) == "nan"
    assert fmt(1.23456789) == "1.23457" and fmt(3) == "3" and fmt(np.float64(2.5)) == "2.5"
    assert fmt(complex(-1.5, -2.0)) == "-1.5 - 2j" and fmt(np.array([1.0, 2.0])) == "1, 2"
    t = html_table([("angle", "deg"), (HOSTILE, "")], [(1.5, HOSTILE)], caption=HOSTILE)
    assert "<script>" not in t and "&lt;script&gt;" in t and "angle (deg)" in t and 'scope="col"' in t
    assert HOSTILE in texts(t)
    k = key_value_table([(HOSTILE, 2.0, "m/s")])
    assert "<b>" not in k and 'scope="row"' in k and f"{HOSTILE} (m/s)" in texts(k)
    assert html_table([("a", "")], [], caption="no rows") == "<p>no rows</p>"


def test_equilibrium_html_has_its_numbers_and_units():
    e = glidecore.equilibria("snake", np.deg2rad(5))[0]
    html = e._repr_html_()
    cells = texts(html)
    assert "glide angle gamma* (deg)" in cells and fmt(np.rad2deg(e.gamma)) in cells
    assert "speed v* (rescaled)" in cells and fmt(e.v) in cells and e.type in cells
    assert "eigenvalues (eq 2.10) (1/rescaled time)" in cells and fmt(list(e.eigenvalues)) in cells
    bad = dataclasses.replace(e, type=HOSTILE)._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)


def test_bifurcation_diagram_html_lists_folds_and_hopf_points_in_degrees():
    d = glidecore.critical_points("sugar_glider")
    cells = texts(d._repr_html_())
    assert d.folds and d.hopf
    assert "pitch (deg)" in cells and "first Lyapunov coefficient (SI 6.39)" in cells
    for f in d.folds:
        assert fmt(np.rad2deg(f.pitch)) in cells and f.kind in cells
    for h in d.hopf:
        assert fmt(np.rad2deg(h.pitch)) in cells and fmt(h.lyapunov) in cells and h.criticality in cells
    html = dataclasses.replace(d, folds=[dataclasses.replace(d.folds[0], kind=HOSTILE)])._repr_html_()
    assert "<script>" not in html and HOSTILE in texts(html)


def test_basins_html_has_the_fractions_in_percent():
    vx, vz = np.meshgrid(np.linspace(0.1, 1.2, 4), np.linspace(-0.3, 0.1, 3))
    b = glidecore.basins("squirrel", 0.0, vx.ravel(), vz.ravel())
    cells = texts(b._repr_html_())
    assert "fraction (%)" in cells and "glide angle (deg)" in cells
    fr = b.fractions()
    for k, e in enumerate(b.attractors):
        assert fmt(100 * fr[f"equilibrium_{k}"]) in cells and fmt(np.rad2deg(e.gamma)) in cells
    assert fmt(100 * fr["fell"]) in cells and "12 launches, t_max 60 (rescaled time)" in cells


def test_bootstrap_html_has_the_feature_frequencies():
    from glidecore.analysis.uncertainty import bootstrap_kinematic

    r = bootstrap_kinematic(24, seed=1)
    cells = texts(r._repr_html_())
    assert "found in (% of resamples)" in cells and "pitch 5-95 % (deg)" in cells
    for f in r.feature_table():
        assert fmt(f["pitch_deg"]) in cells and fmt(100 * f["frequency"]) in cells
        if "pitch_interval_deg" in f:
            assert fmt(f["pitch_interval_deg"]) in cells
    bad = dataclasses.replace(r, species=HOSTILE)._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)


def test_sweep_run_html_lists_counts_and_failures_escaped():
    from glidecore.analysis.sweep import SweepRun

    run = SweepRun({"out": "sweep", "tasks": 3, "computed": 2, "reused": 1, "failed": 1},
                   [{"species": HOSTILE, "pitch_deg": 2.5, "id": "abc", "reason": "CD <= 0"}], 41, {})
    html = run._repr_html_()
    cells = texts(html)
    assert "<script>" not in html and HOSTILE in cells and "pitch_deg (deg)" in cells and "2.5" in cells
    assert "rows" in cells and "41" in cells and "CD <= 0" in cells


def test_vpd_html_has_the_box_and_the_equilibria():
    d = glidecore.velocity_polar_diagram("snake", np.deg2rad(5), orbits=False, n_edge=4, grid=61)
    cells = texts(d._repr_html_())
    assert "box vx (rescaled)" in cells and fmt(d.box[:2]) in cells and "pitch (deg)" in cells
    for e in d.equilibria:
        assert fmt(np.rad2deg(e.gamma)) in cells and fmt(e.vx) in cells
    bad = dataclasses.replace(d, species=HOSTILE)._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)


def test_glide_result_html_has_start_end_and_stop_escaped():
    r = glidecore.simulate("snake", (1.0, -0.2), np.deg2rad(5), dt=0.5)
    cells = texts(r._repr_html_())
    assert "t (rescaled time)" in cells and "glide angle (deg)" in cells and str(r.status) in cells
    assert fmt(r.t[-1]) in cells and fmt(r.vx[-1]) in cells and fmt(np.rad2deg(r.gamma[-1])) in cells
    assert r.message in cells and str(r.t.size) in cells
    bad = dataclasses.replace(r, species=HOSTILE, message=HOSTILE)._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)
    phys = glidecore.simulate("snake", (5.0, -1.0), np.deg2rad(5), physical=True, t_max=0.5)
    assert "t (s)" in texts(phys._repr_html_()) and "vx (m/s)" in texts(phys._repr_html_())


def _grid():
    vx, vz = np.meshgrid(np.linspace(0.1, 1.2, 4), np.linspace(-0.3, 0.1, 3))
    return vx.ravel(), vz.ravel()


def test_ensemble_and_paths_html_count_the_glides_per_stop():
    e = glidecore.integrate_many("snake", *_grid(), np.deg2rad(5), t_max=5)
    p = glidecore.integrate_paths("snake", *_grid(), np.deg2rad(5), t_max=5, box=(0, 1.25, -1.25, 0))
    for res in (e, p):
        cells = texts(res._repr_html_())
        assert "stopped" in cells and "12" in cells
        counts = {k: n for k, n in res.counts().items() if n}
        assert sum(counts.values()) == 12
        for k, n in counts.items():
            assert k in cells and str(n) in cells
        assert fmt([float(res.t_end.min()), float(res.t_end.max())]) in cells
    cells = texts(p._repr_html_())
    assert "pitch (deg)" in cells and "box vx (rescaled)" in cells and fmt([0.0, 1.25]) in cells
    assert str(int(np.sum(p.steps))) in cells  # (neither result holds text of a user's: nothing to escape)


def test_branch_and_table_html_have_their_ranges_and_equilibria():
    b = glidecore.branch("snake", n=201)
    cells = texts(b._repr_html_())
    saddle = b.type == "saddle"
    assert "saddle" in cells and str(int(saddle.sum())) in cells and "201 samples of the branch (eq 2.9-2.12)" in cells
    assert fmt([np.rad2deg(b.theta[saddle].min()), np.rad2deg(b.theta[saddle].max())]) in cells
    bad = dataclasses.replace(b, type=np.where(saddle, HOSTILE, b.type))._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)
    t = glidecore.equilibria_at_pitches("snake", np.deg2rad([0.0, 5.0, 10.0]))
    cells = texts(t._repr_html_())
    assert f"{t.pitch.size} equilibria at 3 pitches" in cells and "tau (eq 2.11)" in cells
    for e in glidecore.equilibria("snake", np.deg2rad(5.0)):
        assert fmt(np.rad2deg(e.gamma)) in cells and e.type in cells
    many = glidecore.equilibria_at_pitches("snake", np.deg2rad(np.linspace(0, 10, 30)))
    assert f"the first {many.HTML_ROWS} of {many.pitch.size} shown" in texts(many._repr_html_())
    bad = dataclasses.replace(t, type=np.array([HOSTILE] * t.pitch.size, dtype=object))._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)


def test_hopf_fold_and_edge_html_have_their_numbers_escaped():
    d = glidecore.critical_points("sugar_glider")
    h, f, e = d.hopf[0], d.folds[0], d.edges[0]
    cells = texts(h._repr_html_())
    assert "first Lyapunov coefficient (SI 6.39)" in cells and fmt(h.lyapunov) in cells
    assert fmt(np.rad2deg(h.pitch)) in cells and fmt(h.omega) in cells and fmt(h.period) in cells
    assert h.criticality in cells and fmt(h.lyapunov_independent) in cells
    cells = texts(f._repr_html_())
    assert fmt(np.rad2deg(f.pitch)) in cells and fmt(f.v) in cells and f.kind in cells
    cells = texts(e._repr_html_())
    assert fmt(np.rad2deg(e.alpha)) in cells and e.reason in cells
    for obj, field in ((h, "criticality"), (f, "kind"), (e, "reason")):
        bad = dataclasses.replace(obj, **{field: HOSTILE})._repr_html_()
        assert "<script>" not in bad and HOSTILE in texts(bad), type(obj)


def test_saddle_manifolds_html_has_the_approximation_and_the_branches():
    sm = glidecore.saddle_manifolds("snake", np.deg2rad(5), n=50)[0]
    cells = texts(sm._repr_html_())
    ap = sm.approximation
    assert fmt(ap.a) in cells and fmt(ap.b) in cells and fmt(ap.l1) in cells and fmt(sm.saddle.vx) in cells
    for br in sm.unstable + sm.stable:
        assert br.end in cells and fmt(float(br.t[-1])) in cells
    assert fmt(ap.a) in texts(ap._repr_html_())
    one = sm.unstable[0]
    assert fmt([float(one.vx[-1]), float(one.vz[-1])]) in texts(one._repr_html_())
    bad = dataclasses.replace(sm, unstable=[dataclasses.replace(one, end=HOSTILE)])._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)
    bad = dataclasses.replace(one, end=HOSTILE)._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)


def test_linearization_check_html_has_the_largest_errors_per_type():
    c = glidecore.verify_linearization("snake", n=12)
    cells = texts(c._repr_html_())
    assert fmt(c.max_pole_rel_error) in cells and fmt(c.max_gain_rel_error) in cells
    assert str(c.n_equilibria) in cells
    for ty in set(c.types):
        m = c.types == ty
        assert ty in cells and fmt(float(np.max(c.pole_rel_error[m]))) in cells
    bad = dataclasses.replace(c, types=np.array([HOSTILE] * c.n_equilibria, dtype=object))._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)


# --- where the documentation is (--help epilogs, the reports' provenance) -----------------------------------

def test_docs_links_name_pages_without_a_site_and_link_them_inside_the_clone(tmp_path, monkeypatch):
    from glidecore.io import docs_links as dl

    clone = tmp_path / "clone"
    site = clone / "docs" / "_build" / "html"
    monkeypatch.setattr(dl, "_clone_site", lambda: site)
    monkeypatch.delenv(dl.ENV_VAR, raising=False)
    assert dl.docs_root() is None
    assert "Using the FMU (guide/fmu.html)" in dl.docs_epilog("fmu") and "make docs" in dl.docs_epilog("fmu")
    assert all(d["href"] is None for d in dl.docs_links(from_dir=tmp_path))  # no clone: names, no links
    (clone / "docs" / "guide").mkdir(parents=True)
    (clone / "docs" / "guide" / "reports.md").write_text("# Reports\n")
    (clone / "reports").mkdir()
    # in a clone whose site is not built yet: links to the pages' sources (none for a page without one)
    before = dl.docs_links(["reports", "fmu"], from_dir=clone / "reports")
    assert [d["href"] for d in before] == ["../docs/guide/reports.md", None]
    site.mkdir(parents=True)
    (site / "index.html").write_text("<html></html>")
    assert dl.docs_location("fmu") == str(site.resolve() / "guide" / "fmu.html")
    # --help names the page the same way whether or not the clone's site is built: no path of its build tree
    assert str(site) not in dl.docs_epilog("fmu") and "Using the FMU (guide/fmu.html)" in dl.docs_epilog("fmu")
    inside = dl.docs_links(["reports", "fmu"], from_dir=clone / "reports")
    assert [d["href"] for d in inside] == ["../docs/_build/html/guide/reports.html", "../docs/_build/html/guide/fmu.html"]
    outside = dl.docs_links(["reports"], from_dir=tmp_path / "elsewhere")
    assert outside[0]["href"] is None and outside[0]["title"] == "Reports"  # no path of the machine in a report
    monkeypatch.setenv(dl.ENV_VAR, "https://example.org/glide/")
    assert dl.docs_links(["api"], from_dir=tmp_path)[0]["href"] == "https://example.org/glide/api.html"
    with pytest.raises(KeyError):
        dl.docs_location("nope")


def test_every_docs_page_the_links_name_has_a_source():
    from glidecore.io.docs_links import PAGES

    for key, (path, _) in PAGES.items():
        stem = path.removesuffix(".html")
        if stem.startswith("auto_gallery/"):
            assert (DOCS / "gallery" / "README.rst").is_file()
            continue
        assert any((DOCS / f"{stem}{ext}").is_file() for ext in (".md", ".rst")), f"{key}: no docs/{stem}.md"


# --- the build ------------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_sphinx_build_succeeds_with_warnings_as_errors(tmp_path):
    """docs/build.py (what ``make docs`` runs: sphinx-build -W --keep-going, nitpicky) on a copy of docs/,
    without running the gallery (``make docs`` runs it)."""
    for mod in ("sphinx", "myst_parser", "numpydoc", "sphinx_gallery", "pydata_sphinx_theme"):
        if importlib.util.find_spec(mod) is None:
            pytest.skip(f"docs build skipped: {mod} is not installed (pip install '.[docs]')")
    copy = tmp_path / "docs"
    shutil.copytree(DOCS, copy, ignore=shutil.ignore_patterns("_build", "auto_gallery", "generated",
                                                              "sg_execution_times.rst"))
    r = subprocess.run([sys.executable, str(copy / "build.py"), "-D", "plot_gallery=0"], capture_output=True,
                       text=True, cwd=REPO)
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    html = copy / "_build" / "html"
    for page in ("index.html", "api.html", "guide/fmu.html", "architecture.html", "generated/glidecore.Basins.html"):
        assert (html / page).is_file(), page


# --- every "see X" names a page or a section that exists ---------------------------------------------------

def _plain(text: str) -> str:
    return re.sub(r"[*_`]", "", text).strip().rstrip(".:").strip().lower()


def _md_pages() -> list[Path]:
    skip = ("_build", "auto_gallery", "generated", "_templates", "node_modules")
    return [REPO / "README.md"] + sorted(p for p in DOCS.rglob("*.md") if not any(s in p.parts for s in skip))


def _headings(path: Path) -> set:
    """The titles of a markdown page, of its sections and of its named items (``* **T** ...``), plain and
    lower-case."""
    out, fence = set(), False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fence = not fence
        m = None if fence else (re.match(r"#{1,6}\s+(.*)", line) or re.match(r"[*-] \*\*([^*]+)\*\*", line))
        if m:
            out.add(_plain(m.group(1)))
    return out


def see_references(text: str) -> list[tuple[str | None, str | None]]:
    """The cross-references of a text as (page named, section or page title named): ``see [*T*](page.md)``,
    ``see [T](page.md)``, ``see README, "T"``, ``section "T"``, ``see T`` (a title), ``docs: T`` and
    ``docs: T, 'U'`` (--help). A page is None where none is named."""
    refs = []
    for m in re.finditer(r"\b[Ss]ee (?:the )?\[(\*?)([^\]]+?)\*?\]\(([^)#\s]*)(?:#[^)]*)?\)", text):
        refs.append((m.group(3) or None, m.group(2) if m.group(1) else None))
    for m in re.finditer(r"\b[Ss]ee ([A-Za-z][\w./-]*), \"([^\"]+)\"", text):
        refs.append((m.group(1), m.group(2)))
    for m in re.finditer(r"\bsections? [\"“]([^\"”]+)[\"”]", text):
        refs.append((None, m.group(1)))
    for m in re.finditer(r"\bdocs: ([A-Z][^,;.)\n]+)(?:, '([^']+)')?", text):
        refs.append((None, m.group(1)))
        if m.group(2):
            refs.append((None, m.group(2)))
    for m in re.finditer(r"\b[Ss]ee ([A-Z][a-z]+(?: [a-z]+){0,3})\b(?![\],\"(])", text):
        refs.append((None, m.group(1)))
    return refs


def _help_texts() -> str:
    from glidecore.cli.main import _subcommands, build_parser

    out, stack = [], [build_parser()]
    while stack:
        p = stack.pop()
        out.append(p.format_help())
        stack.extend(_subcommands(p).values())
    return "\n".join(out)


def test_every_see_reference_names_a_page_or_section_that_exists():
    every = set().union(*(_headings(p) for p in _md_pages()))
    from glidecore.io.docs_links import PAGES

    every |= {_plain(title) for _, title in PAGES.values()}
    sources = [(p, p.read_text(encoding="utf-8")) for p in _md_pages()]
    sources += [(p, p.read_text(encoding="utf-8")) for p in sorted((REPO / "templates").glob("*.j2"))]
    sources.append((REPO / "glidecore" / "cli" / "main.py", _help_texts()))
    bad, n = [], 0
    for path, text in sources:
        for page, title in see_references(text):
            n += 1
            where = path.relative_to(REPO)
            if page is not None and not page.startswith(("http:", "https:")):
                target = (REPO / "README.md") if page == "README" else (path.parent / page)
                if page != "README" and path.parent == REPO / "templates":
                    target = REPO / page
                if not target.is_file():
                    bad.append(f"{where}: see {page!r}: no such page")
                    continue
                if title is not None and target.suffix == ".md" and _plain(title) not in _headings(target):
                    bad.append(f"{where}: see {page}, {title!r}: no such section in {target.relative_to(REPO)}")
            elif title is not None and _plain(title) not in every:
                bad.append(f"{where}: {title!r}: no page or section of that title")
    assert n >= 20  # the references are found at all
    assert not bad, "\n".join(bad)


def test_the_see_reference_check_catches_a_missing_section():
    assert see_references('(see README, "Using the FMU")') == [("README", "Using the FMU")]
    assert not {"using the fmu"} <= _headings(REPO / "README.md")  # the reference the report had, caught
    assert ("fmu.md", "Process exit") in see_references("see [*Process exit*](fmu.md)")


# --- the prose against the Makefile and the command line ----------------------------------------------------

def _make_recipe(target: str) -> str:
    """The recipe lines of ``target`` in the Makefile (and of the install stamp every target depends on)."""
    lines = (REPO / "Makefile").read_text(encoding="utf-8").splitlines()
    out, inside = [], False
    for line in lines:
        if re.match(rf"^{re.escape(target)}:", line):
            inside = True
            continue
        if inside:
            if not line.startswith("\t"):
                break
            out.append(line.strip())
    return "\n".join(out)


def test_the_set_up_page_says_what_the_makefile_does():
    page = (DOCS / "guide" / "install.md").read_text(encoding="utf-8")
    prose = re.sub(r"\s+", " ", page)
    test = _make_recipe("test")
    assert "-n auto" in test  # make test runs on every core ...
    said = re.search(r"`make test` runs everything,([^.]*)", prose).group(1)
    assert "one process" not in said.split(";")[0] and "every core" in said  # ... and the page says so
    extra = re.search(r"pip install[^\n]*-e '\.\[(\w+)\]'", _make_recipe("$(STAMP)")).group(1)
    docs_line = next(line for line in page.splitlines() if line.startswith("make docs"))
    assert f"its {extra} extra" in docs_line  # the extra `make docs` installs is the one named
    assert "axe-core" in prose and "npm ci --prefix tests" in prose  # what the skipped accessibility tests need


def test_the_install_step_shows_progress_and_no_editable_install_box():
    stamp = _make_recipe("$(STAMP)")
    install = next(line for line in stamp.splitlines() if "-e '." in line)
    assert "--quiet" not in install and "-q " not in install  # pip's progress is shown
    # setuptools' notice box ("Editable installation ... Please be careful with folders ..."), hidden
    assert 'PYTHONWARNINGS="ignore:Editable installation"' in install


def test_readme_keeps_exactly_the_two_set_up_commands_at_its_top():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    first = re.search(r"```sh\n(.*?)```", text, re.S).group(1)
    assert [line.split("#")[0].strip() for line in first.strip().splitlines()] == ["make report", "make test"]


def test_readme_states_its_times_as_ranges_with_the_machine():
    text = re.sub(r"\s+", " ", (REPO / "README.md").read_text(encoding="utf-8"))
    times = list(re.finditer(r"(\d+(?:\.\d+)?)(-\d+(?:\.\d+)?)? ?(?:minutes|min)\b", text))
    assert len(times) >= 3
    assert all(m.group(2) for m in times), [m.group(0) for m in times if not m.group(2)]  # a range, each
    assert re.search(r"\d+ AMD EPYC cores, \d+ GB, shared with other jobs", text)  # ... on which machine


def test_readme_tour_writes_no_file_into_the_clone():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```sh\n(.*?)```", text, re.S)
    outs = [m.group(1) for b in blocks for m in re.finditer(r"--out (\S+)", b)]
    assert outs
    ignored = (REPO / ".gitignore").read_text(encoding="utf-8").split() if (REPO / ".gitignore").is_file() else []
    for out in outs:  # outside the clone, or into a folder git ignores (reports/)
        assert out.startswith("/tmp/") or any(out.rstrip("/").startswith(g.strip("/")) for g in ignored), out


def test_load_species_file_docstring_states_the_fit_it_makes(tmp_path):
    from glidecore.species.files import load_species_file

    f = tmp_path / "w.csv"
    a = np.arange(-10.0, 21.0, 2.0)
    f.write_text("alpha_deg,cl,cd\n" + "".join(f"{x},{0.1 * x},{0.5 + 0.001 * x * x}\n" for x in a))
    sp = load_species_file(f)
    doc = re.sub(r"\s+", " ", load_species_file.__doc__)
    assert f"degree {sp.recipe.degree}" in doc and f"smoothing ``{sp.recipe.smoothing!r}``" in doc
    assert "1e-4" not in doc


def test_the_docs_build_ends_its_gallery_workers_without_leaving_a_memmapping_folder():
    """docs/build.py's stop_gallery_workers: the workers stop on their own and joblib's memory-mapping folder is
    deleted, so no resource tracker warns of a "leaked" folder or semaphore after the build's os._exit."""
    joblib = pytest.importorskip("joblib", reason="the docs extra is not installed (pip install '.[docs]')")
    sys.path.insert(0, str(DOCS))
    try:
        import build as docs_build
    finally:
        sys.path.remove(str(DOCS))
    from joblib.externals.loky import reusable_executor

    big = np.ones(300_000)  # over joblib's 1 MB: sent through a memory-mapped file in a temporary folder
    sums = joblib.Parallel(n_jobs=2, backend="loky")(joblib.delayed(np.sum)(big) for _ in range(3))
    assert sums == [300_000.0] * 3
    ex = reusable_executor._executor
    folders = list(ex._temp_folder_manager._cached_temp_folders.values())
    assert folders and all(Path(f).is_dir() for f in folders)
    processes = list(ex._processes.values())
    docs_build.stop_gallery_workers()
    assert not any(Path(f).exists() for f in folders)  # deleted, not left to the tracker
    assert all(p.exitcode == 0 for p in processes)  # each worker exited on its own (not killed: -15)


# --- _repr_html_ of the results that had none (issue 35) ------------------------------------------------------
# The numbers are formatted here from the objects' own fields (6 significant digits, as printed), not by
# glidecore.io.html_repr; each HTML must stay small however large the result (a summary, never one row per
# sample).

def g6(x) -> str:
    return f"{float(x):.6g}"


def g6s(xs) -> str:
    return ", ".join(g6(x) for x in xs)


def body_rows(html: str, caption: str) -> int:
    """Rows of the body of the table whose caption starts with ``caption`` (an AssertionError if none)."""
    for table in well_formed(html).iter("table"):
        cap = table.find("caption")
        if cap is not None and "".join(cap.itertext()).startswith(caption):
            return len(table.find("tbody").findall("tr"))
    raise AssertionError(f"no table captioned {caption!r}")


def test_many_glides_repr_html_summarises_any_number_of_glides():
    from glidecore.integrate.results import ManyGlides
    from glidecore.integrate.stops import Stop

    class Stub(ManyGlides):
        def __init__(self, status, t_end):
            self.status, self.t_end = status, t_end

    status = np.array([Stop.TIME_LIMIT] * 9_000 + [Stop.DATA_RANGE] * 1_000, dtype=object)
    t_end = np.linspace(0.5, 30.0, status.size)
    html = Stub(status, t_end)._repr_html_()
    cells = texts(html)
    assert "10000" in cells and "9000" in cells and "1000" in cells and "time_limit" in cells
    assert "alpha_range" in cells and "captured" not in cells and "0.5, 30" in cells
    assert "end time min, max (rescaled time)" in cells and "rescaled units" in html
    assert body_rows(html, "how the glides ended") == 2 and len(html) < 2_000


def test_one_solution_repr_html_has_the_stop_and_the_first_samples():
    from glidecore.integrate.one import OneSolution, solve_one
    from glidecore.integrate.stops import Stop, StopEvent

    t_eval = np.linspace(0.0, 2.0, 2_001)
    half = StopEvent(Stop.DATA_RANGE, lambda t, y: y[0] - 0.5)
    o = solve_one(lambda t, y: -y, (0.0, 2.0), [1.0, 2.0], method="DOP853", rtol=1e-12, atol=1e-14,
                  events=[half], t_eval=t_eval)
    assert abs(o.t_end - np.log(2.0)) < 1e-10  # y0 e^-t = 0.5 at t = ln 2
    html = o._repr_html_()
    cells = texts(html)
    assert "alpha_range" in cells and g6(np.log(2.0)) in cells and g6s([0.5, 1.0]) in cells
    n = int(np.sum(t_eval <= o.t_end))
    assert str(n) in cells and f"the first {OneSolution.HTML_ROWS} of {n} samples" in cells
    for k in range(OneSolution.HTML_ROWS):  # the first samples: t_k and y0 e^-t_k
        assert g6(t_eval[k]) in cells and g6(2.0 * np.exp(-t_eval[k])) in cells
    assert g6(t_eval[OneSolution.HTML_ROWS + 1]) not in cells
    assert body_rows(html, "the first") == OneSolution.HTML_ROWS and len(html) < 3_000


def test_many_solution_repr_html_counts_the_copies_and_shows_the_first():
    from glidecore.integrate.dop853 import ManySolution, solve_many

    y0 = np.vstack([np.arange(1.0, 41.0), -np.arange(1.0, 41.0)])
    m = solve_many(lambda y: -y, y0, 1.0)
    html = m._repr_html_()
    cells = texts(html)
    steps = np.array([len(t) - 1 for t in m.t])
    assert np.array_equal(steps, m.steps)
    assert "40" in cells and str(int(steps.sum())) in cells and f"{steps.min()}, {steps.max()}" in cells
    assert "time_limit" in cells and "1, 1" in cells
    for k in range(ManySolution.HTML_ROWS):  # the end state y0 e^-1 (DOP853 at rtol 1e-10)
        assert np.allclose(m.y[k][:, -1], y0[:, k] * np.exp(-1.0), rtol=1e-9, atol=0)
        assert g6s(m.y[k][:, -1]) in cells
    assert body_rows(html, "the first") == ManySolution.HTML_ROWS and len(html) < 3_000


@pytest.fixture(scope="module")
def sugar_branch():
    from glidecore.analysis.orbits import continue_orbits

    h = glidecore.critical_points("sugar_glider").hopf[0]
    return continue_orbits("sugar_glider", h, max_steps=3)


def test_periodic_orbit_repr_html_has_its_numbers_in_degrees(sugar_branch):
    o = sugar_branch.orbits[0]
    cells = texts(o._repr_html_())
    d = np.rad2deg
    assert "pitch (deg)" in cells and g6(d(o.pitch)) in cells and g6(d(o.alpha_e)) in cells
    assert "period (rescaled time)" in cells and g6(o.period) in cells and g6(o.s) in cells
    assert g6s(d([o.gamma_min, o.gamma_max])) in cells and g6s(d([o.alpha_min, o.alpha_max])) in cells
    assert g6s(o.x0) in cells
    mu = np.asarray(o.multipliers)
    other = mu[np.argmax(np.abs(mu - 1.0))]
    assert ("yes" if abs(other) < 1 else "no") in cells
    assert any(c.startswith("Periodic orbit (" + ("stable" if abs(other) < 1 else "unstable")) for c in cells)


def test_orbit_branch_repr_html_has_the_ends_and_the_prediction_escaped_and_bounded(sugar_branch):
    br = sugar_branch
    d = np.rad2deg
    cells = texts(br._repr_html_())
    pitch = d([o.pitch for o in br.orbits])
    assert br.end in cells and str(len(br.orbits)) in cells and g6(d(br.hopf.pitch)) in cells
    assert g6s([pitch.min(), pitch.max()]) in cells
    h = br.hopf
    period = 2 * np.pi / h.omega  # SI eq 6.42
    for o in br.orbits:
        amp = 2 * h.cl * np.sqrt(-h.d / h.lyapunov * (o.pitch - h.pitch))  # SI eq 6.43 (rad)
        assert g6(d(o.pitch)) in cells and g6(o.period) in cells and g6(d(amp)) in cells and g6(period) in cells
    bad = dataclasses.replace(br, end=HOSTILE)._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)
    many = dataclasses.replace(br, orbits=br.orbits * 250)
    html = many._repr_html_()
    assert f"the first {br.HTML_ROWS} of {len(many.orbits)} orbits" in texts(html)
    assert body_rows(html, "the first") == br.HTML_ROWS and len(html) < 6_000


@pytest.fixture(scope="module")
def synthetic_history():
    from glidecore.analysis import pitch_history as ph

    return ph.pitch_history(ph.synthetic_glide(lambda t: 0.03, factor=1, seed=3))


def test_pitch_history_repr_html_has_its_pitch_in_degrees_escaped_and_bounded(synthetic_history):
    from glidecore.analysis.pitch_history.html import HTML_ROWS

    h = synthetic_history
    html = h._repr_html_()
    cells = texts(html)
    d = np.rad2deg
    assert h.label in cells and h.species in cells and str(h.t.size) in cells and g6(h.t[-1] - h.t[0]) in cells
    assert "mean pitch (deg)" in cells and g6(h.effort.mean_deg) in cells
    assert g6(d(h.constant_pitch)) in cells and g6(d(h.constant_sd)) in cells
    assert g6(100 * h.error_reduction) in cells and g6(h.kappa2) in cells
    for key in ("history", "pitch_0", "constant"):
        m = h.comparisons[key]
        assert g6(m.rms_v) in cells and g6(m.rms_x) in cells
    assert g6s(h.launch[2:]) in cells and h.fit_check.line() in cells
    for k in range(HTML_ROWS):  # the first samples, the 95 % band recomputed from theta and its sd
        assert g6(h.t[k]) in cells and g6(d(h.theta[k])) in cells
        assert g6(d(h.theta[k] - 1.959963984540054 * h.theta_sd[k])) in cells
        assert g6(d(h.theta[k] + 1.959963984540054 * h.theta_sd[k])) in cells
    assert f"the first {HTML_ROWS} of {h.t.size} samples" in cells
    assert body_rows(html, "the first") == HTML_ROWS and len(html) < 8_000
    bad = dataclasses.replace(h, label=HOSTILE, species=HOSTILE)._repr_html_()
    assert "<script>" not in bad and HOSTILE in texts(bad)


def test_trial_histories_repr_html_has_the_means_and_one_row_per_trial(synthetic_history):
    from glidecore.analysis.pitch_history.html import HTML_TRIALS
    from glidecore.analysis.pitch_history.trials import TrialHistories

    h = synthetic_history
    hs = [dataclasses.replace(h, trial=100 + k, label=f"trial {100 + k}") for k in range(HTML_TRIALS + 5)]
    th = TrialHistories(hs, HOSTILE, 1.25, (0.75, 1.75), 1.5, (1.0, 2.0), 1.125, (0.625, 1.625), 0.5)
    html = th._repr_html_()
    cells = texts(html)
    assert "<script>" not in html and HOSTILE in cells and str(len(hs)) in cells
    assert "1.25" in cells and "0.75, 1.75" in cells and "1.5" in cells and "1, 2" in cells
    assert "1.125" in cells and "0.625, 1.625" in cells and "50" in cells and "mean error removed (%)" in cells
    assert "trial 100" in cells and f"trial {99 + HTML_TRIALS}" in cells and f"trial {100 + HTML_TRIALS}" not in cells
    assert g6(h.effort.mean_deg) in cells and g6(np.rad2deg(h.constant_pitch)) in cells
    assert g6(h.comparisons["history"].rms_v) in cells
    assert body_rows(html, "the first") == HTML_TRIALS and len(html) < 8_000


def test_design_result_repr_html_has_its_outcome_escaped_and_bounded():
    from glidecore.design.html import HTML_ROWS
    from glidecore.design.results import Infeasible
    from glidecore.design.run import DesignResult
    from glidecore.design.switch import SwitchResult
    from glidecore.design.verify import Row

    change = {"cl_rms": 0.0125, "cl_max_abs": 0.03125, "cl_max_at_deg": 12.5, "cl_rms_relative": 0.02,
              "cd_rms": 0.001, "cd_max_abs": 0.002, "cd_max_relative": 0.0625, "cd_max_relative_at_deg": 31.5,
              "cd_rms_relative": 0.015}
    rows = [Row(f"{HOSTILE} {k}", "glide angle", "20 +- 1 deg", f"{20 + k / 100:.2f} deg", k % 2 == 0, 20 + k / 100)
            for k in range(HTML_ROWS + 10)]
    res = DesignResult(HOSTILE, "not met", "/somewhere/my design.toml", "ab" * 32,
                       solver={"starts": 3, "feasible_starts": 2, "evaluations": 123, "variables": 9, "rows": 41},
                       change=change, verification=rows,
                       robustness={"samples": 50, "size": 0.05,
                                   "targets": [{"target": HOSTILE, "frequency": 0.875, "survives": 0.96}]},
                       switch=[SwitchResult("fmpy", "python FMI 2", False, {}, {}, note=HOSTILE)],
                       infeasible=Infeasible([{"group": HOSTILE, "what": "a limit", "violation": 0.5, "unit": "deg",
                                               "alpha_deg": 10.0}], 0, HOSTILE),
                       seconds={"solve": 1.5, "verify": 2.25}, message=HOSTILE)
    html = res._repr_html_()
    cells = texts(html)
    assert "<script>" not in html and HOSTILE in cells and f"{HOSTILE} 0" in cells
    assert "not met" in cells and "my design.toml" in cells and "/somewhere" not in html and "ab" * 32 in cells
    assert "123" in cells and "41" in cells and "0.0125" in cells and "0.03125" in cells and "12.5" in cells
    assert "RMS relative change of CD (%)" in cells and "1.5" in cells and "6.25" in cells and "31.5" in cells
    assert "87.5" in cells and "96" in cells and "3.75" in cells
    assert "20.00 deg" in cells and f"{20 + (HTML_ROWS - 1) / 100:.2f} deg" in cells
    assert f"{20 + HTML_ROWS / 100:.2f} deg" not in cells
    assert body_rows(html, "verification") == HTML_ROWS and len(html) < 12_000
    assert any(c.startswith("not found: ") and HOSTILE in c for c in cells)
