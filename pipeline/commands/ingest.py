"""``aero2 ingest FILE --out run.mcap``: convert any supported log into the project's format.

The work is :func:`pipeline.logs.ingest.ingest`; warnings met on the way go to stderr too.
"""

from __future__ import annotations

import argparse
import json
import logging

from .._io import check_writable
from ..labels import LABEL_KEYS
from ._common import add_map_argument

__all__ = ["register"]

log = logging.getLogger("pipeline")


def register(sub) -> None:
    p = sub.add_parser(
        "ingest",
        help="convert a log (foreign MCAP, MAT, CSV, Parquet) into the project's MCAP format",
        description="Read FILE (format detected from its content), map foreign names and units with --map, "
        "validate it, set --labels, and write it atomically to --out (.mcap; .csv and .parquet "
        "also work). Mapping syntax and presets: docs/log-format.md, 'Foreign formats and "
        "mappings'.",
    )
    p.add_argument("file", metavar="FILE", help="input log")
    p.add_argument("--out", required=True, metavar="OUT", help="output file, e.g. run.mcap")
    add_map_argument(p)
    p.add_argument(
        "--labels",
        metavar="LABELS",
        help="fault labels: JSON ('{\"blades\": [1, 0]}'), @file.json, or key=value pairs "
        "('blades=1,0,gamma=0.3,0,onset=12'); keys: " + ", ".join(LABEL_KEYS),
    )
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=_main)


def _main(args: argparse.Namespace) -> int:
    from ..logs.ingest import ingest

    check_writable(args.out)
    result = ingest(args.file, args.out, args.mapping, args.labels)
    run, written = result.run, result.written
    for w in run.warnings:
        log.warning("%s", w)
    summary = result.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        via = f" via {summary['mapping']}" if summary["mapping"] else ""
        print(
            f"wrote {written}: {summary['samples']} samples x {len(run.signals)} signals at "
            f"{run.meta.sample_rate:g} Hz ({run.duration:.6g} s) from {args.file} [{run.meta.source}{via}]; "
            f"{len(run.warnings)} warning(s); "
            + (f"labels: location {run.location}" if run.labelled else "unlabelled (--labels sets what is known)")
        )
    return 0
