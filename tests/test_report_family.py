"""`glide report` on a Reynolds family and on a finite-wing species (issue 33): the family's page is written and
parses, its curves are at the Reynolds numbers of the stable glides (checked against
glidecore.analysis.reynolds with Re* written out here), the sections not computed for a family are stated,
hostile file names are escaped, and identical members give the single polar's equilibria; a finite-wing
species' page shows the section polar beside the wing's curves and says which it analyses."""

import math
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from glidecore import load_species_file
from glidecore.analysis.equilibria import equilibria
from glidecore.analysis.reynolds import family_of, reynolds_equilibria, rhs
from glidecore.report.family_page import ABSENT, glide_label

HERE = Path(__file__).parent / "data" / "solver_polars"
FAMILY = HERE / "family"
G, RHO, MU = 9.81, 1.204, 1.81e-5  # glide's defaults: g, air at 20 C (kg/m^3, Pa s)
MASS, AREA, CHORD = 0.1, 0.015, 0.06
VOID = {"meta", "br", "img", "input", "hr", "link", "col", "wbr", "source", "area", "base"}


def _scales(mass, area, chord, rho=RHO):
    """(Re*, V*, T*) from eq 2.4 written out: eps = rho c S / (2 m), V* = sqrt(c g / eps), Re* = rho c V* / mu."""
    eps = rho * chord * area / (2 * mass)
    v = math.sqrt(chord * G / eps)
    return rho * chord * v / MU, v, math.sqrt(chord / (G * eps))


class _Page(HTMLParser):
    """The tags of a page (each start matched by its end), and the rows of its tables by table id."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.errors, self.rows, self.ids, self.table, self.text = [], [], {}, set(), None, []
        self.handlers = []  # attributes that run script (on...=)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.handlers += [f"{tag} {k}" for k in a if k.lower().startswith("on")]
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "table":
            self.table = a.get("id")
        if tag == "tr" and self.table:
            self.rows.setdefault(self.table, []).append(a)
        if tag not in VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.handlers += [f"{tag} {k}" for k, _ in attrs if k.lower().startswith("on")]
        if "id" in dict(attrs):
            self.ids.add(dict(attrs)["id"])

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else None}>")
            return
        self.stack.pop()
        if tag == "table":
            self.table = None

    def handle_data(self, data):
        self.text.append(data)


def _text(page: _Page) -> str:
    """The page's text as a reader sees it: whitespace runs as one space."""
    return re.sub(r"\s+", " ", "".join(page.text))


def _parse(html: str) -> _Page:
    p = _Page()
    p.feed(html)
    p.close()
    assert not p.errors, p.errors[:3]
    assert p.stack == [], p.stack
    return p


@pytest.fixture(scope="module")
def family_page_html(tmp_path_factory):
    """The page of the SD7003 family at one size, written once through the command line."""
    from glidecore.cli import main

    out = tmp_path_factory.mktemp("family_report")
    assert main(["report", str(FAMILY), "--mass", str(MASS), "--area", str(AREA), "--chord", str(CHORD),
                 "--out", str(out)]) == 0
    return out, (out / "family.html").read_text(encoding="utf-8")


def test_the_page_is_written_self_contained_and_parses(family_page_html):
    out, html = family_page_html
    assert sorted(p.name for p in out.iterdir()) == ["family.html"]  # one page, nothing linked beside it
    page = _parse(html)
    for anchor in ("summary", "curves", "equilibria", "bifurcation", "absent", "provenance", "glide-curves",
                   "equilibria-table", "critical-points", "members"):
        assert anchor in page.ids, anchor
    # offline: no script, no stylesheet or image fetched from anywhere
    assert "<script" not in html and "<link" not in html and "<img" not in html
    assert not any(s in html for s in ('src="http', "src='http", 'href="http', "url(http"))
    assert html.count("<svg") == 2  # the curves and the bifurcation diagram, inline


