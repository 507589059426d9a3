"""Held-out evaluation of a :class:`~pipeline.classify.model.DiagnosisModel`: :func:`evaluate` -> :class:`Evaluation`.

Scored on the whole-log rows of a labelled feature table the model never saw, per signal set
(every set's model judges every run: a simulated run carries every signal, so the ``state``
numbers are those of the same runs logged as a plain Quanser log). What the issue's targets are
stated on: breaks of at least a quarter of a blade's span or gamma >= 0.05 (the held-out design
draws no smaller ones). ``unknown`` answers count as wrong in the accuracies and are counted apart.

:meth:`Evaluation.metrics` is the JSON of ``reports/metrics.json``; :func:`evaluation_figures`
draws the confusion matrices and the feature ranking with matplotlib (for the report).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .heads import targets_for_set
from .model import DiagnosisModel, whole_rows
from .schema import KINDS, LOCATIONS, SET_SIGNALS, feature_matrix

__all__ = ["Evaluation", "SetScores", "evaluate", "false_alarm_counts", "permutation_ranking", "evaluation_figures"]

_LOC_UNKNOWN = list(LOCATIONS) + ["unknown"]
_KIND_UNKNOWN = list(KINDS) + ["unknown"]


@dataclass
class SetScores:
    """Scores of one signal set's model on the held-out runs (see :meth:`as_dict` for the keys)."""

    signal_set: str
    n_runs: int
    location_accuracy: float
    location_macro_f1: float
    kind_accuracy: float
    kind_macro_f1: float
    unknown: int
    healthy_runs: int
    healthy_called_faulty: int
    blades_exact: dict
    blades_within_one: dict
    blades_exact_broken: dict
    blades_mae: dict
    gamma_mae: dict
    gamma_mae_faulty: dict
    blade_index_exact: float | None
    blade_index_within_one: float | None
    blade_index_runs: int
    paper: dict
    location_confusion: pd.DataFrame
    kind_confusion: pd.DataFrame
    predictions: pd.DataFrame = field(repr=False)

    def as_dict(self) -> dict:
        """JSON-ready scores (confusion matrices as nested lists with their labels)."""
        d = {k: v for k, v in vars(self).items() if not isinstance(v, pd.DataFrame)}
        d["location_confusion"] = {
            "labels": _LOC_UNKNOWN,
            "rows_true_cols_predicted": self.location_confusion.values.tolist(),
        }
        d["kind_confusion"] = {"labels": _KIND_UNKNOWN, "rows_true_cols_predicted": self.kind_confusion.values.tolist()}
        return d


