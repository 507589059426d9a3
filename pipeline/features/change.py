"""The change of an estimate within a stretch of log: the largest rise between a before and an after.

A loss of effectiveness that starts during a log raises the estimator's gamma-hat from the rig's own
level to that level plus about the fault (``docs/features.md``, *Estimator*). Against the nominal model
a healthy rig's own level is not 0 -- its constants are known only to +-15 % -- but it is the same
before and after the onset, so the *rise* cancels it: the before/after comparison on the same rig that
separates a small gamma (``docs/classifier.md``, *Identifiability*).
"""

from __future__ import annotations

import numpy as np

__all__ = ["STEP_RATE", "MIN_SIDE", "SD_FLOOR", "largest_rise", "weighted_rise"]

#: Rate the estimate is averaged down to before the split search [Hz] (block means; the estimate's own
#: bandwidth is a few Hz).
STEP_RATE = 20.0
#: Shortest stretch on either side of a split [s].
MIN_SIDE = 2.0
#: Smallest standard deviation :func:`weighted_rise` trusts [unit of the estimate] (a filter's belief can
#: shrink without bound on a long clean stretch; 1e-3 of a unit gamma is below anything the data resolve).
SD_FLOOR = 1e-3


def _blocks(size: int, fs: float, min_side: float) -> tuple[int, int, int] | None:
    """``(b, n, m)`` of the split search over ``size`` samples at ``fs`` [Hz]: samples per block (down to
    :data:`STEP_RATE`), whole blocks, and the fewest blocks a side holds (``min_side`` [s]); None where the
    samples do not fill two sides."""
    b = max(1, int(round(fs / STEP_RATE)))
    n = size // b
    m = max(1, int(np.ceil(min_side * fs / b)))
    return None if n < 2 * m else (b, n, m)


def largest_rise(g: np.ndarray, fs: float, min_side: float = MIN_SIDE) -> float:
    """The mean of ``g`` after the most likely upward step minus its mean before [unit of ``g``].

    ``g`` (T,) sampled at ``fs`` [Hz] is averaged in blocks down to :data:`STEP_RATE`; for each split ``k``
    with at least ``min_side`` seconds on both sides, ``d_k = mean(g[k:]) - mean(g[:k])``; the split kept
    maximises ``d_k sqrt(k (n - k) / n)`` -- the likelihood ratio of one step in the mean of white noise of
    any fixed SD (the GLR/CUSUM change statistic), so a short excursion at either end does not win by its
    size alone. Returns ``d_k`` there (negative where ``g`` only falls); NaN where ``g`` is shorter than
    two sides.
    """
    g = np.asarray(g, dtype=float)
    blocks = _blocks(g.size, fs, min_side)
    if blocks is None:
        return float("nan")
    b, n, m = blocks
    x = g[: n * b].reshape(n, b).mean(1)
    c = np.concatenate(([0.0], np.cumsum(x)))
    k = np.arange(m, n - m + 1)
    d = (c[n] - c[k]) / (n - k) - c[k] / k
    return float(d[int(np.argmax(d * np.sqrt(k * (n - k) / n)))])


def weighted_rise(g: np.ndarray, sd: np.ndarray, fs: float, min_side: float = MIN_SIDE) -> float:
    """The largest upward step of ``g`` in units of its own standard deviation ``sd`` (the GLR statistic).

    Each sample weighs ``w = 1 / max(sd, SD_FLOOR)^2`` (``sd``: the estimator's reported SD of ``g``,
    same shape); blocks as in :func:`largest_rise` hold the weighted mean of ``g`` and the sum of ``w``.
    For each split ``k``, ``d_k`` is the difference of the weighted means after and before, and the
    statistic ``d_k sqrt(W_a W_b / (W_a + W_b))`` (``W``: the sides' weights) is the likelihood ratio of
    one step in the mean of independent samples of known variances: a rise where the estimator was sure
    counts, one made of samples it did not believe (an axis held, no thrust to judge) does not.
    Returns the largest statistic (dimensionless; negative where ``g`` only falls), NaN where ``g`` is
    shorter than two sides or carries no weight.

    The estimate is a filtered one, so its samples are not independent: the statistic ranks stretches by
    how much the filter's own belief supports a rise, it is not a calibrated z-score.
    """
    g = np.asarray(g, dtype=float)
    w = 1.0 / np.maximum(np.asarray(sd, dtype=float), SD_FLOOR) ** 2
    if w.shape != g.shape:
        raise ValueError(f"sd must have the shape of g {g.shape}; got {w.shape}")
    w = np.where(np.isfinite(w) & np.isfinite(g), w, 0.0)
    gw = np.where(w > 0, g, 0.0) * w
    blocks = _blocks(g.size, fs, min_side)
    if blocks is None:
        return float("nan")
    b, n, m = blocks
    W = np.concatenate(([0.0], np.cumsum(w[: n * b].reshape(n, b).sum(1))))
    S = np.concatenate(([0.0], np.cumsum(gw[: n * b].reshape(n, b).sum(1))))
    k = np.arange(m, n - m + 1)
    wb, wa = W[k], W[n] - W[k]
    ok = (wb > 0) & (wa > 0)
    if not ok.any():
        return float("nan")
    wb, wa, sb, sa = wb[ok], wa[ok], S[k][ok], S[n] - S[k][ok]
    d = sa / wa - sb / wb
    return float(np.max(d * np.sqrt(wa * wb / (wa + wb))))
