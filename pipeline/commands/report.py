"""``aero2 report FEATURES --out report.html``: the report beside the paper (HTML; pipeline.report.index)."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from .._io import atomic_write, check_writable
from ..errors import InputError

__all__ = ["register"]

log = logging.getLogger("pipeline")


def _path_or_none(text: str) -> Path | None:
    """A path argument; an empty string (a params.yaml entry left blank) means none."""
    return Path(text) if text.strip() else None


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
    p.add_argument(
        "--logs",
        type=_path_or_none,
        metavar="DIR",
        help="folder with the closed-loop logs of the five conditions (healthy.mcap, 1-blade.mcap, ...): Fig. 6 "
        "and the rotor-order vibration spectra",
    )
    p.add_argument(
        "--fig7",
        type=_path_or_none,
        metavar="DIR",
        help="folder with the Fig. 7 logs of 'aero2 simulate --scenario fig7': Fig. 7 and its findings",
    )
    p.add_argument(
        "--real",
        type=_path_or_none,
        metavar="DIR",
        help="folder of real logs (MCAP, Quanser MAT, CSV, Parquet): their features and diagnosis beside the "
        "simulated runs ('' = none)",
    )
    p.add_argument(
        "--classifier",
        type=_path_or_none,
        metavar="METRICS",
        help="the classifier's metrics file (reports/metrics.json): confusion matrices and feature ranking",
    )
    p.add_argument(
        "--detection",
        type=_path_or_none,
        metavar="TABLE",
        help="the detection table of 'aero2 detection-table' (reports/detection.json): table and figure",
    )
    p.add_argument(
        "--params",
        type=_path_or_none,
        metavar="RIG",
        help="a rig file (from 'aero2 calibrate'): its parameters beside the defaults and its fit figures",
    )
    p.add_argument(
        "--calibration-log",
        type=_path_or_none,
        metavar="LOG",
        help="the log --params was calibrated on: measured vs model response (default: the log the file names, "
        "if it is there)",
    )
    p.add_argument("--dpi", type=int, default=80, help="resolution of the embedded figures (default 80)")
    p.add_argument("--metrics", type=Path, help="also write the compared numbers as JSON (e.g. for dvc metrics)")
    p.add_argument(
        "--json",
        action="store_true",
        help='print {"tables", "findings", "warnings"} as JSON (the compared numbers, the checks)',
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from ..features.table_io import read_table
    from ..report.index import build_report

    if args.out.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"--out must end in .html; got {args.out.name!r}")
    check_writable(args.out)
    if args.metrics is not None:
        check_writable(args.metrics, "--metrics")
    if not 20 <= args.dpi <= 300:
        raise InputError(f"--dpi must be between 20 and 300; got {args.dpi}")
    for opt, folder in (("--logs", args.logs), ("--fig7", args.fig7), ("--real", args.real)):
        if folder is not None and not folder.is_dir():
            raise InputError(f"{opt} {folder}: not a directory")
    if args.calibration_log is not None and args.params is None:
        raise InputError("--calibration-log needs --params (the rig file calibrated on it)")
    table = read_table(args.features, "FEATURES")
    open_loop = read_table(args.open_loop, "--open-loop") if args.open_loop is not None else None
    page = build_report(
        table,
        open_loop,
        logs=args.logs,
        fig7=args.fig7,
        real=args.real,
        classifier=args.classifier,
        detection=args.detection,
        rig=args.params,
        calibration_log=args.calibration_log,
        source=str(args.features),
        dpi=args.dpi,
    )
    for w in page.warnings:
        log.warning("%s", w)
    with atomic_write(args.out, "w") as f:
        f.write(page.html)
    if args.metrics is not None:
        with atomic_write(args.metrics, "w") as f:
            json.dump(page.tables, f, indent=1)
    if args.json:
        print(json.dumps({"tables": page.tables, "findings": page.findings, "warnings": page.warnings}))
    else:
        done = sum(f["verdict"] == "reproduced" for f in page.findings)
        print(f"report -> {args.out} ({page.n_figures} figures; {done} of {len(page.findings)} findings reproduced)")
    return 0