@dataclass
class Evaluation:
    """Held-out scores of every signal set, plus the feature ranking of the richest.

    Attributes
    ----------
    sets : dict
        Signal set -> :class:`SetScores`.
    ranking : pandas.DataFrame or None
        Permutation importance of the features for the location (mean and SD of the drop in
        macro-F1 when a feature's column is shuffled), richest set, most important first.
    model_info : dict
        What the model was trained on.
    separable : dict
        Signal set -> :class:`SetScores` on the *separable* held-out runs only (``label_separable``: faults
        the rig's variation leaves distinguishable, ``docs/classifier.md``, *Identifiability*); empty where
        the table has no such column.
    false_alarms : dict
        Signal set -> ``{"runs", "called_faulty", "called_unknown"}`` on the extra healthy runs of the
        false-alarm check (:func:`aero2sim.design.healthy_design`); empty without them.
    """

    sets: dict
    ranking: pd.DataFrame | None
    model_info: dict
    separable: dict = field(default_factory=dict)
    false_alarms: dict = field(default_factory=dict)

    def healthy(self, name: str) -> dict:
        """Healthy runs of set ``name`` and how many were called faulty: the held-out set's, plus the check's."""
        s, extra = self.sets[name], self.false_alarms.get(name, {})
        return {
            "runs": s.healthy_runs + extra.get("runs", 0),
            "called_faulty": s.healthy_called_faulty + extra.get("called_faulty", 0),
            "held_out": {"runs": s.healthy_runs, "called_faulty": s.healthy_called_faulty},
            "check": dict(extra),
        }

    def metrics(self) -> dict:
        """The document of ``reports/metrics.json``.

        Top level: the richest set's scores (``signal_set`` says which) --
        ``location`` and ``kind`` (``accuracy``, ``macro_f1``, ``labels``, ``confusion``: rows true,
        columns predicted), ``blades`` and ``gamma`` per motor, ``ranking``, ``n_train`` (runs),
        ``n_test`` (held-out runs), ``healthy`` (every healthy run scored -- the held-out set's and the
        false-alarm check's -- and how many were called faulty); ``sets``: the headline of every set;
        ``details``: everything.
        """
        sets = {name: _headline(s) for name, s in self.sets.items()}
        for name, h in sets.items():  # every healthy run scored, the false-alarm check's included
            both = self.healthy(name)
            h["healthy_runs"], h["healthy_called_faulty"] = both["runs"], both["called_faulty"]
        first = next(iter(self.sets.values()))
        ranking = (
            []
            if self.ranking is None
            else [
                {"feature": str(f), "importance": float(r["importance"]), "std": float(r["sd"])}
                for f, r in self.ranking.iterrows()
            ]
        )
        return {
            "signal_set": first.signal_set,
            "location": {
                "accuracy": first.location_accuracy,
                "macro_f1": first.location_macro_f1,
                "labels": list(first.location_confusion.columns),
                "confusion": first.location_confusion.values.tolist(),
            },
            "kind": {
                "accuracy": first.kind_accuracy,
                "macro_f1": first.kind_macro_f1,
                "labels": list(first.kind_confusion.columns),
                "confusion": first.kind_confusion.values.tolist(),
            },
            "blades": {
                m: {
                    "exact": first.blades_exact[m],
                    "within_one": first.blades_within_one[m],
                    "mae": first.blades_mae[m],
                    "exact_broken": first.blades_exact_broken[m],
                }
                for m in ("motor0", "motor1")
            },
            "gamma": {
                m: {"mae": first.gamma_mae[m], "mae_faulty": first.gamma_mae_faulty[m]} for m in ("motor0", "motor1")
            },
            "blade_index": {
                "exact": first.blade_index_exact,
                "within_one": first.blade_index_within_one,
                "runs": first.blade_index_runs,
            },
            "healthy": self.healthy(first.signal_set),
            "unknown": first.unknown,
            "paper": first.paper,
            "ranking": ranking,
            "n_train": int(self.model_info.get("runs", 0)),
            "n_test": int(first.n_runs),
            "sets": sets,
            "separable": {name: _headline(s) for name, s in self.separable.items()},
            "details": {name: s.as_dict() for name, s in self.sets.items()},
            "model": self.model_info,
        }


def _headline(s: SetScores) -> dict:
    """The flat headline scores of one set."""
    return {
        "location_accuracy": s.location_accuracy,
        "location_macro_f1": s.location_macro_f1,
        "kind_accuracy": s.kind_accuracy,
        "blades_exact_motor0": s.blades_exact.get("motor0"),
        "blades_exact_motor1": s.blades_exact.get("motor1"),
        "blades_within_one_motor0": s.blades_within_one.get("motor0"),
        "blades_within_one_motor1": s.blades_within_one.get("motor1"),
        "gamma_mae_motor0": s.gamma_mae.get("motor0"),
        "gamma_mae_motor1": s.gamma_mae.get("motor1"),
        "healthy_called_faulty": s.healthy_called_faulty,
        "healthy_runs": s.healthy_runs,
        "unknown": s.unknown,
        "blade_index_exact": s.blade_index_exact,
        "paper_correct": sum(p["correct"] for p in s.paper.values()),
        "paper_runs": len(s.paper),
    }


def _acc(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.mean(a == b)) if a.size else float("nan")


def _confusion(y, p, labels) -> pd.DataFrame:
    m = pd.crosstab(pd.Categorical(y, labels), pd.Categorical(p, labels), dropna=False)
    return m.reindex(index=labels, columns=labels, fill_value=0)


