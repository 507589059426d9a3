"""``aero2 simulate``: one simulated run, or a named scenario set, written as logs.

The work is :func:`pipeline.simulation.simulate_logs`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from aero2sim.control import CONTROLLER_KINDS
from aero2sim.faults import LOE_PROFILES, PATTERNS, SENSOR_FAULT_KINDS, SensorFault
from aero2sim.params import PLANT_MODELS as MODELS
from aero2sim.scenarios import REFERENCES, SCENARIO_SETS

from .._io import check_writable
from ..errors import InputError
from ._common import add_dask_argument

__all__ = ["register", "run", "check_arguments", "DEFAULTS", "SET_FIXES"]

DEFAULT_RUNS = 20


def _pair(kind, lo, hi, what: str, example: str):
    """Type of ``--gamma`` / ``--blades``: exactly one value per motor (motor0, motor1), each in ``lo..hi``."""

    def parse(text: str):
        parts = [p.strip() for p in text.split(",")]
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(
                f"give one value per motor, motor0,motor1 (e.g. {example} for motor0 only); got {text!r}"
            )
        try:
            vals = tuple(kind(p) for p in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected two {what}, got {text!r}") from None
        if not all(lo <= v <= hi for v in vals):
            raise argparse.ArgumentTypeError(f"each value must lie in {lo:g}..{hi:g}; got {text!r}")
        return vals

    parse.__name__ = f"{kind.__name__} pair"
    return parse


def _number(kind, lo: float | None = None, hi: float | None = None, *, open_lo: bool = False):
    """Type of a number option in ``lo..hi`` (``open_lo``: greater than ``lo``)."""

    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a {'whole ' if kind is int else ''}number, got {text!r}"
            ) from None
        if lo is not None and (v <= lo if open_lo else v < lo):
            raise argparse.ArgumentTypeError(f"must be {'>' if open_lo else '>='} {lo:g}; got {text!r}")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(f"must be <= {hi:g}; got {text!r}")
        return v

    parse.__name__ = kind.__name__
    return parse


def _sensor_fault(text: str) -> SensorFault:
    parts = text.split(":")
    if len(parts) not in (3, 4):
        raise argparse.ArgumentTypeError(f"expected SIGNAL:KIND:VALUE[:ONSET], got {text!r}")
    if parts[1] not in SENSOR_FAULT_KINDS:
        raise argparse.ArgumentTypeError(
            f"sensor fault kind must be one of {', '.join(SENSOR_FAULT_KINDS)}; got {parts[1]!r}"
        )
    try:
        return SensorFault(parts[0], parts[1], float(parts[2]), float(parts[3]) if len(parts) == 4 else 0.0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"VALUE and ONSET must be numbers, got {text!r}") from None


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate runs of the Aero 2 and write them as logs",
        description="Simulate one run (--out FILE) or a named scenario set (--scenario NAME --out DIR). "
        "The log format follows the suffix: .mcap (default for sets), .csv or .parquet.",
    )
    p.add_argument("--out", required=True, help="output file (one run) or directory (--scenario)")
    p.add_argument(
        "--scenario",
        choices=SCENARIO_SETS,
        help="named set: 'paper' = the paper's five propeller conditions; 'random' = --runs random "
        "faulty/healthy runs for training; 'fig7' = the paper's Fig. 7 (Gamma = [0.7, 0.7] at "
        "10 s on the paper model, square wave) without and with accommodation, plus fig7.png",
    )
    p.add_argument("--runs", type=_number(int, 1), help=f"number of runs of --scenario random (default {DEFAULT_RUNS})")
    p.add_argument(
        "--format",
        choices=("mcap", "parquet", "csv"),
        help="log format of the files a --scenario set writes (default mcap; one run's follows --out's suffix)",
    )
    p.add_argument("--duration", type=_number(float, 0.0, open_lo=True), default=60.0, help="seconds (default 60)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    p.add_argument("--model", choices=MODELS, help="plant model (default hardware; paper for --scenario fig7)")
    p.add_argument(
        "--controller",
        choices=CONTROLLER_KINDS,
        help="lqi = LQR + feedforward + integral (default); lqr_ff = the paper's LQR with reference "
        "feedforward (default of --scenario fig7); lqr = the paper's U = K(r - x); pd = Quanser's PD lab "
        "controller; off = open loop",
    )
    p.add_argument(
        "--reference",
        choices=REFERENCES,
        help="square: pitch +-20 deg every 10 s, yaw +-45 deg every 12.5 s (default); freedecay: open loop release",
    )
    p.add_argument(
        "--gamma",
        type=_pair(float, 0.0, 1.0, "numbers", "0.5,0"),
        metavar="G0,G1",
        help="loss of effectiveness of motor0,motor1, each 0..1 (e.g. 0.5,0)",
    )
    p.add_argument(
        "--onset", type=_number(float, 0.0), help="start of the --gamma fault [s] (default 0), before --duration"
    )
    p.add_argument("--profile", choices=LOE_PROFILES, help="time shape of --gamma (default abrupt)")
    p.add_argument(
        "--blades",
        type=_pair(int, 0, 8, "whole numbers (broken-blade counts)", "1,0"),
        metavar="N0,N1",
        help="broken blades of motor0,motor1, each 0..8 (e.g. 1,0); present from t = 0",
    )
    p.add_argument(
        "--pattern",
        choices=PATTERNS,
        help="spread = as evenly round the rotor as the count allows (default); adjacent = side by side",
    )
    p.add_argument(
        "--break-fraction",
        type=_number(float, 0.0, 1.0),
        help="share of each broken blade's span lost, 0..1 (default 0.5)",
    )
    p.add_argument(
        "--sensor-fault",
        type=_sensor_fault,
        action="append",
        default=[],
        metavar="SIGNAL:KIND:VALUE[:ONSET]",
        help="e.g. pitch:bias:0.02:30 (repeatable)",
    )
    p.add_argument(
        "--variation", type=_number(float, 0.0, 0.9), help="relative spread of plant parameters (0.1 = 10%%; default 0)"
    )
    p.add_argument("--noise", type=_number(float, 0.0), help="sensor noise multiplier (default 1)")
    p.add_argument(
        "--gust", type=_number(float, 0.0, 10.0), default=0.0, help="disturbance torque SD [N m] (default 0)"
    )
    p.add_argument("--params", type=Path, help="hardware parameter file (YAML) from 'aero2 calibrate'")
    p.add_argument("--no-saturate", action="store_true", help="do not saturate commands at +-24 V")
    p.add_argument(
        "--accommodate",
        action="store_true",
        help="close the loop with the fault estimator and accommodation (paper eq. 19)",
    )
    p.add_argument(
        "--estimate",
        action="store_true",
        help="run the fault estimator and detector online; log gamma0, gamma1 and detected",
    )
    p.add_argument(
        "--baseline",
        type=_window,
        metavar="T0,T1",
        help="healthy window [s] the estimator calibrates its model in (needed when the plant "
        "differs from the model, e.g. --variation > 0); default none",
    )
    p.add_argument(
        "--workers",
        type=_number(int, 0),
        default=0,
        help="processes for a batch (default: up to the CPU count, at most 4)",
    )
    add_dask_argument(p)
    p.add_argument(
        "--chunk",
        type=int,
        default=32,
        help="runs per Dask task (with --dask), and the most per local task (default 32)",
    )
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=run)


def _window(text: str) -> tuple[float, float]:
    try:
        vals = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected T0,T1 in seconds, got {text!r}") from None
    if len(vals) != 2 or not 0 <= vals[0] < vals[1]:
        raise argparse.ArgumentTypeError(f"expected a window T0,T1 with 0 <= T0 < T1, got {text!r}")
    return vals


#: Defaults of the options that apply to some runs only: None on the command line means "not given",
#: so that giving one where it does not apply is an error instead of being silently ignored.
DEFAULTS = {
    "runs": DEFAULT_RUNS,
    "format": "mcap",
    "reference": "square",
    "variation": 0.0,
    "noise": 1.0,
    "gamma": (0.0, 0.0),
    "onset": 0.0,
    "profile": "abrupt",
    "blades": (0, 0),
    "pattern": "spread",
    "break_fraction": 0.5,
}
#: Options each named set fixes itself (see pipeline.simulation.scenarios), and why.
SET_FIXES = {
    "paper": (("gamma", "onset", "profile", "blades", "sensor_fault"), "its five propeller conditions fix the faults"),
    "fig7": (
        ("gamma", "onset", "profile", "blades", "pattern", "break_fraction", "sensor_fault"),
        "Fig. 7 fixes Gamma = [0.7, 0.7] at 10 s",
    ),
    "random": (
        ("gamma", "onset", "profile", "blades", "pattern", "break_fraction", "sensor_fault", "reference")
        + ("variation", "noise"),
        "it draws each run's faults, reference, parameter variation and noise",
    ),
}


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def check_arguments(args: argparse.Namespace) -> dict:
    """The simulation's settings from ``args``, after refusing every inconsistent combination.

    An option that would be ignored (a fault option with a named ``--scenario`` set, ``--runs``
    without ``--scenario random``, ``--onset`` without ``--gamma``...) or that contradicts another
    (a fault starting after the run ends, which would label a healthy run faulty) is an
    :class:`~pipeline.errors.InputError`: one line, exit 2. Returns the options with their defaults.
    """
    given = {k for k in DEFAULTS if getattr(args, k) is not None}
    if args.sensor_fault:
        given.add("sensor_fault")
    v = {k: (getattr(args, k) if k in given else d) for k, d in DEFAULTS.items()}
    s = args.scenario
    if s is None:
        for k in ("runs", "format"):
            if k in given:
                why = "--scenario random only" if k == "runs" else "--scenario sets; one run's follows --out's suffix"
                raise InputError(f"{_flag(k)} applies to {why}")
        if not any(g > 0 for g in v["gamma"]):
            for k in ("onset", "profile"):
                if k in given:
                    raise InputError(
                        f"{_flag(k)} shapes the loss of effectiveness of --gamma, and no --gamma > 0 is given "
                        "(broken blades, --blades, are present from t = 0)"
                    )
        elif v["onset"] >= args.duration:
            raise InputError(
                f"--onset {v['onset']:g} s is not before the end of the run (--duration {args.duration:g} s): "
                "the fault would never start, yet the run would be labelled faulty"
            )
        if not any(v["blades"]) and {"pattern", "break_fraction"} & given:
            k = "pattern" if "pattern" in given else "break_fraction"
            raise InputError(f"{_flag(k)} describes broken blades, and no --blades > 0 is given")
        for f in args.sensor_fault:
            if f.onset >= args.duration:
                raise InputError(
                    f"--sensor-fault {f.signal}:{f.kind} starts at {f.onset:g} s, not before the end of the run "
                    f"(--duration {args.duration:g} s)"
                )
    else:
        fixed, why = SET_FIXES.get(s, ((), ""))
        for k in fixed:
            if k in given:
                raise InputError(f"{_flag(k)} does not apply to --scenario {s}: {why}")
        if "runs" in given and s not in ("random", "train", "heldout"):
            raise InputError(f"--runs applies to --scenario random, train, heldout only; --scenario {s} has its own")
    if args.baseline is not None and not (args.estimate or args.accommodate or s == "fig7"):
        raise InputError("--baseline is the online estimator's window: add --estimate or --accommodate")
    model = args.model or ("paper" if s == "fig7" else "hardware")
    if args.params is not None and model != "hardware":
        raise InputError(f"--params describe the hardware plant; --model {model} does not use them")
    if v["reference"] == "freedecay" and args.controller not in (None, "off"):
        raise InputError(f"--reference freedecay runs open loop; --controller {args.controller} would be ignored")
    return v


def run(args) -> int:
    from ..rigfile import read_params
    from ..simulation import check_output, simulate_logs

    out = check_output(args.out, args.scenario)
    v = check_arguments(args)
    check_writable(out if args.scenario is None else out / f"run.{v['format']}", "--out")
    if args.chunk < 1:
        raise InputError(f"--chunk must be at least 1; got {args.chunk}")
    params = read_params(args.params)
    result = simulate_logs(
        out,
        args.scenario,
        duration=args.duration,
        fmt=v["format"],
        model=args.model,
        controller=args.controller,
        params=params,
        saturate=not args.no_saturate,
        accommodate=args.accommodate,
        estimate=args.estimate,
        baseline=args.baseline,
        workers=args.workers,
        dask=args.dask,
        chunk=args.chunk,
        runs=v["runs"],
        seed=args.seed,
        reference=v["reference"],
        variation=v["variation"],
        noise=v["noise"],
        gust=args.gust,
        gamma=v["gamma"],
        onset=v["onset"],
        profile=v["profile"],
        blades=v["blades"],
        pattern=v["pattern"],
        break_fraction=v["break_fraction"],
        sensor_faults=args.sensor_fault,
    )
    summary = result.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        for item in summary["runs"]:
            est = (
                "" if "gamma_hat" not in item else f", estimated {item['gamma_hat'][0]:.3f},{item['gamma_hat'][1]:.3f}"
            )
            print(
                f"{item['file']}: {item['scenario']} (seed {item['seed']}), fault {item['location']}, "
                f"gamma {item['gamma'][0]:.3f},{item['gamma'][1]:.3f}{est}"
            )
        if result.figure is not None:
            print(f"{result.figure}: estimates and tracking without / with accommodation")
    return 0
