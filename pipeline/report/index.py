"""The report beside the paper (``aero2 report``, ``reports/index.html``): one offline page.

Sections, each present when its input is given:

* the paper's Tables 2-6 beside ours (:func:`pipeline.report.paper_tables.compare`), with the
  reason for every empty cell, and the same as a figure (paper vs ours per quantity);
* the findings of the paper checked one by one (:mod:`pipeline.report.findings`);
* figures from the logs: Fig. 6 (``logs``: the paper's five conditions), Fig. 7 (``fig7``), the
  rotor-order vibration spectra (``logs``), the 1P amplitudes (from the feature table);
* real logs (``real``: a folder; :mod:`pipeline.report.real_logs`);
* the classifier's evaluation (``classifier``: ``reports/metrics.json``; :mod:`pipeline.report.classifier`);
* the detection table of ``aero2 diagnose`` (``detection``: ``reports/detection.json``;
  :mod:`pipeline.report.detection`);
* a rig file (``rig``, ``calibration_log``: :mod:`pipeline.report.rig`).

Figures are PNG data URIs (:func:`~pipeline.report.toolkit.figure_data_uri`), so the page has no
external resource; strings from logs and files are escaped by the template engine.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from .paper_tables import CONDITIONS, LABELS, check_numbers, compare, shortfalls
from .toolkit import figure_data_uri, render

__all__ = ["ReportPage", "build_report", "paper_runs", "fig7_runs"]

log = logging.getLogger("pipeline")

#: Run names of the Fig. 7 logs (``aero2 simulate --scenario fig7``): without, with accommodation.
FIG7_RUNS = ("fig7-no-accommodation", "fig7-accommodation")


@dataclass
class ReportPage:
    """What :func:`build_report` made.

    Attributes
    ----------
    html : str
        The page.
    tables : dict
        :func:`compare`'s numbers (the metrics file of ``aero2 report --metrics``).
    findings : list of dict
        :func:`pipeline.report.findings.check_findings`.
    warnings : list of str
        What the user should know (empty cells and why, missing logs); also shown on the page.
    n_figures : int
        Figures embedded.
    """

    html: str
    tables: dict
    findings: list
    warnings: list = field(default_factory=list)
    n_figures: int = 0


def _runs_by_stem(folder, stems, what: str) -> dict:
    from ..logs import collect_logs, read_run

    found = {Path(p).stem: p for p in collect_logs([folder])}
    missing = [s for s in stems if s not in found]
    if missing:
        raise InputError(f"{what} {folder}: no log named {', '.join(missing)} (aero2 simulate writes them)")
    paths = [found[s] for s in stems]
    workers = min(len(paths), os.cpu_count() or 1)
    if workers > 1 and "fork" in mp.get_all_start_methods():  # reading an MCAP log is CPU-bound (~1.5 s per minute)
        with mp.get_context("fork").Pool(workers) as pool:
            runs = pool.map(read_run, paths)
    else:
        runs = [read_run(p) for p in paths]
    return dict(zip(stems, runs))


def paper_runs(folder) -> dict:
    """The closed-loop runs of the paper's five conditions in ``folder`` (``healthy.mcap``, ``1-blade.mcap`` ...)."""
    return _runs_by_stem(folder, CONDITIONS, "--logs")


def fig7_runs(folder) -> tuple:
    """The Fig. 7 runs in ``folder``: (without, with accommodation)."""
    runs = _runs_by_stem(folder, FIG7_RUNS, "--fig7")
    for name, r in runs.items():
        if not r.has("gamma0", "gamma1"):
            raise InputError(f"--fig7 {folder}: {name} did not log the estimates gamma0, gamma1")
    return runs[FIG7_RUNS[0]], runs[FIG7_RUNS[1]]


