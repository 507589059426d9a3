"""``aero2 train``: a diagnosis model from a feature table, labelled logs, or a simulated design.

The work is :mod:`pipeline.classify` (:func:`~pipeline.classify.train_model`,
:func:`~pipeline.classify.table_from_logs`, :func:`~pipeline.classify.simulate_table`).
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError
from ._common import add_map_argument

__all__ = ["register", "run"]


def register(sub) -> None:
    p = sub.add_parser(
        "train",
        help="train the diagnosis model (location, kind, blades, gamma) on labelled logs or a simulated set",
        description="Train the classifier of 'aero2 predict' on a feature table (.parquet/.csv from an "
        "earlier --table), on labelled logs (labels from each log's metadata, or --labels CSV), or on "
        "a designed simulated set (--scenario train --runs N). One model per signal set (full, motor, "
        "state); see docs/classifier.md.",
    )
    p.add_argument("inputs", nargs="*", metavar="TABLE|LOG|DIR", help="a feature table, or logs / directories")
    p.add_argument("--out", type=Path, help="model file to write (.skops)")
    p.add_argument(
        "--labels",
        type=Path,
        help="CSV of labels for the logs (columns: log, blades0, blades1, gamma0, gamma1, blade_index0, blade_index1)",
    )
    p.add_argument(
        "--scenario",
        choices=("train", "heldout", "healthy"),
        help="simulate this designed set instead of inputs (healthy: healthy runs of the held-out conditions, the "
        "false-alarm check of predict --healthy)",
    )
    p.add_argument("--runs", type=int, default=600, help="runs of --scenario (default 600)")
    p.add_argument("--seed", type=int, default=0, help="seed of --scenario (default 0)")
    p.add_argument("--duration", type=float, default=30.0, help="seconds per run of --scenario (default 30)")
    p.add_argument("--table", type=Path, help="also write the feature table trained on (.parquet or .csv)")
    p.add_argument("--params", type=Path, help="rig file (YAML) from 'aero2 calibrate': simulate and judge that rig")
    p.add_argument("--sets", default="full,motor,state", help="signal sets to train (default full,motor,state)")
    p.add_argument("--workers", type=int, default=0, help="processes (default 0: one per CPU core)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    add_map_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..classify import SIGNAL_SETS, read_label_csv, save_model, simulate_table, table_from_logs, train_model
    from ..classify.training import read_feature_table
    from ..features import table_format, write_table
    from ..logs import collect_logs
    from ..rigfile import read_params
    from ..simulation import design_runs

    if args.out is None and args.table is None:
        raise InputError("--out MODEL.skops is needed (or --table alone to only build the feature table)")
    if args.out is not None and args.out.suffix.lower() != ".skops":
        raise InputError(f"--out must end in .skops; got {args.out.name!r}")
    if args.table is not None:
        table_format(args.table, "--table")
    sets = tuple(s.strip() for s in args.sets.split(",") if s.strip())
    bad = [s for s in sets if s not in SIGNAL_SETS]
    if bad or not sets:
        raise InputError(f"--sets must name some of {', '.join(SIGNAL_SETS)}; got {args.sets!r}")
    if args.workers < 0:
        raise InputError(f"--workers must be >= 0; got {args.workers}")
    params = read_params(args.params)
    if args.scenario:
        if args.inputs:
            raise InputError("give either --scenario or inputs, not both")
        design = design_runs(args.scenario, args.runs, args.seed, args.duration)
        table = simulate_table(design, params=params, workers=args.workers, progress=not args.json)
        source = f"--scenario {args.scenario} --runs {args.runs} --seed {args.seed} --duration {args.duration:g}"
    elif not args.inputs:
        raise InputError("nothing to train on: give a feature table, logs, or --scenario")
    elif (
        len(args.inputs) == 1
        and Path(args.inputs[0]).suffix.lower() in (".parquet", ".pq", ".csv")
        and (read_feature_table(args.inputs[0]) is not None)
    ):
        table = read_feature_table(args.inputs[0])
        source = str(args.inputs[0])
    else:
        paths = collect_logs(args.inputs)
        labels = read_label_csv(args.labels) if args.labels else None
        table = table_from_logs(
            paths, labels=labels, params=params, mapping=args.mapping, workers=args.workers or 1, progress=not args.json
        )
        source = f"{len(paths)} log(s)" + (f", labels {args.labels}" if args.labels else "")
    if args.table is not None:
        write_table(table, args.table, "--table")
    summary = {"table": str(args.table) if args.table else None, "rows": int(len(table)), "trained_on": source}
    if args.out is not None:
        info = {"trained_on": source, "params": str(args.params) if args.params else None}
        model = train_model(table, sets=sets, info=info)
        save_model(model, args.out)
        summary.update(
            out=str(args.out),
            runs=model.info["runs"],
            sets=list(sets),
            fault_threshold=model.info["fault_threshold"],
            locations=model.info["locations"],
            cv=model.info["cv"],
        )
    if args.json:
        print(json.dumps(summary))
    else:
        if args.table is not None:
            print(f"{summary['rows']} rows -> {args.table}")
        if args.out is not None:
            print(f"model ({', '.join(sets)}) trained on {summary['runs']} runs ({source}) -> {args.out}")
            for name, cv in model.info["cv"].items():
                print(
                    f"  {name:6s} grouped {cv['folds']}-fold CV location accuracy {cv['location_accuracy']:.3f} "
                    f"(macro-F1 {cv['location_macro_f1']:.3f})"
                )
    return 0
