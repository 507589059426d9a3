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

from ..errors import InputError
from ._common import add_dask_argument

__all__ = ["register", "run"]


def _pair(kind):
    def parse(text: str):
        parts = [p.strip() for p in text.split(",")]
        if len(parts) == 1:
            parts = parts * 2
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(f"expected one value or two separated by a comma, got {text!r}")
        try:
            return tuple(kind(p) for p in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {kind.__name__} values, got {text!r}") from None

    parse.__name__ = f"{kind.__name__} pair"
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
    p.add_argument("--runs", type=int, default=20, help="number of runs of --scenario random (default 20)")
    p.add_argument(
        "--format",
        choices=("mcap", "parquet", "csv"),
        default="mcap",
        help="log format of the files a --scenario set writes (default mcap)",
    )
    p.add_argument("--duration", type=float, default=60.0, help="seconds (default 60)")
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
        default="square",
        help="square: pitch +-20 deg every 10 s, yaw +-45 deg every 12.5 s (default); freedecay: open loop release",
    )
    p.add_argument(
        "--gamma", type=_pair(float), default=(0.0, 0.0), metavar="G0,G1", help="loss of effectiveness per motor, 0..1"
    )
    p.add_argument("--onset", type=float, default=0.0, help="fault start [s] (default 0)")
    p.add_argument("--profile", choices=LOE_PROFILES, default="abrupt", help="time shape of --gamma")
    p.add_argument("--blades", type=_pair(int), default=(0, 0), metavar="N0,N1", help="broken blades per motor, 0..8")
    p.add_argument(
        "--pattern",
        choices=PATTERNS,
        default="spread",
        help="spread = as evenly round the rotor as the count allows; adjacent = side by side",
    )
    p.add_argument("--break-fraction", type=float, default=0.5, help="share of each broken blade's span lost")
    p.add_argument(
        "--sensor-fault",
        type=_sensor_fault,
        action="append",
        default=[],
        metavar="SIGNAL:KIND:VALUE[:ONSET]",
        help="e.g. pitch:bias:0.02:30 (repeatable)",
    )
    p.add_argument("--variation", type=float, default=0.0, help="relative spread of plant parameters (0.1 = 10%%)")
    p.add_argument("--noise", type=float, default=1.0, help="sensor noise multiplier (default 1)")
    p.add_argument("--gust", type=float, default=0.0, help="disturbance torque SD [N m] (default 0)")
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
        "--workers", type=int, default=0, help="processes for a batch (default: up to the CPU count, at most 4)"
    )
    add_dask_argument(p)
    p.add_argument("--chunk", type=int, default=32, help="runs per Dask task (with --dask; default 32)")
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


def run(args) -> int:
    from ..rigfile import read_params
    from ..simulation import check_output, simulate_logs

    out = check_output(args.out, args.scenario)
    if args.chunk < 1:
        raise InputError(f"--chunk must be at least 1; got {args.chunk}")
    params = read_params(args.params)
    result = simulate_logs(
        out,
        args.scenario,
        duration=args.duration,
        fmt=args.format,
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
        runs=args.runs,
        seed=args.seed,
        reference=args.reference,
        variation=args.variation,
        noise=args.noise,
        gust=args.gust,
        gamma=args.gamma,
        onset=args.onset,
        profile=args.profile,
        blades=args.blades,
        pattern=args.pattern,
        break_fraction=args.break_fraction,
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
