"""Seed logs, byte mutations and a watchdog shared by the fuzz tests and ``bench/fuzz_commands.py``.

* :func:`seeds` -- one small valid file per format the readers take (MCAP: JSON zstd/lz4, unchunked,
  ROS 2 CDR, native; MAT: raw, compressed, Simulink struct; CSV: native, foreign), with the mapping
  that reads it;
* :func:`mutate` applies a list of byte operations (:data:`OPS`); :data:`mutations` draws them for
  hypothesis, :func:`random_ops` from a :class:`random.Random` (for scripts with a case count);
* :func:`watchdog` turns a hang into an exception (SIGALRM).
"""

from __future__ import annotations

import contextlib
import io
import random
import signal
import struct
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.io as sio
from _log_data import RENAMED_MAP, mcap_bytes, pd_2dof, write_ros2
from hypothesis import strategies as st
from mcap.writer import CompressionType

from pipeline.logs import write_csv, write_mcap
from pipeline.run import Run, RunMeta


@cache
def scratch() -> Path:
    """A temporary folder for the fuzz files of this process."""
    return Path(tempfile.mkdtemp(prefix="aero2-fuzz-"))


def small_run(n: int = 150) -> Run:
    """A short native run (``n`` samples at 500 Hz) with state, command and one rotor speed."""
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
    """name -> (valid file bytes, mapping to read it with); a name starting with ``mat`` is a MAT file."""
    out: dict[str, tuple[bytes, str | None]] = {
        "json-zstd-chunks": (mcap_bytes(n=120, chunk_size=2048), None),
        "json-lz4-renamed": (
            mcap_bytes(n=100, compression=CompressionType.LZ4, renamed=True, chunk_size=2048),
            RENAMED_MAP,
        ),
        "json-unchunked-nosummary": (mcap_bytes(n=100, chunked=False, summary=False, shuffle=True), None),
    }
    p = scratch() / "seed_ros2.mcap"
    write_ros2(p, n=60)
    out["ros2-cdr"] = (p.read_bytes(), None)
    buf = io.BytesIO()
    write_mcap(small_run(), buf, chunk_size=4096)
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
    write_csv(small_run(), buf)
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


def suffix(name: str) -> str:
    """File suffix a seed is written with (MAT files are recognised by content, but a user names them .mat)."""
    return ".mat" if name.startswith("mat") else ""


OPS = ("flip", "delete", "insert", "truncate", "u32")
#: hypothesis strategy: 1-6 operations (op, position, bytes)
mutations = st.lists(
    st.tuples(st.sampled_from(OPS), st.integers(0, 2**31 - 1), st.binary(min_size=1, max_size=12)),
    min_size=1,
    max_size=6,
)


def random_ops(rng: random.Random) -> list[tuple[str, int, bytes]]:
    """1-6 operations drawn from ``rng``, of the same kinds as :data:`mutations`."""
    return [
        (rng.choice(OPS), rng.randrange(2**31), rng.randbytes(rng.randint(1, 12))) for _ in range(rng.randint(1, 6))
    ]


def mutate(raw: bytes, ops) -> bytes:
    """``raw`` with each operation applied in turn (positions wrap around the current length)."""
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
    """A fuzz case ran past its watchdog."""


@contextlib.contextmanager
def watchdog(seconds: float):
    """Raise :class:`Hang` in the body after ``seconds`` (a no-op where there is no SIGALRM)."""
    if not hasattr(signal, "SIGALRM"):  # pragma: no cover - not on Windows
        yield
        return

    def on_alarm(signum, frame):
        raise Hang(f"took more than {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
