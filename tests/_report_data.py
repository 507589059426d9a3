"""Synthetic inputs of the report tests: a feature table of the five conditions, a classifier metrics file."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.features import feature_names
from pipeline.report import CONDITIONS


def feature_table(seed: int = 0) -> pd.DataFrame:
    """Random features in [0.1, 2) for the paper's five conditions (index = condition)."""
    rng = np.random.default_rng(seed)
    return pd.DataFrame(
        rng.uniform(0.1, 2.0, (len(CONDITIONS), len(feature_names()))), index=CONDITIONS, columns=feature_names()
    )


def metrics(k: int = 3) -> dict:
    """A metrics file of the classifier's evaluate stage, shaped as reports/metrics.json."""
    labels = ["none", "motor0", "motor1"][:k]
    conf = (np.eye(k, dtype=int) * 8 + 1).tolist()
    task = {"accuracy": 0.8, "macro_f1": 0.79, "labels": labels, "confusion": conf}
    return {
        "location": task,
        "kind": {**task, "labels": ["healthy", "blade", "loe"][:k]},
        "blades": {"motor0": {"exact": 0.7, "mae": 0.4}, "motor1": {"exact": 0.6, "mae": 0.5}},
        "gamma": {"mae": 0.03},
        "ranking": [{"feature": f"f{i}", "importance": 1.0 / (i + 1), "std": 0.01} for i in range(20)],
        "n_train": 40,
        "n_test": 10,
    }
