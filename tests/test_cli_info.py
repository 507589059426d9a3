"""``aero2 info``: through :func:`pipeline.cli.main`, on every native format."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pipeline import cli
from pipeline.commands import info
from pipeline.logs import write_run
from pipeline.run import FaultLabels, Run, RunMeta
from pipeline.signals import COMMAND_SIGNALS, IMU_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS


@pytest.fixture(autouse=True)
def only_info(monkeypatch):
    """Test this subcommand alone, whatever else is (not yet) registered."""
    monkeypatch.setattr(cli, "SUBCOMMANDS", {"info": info})


def make_run(n: int = 500) -> Run:
    t = np.arange(n) / 250.0
    cols = STATE_SIGNALS + REFERENCE_SIGNALS + COMMAND_SIGNALS + ("accel_x", "accel_y")
    rng = np.random.default_rng(7)
    data = pd.DataFrame(rng.uniform(-1, 1, (n, len(cols))), index=pd.Index(t, name="time"), columns=list(cols))
    data.loc[data.index[10], "accel_y"] = np.nan
    meta = RunMeta(
        sample_rate=250.0,
        source="simulation",
        seed=11,
        scenario="one-blade",
        controller="lqr-ff",
        model="hardware",
        extra={"noise": float("nan")},
    )
    labels = FaultLabels(blades=(0, 2), gamma=(0.0, 0.3), onset=1.25)
    return Run(data, meta, labels)


@pytest.mark.parametrize("suffix", [".mcap", ".csv", ".parquet"])
def test_info_text(tmp_path, capsys, suffix):
    run = make_run()
    p = write_run(run, tmp_path / f"r{suffix}")
    assert cli.main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    fmt = suffix[1:]
    assert f"format      {fmt}" in out
    assert "samples     500 at 250 Hz" in out
    assert "duration    1.996 s" in out
    assert "state       present  pitch yaw pitch_rate yaw_rate" in out
    assert "motor       absent" in out and "diagnosis   absent" in out
    assert "imu         partial  accel_x accel_y  (missing accel_z gyro_x gyro_y gyro_z)" in out
    assert "location motor1; blades 0, 2; gamma 0, 0.3; onset 1.25 s" in out
    assert "seed 11; scenario one-blade; model hardware; controller lqr-ff" in out
    lo, hi = run.data["pitch"].min(), run.data["pitch"].max()
    assert f"pitch       {lo:.6g} .. {hi:.6g} rad" in out
    assert "accel_y" in out and "(1 NaN)" in out


def test_info_json(tmp_path, capsys):
    run = make_run()
    p = write_run(run, tmp_path / "r.mcap")
    assert cli.main(["info", "--json", str(p)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["format"] == "mcap" and s["samples"] == 500 and s["sample_rate_hz"] == 250.0
    assert s["duration_s"] == pytest.approx(499 / 250)
    assert s["signals"]["command"] == {"status": "present", "present": ["voltage0", "voltage1"], "missing": []}
    assert s["signals"]["imu"]["status"] == "partial"
    assert s["signals"]["imu"]["missing"] == list(IMU_SIGNALS[2:])
    assert s["labels"]["location"] == "motor1" and s["labels"]["onset_s"] == 1.25
    assert s["metadata"]["seed"] == 11 and s["metadata"]["extra"] == {"noise": None}  # NaN -> null
    assert s["ranges"]["yaw"]["min"] == run.data["yaw"].min()
    assert s["ranges"]["yaw"]["unit"] == "rad" and s["ranges"]["voltage0"]["unit"] == "V"
    assert s["ranges"]["accel_y"]["nan"] == 1
    assert s["warnings"] == []


def test_info_reports_truncation_warning(tmp_path, capsys):
    from pipeline.logs import write_mcap

    p = tmp_path / "long.mcap"
    write_mcap(make_run(4000), p, chunk_size=1 << 14)
    raw = p.read_bytes()
    p.write_bytes(raw[: len(raw) // 2])
    assert cli.main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "warnings\n  - " in out and "truncated" in out


@pytest.mark.parametrize(
    "content, match",
    [
        (b"", "is empty"),
        (bytes(range(256)) * 8, "not a recognised log format"),
        (b"\x89MCAP0\r\n\x00\x01", "truncated or damaged"),
        (b"time,theta\n0,1\n", "lacks required column"),
    ],
)
def test_info_bad_file_is_exit_2_with_one_line(tmp_path, capsys, content, match):
    p = tmp_path / "bad.log"
    p.write_bytes(content)
    assert cli.main(["info", str(p)]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("aero2 info: error: ") and match in lines[0]


def test_info_missing_file_and_help(tmp_path, capsys):
    assert cli.main(["info", str(tmp_path / "nope.mcap")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert cli.main(["info", "--help"]) == 0
    assert "--json" in capsys.readouterr().out


def test_info_with_a_mapping_reads_a_foreign_csv(tmp_path, capsys):
    t = np.arange(100) / 500
    p = tmp_path / "rig.csv"
    cols = "t,theta,psi,vp,vy\n" + "".join(f"{a},{0.1 * a},{0.2 * a},{1.0},{-1.0}\n" for a in t)
    p.write_text(cols)
    rc = cli.main(["info", str(p), "--json", "--map", "t=time,theta=pitch,psi=yaw,vp=voltage0,vy=voltage1"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    s = json.loads(out.out)
    assert s["samples"] == 100 and any("derived" in w or "rate" in w for w in s["warnings"])


def test_truncated_native_csv_drops_the_partial_row_with_a_warning(tmp_path):
    from pipeline.logs import read_run

    run = make_run()
    p = tmp_path / "a.csv"
    write_run(run, p)
    b = p.read_bytes()
    p.write_bytes(b[: int(len(b) * 0.5)])
    cut = read_run(p)
    assert any("middle of a line" in w for w in cut.warnings)
    assert not cut.data.iloc[-1].isna().any()


def test_summary_is_a_typed_object_with_the_json_form(tmp_path):
    from pipeline.logs.summary import summarize

    run = make_run()
    s = summarize(write_run(run, tmp_path / "r.parquet"))
    assert s.signals["imu"].status == "partial" and s.signals["imu"].present == ["accel_x", "accel_y"]
    assert s.ranges["accel_y"].nan == 1 and s.ranges["pitch"].unit == "rad"
    d = s.to_dict()
    assert list(d) == [
        "file",
        "format",
        "source",
        "samples",
        "sample_rate_hz",
        "duration_s",
        "start_s",
        "signals",
        "other_signals",
        "labels",
        "metadata",
        "ranges",
        "warnings",
    ]
    assert d["ranges"]["accel_y"] == {
        "min": s.ranges["accel_y"].min,
        "max": s.ranges["accel_y"].max,
        "unit": "m/s^2",
        "nan": 1,
    }
