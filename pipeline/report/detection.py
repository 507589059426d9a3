"""The detection table in the report: ``reports/detection.json`` (``aero2 detection-table``) read, checked, drawn.

:func:`read_detection` reads and checks the file (:func:`pipeline.detection_table.check_table`: a wrong
file is one :class:`~pipeline.errors.InputError`); :func:`detection_figure` draws the detection rate
(with its 95 % lower bound) and the delay after the onset against gamma, and the false alarms per hour
of the healthy data (with the 95 % upper bound the hours allow). The page's table is in
``templates/index.html.j2``; the real logs' names and reasons in it are escaped by the template engine.
"""

from __future__ import annotations

import json

import numpy as np

from ..detection_table import check_table
from ..errors import InputError
from .figures import pyplot

__all__ = ["read_detection", "detection_figure"]


def read_detection(path) -> dict:
    """The detection table in ``path``, checked (:func:`pipeline.detection_table.check_table`).

    Raises
    ------
    InputError
        Not readable, not JSON, or not a detection table.
    """
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(f"--detection {path}: not a JSON file ({e.__class__.__name__})") from None
    return check_table(doc, f"--detection {path}")


def detection_figure(doc: dict):
    """Three panels: detection rate, delay (median, max) against gamma; false alarms per hour of healthy data."""
    plt = pyplot()
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(12, 3.4))
    faults = doc["faults"]
    g = np.array([f["gamma"] for f in faults], dtype=float)
    nan = lambda v: np.nan if v is None else float(v)  # noqa: E731
    rate = np.array([nan(f["rate"]) for f in faults])
    low = np.array([nan(f.get("rate_lower95")) for f in faults])
    a.plot(g, rate, "o-", color="C0", label="detected (right motor)")
    a.vlines(g, low, rate, color="C0", alpha=0.4, lw=3, label="95 % lower bound")
    a.axhline(doc.get("reliable_rate", 0.9), color="0.5", ls=":", lw=1, label="reliable")
    a.set_ylim(-0.05, 1.05)
    a.set_xlabel("γ (lost effectiveness)")
    a.set_ylabel("detection rate")
    a.legend(fontsize=7, loc="lower right")
    b.plot(g, [nan(f["delay_median"]) for f in faults], "o-", color="C1", label="median")
    b.plot(g, [nan(f["delay_max"]) for f in faults], "v--", color="C3", label="max")
    b.set_xlabel("γ (lost effectiveness)")
    b.set_ylabel("delay after the onset [s]")
    b.set_xlim(a.get_xlim())  # the same gamma axis as the rates (a size never detected has no delay)
    b.legend(fontsize=7)
    bars = [("simulated", doc["simulated"])] + ([("real", doc["real"])] if doc.get("real") else [])
    x = np.arange(len(bars))
    per_hour = [nan(s.get("per_hour")) for _, s in bars]
    upper = [nan(s.get("per_hour_upper95")) for _, s in bars]
    c.bar(x, per_hour, 0.5, color="C2", label="measured")
    c.scatter(x, upper, marker="_", s=400, color="k", label="95 % upper bound")
    for xi, (_, s) in zip(x, bars):
        c.annotate(
            f"{s['false_alarms']} alarms", (xi, 0), xytext=(0, 4), textcoords="offset points", ha="center", fontsize=8
        )
    c.set_xticks(x, [f"{n}\n{s['hours']:.2f} h" for n, s in bars], fontsize=8)
    c.set_ylabel("false alarms per hour")
    top = np.nanmax([*upper, *per_hour, 0.0])
    c.set_ylim(0, 1.4 * top if top > 0 else 1.0)  # room for the legend above the bound
    c.legend(fontsize=7)
    for ax in (a, b, c):
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
    fig.suptitle("aero2 diagnose on simulated rigs with stiction and slow rotors (uncalibrated)", fontsize=9)
    fig.tight_layout()
    return fig
