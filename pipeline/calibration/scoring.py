"""The models scored side by side on held-out data, and their pooled fit figures.

Every calibration and validation puts the calibrated hardware plant next to the
paper's published A, B, Table 1's A, B and the hardware plant with its prior
constants (:data:`MODELS`); fits are those of
:func:`aero2sim.identification.score` (percent, per horizon and axis).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from aero2sim import identification as ident
from aero2sim.params import HardwareParams

__all__ = ["MODELS", "HeldOutScores", "models_for", "score_models", "pool_scores", "fit_keys"]

#: Models scored side by side: the paper's published A, B; Table 1's; the hardware
#: plant with its prior (manual + Table 1) constants; the calibrated hardware plant.
MODELS = ("paper", "table1", "prior", "calibrated")


class HeldOutScores(NamedTuple):
    """Scores of every model on the held-out parts (:func:`score_models`)."""

    pooled: dict  #: model -> Score over all logs
    per_log: dict  #: log -> model -> Score


def models_for(cal_params: HardwareParams, prior: HardwareParams, offset: float, onset, n_sub: int) -> dict:
    """The :data:`MODELS` for one log: ``offset`` [rad] and ``onset`` [s] (or None) are the log's."""
    return {
        "paper": ident.model_by_name("paper"),
        "table1": ident.model_by_name("table1"),
        "prior": ident.HardwareModel(prior, 0.0, n_sub, "prior", onset=onset),
        "calibrated": ident.HardwareModel(cal_params, offset, n_sub, "calibrated", onset=onset),
    }


def score_models(
    res: ident.CalibrationResult, prior: HardwareParams, logs: list, test: dict, n_sub: int, step: float
) -> HeldOutScores:
    """Score every model on the held-out segment ``test[name]`` of each log in ``logs`` (PreparedLog).

    ``n_sub``: plant substeps; ``step`` [s]: spacing of the prediction start times.
    One log: the pooled scores are that log's; several: :func:`pool_scores`.
    """
    per_log = {}
    pooled = {}
    for lg in logs:
        if lg.name not in test:
            continue
        seg = test[lg.name]
        onset = res.onsets.get(lg.name)
        models = models_for(res.params, prior, res.offset(lg.name), onset, n_sub)
        per_log[lg.name] = {k: ident.score(m, [seg], start_step=step) for k, m in models.items()}
    if len(per_log) == 1:
        pooled = dict(next(iter(per_log.values())))
    else:
        for k in MODELS:
            pooled[k] = pool_scores([per_log[n][k] for n in per_log], k)
    return HeldOutScores(pooled, per_log)


def pool_scores(scores: list, name: str) -> ident.Score:
    """Pooled fit over several logs: the mean of the per-log fits (recomputing it from the predictions
    would be costly), rounded to 0.001 %; None where no log moved that signal."""
    fits = {}
    for hk in scores[0].fits:
        fits[hk] = {}
        for ax in ("pitch", "yaw"):
            vals = [s.fits[hk][ax] for s in scores if s.fits[hk][ax] is not None]
            fits[hk][ax] = round(float(np.mean(vals)), 3) if vals else None
    return ident.Score(model=name, fits=fits, horizons=scores[0].horizons, n_starts=sum(s.n_starts for s in scores))


def fit_keys(score: ident.Score) -> dict:
    """``{"fit_<horizon>": {"pitch": %, "yaw": %}}`` of a score."""
    return {f"fit_{k}": v for k, v in score.fits.items()}
