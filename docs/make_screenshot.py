"""Regenerate the README's screenshot of a report (docs/report_sugar_glider.png) in headless Chromium.

    python docs/make_screenshot.py [REPORTS_DIR]

REPORTS_DIR holds a built sugar_glider.html (default: reports/, as ``make report`` writes). Needs playwright
and Debian's chromium (``apt-get install chromium``).
"""

import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

OUT = Path(__file__).resolve().parent / "report_sugar_glider.png"
page_path = Path(sys.argv[1] if len(sys.argv) > 1 else "reports") / "sugar_glider.html"

with sync_playwright() as pw:
    browser = pw.chromium.launch(executable_path="/usr/bin/chromium", headless=True, args=["--no-sandbox"])
    page = browser.new_page(viewport={"width": 1150, "height": 900})
    page.goto(page_path.resolve().as_uri())
    page.eval_on_selector("#pitch-slider", "e => { e.value = String(e.max - 6); e.dispatchEvent(new Event('input')); }")
    top = page.eval_on_selector("#slider", "e => e.getBoundingClientRect().top + window.scrollY")
    bottom = page.eval_on_selector(".slider-box", "e => e.getBoundingClientRect().bottom + window.scrollY")
    page.screenshot(path=str(OUT), full_page=True, clip={"x": 0, "y": top - 10, "width": 1150, "height": bottom - top + 20})
    browser.close()
print(OUT)