def test_the_curves_are_at_the_reynolds_numbers_of_the_stable_glides(family_page_html):
    _, html = family_page_html
    page = _parse(html)
    re_star, v_star, t_star = _scales(MASS, AREA, CHORD)
    shown = page.rows["glide-curves"][1:]  # after the header row
    table = page.rows["equilibria-table"][1:]
    fam = family_of(FAMILY)
    pitches = sorted({float(r["data-pitch-deg"]) for r in table})
    assert len(pitches) >= 3 and 0.0 in pitches
    want = [e for p in pitches for e in reynolds_equilibria(fam, math.radians(p), re_star)]
    assert len(table) == len(want)
    for row, e in zip(table, want):  # every equilibrium: its Re and its speed in m/s
        assert float(row["data-reynolds"]) == pytest.approx(e.reynolds, rel=1e-12)
        assert float(row["data-reynolds"]) == pytest.approx(re_star * e.v, rel=1e-12)
        assert float(row["data-v-m-s"]) == pytest.approx(e.v * v_star, rel=1e-12)
        assert row["data-type"] == e.type
        assert np.max(np.abs(rhs(math.radians(e.gamma_deg), e.v, math.radians(e.pitch_deg), fam, re_star))) < 1e-12
    stable = [e for e in want if e.type.startswith("stable")]
    assert len(shown) == len(stable) >= 3
    for row, e in zip(shown, stable):  # one curve per stable equilibrium, labelled with its Re and pitch
        assert float(row["data-reynolds"]) == pytest.approx(e.reynolds, rel=1e-12)
        pitch = float(row["data-pitch-deg"])  # the page's pitch, as given to reynolds_equilibria above
        assert pitch == pytest.approx(e.pitch_deg, abs=1e-12)
        label = glide_label({"reynolds": e.reynolds, "pitch_deg": pitch, "type": e.type})
        assert label == f"Re {e.reynolds:.4g} (pitch {pitch:g} deg, {e.type})"
        assert label in html.split("<svg")[1]  # in the figure's legend (SVG text kept as text)
    assert "members (Re 60000, 100000, 200000)" in html


def test_the_sections_not_computed_for_a_family_are_stated(family_page_html):
    _, html = family_page_html
    text = _text(_parse(html))
    assert len(ABSENT) >= 5
    for section, sentence in ABSENT:
        assert f"{section}. {sentence}" in text, section
    # and none of them is there anyway (with a fixed-Re model)
    for anchor in ('id="pitch-slider"', 'id="vpds"', 'id="orbits"', 'id="fmu"', ".fmu", 'id="linear"'):
        assert anchor not in html


