"""Native log formats: MCAP, CSV and Parquet round trips, damage handling, sniffing."""

from __future__ import annotations

import io
import json
import logging

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from mcap.reader import make_reader
from mcap.writer import Writer

from pipeline.errors import InputError, LogFormatError, MissingSignalError, PipelineError
from pipeline.logs import (
    NotNativeMcapError,
    detect_format,
    foreign_mcap,
    mat,
    mcap_reader,
    read_csv,
    read_mcap,
    read_parquet,
    read_run,
    write_csv,
    write_mcap,
    write_parquet,
    write_run,
)
from pipeline.run import FaultLabels, Run, RunMeta
from pipeline.signals import CANONICAL_SIGNALS, COMMAND_SIGNALS, MOTOR_SIGNALS, STATE_SIGNALS

AWKWARD = [1e-300, -0.0, 0.1 + 0.2, 5e-324, 1.7976931348623157e308, 1 / 3, -2.5e-17, 123456789.123456789]


def make_run(n: int = 600, columns=CANONICAL_SIGNALS, seed: int = 0, awkward: bool = True) -> Run:
    rng = np.random.default_rng(seed)
    values = rng.standard_normal((n, len(columns))) * 10.0 ** rng.integers(-8, 8, (n, len(columns)))
    if awkward and n >= 60:
        for j in range(len(columns)):
            values[j : j + len(AWKWARD), j] = AWKWARD
        values[50, 1] = np.nan
        values[51, 2] = np.inf
        values[52, 3] = -np.inf
    t = np.arange(n) / 500.0 + 0.25  # t = k/500 + 0.25 is not k*2e-3 exactly: tests exact times
    data = pd.DataFrame(values, index=pd.Index(t, name="time"), columns=list(columns))
    meta = RunMeta(
        sample_rate=500.0,
        source="simulation",
        seed=42,
        scenario="blade-break",
        controller="lqr",
        model="paper",
        extra={"noise": 0.01, "variant": [1, 2]},
    )
    labels = FaultLabels(
        blades=(1, 0),
        break_fraction=(0.5, 0.0),
        gamma=(0.12, 0.0),
        onset=2.0,
        pattern="spread",
        sensor_fault={"signal": "pitch", "kind": "bias", "value": 0.02},
    )
    return Run(data, meta, labels)


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.int64)


def assert_same_run(got: Run, want: Run) -> None:
    assert list(got.data.columns) == list(want.data.columns)
    assert got.data.index.name == "time"
    np.testing.assert_array_equal(bits(got.t), bits(want.t))
    np.testing.assert_array_equal(bits(got.data.to_numpy()), bits(want.data.to_numpy()))
    assert (got.data.dtypes == np.float64).all()
    assert got.meta == want.meta
    assert got.labels == want.labels


def mcap_bytes(run: Run, **kw) -> bytes:
    buf = io.BytesIO()
    write_mcap(run, buf, **kw)
    return buf.getvalue()


def write_raw(path, topics: dict, metadata: dict | None = None) -> None:
    """MCAP file with JSON messages given as {topic: [(log_time, obj or bytes), ...]}."""
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        if metadata is not None:
            w.add_metadata("aero2.run", metadata)
        ids = {}
        for topic in topics:
            sid = w.register_schema(topic, "jsonschema", b'{"type":"object"}')
            ids[topic] = w.register_channel(topic, "json", sid)
        for topic, msgs in topics.items():
            for lt, obj in msgs:
                data = obj if isinstance(obj, bytes) else json.dumps(obj).encode()
                w.add_message(ids[topic], lt, data, lt)
        w.finish()


class NonSeekable(io.RawIOBase):
    def __init__(self, data: bytes):
        self._b = io.BytesIO(data)

    def readable(self):
        return True

    def seekable(self):
        return False

    def readinto(self, b):
        chunk = self._b.read(len(b))
        b[: len(chunk)] = chunk
        return len(chunk)


