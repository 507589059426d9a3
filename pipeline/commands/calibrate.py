"""``aero2 calibrate``: fit the hardware plant to logs, or score a parameter file on a log.

::

    aero2 calibrate LOG... --out rig.yaml [--map MAP] [--holdout 0.5] [--report report.html] [--json]
    aero2 calibrate --validate LOG --params rig.yaml [--map MAP] [--json] [--report report.html]

The parameter file loads with ``aero2 simulate --params rig.yaml``. Method and
conventions: ``docs/calibration.md``.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

from aero2sim.identification import FITTABLE

from .._io import atomic_write, check_writable, json_safe
from ..errors import InputError
from ._common import add_map_argument

__all__ = ["register", "run"]

log = logging.getLogger("pipeline")


def _signs(text: str):
    if text == "auto":
        return "auto"
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = [int(float(p)) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 2 or any(v not in (1, -1) for v in vals):
        raise InputError(f"--signs must be 'auto' or PITCH,YAW with each +1 or -1 (e.g. -1,1); got {text!r}")
    return tuple(vals)


def _names(text: str | None, what: str) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in FITTABLE]
    if bad:
        raise InputError(f"{what}: unknown parameter(s) {', '.join(bad)}; fittable: {', '.join(FITTABLE)}")
    return names


def register(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit the hardware plant's parameters to logs (or --validate a parameter file on a log)",
        description="Fit the hardware plant (thrust and torque gains, stiffness, damping, Coulomb friction, "
        "motor constants, pitch offset) to one or more logs of one rig: equation-error least "
        "squares, then simulation-error refinement over 1 s windows. The last --holdout fraction "
        "of each log is kept out of the fit and used for the fit figures. Writes a YAML file for "
        "'aero2 simulate --params'. With --validate LOG --params FILE: score that file on LOG.",
    )
    p.add_argument("logs", nargs="*", metavar="LOG", help="logs of one rig configuration (any format aero2 reads)")
    p.add_argument("--out", type=Path, help="parameter file to write (YAML)")
    add_map_argument(p)
    p.add_argument(
        "--holdout",
        type=float,
        help="fraction at the end of each log kept out of the fit (default 0.5; 0 = fit on all, no held-out figures)",
    )
    p.add_argument("--report", type=Path, help="write a self-contained HTML report here")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.add_argument("--validate", metavar="LOG", help="score --params on this log instead of calibrating")
    p.add_argument(
        "--params",
        type=Path,
        help="parameter file to validate (with --validate) or the prior to start from (when calibrating)",
    )
    p.add_argument(
        "--signs",
        default="auto",
        metavar="auto|P,Y",
        help="sign of the log's pitch and yaw relative to the plant (+1/-1 each; default: detect)",
    )
    p.add_argument("--free", help=f"comma-separated parameters to fit (default all of: {', '.join(FITTABLE)})")
    p.add_argument("--fix", help="comma-separated parameters to keep at the prior")
    p.add_argument("--no-offset", action="store_true", help="do not fit a pitch offset per log")
    p.add_argument("--horizon", type=float, help="window of the simulation-error fit [s] (default 1)")
    p.add_argument(
        "--long-horizon",
        metavar="S",
        help="windows of the long-window stage that refits the body's slow dynamics on open-loop "
        "logs [s] (default auto: one period of the logged oscillation; 0: no such stage)",
    )
    p.add_argument(
        "--bootstrap",
        type=int,
        metavar="N",
        help="block-bootstrap replicates for the standard errors (default 0: Jacobian only)",
    )
    p.add_argument("--seed", type=int, help="seed of the bootstrap (default 0)")
    p.set_defaults(func=run)


#: Options of a calibration (not of --validate), with their defaults: None on the command line = not given.
CALIBRATION_DEFAULTS = {
    "holdout": 0.5,
    "horizon": 1.0,
    "long_horizon": "auto",
    "bootstrap": 0,
    "seed": 0,
    "free": None,
    "fix": None,
    "no_offset": False,
}

#: What the fit figures mean, printed under them.
FIT_NOTE = (
    "  (fit = 100 (1 - |error| / |angle - its mean|): 100 % = the model predicts the logged angle exactly, "
    "0 % = no better than the angle's mean, below 0 worse; higher is better; n/a = that angle never moved; "
    "docs/calibration.md)"
)


def _read(path: str, mapping):
    from ..logs import read_run

    return read_run(path, mapping=mapping)


def run(args) -> int:
    from ..calibration import RigCalibrator, read_calibration, validate_params, write_calibration
    from ..report import render_calibration_report

    args.signs = _signs(args.signs)
    if args.validate is not None:
        if args.logs:
            raise InputError("--validate takes one log after it; do not also list LOG arguments")
        if args.params is None:
            raise InputError("--validate needs --params FILE (the parameter file to score)")
        if args.out is not None:
            raise InputError("--out is for calibrating; --validate only reads --params")
        for k in CALIBRATION_DEFAULTS:  # not given: None (store_true: False)
            if getattr(args, k) not in (None, False):
                raise InputError(f"--{k.replace('_', '-')} is an option of a calibration; --validate only scores")
        if args.report is not None:
            check_writable(args.report, "--report")
        params, meta = read_calibration(args.params)
        r = _read(args.validate, args.mapping)
        out = validate_params(
            r, params, meta, name=Path(args.validate).stem, signs=None if args.signs == "auto" else args.signs
        )
        out["params_file"] = str(args.params)
        if args.report is not None:
            html = render_calibration_report(validation=out)
            with atomic_write(args.report, "w") as f:
                f.write(html)
        if args.json:
            print(json.dumps(json_safe(out)))
        else:
            f1, fr = out["fit_1s"], out["fit_free_run"]
            p1, pr = out["models"]["paper"]["fit_1s"], out["models"]["paper"]["fit_free_run"]
            print(
                f"{out['log']}: fit 1 s ahead pitch {_pc(f1['pitch'])}, yaw {_pc(f1['yaw'])}; "
                f"free run pitch {_pc(fr['pitch'])}, yaw {_pc(fr['yaw'])} ({out['scored']})"
            )
            print(
                f"  paper model: 1 s ahead pitch {_pc(p1['pitch'])}, yaw {_pc(p1['yaw'])}; "
                f"free run pitch {_pc(pr['pitch'])}, yaw {_pc(pr['yaw'])}"
            )
            print(FIT_NOTE)
        return 0
    for k, default in CALIBRATION_DEFAULTS.items():
        if getattr(args, k) is None:
            setattr(args, k, default)
    if not args.logs:
        raise InputError("give at least one LOG to calibrate (or --validate LOG --params FILE)")
    if args.out is None:
        raise InputError("--out FILE is required: where to write the parameter file (YAML)")
    if args.out.suffix.lower() not in (".yaml", ".yml"):
        raise InputError(f"--out must end in .yaml or .yml; got {args.out.name!r}")
    check_writable(args.out)
    if args.report is not None:
        check_writable(args.report, "--report")
    if not 0.0 <= args.holdout < 1.0:
        raise InputError(f"--holdout must be in [0, 1); got {args.holdout}")
    if args.horizon <= 0.05:
        raise InputError(f"--horizon must be > 0.05 s; got {args.horizon}")
    long_horizon = args.long_horizon
    if long_horizon != "auto":
        try:
            long_horizon = float(long_horizon)
        except ValueError:
            raise InputError(f"--long-horizon must be auto, 0 (off) or seconds; got {args.long_horizon!r}") from None
        if long_horizon < 0 or 0 < long_horizon <= args.horizon:
            raise InputError(f"--long-horizon must be 0 (off) or longer than --horizon; got {args.long_horizon}")
    if args.bootstrap < 0:
        raise InputError(f"--bootstrap must be >= 0; got {args.bootstrap}")
    free = _names(args.free, "--free")
    fix = _names(args.fix, "--fix") or []
    both = sorted(set(free or []) & set(fix))
    if both:
        raise InputError(f"--free and --fix both name {', '.join(both)}; a parameter is either fitted or fixed")
    if free is None:
        free = list(FITTABLE)
    free = [n for n in free if n not in fix]
    if not free:
        raise InputError("--fix leaves no parameter to fit")
    prior = None
    if args.params is not None:
        prior, _ = read_calibration(args.params)
    runs = [_read(p, args.mapping) for p in args.logs]
    names = [Path(p).stem for p in args.logs]
    if len(set(names)) != len(names):
        names = [f"{i}-{n}" for i, n in enumerate(names)]
    t_start = time.perf_counter()
    cal = (
        RigCalibrator(
            holdout=args.holdout,
            prior=prior,
            free=free,
            signs=args.signs,
            horizon=args.horizon,
            long_horizon=long_horizon or None,
            n_boot=args.bootstrap,
            seed=args.seed,
            fit_offsets=not args.no_offset,
        )
        .fit(runs, names)
        .calibration_
    )
    for lg, p in zip(cal.logs, args.logs):
        lg.source["file"] = str(p)
    html = None if args.report is None else render_calibration_report(cal)  # before writing anything
    write_calibration(cal, args.out)
    if html is not None:
        with atomic_write(args.report, "w") as f:
            f.write(html)
    total = time.perf_counter() - t_start
    summary = {
        "written": str(args.out),
        "report": None if args.report is None else str(args.report),
        "logs": [lg.name for lg in cal.logs],
        "holdout": args.holdout,
        "fitted": {k: {"value": v["value"], "stderr": v["stderr"]} for k, v in cal.result.fitted.items()},
        "kept_prior": cal.result.kept_prior,
        "pitch_offset": {k: v["value"] for k, v in cal.result.offsets.items()},
        "elapsed_s": round(cal.result.elapsed, 3),
        "total_s": round(total, 3),
    }
    for k, s in cal.scores.items():
        summary.setdefault("held_out", {})[k] = {f"fit_{h}": v for h, v in s.fits.items()}
    if cal.scores:
        summary.update({f"fit_{h}": v for h, v in cal.scores["calibrated"].fits.items()})
    if args.json:
        print(json.dumps(json_safe(summary)))
    else:
        print(
            f"{args.out}: {len(cal.result.fitted)} parameter(s) fitted, {len(cal.result.kept_prior)} kept "
            f"the prior ({total:.1f} s: {cal.result.elapsed:.1f} s fitting, the rest scoring)"
        )
        if cal.scores:
            c, pp = cal.scores["calibrated"].fits["1s"], cal.scores["paper"].fits["1s"]
            print(
                f"held-out fit 1 s ahead: calibrated pitch {_pc(c['pitch'])}, yaw {_pc(c['yaw'])}; "
                f"paper model pitch {_pc(pp['pitch'])}, yaw {_pc(pp['yaw'])}"
            )
            print(FIT_NOTE)
    return 0


def _pc(v) -> str:
    return "n/a" if v is None else f"{v:.1f} %"
