"""Real logs in the report (``aero2 report --real DIR``): their feature rows and diagnosis beside the simulated runs.

Every log the readers know (MCAP, Quanser MAT, CSV, Parquet; :func:`pipeline.logs.read_run`,
content-sniffed, so a Quanser MAT file needs no mapping) gets: the quantities of the paper's
Tables 2-5 and the vibration features from :func:`pipeline.features.run_features`, the
verdict of :func:`pipeline.diagnosis.diagnose_run` (the estimator and detector over the whole
log), what the reader and the estimator warned about, and a tracking figure. A log that cannot
be read is listed with its error instead of stopping the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import PipelineError
from .figures import tracking_figure
from .toolkit import figure_data_uri

__all__ = ["REAL_COLUMNS", "RealLog", "real_log", "real_logs"]

_DEG = 180.0 / math.pi
#: Feature columns shown for real logs beside the simulated healthy run: (feature, header, scale).
REAL_COLUMNS = (
    ("pitch_rise_time", "pitch rise [s]", 1.0),
    ("pitch_overshoot", "pitch overshoot [%]", 1.0),
    ("pitch_sse", "pitch SSE [%]", 1.0),
    ("pitch_sd", "pitch SD [deg]", _DEG),
    ("pitch_voltage_sd", "V0 SD [V]", 1.0),
    ("yaw_rise_time", "yaw rise [s]", 1.0),
    ("yaw_overshoot", "yaw overshoot [%]", 1.0),
    ("yaw_sse", "yaw SSE [%]", 1.0),
    ("yaw_sd", "yaw SD [deg]", _DEG),
    ("yaw_voltage_sd", "V1 SD [V]", 1.0),
    ("pitch_free_omega_n", "free ωn [rad/s]", 1.0),
    ("speed0_mean", "speed0 [rad/s]", 1.0),
    ("rotor0_1p_accel", "rotor0 1P [m/s²]", 1.0),
    ("gamma0_median", "γ̂0", 1.0),
    ("gamma1_median", "γ̂1", 1.0),
)


@dataclass
class RealLog:
    """One real log as the report shows it.

    Attributes
    ----------
    name : str
        File name.
    duration : float
        [s]
    values : list of (float or None)
        One per :data:`REAL_COLUMNS` (None: NaN, the log lacks what the feature needs).
    verdict : str
        :func:`~pipeline.diagnosis.diagnose_run`'s verdict (``healthy``, ``fault``, ``unreliable``: the model
        does not explain the log well enough to judge), or ``unreadable``.
    detail : str
        The verdict's reason, then per motor what the estimator found.
    notes : list of str
        The reader's and the estimator's warnings, or the error of an unreadable log.
    figure : str or None
        Tracking figure as a data URI.
    """

    name: str
    duration: float = float("nan")
    values: list = field(default_factory=list)
    verdict: str = "unreadable"
    detail: str = ""
    notes: list = field(default_factory=list)
    figure: str | None = None


def _row(features: dict) -> list:
    out = []
    for name, _, scale in REAL_COLUMNS:
        v = features.get(name, float("nan"))
        out.append(float(v) * scale if np.isfinite(v) else None)
    return out


def real_log(path, *, model: str = "hardware", params=None, figure: bool = True) -> RealLog:
    """Read one log and measure it (see the module docstring); an unreadable log gives ``verdict="unreadable"``."""
    from ..diagnosis import diagnose_run
    from ..features import run_features
    from ..logs import read_run

    path = Path(path)
    try:
        run = read_run(path)
        notes: list = list(run.warnings)
        feats = run_features(run, estimator=False, model=model, params=params)
        rd = diagnose_run(run, model=model, params=params)
    except (PipelineError, OSError, ValueError) as e:
        return RealLog(path.name, notes=[str(e)])
    diag = rd.diagnosis
    summary = diag.summary(0)
    parts = []
    for m in range(2):
        s = summary[f"motor{m}"]
        if m in rd.undriven:
            parts.append(f"motor{m}: not driven in this log")
            continue
        feats[f"gamma{m}_median"] = float(s["gamma"])
        when = "" if s["detection_time"] is None else f", detected at {s['detection_time']:.1f} s"
        parts.append(f"motor{m}: γ̂ {s['gamma']:.2f} (max {s['gamma_max']:.2f}){when}")
    notes += list(rd.warnings)
    fig = figure_data_uri(tracking_figure(run, path.name)) if figure else None
    return RealLog(
        path.name,
        float(run.t[-1] - run.t[0]),
        _row(feats),
        rd.verdict,
        f"{rd.reason} — " + "; ".join(parts) if rd.reason else "; ".join(parts),
        notes,
        fig,
    )


def real_logs(folder, **kw) -> list[RealLog]:
    """:func:`real_log` of every log in ``folder`` (sorted by name); ``kw`` go to :func:`real_log`.

    Raises
    ------
    InputError
        ``folder`` does not exist or holds no log.
    """
    from ..logs import collect_logs

    return [real_log(p, **kw) for p in collect_logs([folder])]
