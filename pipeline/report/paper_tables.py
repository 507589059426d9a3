"""HTML report: the paper's Tables 2-6 beside ours, from a feature table of the paper's conditions.

The published values are transcribed from the reference paper (``Fault Detection and
Tolerant Control for Aero2 2DOF Two-rotor Helicopter``, Tables 2-6, measured on a real
Aero 2). Ours come from the feature table (:mod:`pipeline.features`) of runs named after
the five conditions (``aero2 simulate --scenario paper`` writes ``healthy``, ``1-blade``,
``2-blade``, ``4-blade``, ``8-blade``). Every cell shows the paper's value, ours and the
difference; nothing is hidden or rescaled to agree. Where a table is not reproduced, the
report says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import InputError

__all__ = ["CONDITIONS", "LABELS", "PAPER_TABLES", "compare", "missing_reason", "shortfalls", "render_report"]

#: The paper's fault conditions, as run names.
CONDITIONS = ("healthy", "1-blade", "2-blade", "4-blade", "8-blade")
#: Row labels of the paper's tables, per condition.
LABELS = {
    "healthy": "Healthy propellers",
    "1-blade": "1 blade break",
    "2-blade": "2-blade breaks",
    "4-blade": "4-blade breaks",
    "8-blade": "8-blade breaks",
}
_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Column:
    """One measured quantity of a paper table: header, our feature, factor from the feature's unit."""

    header: str
    feature: str | None
    scale: float = 1.0


@dataclass(frozen=True)
class PaperTable:
    key: str
    title: str
    columns: tuple
    published: dict  # condition -> tuple of values (None: not measured)
    note: str = ""


PAPER_TABLES = (
    PaperTable(
        "table2",
        "Table 2 — pitch trajectory tracking",
        (
            Column("SSE (%)", "pitch_sse"),
            Column("Rise time (s)", "pitch_rise_time"),
            Column("Overshoot (%)", "pitch_overshoot"),
        ),
        {
            "healthy": (0.04, 0.64, 5.29),
            "1-blade": (0.00, 0.67, 5.70),
            "2-blade": (0.09, 0.76, 0.83),
            "4-blade": (0.10, 0.74, 0.83),
            "8-blade": (0.09, 1.18, 2.25),
        },
        "Ours: mean over the settled reference steps of the run (±20° square wave, LQI). The paper's rig "
        "flew its own references; our ±20° steps saturate the amplifier, hence the larger overshoot "
        "(docs/model.md §9).",
    ),
    PaperTable(
        "table3",
        "Table 3 — yaw trajectory tracking",
        (
            Column("SSE (%)", "yaw_sse"),
            Column("Rise time (s)", "yaw_rise_time"),
            Column("Overshoot (%)", "yaw_overshoot"),
        ),
        {
            "healthy": (1.6, 1.6, 16.60),
            "1-blade": (2.22, 1.58, 19.53),
            "2-blade": (0.68, 1.59, 18.65),
            "4-blade": (2.16, 1.56, 20.11),
            "8-blade": (2.5, 1.44, 32.72),
        },
        "Ours: ±45° yaw square wave, LQI (its integral action leaves less SSE than the paper's controller).",
    ),
    PaperTable(
        "table4",
        "Table 4 — steady-state SD of the pitch angle and of motor 0's voltage",
        (Column("Pitch angle SD (deg)", "pitch_sd", _DEG), Column("Motor0 voltage SD (V)", "pitch_voltage_sd")),
        {
            "healthy": (0.049, 2.247),
            "1-blade": (0.07, 3.096),
            "2-blade": (0.049, 2.014),
            "4-blade": (0.042, 2.139),
            "8-blade": (0.044, 2.187),
        },
        "The software tachometer's cut-off was calibrated to the paper's healthy voltage SD (2.25-2.34 V over "
        "seeds, docs/model.md); the angle SDs sit near the encoder's quantisation (0.125° per count).",
    ),
    PaperTable(
        "table5",
        "Table 5 — steady-state SD of the yaw angle and of motor 1's voltage",
        (Column("Yaw angle SD (deg)", "yaw_sd", _DEG), Column("Motor1 voltage SD (V)", "yaw_voltage_sd")),
        {
            "healthy": (0.156, 1.413),
            "1-blade": (0.211, 1.962),
            "2-blade": (0.185, 1.220),
            "4-blade": (0.148, 1.380),
            "8-blade": (0.161, 1.347),
        },
        "",
    ),
    PaperTable(
        "table6",
        "Table 6 — open-loop natural frequency of the pitch",
        (Column("ωn (rad/s)", "pitch_free_omega_n"),),
        {"healthy": (0.70,), "1-blade": (0.73,), "2-blade": (0.80,), "4-blade": (0.85,), "8-blade": (None,)},
        "Ours: free decay of each condition from 0.35 rad, controller and motors off (a second feature table, "
        "--open-loop), damped-sinusoid fit. Removing blade mass lowers Jp by at most 0.5 %, far too little for "
        "the paper's +21 %; and our healthy ωn is the paper's own model's (√(Ksp/Jp) = 0.566 rad/s), not its "
        "measured 0.70 (docs/model.md §9).",
    ),
)
#: Tables whose runs are open-loop (read from the ``open_loop`` table of :func:`compare`).
OPEN_LOOP_TABLES = ("table6",)
_NOT_REPRODUCED = (
    "Not reproduced: no open-loop feature table was given (--open-loop; dvc repro simulates "
    "the free decays into data/freedecay)."
)


