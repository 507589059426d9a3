"""Benchmark the native MCAP writer/reader against the mcap library's own floor.

A 60 s, 500 Hz run (30 000 samples) with state, reference, command, motor and IMU
(5 topics, 150 000 messages). Times are the best of ``--repeat`` runs:

* write  -- :func:`pipeline.logs.write_mcap` to a file   (target <= 2 s)
* read   -- :func:`pipeline.logs.read_mcap`, all topics   (target <= 2 s, and
  <= 1.4 x the bare iteration)
* bare   -- ``for _ in make_reader(f).iter_messages(): pass`` over the same file
  (and with ``log_time_order=False``, the order :func:`read_mcap` uses)
* read state+command -- the topic filter

Run: ``python bench/bench_mcap.py [--seconds 60] [--rate 500] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np
import pandas as pd
from _timing import best_of
from mcap.reader import make_reader

from pipeline.logs import read_mcap, write_mcap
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


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    run = make_run(args.seconds, args.rate)
    n = len(run.data)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bench.mcap")
        t_write = best_of(lambda: write_mcap(run, path), args.repeat)
        t_read = best_of(lambda: read_mcap(path), args.repeat)
        t_bare = best_of(lambda: bare(path), args.repeat)
        t_bare_file = best_of(lambda: bare(path, log_time_order=False), args.repeat)
        t_sc = best_of(lambda: read_mcap(path, topics=["state", "command"]), args.repeat)
        size = os.path.getsize(path)
        back = read_mcap(path)
    exact = back.data.equals(run.data) and back.meta == run.meta and back.labels == run.labels
    print(
        f"run: {args.seconds:g} s at {args.rate:g} Hz = {n} samples x 5 topics = {5 * n} messages; "
        f"file {size / 1e6:.2f} MB; round trip exact: {exact}"
    )
    print(f"write              {t_write:6.3f} s   {t_write / 2.0:5.2f} x the 2 s target")
    print(f"read (all topics)  {t_read:6.3f} s   {t_read / 2.0:5.2f} x the 2 s target")
    print(f"bare iteration     {t_bare:6.3f} s   (mcap reader floor, log_time order)")
    print(f"bare, file order   {t_bare_file:6.3f} s   (log_time_order=False, as read_mcap iterates)")
    print(f"read / bare        {t_read / t_bare:6.2f}     (target <= 1.4)")
    print(f"read / bare (file) {t_read / t_bare_file:6.2f}     (decoding + DataFrame cost over the raw floor)")
    print(f"read state+command {t_sc:6.3f} s   {t_sc / t_read:5.2f} x the full read")
    print(f"write / read       {t_write / t_read:6.2f}")


if __name__ == "__main__":
    main()
