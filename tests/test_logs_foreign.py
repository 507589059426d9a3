"""MCAP files from other tools: layouts, encodings, damage, resampling, mappings."""

from __future__ import annotations

import json
import tracemalloc

import numpy as np
import pandas as pd
import pytest
from _log_data import FS, RENAMED_MAP, T0_NS, mcap_bytes, truth, write_json_mcap, write_ros2
from mcap.writer import CompressionType, Writer

from pipeline.errors import InputError, LogFormatError, MissingSignalError, PipelineError
from pipeline.logs import read_run, write_mcap
from pipeline.logs.foreign_mcap import read_foreign_mcap
from pipeline.logs.resample import derive_rate, estimate_rate, find_gaps, interpolate, merge_streams
from pipeline.run import FaultLabels, Run, RunMeta

VARIANTS = {
    "zstd-chunked": dict(),
    "lz4-chunked": dict(compression=CompressionType.LZ4),
    "uncompressed-chunked": dict(compression=CompressionType.NONE),
    "unchunked": dict(chunked=False),
    "no-summary-no-index": dict(summary=False),
    "no-summary-unchunked": dict(summary=False, chunked=False),
    "shuffled": dict(shuffle=True, chunk_size=4096),
    "no-schema": dict(schema=False),
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_variants_read_exactly(tmp_path, variant):
    path = tmp_path / f"{variant}.mcap"
    with open(path, "wb") as f:
        t, sig = write_json_mcap(f, n=800, **VARIANTS[variant])
    run = read_foreign_mcap(path)
    assert run.meta.source == "mcap" and run.meta.extra["reader"] == "foreign"
    assert run.meta.sample_rate == FS
    assert len(run.data) == 800
    np.testing.assert_allclose(run.t, t - t[0], atol=1e-9)
    for k, v in sig.items():
        np.testing.assert_array_equal(run.data[k].to_numpy(), v)  # shared uniform stamps: copied, not resampled
    assert run.meta.extra["resample"]["method"] == "none"
    assert run.meta.extra["start_time_ns"] == T0_NS
    assert any("pitch_rate was not logged" in w for w in run.warnings)
    if variant == "shuffled":
        assert any("out of time order" in n for n in run.meta.extra["notes"])


def test_renamed_nested_fields_with_units(tmp_path):
    path = tmp_path / "renamed.mcap"
    with open(path, "wb") as f:
        t, sig = write_json_mcap(f, n=600, renamed=True)
    run = read_foreign_mcap(path, RENAMED_MAP)
    for k, v in sig.items():
        np.testing.assert_allclose(run.data[k].to_numpy(), v, rtol=1e-12, atol=1e-15)
    assert run.meta.extra["mapping"]["signals"]["pitch"] == "/att.euler.p_deg[deg]"
    # the same through the content-dispatching entry point, and with time from a field
    run2 = read_run(path, mapping=RENAMED_MAP + ",stamp[ns]=time")
    np.testing.assert_allclose(run2.data["pitch"].to_numpy(), sig["pitch"], atol=1e-12)


def test_renamed_fields_without_mapping_is_a_clear_error(tmp_path):
    path = tmp_path / "renamed.mcap"
    with open(path, "wb") as f:
        write_json_mcap(f, n=50, renamed=True)
    with pytest.raises(LogFormatError, match=r"no known layout.*/att \(json Obj\).*--map"):
        read_run(path)


def test_yaml_mapping_for_mcap(tmp_path):
    path = tmp_path / "renamed.mcap"
    with open(path, "wb") as f:
        _, sig = write_json_mcap(f, n=300, renamed=True)
    ymap = tmp_path / "rig.yaml"
    ymap.write_text(
        "signals:\n"
        "  pitch: {source: /att.euler.p_deg, unit: deg}\n"
        "  yaw: /att.euler.y\n"
        "  voltage0: /cmd.v.0\n"
        "  voltage1: {source: /cmd.v.1}\n"
        "time: log_time\n"
    )
    run = read_foreign_mcap(path, str(ymap))
    np.testing.assert_allclose(run.data["pitch"].to_numpy(), sig["pitch"], atol=1e-12)


def test_topics_at_different_rates_are_resampled(tmp_path):
    path = tmp_path / "rates.mcap"
    with open(path, "wb") as f:
        t, sig = write_json_mcap(f, n=1001, cmd_every=5)  # /cmd at 100 Hz
    run = read_foreign_mcap(path)
    info = run.meta.extra["resample"]
    assert info["method"] == "linear"
    assert info["original_rate_hz"] == {"/att": 500.0, "/cmd": 100.0}
    assert run.meta.sample_rate == 500.0
    assert any("different time bases" in w for w in run.warnings)
    # voltage0 = 5 + pitch, linearly interpolated from 100 Hz: error of a chord of a 0.5 Hz sine
    np.testing.assert_allclose(run.data["voltage0"].to_numpy(), 5 + sig["pitch"][: len(run.data)], atol=2e-4)
    np.testing.assert_array_equal(run.data["pitch"].to_numpy(), sig["pitch"][: len(run.data)])


def test_jittered_stamps_resampled_at_the_true_rate(tmp_path):
    path = tmp_path / "jitter.mcap"
    with open(path, "wb") as f:
        t, sig = write_json_mcap(f, n=2000, jitter=0.3, seed=4)
    run = read_foreign_mcap(path)
    assert run.meta.sample_rate == 500.0
    assert any("non-uniform sample times" in w for w in run.warnings)
    assert run.meta.extra["start_time_ns"] == T0_NS + round(t[0] * 1e9)
    np.testing.assert_allclose(run.data["pitch"].to_numpy(), np.interp(run.t, t - t[0], sig["pitch"]), atol=1e-6)


def test_gap_is_reported(tmp_path):
    path = tmp_path / "gap.mcap"
    with open(path, "wb") as f:
        write_json_mcap(f, n=1000, gap=(400, 450))  # 0.1 s missing
    run = read_foreign_mcap(path)
    gaps = [w for w in run.warnings if w.startswith("gap of")]
    assert len(gaps) == 2 and "0.102 s" in gaps[0] and "t = 0.798 s" in gaps[0]
    assert run.meta.extra["resample"]["n_gaps"] == 2
    assert len(run.data) == 1000  # grid covers the gap, interpolated


@pytest.mark.parametrize("variant", ["unchunked", "small-chunks", "lz4-small-chunks", "no-summary", "big-chunk"])
@pytest.mark.parametrize("frac", [0.25, 0.5, 0.9])
def test_cut_files_give_prefix_or_pipeline_error(tmp_path, variant, frac):
    kw = {
        "unchunked": dict(chunked=False),
        "small-chunks": dict(chunk_size=8192),
        "lz4-small-chunks": dict(compression=CompressionType.LZ4, chunk_size=8192),
        "no-summary": dict(summary=False, chunk_size=8192),
        "big-chunk": dict(),
    }[variant]
    raw = mcap_bytes(n=2000, **kw)
    path = tmp_path / "cut.mcap"
    path.write_bytes(raw[: int(len(raw) * frac)])
    try:
        run = read_run(path)
    except PipelineError as e:
        assert str(e) and "\n" not in str(e)
        assert variant == "big-chunk" or frac < 0.5  # only a lost (single) chunk may leave nothing
        return
    assert any("cut short" in w for w in run.warnings)
    assert 0 < len(run.data) <= 2000  # a cut in the summary can leave every message readable
    if variant == "unchunked":
        assert len(run.data) == pytest.approx(2000 * frac, rel=0.1)
    _, sig = truth(2000)
    np.testing.assert_array_equal(run.data["pitch"].to_numpy(), sig["pitch"][: len(run.data)])


def test_ros2_cdr_with_preset_autodetected(tmp_path, caplog):
    path = tmp_path / "ros2.mcap"
    t, sig, rate = write_ros2(path)
    with caplog.at_level("INFO", logger="pipeline"):
        run = read_run(path)
    assert "using preset ros2-aero2" in caplog.text
    assert run.meta.extra["topics"]["/joint_states"]["encoding"] == "cdr"
    np.testing.assert_array_equal(run.data["pitch"].to_numpy(), sig["pitch"])  # selected by joint name
    np.testing.assert_array_equal(run.data["yaw"].to_numpy(), sig["yaw"])
    np.testing.assert_array_equal(run.data["pitch_rate"].to_numpy(), rate)  # logged, not derived
    np.testing.assert_array_equal(run.data["voltage1"].to_numpy(), sig["voltage1"])
    assert any("/imu" in w and "skipped" in w for w in run.warnings)
    assert not any("derived" in w for w in run.warnings)


def test_ros2_header_stamp_as_time(tmp_path):
    path = tmp_path / "ros2.mcap"
    write_ros2(path, n=100)
    run = read_foreign_mcap(
        path,
        "/joint_states.position@pitch=pitch,/joint_states.position@yaw=yaw,"
        "/motor_voltage.data.0=voltage0,/motor_voltage.data.1=voltage1,publish_time=time",
    )
    assert len(run.data) == 100
    with pytest.raises(LogFormatError, match=r"time source 'header.stamp' is not usable .* /motor_voltage"):
        read_foreign_mcap(
            path,
            "/joint_states.position@pitch=pitch,/joint_states.position@yaw=yaw,"
            "/motor_voltage.data.0=voltage0,/motor_voltage.data.1=voltage1,header.stamp=time",
        )


def test_native_file_through_foreign_reader_round_trips(tmp_path):
    n = 700
    t = 0.25 + np.arange(n) / FS
    rng = np.random.default_rng(3)
    cols = {
        c: rng.standard_normal(n) * 0.3
        for c in ("pitch", "yaw", "pitch_rate", "yaw_rate", "pitch_ref", "yaw_ref", "voltage0", "voltage1")
    }
    run = Run(
        pd.DataFrame(cols, index=pd.Index(t, name="time")),
        RunMeta(sample_rate=FS, source="simulation"),
        FaultLabels(blades=(1, 0), gamma=(0.2, 0.0)),
    )
    path = tmp_path / "native.mcap"
    write_mcap(run, path)
    got = read_foreign_mcap(path)  # canonical field names; reference topic -> *_ref
    for c in cols:
        np.testing.assert_array_equal(got.data[c].to_numpy(), cols[c])
    assert got.labels == run.labels and got.meta.source == "simulation"
    # a mapping on a native file sends it to the foreign reader too
    got2 = read_run(
        path,
        mapping="/aero2/state.pitch=pitch,/aero2/state.yaw=yaw,/aero2/command.voltage0=voltage0,"
        "/aero2/command.voltage1=voltage1",
    )
    np.testing.assert_array_equal(got2.data["pitch"].to_numpy(), cols["pitch"])
    assert "pitch_ref" not in got2.data


def test_errors_are_pipeline_errors_with_clear_messages(tmp_path):
    p = tmp_path / "x.mcap"
    p.write_bytes(b"")
    with pytest.raises(LogFormatError, match="empty"):
        read_foreign_mcap(p)
    p.write_bytes(b"not an mcap at all")
    with pytest.raises(LogFormatError, match="not an MCAP file"):
        read_foreign_mcap(p)
    with open(p, "wb") as f:
        write_json_mcap(f, n=50, renamed=True)
    with pytest.raises(MissingSignalError, match=r"topic '/attt'.*did you mean '/att'"):
        read_foreign_mcap(p, RENAMED_MAP.replace("/att.", "/attt."))
    with pytest.raises(MissingSignalError, match=r"field 'euler.pp' .* \(message fields: stamp, euler\)"):
        read_foreign_mcap(p, RENAMED_MAP.replace("p_deg", "pp"))
    with pytest.raises(InputError, match="maps rows by position"):
        read_foreign_mcap(p, "quanser-pd-2dof")
    with pytest.raises(MissingSignalError, match="lacks required signal.*voltage1"):
        read_foreign_mcap(p, "/att.euler.p_deg=pitch[deg],/att.euler.y=yaw,/cmd.v.0=voltage0")
    with pytest.raises(InputError, match=r"pitch reaches .*degrees\? add \[deg\]"):
        read_foreign_mcap(p, RENAMED_MAP.replace("pitch[deg]", "pitch"))


def test_unsupported_encoding_and_ambiguous_names(tmp_path):
    p = tmp_path / "pb.mcap"
    with open(p, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("pkg.State", "protobuf", b"\x00")
        ch = w.register_channel("/state", "protobuf", sid)
        for i in range(3):
            w.add_message(ch, i * 2_000_000, b"\x08\x01", i * 2_000_000)
        w.finish()
    with pytest.raises(LogFormatError, match="'protobuf' is not supported"):
        read_foreign_mcap(p, "/state.pitch=pitch,/state.yaw=yaw,/state.v0=voltage0,/state.v1=voltage1")
    p2 = tmp_path / "dup.mcap"
    with open(p2, "wb") as f:
        w = Writer(f)
        w.start()
        for topic in ("/a", "/b"):
            ch = w.register_channel(topic, "json", 0)
            for i in range(3):
                w.add_message(ch, i * 2_000_000, b'{"pitch": 0.1}', i * 2_000_000)
        w.finish()
    with pytest.raises(LogFormatError, match=r"pitch appears on several topics \(/a.pitch, /b.pitch\)"):
        read_foreign_mcap(p2)


def test_bad_messages_are_skipped_with_a_warning(tmp_path):
    p = tmp_path / "bad.mcap"
    t, sig = truth(300)
    with open(p, "wb") as f:
        w = Writer(f)
        w.start()
        ch = w.register_channel("/s", "json", 0)
        for i in range(300):
            ns = int(round(t[i] * 1e9))
            d = {k: v[i] for k, v in sig.items()}
            data = b"{broken" if i == 100 else json.dumps(d).encode()
            if i == 200:
                data = json.dumps({**d, "pitch": "n/a"}).encode()
            w.add_message(ch, ns, data, ns)
        w.finish()
    run = read_foreign_mcap(p)
    assert any("1 of 300 messages on /s could not be decoded" in x for x in run.warnings)
    assert any("pitch: field 'pitch' missing or not numeric in 1 of 299" in x for x in run.warnings)
    assert any("pitch: 1 NaN/inf sample(s) linearly interpolated" in x for x in run.warnings)
    np.testing.assert_allclose(run.data["pitch"].to_numpy(), sig["pitch"], atol=1e-5)


@pytest.mark.slow
def test_streaming_memory_scales_with_values_not_messages(tmp_path):
    """Peak Python allocations while reading stay near the size of the decoded arrays.

    60 000 messages (30 s at 1 kHz, 2 topics); holding the messages (~0.2 kB each)
    would need > 12 MB. The bound scales to ~300 MB for 10 min x 500 Hz x 5 topics
    of the full bench (bench/bench_ingest.py measures that).
    """
    p = tmp_path / "big.mcap"
    n = 30_000
    with open(p, "wb") as f:
        write_json_mcap(f, n=n, chunk_size=1 << 18)
    tracemalloc.start()
    try:
        run = read_foreign_mcap(p)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(run.data) == n
    values = n * 8 * 8  # 8 float64 columns in the final run
    assert peak < 6 * values + (4 << 20), peak


# ----------------------------------------------------------------------------- resample.py
def test_estimate_rate_and_gaps():
    t = np.arange(1000) / 500.0
    assert estimate_rate(t) == 500.0
    t2 = np.delete(t, np.arange(300, 340))
    assert estimate_rate(t2) == 500.0
    (g,) = find_gaps(t2)
    assert g.start == pytest.approx(299 / 500) and g.length == pytest.approx(41 / 500)
    assert estimate_rate(np.arange(100) / 333.3) == pytest.approx(333.3, rel=1e-5)
    with pytest.raises(InputError, match="fewer than two"):
        estimate_rate(np.zeros(5))


def test_interpolate_kinds():
    t = np.array([0.0, 1.0, 2.0])
    grid = np.array([0.5, 1.5])
    np.testing.assert_allclose(interpolate(t, np.array([0.0, 2.0, 4.0]), grid, "pitch"), [1.0, 3.0])
    np.testing.assert_array_equal(interpolate(t, np.array([0.0, 1.0, 0.0]), grid, "detected"), [0.0, 1.0])
    # a wrapped rotor angle interpolates the short way round, not back through pi
    ang = np.array([6.0, 0.2, 0.6])
    got = interpolate(t, ang, grid, "angle0")
    np.testing.assert_allclose(got, [np.mod((6.0 + 0.2 + 2 * np.pi) / 2, 2 * np.pi), 0.4])


def test_merge_refuses_absurd_grids():
    t = np.array([0.0, 0.002, 0.004, 1e6])  # one corrupted stamp 11 days later
    with pytest.raises(InputError, match="damaged time stamps"):
        merge_streams({"a": (t, {"pitch": np.zeros(4)})})
    with pytest.raises(InputError, match="do not overlap"):
        merge_streams(
            {"a": (np.array([0.0, 1.0]), {"pitch": np.zeros(2)}), "b": (np.array([2.0, 3.0]), {"yaw": np.zeros(2)})}
        )


def test_derive_rate_matches_the_analytic_derivative():
    t = np.arange(5000) / 500.0
    x = 0.4 * np.sin(2 * np.pi * 0.7 * t)
    q = np.round(x / (2 * np.pi / 2880)) * (2 * np.pi / 2880)  # pitch encoder quantisation
    r = derive_rate(t, q)
    want = 0.4 * 2 * np.pi * 0.7 * np.cos(2 * np.pi * 0.7 * t)
    err = (r - want)[50:-50]
    assert np.sqrt(np.mean(err**2)) < 0.02  # ~0.011 rad/s of quantisation noise, no lag
    wrapped = np.angle(np.exp(1j * 3.0 * t))  # yaw spinning at 3 rad/s, logged wrapped to (-pi, pi]
    np.testing.assert_allclose(derive_rate(t, wrapped)[10:-10], 3.0, atol=1e-6)
