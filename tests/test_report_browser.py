"""The reports in a real browser: headless Chromium (Debian's package) driven by playwright.

Skipped with one line when playwright or Chromium is missing; .ci/run sets GLIDE_REQUIRE_BROWSER=1, which
makes a missing browser a failure (tests/conftest.py, fixture ``browser``).
"""

import json
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from conftest import ARTIFACTS, REPORT_SPECIES

#: whole reports or figure sets: `make check` skips them, `make test` runs them
pytestmark = pytest.mark.slow


def open_page(browser, path: Path, width: int = 1280):
    """Open ``path`` in a window ``width`` px wide; returns (page, console errors, requests that left file://)."""
    page = browser.new_page(viewport={"width": width, "height": 900})
    errors, outside = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))

    def route(r):
        if r.request.url.startswith(("file://", "data:")):
            r.continue_()
        else:
            outside.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    return page, errors, outside


@pytest.mark.parametrize("sid", REPORT_SPECIES + ("index",))
def test_page_loads_offline_without_errors_and_every_figure_renders(browser, built_reports, sid):
    page, errors, outside = open_page(browser, built_reports / f"{sid}.html")
    try:
        assert errors == [] and outside == []
        imgs = page.eval_on_selector_all("img", "els => els.map(e => [e.complete, e.naturalWidth, e.naturalHeight])")
        assert imgs and all(c and w > 0 and h > 0 for c, w, h in imgs)
        svgs = page.eval_on_selector_all(
            "svg", "els => els.map(e => { const r = e.getBoundingClientRect(); return [r.width, r.height]; })")
        if sid != "index" or svgs:
            assert svgs and all(w > 0 and h > 0 for w, h in svgs)
        n_svg = len(svgs)
        if sid != "index":
            assert n_svg >= 5  # coefficients, bifurcation, slider, VPD(s), units at least
    finally:
        page.close()


def _table(page):
    return page.eval_on_selector_all("#eq-body tr[data-type]", "rows => rows.map(r => [Number(r.dataset.gammaDeg), "
                                                              "Number(r.dataset.v), r.dataset.type])")


@pytest.mark.parametrize("sid", ["sugar_glider", "squirrel"])
def test_slider_changes_the_figure_and_table_to_glide_equilibria(browser, built_reports, cli, sid):
    page, errors, _ = open_page(browser, built_reports / f"{sid}.html")
    try:
        slider = page.locator("#pitch-slider")
        before_svg = page.inner_html("#slider-frame")
        k0 = int(slider.get_attribute("value"))
        lo = int(slider.get_attribute("min"))
        slider.focus()
        steps = 0
        for _ in range(6):  # keyboard: the arrow keys move the slider
            page.keyboard.press("ArrowLeft")
            steps += 1
        k = int(page.eval_on_selector("#pitch-slider", "e => e.value"))
        assert k == max(lo, k0 - steps)
        pitch = float(page.inner_text("#pitch-value"))
        assert page.inner_html("#slider-frame") != before_svg
        r = cli("equilibria", sid, "--pitch", pitch, "--json")
        assert r.returncode == 0, r.stderr
        want = json.loads(r.stdout)
        want = want["equilibria"] if isinstance(want, dict) else want
        got = _table(page)
        assert len(got) == len(want)
        for (g, v, t), w in zip(got, want):
            assert g == w["gamma_deg"] and v == w["v"] and t == w["type"]  # the very numbers, not rounded
        # and far away, at the other end of the range
        page.eval_on_selector("#pitch-slider", "e => { e.value = e.max; e.dispatchEvent(new Event('input')); }")
        pitch_hi = float(page.inner_text("#pitch-value"))
        assert pitch_hi > pitch
        want = json.loads(cli("equilibria", sid, "--pitch", pitch_hi, "--json").stdout)
        want = want["equilibria"] if isinstance(want, dict) else want
        assert [row[0] for row in _table(page)] == [w["gamma_deg"] for w in want]
        assert errors == []
    finally:
        page.close()


def test_links_resolve_and_fmu_links_validate(browser, built_reports):
    from fmpy.validation import validate_fmu

    checked = 0
    for name in ("index",) + REPORT_SPECIES:
        page, _, _ = open_page(browser, built_reports / f"{name}.html")
        try:
            hrefs = page.eval_on_selector_all("a[href]", "els => els.map(e => e.href)")
        finally:
            page.close()
        for h in hrefs:
            u = urlparse(h)
            if u.scheme != "file":
                continue
            target = Path(unquote(u.path))
            assert target.is_file(), (name, h)
            if target.suffix == ".fmu":
                assert validate_fmu(str(target)) == [], target
                checked += 1
    assert checked == 4 * len(REPORT_SPECIES)  # FMI 2 and FMI 3, Python-based and native, of every species


def test_screenshot_of_a_report_is_saved(browser, built_reports):
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page, _, _ = open_page(browser, built_reports / "sugar_glider.html")
    try:
        page.locator("#slider").scroll_into_view_if_needed()
        shot = ARTIFACTS / "report_sugar_glider.png"
        page.screenshot(path=str(shot), full_page=True)
        assert shot.stat().st_size > 10_000
    finally:
        page.close()


#: the viewport widths the pages must fit without a horizontal scroll bar (a laptop's window, a desktop's)
WIDTHS = (1000, 1400)


def overflow(page) -> dict:
    """How far the page is wider than its window (px; 0 when it fits), and the widest elements beyond it."""
    return page.evaluate("""() => {
        const w = document.documentElement.clientWidth, over = document.documentElement.scrollWidth - w;
        const wide = [...document.querySelectorAll('body *')].filter(e => e.getBoundingClientRect().right > w + 1)
            .slice(0, 5).map(e => e.tagName.toLowerCase() + (e.id ? '#' + e.id : '') + ' ' + Math.round(e.getBoundingClientRect().right));
        return {over: over, wide: wide};
    }""")


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("sid", REPORT_SPECIES + ("index",))
def test_no_page_is_wider_than_the_window(browser, built_reports, sid, width):
    page, errors, _ = open_page(browser, built_reports / f"{sid}.html", width)
    try:
        for d in page.query_selector_all("details"):  # the pitch histories' figures too
            d.evaluate("e => e.open = true")
        o = overflow(page)
        assert o["over"] <= 0, (sid, width, o)
        assert errors == []
    finally:
        page.close()


def test_the_index_explains_its_thumbnails(browser, built_reports):
    page, _, _ = open_page(browser, built_reports / "index.html")
    try:
        key = page.inner_text("#thumbnail-key")
        n_thumbs = page.eval_on_selector_all(".card img", "els => els.length")
    finally:
        page.close()
    assert n_thumbs >= len(REPORT_SPECIES) - 1  # the trials sit under the kinematic squirrel's card
    # the key names the colours, markers and shading the thumbnails draw (the squirrel's branch has them all)
    for label in ("stable node", "stable focus", "saddle", "fold", "no data at these angles of attack"):
        assert label in key, (label, key)