def test_the_bifurcation_table_is_the_re_dependent_diagrams(tmp_path, cli):
    from glidecore.analysis.reynolds_bifurcation import reynolds_bifurcation

    # a heavier animal of the same shape, with a fold and a Hopf point: the page's are the Re-dependent diagram's
    re_star = _scales(0.3, 0.015, 0.06)[0]
    d = reynolds_bifurcation(family_of(FAMILY), re_star)
    r = cli("report", FAMILY, "--mass", 0.3, "--area", 0.015, "--chord", 0.06, "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    page = _parse((tmp_path / "family.html").read_text(encoding="utf-8"))
    got = [float(x["data-reynolds"]) for x in page.rows["critical-points"][1:] if "data-reynolds" in x]
    want = [f.reynolds for f in d.folds] + [h.reynolds for h in d.hopf]
    assert len(d.folds) == len(d.hopf) == 1
    assert got == pytest.approx(want, rel=1e-12)
    html = (tmp_path / "family.html").read_text(encoding="utf-8")
    (h,) = d.hopf  # the page gives the Hopf point's first Lyapunov coefficient and type, not "not computed"
    assert h.lyapunov is not None and h.criticality in ("supercritical", "subcritical")
    assert f"first Lyapunov coefficient {h.lyapunov:.4g} ({h.criticality}" in html
    assert "not computed for a family" not in html


def test_hostile_file_names_are_escaped(tmp_path, cli):
    evil = '<img src=x onerror=alert(1)>&"\''
    folder = tmp_path / f"fam{evil}"
    folder.mkdir()
    for k, f in enumerate(sorted(FAMILY.glob("*.txt"))):
        text = f.read_text().replace("Calculated polar for: SD7003", "Calculated polar for: SD<b onmouseover=x>")
        (folder / f"{evil}{k}.txt").write_text(text)
    r = cli("report", folder, "--mass", MASS, "--area", AREA, "--chord", CHORD, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    pages = list((tmp_path / "out").glob("*.html"))
    assert len(pages) == 1 and pages[0].parent == tmp_path / "out"
    assert all(c.isalnum() or c in "_-." for c in pages[0].name)
    html = pages[0].read_text(encoding="utf-8")
    page = _parse(html)
    assert page.handlers == [] and "<img" not in html and "<b " not in html
    assert "&lt;img src=x onerror=alert(1)&gt;&amp;&#34;&#39;0.txt" in html  # the member's name, escaped
    assert "SD&lt;b onmouseover=x&gt;" in html


def test_identical_members_give_the_single_polars_equilibria(tmp_path):
    from glidecore.report.family_page import family_page
    from glidecore.scaling import Scales
    from glidecore.species.files import family_file

    single = HERE / "sd7003_xflr5_661.txt"
    folder = tmp_path / "same"
    folder.mkdir()
    for re_ in ("0.001", "0.100", "10.000"):  # Re 1e3, 1e5, 1e7: every glide's Re is inside
        text = single.read_text()
        assert "Re =     0.100 e 6" in text
        (folder / f"m{re_}.txt").write_text(text.replace("Re =     0.100 e 6", f"Re =  {re_} e 6"))
    page = family_page(family_file(folder), Scales.from_mass_area(MASS, CHORD, AREA, RHO), RHO, "test", "same")
    model = load_species_file(single).coefficients()
    assert page["pitches_deg"]
    got = page["equilibria"]
    want = [(p, e.as_dict()) for p in page["pitches_deg"] for e in equilibria(model, math.radians(p))]
    assert len(got) == len(want) >= 3
    exact = 0
    for g, (p, w) in zip(got, want):
        assert g["pitch_deg"] == p
        # the page's state solves the single polar's equations (eq 2.7-2.8, written out) to rounding
        gam, v = math.radians(g["gamma_deg"]), g["v"]
        cl, cd = model.clcd(gam + math.radians(p))
        assert abs(-v * cl + math.cos(gam) / v) < 1e-13 and abs(-v * v * cd + math.sin(gam)) < 1e-13
        # and is today's equilibrium: to 1e-12 where today's root is solved to rounding; in the steep dives,
        # where today's own residual is larger (up to ~1e-10), to the accuracy that residual allows
        tol = 1e-12 if w["residual"] < 1e-13 else 1e-9
        exact += tol == 1e-12
        assert g["gamma_deg"] == pytest.approx(w["gamma_deg"], abs=tol)
        assert g["alpha_deg"] == pytest.approx(w["alpha_deg"], abs=tol)
        assert g["v"] == pytest.approx(w["v"], rel=tol)
        assert g["type"] == w["type"]
        ev, ew = (np.sort_complex([complex(*x) for x in e]) for e in (g["eigenvalues"], w["eigenvalues"]))
        assert np.allclose(ev, ew, rtol=tol, atol=tol * np.max(np.abs(ew)))
    assert exact >= 3


def test_a_family_toml_carries_its_size_and_a_size_needs_a_family(tmp_path, cli):
    shutil.copytree(FAMILY, tmp_path / "sd7003_polars")
    f = tmp_path / "animal.toml"
    f.write_text('name = "SD7003 animal"\n[data]\npolar = "sd7003_polars"\n'
                 "[physical]\nchord_cm = 6.0\nmass_g = 100.0\narea_cm2 = 150.0\n")
    r = cli("report", f, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    page = _parse((tmp_path / "out" / "animal.html").read_text(encoding="utf-8"))
    re_star = _scales(0.1, 0.015, 0.06)[0]  # the [physical] table's size
    fam = family_of(tmp_path / "sd7003_polars")
    for row in page.rows["glide-curves"][1:]:
        e = [x for x in reynolds_equilibria(fam, math.radians(float(row["data-pitch-deg"])), re_star)
             if x.type.startswith("stable")]
        assert any(float(row["data-reynolds"]) == pytest.approx(x.reynolds, rel=1e-12) for x in e)
    r = cli("report", FAMILY, "--out", tmp_path / "o2")
    assert r.returncode == 2 and "give the animal's size with --mass KG --area M2 --chord M" in r.stderr
    r = cli("report", FAMILY, "--mass", MASS, "--out", tmp_path / "o3")
    assert r.returncode == 2 and "--area and --chord missing" in r.stderr
    r = cli("report", HERE / "sd7003_xflr5_661.txt", "--mass", MASS, "--area", AREA, "--chord", CHORD,
            "--out", tmp_path / "o4")
    assert r.returncode == 2 and "only a Reynolds family takes a size" in r.stderr
    assert not (tmp_path / "o2").exists() and not (tmp_path / "o4").exists()


def _wing_species(tmp_path):
    shutil.copy(HERE / "naca0012_xfoil699.pol", tmp_path / "naca0012.pol")
    f = tmp_path / "wing.toml"
    f.write_text('name = "wing"\n[data]\npolar = "naca0012.pol"\n[wing]\naspect_ratio = 6.0\noswald = 0.9\n')
    return f


def test_a_finite_wings_figure_shows_the_section_polar_and_the_wings_curves(tmp_path):
    from glidecore.io.polars import read_polar
    from glidecore.report.species_figures import coefficient_figure

    sp = load_species_file(_wing_species(tmp_path))
    model = sp.coefficients()
    fig = coefficient_figure(sp, model)
    lines = {ln.get_label(): ln for ax in fig.axes for ln in ax.get_lines()}
    pol = read_polar(tmp_path / "naca0012.pol")  # the section's points, read here, not through the figure
    x, y = lines["section $c_l$ (2-D polar)"].get_data()
    np.testing.assert_array_equal(x, pol.alpha_deg)
    np.testing.assert_array_equal(y, pol.cl)
    np.testing.assert_array_equal(lines["section $c_d$ (2-D polar)"].get_data()[1], pol.cd)
    np.testing.assert_array_equal(lines["section $c_l/c_d$ (2-D polar)"].get_data()[1], pol.cl / pol.cd)
    # the wing's points: the lifting-line transform of those, written out (alpha = alpha_2d + CL/(pi e AR))
    k = 1 / (math.pi * 0.9 * 6.0)
    xw, yw = lines["$C_L$ wing (lifting line)"].get_data()
    pre = pol.alpha_deg <= 12.0  # pre-stall (CL max at 12 deg)
    np.testing.assert_allclose(xw[: pre.sum()], pol.alpha_deg[pre] + np.rad2deg(k * pol.cl[pre]), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(yw, model.lift.values)
    assert "$C_L$ fit" in lines and "$C_L/C_D$ fit (wing)" in lines


def test_a_species_without_a_wing_keeps_its_figure_labels():
    from glidecore.report.species_figures import coefficient_figure
    from glidecore.species import get_species

    sp = get_species("sugar_glider")
    labels = {ln.get_label() for ax in coefficient_figure(sp, sp.coefficients()).axes for ln in ax.get_lines()}
    assert {"$C_L$ data", "$C_D$ data", "$C_L$ fit", "$C_D$ fit", "$C_L/C_D$ fit"} <= labels
    assert not any("section" in x or "wing" in x for x in labels)


@pytest.mark.slow
def test_a_finite_wings_page_says_which_curves_it_analyses(tmp_path, cli):
    r = cli("report", _wing_species(tmp_path), "--out", tmp_path / "out", "--jobs", 1)
    assert r.returncode == 0, r.stderr
    html = (tmp_path / "out" / "wing.html").read_text(encoding="utf-8")
    text = _text(_parse(html))
    assert "The curves analysed are the finite wing's" in text and "aspect ratio 6, Oswald e 0.9" in text
    assert "dashed, faint: the section polar itself" in text
    assert "<th>curves analysed</th><td>finite wing (" in html
    assert "lifting-line theory (AR 6, e 0.9) applies" in text
    coeff = html.split('id="coefficients"')[1].split('id="bifurcation"')[0]
    assert "section $c_l$ (2-D polar)" in coeff and "$C_L$ wing (lifting line)" in coeff


def test_families_and_species_in_one_command_each_get_their_pages(cli, monkeypatch, tmp_path):
    import glidecore.report
    import glidecore.report.family_report as fr

    seen, pages = [], []
    monkeypatch.setattr(glidecore.report, "build_reports", lambda out, species=None, **kw: seen.append(species) or [])

    def page(out, fam, scales, rho, label, pid):  # the routing only: the page itself is tested above
        pages.append((Path(fam["file"]), scales.epsilon, pid))
        return Path(out) / f"{pid}.html"

    monkeypatch.setattr(fr, "write_family_report", page)
    r = cli("report", "constant", FAMILY, "--species", "snake", "--mass", MASS, "--area", AREA, "--chord", CHORD,
            "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    assert seen == [["constant", "snake"]]  # the species' report as before, without the family
    eps = RHO * CHORD * AREA / (2 * MASS)
    assert pages == [(FAMILY, pytest.approx(eps, rel=1e-15), "family")] and str(tmp_path / "family.html") in r.stdout
    seen.clear()
    assert cli("report", FAMILY, "--mass", MASS, "--area", AREA, "--chord", CHORD, "--out", tmp_path).returncode == 0
    assert seen == [] and len(pages) == 2  # a family alone: no species report (not every registered species)


def test_a_family_whose_page_would_be_a_species_page_is_refused(cli, monkeypatch, tmp_path):
    import glidecore.report

    monkeypatch.setattr(glidecore.report, "build_reports", lambda out, species=None, **kw: [])
    shutil.copytree(FAMILY, tmp_path / "snake")
    r = cli("report", tmp_path / "snake", "snake", "--mass", MASS, "--area", AREA, "--chord", CHORD,
            "--out", tmp_path / "out")
    assert r.returncode == 2 and "would both write snake.html" in r.stderr
    shutil.copytree(FAMILY, tmp_path / "index")
    r = cli("report", tmp_path / "index", "--mass", MASS, "--area", AREA, "--chord", CHORD, "--out", tmp_path / "out")
    assert r.returncode == 2 and "overwrite the report's own index file" in r.stderr
    assert not (tmp_path / "out" / "index.html").exists()