def _set_scores(model: DiagnosisModel, whole: pd.DataFrame, name: str) -> SetScores:
    from sklearn.metrics import f1_score

    verdicts = model.predict_frame(whole, name)
    y = targets_for_set(whole, SET_SIGNALS[name])
    loc = np.array([v.location for v in verdicts])
    kind = np.array([v.kind for v in verdicts])
    sev = [v.severity for v in verdicts]
    pred_b = np.array([[s[f"motor{m}"].blades if s else -1 for m in range(2)] for s in sev])
    pred_g = np.array([[s[f"motor{m}"].gamma if s else np.nan for m in range(2)] for s in sev])
    pred_i = np.array(
        [
            [(s[f"motor{m}"].blade_index if s and s[f"motor{m}"].blade_index is not None else -1) for m in range(2)]
            for s in sev
        ]
    )
    true_b = np.stack([y["blades0"], y["blades1"]], 1)
    true_g = np.stack([y["gamma0"], y["gamma1"]], 1)
    true_i = whole[["label_blade_index0", "label_blade_index1"]].to_numpy(dtype=int)
    known = loc != "unknown"
    healthy = y["location"] == "none"
    exact, within, exact_broken, mae, mae_f, b_mae = {}, {}, {}, {}, {}, {}
    for m in range(2):
        key = f"motor{m}"
        exact[key] = _acc(true_b[:, m], pred_b[:, m])
        within[key] = float(
            np.mean(np.abs(true_b[:, m] - pred_b[:, m]) <= 1)
            if known.all()
            else np.mean(known & (np.abs(true_b[:, m] - pred_b[:, m]) <= 1))
        )
        broken = true_b[:, m] > 0
        exact_broken[key] = _acc(true_b[broken, m], pred_b[broken, m]) if broken.any() else None
        b_mae[key] = float(np.mean(np.abs(true_b[known, m] - pred_b[known, m]))) if known.any() else None
        err = np.abs(np.where(known, pred_g[:, m], np.nan) - true_g[:, m])
        mae[key] = float(np.nanmean(err)) if np.isfinite(err).any() else None
        faulty = true_g[:, m] > 0
        mae_f[key] = float(np.nanmean(err[faulty])) if np.isfinite(err[faulty]).any() else None
    single = (true_i >= 0) & (true_b == 1)
    if name == "full" and single.any():
        d = (pred_i[single] - true_i[single]) % 8
        bi_exact, bi_one = float(np.mean(d == 0)), float(np.mean((d <= 1) | (d == 7)))
    else:
        bi_exact = bi_one = None
    names = whole.index.get_level_values(0) if isinstance(whole.index, pd.MultiIndex) else whole.index
    paper = {}
    for r, n in enumerate(names):
        if str(n).startswith("paper-"):
            paper[str(n)] = {
                "true": {"location": str(y["location"][r]), "blades": true_b[r].tolist()},
                "predicted": {"location": str(loc[r]), "blades": pred_b[r].tolist()},
                "correct": bool(loc[r] == y["location"][r] and (pred_b[r] == true_b[r]).all()),
            }
    preds = pd.DataFrame(
        {
            "location": loc,
            "kind": kind,
            "blades0": pred_b[:, 0],
            "blades1": pred_b[:, 1],
            "gamma0": pred_g[:, 0],
            "gamma1": pred_g[:, 1],
        },
        index=whole.index,
    )
    return SetScores(
        signal_set=name,
        n_runs=int(len(whole)),
        location_accuracy=_acc(y["location"], loc),
        location_macro_f1=float(f1_score(y["location"], loc, labels=list(LOCATIONS), average="macro", zero_division=0)),
        kind_accuracy=_acc(y["kind"], kind),
        kind_macro_f1=float(f1_score(y["kind"], kind, labels=list(KINDS), average="macro", zero_division=0)),
        unknown=int((~known).sum()),
        healthy_runs=int(healthy.sum()),
        healthy_called_faulty=int((healthy & np.isin(loc, ["motor0", "motor1", "both"])).sum()),
        blades_exact=exact,
        blades_within_one=within,
        blades_exact_broken=exact_broken,
        blades_mae=b_mae,
        gamma_mae=mae,
        gamma_mae_faulty=mae_f,
        blade_index_exact=bi_exact,
        blade_index_within_one=bi_one,
        blade_index_runs=int(single.sum()) if name == "full" else 0,
        paper=paper,
        location_confusion=_confusion(y["location"], loc, _LOC_UNKNOWN),
        kind_confusion=_confusion(y["kind"], kind, _KIND_UNKNOWN),
        predictions=preds,
    )


