"""The report's detection table (``--detection``) and rig file (``--params``, ``--calibration-log``) sections."""

from __future__ import annotations

import json

import pytest
from _calibration_data import write_pd_log
from _report_data import detection_doc, feature_table

from aero2sim.params import HardwareParams
from pipeline.cli import main
from pipeline.report.index import build_report
from pipeline.rigfile import write_rig_file


@pytest.mark.slow
def test_detection_section_shows_the_table_the_figure_and_escapes_log_names():
    evil = "<b onmouseover=alert(1)>.mat"
    doc = detection_doc(real_name=evil)
    page = build_report(feature_table(), detection=doc)
    html = page.html
    assert 'id="detection-faults"' in html and 'id="detection-alarms"' in html and 'id="detection-real"' in html
    assert html.count("<tr><td>0.") == 4  # one row per gamma
    assert "γ = 0.5." in html  # the smallest gamma detected reliably, from the numbers
    assert evil not in html and "&lt;b onmouseover=alert(1)&gt;.mat" in html
    assert "<i>fine</i>" not in html  # a reason string from a log is escaped too
    assert 'alt="detection rate and delay against gamma; false alarms per hour" src="data:image/png;base64,' in html


def test_a_wrong_detection_file_is_one_line_and_no_page(tmp_path, capsys):
    feats = tmp_path / "f.csv"
    feature_table().to_csv(feats)
    out = tmp_path / "r.html"
    for content, msg in (("{", "not a JSON file"), (json.dumps({"format": "other"}), "not a detection table")):
        bad = tmp_path / "d.json"
        bad.write_text(content)
        assert main(["report", str(feats), "--out", str(out), "--detection", str(bad)]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1
        assert not out.exists()
    assert main(["report", str(feats), "--out", str(out), "--detection", str(tmp_path / "none.json")]) == 2
    assert main(["report", str(feats), "--out", str(out), "--calibration-log", str(feats)]) == 2
    assert "--calibration-log needs --params" in capsys.readouterr().err


def test_a_plain_parameter_file_shows_what_differs_from_the_defaults(tmp_path):
    rig = write_rig_file(HardwareParams().replace(Kpp=0.004), tmp_path / "rig.yaml")
    page = build_report(feature_table(), rig=rig)
    html = page.html
    assert 'id="rig-params"' in html and "a plain parameter file" in html
    row = html.split('<td class="txt">Kpp</td>')[1].split("</tr>")[0]
    assert "0.00321" in row and "0.004" in row and "+24.6 %" in row and "set in the file" in row
    assert "no calibration log given" in html and 'id="rig-fits"' not in html


@pytest.mark.slow
def test_a_rig_calibrated_from_a_simulated_log_shows_its_fits_and_the_response(simulated_rig, tmp_path):
    cal = simulated_rig  # `aero2 calibrate` of a 14 s simulated log (pitch flipped), shared with test_calibrate_cli
    assert cal.code == 0, cal.err
    feats = tmp_path / "f.csv"
    feature_table().to_csv(feats)
    out = tmp_path / "r.html"
    argv = ["report", str(feats), "--out", str(out), "--params", str(cal.rig), "--calibration-log", str(cal.log)]
    assert main(argv) == 0
    html = out.read_text()
    assert "written by aero2 calibrate" in html and 'id="rig-fits"' in html
    for name in ("Kpp", "Kyy", "Ksp"):
        assert f'<td class="txt">{name}</td>' in html
    assert "kept the prior" in html  # what the calibration did not fit, with its reason
    assert html.count('alt="rig file fit') == 3  # recorded fits; free run and 1 s ahead, measured vs model
    assert f"Measured vs model: {cal.log}, its held-out part, 7.0 s on" in html  # where the fit did not see the data


def test_a_damaged_calibration_section_is_one_line(tmp_path, capsys):
    feats = tmp_path / "f.csv"
    feature_table().to_csv(feats)
    out = tmp_path / "r.html"
    for section in ({"fitted": {"Kpp": {"stderr": "big"}}}, {"fit_held_out": {"calibrated": [1, 2]}}):
        rig = write_rig_file(HardwareParams(), tmp_path / "rig.yaml", calibration=section)
        assert main(["report", str(feats), "--out", str(out), "--params", str(rig)]) == 2
        err = capsys.readouterr().err
        assert "its calibration section is not readable" in err and err.count("\n") == 1
        assert not out.exists()


def test_a_calibration_log_too_short_to_draw_is_said_and_the_page_still_written(tmp_path):
    log = write_pd_log(tmp_path / "rig-a.csv", seed=1, duration=1.0)  # the 1 s-ahead prediction needs 1.2 s
    rig = write_rig_file(HardwareParams().replace(Kpp=0.004), tmp_path / "rig.yaml")
    html = build_report(feature_table(), rig=rig, calibration_log=log).html
    assert 'id="rig-params"' in html and "not drawn" in html and "at least 1.2 s needed" in html
    assert 'alt="rig file fit' not in html  # no measured-vs-model figure from a log too short for it
