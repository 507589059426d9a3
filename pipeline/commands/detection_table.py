"""``aero2 detection-table --out reports/detection.json``: false alarms against detections of ``aero2 diagnose``.

Simulates healthy and faulty runs on rigs with stiction, slow rotors and +-15 % variation (PD or
LQI; square, step or sine references), diagnoses each as ``aero2 diagnose`` would, and writes the
table (:mod:`pipeline.detection_table`) as JSON; ``--real DIR`` adds a folder of real healthy logs.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .._io import atomic_write, check_writable
from ..errors import InputError

__all__ = ["register"]


def _folder_or_none(text: str) -> Path | None:
    """A folder argument; an empty string (a params.yaml entry left blank) means none."""
    return Path(text) if text.strip() else None


def register(sub) -> None:
    p = sub.add_parser(
        "detection-table",
        help="false alarms per hour and detection rate / delay per fault size of 'aero2 diagnose' on simulated "
        "rigs with real-rig effects (JSON)",
        description="Simulate healthy and faulty runs on hardware plants with stiction, slow rotors and +-15 %% "
        "parameter variation (PD or LQI; square, step or sine references; faults of gamma 0.1-0.7 on either "
        "or both motors), diagnose each as 'aero2 diagnose' does from what a lab logs, and write false alarms "
        "per hour and, per gamma, detection rate, delay, wrong-motor alarms and |gamma_hat - gamma|.",
    )
    p.add_argument("--healthy", type=int, default=24, help="healthy runs (default 24)")
    p.add_argument("--faulty", type=int, default=24, help="faulty runs, cycling through the fault sizes (default 24)")
    p.add_argument("--seed", type=int, default=7, help="seed of the healthy runs; the faulty ones use seed + 1")
    p.add_argument("--duration", type=float, default=60.0, help="seconds per run (default 60; > 45 with faults)")
    p.add_argument(
        "--real",
        type=_folder_or_none,
        metavar="DIR",
        help="folder of real healthy logs, each diagnosed as 'aero2 diagnose' does ('' = none)",
    )
    p.add_argument("--workers", type=int, default=0, help="processes (default 0: one per core)")
    p.add_argument("--out", type=Path, required=True, help="JSON file to write")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..detection_table import detection_table

    if args.out.suffix.lower() != ".json":
        raise InputError(f"--out must end in .json; got {args.out.name!r}")
    check_writable(args.out)
    if args.workers < 0:
        raise InputError(f"--workers must be >= 0; got {args.workers}")
    if not math.isfinite(args.duration):
        raise InputError(f"--duration must be a number of seconds; got {args.duration}")
    doc = detection_table(
        args.healthy, args.faulty, seed=args.seed, duration=args.duration, real=args.real, workers=args.workers or None
    )
    with atomic_write(args.out, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    sim = doc["simulated"]
    rates = ", ".join(f"{r['gamma']:g}: {r['detected']}/{r['faulty_motors']}" for r in doc["faults"])
    print(
        f"detection table -> {args.out} ({sim['runs']} healthy runs, {sim['hours']:.2f} h, {sim['false_alarms']} false "
        f"alarms; detected per gamma {rates or '-'}; smallest gamma detected reliably: "
        f"{'none' if doc['smallest_reliable'] is None else format(doc['smallest_reliable'], 'g')})"
    )
    return 0
