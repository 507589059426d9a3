"""``aero2 predict``: which motor, what kind of fault, how many blades, how severe -- per log.

Logs are judged by :func:`pipeline.classify.predict_logs`; a labelled feature table (``aero2 train
--table``) is scored instead (:func:`pipeline.classify.evaluate`), with ``--metrics`` and ``--figures``.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError
from ._common import add_map_argument

__all__ = ["register", "run"]


def register(sub) -> None:
    p = sub.add_parser(
        "predict",
        help="diagnose logs with the trained classifier: location, kind, blades and gamma per motor",
        description="Judge each log (MCAP, MAT, CSV or Parquet; a directory means every log in it) with the "
        "diagnosis model (default: the one shipped with aero2): the fault's location (none, motor0, "
        "motor1, both, or unknown for a log unlike the training set), its kind, per motor the broken "
        "blades, gamma and the broken blade's index, per window too. Given a labelled feature table "
        "(aero2 train --table) instead, score the model on it (--metrics, --figures).",
    )
    p.add_argument("inputs", nargs="+", metavar="LOG|DIR|TABLE", help="logs, directories, or one feature table")
    p.add_argument("--model", type=Path, help="model file (.skops) from 'aero2 train' (default: the shipped model)")
    p.add_argument("--params", type=Path, help="rig file (YAML) from 'aero2 calibrate' for the log's rig")
    p.add_argument("--json", action="store_true", help="print one JSON object per log (one per line)")
    p.add_argument("--metrics", type=Path, help="with a feature table: write the held-out scores (JSON) here")
    p.add_argument(
        "--figures",
        type=Path,
        help="with a feature table: write the confusion matrices and the feature ranking (PNG) into this directory",
    )
    p.add_argument(
        "--healthy",
        type=Path,
        metavar="TABLE",
        help="with a feature table and --metrics: a table of extra healthy runs (aero2 train --scenario healthy "
        "--table) scored for false alarms",
    )
    add_map_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..classify import load_model, predict_logs, read_feature_table
    from ..logs import collect_logs
    from ..rigfile import read_params

    if args.metrics is not None and args.metrics.suffix.lower() != ".json":
        raise InputError(f"--metrics must end in .json; got {args.metrics.name!r}")
    model = load_model(args.model)
    params = read_params(args.params)
    table = None
    if len(args.inputs) == 1 and Path(args.inputs[0]).suffix.lower() in (".parquet", ".pq", ".csv"):
        table = read_feature_table(args.inputs[0])
    if table is not None:
        return _score(model, table, args)
    if args.metrics is not None or args.figures is not None or args.healthy is not None:
        raise InputError(
            "--metrics, --figures and --healthy score a labelled feature table (aero2 train --table); got logs"
        )
    paths = collect_logs(args.inputs)
    results = predict_logs(paths, model, params=params, mapping=args.mapping)
    for r in results:
        print(json.dumps(r.to_dict()) if args.json else r.summary())
    return 0


def _score(model, table, args) -> int:
    from .._io import atomic_write, json_safe
    from ..classify import evaluate, evaluation_figures, read_feature_table

    healthy = None
    if args.healthy is not None:
        healthy = read_feature_table(args.healthy)
        if healthy is None:
            raise InputError(
                f"--healthy must be a feature table (aero2 train --scenario healthy --table); got {args.healthy}"
            )
    ev = evaluate(model, table, healthy=healthy)
    doc = json_safe(ev.metrics())
    if args.metrics is not None:
        with atomic_write(args.metrics, "w") as f:
            json.dump(doc, f, indent=1)
    if args.figures is not None:
        import matplotlib.pyplot as plt

        args.figures.mkdir(parents=True, exist_ok=True)
        for name, fig in evaluation_figures(ev).items():
            with atomic_write(args.figures / f"{name}.png") as f:
                fig.savefig(f, format="png", dpi=100)
            plt.close(fig)
    if args.json:
        print(json.dumps(doc["sets"]))
    else:
        for name, h in doc["sets"].items():
            print(
                f"{name:6s} location {h['location_accuracy']:.3f} (macro-F1 {h['location_macro_f1']:.3f}), kind "
                f"{h['kind_accuracy']:.3f}, blades exact {h['blades_exact_motor0']:.3f}/"
                f"{h['blades_exact_motor1']:.3f}, "
                f"gamma MAE {h['gamma_mae_motor0']:.3f}/{h['gamma_mae_motor1']:.3f}, healthy called faulty "
                f"{h['healthy_called_faulty']}/{h['healthy_runs']}, unknown {h['unknown']}, "
                f"paper {h['paper_correct']}/{h['paper_runs']}"
            )
    return 0
