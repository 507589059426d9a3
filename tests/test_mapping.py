"""Mapping syntax, units, presets, and mappings applied to CSV/Parquet tables."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import InputError, MissingSignalError
from pipeline.logs import read_run, write_csv, write_mcap
from pipeline.logs.mapping import parse_mapping
from pipeline.logs.presets import detect_rows_preset, detect_topics_preset, list_presets, load_preset
from pipeline.logs.table_mapping import apply_mapping_table
from pipeline.logs.units import parse_unit
from pipeline.run import Run, RunMeta
from pipeline.signals import CANONICAL_SIGNALS


def test_rows_string():
    m = parse_mapping("DataPDControl:t,voltage0,pitch_ref,pitch[deg],voltage1,_,yaw")
    assert m.layout == "rows" and m.variable == "DataPDControl" and m.n_rows == 7
    assert m.time.row == 0 and m.canonical == ("voltage0", "pitch_ref", "pitch", "voltage1", "yaw")
    assert [s.row for s in m.signals] == [1, 2, 3, 4, 6]
    by_name = {s.canonical: s for s in m.signals}
    assert by_name["pitch"].scale == pytest.approx(math.pi / 180)
    any_var = parse_mapping(":time[ms],pitch,yaw,voltage0,voltage1")
    assert any_var.variable is None and any_var.time.scale == 1e-3


def test_fields_string_units_either_side_and_topics():
    m = parse_mapping(
        "/imu.linear_acceleration.x=accel_x, /enc.p[counts:2880]=pitch, /a.b.yaw_deg=yaw[deg],stamp[ms]=time"
    )
    assert m.layout == "fields"
    by_name = {s.canonical: s for s in m.signals}
    assert by_name["pitch"].scale == pytest.approx(2 * math.pi / 2880)
    assert by_name["yaw"].scale == pytest.approx(math.pi / 180)
    assert (m.time.source, m.time.scale) == ("stamp", 1e-3)
    topics = m.topics()
    assert topics["/imu"][0][1] == "linear_acceleration.x" and topics["/a"][0][1] == "b.yaw_deg"
    # a topic with dots resolves against the file's topics, longest first
    m2 = parse_mapping("/rig.v2/state.pitch=pitch")
    assert list(m2.topics(["/rig.v2/state", "/rig"])) == ["/rig.v2/state"]
    assert m2.topics(["/rig.v2/state"])["/rig.v2/state"][0][1] == "pitch"


@pytest.mark.parametrize(
    "unit, canonical, factor",
    [
        ("deg", "pitch", math.pi / 180),
        ("rad", "yaw", 1.0),
        ("counts:4096", "yaw", 2 * math.pi / 4096),
        ("counts:2048", "speed0", 2 * math.pi / 2048),
        ("rpm", "speed1", 2 * math.pi / 60),
        ("deg/s", "gyro_z", math.pi / 180),
        ("mV", "voltage0", 1e-3),
        ("mA", "current1", 1e-3),
        ("g", "accel_z", 9.80665),
        ("ms", "time", 1e-3),
        ("scale:0.5", "gamma0", 0.5),
        ("DEG", "pitch", math.pi / 180),
        (None, "pitch", 1.0),
    ],
)
def test_units(unit, canonical, factor):
    assert parse_unit(unit, canonical) == pytest.approx(factor)


@pytest.mark.parametrize(
    "spec, msg",
    [
        ("quanser-pd-2dfo", "unknown mapping preset 'quanser-pd-2dfo'; did you mean 'quanser-pd-2dof'"),
        ("a=pitchh", "'pitchh' is not a canonical signal name; did you mean 'pitch'"),
        ("a=pitch[V]", "unit 'V' is a unit of voltage but pitch is measured as angle"),
        ("a=speed0[deg]", "units for rate: rad/s, deg/s, rpm"),
        ("a=pitch[furlong]", "unknown unit 'furlong'"),
        ("a=pitch[counts:-5]", "counts per revolution must be > 0"),
        ("a[deg]=pitch[deg]", "give the unit once"),
        ("a=pitch,b=pitch", "pitch is mapped twice"),
        ("V:t,pitch,time", "two time rows"),
        ("a=", "expected source=signal"),
        ("   ", "empty mapping"),
        ("missing.yaml", "mapping file missing.yaml not found"),
        ("9bad var:t,pitch", "is not a MAT variable name"),
    ],
)
def test_parse_errors(spec, msg):
    with pytest.raises(InputError, match=msg.replace("(", r"\(").replace("[", r"\[")):
        parse_mapping(spec)


def test_yaml_file_and_dict(tmp_path):
    y = tmp_path / "m.yaml"
    y.write_text(
        "name: my-rig\nsignals:\n  pitch: {source: enc_p, unit: 'counts:2880'}\n  yaw: enc_y[counts:4096]\n"
        "  voltage0: u0\n  voltage1: u1\ntime: {source: ts, unit: us}\nwarnings: [yaw encoder slips]\n"
    )
    m = parse_mapping(y)
    assert m.origin == str(y) and m.time.scale == 1e-6 and m.warnings == ("yaw encoder slips",)
    assert parse_mapping(str(y)).signals == m.signals
    y.write_text("signals: {pitch: a}\nrowz: [t]\n")
    with pytest.raises(InputError, match="unknown key 'rowz'; did you mean 'rows'"):
        parse_mapping(y)
    y.write_text("signals: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        parse_mapping(y)
    with pytest.raises(InputError, match="either 'rows'"):
        parse_mapping({"rows": ["t", "pitch"], "signals": {"yaw": "y"}})
    with pytest.raises(InputError, match="must be a preset name"):
        parse_mapping(42)


def test_presets():
    presets = list_presets()
    assert set(presets) >= {"quanser-pd-2dof", "quanser-open-loop-11", "ros2-aero2"}
    pd2 = presets["quanser-pd-2dof"]
    assert pd2.n_rows == 7 and pd2.time.row == 0
    assert pd2.canonical == ("voltage0", "pitch_ref", "pitch", "voltage1", "yaw_ref", "yaw")
    assert [s.source for s in pd2.signals][:2] == ["Vp", "pitch_ref"]
    ol = presets["quanser-open-loop-11"]
    assert ol.canonical == (
        "voltage0",
        "voltage1",
        "current0",
        "current1",
        "pitch",
        "yaw",
        "accel_x",
        "accel_z",
        "speed0",
        "speed1",
    )
    assert any("m1_voltage" in w and "unreliable" in w for w in ol.warnings)
    assert detect_rows_preset(7) is pd2 and detect_rows_preset(11) is ol and detect_rows_preset(5) is None
    assert detect_topics_preset(["/joint_states", "/motor_voltage", "/tf"]).name == "ros2-aero2"
    assert detect_topics_preset(["/joint_states"]) is None
    for m in presets.values():  # every preset maps only canonical names and is documented
        assert set(m.canonical) <= set(CANONICAL_SIGNALS) and m.description
    assert load_preset("quanser-pd-2dof") is pd2


def test_presets_are_documented():
    doc = Path(__file__).resolve().parents[1] / "docs" / "log-format.md"
    if not doc.exists():
        pytest.skip("docs/log-format.md not written yet")
    text = doc.read_text(encoding="utf-8")
    for name in list_presets():
        assert name in text, f"preset {name} is not described in docs/log-format.md"


# ----------------------------------------------------------------------------- tables
def table(n=500):
    t = np.arange(n) / 250.0
    return t, pd.DataFrame(
        {
            "stamp_ms": t * 1000,
            "theta_deg": np.degrees(0.1 * np.sin(t)),
            "psi": 0.2 * t,
            "u_front": np.full(n, 3.0),
            "u_back": np.full(n, -2.0),
            "note": ["x"] * n,
        }
    )


def test_apply_mapping_table_fields():
    t, df = table()
    out = apply_mapping_table(df, "stamp_ms[ms]=time,theta_deg=pitch[deg],psi=yaw,u_front=voltage0,u_back=voltage1")
    assert out.index.name == "time" and list(out.columns) == ["pitch", "yaw", "voltage0", "voltage1"]
    np.testing.assert_allclose(out.index.to_numpy(), t, rtol=1e-12)
    np.testing.assert_allclose(out["pitch"].to_numpy(), 0.1 * np.sin(t), atol=1e-15)
    assert out.attrs["aero2_mapping"]["signals"]["pitch"] == "theta_deg[deg]"
    with pytest.raises(InputError, match="column 'theta' .* not in the table; did you mean 'theta_deg'"):
        apply_mapping_table(df, "stamp_ms[ms]=time,theta=pitch")
    with pytest.raises(InputError, match="column 'note' is not numeric"):
        apply_mapping_table(df, "stamp_ms[ms]=time,note=pitch")
    with pytest.raises(MissingSignalError, match="no time column"):
        apply_mapping_table(df, "theta_deg=pitch[deg]")


def test_apply_mapping_table_rows_by_position():
    t = np.arange(100) / 500.0
    X = np.column_stack([t, np.ones(100), np.zeros(100), 0.1 * t, -np.ones(100), np.zeros(100), 0.2 * t])
    df = pd.DataFrame(X, columns=[f"c{i}" for i in range(7)])
    out = apply_mapping_table(df, "quanser-pd-2dof")
    np.testing.assert_array_equal(out["yaw"].to_numpy(), 0.2 * t)
    with pytest.raises(InputError, match="describes 11 columns but the table has 7"):
        apply_mapping_table(df, "quanser-open-loop-11")


def test_csv_with_foreign_columns_through_read_run(tmp_path):
    t, df = table()
    p = tmp_path / "python_api.csv"
    df.drop(columns=["note"]).to_csv(p, index=False)
    run = read_run(p, mapping="stamp_ms[ms]=time,theta_deg=pitch[deg],psi=yaw,u_front=voltage0,u_back=voltage1")
    assert run.meta.sample_rate == 250.0
    np.testing.assert_allclose(run.data["pitch"].to_numpy(), 0.1 * np.sin(t), atol=1e-12)
    assert any("derived from pitch" in w for w in run.warnings)
    assert run.meta.extra["mapping"]["origin"] == "--map string"
    pq = tmp_path / "python_api.parquet"
    df.drop(columns=["note"]).to_parquet(pq)
    run2 = read_run(pq, mapping="stamp_ms[ms]=time,theta_deg=pitch[deg],psi=yaw,u_front=voltage0,u_back=voltage1")
    np.testing.assert_array_equal(run2.data.to_numpy(), run.data.to_numpy())


def test_project_csv_round_trip_through_a_mapping(tmp_path):
    """Project MCAP -> CSV -> ingest with an identity mapping -> the same Run, to float precision."""
    n = 400
    t = np.arange(n) / 500.0
    rng = np.random.default_rng(7)
    cols = {
        c: rng.standard_normal(n) * 0.2
        for c in ("pitch", "yaw", "pitch_rate", "yaw_rate", "voltage0", "voltage1", "speed0")
    }
    run = Run(pd.DataFrame(cols, index=pd.Index(t, name="time")), RunMeta(sample_rate=500.0, source="simulation"))
    write_mcap(run, tmp_path / "run.mcap")
    p = tmp_path / "run.csv"
    write_csv(read_run(tmp_path / "run.mcap"), p)
    got = read_run(p, mapping=",".join(f"{c}={c}" for c in cols))
    assert list(got.data.columns) == list(run.data.columns)
    np.testing.assert_array_equal(got.t, run.t)
    np.testing.assert_array_equal(got.data.to_numpy(), run.data.to_numpy())
    assert got.warnings == []
