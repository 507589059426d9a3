"""The detection table (``pipeline.detection_table``, ``aero2 detection-table``): its arithmetic, its input checks,
and a small simulated table that does not depend on how the runs are split over processes."""

from __future__ import annotations

import json

import pytest
from _report_data import detection_doc, detection_rows

from pipeline import detection_table as dt
from pipeline.cli import main
from pipeline.errors import InputError


def test_summary_counts_detections_delays_and_wrong_or_early_alarms():
    healthy = [detection_rows(0.0, detected=(False, False), time=(None, None)) for _ in range(60)]  # 1 h
    healthy[3] = detection_rows(0.0, detected=(True, False), time=(12.0, None))
    faulty = [
        detection_rows(0.5, time=(31.5, None)),
        detection_rows(0.5, time=(34.0, None)),
        detection_rows(0.3, detected=(True, True), time=(32.0, 33.0)),  # motor1 is not faulty: a wrong-motor alarm
        detection_rows(0.3, detected=(True, False), time=(20.0, None)),  # before the onset: not a detection
        detection_rows(0.7, time=(30.5, None)),
    ]
    s = dt.summarise(healthy, faulty)
    sim = s["simulated"]
    assert sim["hours"] == pytest.approx(1.0) and sim["false_alarms"] == 1 and sim["per_hour"] == pytest.approx(1.0)
    assert sim["per_hour_upper95"] == pytest.approx(4.744, abs=1e-3)  # exact Poisson bound for 1 alarm in 1 h
    assert [r["run"] for r in sim["not_healthy"]] == [3]
    by = {f["gamma"]: f for f in s["faults"]}
    assert set(by) == {0.3, 0.5, 0.7}
    assert (by[0.5]["detected"], by[0.5]["faulty_motors"]) == (2, 2)
    assert by[0.5]["delay_median"] == pytest.approx(2.75) and by[0.5]["delay_max"] == pytest.approx(4.0)
    assert (by[0.3]["detected"], by[0.3]["wrong_motor"], by[0.3]["early"]) == (1, 1, 1)
    assert by[0.5]["rate_lower95"] == pytest.approx(0.05 ** (1 / 2))  # Clopper-Pearson, 2 of 2
    assert s["smallest_reliable"] == 0.5  # 0.3 has a wrong-motor alarm
    assert "real" not in s


def test_no_false_alarm_still_bounds_the_rate_by_the_hours_watched():
    healthy = [detection_rows(0.0, detected=(False, False), time=(None, None)) for _ in range(24)]  # 0.4 h
    s = dt.summarise(healthy, [])
    assert s["simulated"]["per_hour"] == 0.0
    assert s["simulated"]["per_hour_upper95"] == pytest.approx(2.9957 / 0.4, rel=1e-3)  # the "rule of three"
    assert s["faults"] == [] and s["smallest_reliable"] is None


def test_markdown_and_check_table_read_the_document():
    doc = detection_doc()
    assert dt.check_table(doc) is doc
    md = dt.markdown(doc)
    assert "| 0.5 | 1 | 1/1 |" in md and "Smallest γ detected reliably" in md and md.rstrip().endswith("0.5.")
    for bad, msg in (({"format": "x"}, "not a detection table"), ({**doc, "faults": [{"gamma": "a"}]}, "gamma")):
        with pytest.raises(InputError, match=msg):
            dt.check_table(bad)


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--healthy", "-1"], "--healthy and --faulty must be >= 0"),
        (["--healthy", "0", "--faulty", "0"], "not both 0"),
        (["--duration", "40"], "> 45 s with faulty runs"),
        (["--duration", "nan"], "--duration"),
        (["--workers", "-2"], "--workers"),
        (["--real", "no/such/folder"], "not a directory"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, argv, msg):
    out = tmp_path / "d.json"
    assert main(["detection-table", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_out_must_be_json(tmp_path, capsys):
    assert main(["detection-table", "--out", str(tmp_path / "d.txt")]) == 2
    assert "--out must end in .json" in capsys.readouterr().err


@pytest.mark.slow
def test_a_small_table_is_the_same_whatever_the_chunks_and_processes(monkeypatch, tmp_path, capsys):
    pairs = dt.rig_scenarios(2, 3, faulty=True, duration=50.0)  # gamma 0.1 and 0.3 on motor 0, PD
    one = dt.diagnose_runs(pairs, workers=1)  # one chunk, this process
    monkeypatch.setattr(dt, "CHUNK", 1)
    two = dt.diagnose_runs(pairs, workers=2)  # one run per chunk, two processes
    assert one == two
    assert [r["gamma"] for r in one] == [[0.1, 0.0], [0.3, 0.0]] and all(25 <= r["onset"] <= 40 for r in one)
    # the command end to end, on a table this small: one healthy run, its verdict and hours
    out = tmp_path / "d.json"
    assert main(["detection-table", "--healthy", "1", "--faulty", "0", "--duration", "30", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert dt.check_table(doc)["simulated"]["runs"] == 1
    assert doc["simulated"]["hours"] == pytest.approx(30 / 3600)
    assert sum(doc["simulated"]["verdicts"].values()) == 1 and doc["faults"] == []
    assert "detection table ->" in capsys.readouterr().out
