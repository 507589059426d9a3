"""Fuzz: mutated MCAP / MAT / CSV files raise PipelineError (or read), never anything else, never hang.

Deterministic (``derandomize=True``) and bounded: 500 examples per seed file, about 30 s in all (marked slow).
Every call runs under a SIGALRM watchdog, so a hang fails the test instead of stalling the suite.
"""

from __future__ import annotations

import struct

import pytest
from _fuzz import mutate, mutations, scratch, seeds, suffix, watchdog
from hypothesis import HealthCheck, given, settings

from pipeline.errors import PipelineError
from pipeline.logs import read_run
from pipeline.run import Run

WATCHDOG_S = 20


def check(name: str, ops, reader=read_run) -> None:
    raw, mapping = seeds()[name]
    data = mutate(raw, ops)
    path = scratch() / f"fuzz-{name}{suffix(name)}"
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
        path = scratch() / f"seed-{name}{suffix(name)}"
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
