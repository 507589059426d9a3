"""``aero2 info LOG``: what a log holds -- format, timing, signals, labels, ranges."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from .._io import json_safe
from ..logs import detect_format, read_run
from ..run import Run
from ..signals import GROUPS as SIGNAL_GROUPS
from ..signals import is_canonical, signal
from ._common import add_map_argument

__all__ = ["register", "summarize", "format_summary", "GROUPS"]

#: Signal groups reported, in order.
GROUPS = {g.name: g.names for g in SIGNAL_GROUPS}


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "info",
        help="summarise a log: format, duration, signals present, labels, ranges",
        description="Summarise a log (MCAP, CSV, Parquet or MAT; the format is detected "
                    "from the content): duration, sample rate, which signal groups are "
                    "present, fault labels, provenance, min/max per signal, warnings.",
    )
    p.add_argument("log", metavar="LOG", help="log file")
    add_map_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=_main)


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def summarize(path, mapping=None) -> dict:
    """Read ``path`` with :func:`pipeline.logs.read_run` and describe it.

    Returns
    -------
    dict
        JSON-ready: ``file, format, source, samples, sample_rate_hz, duration_s,
        start_s, signals`` (per group ``status`` present/partial/absent, ``present``,
        ``missing``), ``other_signals, labels, metadata, ranges`` (per signal
        ``min, max, unit, nan``) and ``warnings``. Non-finite numbers are None.
    """
    fmt = detect_format(path)
    run = read_run(path, mapping=mapping)
    return _describe(run, str(path), fmt)


def _describe(run: Run, name: str, fmt: str) -> dict:
    cols = list(run.data.columns)
    signals = {}
    for group, names in GROUPS.items():
        present = [n for n in names if n in cols]
        status = "present" if len(present) == len(names) else ("partial" if present else "absent")
        signals[group] = {"status": status, "present": present, "missing": [n for n in names if n not in cols]}
    known = {n for names in GROUPS.values() for n in names}
    ranges = {}
    for c in cols:
        v = run.data[c].to_numpy(dtype=float)
        finite = v[np.isfinite(v)]
        ranges[str(c)] = {
            "min": _num(finite.min()) if finite.size else None,
            "max": _num(finite.max()) if finite.size else None,
            "unit": signal(c).unit if is_canonical(c) else "?",
            "nan": int(np.isnan(v).sum()),
        }
    lab, meta = run.labels, run.meta
    t = run.t
    return {
        "file": name,
        "format": fmt,
        "source": meta.source,
        "samples": int(len(run.data)),
        "sample_rate_hz": _num(meta.sample_rate),
        "duration_s": _num(run.duration),
        "start_s": _num(t[0]) if t.size else None,
        "signals": signals,
        "other_signals": [str(c) for c in cols if c not in known],
        "labels": {
            "location": lab.location,
            "blades": list(lab.blades),
            "break_fraction": list(lab.break_fraction),
            "gamma": list(lab.gamma),
            "onset_s": lab.onset,
            "pattern": lab.pattern,
            "profile": lab.profile,
            "sensor_fault": lab.sensor_fault,
        },
        "metadata": {
            "seed": meta.seed,
            "scenario": meta.scenario,
            "model": meta.model,
            "controller": meta.controller,
            "extra": meta.extra,
        },
        "ranges": ranges,
        "warnings": list(run.warnings),
    }



def _g(x, unit: str = "") -> str:
    return "-" if x is None else f"{x:.6g}{(' ' + unit) if unit else ''}"


def format_summary(s: dict) -> str:
    """Human-readable text of :func:`summarize`'s dict."""
    lines = [
        f"file        {s['file']}",
        f"format      {s['format']}",
        f"source      {s['source']}",
        f"samples     {s['samples']} at {_g(s['sample_rate_hz'], 'Hz')}",
        f"duration    {_g(s['duration_s'], 's')} (from t = {_g(s['start_s'], 's')})",
        "signals",
    ]
    for group, g in s["signals"].items():
        line = f"  {group:<11} {g['status']:<8}"
        if g["status"] == "present":
            line += " " + " ".join(g["present"])
        elif g["status"] == "partial":
            line += " " + " ".join(g["present"]) + f"  (missing {' '.join(g['missing'])})"
        lines.append(line.rstrip())
    if s["other_signals"]:
        lines.append(f"  {'other':<11} {' '.join(s['other_signals'])}")
    lab = s["labels"]
    pair = lambda v: ", ".join(f"{x:g}" for x in v)  # noqa: E731
    lines.append(f"labels      location {lab['location']}; blades {pair(lab['blades'])}; "
                 f"gamma {pair(lab['gamma'])}; onset {_g(lab['onset_s'], 's')}"
                 + (f"; sensor fault {json.dumps(lab['sensor_fault'])}" if lab["sensor_fault"] else ""))
    m = s["metadata"]
    lines.append("metadata    " + "; ".join(f"{k} {'-' if m[k] is None else m[k]}"
                                            for k in ("seed", "scenario", "model", "controller")))
    lines.append("ranges")
    for c, r in s["ranges"].items():
        nan = f"  ({r['nan']} NaN)" if r["nan"] else ""
        lines.append(f"  {c:<11} {_g(r['min'])} .. {_g(r['max'])} {r['unit']}{nan}")
    if s["warnings"]:
        lines.append("warnings")
        lines.extend(f"  - {w}" for w in s["warnings"])
    else:
        lines.append("warnings    none")
    return "\n".join(lines)


def _main(args: argparse.Namespace) -> int:
    s = summarize(args.log, args.mapping)
    if args.json:
        print(json.dumps(json_safe(s), allow_nan=False, default=str))
    else:
        print(format_summary(s))
    return 0