def permutation_ranking(
    model: DiagnosisModel, whole: pd.DataFrame, signal_set: str, repeats: int = 5, seed: int = 0
) -> pd.DataFrame:
    """Permutation importance of ``signal_set``'s features for the location head (drop in macro-F1).

    Each feature's column is shuffled ``repeats`` times across the held-out runs and the location
    head's macro-F1 re-scored; returns mean and SD of the drop per feature (index ``feature``),
    largest first.
    """
    from sklearn.metrics import f1_score

    head = model.models_[signal_set].heads_["location"]
    feats = list(model.models_[signal_set].features)
    X = feature_matrix(whole, feats)
    y = whole["label_location"].astype(str).to_numpy()
    score = lambda Z: f1_score(y, head.predict(Z), labels=list(LOCATIONS), average="macro", zero_division=0)  # noqa: E731
    base = score(X)
    rng = np.random.default_rng(seed)
    rows = []
    for j, f in enumerate(feats):
        drops = []
        for _ in range(repeats):
            Z = X.copy()
            Z[:, j] = Z[rng.permutation(len(Z)), j]
            drops.append(base - score(Z))
        rows.append((f, float(np.mean(drops)), float(np.std(drops))))
    df = pd.DataFrame(rows, columns=["feature", "importance", "sd"]).set_index("feature")
    return df.sort_values("importance", ascending=False)


def false_alarm_counts(model: DiagnosisModel, healthy: pd.DataFrame, name: str) -> dict:
    """``{"runs", "called_faulty", "called_unknown"}`` of set ``name``'s model on the whole-log rows of
    ``healthy`` (a table of healthy runs only; InputError if one is labelled faulty)."""
    from ..errors import InputError

    whole = whole_rows(healthy)
    y = targets_for_set(whole, SET_SIGNALS[name])
    if (np.asarray(y["location"]) != "none").any():
        raise InputError("the false-alarm table holds faulty runs; build it with 'aero2 train --scenario healthy'")
    loc = np.array([v.location for v in model.predict_frame(whole, name)])
    return {
        "runs": int(len(whole)),
        "called_faulty": int(np.isin(loc, ["motor0", "motor1", "both"]).sum()),
        "called_unknown": int((loc == "unknown").sum()),
    }


def evaluate(
    model: DiagnosisModel,
    table: pd.DataFrame,
    sets=None,
    ranking: bool = True,
    healthy: pd.DataFrame | None = None,
) -> Evaluation:
    """Score ``model`` on the whole-log rows of a labelled feature table, per signal set; ``healthy``: a table
    of extra healthy runs (:func:`aero2sim.design.healthy_design`) scored for false alarms only."""
    whole = whole_rows(table)
    sets = [s for s in (sets or model.models_) if s in model.models_]
    scores = {s: _set_scores(model, whole, s) for s in sets}
    separable = {}
    if "label_separable" in whole.columns:
        sub = whole[whole["label_separable"].astype(bool).to_numpy()]
        separable = {s: _set_scores(model, sub, s) for s in sets} if len(sub) else {}
    rank = permutation_ranking(model, whole, sets[0]) if ranking and sets else None
    alarms = {} if healthy is None else {s: false_alarm_counts(model, healthy, s) for s in sets}
    return Evaluation(scores, rank, dict(model.info), separable, alarms)


def evaluation_figures(ev: Evaluation) -> dict:
    """Matplotlib figures of an evaluation: ``confusion_<set>`` (location and kind) and ``ranking``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {}
    for name, s in ev.sets.items():
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
        for ax, (title, cm) in zip(axes, (("location", s.location_confusion), ("kind", s.kind_confusion))):
            m = cm.to_numpy()
            ax.imshow(m, cmap="Blues")
            ax.set_xticks(range(len(cm.columns)), cm.columns, rotation=40, ha="right")
            ax.set_yticks(range(len(cm.index)), cm.index)
            for i in range(m.shape[0]):
                for j in range(m.shape[1]):
                    if m[i, j]:
                        ax.text(
                            j,
                            i,
                            str(m[i, j]),
                            ha="center",
                            va="center",
                            color="white" if m[i, j] > m.max() / 2 else "black",
                            fontsize=8,
                        )
            ax.set_xlabel("predicted")
            ax.set_ylabel("true")
            ax.set_title(f"{title} ({name} signals)")
        fig.tight_layout()
        figs[f"confusion_{name}"] = fig
    if ev.ranking is not None:
        r = ev.ranking.head(15)[::-1]
        fig, ax = plt.subplots(figsize=(7, 5))
        ax.barh(r.index, r["importance"], xerr=r["sd"], color="C0")
        ax.set_xlabel("drop in location macro-F1 when shuffled")
        ax.set_title("feature ranking (permutation importance, held-out runs)")
        fig.tight_layout()
        figs["ranking"] = fig
    return figs
