"""Ingest speed and memory: MAT, Parquet and foreign MCAP readers against their floors.

Run: ``python bench/bench_ingest.py`` (about a minute; ``--quick`` for a smoke run).

Definitions
-----------
rows/s
    Time samples (rows of the resulting Run) per second of wall time.
values/s
    rows x signals read from the file (time excluded; signals the validator derives,
    such as rates, are not counted) per second -- "samples x signals per second".
    Target for MAT and Parquet: >= 1 M values/s.
MCAP ratio
    Wall time of our reader over the mcap library's bare iteration of the same file
    (``make_reader(f).iter_messages()``, which decodes no payload) -- the floor any
    reader built on it pays. Targets: <= 1.4 for the native reader (60 s, 500 Hz,
    5 topics); the foreign reader is reported too.
memory
    Peak resident set size (VmHWM) of a fresh process ingesting a 10-minute,
    500 Hz, 5-topic foreign MCAP, split into its footprint after the imports and
    the increment of the ingest. Target: ~300 MB peak.

Every figure is the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.io as sio
from _timing import best_of
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from pipeline.logs import read_mcap, read_run, write_mcap
from pipeline.logs.foreign_mcap import read_foreign_mcap
from pipeline.run import Run, RunMeta

FS = 500.0


def open_loop_11(n: int) -> np.ndarray:
    """An 11 x n matrix in the quanser-open-loop-11 layout."""
    rng = np.random.default_rng(0)
    t = np.arange(n) / FS
    rows = [
        t,
        np.full(n, 8.0),
        np.zeros(n),
        0.1 + 0.01 * rng.standard_normal(n),
        np.zeros(n),
        -0.57 * (1 - np.exp(-t / 5) * np.cos(t)),
        np.zeros(n),
        rng.standard_normal(n),
        9.8 + rng.standard_normal(n),
        108 + rng.standard_normal(n),
        np.zeros(n),
    ]
    return np.vstack(rows)


def bench_mat(tmp: Path, n: int, repeat: int) -> None:
    X = open_loop_11(n)
    for compress in (False, True):
        p = tmp / f"ol11_{compress}.mat"
        sio.savemat(p, {"data": X}, do_compression=compress)
        read_run(p)
        dt = best_of(lambda p=p: read_run(p), repeat)
        values = n * 10
        print(
            f"MAT {'compressed  ' if compress else 'uncompressed'} {n:>7} rows x 10 signals: {dt * 1e3:7.1f} ms  "
            f"{n / dt / 1e6:6.2f} M rows/s  {values / dt / 1e6:6.2f} M values/s  (target >= 1 M values/s: "
            f"{'ok' if values / dt >= 1e6 else 'MISSED'})"
        )


def bench_parquet(tmp: Path, n: int, repeat: int) -> None:
    t = np.arange(n) / FS
    rng = np.random.default_rng(1)
    foreign = pd.DataFrame(
        {
            "stamp_ms": t * 1e3,
            "theta_deg": rng.standard_normal(n),
            "psi": rng.standard_normal(n),
            "u0": rng.standard_normal(n),
            "u1": rng.standard_normal(n),
            "w0": 100 + rng.standard_normal(n),
            "i0": rng.standard_normal(n) * 0.1,
        }
    )
    p = tmp / "foreign.parquet"
    foreign.to_parquet(p)
    mapping = "stamp_ms[ms]=time,theta_deg=pitch[deg],psi=yaw,u0=voltage0,u1=voltage1,w0=speed0,i0=current0"
    read_run(p, mapping=mapping)
    dt = best_of(lambda: read_run(p, mapping=mapping), repeat)
    values = n * 6
    print(
        f"Parquet foreign + mapping {n:>7} rows x 6 signals: {dt * 1e3:7.1f} ms  {n / dt / 1e6:6.2f} M rows/s  "
        f"{values / dt / 1e6:6.2f} M values/s  ({'ok' if values / dt >= 1e6 else 'MISSED'})"
    )


TOPICS = {  # foreign layout: 5 topics, names unlike ours
    "/rig/attitude": {"p": "pitch", "y": "yaw"},
    "/rig/rates": {"wp": "pitch_rate", "wy": "yaw_rate"},
    "/rig/cmd": {"u0": "voltage0", "u1": "voltage1"},
    "/rig/motors": {"w0": "speed0", "w1": "speed1", "i0": "current0", "i1": "current1"},
    "/rig/imu": {"ax": "accel_x", "ay": "accel_y", "az": "accel_z"},
}
FOREIGN_MAP = ",".join(f"{topic}.{f}={c}" for topic, fields in TOPICS.items() for f, c in fields.items())


def write_foreign(path: Path, seconds: float) -> int:
    n = int(seconds * FS)
    rng = np.random.default_rng(2)
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(library="bench-foreign")
        sid = w.register_schema("obj", "jsonschema", b'{"type":"object"}')
        chans = {topic: w.register_channel(topic, "json", sid) for topic in TOPICS}
        vals = {topic: rng.standard_normal((n, len(fields))) * 0.1 for topic, fields in TOPICS.items()}
        for i in range(n):
            ns = 1_700_000_000_000_000_000 + i * 2_000_000
            for topic, fields in TOPICS.items():
                row = vals[topic][i]
                w.add_message(chans[topic], ns, json.dumps(dict(zip(fields, row.tolist()))).encode(), ns)
        w.finish()
    return n


def bare(path: Path, log_time_order: bool = True) -> int:
    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages(log_time_order=log_time_order))


def native_run(seconds: float) -> Run:
    n = int(seconds * FS)
    rng = np.random.default_rng(3)
    cols = [
        "pitch",
        "yaw",
        "pitch_rate",
        "yaw_rate",
        "pitch_ref",
        "yaw_ref",
        "voltage0",
        "voltage1",
        "speed0",
        "speed1",
        "current0",
        "current1",
        "accel_x",
        "accel_y",
        "accel_z",
    ]
    t = np.arange(n) / FS
    return Run(
        pd.DataFrame(rng.standard_normal((n, len(cols))) * 0.1, index=pd.Index(t, name="time"), columns=cols),
        RunMeta(sample_rate=FS, source="simulation"),
    )


def bench_mcap(tmp: Path, seconds: float, repeat: int) -> None:
    p = tmp / "foreign.mcap"
    n = write_foreign(p, seconds)
    floor = best_of(lambda: bare(p), repeat)
    floor_unordered = best_of(lambda: bare(p, False), repeat)
    ours = best_of(lambda: read_foreign_mcap(p, FOREIGN_MAP), repeat)
    print(
        f"foreign MCAP {seconds:g} s x {FS:g} Hz x 5 topics ({n * 5} JSON messages, with mapping): "
        f"{ours:.2f} s; bare iteration {floor:.2f} s (file order: {floor_unordered:.2f} s) -> "
        f"ratio {ours / floor:.2f} ({ours / floor_unordered:.2f} vs file-order iteration)"
    )
    q = tmp / "native.mcap"
    write_mcap(native_run(seconds), q)
    floor_n = best_of(lambda: bare(q), repeat)
    native = best_of(lambda: read_mcap(q), repeat)
    print(
        f"native MCAP  {seconds:g} s x {FS:g} Hz x 5 topics ({n * 5} messages): {native:.2f} s; bare iteration "
        f"{floor_n:.2f} s -> ratio {native / floor_n:.2f} (target <= 1.4: "
        f"{'ok' if native / floor_n <= 1.4 else 'MISSED'})"
    )


def bench_memory(tmp: Path, seconds: float) -> None:
    p = tmp / "long.mcap"
    t0 = time.perf_counter()
    n = write_foreign(p, seconds)
    wrote = time.perf_counter() - t0
    # VmHWM (peak RSS) of the fresh process; ru_maxrss would inherit this (large) parent's peak
    code = textwrap.dedent(f"""
        import time
        def kib(key):
            return next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith(key + ":"))
        from pipeline.logs.foreign_mcap import read_foreign_mcap
        import pipeline.logs.validate, scipy.signal, mcap.stream_reader, zstandard
        base = kib("VmRSS")
        t0 = time.perf_counter()
        run = read_foreign_mcap({str(p)!r}, {FOREIGN_MAP!r})
        dt = time.perf_counter() - t0
        print(base, kib("VmHWM"), dt, len(run.data), run.data.shape[1])
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    base, peak, dt, rows, cols = int(out[0]), int(out[1]), float(out[2]), int(out[3]), int(out[4])
    size = p.stat().st_size / 2**20
    print(
        f"memory: {seconds / 60:g}-minute foreign MCAP ({n * 5} messages, {size:.0f} MiB on disk, written in "
        f"{wrote:.0f} s): ingest {dt:.1f} s, peak RSS {peak / 1024:.0f} MiB = {base / 1024:.0f} MiB after the "
        f"imports + {(peak - base) / 1024:.0f} MiB for the ingest ({rows} x {cols} Run; target < ~300 MiB: "
        f"{'ok' if peak / 1024 < 300 else 'MISSED'})"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, one repeat")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else args.repeat
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        bench_mat(tmp, 30_000 if args.quick else 300_000, repeat)
        bench_parquet(tmp, 30_000 if args.quick else 300_000, repeat)
        bench_mcap(tmp, 6.0 if args.quick else 60.0, repeat)
        bench_memory(tmp, 60.0 if args.quick else 600.0)


if __name__ == "__main__":
    main()
