"""The native MCAP writer and reader (bulk) beside the mcap library's own floor, in the same run.

A 60 s, 500 Hz run (30 000 samples) with state, reference, command, motor and IMU
(5 topics, 150 000 messages). Times are the best of ``--repeat`` runs (issue 13 targets in brackets):

* write        -- :func:`pipeline.logs.write_mcap` to a file (bulk chunks)
* read         -- :func:`pipeline.logs.read_mcap`, all topics (bulk decoding) [<= 0.25 s, < bare]
* read generic -- the same with the bulk decoder off (mcap's StreamReader + batched json.loads:
  the reader before issue 13, and today's path for foreign files)
* bare         -- ``for _ in make_reader(f).iter_messages(): pass`` over the same file: the mcap
  library's iteration alone, no decoding (and with ``log_time_order=False``)
* read state+command -- the topic filter
* peak memory  -- reading a ``--long``-second log (default 600 s), bulk and generic, each in a fresh
  process (VmHWM, median of 3) [bulk no higher than generic]

Run: ``python bench/bench_mcap.py [--seconds 60] [--rate 500] [--repeat 3] [--long 600]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from _timing import best_of
from mcap.reader import make_reader

from pipeline.logs import mcap_reader, read_mcap, write_mcap
from pipeline.run import FaultLabels, Run, RunMeta
from pipeline.signals import COMMAND_SIGNALS, IMU_SIGNALS, MOTOR_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS


def make_run(seconds: float, rate: float, seed: int = 0) -> Run:
    """Plausible signals: slow attitude motion, quantised encoders, noisy IMU."""
    rng = np.random.default_rng(seed)
    n = int(round(seconds * rate))
    t = np.arange(n) / rate
    pitch = np.round((0.3 * np.sin(0.4 * t) + 0.01 * rng.standard_normal(n)) / (2 * np.pi / 2880)) * (2 * np.pi / 2880)
    yaw = np.round((0.8 * np.sin(0.2 * t + 1)) / (2 * np.pi / 4096)) * (2 * np.pi / 4096)
    cols = {
        "pitch": pitch,
        "yaw": yaw,
        "pitch_rate": np.gradient(pitch, t),
        "yaw_rate": np.gradient(yaw, t),
        "pitch_ref": np.where(t % 20 < 10, 0.3, -0.3),
        "yaw_ref": np.zeros(n),
        "voltage0": 8 + 2 * np.sin(0.4 * t) + 0.05 * rng.standard_normal(n),
        "voltage1": 6 + 1.5 * np.cos(0.2 * t) + 0.05 * rng.standard_normal(n),
    }
    for i in range(2):
        speed = 17.0 * cols[f"voltage{i}"]
        cols[f"speed{i}"] = speed + rng.standard_normal(n)
        cols[f"current{i}"] = 0.3 + 0.01 * rng.standard_normal(n)
        cols[f"angle{i}"] = np.mod(np.cumsum(speed) / rate, 2 * np.pi)
    for axis in "xyz":
        cols[f"accel_{axis}"] = (9.81 if axis == "z" else 0.0) + 0.2 * rng.standard_normal(n)
        cols[f"gyro_{axis}"] = 0.05 * rng.standard_normal(n)
    names = STATE_SIGNALS + REFERENCE_SIGNALS + COMMAND_SIGNALS + MOTOR_SIGNALS + IMU_SIGNALS
    data = pd.DataFrame({c: cols[c] for c in names}, index=pd.Index(t, name="time"))
    return Run(
        data,
        RunMeta(sample_rate=rate, source="simulation", seed=seed, scenario="bench"),
        FaultLabels(blades=(1, 0), gamma=(0.1, 0.0), onset=30.0),
    )


def bare(path: str, log_time_order: bool = True) -> None:
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages(log_time_order=log_time_order):
            pass


def generic(path: str, topics=None):
    """read_mcap with the bulk decoder off."""
    orig = mcap_reader.read_bulk
    mcap_reader.read_bulk = lambda f, wanted: None
    try:
        return read_mcap(path, topics=topics)
    finally:
        mcap_reader.read_bulk = orig


_PEAK = """
import sys
sys.path.insert(0, {bench!r})
import bench_mcap
from pipeline.logs import read_mcap
(bench_mcap.generic if {generic} else read_mcap)({path!r})
# VmHWM: this process's own peak (ru_maxrss would carry the parent's over fork and exec)
print([int(x.split()[1]) for x in open("/proc/self/status") if x.startswith("VmHWM")][0] / 1024)
"""


def peak_mb(path: str, use_generic: bool, repeat: int = 3) -> float:
    """Peak RSS [MB] of a fresh process that reads ``path`` (imports included); median of ``repeat`` processes
    (the allocator's high-water mark varies by a few MB from one process to the next)."""
    code = _PEAK.format(bench=str(Path(__file__).parent), generic=use_generic, path=path)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    peaks = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
        peaks.append(float(out.stdout.split()[-1]))
    return float(np.median(peaks))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--long", type=float, default=600.0, help="length [s] of the log for the peak-memory figure")
    args = ap.parse_args(argv)

    run = make_run(args.seconds, args.rate)
    n = len(run.data)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bench.mcap")
        t_write = best_of(lambda: write_mcap(run, path), args.repeat)
        t_read = best_of(lambda: read_mcap(path), args.repeat)
        c_read = best_of(lambda: read_mcap(path), args.repeat, clock=time.process_time)
        t_gen = best_of(lambda: generic(path), args.repeat)
        t_bare = best_of(lambda: bare(path), args.repeat)
        t_bare_file = best_of(lambda: bare(path, log_time_order=False), args.repeat)
        t_sc = best_of(lambda: read_mcap(path, topics=["state", "command"]), args.repeat)
        size = os.path.getsize(path)
        back = read_mcap(path)
        same = back.data.equals(generic(path).data)
        long_path = os.path.join(tmp, "long.mcap")
        write_mcap(make_run(args.long, args.rate), long_path)
        m_bulk, m_gen = peak_mb(long_path, False), peak_mb(long_path, True)
    exact = back.data.equals(run.data) and back.meta == run.meta and back.labels == run.labels
    ok = lambda good: "OK" if good else "MISSED"  # noqa: E731
    print(
        f"run: {args.seconds:g} s at {args.rate:g} Hz = {n} samples x 5 topics = {5 * n} messages; "
        f"file {size / 1e6:.2f} MB; round trip exact: {exact}; bulk read = generic read: {same}"
    )
    print(f"write              {t_write:6.3f} s")
    print(
        f"read (bulk)        {t_read:6.3f} s   (target <= 0.25 s): {ok(t_read <= 0.25)}; CPU {c_read:.3f} s "
        f"(an idle core): {ok(c_read <= 0.25)}"
    )
    print(f"read (generic)     {t_gen:6.3f} s   bulk is {t_gen / t_read:4.1f}x faster")
    print(f"bare iteration     {t_bare:6.3f} s   (mcap library, log_time order)")
    print(f"bare, file order   {t_bare_file:6.3f} s   (log_time_order=False)")
    print(f"read / bare        {t_read / t_bare:6.2f}     (target < 1): {ok(t_read < min(t_bare, t_bare_file))}")
    print(f"read state+command {t_sc:6.3f} s")
    print(
        f"peak memory, {args.long:g} s log: bulk {m_bulk:.0f} MB, generic {m_gen:.0f} MB "
        f"(target: bulk <= generic): {ok(m_bulk <= m_gen)}"
    )


if __name__ == "__main__":
    main()