def comparison_figure(tables: dict):
    """Paper vs ours for every quantity of Tables 2-6: one small panel per column, conditions on the x axis."""
    from .figures import pyplot

    plt = pyplot()
    cols = [(t, j, h) for t in tables.values() for j, h in enumerate(t["headers"])]
    n = len(cols)
    ncol = 4
    nrow = int(np.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(13, 2.5 * nrow), squeeze=False)
    x = np.arange(len(CONDITIONS))
    for a, (t, j, h) in zip(axes.flat, cols):
        paper = [r["cells"][j]["paper"] for r in t["rows"]]
        ours = [r["cells"][j]["ours"] for r in t["rows"]]
        nan = lambda v: [np.nan if u is None else u for u in v]  # noqa: E731
        a.bar(x - 0.2, nan(paper), 0.4, color="0.6", label="paper (real Aero 2)")
        a.bar(x + 0.2, nan(ours), 0.4, color="C0", label="ours (simulated)")
        a.set_title(f"{t['title'].split(' —')[0]}: {h}", fontsize=8)
        a.set_xticks(x, ["H", "1", "2", "4", "8"], fontsize=7)
        a.tick_params(labelsize=7)
        a.grid(alpha=0.3, axis="y")
    for a in list(axes.flat)[n:]:
        a.axis("off")
    axes[0, 0].legend(fontsize=7)
    fig.text(0.5, 0.01, "condition: H healthy, 1 / 2 / 4 / 8 broken blades", ha="center", fontsize=8)
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.08, top=0.95, wspace=0.22, hspace=0.45)  # fixed: no layout pass
    return fig


