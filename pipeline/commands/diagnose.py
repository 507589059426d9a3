"""``aero2 diagnose LOG``: estimate each rotor's loss of effectiveness in a log and decide fault / no fault.

Reads any log :func:`pipeline.logs.read_run` reads (state and command topics
suffice), runs the fault estimator (:class:`aero2sim.estimation.AugmentedKalmanFilter`,
configured for the plant model by :meth:`~aero2sim.estimation.AugmentedKalmanFilter.for_model`)
and the detector (:class:`aero2sim.estimation.FaultDetector`) over the whole log,
and prints per motor the final estimate, its mean and max after the warm-up,
whether a fault was detected and when. ``--write OUT`` writes a copy of the log
with the estimates on ``/aero2/diagnosis`` (``gamma0``, ``gamma1``, ``detected``).

Model uncertainty: a gain error of the model is indistinguishable from a fault,
so on the hardware model without a calibrated rig (``--params``) the estimate is
taken relative to a healthy stretch at the start of the log (``--baseline``, by
default the first 10 s, at most a third of the log); a log faulty from its start
then needs ``--params`` (or ``--baseline none``). ``docs/estimator.md`` has the numbers.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from aero2sim.params import PLANT_MODELS as MODELS

from ..errors import InputError
from ._common import add_map_argument

__all__ = ["register"]

log = logging.getLogger("pipeline")


def _baseline(text: str):
    t = text.strip().lower()
    if t in ("auto", "none"):
        return t
    parts = t.split(",")
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected auto, none or T0,T1 in seconds; got {text!r}") from None
    if len(vals) != 2 or not 0 <= vals[0] < vals[1]:
        raise argparse.ArgumentTypeError(f"expected a window T0,T1 with 0 <= T0 < T1; got {text!r}")
    return vals


def register(sub) -> None:
    p = sub.add_parser(
        "diagnose",
        help="estimate each rotor's loss of effectiveness in a log; fault detected yes/no",
        description="Run the fault estimator and detector over a log (MCAP, MAT, CSV or Parquet; state and "
        "command signals suffice) and report per motor the estimated loss of effectiveness "
        "gamma (0 healthy .. 1 dead), whether a fault was detected and when.",
    )
    p.add_argument("log", metavar="LOG", help="log file")
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON object: {"verdict": "healthy"|"fault"|"unreliable", "reason", "faulty", '
        '"motor0": {"gamma", "gamma_mean", "gamma_max", "detected", "detection_time", "driven", "gamma_model", '
        '"allowance"}, "motor1": {...}, "baseline", "reference", ...}',
    )
    p.add_argument(
        "--write",
        metavar="OUT",
        type=Path,
        help="write a copy of the log with /aero2/diagnosis (gamma0, gamma1, detected); "
        "the format follows the suffix (.mcap, .csv, .parquet)",
    )
    p.add_argument(
        "--model",
        choices=MODELS,
        help="plant model the estimator assumes (default: the log's own model if it names one, "
        "else hardware, i.e. a real rig)",
    )
    p.add_argument(
        "--params",
        type=Path,
        help="rig file (YAML) from 'aero2 calibrate': the rig's constants and its healthy reference",
    )
    p.add_argument(
        "--baseline",
        type=_baseline,
        default="auto",
        metavar="auto|none|T0,T1",
        help="healthy window [s from the log's start] the estimate is relative to: auto = a third to a half "
        "of the log (until both rotors have worked) for the hardware model without --params, else none; "
        "none = relative to the model",
    )
    add_map_argument(p)
    p.set_defaults(func=run)


def _model_of(run, requested: str | None) -> str:
    if requested:
        return requested
    return run.meta.model if run.meta.model in MODELS else "hardware"


def run(args) -> int:
    from ..diagnosis import diagnose_run
    from ..logs import read_run, write_run
    from ..rigfile import read_reference, read_rig_file
    from ..run import Run

    if args.write is not None and args.write.suffix.lower() not in (".mcap", ".csv", ".parquet", ".pq"):
        raise InputError(f"--write must end in .mcap, .csv or .parquet; got {args.write.name!r}")
    params, reference = (None, None) if args.params is None else (read_rig_file(args.params)[0], None)
    if args.params is not None:
        reference = read_reference(args.params)
    r = read_run(args.log, args.mapping) if args.mapping else read_run(args.log)
    model = _model_of(r, args.model)
    if params is not None and model != "hardware":
        log.warning("--params describe the hardware plant; model %r does not use them", model)
    rd = diagnose_run(r, model=model, params=params, baseline=args.baseline, reference=reference)
    diag = rd.diagnosis
    summary = diag.summary(0)
    for m in range(2):  # an undriven motor keeps its prior (0): nothing was learned about it
        summary[f"motor{m}"]["driven"] = m not in rd.undriven
        summary[f"motor{m}"]["gamma_model"] = rd.gamma_model[m]
        summary[f"motor{m}"]["allowance"] = None if rd.reference is None else rd.reference.allowance[m]
    out = {
        "verdict": rd.verdict,
        "reason": rd.reason,
        "faulty": rd.faulty,
        **summary,
        "file": str(args.log),
        "model": model,
        "baseline": rd.baseline,
        "reference": None if rd.reference is None else rd.reference.to_dict(),
        "warmup_s": diag.warmup,
        "duration_s": float(r.t[-1] - r.t[0]),
        "sample_rate_hz": r.meta.sample_rate,
        "warnings": list(r.warnings) + rd.warnings,
    }
    if args.write is not None:
        d = r.data.copy()
        d["gamma0"], d["gamma1"] = diag.gamma_hat[0, :, 0], diag.gamma_hat[0, :, 1]
        d["detected"] = diag.detected_signal[0]
        written = write_run(Run(d, r.meta, r.labels, list(r.warnings)), args.write)
        out["written"] = str(written)
    if args.json:
        print(json.dumps(out))
        return 0
    base = (
        "the model"
        if out["baseline"] is None
        else f"the healthy window {out['baseline'][0]:g}-{out['baseline'][1]:g} s"
    )
    print(f"{args.log}: {rd.verdict.upper()} -- {rd.reason}")
    print(f"  model {model}, gamma relative to {base}, summary after {diag.warmup:g} s")
    for m in range(2):
        s = out[f"motor{m}"]
        if not s["driven"]:
            print(f"  motor{m}: not driven in this log (no estimate)")
            continue
        when = "" if s["detection_time"] is None else f" at {s['detection_time']:.2f} s"
        print(
            f"  motor{m}: gamma {s['gamma']:.3f} (mean {s['gamma_mean']:.3f}, max {s['gamma_max']:.3f}), "
            f"fault {'DETECTED' + when if s['detected'] else 'not detected'}"
        )
    for w in rd.warnings:
        print(f"  note: {w}")
    if rd.verdict == "healthy":
        print(
            "  note: the estimator sees a loss of effectiveness from about 0.3 on a real rig; a broken blade "
            "costs a rotor about a tenth of its thrust and shows as vibration: 'aero2 predict' (the classifier) "
            "is the tool for blade breaks"
        )
    if "written" in out:
        print(f"  wrote {out['written']}")
    return 0
