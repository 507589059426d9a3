"""The models of one signal set: location, kind, blade count and gamma per motor, and the novelty check.

:class:`SetModel` trains, on the rows of a feature table, the scikit-learn estimators that
answer each question for one signal set (:data:`~pipeline.classify.schema.SIGNAL_SETS`):

* ``location`` and ``kind``: random forests (:class:`~sklearn.ensemble.RandomForestClassifier`,
  NaN-aware: a stretch that does not excite a fit leaves its feature NaN; classes weighted to
  balance) whose probabilities are calibrated by isotonic regression (one per class, renormalised)
  on out-of-fold predictions of grouped cross-validation -- no run's rows on both sides
  (:class:`CalibratedTrees`);
* ``severity_propeller``, ``severity_actuator``: per fault kind, one multi-output forest regression of
  the broken-blade count per motor (a count is ordered: one blade off is a smaller error than seven;
  divided by 8 so that it weighs as gamma in the split criterion) and the effective loss of
  effectiveness gamma per motor, clipped to [0, 1], trained on that kind's rows only (the rules ask for
  a severity once the kind is decided; a forest of every row shrank a broken motor's count toward the
  healthy rows' 0: blade count exact 0.08 on single-motor breaks);
* ``novelty``: :class:`~pipeline.classify.novelty.NoveltyCheck` on the same features.

Forests rather than boosted trees: a boosted multi-class model holds one tree per class and
iteration (5400 trees for three signal sets: a 52 MB model file that took 4 s to load), a forest
one tree per estimator whatever the classes; leaves are capped (:class:`TreeSettings`) so the
shipped model stays small. Every estimator is plain scikit-learn, so the model file holds nothing
but scikit-learn and numpy types (:mod:`pipeline.classify.modelfile`). Trees train and predict on
one thread: on a shared 2-core machine OpenMP's busy-waiting threads made a fit 20x slower.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.ensemble import RandomForestClassifier, RandomForestRegressor
from sklearn.isotonic import IsotonicRegression
from sklearn.model_selection import StratifiedGroupKFold

from ..features.segments import CONSISTENCY_NAMES
from .novelty import NoveltyCheck
from .schema import DERIVED, feature_matrix

__all__ = [
    "SEVERITY_KINDS",
    "HEADS",
    "TreeSettings",
    "CalibratedTrees",
    "SetModel",
    "targets_for_set",
    "expand_classes",
    "one_thread",
]

#: What each set's model predicts.
HEADS = ("location", "kind", "blades0", "blades1", "gamma0", "gamma1")
#: Fault kinds with a severity regression of their own, trained on that kind's rows only (a forest trained on
#: every row shrinks a broken motor's count toward the healthy rows' 0); ``severity`` (every row) stays the
#: fallback for a kind training had too few rows of.
SEVERITY_KINDS = ("propeller", "actuator")
#: The severity regression's outputs and the scale each is divided by in training.
_SEVERITY = ("blades0", "blades1", "gamma0", "gamma1")
_SCALE = {"blades0": 8.0, "blades1": 8.0, "gamma0": 1.0, "gamma1": 1.0}


def one_thread():
    """Context manager: OpenMP (the trees) and BLAS on one thread."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


class TreeSettings:
    """Settings of the tree ensembles (plain attributes; the defaults are the shipped model's).

    Attributes
    ----------
    n_estimators : int
        Trees per forest.
    max_leaf_nodes : int
        Leaves per tree: bounds the model's size (the file holds every node).
    min_samples_leaf : int
    folds : int
        Grouped cross-validation folds of the probability calibration.
    seed : int
    max_features : float or str
        Share of the features each split of a classifier forest draws from (0.5: grouped 3-fold
        cross-validated location accuracy 0.862 vs 0.840 with ``"sqrt"``, 400 designed runs, ``full`` set).
    """

    def __init__(self, n_estimators=80, max_leaf_nodes=48, min_samples_leaf=2, folds=3, seed=0, max_features=0.5):
        self.n_estimators, self.max_leaf_nodes = int(n_estimators), int(max_leaf_nodes)
        self.min_samples_leaf, self.folds, self.seed = int(min_samples_leaf), int(folds), int(seed)
        self.max_features = max_features if isinstance(max_features, str) else float(max_features)

    def to_dict(self) -> dict:
        return dict(vars(self))

    def tree_kw(self) -> dict:
        return dict(
            n_estimators=self.n_estimators,
            max_leaf_nodes=self.max_leaf_nodes,
            min_samples_leaf=self.min_samples_leaf,
            random_state=self.seed,
            n_jobs=1,
        )

    def classifier(self) -> RandomForestClassifier:
        """A fresh (unfitted) forest classifier (classes weighted to balance)."""
        return RandomForestClassifier(class_weight="balanced", max_features=self.max_features, **self.tree_kw())

    def regressor(self) -> RandomForestRegressor:
        """A fresh multi-output forest regressor."""
        return RandomForestRegressor(max_features=0.5, **self.tree_kw())


