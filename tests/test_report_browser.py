"""The report as a person sees it: reports/index.html rendered in headless Chromium (Debian's ``chromium``).

Skips, saying why, where no Chromium is installed (``.ci/run`` installs it).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest
from _report_data import detection_doc, feature_table, metrics

from pipeline.report.index import build_report

pytestmark = pytest.mark.slow
BROWSER = next((b for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)
needs_browser = pytest.mark.skipif(
    BROWSER is None, reason="no headless Chromium on PATH (apt-get install chromium; .ci/run installs it)"
)
#: Injected into a copy of the page: after load, counts the images decoded and shown and the tables laid out.
_CHECK = """<script>window.addEventListener("load", function () {
  var imgs = [].slice.call(document.images);
  var shown = imgs.filter(function (i) {
    return i.complete && i.naturalWidth > 0 && i.getBoundingClientRect().height > 50; });
  var tables = [].slice.call(document.querySelectorAll("table")).filter(function (t) {
    return t.getBoundingClientRect().height > 20; });
  var p = document.createElement("pre"); p.id = "aero2-check";
  p.textContent = JSON.stringify({images: imgs.length, shown: shown.length, tables: tables.length,
                                  height: document.body.scrollHeight});
  document.body.appendChild(p);
});</script>"""


def _browser(*args, timeout=60):
    cmd = [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    df = feature_table(1)
    out = tmp_path_factory.mktemp("browser") / "index.html"
    rep = build_report(df, df, classifier=metrics(), detection=detection_doc(), source="<i>table</i>.parquet")
    out.write_text(rep.html)
    return out, rep


@needs_browser
def test_page_renders_with_tables_and_figures_visible(page):
    path, rep = page
    check = path.with_name("check.html")
    check.write_text(path.read_text().replace("</body>", _CHECK + "</body>"))
    dom = _browser("--dump-dom", check.as_uri())
    found = re.search(r'<pre id="aero2-check">([^<]*)</pre>', dom.stdout)
    assert found, f"no check result in the DOM; stderr: {dom.stderr[-500:]}"
    seen = json.loads(found.group(1))
    assert seen["images"] == rep.n_figures == 5 and seen["shown"] == seen["images"]  # every figure decoded, shown
    assert seen["tables"] == rep.html.count("<table") and seen["tables"] >= 12  # Tables 2-6, findings, detection ...
    assert "<i>table</i>" not in dom.stdout and "&lt;i&gt;table&lt;/i&gt;" in dom.stdout  # escaped, not markup


@needs_browser
def test_screenshot_is_not_blank(page):
    import matplotlib.image as mpimg

    path, _ = page
    shot = path.with_name("shot.png")
    res = _browser("--window-size=1280,4000", f"--screenshot={shot}", path.as_uri())
    assert shot.is_file(), f"no screenshot; stderr: {res.stderr[-500:]}"
    img = mpimg.imread(shot)[..., :3]
    assert img.shape[0] == 4000 and img.shape[1] == 1280
    ink = (img < 0.9).any(axis=2)
    assert ink.mean() > 0.03  # text, table rules and figures, not an empty page
    rows = np.flatnonzero(ink.any(axis=1))
    assert rows[-1] - rows[0] > 2000  # content down the page, not one line at the top
    blue = (img[..., 2] > 0.6) & (img[..., 0] < 0.3)  # matplotlib's C0 bars of the paper-vs-ours figure
    assert blue.sum() > 2000
    grey = np.all(np.abs(img - 0.94) < 0.01, axis=2)  # the tables' #f0f0f0 header cells
    assert grey.sum() > 5000
