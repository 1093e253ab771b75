"""The documentation site in a real browser (headless Chromium, as tests/test_report_browser.py): no console
error, no page wider than the window at 1000 px and 1400 px, API titles not under the "On this page" sidebar,
the figure-5 gallery page readable. Skipped with one line when the site is not built (``make docs``)."""

import pytest

from conftest import REPO

pytestmark = pytest.mark.slow

DOCS_HTML = REPO / "docs" / "_build" / "html"
#: pages of each kind: front page, user guide, API reference and a long-named API page, the gallery, the
#: figure-5 example, the architecture notes
PAGES = ("index.html", "guide/install.html", "guide/fmu.html", "guide/cli.html", "api.html",
         "generated/glidecore.velocity_polar_diagram.html", "generated/glidecore.Basins.html",
         "auto_gallery/index.html", "auto_gallery/plot_03_figure_5.html", "architecture.html")
WIDTHS = (1000, 1400)


def open_docs(browser, name: str, width: int):
    path = DOCS_HTML / name
    if not path.is_file():
        pytest.skip(f"docs not built: no {path.relative_to(REPO)} (make docs)")
    page = browser.new_page(viewport={"width": width, "height": 900})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.route("**/*", lambda r: r.continue_() if r.request.url.startswith(("file://", "data:")) else r.abort())
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    return page, errors


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("name", PAGES)
def test_docs_page_has_no_console_error_and_fits_the_window(browser, name, width):
    page, errors = open_docs(browser, name, width)
    try:
        over = page.evaluate("() => document.documentElement.scrollWidth - document.documentElement.clientWidth")
        assert errors == [], errors  # e.g. the theme's "Got invalid theme mode: . Resetting to auto."
        assert over <= 0, (name, width, over)
    finally:
        page.close()


@pytest.mark.parametrize("width", WIDTHS)
def test_an_api_page_title_is_not_cut_off_by_the_sidebar(browser, width):
    page, _ = open_docs(browser, "generated/glidecore.velocity_polar_diagram.html", width)
    try:
        r = page.evaluate("""() => {
            const h = document.querySelector('.bd-article h1'), s = document.querySelector('.bd-sidebar-secondary');
            const hr = h.getBoundingClientRect(), range = document.createRange();
            range.selectNodeContents(h);
            const text = range.getBoundingClientRect();
            // below 1200 px the theme makes the sidebar a hidden drawer (visibility: hidden)
            const visible = s && getComputedStyle(s).display !== 'none' && getComputedStyle(s).visibility !== 'hidden'
                && s.getBoundingClientRect().width > 0;
            return {text_right: text.right, h_right: hr.right, clipped: h.scrollWidth > h.clientWidth + 1,
                    sidebar_left: visible ? s.getBoundingClientRect().left : null};
        }""")
        assert not r["clipped"], r
        if r["sidebar_left"] is not None:
            assert r["text_right"] <= r["sidebar_left"] + 1, r  # the title's text ends before the sidebar
    finally:
        page.close()


@pytest.mark.parametrize("width", WIDTHS)
def test_the_figure_5_gallery_page_is_readable(browser, width):
    page, _ = open_docs(browser, "auto_gallery/plot_03_figure_5.html", width)
    try:
        imgs = page.eval_on_selector_all(
            "img.sphx-glr-single-img, img.sphx-glr-multi-img",
            "els => els.map(e => [e.getBoundingClientRect().width, e.naturalWidth])")
        pres = page.eval_on_selector_all(".sphx-glr-script-out pre", "els => els.map(e => e.scrollWidth - e.clientWidth)")
    finally:
        page.close()
    assert len(imgs) >= 6  # one figure per glider
    # shown at 60 % of their size or more: the labels (7-10 pt at 80 dpi) stay readable
    assert all(shown >= 0.6 * natural for shown, natural in imgs), imgs
    assert pres and all(extra <= 0 for extra in pres), pres  # the captions read without scrolling
