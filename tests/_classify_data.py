"""A synthetic labelled feature table for the classifier tests: the features carry the labels in the
physical direction (a broken blade lowers that rotor's thrust ratio and raises its gamma-hat)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.classify import TreeSettings
from pipeline.classify.schema import COLUMNS, LOCATIONS
from pipeline.features.table import FEATURE_VERSION

FAST = TreeSettings(n_estimators=20, max_leaf_nodes=16, folds=3)
TINY = TreeSettings(n_estimators=5, max_leaf_nodes=8, folds=2)


def synthetic_table(n_runs: int = 80, seed: int = 0) -> pd.DataFrame:
    """A windowed labelled table: per run a whole-log row and two window rows."""
    rng = np.random.default_rng(seed)
    rows, index = [], []
    for r in range(n_runs):
        loc = LOCATIONS[r % 4]
        faulty = (loc in ("motor0", "both"), loc in ("motor1", "both"))
        blades = [int(rng.integers(1, 9)) if f else 0 for f in faulty]
        gamma = [b / 8 * 0.9 if f else 0.0 for b, f in zip(blades, faulty)]
        for seg in ("all", "w0", "w1"):
            row = {c: rng.normal(0.0, 0.05) for c in COLUMNS}
            for m in range(2):
                row[f"gamma{m}_median"] = gamma[m] + rng.normal(0, 0.02)
                row[f"gamma{m}_p90"] = gamma[m] + 0.05 + rng.normal(0, 0.02)
                row[f"balance_v_thrust{m}"] = 1.0 - gamma[m] + rng.normal(0, 0.02)
                row[f"balance_w_thrust{m}"] = 1.0 - gamma[m] + rng.normal(0, 0.02)
                row[f"rotor{m}_imbalance_blade"] = float(rng.integers(0, 8)) if blades[m] == 1 else np.nan
            row.update(
                label_location=loc,
                label_kind="propeller" if any(faulty) else "none",
                label_blades0=blades[0],
                label_blades1=blades[1],
                label_gamma0=gamma[0],
                label_gamma1=gamma[1],
                label_blade_index0=-1,
                label_blade_index1=-1,
                label_sensor="",
            )
            rows.append(row)
            index.append((f"run{r:03d}", seg))
    df = pd.DataFrame(rows, index=pd.MultiIndex.from_tuples(index, names=["run", "segment"]))
    df.attrs = {"feature_version": FEATURE_VERSION, "window": 10.0}
    return df
