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
        "healthy": {
            "runs": 213,
            "called_faulty": 1,
            "held_out": {"runs": 13, "called_faulty": 1},
            "check": {"runs": 200, "called_faulty": 0, "called_unknown": 4},
        },
    }


def detection_rows(gamma: float, *, detected=(True, False), time=(31.0, None), onset: float = 30.0) -> dict:
    """One diagnosed run as :func:`pipeline.detection_table.diagnose_runs` gives it."""
    return {
        "controller": "pd",
        "reference": "square",
        "gamma": [gamma, 0.0],
        "onset": onset if gamma else 0.0,
        "duration": 60.0,
        "verdict": "fault" if any(detected) else "healthy",
        "reason": "why",
        "detected": list(detected),
        "time": list(time),
        "gamma_max": [gamma + 0.02, 0.03],
        "final": [gamma + 0.01, 0.0],
    }


def detection_doc(real_name: str = "DataPD.mat") -> dict:
    """A detection table (``aero2 detection-table``'s JSON) from made-up rows: 0.5 and 0.7 detected, 0.1 not."""
    from pipeline.detection_table import FORMAT, GAMMAS, summarise

    healthy = [detection_rows(0.0, detected=(False, False), time=(None, None)) for _ in range(6)]
    faulty = [
        detection_rows(g) if g >= 0.5 else detection_rows(g, detected=(False, False), time=(None, None)) for g in GAMMAS
    ]
    real = [
        {
            "name": real_name,
            "hours": 0.016,
            "verdict": "healthy",
            "reason": "<i>fine</i>",
            "detected": [False, False],
            "gamma_max": [0.1, None],
        }
    ]
    doc = summarise(healthy, faulty, real)
    return {"format": FORMAT, "settings": {"healthy": 6, "faulty": 4, "seed": 7, "duration": 60.0}, **doc}