def one_p_figure(features: pd.DataFrame):
    """The 1P (order-1) accelerometer amplitude of each rotor per condition, from the feature table."""
    from .figures import CONDITION_COLORS, pyplot

    plt = pyplot()
    fig, a = plt.subplots(figsize=(7, 3.2))
    x = np.arange(len(CONDITIONS))
    for m in range(2):
        v = [float(features.loc[c, f"rotor{m}_1p_accel"]) for c in CONDITIONS]
        a.bar(x + (m - 0.5) * 0.38, v, 0.38, label=f"rotor {m}", color=("C0", "C1")[m])
    a.set_xticks(x, CONDITIONS)
    for lab in a.get_xticklabels():
        lab.set_color(CONDITION_COLORS.get(lab.get_text(), "k"))
    a.set_ylabel("1P amplitude [m/s²]")
    a.set_title("order-1 vibration per rotor (feature table)", fontsize=10)
    a.legend(fontsize=8)
    a.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def build_report(
    features: pd.DataFrame,
    open_loop: pd.DataFrame | None = None,
    *,
    logs=None,
    fig7=None,
    real=None,
    classifier=None,
    detection=None,
    rig=None,
    calibration_log=None,
    source: str = "",
    dpi: int = 80,
    model: str = "hardware",
) -> ReportPage:
    """The whole report page.

    Parameters
    ----------
    features, open_loop : pandas.DataFrame
        Feature tables of the paper's five conditions, closed loop and free decays (:func:`compare`).
    logs : path-like, optional
        Folder with the closed-loop logs of the five conditions (Fig. 6, order spectra).
    fig7 : path-like, optional
        Folder with the Fig. 7 logs (:data:`FIG7_RUNS`).
    real : path-like, optional
        Folder of real logs (:func:`pipeline.report.real_logs.real_logs`).
    classifier : path-like or dict, optional
        The classifier's metrics file or its content (:mod:`pipeline.report.classifier`).
    detection : path-like or dict, optional
        The detection table (``aero2 detection-table``) or its content (:mod:`pipeline.report.detection`).
    rig : path-like, optional
        A rig file (``aero2 calibrate``): what it holds, its fit figures (:mod:`pipeline.report.rig`).
    calibration_log : path-like, optional
        The log the rig file was calibrated on: measured vs model response (default: the file it names).
    source : str
        Name of the feature table, shown on the page.
    dpi : int
        Resolution of the embedded figures.
    model : str
        Plant model of the estimator run on the real logs.

    Raises
    ------
    InputError
        A table without the five conditions or a feature; a log folder without the expected logs; a
        metrics file or detection table of the wrong shape; a rig file that is not one.
    """
    from .findings import check_findings, fig7_errors

    # every input read and checked first: a bad one fails before any figure is drawn
    tables = compare(features, open_loop)
    warnings = shortfalls(tables)
    metrics = None
    if classifier is not None:
        from .classifier import check_metrics, read_metrics

        metrics = check_metrics(classifier) if isinstance(classifier, dict) else read_metrics(classifier)
    det = None
    if detection is not None:
        from ..detection_table import check_table
        from .detection import read_detection

        det = check_table(detection) if isinstance(detection, dict) else read_detection(detection)
    rig_sec = None
    if rig is not None:
        from .rig import rig_section

        rig_sec = rig_section(rig, calibration_log, dpi=dpi)
    runs = paper_runs(logs) if logs is not None else None
    fig7_pair = fig7_runs(fig7) if fig7 is not None else None
    real_rows = real_sim = real_headers = None
    if real is not None:
        from .real_logs import REAL_COLUMNS, real_logs

        real_rows = real_logs(real, model=model)
        check_numbers(features, [c for c, _, _ in REAL_COLUMNS if c in features.columns], "closed-loop")
        healthy = [features.loc["healthy", c] * s if c in features.columns else np.nan for c, _, s in REAL_COLUMNS]
        real_sim = [float(v) if np.isfinite(v) else None for v in healthy]
        real_headers = [h for _, h, _ in REAL_COLUMNS]
        warnings += [
            f"real log {r.name}: unreadable ({'; '.join(r.notes)})" for r in real_rows if r.verdict == "unreadable"
        ]
    uri = lambda fig: figure_data_uri(fig, dpi=dpi)  # noqa: E731
    figs = {"comparison": uri(comparison_figure(tables))}
    if all(f"rotor{m}_1p_accel" in features.columns for m in range(2)):
        check_numbers(features, [f"rotor{m}_1p_accel" for m in range(2)], "closed-loop")
        figs["one_p"] = uri(one_p_figure(features))
    if runs is not None:
        from .figures import fig6_figure, order_figure, spectrum_figure

        figs["fig6"] = uri(fig6_figure(runs))
        figs["spectrum"] = uri(spectrum_figure(runs))
        figs["orders"] = uri(order_figure(runs))
    fig7_numbers = None
    if fig7_pair is not None:
        from .figures import fig7_figure

        off, on = fig7_pair
        gamma, onset = on.labels.gamma, on.labels.onset or 0.0
        figs["fig7"] = uri(fig7_figure(off, on, gamma, onset))
        fig7_numbers = {"gamma": list(gamma), "onset": onset, **fig7_errors(off, on, gamma, onset)}
    findings = check_findings(tables, features, fig7_numbers)
    if metrics is not None:
        from .classifier import confusion_figure, ranking_figure

        if any(t in metrics for t in ("location", "kind")):
            figs["confusion"] = uri(confusion_figure(metrics))
        if metrics.get("ranking"):
            figs["ranking"] = uri(ranking_figure(metrics))
    if det is not None:
        from .detection import detection_figure

        figs["detection"] = uri(detection_figure(det))
    n_figs = len(figs) + sum(1 for r in (real_rows or []) if r.figure) + (len(rig_sec.figures) if rig_sec else 0)
    html = render(
        "index.html.j2",
        tables=tables.values(),
        labels=LABELS,
        source=source,
        figs=figs,
        findings=findings,
        fig7=fig7_numbers,
        vib=_vibration_rows(features),
        real=real_rows,
        real_headers=real_headers,
        real_sim=real_sim,
        real_folder=str(real) if real is not None else "",
        metrics=metrics,
        detection=det,
        rig=rig_sec,
        warnings=warnings,
    )
    return ReportPage(html, tables, findings, warnings, n_figs)


def _vibration_rows(features: pd.DataFrame) -> dict | None:
    cols = [
        c
        for c in ("rotor0_1p_accel", "rotor1_1p_accel", "speed0_mean", "speed1_mean", "gamma0_median", "gamma1_median")
        if c in features.columns
    ]
    if not cols:
        return None
    check_numbers(features, cols, "closed-loop")  # a damaged CSV table: one line, not a ValueError
    rows = [{"condition": c, "values": [float(features.loc[c, k]) for k in cols]} for c in CONDITIONS]
    return {"columns": cols, "rows": rows}
