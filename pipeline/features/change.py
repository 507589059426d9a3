"""The change of an estimate within a stretch of log: the largest rise between a before and an after.

A loss of effectiveness that starts during a log raises the estimator's gamma-hat from the rig's own
level to that level plus about the fault (``docs/features.md``, *Estimator*). Against the nominal model
a healthy rig's own level is not 0 -- its constants are known only to +-15 % -- but it is the same
before and after the onset, so the *rise* cancels it: the before/after comparison on the same rig that
separates a small gamma (``docs/classifier.md``, *Identifiability*).
"""

from __future__ import annotations

import numpy as np

__all__ = ["STEP_RATE", "MIN_SIDE", "largest_rise"]

#: Rate the estimate is averaged down to before the split search [Hz] (block means; the estimate's own
#: bandwidth is a few Hz).
STEP_RATE = 20.0
#: Shortest stretch on either side of a split [s].
MIN_SIDE = 2.0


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
    b = max(1, int(round(fs / STEP_RATE)))
    n = g.size // b
    if n == 0:
        return float("nan")
    x = g[: n * b].reshape(n, b).mean(1)
    m = max(1, int(np.ceil(min_side * fs / b)))
    if n < 2 * m:
        return float("nan")
    c = np.concatenate(([0.0], np.cumsum(x)))
    k = np.arange(m, n - m + 1)
    d = (c[n] - c[k]) / (n - k) - c[k] / k
    return float(d[int(np.argmax(d * np.sqrt(k * (n - k) / n)))])
