"""What a sweep costs, per run and extrapolated to a large one, and Dask against local processes (not a test).

Run: ``python bench/bench_sweep.py [--runs 8] [--duration 60] [--sweep 100000]``. Measures, on this
machine, in one process:

* simulating ``--runs`` random-scenario runs of ``--duration`` s as one batch (hardware plant, 500 Hz)
  and writing each as an MCAP log: seconds per run, bytes per log;
* the feature row of one log (reading it, all features, the estimator): seconds per log;

then the same simulate + features through ``--dask local`` (a LocalCluster, one worker per core)
against local processes (``--workers`` = cores), and prints the ratio. Finally the extrapolation
to ``--sweep`` runs: core-hours for simulation and features, storage, and the wall time on N
cores (``docs/report.md``, *A sweep on a cluster*).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _timing import best_of  # noqa: E402

from pipeline.features import feature_table_of_files, log_names  # noqa: E402
from pipeline.logs import collect_logs  # noqa: E402
from pipeline.simulation import simulate_logs  # noqa: E402


def _features(folder, **kw):
    paths = collect_logs([folder])
    return feature_table_of_files(paths, log_names(paths), **kw)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--sweep", type=int, default=100_000)
    a = ap.parse_args()
    cores = os.cpu_count() or 1
    tmp = Path(tempfile.mkdtemp())
    try:
        kw = dict(runs=a.runs, duration=a.duration, seed=0)
        t_sim = best_of(lambda: simulate_logs(tmp / "one", "random", workers=1, **kw), repeat=1) / a.runs
        logs = collect_logs([tmp / "one"])
        size = sum(p.stat().st_size for p in logs) / len(logs)
        t_feat = best_of(lambda: _features(tmp / "one", workers=1), repeat=1) / len(logs)
        print(f"per run ({a.duration:g} s at 500 Hz), one process: simulate+write {t_sim:.2f} s, "
              f"features {t_feat:.2f} s, log {size / 1e6:.1f} MB")  # fmt: skip
        t0 = time.perf_counter()
        simulate_logs(tmp / "local", "random", workers=cores, **kw)
        _features(tmp / "local", workers=cores)
        t_local = time.perf_counter() - t0
        t0 = time.perf_counter()
        simulate_logs(tmp / "dask", "random", dask="local", chunk=max(1, a.runs // (2 * cores)), **kw)
        _features(tmp / "dask", dask="local")
        t_dask = time.perf_counter() - t0
        same = all((tmp / "local" / p.name).read_bytes() == p.read_bytes() for p in collect_logs([tmp / "dask"]))
        print(f"{a.runs} runs, simulate + features on {cores} cores: local processes {t_local:.1f} s, "
              f"dask LocalCluster {t_dask:.1f} s (ratio dask/local {t_dask / t_local:.2f}; "
              f"includes the cluster's start), logs identical: {same}")  # fmt: skip
        core_h = a.sweep * (t_sim + t_feat) / 3600
        print(f"{a.sweep} runs: {a.sweep * t_sim / 3600:.0f} core-h simulation + {a.sweep * t_feat / 3600:.0f} "
              f"core-h features = {core_h:.0f} core-h; logs {a.sweep * size / 1e12:.2f} TB; "
              f"wall time on 64 cores {core_h / 64:.1f} h, on 512 cores {core_h / 512:.1f} h")  # fmt: skip
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
