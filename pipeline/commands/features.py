"""``aero2 features LOG|DIR... --out table.parquet``: the feature table of logged runs (one row per log)."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from aero2sim.params import PLANT_MODELS as MODELS

from ..errors import InputError
from ._common import add_dask_argument, add_map_argument

__all__ = ["register"]

log = logging.getLogger("pipeline")


def register(sub) -> None:
    p = sub.add_parser(
        "features",
        help="extract the diagnosis features of logs into one table (Parquet or CSV)",
        description="Read logs (MCAP, MAT, CSV or Parquet; a directory means every log in it) and write one "
        "row of features per log: time response per axis (rise time, overshoot, steady-state "
        "error and SD), voltage statistics, the tracking error's spectral peak, rotor speed and "
        "current, rotor-harmonic vibration (orders 1 and 2) and the fault estimator's output, "
        "with the logs' fault labels in label_* columns. See docs/features.md.",
    )
    p.add_argument("logs", nargs="+", metavar="LOG|DIR", help="log files or directories of logs")
    p.add_argument("--out", type=Path, required=True, help="table to write (.parquet or .csv)")
    p.add_argument(
        "--model", choices=MODELS, default="hardware", help="plant model of the fault estimator (default hardware)"
    )
    p.add_argument("--params", type=Path, help="hardware parameter file (YAML) from 'aero2 calibrate'")
    p.add_argument("--no-estimator", action="store_true", help="leave out the estimator features (faster)")
    p.add_argument(
        "--workers",
        type=int,
        default=0,
        help="processes reading and extracting logs in parallel (default 0: one per CPU core)",
    )
    add_dask_argument(p)
    p.add_argument(
        "--json", action="store_true", help='print {"out", "rows", "columns", "missing", "warnings"} as JSON'
    )
    add_map_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..cluster import check_address
    from ..features import feature_table_of_files, log_names, table_format, write_table
    from ..logs import collect_logs
    from ..rigfile import read_rig_file

    table_format(args.out, "--out")  # before the work, not after it
    dask = check_address(args.dask)
    if args.out.is_dir():
        raise InputError(f"--out {args.out} is a directory")
    paths = collect_logs(args.logs)
    params = None
    if args.params is not None:
        params, _ = read_rig_file(args.params)
    if args.workers < 0:
        raise InputError(f"--workers must be >= 0; got {args.workers}")
    workers = args.workers or (os.cpu_count() or 1)
    # each worker holds one log at a time
    df = feature_table_of_files(
        paths,
        log_names(paths),
        mapping=args.mapping,
        workers=workers,
        estimator=not args.no_estimator,
        model=args.model,
        params=params,
        progress=len(paths) > 20 and not args.json,
        dask=dask,
    )
    write_table(df, args.out, "--out")
    for name, gone in df.attrs["missing"].items():
        log.info("%s: no %s signals (their features are NaN)", name, ", ".join(gone))
    for name, notes in df.attrs["warnings"].items():
        for n in notes:
            log.warning("%s: %s", name, n)
    if args.json:
        print(
            json.dumps(
                {
                    "out": str(args.out),
                    "rows": int(len(df)),
                    "columns": list(df.columns),
                    "missing": df.attrs["missing"],
                    "warnings": df.attrs["warnings"],
                }
            )
        )
    else:
        print(f"{len(df)} run(s) x {len(df.columns)} columns -> {args.out}")
    return 0
