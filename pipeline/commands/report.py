"""``aero2 report FEATURES --out report.html``: the paper's Tables 2-6 beside ours (HTML)."""

from __future__ import annotations

import json
from pathlib import Path

from .._io import atomic_write, check_writable
from ..errors import InputError

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser(
        "report",
        help="HTML report: the paper's Tables 2-6 beside ours, from a feature table of the paper's conditions",
        description="Read a feature table (from 'aero2 features' on the runs of 'aero2 simulate --scenario "
        "paper') and write one self-contained HTML page with the paper's Tables 2-6, our values "
        "and the differences.",
    )
    p.add_argument("features", type=Path, metavar="FEATURES", help="feature table (.parquet or .csv)")
    p.add_argument("--out", type=Path, required=True, help="HTML file to write")
    p.add_argument(
        "--open-loop",
        type=Path,
        metavar="FEATURES",
        help="feature table of the open-loop free decays of the five conditions (Table 6; from "
        "'aero2 simulate --scenario paper --reference freedecay', then 'aero2 features')",
    )
    p.add_argument("--metrics", type=Path, help="also write the compared numbers as JSON (e.g. for dvc metrics)")
    p.add_argument("--json", action="store_true", help="print the compared numbers as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..features.table_io import read_table
    from ..report import compare, render_report

    if args.out.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"--out must end in .html; got {args.out.name!r}")
    check_writable(args.out)
    if args.metrics is not None:
        check_writable(args.metrics, "--metrics")
    table = read_table(args.features, "FEATURES")
    open_loop = read_table(args.open_loop, "--open-loop") if args.open_loop is not None else None
    numbers = compare(table, open_loop)
    page = render_report(table, open_loop, source=str(args.features), tables=numbers)
    with atomic_write(args.out, "w") as f:
        f.write(page)
    if args.metrics is not None:
        with atomic_write(args.metrics, "w") as f:
            json.dump(numbers, f, indent=1)
    if args.json:
        print(json.dumps(numbers))
    else:
        print(f"report -> {args.out}")
    return 0
