"""The report's figures and sections from logs: Fig. 6 and 7, order spectra, real logs, escaping (``aero2 report``)."""

from __future__ import annotations

import re

import pytest
from _report_data import feature_table, metrics

from pipeline.cli import main
from pipeline.features import feature_table_of_files, log_names
from pipeline.logs import collect_logs, write_run
from pipeline.report.index import build_report
from pipeline.simulation import simulate_logs


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    """Short logs of the five conditions (3 s) and of Fig. 7 (15.5 s: compared from 5 s after the 10 s onset)."""
    root = tmp_path_factory.mktemp("sim")
    simulate_logs(root / "paper", "paper", duration=3.0, workers=1)
    simulate_logs(root / "fig7", "fig7", duration=15.5, workers=1)
    paths = collect_logs([root / "paper"])
    feats = feature_table_of_files(paths, log_names(paths), estimator=False)
    return root, feats


@pytest.mark.slow
def test_figures_from_the_logs_are_embedded(sim, tmp_path):
    import json

    root, feats = sim
    feats.to_parquet(tmp_path / "f.parquet")
    (tmp_path / "m.json").write_text(json.dumps(metrics()))
    out = tmp_path / "index.html"
    argv = ["report", str(tmp_path / "f.parquet"), "--out", str(out), "--logs", str(root / "paper")]
    assert main([*argv, "--fig7", str(root / "fig7"), "--classifier", str(tmp_path / "m.json"), "--dpi", "40"]) == 0
    page = out.read_text()
    srcs = re.findall(r'<img alt="([^"]*)" src="([^"]{0,30})', page)
    alts = [a for a, _ in srcs]
    assert len(srcs) >= 6 and all(s.startswith("data:image/png;base64,") for _, s in srcs)
    want = (
        "Fig. 6 analogue",
        "Fig. 7",
        "accelerometer spectrum",
        "rotor-order vibration spectra",
        "confusion matrices",
    )
    for alt in (*want, "feature ranking"):
        assert alt in alts
    assert not re.search(r'(src|href)="(https?:)?//', page)  # nothing fetched: one offline file
    assert "Fig. 6 not drawn" not in page and "Fig. 7 not drawn" not in page
    # Fig. 7's findings are checked on the logs, not left open
    page_obj = build_report(feats, logs=None, fig7=root / "fig7")
    fig7 = [f for f in page_obj.findings if f["source"] == "Fig. 7"]
    assert all(f["verdict"] != "not checked" for f in fig7) and "motor1" in fig7[0]["ours_detail"]


def test_log_folder_without_the_conditions_is_a_clear_error(tmp_path, capsys):
    feats = tmp_path / "f.parquet"
    feature_table().to_parquet(feats)
    (tmp_path / "logs").mkdir()
    (tmp_path / "logs" / "other.csv").write_text("t,pitch\n0,0\n")
    assert main(["report", str(feats), "--out", str(tmp_path / "r.html"), "--logs", str(tmp_path / "logs")]) == 2
    err = capsys.readouterr().err.strip()
    assert "healthy" in err and len(err.splitlines()) == 1 and not (tmp_path / "r.html").exists()
    assert main(["report", str(feats), "--out", str(tmp_path / "r.html"), "--real", str(tmp_path / "nope")]) == 2


def test_strings_from_logs_are_escaped(tmp_path):
    """A log named with markup, and a file that is no log, show as text; the page has no injected element."""
    real = tmp_path / "real"
    real.mkdir()
    res = simulate_logs(tmp_path / "one.mcap", duration=2.0, workers=1)
    write_run(res.runs[0], real / "<b onmouseover=alert(1)>x&y.csv")
    (real / "<img src=x onerror=alert(2)>.mcap").write_bytes(b"not an mcap file")
    page = build_report(feature_table(), real=real)
    assert "<b onmouseover" not in page.html and "&lt;b onmouseover=alert(1)&gt;x&amp;y.csv" in page.html
    assert "<img src=x" not in page.html and "&lt;img src=x onerror=alert(2)&gt;.mcap" in page.html
    assert any("unreadable" in w for w in page.warnings)
    names = [r for r in re.findall(r"<h3>([^<]*): (?:healthy|fault|unreliable|unreadable)</h3>", page.html)]
    assert len(names) == 2


@pytest.mark.slow
def test_real_log_beside_the_simulated(real_log, tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "SATURATION_ANGLE.mat").symlink_to(real_log("SATURATION_ANGLE.mat"))  # a link, not a copy
    page = build_report(feature_table(), real=real)
    assert 'id="real"' in page.html and "SATURATION_ANGLE.mat" in page.html and "simulated: healthy" in page.html
    assert re.search(r"SATURATION_ANGLE\.mat</td><td>5</td><td[^>]*>(healthy|fault|unreliable)</td>", page.html)
    assert "m1_voltage" in page.html  # the reader's warning about the unreliable row is shown
