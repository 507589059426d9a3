"""``aero2 info LOG``: what a log holds -- format, timing, signals, labels, ranges."""

from __future__ import annotations

import argparse
import json

from .._io import json_safe
from ._common import add_map_argument

__all__ = ["register"]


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


def _main(args: argparse.Namespace) -> int:
    from ..logs.summary import summarize

    s = summarize(args.log, args.mapping)
    if args.json:
        print(json.dumps(json_safe(s.to_dict()), allow_nan=False, default=str))
    else:
        print(s.to_text())
    return 0
