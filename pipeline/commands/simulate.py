"""``aero2 simulate``: one simulated run, or a named scenario set, written as logs."""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path

import numpy as np

from aero2sim.faults import LOE_PROFILES, PATTERNS, SENSOR_FAULT_KINDS, SensorFault
from aero2sim.scenarios import REFERENCES, Scenario, paper_scenarios, random_scenarios
from aero2sim.simulate import MODELS, simulate

from ..errors import InputError
from ..rigfile import read_params
from ..run import runs_from_simulation

__all__ = ["register", "run", "SCENARIO_SETS"]

log = logging.getLogger("pipeline")

SCENARIO_SETS = ("paper", "random", "fig7")
#: the paper's Fig. 7: Gamma = [0.7, 0.7] abrupt at 10 s, square-wave reference, paper model
FIG7_GAMMA, FIG7_ONSET = (0.7, 0.7), 10.0
_SUFFIXES = (".mcap", ".csv", ".parquet")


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
        raise argparse.ArgumentTypeError(f"sensor fault kind must be one of {', '.join(SENSOR_FAULT_KINDS)}; "
                                         f"got {parts[1]!r}")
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
    p.add_argument("--scenario", choices=SCENARIO_SETS,
                   help="named set: 'paper' = the paper's five propeller conditions; 'random' = --runs random "
                        "faulty/healthy runs for training; 'fig7' = the paper's Fig. 7 (Gamma = [0.7, 0.7] at "
                        "10 s on the paper model, square wave) without and with accommodation, plus fig7.png")
    p.add_argument("--runs", type=int, default=20, help="number of runs of --scenario random (default 20)")
    p.add_argument("--format", choices=("mcap", "parquet", "csv"), default="mcap",
                   help="log format of the files a --scenario set writes (default mcap)")
    p.add_argument("--duration", type=float, default=60.0, help="seconds (default 60)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    p.add_argument("--model", choices=MODELS,
                   help="plant model (default hardware; paper for --scenario fig7)")
    p.add_argument("--controller", choices=("lqi", "lqr_ff", "lqr", "off"),
                   help="lqi = LQR + feedforward + integral (default); lqr_ff = the paper's LQR with reference "
                        "feedforward (default of --scenario fig7); lqr = the paper's U = K(r - x)")
    p.add_argument("--reference", choices=REFERENCES, default="square",
                   help="square: pitch +-20 deg every 10 s, yaw +-45 deg every 12.5 s (default); "
                        "freedecay: open loop release")
    p.add_argument("--gamma", type=_pair(float), default=(0.0, 0.0), metavar="G0,G1",
                   help="loss of effectiveness per motor, 0..1")
    p.add_argument("--onset", type=float, default=0.0, help="fault start [s] (default 0)")
    p.add_argument("--profile", choices=LOE_PROFILES, default="abrupt", help="time shape of --gamma")
    p.add_argument("--blades", type=_pair(int), default=(0, 0), metavar="N0,N1",
                   help="broken blades per motor, 0..8")
    p.add_argument("--pattern", choices=PATTERNS, default="spread",
                   help="spread = as evenly round the rotor as the count allows; adjacent = side by side")
    p.add_argument("--break-fraction", type=float, default=0.5, help="share of each broken blade's span lost")
    p.add_argument("--sensor-fault", type=_sensor_fault, action="append", default=[],
                   metavar="SIGNAL:KIND:VALUE[:ONSET]", help="e.g. pitch:bias:0.02:30 (repeatable)")
    p.add_argument("--variation", type=float, default=0.0, help="relative spread of plant parameters (0.1 = 10%%)")
    p.add_argument("--noise", type=float, default=1.0, help="sensor noise multiplier (default 1)")
    p.add_argument("--gust", type=float, default=0.0, help="disturbance torque SD [N m] (default 0)")
    p.add_argument("--params", type=Path, help="hardware parameter file (YAML) from 'aero2 calibrate'")
    p.add_argument("--no-saturate", action="store_true", help="do not saturate commands at +-24 V")
    p.add_argument("--accommodate", action="store_true",
                   help="close the loop with the fault estimator and accommodation (paper eq. 19)")
    p.add_argument("--estimate", action="store_true",
                   help="run the fault estimator and detector online; log gamma0, gamma1 and detected")
    p.add_argument("--baseline", type=_window, metavar="T0,T1",
                   help="healthy window [s] the estimator calibrates its model in (needed when the plant "
                        "differs from the model, e.g. --variation > 0); default none")
    p.add_argument("--workers", type=int, default=0,
                   help="processes for a batch (default: up to the CPU count, at most 4)")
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


