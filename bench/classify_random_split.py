"""The classifier on the issue-12 baseline split: 200 random 30 s runs for training, 100 with unseen seeds held out.

``aero2 simulate --scenario random`` writes both sets as Parquet logs, ``aero2 train --table`` turns
them into windowed feature tables (labels from each log's metadata), a model is trained on the
first and scored on the second (``aero2 predict TABLE --metrics``). The issue's baseline on this
split: the old feature table + gradient boosting, location accuracy 0.84 (macro-F1 0.83), blade
count exact 0.10 (motor0) / 0.43 (motor1). Run: ``python bench/classify_random_split.py [OUT_DIR]``
(about 2 min of CPU on 2 cores).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from pipeline.cli import main


def run(out: Path) -> dict:
    for name, runs, seed in (("train", 200, 0), ("held", 100, 99)):
        logs = out / name
        if not logs.is_dir():
            args = ["--runs", str(runs), "--seed", str(seed), "--duration", "30", "--format", "parquet"]
            assert main(["-q", "simulate", "--scenario", "random", *args, "--out", str(logs)]) == 0
        assert main(["train", str(logs), "--table", str(out / f"{name}.parquet"), "--json"]) == 0
    model = out / "random.skops"
    assert main(["train", str(out / "train.parquet"), "--out", str(model)]) == 0
    metrics = out / "metrics.json"
    assert main(["predict", str(out / "held.parquet"), "--model", str(model), "--metrics", str(metrics)]) == 0
    return json.loads(metrics.read_text())


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="aero2-split-"))
    out.mkdir(parents=True, exist_ok=True)
    doc = run(out)
    loc = doc["location"]
    print(
        f"random split (200 train / 100 held out): location {loc['accuracy']:.3f} (macro-F1 {loc['macro_f1']:.3f}) "
        f"vs baseline 0.84 (0.83); blades exact {doc['blades']['motor0']['exact']:.2f}/"
        f"{doc['blades']['motor1']['exact']:.2f}; gamma MAE {doc['gamma']['motor0']['mae']:.3f}/"
        f"{doc['gamma']['motor1']['mae']:.3f}; healthy called faulty {doc['healthy']['called_faulty']}/"
        f"{doc['healthy']['runs']}"
    )
