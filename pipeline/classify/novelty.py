"""Is a log like anything the model was trained on? :class:`NoveltyCheck`.

Boosted trees extrapolate flat: a log from another rig, a changed body or a sensor wired
backwards lands in some leaf and gets a confident label. Before a label is given, the log's
features are checked against the training rows in two ways:

* **range**: each feature must lie within the training range widened by half its interquartile
  range on each side (``[q_0.2% - IQR/2, q_99.8% + IQR/2]``), and be a number where every training
  row had one; the reason given is a feature that could not be computed, else the one furthest outside
  its range (in IQRs);
* **joint**: an :class:`~sklearn.ensemble.IsolationForest` on the robust-scaled features scores how
  easily the row is isolated from the training rows; a score below the training rows' 0.2 %
  quantile is novel (features are scaled by median and IQR; a NaN takes the median).

A novel row is answered ``unknown`` (:mod:`pipeline.classify.model`).

**Evidence features** (``evidence`` in :meth:`NoveltyCheck.fit`) are exempt above their range: the
sensor-consistency statistics (:data:`~pipeline.features.segments.CONSISTENCY_NAMES`) are 0 on a healthy
log of any rig by construction (a dead zone of the sensors' own resolution), and grow with a sensor's
disagreement with its redundant partner. A value above anything in training is more of the evidence the
training's sensor faults show, not another rig: it is kept as is for the trees (which extrapolate flat)
and clipped to the training range for the joint check. Below its range (negative) it is still novel.
"""

from __future__ import annotations

import numpy as np
from sklearn.ensemble import IsolationForest

__all__ = ["NoveltyCheck", "RANGE_QUANTILE", "JOINT_QUANTILE"]

#: Quantiles of the training range (each side) and the width added beyond it, in IQRs.
RANGE_QUANTILE, RANGE_MARGIN = 0.002, 0.5
#: Share of training rows the joint check would call novel (its threshold).
JOINT_QUANTILE = 0.002


class NoveltyCheck:
    """Range and joint (isolation forest) checks of feature rows against training rows."""

    def fit(self, X: np.ndarray, names, seed: int = 0, evidence=()) -> NoveltyCheck:
        """Learn the training rows ``X`` (rows x features, NaN allowed) with feature ``names``; ``evidence``: the
        names exempt above their range (see the module's docstring)."""
        X = np.asarray(X, float)
        self.names_ = list(names)
        finite = np.isfinite(X)
        self.always_finite_ = finite.all(0)
        q = lambda p: np.array([np.quantile(c[np.isfinite(c)], p) if np.isfinite(c).any() else np.nan for c in X.T])  # noqa: E731
        lo, hi = q(RANGE_QUANTILE), q(1 - RANGE_QUANTILE)
        q1, q3, med = q(0.25), q(0.75), q(0.5)
        iqr = np.where(q3 - q1 > 0, q3 - q1, np.maximum(np.abs(med), 1e-12))
        self.lo_, self.hi_ = lo - RANGE_MARGIN * iqr, hi + RANGE_MARGIN * iqr
        evidence = set(evidence)
        self.clip_ = np.array([n in evidence for n in self.names_], bool)
        self.center_, self.scale_ = np.nan_to_num(med), iqr
        Z = self._scaled(X)
        self.forest_ = IsolationForest(n_estimators=60, max_samples=min(128, len(Z)), random_state=seed).fit(Z)
        self.threshold_ = float(np.quantile(self.forest_.score_samples(Z), JOINT_QUANTILE))
        return self

    def _scaled(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, float)
        X = np.where(self.clip_ & (X > self.hi_), self.hi_, X)  # evidence features: at most their training range
        Z = (X - self.center_) / self.scale_
        return np.where(np.isfinite(Z), Z, 0.0)

    def scores(self, X: np.ndarray) -> np.ndarray:
        """Isolation scores (higher: more like training) of rows ``X``."""
        return self.forest_.score_samples(self._scaled(X))

    def check(self, X: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """Per row of ``X``: novel or not, and why (``""`` when not)."""
        X = np.asarray(X, float)
        novel = np.zeros(len(X), bool)
        why = [""] * len(X)
        s = self.scores(X) if len(X) else np.zeros(0)
        for r, x in enumerate(X):
            lost = [j for j, v in enumerate(x) if not np.isfinite(v) and self.always_finite_[j]]
            if lost:
                novel[r] = True
                why[r] = f"{self.names_[lost[0]]} could not be computed, which never happened in training"
                continue
            with np.errstate(invalid="ignore"):
                above = np.where(self.clip_, -np.inf, x - self.hi_)
                excess = np.nan_to_num(np.maximum(self.lo_ - x, above) / self.scale_, nan=-np.inf)
            j = int(np.argmax(excess)) if excess.size else 0
            if excess.size and excess[j] > 0:  # the feature furthest outside its range, in IQRs, is the reason
                side = "below" if x[j] < self.lo_[j] else "above"
                novel[r] = True
                span = f"({self.lo_[j]:.4g} .. {self.hi_[j]:.4g})"
                why[r] = f"{self.names_[j]} = {x[j]:.4g} is {side} anything in training {span}"
            if not novel[r] and s[r] < self.threshold_:
                novel[r] = True
                why[r] = (
                    "the features together are unlike any training log "
                    f"(isolation score {s[r]:.3f} < {self.threshold_:.3f})"
                )
        return novel, why

    def to_state(self) -> dict:
        """Plain numpy/scikit-learn state (for the model file)."""
        return {
            "names": list(self.names_),
            "always_finite": self.always_finite_,
            "lo": self.lo_,
            "hi": self.hi_,
            "clip": self.clip_,
            "center": self.center_,
            "scale": self.scale_,
            "forest": self.forest_,
            "threshold": self.threshold_,
        }

    @classmethod
    def from_state(cls, d: dict) -> NoveltyCheck:
        self = cls()
        self.names_, self.always_finite_ = list(d["names"]), np.asarray(d["always_finite"], bool)
        self.lo_, self.hi_ = np.asarray(d["lo"], float), np.asarray(d["hi"], float)
        self.clip_ = np.asarray(d.get("clip", np.zeros(len(self.names_), bool)), bool)
        self.center_, self.scale_ = np.asarray(d["center"], float), np.asarray(d["scale"], float)
        self.forest_, self.threshold_ = d["forest"], float(d["threshold"])
        return self
