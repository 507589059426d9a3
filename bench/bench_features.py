"""Feature-extraction speed against tsfresh, measured in the same run (not a test).

Run: ``python bench/bench_features.py [--runs 5] [--duration 60]``. Simulates the paper's
conditions on the hardware plant (500 Hz, every signal group), then times

* ``pipeline.features.feature_table`` with the estimator and without it, and
* tsfresh's ``extract_features`` with ``EfficientFCParameters`` (its default generic set,
  about 790 features per channel) and with ``MinimalFCParameters`` on the same runs, for
  the channels our features read (pitch, yaw, both voltages, the three accelerometer axes),

and prints seconds per run (wall and CPU time, best of ``--repeat``, after a warm-up run), features per run
and the ratio tsfresh / ours. tsfresh is an
optional peer (``pip install tsfresh``); without it only our timings are printed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pandas as pd  # noqa: E402
from _timing import best_of  # noqa: E402

from aero2sim.scenarios import paper_scenarios  # noqa: E402
from aero2sim.simulation import simulate  # noqa: E402
from pipeline.features import feature_names, feature_table  # noqa: E402
from pipeline.run import runs_from_simulation  # noqa: E402

CHANNELS = ("pitch", "yaw", "voltage0", "voltage1", "accel_x", "accel_y", "accel_z")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    sc = (paper_scenarios(duration=a.duration, seed=0) * ((a.runs + 4) // 5))[: a.runs]
    runs = runs_from_simulation(simulate(sc))
    names = [f"r{i}" for i in range(len(runs))]
    n = len(runs)
    feature_table(runs[:1], names[:1])  # warm-up: imports, numba's load of its cached kernels
    t_est = best_of(lambda: feature_table(runs, names), a.repeat) / n
    t_no = best_of(lambda: feature_table(runs, names, estimator=False), a.repeat) / n
    c_est = best_of(lambda: feature_table(runs, names), a.repeat, clock=time.process_time) / n
    c_no = best_of(lambda: feature_table(runs, names, estimator=False), a.repeat, clock=time.process_time) / n
    nf = len(feature_names())
    print(f"{n} runs x {a.duration:g} s at 500 Hz (load average {os.getloadavg()[0]:.1f})")
    print(
        f"ours, with estimator    : {t_est:7.3f} s/run wall, {c_est:7.3f} s/run CPU  ({nf} features, "
        f"{a.duration / t_est:,.0f}x real time; target <= 0.050 s/run)"
    )
    print(f"ours, without estimator : {t_no:7.3f} s/run wall, {c_no:7.3f} s/run CPU")
    print(f"the estimator's share   : {t_est - t_no:7.3f} s/run wall, {c_est - c_no:7.3f} s/run CPU")
    try:
        from tsfresh import extract_features
        from tsfresh.feature_extraction import EfficientFCParameters, MinimalFCParameters
    except ImportError:
        print("tsfresh not installed: no peer timing (pip install tsfresh)")
        return
    long = pd.concat([r.data[list(CHANNELS)].assign(id=i, time=r.t) for i, r in enumerate(runs)], ignore_index=True)
    for label, fc in (("minimal", MinimalFCParameters()), ("efficient", EfficientFCParameters())):
        out = {}

        def go(fc=fc, out=out):
            out["df"] = extract_features(
                long, column_id="id", column_sort="time", default_fc_parameters=fc, n_jobs=0, disable_progressbar=True
            )

        t = best_of(go, 1 if label == "efficient" else a.repeat) / n
        print(
            f"tsfresh {label:9s}       : {t:7.3f} s/run  ({out['df'].shape[1]} features over {len(CHANNELS)} "
            f"channels); tsfresh / ours (with estimator) = {t / t_est:.1f}"
        )


if __name__ == "__main__":
    main()