#: Why an "ours" cell is empty, by what the feature table shows (:func:`missing_reason`).
_NO_STEP = (
    "no reference step in the run: too short (the square waves first step at 10 s for the pitch, 12.5 s for the "
    "yaw; runs of 60 s hold 5 and 4 steps)"
)
_NOT_SETTLED = (
    "no step settled: a steady-state value needs 5 s without a change of either reference before its 1 s window "
    "(docs/features.md); the run is too short or its steps too close"
)
_NEVER_ROSE = "the response never reached 90 % of a step (the axis did not follow its reference)"
_NO_FREE = "no free oscillation to fit: the run is too short, or not an open-loop release (docs/features.md)"


def missing_reason(table: pd.DataFrame, cond: str, feature: str) -> str:
    """Why ``table``'s ``feature`` is NaN for the run ``cond``, from what else the table holds."""
    axis = feature.split("_")[0]
    if feature.startswith("pitch_free"):
        return _NO_FREE
    steps = table.loc[cond, f"{axis}_steps"] if f"{axis}_steps" in table.columns else np.nan
    if axis in ("pitch", "yaw") and np.isfinite(steps):
        if steps == 0:
            return _NO_STEP
        return _NEVER_ROSE if feature.endswith(("rise_time", "overshoot")) else _NOT_SETTLED
    return "the log lacks the signals this feature needs"


def shortfalls(tables: dict) -> list[str]:
    """One line per compared table (:func:`compare`) with empty "ours" cells: how many, and why."""
    out = []
    for t in tables.values():
        cells = [c for r in t["rows"] for c in r["cells"]]
        empty = [c for c in cells if c["ours"] is None and c.get("why")]
        if empty:
            why = "; ".join(dict.fromkeys(c["why"] for c in empty))
            out.append(f"{t['title'].split(' —')[0]}: {len(empty)} of {len(cells)} of our cells are empty — {why}")
    return out


def _check_rows(table: pd.DataFrame, what: str) -> None:
    missing = [c for c in CONDITIONS if c not in table.index]
    if missing:
        raise InputError(
            f"the {what} feature table has no row(s) {', '.join(missing)}: the report needs the paper's "
            "five conditions (aero2 simulate --scenario paper, then aero2 features)"
        )


def compare(features: pd.DataFrame, open_loop: pd.DataFrame | None = None) -> dict:
    """``{table key: {"title", "note", "headers", "rows": [{"condition", "cells": [{"paper", "ours", "diff"}]}]}}``.

    ``features`` must hold a row per condition of :data:`CONDITIONS` (index = run name);
    ``open_loop`` the same for the open-loop (free-decay) runs of Table 6 (without it, Table 6
    shows the paper's values only and says why).
    """
    _check_rows(features, "closed-loop")
    if open_loop is not None:
        _check_rows(open_loop, "open-loop")
    out = {}
    for tab in PAPER_TABLES:
        src_table = open_loop if tab.key in OPEN_LOOP_TABLES else features
        if src_table is None:
            rows = [
                {
                    "condition": cond,
                    "cells": [{"paper": pub, "ours": None, "diff": None} for pub in tab.published[cond]],
                }
                for cond in CONDITIONS
            ]
            out[tab.key] = {
                "title": tab.title,
                "note": _NOT_REPRODUCED,
                "headers": [c.header for c in tab.columns],
                "rows": rows,
            }
            continue
        need = [c.feature for c in tab.columns if c.feature and c.feature not in src_table.columns]
        if need:
            raise InputError(f"the feature table lacks {', '.join(need)}; re-extract it with 'aero2 features'")
        rows = []
        for cond in CONDITIONS:
            cells = []
            for col, pub in zip(tab.columns, tab.published[cond]):
                ours, why = None, None
                if col.feature is not None:
                    v = float(src_table.loc[cond, col.feature]) * col.scale
                    ours = v if np.isfinite(v) else None
                    why = None if ours is not None else missing_reason(src_table, cond, col.feature)
                diff = ours - pub if (ours is not None and pub is not None) else None
                cells.append({"paper": pub, "ours": ours, "diff": diff, "why": why})
            rows.append({"condition": cond, "cells": cells})
        out[tab.key] = {"title": tab.title, "note": tab.note, "headers": [c.header for c in tab.columns], "rows": rows}
    for t in out.values():  # footnote numbers of the reasons for empty cells, per table
        reasons = list(dict.fromkeys(c["why"] for r in t["rows"] for c in r["cells"] if c.get("why")))
        t["reasons"] = reasons
        for r in t["rows"]:
            for c in r["cells"]:
                c["mark"] = reasons.index(c["why"]) + 1 if c.get("why") else None
    return out


def render_report(features: pd.DataFrame, open_loop: pd.DataFrame | None = None, *, source: str = "") -> str:
    """The report page of the two feature tables alone (no logs, no classifier): see
    :func:`pipeline.report.index.build_report`, which takes everything."""
    from .index import build_report

    return build_report(features, open_loop, source=source).html