def _scenarios(args) -> list[Scenario]:
    common = dict(duration=args.duration, reference=args.reference, variation=args.variation,
                  noise=args.noise, gust=args.gust)
    if args.scenario == "fig7":
        return [Scenario(gamma=FIG7_GAMMA, onset=FIG7_ONSET, seed=args.seed, name="fig7", **common)]
    if args.scenario == "paper":
        return paper_scenarios(seed=args.seed, pattern=args.pattern, break_fraction=args.break_fraction, **common)
    if args.scenario == "random":
        if args.runs < 1:
            raise InputError(f"--runs must be at least 1; got {args.runs}")
        common.pop("reference")
        common.pop("variation")
        common.pop("noise")
        return random_scenarios(args.runs, seed=args.seed, **common)
    return [Scenario(gamma=args.gamma, onset=args.onset, profile=args.profile, blades=args.blades,
                     pattern=args.pattern, break_fraction=args.break_fraction, sensor_faults=args.sensor_fault,
                     seed=args.seed, name="custom", **common)]


def run(args) -> int:
    from ..logs import write_run

    out = Path(args.out)
    if args.scenario is None and out.suffix.lower() not in _SUFFIXES:
        raise InputError(f"--out must end in {', '.join(_SUFFIXES)}; got {out.name!r}")
    if args.scenario is not None and out.suffix.lower() in _SUFFIXES:
        raise InputError(f"--scenario writes one log per run: --out must be a directory, got {out.name!r}")
    params = read_params(args.params)
    fig7 = args.scenario == "fig7"
    model = args.model or ("paper" if fig7 else "hardware")
    controller = args.controller or ("lqr_ff" if fig7 else "lqi")
    scenarios = _scenarios(args)
    workers = args.workers if args.workers else min(len(scenarios), os.cpu_count() or 1, 4)
    common = dict(model=model, controller=controller, params=params, saturate=not args.no_saturate,
                  progress=workers == 1 and len(scenarios) > 1 and sys.stderr.isatty(), workers=workers)
    if fig7:  # the same run without and with accommodation, the estimator and detector online in both
        results = [simulate(scenarios, **_diagnosis(args, model, params), accommodate=acc, **common)
                   for acc in (False, True)]
        runs = [r for res in results for r in runs_from_simulation(res)]
        scenarios = [sc.replace(name=f"fig7-{tag}") for tag in ("no-accommodation", "accommodation")
                     for sc in scenarios]
        res = results[0]
    else:
        diag = _diagnosis(args, model, params) if (args.accommodate or args.estimate) else {}
        res = simulate(scenarios, **diag, accommodate=args.accommodate, **common)
        runs = runs_from_simulation(res)
    written = []
    if args.scenario is None:
        written.append(write_run(runs[0], out))
    else:
        out.mkdir(parents=True, exist_ok=True)
        width = len(str(len(runs)))
        for i, (r, sc) in enumerate(zip(runs, scenarios)):
            stem = sc.name if args.scenario in ("paper", "fig7") else f"run{i:0{width}d}-{sc.name}"
            name = f"{stem}.{args.format}"
            written.append(write_run(r, out / name))
    if fig7:
        written.append(_fig7_figure(runs[0], runs[1], out / "fig7.png"))
    summary = {
        "written": [str(p) for p in written],
        "runs": [{"file": str(p), "scenario": r.meta.scenario, "seed": r.meta.seed, "location": r.labels.location,
                  "gamma": list(r.labels.gamma), "blades": list(r.labels.blades),
                  "max_abs_voltage": float(np.abs(r.array(["voltage0", "voltage1"])).max()),
                  **_estimates(r)}
                 for p, r in zip(written, runs)],
        "model": model, "controller": controller, "duration": args.duration, "sample_rate": res.sample_rate,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        for item in summary["runs"]:
            est = "" if "gamma_hat" not in item else \
                f", estimated {item['gamma_hat'][0]:.3f},{item['gamma_hat'][1]:.3f}"
            print(f"{item['file']}: {item['scenario']} (seed {item['seed']}), fault {item['location']}, "
                  f"gamma {item['gamma'][0]:.3f},{item['gamma'][1]:.3f}{est}")
        if fig7:
            print(f"{written[-1]}: estimates and tracking without / with accommodation")
    return 0


def _diagnosis(args, model: str, params) -> dict:
    """Estimator (for the plant model) and online detector for :func:`aero2sim.simulate.simulate`."""
    from aero2sim.estimation import AugmentedKalmanFilter, FaultDetector

    kw = {} if args.baseline is None else {"baseline": args.baseline}
    estimator = AugmentedKalmanFilter.for_model(model, params, **kw)
    # no decision while the estimator calibrates its model in the baseline window
    detector = FaultDetector(ignore_before=max(0.5, args.baseline[1] if args.baseline else 0.0))
    return {"estimator": estimator, "detector": detector}


def _estimates(run) -> dict:
    """Final estimates and first detection time of a run that logged them (else nothing)."""
    if not run.has("gamma0", "gamma1"):
        return {}
    g = run.array(["gamma0", "gamma1"])
    out = {"gamma_hat": [float(g[-1, 0]), float(g[-1, 1])]}
    if run.has("detected"):
        d = run.data["detected"].to_numpy(dtype=float) > 0.5
        out["detection_time"] = float(run.t[np.argmax(d)]) if d.any() else None
    return out


def _fig7_figure(off, on, path: Path) -> Path:
    """The paper's Fig. 7: both rotors' estimates, pitch and yaw tracking without / with accommodation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = on.t
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    truth = np.where(t >= FIG7_ONSET, 1.0, 0.0)
    for m, (name, c) in enumerate((("front rotor (motor0)", "C0"), ("back rotor (motor1)", "C1"))):
        ax[0].plot(t, on.data[f"gamma{m}"], color=c, label=f"estimate, {name}")
        ax[0].plot(t, FIG7_GAMMA[m] * truth, color=c, ls="--", lw=0.8, label=f"injected, {name}")
    ax[0].set_ylabel("loss of effectiveness")
    ax[0].set_ylim(-0.05, 1.05)
    for k, (axis, unit) in enumerate((("pitch", "pitch [deg]"), ("yaw", "yaw [deg]")), start=1):
        ax[k].plot(t, np.rad2deg(on.data[f"{axis}_ref"]), color="k", lw=0.8, label="reference")
        ax[k].plot(t, np.rad2deg(off.data[axis]), color="C3", label="without accommodation")
        ax[k].plot(t, np.rad2deg(on.data[axis]), color="C2", label="with accommodation")
        ax[k].set_ylabel(unit)
    ax[3].plot(t, off.data["voltage0"], color="C3", lw=0.6, label="V0 without")
    ax[3].plot(t, on.data["voltage0"], color="C2", lw=0.6, label="V0 with")
    ax[3].plot(t, on.data["voltage1"], color="C4", lw=0.6, label="V1 with")
    ax[3].set_ylabel("command [V]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.axvline(FIG7_ONSET, color="0.6", lw=0.8)
        a.legend(fontsize=7, loc="upper right")
        a.grid(alpha=0.3)
    fig.suptitle(f"Fig. 7: fault estimation and accommodation, Gamma = [{FIG7_GAMMA[0]:g}, {FIG7_GAMMA[1]:g}] "
                 f"at {FIG7_ONSET:g} s ({on.meta.model} model, {on.meta.controller})", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
