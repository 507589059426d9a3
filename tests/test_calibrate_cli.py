"""``aero2 calibrate`` through ``pipeline.cli.main``: files, JSON, report, validation, errors."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml
from _calibration_data import write_pd_log

from aero2sim.params import HardwareParams
from pipeline.cli import main
from pipeline.logs import write_run
from pipeline.rigfile import read_params
from pipeline.run import Run, RunMeta


@pytest.fixture(scope="module")
def short_log(tmp_path_factory):
    """A 2 s log: enough for the argument checks, which fail before any fit."""
    return write_pd_log(tmp_path_factory.mktemp("short") / "rig-s.csv", seed=1, duration=2.0)


@pytest.mark.slow
def test_calibrate_writes_loadable_yaml_json_and_report(simulated_rig):
    cal = simulated_rig  # `aero2 calibrate rig-a.csv --out rig.yaml --report report.html --json`, once a session
    assert cal.code == 0, cal.err
    summary = cal.summary
    for k in ("fit_1s", "fit_free_run", "fit_one_step", "fit_0.1s", "fit_0.5s"):
        assert set(summary[k]) == {"pitch", "yaw"}
    assert summary["fit_1s"]["pitch"] > summary["held_out"]["paper"]["fit_1s"]["pitch"]
    p = read_params(cal.rig)  # what `aero2 simulate --params` does
    assert isinstance(p, HardwareParams)
    doc = yaml.safe_load(cal.rig.read_text())
    meta = doc["calibration"]
    assert meta["source_logs"][0]["signs"] == [-1, 1]  # the flipped pitch was detected
    assert "km" in meta["kept_prior"] and "rotor-speed" in meta["kept_prior"]["km"]
    assert set(meta["fit_held_out"]) == {"paper", "table1", "prior", "calibrated"}
    assert all("stderr" in v for v in meta["fitted"].values())
    html = cal.report.read_text()
    assert "data:image/png;base64," in html and "<script" not in html and "http" not in html.split("<body>")[1]
    assert "paper" in html and "Table 1" in html and "calibrated" in html


@pytest.mark.slow
def test_validate_prints_fits_for_another_log(simulated_rig, capsys):
    cal = simulated_rig
    assert cal.code == 0, cal.err
    assert main(["calibrate", "--validate", str(cal.other), "--params", str(cal.rig), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["scored"] == "whole log"
    assert res["fit_1s"]["pitch"] is not None and res["fit_free_run"]["yaw"] is not None
    assert res["fit_1s"]["pitch"] > res["models"]["paper"]["fit_1s"]["pitch"]
    # a calibration log is only scored on its held-out part
    assert main(["calibrate", "--validate", str(cal.log), "--params", str(cal.rig), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["scored"].startswith("held-out part only")


@pytest.mark.slow
def test_validate_says_what_the_fit_figure_means_and_shows_progress(simulated_rig, capsys):
    """A newcomer reads "pitch 85 %": the output says what 100 % and 0 % are; progress goes to stderr, -q hides it."""
    cal = simulated_rig
    assert cal.code == 0, cal.err
    assert main(["calibrate", "--validate", str(cal.other), "--params", str(cal.rig)]) == 0
    out = capsys.readouterr()
    assert "100 % = the model predicts the logged angle exactly" in out.out and "higher is better" in out.out
    assert out.err.startswith("aero2 calibrate: scoring the parameters")
    assert main(["-q", "calibrate", "--validate", str(cal.other), "--params", str(cal.rig)]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["calibrate", "LOG"], "--out FILE is required"),
        (["calibrate", "LOG", "--out", "x.txt"], "must end in .yaml"),
        (["calibrate", "LOG", "--out", "x.yaml", "--holdout", "1.5"], "--holdout must be in"),
        (["calibrate", "--validate", "LOG"], "needs --params"),
        (["calibrate", "LOG", "--out", "x.yaml", "--free", "Jp"], "unknown parameter"),
        (["calibrate", "LOG", "--out", "x.yaml", "--signs", "2,1"], "--signs must be"),
        (["calibrate", "nope.csv", "--out", "x.yaml"], "no such file"),
        (["calibrate"], "at least one LOG"),
        (["calibrate", "LOG", "--out", "x.yaml", "--long-horizon", "soon"], "--long-horizon must be auto"),
        (["calibrate", "LOG", "--out", "x.yaml", "--long-horizon", "0.5"], "longer than --horizon"),
    ],
)
def test_bad_input_exits_2_with_one_line(short_log, tmp_path, capsys, argv, msg):
    log = str(short_log)
    argv = [log if a == "LOG" else (str(tmp_path / a) if a.endswith((".yaml", ".txt")) else a) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1


def test_too_short_log_is_a_clear_error(tmp_path, capsys):
    t = np.arange(0, 1.0, 0.002)
    df = pd.DataFrame(
        {
            "pitch": 0.1 * np.sin(t),
            "yaw": 0 * t,
            "pitch_rate": 0 * t,
            "yaw_rate": 0 * t,
            "voltage0": 5 + 0 * t,
            "voltage1": 0 * t,
        },
        index=pd.Index(t, name="time"),
    )
    p = tmp_path / "short.csv"
    write_run(Run(df, RunMeta(sample_rate=500.0)), p)
    assert main(["calibrate", str(p), "--out", str(tmp_path / "r.yaml")]) == 2
    assert "shorter than" in capsys.readouterr().err
    assert not (tmp_path / "r.yaml").exists()
