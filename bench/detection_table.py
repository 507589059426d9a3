"""Detection table of ``aero2 diagnose`` under real-rig effects: false alarms against detections.

The table itself is library code (:mod:`pipeline.detection_table`; ``aero2 detection-table``, the
``detection`` stage of ``dvc repro``); this script runs it at any size and prints it as the markdown
of ``docs/estimator.md`` §14, with the verdicts of the healthy runs that were not ``healthy`` and
the time taken.

    python bench/detection_table.py [--healthy 24] [--faulty 24] [--seed 7] [--duration 60] [--real DIR]
"""

from __future__ import annotations

import argparse
import time

from pipeline.detection_table import detection_table, markdown


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--healthy", type=int, default=24)
    ap.add_argument("--faulty", type=int, default=24)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--real", default=None)
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args()
    t0 = time.perf_counter()
    doc = detection_table(a.healthy, a.faulty, seed=a.seed, duration=a.duration, real=a.real, workers=a.workers)
    print(markdown(doc))
    for r in doc["simulated"]["not_healthy"]:
        print(f"  healthy run {r['run']} ({r['controller']}, {r['reference']}): {r['verdict']}, {r['reason']}")
    for r in (doc.get("real") or {}).get("logs", []):
        print(f"  real {r['name']} ({r['hours'] * 3600:.0f} s): {r['verdict']}, {r['reason']}")
    print(f"\n({time.perf_counter() - t0:.0f} s wall)")


if __name__ == "__main__":
    main()
