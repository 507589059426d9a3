"""The HTML report of the paper's Tables 2-6 (pipeline.report, ``aero2 report``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from _report_data import feature_table, metrics
from markupsafe import escape

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.report import PAPER_TABLES, compare, render_report
from pipeline.report.classifier import check_metrics
from pipeline.report.findings import FINDINGS, check_findings
from pipeline.report.paper_tables import shortfalls


@pytest.fixture()
def table():
    df = feature_table()
    df.loc["1-blade", "pitch_sd"] = math.radians(0.07)  # exactly the paper's 0.07 deg
    df.loc["8-blade", "yaw_rise_time"] = np.nan
    return df


def test_compare_puts_ours_beside_the_published_values(table):
    t = compare(table)
    assert list(t) == ["table2", "table3", "table4", "table5", "table6"]
    row = t["table4"]["rows"][1]
    assert row["condition"] == "1-blade"
    assert row["cells"][0]["paper"] == 0.07
    assert row["cells"][0]["ours"] == pytest.approx(0.07)  # rad -> deg
    assert row["cells"][0]["diff"] == pytest.approx(0.0, abs=1e-12)
    v = t["table2"]["rows"][0]["cells"][1]  # healthy pitch rise time
    assert v["paper"] == 0.64 and v["ours"] == pytest.approx(table.loc["healthy", "pitch_rise_time"])
    assert v["diff"] == pytest.approx(v["ours"] - 0.64)
    assert t["table3"]["rows"][4]["cells"][1]["ours"] is None  # NaN feature: shown as missing, not 0
    assert all(c["ours"] is None for r in t["table6"]["rows"] for c in r["cells"])  # not reproduced: said so
    assert sum(len(tab.published) for tab in PAPER_TABLES) == 25


def test_html_shows_every_published_number_and_the_gap(table):
    page = render_report(table, source="x.parquet")
    for tab in PAPER_TABLES:
        assert str(escape(tab.title)) in page
    for pub in ("5.29", "32.7", "3.1", "1.41", "0.85"):
        assert pub in page
    assert "Not reproduced: no open-loop feature table" in page
    assert page.count("<table>") == 6  # five paper tables and the vibration table
    assert 'id="findings-table"' in page and page.count("<img ") == 2  # paper-vs-ours and the 1P bars
    assert "http://" not in page and "https://" not in page  # one offline file


def test_missing_condition_is_a_clear_error(table, tmp_path, capsys):
    p = tmp_path / "f.parquet"
    table.drop(index="4-blade").to_parquet(p)
    out = tmp_path / "r.html"
    assert main(["report", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "4-blade" in err and len(err.splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    "damage, msg",
    [
        (
            lambda df: df.astype({"pitch_rise_time": object}).assign(pitch_rise_time="both"),
            "column pitch_rise_time holds",
        ),
        (lambda df: pd.concat([df, df.loc[["2-blade"]]]), "more than one row 2-blade"),
    ],
)
def test_a_damaged_csv_table_is_a_clear_error(table, tmp_path, capsys, damage, msg):
    """Found by fuzzing (tests/test_fuzz_commands.py): a CSV cell that is not a number, a row twice."""
    p = tmp_path / "f.csv"
    damage(table).to_csv(p)
    out = tmp_path / "r.html"
    assert main(["report", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_a_parquet_table_with_damaged_metadata_is_a_clear_error(table, tmp_path, capsys):
    """Found by fuzzing: pandas' metadata naming a dtype that does not exist raised TypeError."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.Table.from_pandas(table)
    meta = json.loads(t.schema.metadata[b"pandas"])
    meta["columns"][0]["numpy_type"] = "float65"
    p = tmp_path / "f.parquet"
    pq.write_table(t.replace_schema_metadata({b"pandas": json.dumps(meta).encode()}), p)
    out = tmp_path / "r.html"
    assert main(["report", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "not a readable feature table" in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_cli_writes_html_and_metrics(table, tmp_path, capsys):
    p = tmp_path / "f.csv"
    table.to_csv(p)
    out, met = tmp_path / "r.html", tmp_path / "m.json"
    assert main(["report", str(p), "--out", str(out), "--metrics", str(met), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert json.loads(met.read_text()) == printed["tables"]
    assert {f["verdict"] for f in printed["findings"]} <= {"reproduced", "not reproduced", "not checked"}
    assert "<html" in out.read_text()
    assert main(["report", str(p), "--out", str(tmp_path / "r.txt")]) == 2
    assert main(["report", str(tmp_path / "nope.parquet"), "--out", str(out)]) == 2


def test_table6_from_the_open_loop_table(table):
    ol = table.copy()
    ol["pitch_free_omega_n"] = [0.56, 0.57, 0.58, 0.59, 0.60]
    t = compare(table, ol)["table6"]
    assert [r["cells"][0]["ours"] for r in t["rows"]] == [0.56, 0.57, 0.58, 0.59, 0.60]
    assert t["rows"][0]["cells"][0]["diff"] == pytest.approx(0.56 - 0.70)
    assert t["rows"][4]["cells"][0]["paper"] is None and t["rows"][4]["cells"][0]["diff"] is None  # not measured
    with pytest.raises(Exception, match="open-loop feature table has no row"):
        compare(table, ol.drop(index="healthy"))


def test_empty_cells_say_why_and_short_runs_warn(table, tmp_path, caplog):
    short = table.copy()
    short[["pitch_steps", "yaw_steps"]] = 0.0  # runs too short to hold a step
    short.loc[:, [c for c in short.columns if c.startswith(("pitch_", "yaw_")) and "steps" not in c]] = np.nan
    short.loc["healthy", "yaw_steps"] = 2.0  # steps, none settled
    t = compare(short)
    cell = t["table2"]["rows"][0]["cells"][0]
    assert cell["ours"] is None and "no reference step" in cell["why"] and cell["mark"] == 1
    yaw = t["table3"]["rows"][0]["cells"]
    assert "never reached 90 %" in yaw[1]["why"] and "no step settled" in yaw[0]["why"]
    lines = shortfalls(t)
    assert len(lines) == 4 and lines[0].startswith("Table 2: 15 of 15") and "too short" in lines[0]
    p = tmp_path / "short.parquet"
    short.to_parquet(p)
    out = tmp_path / "r.html"
    with caplog.at_level("WARNING", logger="pipeline"):
        assert main(["report", str(p), "--out", str(out)]) == 0
    assert any("Table 2: 15 of 15" in r.message for r in caplog.records)
    page = out.read_text()
    assert 'id="warnings"' in page and "no reference step in the run" in page and "<sup>1</sup>" in page
    # a full table has no warning
    assert shortfalls(compare(table.fillna(1.0))) == []


def test_findings_are_computed_from_the_numbers(table):
    tab = table.copy()
    tab["pitch_sd"] = np.radians([0.05, 0.09, 0.05, 0.04, 0.04])  # 1-blade largest, as the paper
    first = check_findings(compare(tab), tab)[0]
    assert first["claim"].startswith("One broken blade gives the largest steady-state SD of the pitch")
    assert first["paper"] is True and first["ours"] is True and first["verdict"] == "reproduced"
    tab.loc["8-blade", "pitch_sd"] = np.radians(0.5)
    first = check_findings(compare(tab), tab)[0]
    assert first["verdict"] == "not reproduced" and "8-blade" in first["ours_detail"] and first["why"]
    by_claim = {f["claim"]: f for f in check_findings(compare(tab), tab)}
    sse = by_claim["Faults increase the steady-state error of the pitch"]
    assert sse["paper"] is False and "1-blade" in sse["paper_detail"]  # the paper's own 0.00 % at 1 blade
    fig7 = [f for f in by_claim.values() if f["source"] == "Fig. 7"]
    assert fig7 and all(f["verdict"] == "not checked" and "--fig7" in f["why"] for f in fig7)
    short = [f for f in check_findings(compare(tab), tab, fig7={"onset": 10.0}) if f["source"] == "Fig. 7"]
    assert len(short) == len(fig7) and all(f["verdict"] == "not checked" and "end before" in f["why"] for f in short)
    assert by_claim[FINDINGS[11].claim]["verdict"] == "not checked"  # Table 6 without a free-decay table


def test_classifier_section_from_a_metrics_file(table, tmp_path, capsys):
    feats, met = tmp_path / "f.parquet", tmp_path / "metrics.json"
    table.to_parquet(feats)
    met.write_text(json.dumps(metrics()))
    out = tmp_path / "r.html"
    assert main(["report", str(feats), "--out", str(out), "--classifier", str(met)]) == 0
    page = out.read_text()
    assert 'id="classifier"' in page and page.count("<img ") == 4  # + confusion matrices and ranking
    assert "0.79" in page and "40 training runs" in page
    assert "<b>1 of 213</b> (1 of the held-out set's 13, 0 of the false-alarm check's 200" in page
    bad = metrics()
    bad["location"]["confusion"] = [[1, 2], [3, 4]]  # 2 x 2 for 3 labels
    met.write_text(json.dumps(bad))
    capsys.readouterr()
    assert main(["report", str(feats), "--out", str(tmp_path / "b.html"), "--classifier", str(met)]) == 2
    err = capsys.readouterr().err.strip()
    assert "not 3 x 3" in err and len(err.splitlines()) == 1 and not (tmp_path / "b.html").exists()
    with pytest.raises(InputError, match="non-negative integer"):
        check_metrics({"kind": {"labels": ["a"], "confusion": [[-1]]}})
