"""Bulk MCAP writing and reading of native logs against their oracles.

* Writing: :func:`write_mcap` must give, byte for byte, the file mcap's own ``Writer`` makes of the
  same messages (what ``write_mcap`` did before the bulk writer) -- so logs written before and after
  are the same files.
* Reading: the bulk decoder must give the same Run as mcap's generic stream reader, and must be the
  path taken for the project's own logs (else the speed is lost silently); other files fall back.
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from mcap.writer import CompressionType, Writer

from pipeline.logs import mcap_bulk, mcap_reader, read_mcap, write_mcap
from pipeline.logs.mcap_schema import METADATA_NAME, T_FIELD, TOPICS, WRITER_LIBRARY, topic_schema
from pipeline.run import FaultLabels, Run, RunMeta
from pipeline.signals import COMMAND_SIGNALS, IMU_SIGNALS, MOTOR_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS


def _run(n=1200, groups=(STATE_SIGNALS, REFERENCE_SIGNALS, COMMAND_SIGNALS, MOTOR_SIGNALS, IMU_SIGNALS), seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 500.0
    cols = {c: rng.standard_normal(n) * 10.0 ** rng.integers(-8, 8) for g in groups for c in g}
    cols["pitch"] = np.round(cols["pitch"] / 0.002) * 0.002  # encoder-like values
    data = pd.DataFrame(cols, index=pd.Index(t, name="time"))
    return Run(data, RunMeta(sample_rate=500.0, source="simulation", seed=seed), FaultLabels(blades=(1, 0)))


def _json_number(x: float) -> str | None:
    if np.isnan(x):
        return None  # left out of the message
    return ("1e999" if x > 0 else "-1e999") if np.isinf(x) else repr(float(x))


def _oracle_bytes(run: Run, chunk_size=1 << 20, compression="zstd") -> bytes:
    """The file mcap's own Writer makes of the layout's messages, one add_message per topic and sample."""
    ns = np.rint(run.t * 1e9).astype(np.int64)
    f = io.BytesIO()
    w = Writer(f, chunk_size=chunk_size, compression=getattr(CompressionType, compression.upper()))
    w.start(profile="", library=WRITER_LIBRARY)
    w.add_metadata(METADATA_NAME, run.metadata_record())
    ids = []
    for spec in TOPICS:
        fields = [(k, c) for k, c in spec.fields if c in run.data.columns]
        if fields:
            sid = w.register_schema(spec.schema_name, "jsonschema", topic_schema(spec, fields))
            ids.append((w.register_channel(spec.topic, "json", sid), fields))
    col = {c: run.data[c].to_numpy() for c in run.data.columns}  # the same float64 values as .iat, without pandas
    for i, lt in enumerate(ns.tolist()):
        for cid, fields in ids:
            parts = [(T_FIELD, _json_number(run.t[i]))] + [(k, _json_number(col[c][i])) for k, c in fields]
            text = "{" + ",".join(f'"{k}":{v}' for k, v in parts if v is not None) + "}"
            w.add_message(cid, lt, text.encode(), lt, i & 0xFFFFFFFF)
    w.finish()
    return f.getvalue()


def _bytes(run, **kw) -> bytes:
    f = io.BytesIO()
    write_mcap(run, f, **kw)
    return f.getvalue()


def _generic(data: bytes, topics=None) -> Run:
    """Read with the bulk decoder switched off (mcap's stream reader)."""
    orig = mcap_reader.read_bulk
    mcap_reader.read_bulk = lambda f, wanted: None
    try:
        return read_mcap(io.BytesIO(data), topics=topics)
    finally:
        mcap_reader.read_bulk = orig


def _same_run(a: Run, b: Run) -> None:
    pd.testing.assert_frame_equal(a.data, b.data, check_exact=True)
    assert a.meta == b.meta and a.labels == b.labels and a.warnings == b.warnings


@pytest.mark.parametrize(
    "kw",
    [{}, {"chunk_size": 4096}, {"chunk_size": 1}, {"compression": "lz4", "chunk_size": 20000}, {"compression": "none"}],
)
def test_writer_bytes_equal_mcap_writer(kw):
    run = _run()
    assert _bytes(run, **kw) == _oracle_bytes(run, **kw)


def test_writer_bytes_equal_with_nan_inf_and_optional_topics():
    run = _run(groups=(STATE_SIGNALS, COMMAND_SIGNALS, ("speed0", "current1")))
    run.data.iloc[5, 0] = np.nan
    run.data.iloc[7, 2] = np.inf
    run.data.iloc[9, 3] = -np.inf
    assert _bytes(run, chunk_size=5000) == _oracle_bytes(run, chunk_size=5000)


@pytest.mark.parametrize("topics", [None, ["state", "command"], ["imu"], ["/aero2/motor", "reference"]])
@pytest.mark.parametrize("chunk_size", [1 << 20, 3000])
def test_bulk_read_equals_generic_read_and_is_taken(topics, chunk_size, monkeypatch):
    data = _bytes(_run(seed=3), chunk_size=chunk_size)
    taken = []
    real = mcap_reader.read_bulk
    monkeypatch.setattr(mcap_reader, "read_bulk", lambda f, w: taken.append(real(f, w)) or taken[-1])
    bulk = read_mcap(io.BytesIO(data), topics=topics)
    monkeypatch.undo()
    assert taken and taken[0] is not None, "the bulk decoder was not used on a native log"
    _same_run(bulk, _generic(data, topics))
    assert bulk.data.equals(_run(seed=3).data[bulk.data.columns])


def test_bulk_reads_inf_and_falls_back_on_left_out_fields():
    run = _run(n=300)
    run.data.iloc[3, 4] = np.inf  # written as 1e999: orjson refuses it, the json module reads it
    data = _bytes(run)
    assert mcap_bulk.read_bulk(_after_magic(data), {"/aero2/state": ["pitch", "yaw", "pitch_rate", "yaw_rate"]})
    _same_run(read_mcap(io.BytesIO(data)), _generic(data))
    run.data.iloc[10, 1] = np.nan  # a left-out field: not the fixed layout, read by the generic path
    data = _bytes(run)
    assert mcap_bulk.read_bulk(_after_magic(data), {s.topic: [k for k, _ in s.fields] for s in TOPICS}) is None
    back = read_mcap(io.BytesIO(data))
    _same_run(back, _generic(data))
    assert np.isnan(back.data.iloc[10, 1]) and np.isposinf(back.data.iloc[3, 4])


def _after_magic(data: bytes) -> io.BytesIO:
    f = io.BytesIO(data)
    f.seek(8)
    return f


def test_bulk_declines_other_writers_and_damage():
    run = _run(n=400)
    data = _bytes(run, chunk_size=3000)
    wanted = {s.topic: [k for k, _ in s.fields] for s in TOPICS}
    other = data.replace(WRITER_LIBRARY.encode(), b"X" * len(WRITER_LIBRARY))
    assert mcap_bulk.read_bulk(_after_magic(other), wanted) is None
    for cut in (len(data) // 3, len(data) - 40):
        f = _after_magic(data[:cut])
        assert mcap_bulk.read_bulk(f, wanted) is None and f.tell() == 8  # rewound for the generic reader
        back = read_mcap(io.BytesIO(data[:cut]))  # the generic reader: the readable prefix and a warning
        assert any("truncated" in w for w in back.warnings) and 0 < len(back.data) <= len(run.data)


def test_bulk_read_of_a_file_object_and_a_path(tmp_path):
    run = _run(n=500)
    write_mcap(run, tmp_path / "a.mcap")
    with open(tmp_path / "a.mcap", "rb") as f:
        _same_run(read_mcap(f), read_mcap(tmp_path / "a.mcap"))
    assert (tmp_path / "a.mcap").read_bytes() == _oracle_bytes(run)
