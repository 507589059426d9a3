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
from .toolkit import render

__all__ = ["CONDITIONS", "PAPER_TABLES", "compare", "render_report"]

#: The paper's fault conditions, as run names.
CONDITIONS = ("healthy", "1-blade", "2-blade", "4-blade", "8-blade")
_LABEL = {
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


def _check_rows(table: pd.DataFrame, what: str) -> None:
    missing = [c for c in CONDITIONS if c not in table.index]
    if missing:
        raise InputError(
            f"the {what} feature table has no row(s) {', '.join(missing)}: the report needs the paper's "
            "five conditions (aero2 simulate --scenario paper, then aero2 features)"
        )
    twice = [c for c in CONDITIONS if int((table.index == c).sum()) > 1]
    if twice:
        raise InputError(f"the {what} feature table has more than one row {', '.join(twice)}")


def _check_numbers(table: pd.DataFrame, columns, what: str) -> None:
    """Each of ``columns`` holds numbers (or blanks): a hand-edited or damaged CSV may not."""
    for c in columns:
        col = table[c]
        if pd.api.types.is_numeric_dtype(col):
            continue
        bad = col[pd.to_numeric(col, errors="coerce").isna() & col.notna()]
        if len(bad):
            raise InputError(
                f"the {what} feature table's column {c} holds {bad.iloc[0]!r} (row {bad.index[0]!r}), not a number; "
                "re-extract it with 'aero2 features'"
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
        _check_numbers(
            src_table,
            [c.feature for c in tab.columns if c.feature],
            "closed-loop" if src_table is features else "open-loop",
        )
        rows = []
        for cond in CONDITIONS:
            cells = []
            for col, pub in zip(tab.columns, tab.published[cond]):
                ours = None
                if col.feature is not None:
                    v = float(src_table.loc[cond, col.feature]) * col.scale
                    ours = v if np.isfinite(v) else None
                diff = ours - pub if (ours is not None and pub is not None) else None
                cells.append({"paper": pub, "ours": ours, "diff": diff})
            rows.append({"condition": cond, "cells": cells})
        out[tab.key] = {"title": tab.title, "note": tab.note, "headers": [c.header for c in tab.columns], "rows": rows}
    return out


def render_report(
    features: pd.DataFrame, open_loop: pd.DataFrame | None = None, *, source: str = "", tables: dict | None = None
) -> str:
    """The report as one self-contained HTML page (no external files; ``templates/paper_tables.html.j2``);
    see :func:`compare`.

    ``tables``: the result of ``compare(features, open_loop)`` if the caller already has it.
    """
    if tables is None:
        tables = compare(features, open_loop)
    vib = [
        c
        for c in ("rotor0_1p_accel", "rotor1_1p_accel", "speed0_mean", "speed1_mean", "gamma0_median", "gamma1_median")
        if c in features.columns
    ]
    _check_numbers(features, vib, "closed-loop")
    extra = [{"condition": cond, "values": [float(features.loc[cond, c]) for c in vib]} for cond in CONDITIONS]
    return render("paper_tables.html.j2", tables=tables.values(), labels=_LABEL, source=source, vib=vib, extra=extra)
