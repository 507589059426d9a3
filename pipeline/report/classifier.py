"""The classifier's evaluation in the report: ``reports/metrics.json`` read, checked and drawn.

The file (written by the classifier's evaluate stage) holds::

    {"location": {"accuracy", "macro_f1", "labels": [str], "confusion": [[int]]},
     "kind": {same}, "blades": {"motor0": {"exact", "mae"}, "motor1": {...}},
     "gamma": {...}, "ranking": [{"feature", "importance", "std"}], "n_train", "n_test"}

``confusion[i][j]`` counts test runs of true class ``labels[i]`` predicted as ``labels[j]``.
:func:`read_metrics` checks that shape (a wrong file is one clear :class:`InputError`);
:func:`confusion_figure` and :func:`ranking_figure` draw it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from .figures import pyplot

__all__ = ["CLASS_TASKS", "read_metrics", "check_metrics", "confusion_figure", "ranking_figure", "TOP_FEATURES"]

#: Classification tasks with a confusion matrix, in the order the report shows them.
CLASS_TASKS = ("location", "kind")
#: Features drawn in the ranking figure at most.
TOP_FEATURES = 15


def _fail(path, what: str):
    raise InputError(f"--classifier {path}: {what}")


def check_metrics(doc, path="metrics") -> dict:
    """``doc`` checked against the metrics shape (module docstring); returns it.

    Raises
    ------
    InputError
        Not an object, a task without ``labels``/``confusion``, a confusion matrix that is not
        square of the labels' size or holds negative or non-integer counts, a ranking entry
        without ``feature``/``importance``.
    """
    if not isinstance(doc, dict):
        _fail(path, "not a JSON object")
    for task in CLASS_TASKS:
        if task not in doc:
            continue
        t = doc[task]
        if not isinstance(t, dict) or "labels" not in t or "confusion" not in t:
            _fail(path, f"'{task}' needs 'labels' and 'confusion'")
        labels = t["labels"]
        try:
            conf = np.asarray(t["confusion"], dtype=float)
        except (TypeError, ValueError):
            _fail(path, f"'{task}.confusion' is not a matrix of counts")
        k = len(labels)
        if conf.shape != (k, k):
            _fail(path, f"'{task}.confusion' is {conf.shape}, not {k} x {k} for its {k} labels")
        if (conf < 0).any() or not np.array_equal(conf, np.round(conf)):
            _fail(path, f"'{task}.confusion' must hold non-negative integer counts")
    for i, r in enumerate(doc.get("ranking", [])):
        if not isinstance(r, dict) or "feature" not in r or "importance" not in r:
            _fail(path, f"'ranking[{i}]' needs 'feature' and 'importance'")
    return doc


def read_metrics(path) -> dict:
    """The metrics file at ``path``, checked (:func:`check_metrics`)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"--classifier {path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(f"--classifier {path}: not a JSON file ({e})") from None
    return check_metrics(doc, path)


def confusion_figure(metrics: dict):
    """One confusion matrix per classification task (rows true, columns predicted; counts and row shares)."""
    plt = pyplot()
    tasks = [t for t in CLASS_TASKS if t in metrics]
    fig, axes = plt.subplots(1, max(1, len(tasks)), figsize=(5.2 * max(1, len(tasks)), 4.6), squeeze=False)
    for a, task in zip(axes[0], tasks):
        t = metrics[task]
        conf = np.asarray(t["confusion"], dtype=float)
        share = conf / np.maximum(conf.sum(axis=1, keepdims=True), 1.0)
        a.imshow(share, cmap="Blues", vmin=0.0, vmax=1.0)
        k = len(t["labels"])
        for i in range(k):
            for j in range(k):
                a.text(j, i, f"{int(conf[i, j])}", ha="center", va="center", color="w" if share[i, j] > 0.6 else "k")
        a.set_xticks(range(k), [str(x) for x in t["labels"]], rotation=30, ha="right")
        a.set_yticks(range(k), [str(x) for x in t["labels"]])
        a.set_xlabel("predicted")
        a.set_ylabel("true")
        acc, f1 = t.get("accuracy"), t.get("macro_f1")
        extra = "" if acc is None else f": accuracy {acc:.3f}" + ("" if f1 is None else f", macro F1 {f1:.3f}")
        a.set_title(f"{task}{extra}", fontsize=10)
    fig.tight_layout()
    return fig


def ranking_figure(metrics: dict, top: int = TOP_FEATURES):
    """The ``top`` most important features, with their spread (``std``) as error bars."""
    plt = pyplot()
    rank = sorted(metrics.get("ranking", []), key=lambda r: -float(r["importance"]))[:top]
    fig, a = plt.subplots(figsize=(8, 0.32 * max(len(rank), 3) + 1.0))
    y = np.arange(len(rank))[::-1]
    a.barh(y, [float(r["importance"]) for r in rank], xerr=[float(r.get("std") or 0.0) for r in rank], color="C0")
    a.set_yticks(y, [str(r["feature"]) for r in rank], fontsize=8)
    a.set_xlabel("importance (mean, ± std over repeats)")
    a.set_title(f"feature ranking (top {len(rank)})", fontsize=10)
    a.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    return fig
