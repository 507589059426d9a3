"""Fuzz: mutated MCAP / MAT / CSV files raise PipelineError (or read), never anything else, never hang.

Deterministic (``derandomize=True``) and bounded: 500 examples per seed file, about 30 s in all (marked slow).
Every call runs under a SIGALRM watchdog, so a hang fails the test instead of stalling the suite.
"""

from __future__ import annotations

import contextlib
import io
import signal
import struct
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io as sio
from _log_data import RENAMED_MAP, mcap_bytes, pd_2dof, write_ros2
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.writer import CompressionType

from pipeline.errors import PipelineError
from pipeline.logs import read_run, write_csv, write_mcap
from pipeline.run import Run, RunMeta

WATCHDOG_S = 20


@cache
def _dir() -> Path:
    return Path(tempfile.mkdtemp(prefix="aero2-fuzz-"))


def _small_run(n: int = 150) -> Run:
    t = np.arange(n) / 500.0
    cols = {
        "pitch": 0.1 * np.sin(t),
        "yaw": 0.05 * t,
        "pitch_rate": 0.1 * np.cos(t),
        "yaw_rate": np.full(n, 0.05),
        "voltage0": np.full(n, 4.0),
        "voltage1": np.full(n, -1.0),
        "speed0": np.full(n, 60.0),
    }
    return Run(pd.DataFrame(cols, index=pd.Index(t, name="time")), RunMeta(sample_rate=500.0, source="simulation"))


@cache
def seeds() -> dict[str, tuple[bytes, str | None]]:
    """name -> (valid file bytes, mapping to read it with)."""
    out: dict[str, tuple[bytes, str | None]] = {
        "json-zstd-chunks": (mcap_bytes(n=120, chunk_size=2048), None),
        "json-lz4-renamed": (
            mcap_bytes(n=100, compression=CompressionType.LZ4, renamed=True, chunk_size=2048),
            RENAMED_MAP,
        ),
        "json-unchunked-nosummary": (mcap_bytes(n=100, chunked=False, summary=False, shuffle=True), None),
    }
    p = _dir() / "seed_ros2.mcap"
    write_ros2(p, n=60)
    out["ros2-cdr"] = (p.read_bytes(), None)
    buf = io.BytesIO()
    write_mcap(_small_run(), buf, chunk_size=4096)
    out["native-mcap"] = (buf.getvalue(), None)
    for compress in (False, True):
        buf = io.BytesIO()
        sio.savemat(buf, {"DataPDControl": pd_2dof(150)}, do_compression=compress)
        out[f"mat-{'z' if compress else 'raw'}"] = (buf.getvalue(), None)
    X = pd_2dof(100)
    buf = io.BytesIO()
    sio.savemat(buf, {"S": {"time": X[0], "signals": {"values": X[1:].T, "label": ""}}})
    out["mat-struct"] = (buf.getvalue(), None)
    buf = io.StringIO()
    write_csv(_small_run(), buf)
    out["csv-native"] = (buf.getvalue().encode(), None)
    foreign = pd.DataFrame(
        {
            "ms": np.arange(100) * 2.0,
            "th": np.linspace(0, 10, 100),
            "ps": np.zeros(100),
            "u0": np.ones(100),
            "u1": np.ones(100),
        }
    )
    out["csv-foreign"] = (
        foreign.to_csv(index=False).encode(),
        "ms[ms]=time,th=pitch[deg],ps=yaw,u0=voltage0,u1=voltage1",
    )
    return out


OPS = ("flip", "delete", "insert", "truncate", "u32")
mutations = st.lists(
    st.tuples(st.sampled_from(OPS), st.integers(0, 2**31 - 1), st.binary(min_size=1, max_size=12)),
    min_size=1,
    max_size=6,
)


def mutate(raw: bytes, ops) -> bytes:
    b = bytearray(raw)
    for op, pos, data in ops:
        if not b:
            break
        i = pos % len(b)
        if op == "flip":
            b[i] ^= data[0] or 0x40
        elif op == "delete":
            del b[i : i + len(data) * (1 + data[0] % 64)]
        elif op == "insert":
            b[i:i] = data
        elif op == "truncate":
            del b[i:]
        else:  # a size or count field gone wrong: plant a large 32-bit value
            b[i : i + 4] = struct.pack("<I", int.from_bytes(data[:4].ljust(4, b"\xff"), "little") | 0x1000)
    return bytes(b)


class Hang(Exception):
    pass


@contextlib.contextmanager
def watchdog(seconds: int):
    if not hasattr(signal, "SIGALRM"):  # pragma: no cover - not on Windows
        yield
        return

    def on_alarm(signum, frame):
        raise Hang(f"reading took more than {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def check(name: str, ops, reader=read_run) -> None:
    raw, mapping = seeds()[name]
    data = mutate(raw, ops)
    path = _dir() / f"fuzz-{name}{'.mat' if name.startswith('mat') else ''}"
    path.write_bytes(data)
    with watchdog(WATCHDOG_S):
        try:
            run = reader(path, mapping=mapping)
        except PipelineError as e:
            assert str(e), "a PipelineError needs a message"
            return
    assert isinstance(run, Run)  # a native reader may return what survived, however little


FUZZ = settings(
    max_examples=500,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def test_seeds_read_cleanly():
    for name, (raw, mapping) in seeds().items():
        path = _dir() / f"seed-{name}{'.mat' if name.startswith('mat') else ''}"
        path.write_bytes(raw)
        assert len(read_run(path, mapping=mapping).data) >= 60, name


@pytest.mark.parametrize("name", ["json-zstd-chunks", "json-lz4-renamed", "json-unchunked-nosummary", "ros2-cdr"])
@pytest.mark.slow
@FUZZ
@given(ops=mutations)
def test_fuzz_foreign_mcap(name, ops):
    # through read_run: the native reader sniffs every MCAP file first, then hands foreign ones over
    check(name, ops)


@pytest.mark.slow
@FUZZ
@given(ops=mutations)
def test_fuzz_native_mcap(ops):
    check("native-mcap", ops)


@pytest.mark.parametrize("name", ["mat-raw", "mat-z", "mat-struct"])
@pytest.mark.slow
@FUZZ
@given(ops=mutations)
def test_fuzz_mat(name, ops):
    check(name, ops)


@pytest.mark.parametrize("name", ["csv-native", "csv-foreign"])
@pytest.mark.slow
@FUZZ
@given(ops=mutations)
def test_fuzz_csv(name, ops):
    check(name, ops)


def test_native_reader_refuses_a_huge_record_length(tmp_path):
    """A chunk whose length field claims ~1 TB: a PipelineError, not a MemoryError, with or without
    the summary section (read_run -> read_mcap reads sequentially and limits records to the file size)."""
    raw = bytearray(seeds()["native-mcap"][0])
    i = 8  # walk the records (opcode u8, length u64) after the magic to the first chunk (opcode 0x06)
    while raw[i] != 0x06:
        i += 9 + struct.unpack_from("<Q", raw, i + 1)[0]
    raw[i + 1 : i + 9] = struct.pack("<Q", 1 << 40)
    p = tmp_path / "huge.mcap"
    p.write_bytes(bytes(raw))
    with pytest.raises(PipelineError):
        read_run(p)
    p.write_bytes(bytes(raw[: len(raw) // 2]))  # no summary either
    with pytest.raises(PipelineError):
        read_run(p)
