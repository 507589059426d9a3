"""The diagnosis model: one :class:`~pipeline.classify.heads.SetModel` per signal set, and the rules that
turn their outputs into one consistent answer per stretch of log.

:class:`DiagnosisModel` is trained on a labelled feature table (the whole-log rows and the
window rows of :func:`pipeline.features.feature_table` with ``window``; a run's rows share its
group in every fold) and answers, per row, a :class:`Verdict`: location, kind, per motor the
broken-blade count, gamma and (for a single broken blade, where rotor angles are logged) its
index, the calibrated probabilities, and ``unknown`` when the novelty check finds the row unlike
anything in training.

Consistency rules (``docs/classifier.md``): the location decides which motors are faulty; a
faulty motor's kind is ``propeller`` or ``actuator`` (the likelier, where the kind head says
``none`` or ``sensor``); a propeller fault has at least one broken blade (the physics' count of
:func:`physics_counts` where it is >= 1, else the severity head's, at least 1), an actuator fault
none; a healthy motor has neither blades nor gamma. The location is
``none`` unless the probability of a fault reaches the fault threshold (by default set from the
grouped cross-validation of training: the 98 % quantile of the healthy training logs'
out-of-fold fault probability, within [0.5, 0.8]; see :meth:`DiagnosisModel._auto_threshold`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd

from ..errors import InputError
from ..features.blade_count import implied_blades
from ..features.table import FEATURE_VERSION, feature_names
from .heads import SEVERITY_KINDS, SetModel, TreeSettings, expand_classes
from .schema import DERIVED, KINDS, LOCATIONS, SET_FEATURES, SET_SIGNALS, SIGNAL_SETS

__all__ = [
    "MotorSeverity",
    "Verdict",
    "DiagnosisModel",
    "run_groups",
    "HEALTHY_QUANTILE",
    "MAX_THRESHOLD",
    "MIN_ACTIVITY",
]

#: Quantile of the healthy training logs' out-of-fold fault probability the automatic threshold sits at.
HEALTHY_QUANTILE = 0.98
#: Largest automatic fault threshold.
MAX_THRESHOLD = 0.8
#: Largest automatic naming threshold (:meth:`DiagnosisModel._name_threshold`).
MAX_NAME_THRESHOLD = 0.95
#: Training rows whose fault acts in less than this share of their stretch (``label_active``: an incipient
#: fault that has barely started by the window's end, an intermittent one off most of it) are left out:
#: labelled faulty, they look healthy, and would teach the model to call healthy-looking rows faulty.
MIN_ACTIVITY = 0.25


@dataclass
class MotorSeverity:
    """How badly one motor is damaged.

    Attributes
    ----------
    blades : int
        Broken blades, 0-8.
    gamma : float
        Effective loss of effectiveness, 0 (healthy) .. 1 (no thrust).
    blade_index : int or None
        For one broken blade where rotor angles are logged: which blade (0-7, counted from the rotor
        encoder's zero, blade ``k`` at ``2 pi k / 8``); else None.
    """

    blades: int = 0
    gamma: float = 0.0
    blade_index: int | None = None


@dataclass
class Verdict:
    """The answer for one stretch of log.

    Attributes
    ----------
    location : str
        ``none``, ``motor0``, ``motor1``, ``both`` or ``unknown`` (the stretch is unlike the training set).
    kind : str
        ``none``, ``propeller``, ``actuator``, ``sensor`` or ``unknown``.
    severity : dict
        ``{"motor0": MotorSeverity, "motor1": MotorSeverity}`` (None where unknown).
    probabilities : dict
        Calibrated probabilities of the ``location`` and ``kind`` heads.
    signal_set : str
        The set whose model judged it (``full``, ``motor``, ``state``).
    novelty : str
        Why it is unknown ('' when it is not).
    guess : dict or None
        Where unknown: what the model would have said (``location``, ``kind``), for information only.
    """

    location: str
    kind: str
    severity: dict | None
    probabilities: dict
    signal_set: str
    novelty: str = ""
    guess: dict | None = None

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.severity is not None:
            d["severity"] = {k: asdict(v) for k, v in self.severity.items()}
        return d


def run_groups(table: pd.DataFrame) -> np.ndarray:
    """The run of each row (the first index level of a windowed table, the index otherwise)."""
    idx = table.index
    return np.asarray(idx.get_level_values(0) if isinstance(idx, pd.MultiIndex) else idx).astype(str)


def _check_table(table: pd.DataFrame, need_labels: bool) -> None:
    version = table.attrs.get("feature_version")
    if version is not None and int(version) != FEATURE_VERSION:
        raise InputError(
            f"the feature table was made by feature version {version}; this aero2 computes version "
            f"{FEATURE_VERSION}: rebuild it (aero2 features ... or aero2 train --scenario ...)"
        )
    missing = [c for c in SET_FEATURES["state"] if c not in table.columns and c not in DERIVED]
    if missing:
        raise InputError(f"the table lacks feature column(s) {', '.join(missing[:4])}: not a feature table of aero2")
    if need_labels:
        lab = [c for c in ("label_location", "label_kind", "label_blades0", "label_gamma0") if c not in table.columns]
        if lab:
            raise InputError(f"the table has no label column(s) {', '.join(lab)}; training needs labels")


@dataclass
class DiagnosisModel:
    """Per-signal-set models and the rules of one consistent answer (see the module docstring).

    Parameters
    ----------
    sets : tuple of str
        Signal sets to train (default all, :data:`~pipeline.classify.schema.SIGNAL_SETS`).
    settings : TreeSettings, optional
    fault_threshold : float or "auto"
        Probability of a fault (``1 - P(none)``) from which the location is a fault; ``auto``: from
        the healthy training logs' out-of-fold probabilities (:meth:`_auto_threshold`).
    info : dict
        What the model was trained on (filled by :meth:`fit`, extended by the caller).
    """

    sets: tuple = SIGNAL_SETS
    settings: TreeSettings | None = None
    fault_threshold: float | str = "auto"
    info: dict = field(default_factory=dict)

    def fit(self, table: pd.DataFrame) -> DiagnosisModel:
        """Train every set's models on a labelled feature table (whole-log and window rows)."""
        _check_table(table, need_labels=True)
        if "label_active" in table.columns:
            faint = (table["label_kind"].astype(str) != "none") & (table["label_active"].astype(float) < MIN_ACTIVITY)
            table = table[~faint.to_numpy()]
        bad = [s for s in self.sets if s not in SIGNAL_SETS]
        if bad:
            raise InputError(f"signal sets must be among {', '.join(SIGNAL_SETS)}; got {bad}")
        groups = run_groups(table)
        if np.unique(groups).size < 2:
            raise InputError("training needs at least two labelled runs")
        settings = self.settings or TreeSettings()
        self.info = {**self.info, "window": float(table.attrs.get("window") or self.info.get("window", 10.0))}
        self.models_ = {s: SetModel(SET_FEATURES[s], settings).fit(table, groups, SET_SIGNALS[s]) for s in self.sets}
        auto = isinstance(self.fault_threshold, str)
        self.threshold_ = self._auto_threshold(table) if auto else float(self.fault_threshold)
        whole = _whole_rows(table)
        self.info = {
            **self.info,
            "feature_version": FEATURE_VERSION,
            "feature_names": feature_names(),
            "runs": int(np.unique(groups).size),
            "rows": int(len(table)),
            "locations": {k: int(v) for k, v in whole["label_location"].value_counts().items()},
            "kinds": {k: int(v) for k, v in whole["label_kind"].value_counts().items()},
            "sets": list(self.sets),
            "fault_threshold": self.threshold_,
            "name_threshold": self._name_threshold(table) if auto else self.threshold_,
            "cv": self._cv_scores(table),
        }
        return self

    def _cv_scores(self, table) -> dict:
        """Grouped cross-validation of the location head per set, on the whole-log rows: accuracy and
        macro-F1 of the out-of-fold probabilities' argmax (no run's rows on both sides of a fold)."""
        from sklearn.metrics import f1_score

        whole = np.asarray(_is_whole(table))
        y = table["label_location"].astype(str).to_numpy()[whole]
        out = {}
        for name, m in self.models_.items():
            head = m.heads_["location"]
            if head.oof_ is None:
                continue
            pred = head.classes_[np.argmax(head.oof_[whole], 1)]
            out[name] = {
                "location_accuracy": float(np.mean(pred == y)),
                "location_macro_f1": float(f1_score(y, pred, labels=list(LOCATIONS), average="macro", zero_division=0)),
                "folds": int(self.settings.folds if self.settings else TreeSettings().folds),
            }
        return out

    def _healthy_oof(self, table) -> list[np.ndarray]:
        """Per set, the healthy whole-log training rows' out-of-fold fault probabilities ``1 - P(none)``."""
        whole = np.asarray(_is_whole(table))
        healthy = whole & (table["label_location"].astype(str).to_numpy() == "none")
        out = []
        for m in self.models_.values():
            head = m.heads_["location"]
            if head.oof_ is None or not healthy.any() or "none" not in head.classes_:
                continue
            out.append(1.0 - head.oof_[healthy, list(head.classes_).index("none")])
        return out

    def _name_threshold(self, table) -> float:
        """The fault probability from which a motor is *named*: above every healthy whole-log training row's
        out-of-fold fault probability (no healthy training log, judged by a model that never saw it, would be
        called faulty), within [fault threshold, :data:`MAX_NAME_THRESHOLD`]. Between the fault threshold and
        this one the answer is ``unknown`` (a fault is likely, but healthy logs reached such odds too)."""
        worst = max((float(p.max()) for p in self._healthy_oof(table) if p.size), default=0.0)
        return float(min(MAX_NAME_THRESHOLD, max(self.threshold_, worst + 1e-3)))

    def _auto_threshold(self, table) -> float:
        """The fault threshold from the healthy whole-log rows' out-of-fold fault probabilities.

        The :data:`HEALTHY_QUANTILE` quantile of ``1 - P(none)`` over the healthy whole-log training
        rows, judged by models that never saw their run (the location heads' calibrated out-of-fold
        probabilities: no extra fit), clipped to [0.5, :data:`MAX_THRESHOLD`]: at most about 2 % of
        healthy training logs would be called faulty, and no fault needs more than 0.8 to be named."""
        worst = max((float(np.quantile(p, HEALTHY_QUANTILE)) for p in self._healthy_oof(table) if p.size), default=0.0)
        return float(min(MAX_THRESHOLD, max(0.5, worst + 1e-3)))

    # ---- prediction ----------------------------------------------------
    def _models(self) -> dict:
        if not hasattr(self, "models_"):
            raise InputError("the model is not trained")
        return self.models_

    def predict_frame(self, table: pd.DataFrame, signal_set: str) -> list[Verdict]:
        """One :class:`Verdict` per row of ``table``, judged by ``signal_set``'s model."""
        models = self._models()
        if signal_set not in models:
            raise InputError(f"the model has no {signal_set!r} set (it has {', '.join(models)})")
        _check_table(table, need_labels=False)
        m = models[signal_set]
        raw = m.predict(table)
        loc = expand_classes(raw["location"], LOCATIONS)
        kind = expand_classes(raw["kind"], KINDS)
        counts = physics_counts(table, signal_set)
        out = []
        for r in range(len(table)):
            probs = {
                "location": {c: float(loc.iat[r, j]) for j, c in enumerate(LOCATIONS)},
                "kind": {c: float(kind.iat[r, j]) for j, c in enumerate(KINDS)},
            }
            sev = {
                k: [[float(raw[f"{h}{m}_{k}"][r]) for m in range(2)] for h in ("blades", "gamma")]
                for k in SEVERITY_KINDS
            }
            idx = [table[f"rotor{k}_imbalance_blade"].iat[r] if signal_set == "full" else np.nan for k in range(2)]
            v = self._decide(probs, sev, idx, signal_set, counts[r])
            p_fault = 1.0 - probs["location"]["none"]
            name_at = float(self.info.get("name_threshold", self.threshold_))
            if v.location != "none" and p_fault < name_at and not raw["novel"][r]:
                why = f"uncertain: P(fault) {p_fault:.2f} is below {name_at:.2f}, which healthy training logs reached"
                v = Verdict(
                    "unknown", "unknown", None, probs, signal_set, why, {"location": v.location, "kind": v.kind}
                )
            if raw["novel"][r]:
                v = Verdict(
                    "unknown",
                    "unknown",
                    None,
                    probs,
                    signal_set,
                    raw["why"][r],
                    {"location": v.location, "kind": v.kind},
                )
            out.append(v)
        return out

    def _decide(self, probs: dict, severity: dict, blade_idx, signal_set: str, counts=(np.nan, np.nan)) -> Verdict:
        """The consistency rules of the module docstring (``severity``: kind -> (blade counts, gammas) per motor,
        from that kind's severity head; ``counts``: the physics' blade count per motor, :func:`physics_counts`)."""
        p_loc = probs["location"]
        if 1.0 - p_loc["none"] < self.threshold_:
            location = "none"
        else:
            location = max(("motor0", "motor1", "both"), key=p_loc.get)
        faulty = (location in ("motor0", "both"), location in ("motor1", "both"))
        pk = probs["kind"]
        if any(faulty):
            kind = max(("propeller", "actuator"), key=pk.get)
        else:
            kind = max(("none", "sensor"), key=pk.get)
        blade_count, gamma = severity[kind] if kind in severity else severity["actuator"]
        sev = {}
        for m in range(2):
            if not faulty[m]:
                sev[f"motor{m}"] = MotorSeverity()
                continue
            blades = int(np.clip(np.rint(blade_count[m]), 1, 8)) if kind == "propeller" else 0
            if blades and np.isfinite(counts[m]) and counts[m] >= 1:  # the physics counts where it sees a break
                blades = int(counts[m])
            index = None
            if blades == 1 and np.isfinite(blade_idx[m]) and blade_idx[m] >= 0:
                index = int(blade_idx[m])
            sev[f"motor{m}"] = MotorSeverity(blades, float(gamma[m]), index)
        return Verdict(location, kind, sev, probs, signal_set)


def physics_counts(table: pd.DataFrame, signal_set: str) -> np.ndarray:
    """Broken blades per motor (rows, 2) implied by the drags (and, for ``full``, the imbalances) of each row
    (:func:`pipeline.features.blade_count.implied_blades`; ``docs/classifier.md``, *Blade index and blade
    count*); NaN for ``state`` or where the drag is missing. A propeller fault's count is this where it is at
    least 1. Not a forest input: as one it raised the held-out location accuracy 0.762 -> 0.810 but named 2 of
    the 200 healthy check runs, whose healthy drag fits differ by 22-26 % between the motors (a 2-blade spread
    break to the drag)."""
    if signal_set not in ("full", "motor") or not {"motor0_drag", "motor1_drag"} <= set(table.columns):
        return np.full((len(table), 2), np.nan)
    drag = table[["motor0_drag", "motor1_drag"]].to_numpy(dtype=float)
    imb = np.full(drag.shape, np.nan)
    if signal_set == "full" and {"rotor0_imbalance", "rotor1_imbalance"} <= set(table.columns):
        imb = table[["rotor0_imbalance", "rotor1_imbalance"]].to_numpy(dtype=float)
    return implied_blades(drag, imb)


def _is_whole(table: pd.DataFrame) -> pd.Series:
    idx = table.index
    if isinstance(idx, pd.MultiIndex) and "segment" in idx.names:
        return pd.Series(idx.get_level_values("segment") == "all", index=idx)
    return pd.Series(True, index=idx)


def _whole_rows(table: pd.DataFrame) -> pd.DataFrame:
    return table[_is_whole(table).to_numpy()]


__all__ += ["whole_rows"]
whole_rows = _whole_rows