class CalibratedTrees:
    """Forest classifier with isotonic calibration fitted on grouped out-of-fold probabilities.

    ``fit`` trains ``folds`` forests on the other folds' runs to predict each fold (folds of whole runs,
    shuffled and stratified by class: a plain :class:`~sklearn.model_selection.GroupKFold` deals
    equal-sized groups in order, and a set whose classes cycle with the run index -- ``--scenario
    random`` -- then put every healthy run in one fold, measured 0.14 out-of-fold accuracy), fits one
    :class:`~sklearn.isotonic.IsotonicRegression` per class on those out-of-fold probabilities, then
    trains the final forest on every row. ``oof_`` keeps the calibrated out-of-fold probabilities
    (rows x classes): an honest estimate of how the model does on runs it has not seen.
    """

    def __init__(self, settings: TreeSettings):
        self.settings = settings

    def fit(self, X: np.ndarray, y: np.ndarray, groups: np.ndarray) -> CalibratedTrees:
        s = self.settings
        self.classes_ = np.unique(y)
        k = self.classes_.size
        self.trees_ = s.classifier().fit(X, y) if k > 1 else None
        n_groups = np.unique(groups).size
        self.isotonic_ = []
        if k < 2 or n_groups < s.folds:
            self.oof_ = None
            return self
        raw = np.zeros((len(y), k))
        folds = StratifiedGroupKFold(n_splits=s.folds, shuffle=True, random_state=s.seed)
        for tr, te in folds.split(X, y, groups):
            m = s.classifier().fit(X[tr], y[tr])
            pos = np.searchsorted(self.classes_, m.classes_)
            raw[np.ix_(te, pos)] = m.predict_proba(X[te])
        for j, c in enumerate(self.classes_):
            self.isotonic_.append(IsotonicRegression(out_of_bounds="clip", y_min=0.0, y_max=1.0).fit(raw[:, j], y == c))
        self.oof_ = self._calibrate(raw)
        return self

    def _calibrate(self, raw: np.ndarray) -> np.ndarray:
        if not self.isotonic_:
            return raw
        p = np.stack([iso.predict(raw[:, j]) for j, iso in enumerate(self.isotonic_)], 1)
        total = p.sum(1, keepdims=True)
        return np.where(total > 0, p / np.where(total > 0, total, 1.0), 1.0 / p.shape[1])

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Calibrated probabilities (rows x :attr:`classes_`)."""
        if self.trees_ is None:  # one class in training: all the probability on it
            return np.ones((len(X), 1))
        return self._calibrate(self.trees_.predict_proba(X))

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.classes_[np.argmax(self.predict_proba(X), 1)]

    def to_state(self) -> dict:
        return {"classes": self.classes_, "trees": self.trees_, "isotonic": list(self.isotonic_)}

    @classmethod
    def from_state(cls, d: dict, settings: TreeSettings) -> CalibratedTrees:
        self = cls(settings)
        self.classes_, self.trees_, self.isotonic_ = np.asarray(d["classes"]), d["trees"], list(d["isotonic"])
        self.oof_ = None
        return self


def targets_for_set(table: pd.DataFrame, set_signals) -> dict[str, np.ndarray]:
    """The targets of every head for a set whose logs carry ``set_signals``.

    A sensor fault on a signal the set does not carry cannot be seen by its model: for that set the
    row's kind is ``none`` (and its location stays what the motors say).
    """
    kind = table["label_kind"].astype(str).to_numpy().copy()
    sensor = table["label_sensor"].astype(str).to_numpy() if "label_sensor" in table else np.full(len(table), "")
    have = set(set_signals)
    unseen = (kind == "sensor") & np.array([bool(s) and not set(s.split(",")) & have for s in sensor], bool)
    kind[unseen] = "none"
    return {
        "location": table["label_location"].astype(str).to_numpy(),
        "kind": kind,
        "blades0": table["label_blades0"].to_numpy(dtype=int),
        "blades1": table["label_blades1"].to_numpy(dtype=int),
        "gamma0": table["label_gamma0"].to_numpy(dtype=float),
        "gamma1": table["label_gamma1"].to_numpy(dtype=float),
    }


class SetModel:
    """The estimators of one signal set (see the module docstring).

    Parameters
    ----------
    features : sequence of str
        The feature columns this set reads.
    settings : TreeSettings
    """

    def __init__(self, features, settings: TreeSettings | None = None):
        self.features = list(features)
        self.settings = settings or TreeSettings()

    def _stored(self) -> list[int]:
        """Positions of the features a feature table stores (not :data:`~pipeline.classify.schema.DERIVED`)."""
        return [j for j, f in enumerate(self.features) if f not in DERIVED]

    def fit(self, table: pd.DataFrame, groups: np.ndarray, set_signals) -> SetModel:
        """Train every head on ``table``'s rows (``groups``: the run of each row, for the folds)."""
        X = feature_matrix(table, self.features)
        y = targets_for_set(table, set_signals)
        self.heads_ = {}
        with one_thread():
            for h in ("location", "kind"):
                self.heads_[h] = CalibratedTrees(self.settings).fit(X, y[h], groups)
            Y = np.stack([y[h].astype(float) / _SCALE[h] for h in _SEVERITY], 1)
            for kind in SEVERITY_KINDS:  # conditional on the kind: what the rules ask once the kind is decided
                rows = y["kind"] == kind
                if rows.sum() >= 2 * self.settings.min_samples_leaf:
                    self.heads_[f"severity_{kind}"] = self.settings.regressor().fit(X[rows], Y[rows])
            if any(f"severity_{k}" not in self.heads_ for k in SEVERITY_KINDS):
                self.heads_["severity"] = self.settings.regressor().fit(X, Y)
        stored = self._stored()  # the derived ones are functions of these: checking them again only adds noise
        self.novelty_ = NoveltyCheck().fit(X[:, stored], [self.features[j] for j in stored], evidence=CONSISTENCY_NAMES)
        return self

    def predict(self, table: pd.DataFrame) -> dict:
        """Per row: class probabilities of ``location`` and ``kind`` (``{head: DataFrame rows x classes}``), the
        blade count (unrounded) and gamma per motor, and the novelty check's findings (``novel``: bool per
        row, ``why``: a reason or '')."""
        X = feature_matrix(table, self.features)
        out = {}
        with one_thread():
            for h in ("location", "kind"):
                est = self.heads_[h]
                out[h] = pd.DataFrame(est.predict_proba(X), index=table.index, columns=list(est.classes_))
            for kind in SEVERITY_KINDS:
                head = self.heads_.get(f"severity_{kind}") or self.heads_["severity"]
                sev = head.predict(X).reshape(len(X), len(_SEVERITY))
                for j, h in enumerate(_SEVERITY):
                    out[f"{h}_{kind}"] = np.clip(sev[:, j], 0.0, 1.0) * _SCALE[h]
        out["novel"], out["why"] = self.novelty_.check(X[:, self._stored()])
        return out

    def to_state(self) -> dict:
        """Plain numpy/scikit-learn state (for the model file)."""
        heads = {h: (e.to_state() if isinstance(e, CalibratedTrees) else e) for h, e in self.heads_.items()}
        return {
            "features": list(self.features),
            "settings": self.settings.to_dict(),
            "heads": heads,
            "novelty": self.novelty_.to_state(),
        }

    @classmethod
    def from_state(cls, d: dict) -> SetModel:
        self = cls(d["features"], TreeSettings(**d["settings"]))
        self.heads_ = {
            h: (CalibratedTrees.from_state(e, self.settings) if isinstance(e, dict) else e)
            for h, e in d["heads"].items()
        }
        self.novelty_ = NoveltyCheck.from_state(d["novelty"])
        return self


def expand_classes(proba: pd.DataFrame, classes) -> pd.DataFrame:
    """``proba`` with a column for each of ``classes`` (0 where the model never saw that class)."""
    return proba.reindex(columns=list(classes), fill_value=0.0)
