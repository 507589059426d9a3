"""Which feature code a model was built with: the feature rows of two fixed simulated runs.

A model is only as good as the features it is fed; if the feature code changes (a filter, the
estimator, a fit) while the feature *names* stay the same, an old model would read numbers of a
different meaning without notice. :func:`feature_fingerprint` computes the whole-log feature rows
of two fixed designed runs (:data:`FINGERPRINT_RUNS`); :func:`~pipeline.classify.train_model`
records them in the model, and :func:`fingerprint_matches` tells whether the current code still
computes the same numbers (the suite checks the shipped model with it).
"""

from __future__ import annotations

import numpy as np

__all__ = ["FINGERPRINT_RUNS", "feature_fingerprint", "fingerprint_matches"]

#: ``(runs, seed, duration [s])`` of the fingerprint's training design.
FINGERPRINT_RUNS = (2, 20261216, 12.0)


def feature_fingerprint(model: str = "hardware") -> list[list[float | None]]:
    """Whole-log classifier feature rows (runs x :data:`~pipeline.classify.schema.COLUMNS`, NaN as None)
    of :data:`FINGERPRINT_RUNS`, simulated on plant ``model`` with nominal parameters."""
    from ..simulation import design_runs
    from .dataset import simulate_table

    n, seed, duration = FINGERPRINT_RUNS
    table = simulate_table(design_runs("train", n, seed, duration), window=None, model=model, workers=1)
    from .schema import COLUMNS

    X = table[list(COLUMNS)].to_numpy(dtype=float)
    return [[None if not np.isfinite(v) else float(v) for v in row] for row in X]


def fingerprint_matches(recorded, current=None, rtol: float = 1e-6) -> bool:
    """Whether ``recorded`` (from a model's info) equals ``current`` (default: computed now) within ``rtol``."""
    if recorded is None:
        return False
    current = feature_fingerprint() if current is None else current
    a = np.array(recorded, dtype=float)
    b = np.array(current, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=rtol, atol=1e-12, equal_nan=True))