# --------------------------------------------------------------------------- MCAP round trips
def test_mcap_round_trip_is_exact(tmp_path):
    run = make_run()
    p = tmp_path / "run.mcap"
    write_mcap(run, p)
    back = read_mcap(p)
    assert_same_run(back, run)
    assert back.warnings == []
    d = back.data  # make_run: -0.0 in pitch at sample 1, NaN in yaw at 50, +-inf in pitch_rate, yaw_rate at 51, 52
    assert np.signbit(d["pitch"].iloc[1])  # -0.0 kept
    assert np.isnan(d["yaw"].iloc[50]) and d["pitch_rate"].iloc[51] == np.inf and d["yaw_rate"].iloc[52] == -np.inf


def test_mcap_round_trip_through_streams():
    run = make_run(300)
    raw = mcap_bytes(run)
    assert_same_run(read_mcap(io.BytesIO(raw)), run)
    assert_same_run(read_mcap(io.BufferedReader(NonSeekable(raw))), run)  # sequential reader


def test_only_state_and_command_gives_only_those_topics(tmp_path):
    run = make_run(200, STATE_SIGNALS + COMMAND_SIGNALS)
    p = tmp_path / "plain.mcap"
    write_mcap(run, p)
    with open(p, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert topics == {"/aero2/state", "/aero2/command"}
    back = read_mcap(p)
    assert_same_run(back, run)
    assert back.warnings == []


def test_partial_group_writes_only_present_fields(tmp_path):
    cols = STATE_SIGNALS + ("pitch_ref",) + COMMAND_SIGNALS + ("speed0", "speed1")
    run = make_run(100, cols)
    p = tmp_path / "partial.mcap"
    write_mcap(run, p)
    with open(p, "rb") as f:
        s = make_reader(f).get_summary()
        schemas = {s.channels[c].topic: json.loads(s.schemas[s.channels[c].schema_id].data) for c in s.channels}
    assert list(schemas["/aero2/motor"]["properties"]) == ["t", "speed0", "speed1"]
    assert list(schemas["/aero2/reference"]["properties"]) == ["t", "pitch"]
    back = read_mcap(p)
    assert list(back.data.columns) == list(cols)
    assert_same_run(back, run)


def test_all_nan_column_survives_through_schema(tmp_path):
    run = make_run(50, STATE_SIGNALS + COMMAND_SIGNALS + ("gamma0",), awkward=False)
    run.data["gamma0"] = np.nan
    write_mcap(run, tmp_path / "n.mcap")
    back = read_mcap(tmp_path / "n.mcap")
    assert "gamma0" in back.data.columns and back.data["gamma0"].isna().all()


def test_schemas_and_messages_are_foxglove_plottable(tmp_path):
    run = make_run(20, awkward=False)
    p = tmp_path / "fox.mcap"
    write_mcap(run, p)
    with open(p, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for ch in summary.channels.values():
            schema = summary.schemas[ch.schema_id]
            assert ch.message_encoding == "json" and schema.encoding == "jsonschema"
            doc = json.loads(schema.data)
            assert doc["$schema"].endswith("2020-12/schema") and doc["type"] == "object"
            for name, prop in doc["properties"].items():
                assert prop["type"] == "number"
                assert "[" in prop["description"], name  # unit given
        chunks = summary.chunk_indexes
        assert chunks and all(c.compression == "zstd" for c in chunks)
        msgs = list(reader.iter_messages())
    assert len(msgs) == 20 * 6
    for _, _ch, m in msgs:
        obj = json.loads(m.data)
        assert m.log_time == m.publish_time == int(round(obj["t"] * 1e9))
    meta = {m.name: m.metadata for m in make_reader(open(p, "rb")).iter_metadata()}
    assert meta["aero2.run"] == run.metadata_record()


def test_nan_is_left_out_and_inf_is_a_json_number():
    run = make_run(60, STATE_SIGNALS + COMMAND_SIGNALS, awkward=True)
    state = [m.data for _, _, m in make_reader(io.BytesIO(mcap_bytes(run))).iter_messages(topics=["/aero2/state"])]
    assert b'"yaw"' not in state[50] and b'"pitch"' in state[50]  # yaw is NaN at sample 50
    assert b'"pitch_rate":1e999' in state[51] and b'"yaw_rate":-1e999' in state[52]
    assert all(b"NaN" not in d and b"Infinity" not in d and b"null" not in d for d in state)


def test_topic_filter_decodes_only_requested_topics(tmp_path, monkeypatch):
    run = make_run(200)
    p = tmp_path / "all.mcap"
    write_mcap(run, p)
    decoded = []
    real = mcap_reader._decode
    monkeypatch.setattr(mcap_reader, "_decode", lambda tp, *a: decoded.append(tp.spec.topic) or real(tp, *a))
    back = read_mcap(p, topics=["state", "/aero2/command"])
    assert decoded == ["/aero2/state", "/aero2/command"]
    assert list(back.data.columns) == list(STATE_SIGNALS + COMMAND_SIGNALS)
    np.testing.assert_array_equal(bits(back.data.to_numpy()), bits(run.data[list(back.data.columns)].to_numpy()))
    assert back.meta == run.meta
    imu = read_mcap(p, topics="imu")
    assert list(imu.data.columns) == ["accel_x", "accel_y", "accel_z", "gyro_x", "gyro_y", "gyro_z"]


def test_topic_filter_errors(tmp_path):
    p = tmp_path / "plain.mcap"
    write_mcap(make_run(30, STATE_SIGNALS + COMMAND_SIGNALS), p)
    with pytest.raises(InputError, match="unknown topic 'gps'"):
        read_mcap(p, topics=["gps"])
    with pytest.raises(MissingSignalError, match="/aero2/imu"):
        read_mcap(p, topics=["imu"])
    r = read_mcap(p, topics=["state", "motor"])
    assert list(r.data.columns) == list(STATE_SIGNALS)
    assert any("/aero2/motor" in w for w in r.warnings)


def test_missing_required_topic_is_named(tmp_path):
    p = tmp_path / "state_only.mcap"
    write_raw(
        p,
        {
            "/aero2/state": [
                (i * 2_000_000, {"t": i / 500, "pitch": 0.0, "yaw": 0.0, "pitch_rate": 0.0, "yaw_rate": 0.0})
                for i in range(5)
            ]
        },
    )
    with pytest.raises(MissingSignalError, match="lacks required topic.*/aero2/command"):
        read_mcap(p)


def test_foreign_mcap_is_recognised(tmp_path):
    p = tmp_path / "foreign.mcap"
    write_raw(p, {"/camera/info": [(0, {"a": 1})], "/joint_states": [(1, {"b": 2})]})
    with pytest.raises(NotNativeMcapError, match="without /aero2/.*/camera/info, /joint_states"):
        read_mcap(p)


def test_read_run_sends_foreign_or_mapped_mcap_to_the_foreign_reader(tmp_path, monkeypatch):
    seen = []
    fake = lambda path, mapping=None: seen.append((path.name, mapping)) or make_run(5)  # noqa: E731
    monkeypatch.setattr(foreign_mcap, "read_foreign_mcap", fake)  # dispatch imports it when it needs it
    write_raw(tmp_path / "foreign.mcap", {"/camera/info": [(0, {"a": 1})]})
    write_mcap(make_run(5), tmp_path / "native.mcap")
    read_run(tmp_path / "foreign.mcap")
    read_run(tmp_path / "native.mcap", mapping="x=pitch")
    assert_same_run(read_run(tmp_path / "native.mcap"), make_run(5))  # native: no detour
    assert seen == [("foreign.mcap", None), ("native.mcap", "x=pitch")]


def test_topics_joined_on_log_time_with_nan_for_gaps(tmp_path):
    ns = [i * 2_000_000 for i in range(10)]
    state = [
        (lt, {"t": lt / 1e9, "pitch": 1.0 * i, "yaw": 2.0, "pitch_rate": 3.0, "yaw_rate": 4.0})
        for i, lt in enumerate(ns)
    ]
    command = [(lt, {"t": lt / 1e9, "voltage0": 5.0, "voltage1": 6.0}) for lt in ns if lt not in (ns[3], ns[7])]
    p = tmp_path / "gaps.mcap"
    write_raw(p, {"/aero2/command": command[::-1], "/aero2/state": state}, metadata=make_run(5).metadata_record())
    r = read_mcap(p)
    assert len(r.data) == 10
    np.testing.assert_array_equal(r.data["pitch"].to_numpy(), np.arange(10.0))
    assert r.data["voltage0"].isna().tolist() == [i in (3, 7) for i in range(10)]
    assert any("/aero2/command has 8 of 10 samples" in w for w in r.warnings)


def test_left_out_field_and_null_read_as_nan_and_missing_metadata_warns(tmp_path):
    ns = [i * 10_000_000 for i in range(4)]
    state = [(lt, {"t": lt / 1e9, "pitch": 0.5, "yaw": 0.1, "pitch_rate": 0.0, "yaw_rate": 0.0}) for lt in ns]
    state[1] = (ns[1], {"t": 0.01, "pitch": None, "yaw": 0.1, "pitch_rate": 0.0, "yaw_rate": 0.0})
    command = [(lt, b'{"voltage0":1.5,"voltage1":1e999}') for lt in ns]  # no t: time from log_time
    command[2] = (ns[2], b'{"voltage1":-1e999}')
    p = tmp_path / "nulls.mcap"
    write_raw(p, {"/aero2/state": state, "/aero2/command": command})
    r = read_mcap(p)
    assert r.data["pitch"].isna().tolist() == [False, True, False, False]
    assert r.data["voltage0"].isna().tolist() == [False, False, True, False]
    assert r.data["voltage1"].tolist() == [np.inf, np.inf, -np.inf, np.inf]
    assert r.meta.sample_rate == pytest.approx(100.0)
    assert r.meta.source == "mcap"
    assert any("no aero2.run metadata" in w for w in r.warnings)


def test_non_json_message_is_a_log_format_error(tmp_path):
    ns = [0, 1_000_000]
    p = tmp_path / "bad.mcap"
    write_raw(
        p,
        {
            "/aero2/state": [(lt, b"{not json") for lt in ns],
            "/aero2/command": [(lt, {"voltage0": 1, "voltage1": 2}) for lt in ns],
        },
    )
    with pytest.raises(LogFormatError, match="/aero2/state is not valid JSON"):
        read_mcap(p)


# --------------------------------------------------------------------------- damaged files
@pytest.mark.parametrize(
    "data, match",
    [
        (b"", "is empty"),
        (b"PK\x03\x04 not an mcap", "not an MCAP file"),
        (b"\x89MCAP0\r\n", "truncated or damaged"),
        (b"\x89MCAP0\r\n\x89MCAP0\r\n", "truncated or damaged"),
    ],
)
def test_not_mcap_or_empty_is_a_log_format_error(tmp_path, data, match):
    p = tmp_path / "x.mcap"
    p.write_bytes(data)
    with pytest.raises(LogFormatError, match=match):
        read_mcap(p)


@pytest.mark.parametrize("chunk_size", [1 << 20, 1 << 14])
@pytest.mark.parametrize("fraction", [0.25, 0.5, 0.9])
@pytest.mark.parametrize("seekable", [True, False])
def test_truncated_file_gives_prefix_with_warning_or_log_format_error(tmp_path, chunk_size, fraction, seekable):
    run = make_run(3000, STATE_SIGNALS + COMMAND_SIGNALS + MOTOR_SIGNALS)
    raw = mcap_bytes(run, chunk_size=chunk_size)
    cut = raw[: int(len(raw) * fraction)]
    try:
        if seekable:
            p = tmp_path / "cut.mcap"
            p.write_bytes(cut)
            back = read_mcap(p)
        else:
            back = read_mcap(io.BufferedReader(NonSeekable(cut)))
    except LogFormatError as e:
        assert "truncated or damaged" in str(e) and "\n" not in str(e)
        assert chunk_size == 1 << 20, "small chunks must leave a readable prefix"
        return
    assert "truncated" in back.warnings[0]
    n = len(back.data)
    assert 0 < n < len(run.data)
    prefix = Run(run.data.iloc[:n], run.meta, run.labels)
    assert_same_run(back, prefix)  # metadata record sits before the first chunk


def test_corrupted_chunk_never_raises_anything_else(tmp_path):
    raw = bytearray(mcap_bytes(make_run(3000, STATE_SIGNALS + COMMAND_SIGNALS), chunk_size=1 << 14))
    rng = np.random.default_rng(3)
    for k in range(12):
        bad = bytearray(raw)
        for i in rng.integers(8, len(raw) - 8, 3):
            bad[i] ^= 0xFF
        p = tmp_path / f"bad{k}.mcap"
        p.write_bytes(bytes(bad))
        try:
            r = read_mcap(p)
        except PipelineError as e:
            assert "\n" not in str(e)
        else:
            assert len(r.data) > 0


# --------------------------------------------------------------------------- writer checks
def test_writer_checks(tmp_path, caplog):
    with pytest.raises(MissingSignalError, match="voltage1"):
        write_mcap(make_run(10, STATE_SIGNALS + ("voltage0",)), tmp_path / "a.mcap")
    run = make_run(10, STATE_SIGNALS + COMMAND_SIGNALS)
    bad = Run(run.data.set_axis(np.r_[0.0, 0.0, np.arange(2, 10) * 0.01], axis=0), run.meta)
    with pytest.raises(InputError, match="increase by at least 1 ns"):
        write_mcap(bad, tmp_path / "b.mcap")
    neg = Run(run.data.set_axis(np.arange(10) * 0.01 - 1.0, axis=0), run.meta)
    with pytest.raises(InputError, match=r"\[0, "):
        write_mcap(neg, tmp_path / "c.mcap")
    assert not (tmp_path / "b.mcap").exists() and not list(tmp_path.glob(".*tmp"))
    extra = make_run(10, STATE_SIGNALS + COMMAND_SIGNALS)
    extra.data["my_signal"] = 1.0
    with caplog.at_level(logging.WARNING, logger="pipeline"):
        write_mcap(extra, tmp_path / "d.mcap")
    assert "my_signal" in caplog.text
    assert "my_signal" not in read_mcap(tmp_path / "d.mcap").data.columns


# --------------------------------------------------------------------------- CSV / Parquet
def test_csv_round_trip_is_exact(tmp_path):
    run = make_run()
    p = tmp_path / "run.csv"
    write_csv(run, p)
    text = p.read_text()
    assert text.startswith("# aero2.format_version: 1\n")
    assert "# aero2.seed: 42\n" in text and "\ntime,pitch,yaw," in text
    back = read_csv(p)
    assert_same_run(back, run)
    assert back.warnings == []


def test_parquet_round_trip_is_exact(tmp_path):
    import pyarrow.parquet as pq

    run = make_run()
    p = tmp_path / "run.parquet"
    write_parquet(run, p)
    schema = pq.read_schema(p)
    assert json.loads(schema.metadata[b"aero2.run"]) == run.metadata_record()
    assert schema.names[0] == "time"
    back = read_parquet(p)
    assert_same_run(back, run)
    assert back.warnings == []


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_tabular_keeps_extra_columns_with_warning(tmp_path, suffix):
    run = make_run(40, STATE_SIGNALS + COMMAND_SIGNALS)
    run.data["lab_temp"] = 21.5
    write_run(run, tmp_path / f"x{suffix}")
    back = read_run(tmp_path / f"x{suffix}")
    assert list(back.data.columns) == list(STATE_SIGNALS + COMMAND_SIGNALS) + ["lab_temp"]
    assert any("lab_temp" in w for w in back.warnings)


def test_plain_csv_without_metadata(tmp_path):
    t = np.arange(100) * 0.002
    df = pd.DataFrame({"time": t, **{c: np.sin(t + i) for i, c in enumerate(STATE_SIGNALS + COMMAND_SIGNALS)}})
    p = tmp_path / "plain.csv"
    df.to_csv(p, index=False)
    r = read_csv(p)
    assert r.meta.source == "csv" and r.meta.sample_rate == pytest.approx(500.0)
    assert r.labels is None and not r.labelled and r.location == "unlabelled"  # not healthy: unknown
    assert any("has no aero2" in w and "metadata" in w for w in r.warnings)


def test_csv_with_foreign_columns_lists_missing_and_unknown(tmp_path):
    p = tmp_path / "foreign.csv"
    p.write_text("time,theta,psi,Vp,Vy\n0,0,0,0,0\n0.002,0,0,0,0\n")
    with pytest.raises(MissingSignalError) as e:
        read_csv(p)
    msg = str(e.value)
    assert "pitch, yaw, pitch_rate, yaw_rate, voltage0, voltage1" in msg and "theta, psi, Vp, Vy" in msg


@pytest.mark.parametrize(
    "text, match",
    [
        ("pitch,yaw\n1,2\n", "no 'time' column"),
        ("time,pitch,yaw,pitch_rate,yaw_rate,voltage0,voltage1\n0,a,0,0,0,0,0\n", "pitch are not numeric"),
        ("time,pitch,yaw,pitch_rate,yaw_rate,voltage0,voltage1\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n", "must increase"),
        ('time,"a\n', "not a readable CSV"),
    ],
)
def test_bad_csv_is_a_log_format_error(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(LogFormatError, match=match):
        read_csv(p)


# --------------------------------------------------------------------------- read_run / write_run
def test_read_run_sniffs_content_not_suffix(tmp_path):
    run = make_run(80)
    for fmt, writer in (("mcap", write_mcap), ("csv", write_csv), ("parquet", write_parquet)):
        for suffix in (".csv", ".mcap", ".parquet", ".bin"):
            p = tmp_path / f"{fmt}_as{suffix}"
            writer(run, p)
            assert detect_format(p) == fmt
            assert_same_run(read_run(p), run)


def test_write_run_by_suffix(tmp_path):
    run = make_run(30)
    for suffix, fmt in ((".mcap", "mcap"), (".CSV", "csv"), (".parquet", "parquet"), (".pq", "parquet")):
        p = write_run(run, tmp_path / "sub" / f"r{suffix}")
        assert detect_format(p) == fmt
    with pytest.raises(InputError, match="use a suffix among .mcap, .csv"):
        write_run(run, tmp_path / "r.txt")


def test_read_run_path_errors(tmp_path):
    with pytest.raises(InputError, match="no such file: .*nope.mcap"):
        read_run(tmp_path / "nope.mcap")
    with pytest.raises(InputError, match="is a directory"):
        read_run(tmp_path)
    (tmp_path / "e.csv").write_bytes(b"")
    with pytest.raises(LogFormatError, match="is empty"):
        read_run(tmp_path / "e.csv")
    (tmp_path / "g.bin").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(LogFormatError, match="not a recognised log format"):
        read_run(tmp_path / "g.bin")
    (tmp_path / "t.mcap").write_text("hello\n")
    with pytest.raises(LogFormatError, match="not an MCAP file .* read as CSV"):
        read_run(tmp_path / "t.mcap")


def test_mat_and_hdf5_content_go_to_the_mat_reader(tmp_path, monkeypatch):
    seen = []
    fake = lambda path, mapping=None: seen.append((path.name, mapping)) or make_run(5)  # noqa: E731
    monkeypatch.setattr(mat, "read_mat", fake)
    (tmp_path / "a.dat").write_bytes(b"MATLAB 5.0 MAT-file, Platform: GLNXA64" + bytes(200))
    (tmp_path / "b.dat").write_bytes(b"MATLAB 7.3 MAT-file".ljust(512, b" ") + b"\x89HDF\r\n\x1a\n" + bytes(64))
    for name in ("a.dat", "b.dat"):
        assert detect_format(tmp_path / name) == "mat"
        read_run(tmp_path / name, mapping="m")
    assert seen == [("a.dat", "m"), ("b.dat", "m")]


def test_csv_with_mapping_goes_through_apply_mapping_table(tmp_path):
    t = np.arange(200) * 0.002
    p = tmp_path / "lab.csv"
    pd.DataFrame(
        {"t": t, "theta": 0.1 * np.sin(t), "psi": 0.2 * np.sin(t), "Vp": np.cos(t), "Vy": np.cos(2 * t)}
    ).to_csv(p, index=False)
    r = read_run(p, mapping="theta=pitch,psi=yaw,Vp=voltage0,Vy=voltage1")
    np.testing.assert_allclose(r.data["voltage1"].to_numpy(), np.cos(2 * t))
    assert r.has(*STATE_SIGNALS, *COMMAND_SIGNALS)
    assert r.meta.source == "csv"


# --------------------------------------------------------------------------- property: any float64 survives
@settings(max_examples=40, deadline=None)
@given(
    arrays(np.float64, (7, 6), elements=st.floats(allow_nan=True, allow_infinity=True, width=64)),
    st.lists(st.floats(0, 1e6, allow_nan=False), min_size=7, max_size=7, unique=True),
)
def test_any_float64_round_trips_in_every_format(values, times):
    t = np.sort(np.array(times))
    if (np.diff(np.rint(t * 1e9)) <= 0).any():
        return  # closer than 1 ns: rejected by the MCAP writer (tested above)
    run = Run(
        pd.DataFrame(values, index=pd.Index(t, name="time"), columns=list(STATE_SIGNALS + COMMAND_SIGNALS)),
        RunMeta(sample_rate=500.0),
    )
    nan = np.isnan(values)
    for write, read, buf in (
        (write_mcap, read_mcap, io.BytesIO()),
        (write_csv, read_csv, io.StringIO()),
        (write_parquet, read_parquet, io.BytesIO()),
    ):
        write(run, buf)
        buf.seek(0)
        back = read(buf)
        got = back.data.to_numpy()
        np.testing.assert_array_equal(bits(back.t), bits(t))
        np.testing.assert_array_equal(np.isnan(got), nan)
        np.testing.assert_array_equal(bits(np.where(nan, 0.0, got)), bits(np.where(nan, 0.0, values)))


@pytest.mark.slow
def test_reading_a_long_log_needs_bounded_memory(tmp_path):
    """Memory grows with the samples, not with the messages: decoding is batched (tracemalloc peak)."""
    import tracemalloc

    from pipeline.logs import read_run, write_run

    n = 60_000  # 2 minutes at 500 Hz, 3 topics: 180 000 messages
    t = np.arange(n) / 500.0
    cols = {c: np.sin(t * (i + 1)) for i, c in enumerate(STATE_SIGNALS + ("pitch_ref", "yaw_ref") + COMMAND_SIGNALS)}
    run = Run(pd.DataFrame(cols, index=pd.Index(t, name="time")), RunMeta(sample_rate=500.0))
    p = tmp_path / "long.mcap"
    write_run(run, p)
    tracemalloc.start()
    back = read_run(p)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert len(back.data) == n
    values = n * 8 * 8  # the float64 values of the Run
    assert peak < 12 * values  # holding every message's bytes and dicts at once needs ~4x more


def test_parquet_float_columns_are_required_and_keep_nan(tmp_path):
    """A float run's Parquet columns are required (no definition levels: docs/performance.md section 1); NaN
    and inf are values there, read back bit for bit."""
    import pyarrow.parquet as pq

    run = make_run()  # holds NaN, inf and -inf samples
    path = tmp_path / "run.parquet"
    write_parquet(run, path)
    meta = pq.ParquetFile(path).metadata
    assert all(meta.schema.column(i).max_definition_level == 0 for i in range(meta.num_columns))
    assert not any(f.nullable for f in pq.read_schema(path))
    assert_same_run(read_parquet(path), run)
