"""The smoke study's HTML report opened in a real browser: Debian's headless Chromium, driven by
Playwright (marker ``browser``; ``make test-browser`` installs both, then runs this file).

It fails when the page throws a JavaScript error (or logs one to the console), when a figure the
report names does not decode in the browser, when the report leaves out a figure the study made
(the paper's three per run, the 3-D view of each run with snapshots, the three phase diagrams),
when the report's own table of a run's results is empty, or when the study's results table
(runs.csv, shown by the report) has no row per run. The smoke study is built once (the session
fixture ``smoke``, tests/conftest.py).
"""

from __future__ import annotations

import base64
import csv
import io
import os
from pathlib import Path

import pytest
from wfhelpers import NEEDS_SNAKEMAKE

pytestmark = [pytest.mark.browser, NEEDS_SNAKEMAKE]

CHROMIUM = Path(os.environ.get("BANDSIM_CHROMIUM", "/usr/bin/chromium"))
# headless, and nothing that reaches the network or needs a GPU or a display
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
LOAD_TIMEOUT_MS = 120_000  # 3 s here when the machine is idle
RUN_FIGURES = ("spacetime.png", "binary.png", "delta_seg.png", "drum_3d.png")
PHASE_FIGURES = ("phase_oscillation.png", "phase_bands.png", "phase_cap_layer.png")

# every image result of the report, decoded by the browser itself: {path: [width, height] or error}
DECODE_FIGURES = """async () => {
    const out = {};
    for (const [path, r] of Object.entries(results)) {
        if (!r.mime_type.startsWith("image/")) continue;
        const img = new Image();
        img.src = r.data_uri;
        try { await img.decode(); out[path] = [img.naturalWidth, img.naturalHeight]; }
        catch (err) { out[path] = String(err); }
    }
    return out;
}"""


@pytest.fixture(scope="module")
def report(smoke):
    """The report opened in Chromium: (page, JavaScript errors seen, study, results folder)."""
    if not CHROMIUM.is_file():
        pytest.fail(f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium; make test-browser does it)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("Playwright is not installed (pip install -e '.[browser]'; make test-browser does it)")
    root, st, _ = smoke
    html = root / "results" / "smoke" / "report.html"
    errors = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.on("pageerror", lambda exc: errors.append(f"page error: {exc}"))
            page.on("console", lambda msg: errors.append(f"console {msg.type}: {msg.text}")
                    if msg.type == "error" else None)
            page.goto(html.as_uri(), wait_until="load", timeout=LOAD_TIMEOUT_MS)
            # the report is a React app: it has rendered when its menu is there
            page.wait_for_selector("#app nav, #app div", timeout=LOAD_TIMEOUT_MS)
            yield page, errors, st, root / "results" / "smoke"
        finally:
            browser.close()


def test_report_throws_no_javascript_error(report):
    page, errors, _, _ = report
    assert page.title() == "Snakemake Report"
    assert page.locator("#app").inner_text().strip(), "the report's app rendered nothing"
    assert not page.locator("#loading-screen").is_visible(), "the report never left its loading screen"
    assert errors == [], errors


def test_every_figure_of_the_study_loads_in_the_browser(report):
    page, errors, st, _ = report
    figures = page.evaluate(DECODE_FIGURES)
    expected = {f"results/smoke/runs/{rid}/{name}" for rid in st.ids for name in RUN_FIGURES}
    expected |= {f"results/smoke/summary/{name}" for name in PHASE_FIGURES}
    assert expected <= set(figures), f"figures the report leaves out: {sorted(expected - set(figures))}"
    bad = {path: size for path, size in figures.items()
           if not (isinstance(size, list) and min(size) > 100)}
    assert not bad, f"figures that do not load in the browser: {bad}"
    assert errors == [], errors


def test_results_tables_are_not_empty(report):
    """The report's own table of one run's results (its menu: Runs, then the run) lists that run's
    figures, and its 3-D view opens from there; the study's runs.csv, as the report carries it, has
    one row per run."""
    page, errors, st, _ = report
    rid = st.ids[0]
    page.get_by_text("Runs", exact=True).first.click()
    page.get_by_text(rid, exact=True).first.click()
    table = page.locator("#app table").first
    table.wait_for(timeout=LOAD_TIMEOUT_MS)
    text = table.inner_text()
    assert len(table.locator("tr").all()) >= 1 + len(RUN_FIGURES), text
    for label in ("space-time", "binary", "segregation function", "3-D view"):
        assert label in text, (label, text)

    # the run's 3-D view, opened from its row (the eye), is shown and loads
    table.locator("tr", has_text="3-D view").locator("a[iconname=eye]").click()
    uri = page.evaluate("results")[f"results/smoke/runs/{rid}/drum_3d.png"]["data_uri"]
    shown = "uri => [...document.querySelectorAll('#app img')].find(img => img.src === uri && img.complete)"
    page.wait_for_function(shown, arg=uri, timeout=LOAD_TIMEOUT_MS)
    assert page.evaluate(f"uri => ({shown})(uri).naturalWidth", uri) > 100

    results = page.evaluate("results")
    runs_csv = results["results/smoke/summary/runs.csv"]
    rows = list(csv.DictReader(io.StringIO(base64.b64decode(runs_csv["data_uri"].split(",", 1)[1]).decode())))
    assert sorted(r["run_id"] for r in rows) == sorted(st.ids)
    assert errors == [], errors


def test_the_3d_views_were_rendered_by_ovito(report):
    """make test-browser installs the Vulkan loader that OVITO's ray tracer needs: each run's 3-D
    view is then OVITO's, not the matplotlib stand-in (each drum_view log says which)."""
    _, _, st, results = report
    for rid in st.ids:
        log = (results / "logs" / "drum_view" / f"{rid}.log").read_text()
        assert "rendered with OVITO" in log and "(Tachyon)" in log, log
