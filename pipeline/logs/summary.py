"""What a log holds: format, timing, signal groups present, labels, provenance, ranges (``aero2 info``).

:func:`summarize` reads a log with :func:`~pipeline.logs.read_run` and returns a
:class:`LogSummary`; :meth:`LogSummary.to_dict` is its JSON-ready form
(``aero2 info --json``), :meth:`LogSummary.to_text` the human-readable one.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..run import UNLABELLED, Run
from ..signals import GROUPS, is_canonical, signal
from ._sniff import detect_format
from .dispatch import read_run

__all__ = ["GroupPresence", "SignalRange", "LogSummary", "summarize", "summarize_run"]


@dataclass
class GroupPresence:
    """Which signals of one group (:mod:`pipeline.signals`) a log holds.

    Attributes
    ----------
    status : {"present", "partial", "absent"}
    present, missing : list of str
        The group's signals the log has and lacks, in canonical order.
    """

    status: str
    present: list[str]
    missing: list[str]


@dataclass
class SignalRange:
    """Range of one signal over the log.

    Attributes
    ----------
    min, max : float or None
        Over the finite samples, in ``unit``; None if there are none.
    unit : str
        SI unit of a canonical signal, ``"?"`` for another column.
    nan : int
        Number of NaN samples.
    """

    min: float | None
    max: float | None
    unit: str
    nan: int


@dataclass
class LogSummary:
    """Description of one log (:func:`summarize`). Non-finite numbers are None.

    Attributes
    ----------
    file, format, source : str
        The file, its format as detected from the content, and ``RunMeta.source``.
    samples : int
    sample_rate_hz, duration_s, start_s : float or None
        [Hz], [s], time of the first sample [s].
    signals : dict of str to GroupPresence
        Per signal group, in canonical order.
    other_signals : list of str
        Columns that are not canonical signals.
    labels : dict or None
        ``location, blades, break_fraction, gamma, onset_s, pattern, profile, sensor_fault``;
        None for an unlabelled log (nothing is known about its faults; not "healthy").
    metadata : dict
        ``seed, scenario, model, controller, extra``.
    ranges : dict of str to SignalRange
        Per column.
    warnings : list of str
        ``Run.warnings``.
    """

    file: str
    format: str
    source: str
    samples: int
    sample_rate_hz: float | None
    duration_s: float | None
    start_s: float | None
    signals: dict[str, GroupPresence]
    other_signals: list[str]
    labels: dict | None
    metadata: dict
    ranges: dict[str, SignalRange]
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready dict (nested dicts for the groups and ranges), in the attributes' order."""
        return asdict(self)

    def to_text(self) -> str:
        """Human-readable text, one line per item (``aero2 info``)."""
        lines = [
            f"file        {self.file}",
            f"format      {self.format}",
            f"source      {self.source}",
            f"samples     {self.samples} at {_g(self.sample_rate_hz, 'Hz')}",
            f"duration    {_g(self.duration_s, 's')} (from t = {_g(self.start_s, 's')})",
            "signals",
        ]
        for name, g in self.signals.items():
            line = f"  {name:<11} {g.status:<8}"
            if g.status == "present":
                line += " " + " ".join(g.present)
            elif g.status == "partial":
                line += " " + " ".join(g.present) + f"  (missing {' '.join(g.missing)})"
            lines.append(line.rstrip())
        if self.other_signals:
            lines.append(f"  {'other':<11} {' '.join(self.other_signals)}")
        lab = self.labels
        pair = lambda v: ", ".join(f"{x:g}" for x in v)  # noqa: E731
        if lab is None:
            lines.append(
                f"labels      {UNLABELLED}: the log records no fault labels (it may be healthy or not; "
                "'aero2 ingest --labels' sets them)"
            )
        else:
            lines.append(
                f"labels      location {lab['location']}; blades {pair(lab['blades'])}; "
                f"gamma {pair(lab['gamma'])}; onset {_g(lab['onset_s'], 's')}"
                + (f"; sensor fault {json.dumps(lab['sensor_fault'])}" if lab["sensor_fault"] else "")
            )
        m = self.metadata
        lines.append(
            "metadata    "
            + "; ".join(f"{k} {'-' if m[k] is None else m[k]}" for k in ("seed", "scenario", "model", "controller"))
        )
        lines.append("ranges")
        for c, r in self.ranges.items():
            nan = f"  ({r.nan} NaN)" if r.nan else ""
            lines.append(f"  {c:<11} {_g(r.min)} .. {_g(r.max)} {r.unit}{nan}")
        if self.warnings:
            lines.append("warnings")
            lines.extend(f"  - {w}" for w in self.warnings)
        else:
            lines.append("warnings    none")
        return "\n".join(lines)


def summarize(path, mapping=None) -> LogSummary:
    """Read ``path`` with :func:`~pipeline.logs.read_run` (``mapping`` for foreign layouts) and describe it.

    Raises
    ------
    PipelineError
        Whatever :func:`~pipeline.logs.read_run` raises for the file.
    """
    fmt = detect_format(path)
    run = read_run(path, mapping=mapping)
    return summarize_run(run, str(path), fmt)


def summarize_run(run: Run, name: str, fmt: str) -> LogSummary:
    """Describe ``run``, read from the file ``name`` of format ``fmt``."""
    cols = list(run.data.columns)
    signals = {}
    for g in GROUPS:
        present = [n for n in g.names if n in cols]
        status = "present" if len(present) == len(g.names) else ("partial" if present else "absent")
        signals[g.name] = GroupPresence(status, present, [n for n in g.names if n not in cols])
    ranges = {}
    for c in cols:
        v = run.data[c].to_numpy(dtype=float)
        finite = v[np.isfinite(v)]
        ranges[str(c)] = SignalRange(
            min=_num(finite.min()) if finite.size else None,
            max=_num(finite.max()) if finite.size else None,
            unit=signal(c).unit if is_canonical(c) else "?",
            nan=int(np.isnan(v).sum()),
        )
    lab, meta = run.labels, run.meta
    t = run.t
    return LogSummary(
        file=name,
        format=fmt,
        source=meta.source,
        samples=int(len(run.data)),
        sample_rate_hz=_num(meta.sample_rate),
        duration_s=_num(run.duration),
        start_s=_num(t[0]) if t.size else None,
        signals=signals,
        other_signals=[str(c) for c in cols if not is_canonical(c)],
        labels=None
        if lab is None
        else {
            "location": lab.location,
            "blades": list(lab.blades),
            "break_fraction": list(lab.break_fraction),
            "gamma": list(lab.gamma),
            "onset_s": lab.onset,
            "pattern": lab.pattern,
            "profile": lab.profile,
            "sensor_fault": lab.sensor_fault,
        },
        metadata={
            "seed": meta.seed,
            "scenario": meta.scenario,
            "model": meta.model,
            "controller": meta.controller,
            "extra": meta.extra,
        },
        ranges=ranges,
        warnings=list(run.warnings),
    )


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _g(x, unit: str = "") -> str:
    return "-" if x is None else f"{x:.6g}{(' ' + unit) if unit else ''}"
