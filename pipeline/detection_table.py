"""The detection table of ``aero2 diagnose`` on rigs with real-rig effects: false alarms against detections.

What it measures (``aero2 detection-table``, the ``detection`` stage of ``dvc repro``,
``docs/estimator.md`` §14):

* healthy and faulty runs simulated on hardware plants that carry what real Aero 2 rigs show
  (:func:`rig_scenarios`): yaw and pitch stick-slip (breakaway up to 10 / 2 mN m, Coulomb 50-90 %
  of it), rotors up to 4x slower than the default (``Jr`` scaled), +-15 % parameter variation,
  Quanser's PD lab controller or the LQI, square / random-step / sine references, abrupt losses
  of effectiveness gamma in :data:`GAMMAS` at 25-40 s on motor 0, motor 1 or both;
* every run diagnosed exactly as ``aero2 diagnose LOG`` would (uncalibrated: healthy window and
  reference from the log itself) from only what a lab logs (:data:`LOGGED`);
* optionally a folder of real healthy logs, each diagnosed the same way (:func:`real_rows`);
* the summary (:func:`summarise`): false alarms per hour of healthy data (simulated and real) with
  the 95 % upper bound the number of hours allows, and per gamma the detection rate (with its 95 %
  lower bound), the delay after the onset, the wrong-motor alarms and the final |gamma_hat - gamma|;
  the smallest gamma detected reliably (:data:`RELIABLE_RATE` at it and every larger gamma).

Runs are simulated and diagnosed in fixed chunks (:data:`CHUNK` runs of one controller), spread
over local processes; a run's arithmetic does not depend on its chunk or process, so the table is
the same for any number of workers.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
from pathlib import Path

import numpy as np

from .errors import InputError
from .signals import COMMAND_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS

__all__ = [
    "GAMMAS",
    "LOGGED",
    "RELIABLE_RATE",
    "FORMAT",
    "rig_scenarios",
    "diagnose_runs",
    "real_rows",
    "summarise",
    "detection_table",
    "check_table",
    "markdown",
]

#: what a lab logs: state, references, voltages
LOGGED = [*STATE_SIGNALS, *REFERENCE_SIGNALS, *COMMAND_SIGNALS]
#: fault sizes of the faulty runs (cycled through)
GAMMAS = (0.1, 0.3, 0.5, 0.7)
#: a fault size is "detected reliably" where at least this share of its faulty motors is detected, at it
#: and at every larger size, with no alarm before the onset or on the wrong motor
RELIABLE_RATE = 0.9
#: runs per task (one controller each)
CHUNK = 4
#: ``format`` of the JSON document
FORMAT = "aero2-detection-table/1"


def rig_scenarios(n: int, seed: int, *, faulty: bool, duration: float) -> list[tuple]:
    """``n`` ``(scenario, controller)`` pairs: a rig with stiction and slow rotors each, faults after 25-40 s.

    Run ``i`` has the reference ``("square", "steps", "sine")[i % 3]``, the controller
    ``("pd", "lqi")[(i // 3) % 2]`` and, if ``faulty``, gamma ``GAMMAS[i % 4]`` on motor 0, motor 1 or
    both (``(i // 4) % 3``). Everything else is drawn from ``numpy.random.default_rng(seed)``.
    """
    from aero2sim.params import HardwareParams
    from aero2sim.scenarios import Scenario

    rng = np.random.default_rng(seed)
    jr = HardwareParams().Jr
    out = []
    for i in range(n):
        fs = (rng.uniform(0.0, 0.002), rng.uniform(0.0, 0.010))  # breakaway torque pitch, yaw [N m]
        fc = tuple(f * rng.uniform(0.5, 0.9) for f in fs)
        rig = {"static_pitch": fs[0], "static_yaw": fs[1], "coulomb_pitch": fc[0], "coulomb_yaw": fc[1]}
        rig["Jr"] = jr * rng.uniform(1.0, 4.0)
        gamma, onset = (0.0, 0.0), 0.0
        if faulty:
            g = GAMMAS[i % len(GAMMAS)]
            which = (i // len(GAMMAS)) % 3  # motor0, motor1, both
            gamma = (g if which != 1 else 0.0, g if which != 0 else 0.0)
            onset = float(rng.uniform(25.0, 40.0))
        sc = Scenario(
            duration=duration,
            reference=("square", "steps", "sine")[i % 3],
            variation=0.15,
            gamma=gamma,
            onset=onset,
            rig=rig,
            seed=int(rng.integers(1 << 30)),
        )
        out.append((sc, ("pd", "lqi")[(i // 3) % 2]))
    return out


def _diagnose_chunk(task) -> list[dict]:
    """Simulate one chunk of runs of one controller and diagnose each as ``aero2 diagnose`` does."""
    from aero2sim.simulation import simulate

    from .diagnosis import diagnose_run
    from .run import Run, RunMeta, runs_from_simulation

    scs, ctrl = task
    res = simulate(scs, model="hardware", controller=ctrl)
    rows = []
    for sc, r in zip(scs, runs_from_simulation(res)):
        run = Run(r.data[LOGGED].copy(), RunMeta(sample_rate=r.meta.sample_rate, source="lab"))
        d = diagnose_run(run)
        sm = d.diagnosis.summary(0)
        rows.append(
            {
                "controller": ctrl,
                "reference": sc.reference,
                "gamma": [round(float(g), 9) for g in r.labels.gamma],
                "onset": float(r.labels.onset or 0.0),
                "duration": float(sc.duration),
                "verdict": d.verdict,
                "reason": d.reason,
                "detected": [bool(sm[f"motor{m}"]["detected"]) for m in range(2)],
                "time": [sm[f"motor{m}"]["detection_time"] for m in range(2)],
                "gamma_max": [float(sm[f"motor{m}"]["gamma_max"]) for m in range(2)],
                "final": [float(sm[f"motor{m}"]["gamma"]) for m in range(2)],
            }
        )
    return rows


def diagnose_runs(pairs: list[tuple], *, workers: int | None = None) -> list[dict]:
    """Simulate ``pairs`` (:func:`rig_scenarios`) and diagnose each run; one row per run, in order.

    Each row: ``controller, reference, gamma (2,), onset [s], duration [s], verdict, reason,
    detected (2,), time (2,) [s from the start] or None, gamma_max (2,), final (2,)`` (the last
    estimate). ``workers``: processes (default: the cores, at most the number of chunks).
    """
    tasks, where = [], []
    for ctrl in ("pd", "lqi"):
        idx = [i for i, (_, c) in enumerate(pairs) if c == ctrl]
        for k in range(0, len(idx), CHUNK):
            part = idx[k : k + CHUNK]
            tasks.append(([pairs[i][0] for i in part], ctrl))
            where.append(part)
    workers = min(len(tasks), workers or os.cpu_count() or 1)
    if workers > 1 and "fork" in mp.get_all_start_methods():
        with mp.get_context("fork").Pool(workers) as pool:
            done = pool.map(_diagnose_chunk, tasks, chunksize=1)
    else:
        done = [_diagnose_chunk(t) for t in tasks]
    rows: list = [None] * len(pairs)
    for part, got in zip(where, done):
        for i, row in zip(part, got):
            rows[i] = row
    return rows


def real_rows(folder) -> list[dict]:
    """Every log in ``folder`` diagnosed as ``aero2 diagnose LOG`` does (uncalibrated), taken as healthy.

    One row per log: ``name, hours, verdict`` (``unreadable`` with the error as ``reason``), ``reason``,
    ``detected (2,)``, ``gamma_max (2,)`` (None for a motor the log did not drive).

    Raises
    ------
    InputError
        ``folder`` is not a folder of logs.
    """
    from .diagnosis import diagnose_run
    from .errors import PipelineError
    from .logs import collect_logs, read_run

    if not Path(folder).is_dir():
        raise InputError(f"--real {folder}: not a directory")
    rows = []
    for p in collect_logs([folder]):
        name = Path(p).name
        try:
            run = read_run(p)
            d = diagnose_run(run)
        except (PipelineError, OSError, ValueError) as e:
            rows.append({"name": name, "hours": 0.0, "verdict": "unreadable", "reason": str(e)})
            continue
        sm = d.diagnosis.summary(0)
        rows.append(
            {
                "name": name,
                "hours": float(run.t[-1] - run.t[0]) / 3600.0,
                "verdict": d.verdict,
                "reason": d.reason,
                "detected": [bool(sm[f"motor{m}"]["detected"]) for m in range(2)],
                "gamma_max": [None if m in d.undriven else float(sm[f"motor{m}"]["gamma_max"]) for m in range(2)],
            }
        )
    return rows


def _poisson_upper(k: int, hours: float) -> float | None:
    """95 % upper confidence bound of an alarm rate [1/h] from ``k`` alarms in ``hours`` (exact Poisson)."""
    from scipy.stats import chi2

    return float(chi2.ppf(0.95, 2 * (k + 1)) / 2.0 / hours) if hours > 0 else None


def _rate_lower(hit: int, n: int) -> float | None:
    """95 % one-sided lower confidence bound of a rate ``hit / n`` (Clopper-Pearson)."""
    from scipy.stats import beta

    if n == 0:
        return None
    return 0.0 if hit == 0 else float(beta.ppf(0.05, hit, n - hit + 1))


def _alarms(rows: list[dict], hours: float) -> dict:
    verdicts = {v: sum(r["verdict"] == v for r in rows) for v in ("healthy", "fault", "unreliable", "unreadable")}
    k = verdicts["fault"]
    gm = [g for r in rows for g in r.get("gamma_max", []) if g is not None]
    return {
        "runs": len(rows),
        "hours": hours,
        "verdicts": verdicts,
        "false_alarms": k,
        "per_hour": k / hours if hours > 0 else None,
        "per_hour_upper95": _poisson_upper(k, hours),
        "max_gamma_hat": max(gm) if gm else None,
    }


def _fault_row(g: float, sel: list[dict]) -> dict:
    n_m = hit = wrong = early = 0
    delays, errors = [], []
    for r in sel:
        for m in range(2):
            t, alarm = r["time"][m], r["detected"][m]
            if r["gamma"][m] > 0:
                n_m += 1
                errors.append(abs(r["final"][m] - r["gamma"][m]))
                if alarm and t is not None and t < r["onset"]:
                    early += 1  # an alarm before the fault: a false alarm, not a detection
                elif alarm:
                    hit += 1
                    delays.append(t - r["onset"])
            elif alarm:
                wrong += 1
    return {
        "gamma": g,
        "runs": len(sel),
        "faulty_motors": n_m,
        "detected": hit,
        "rate": hit / n_m if n_m else None,
        "rate_lower95": _rate_lower(hit, n_m),
        "delay_median": float(np.median(delays)) if delays else None,
        "delay_max": float(max(delays)) if delays else None,
        "wrong_motor": wrong,
        "early": early,
        "gamma_error_median": float(np.median(errors)) if errors else None,
        "gamma_error_max": float(max(errors)) if errors else None,
        "verdicts": {v: sum(r["verdict"] == v for r in sel) for v in ("fault", "unreliable", "healthy")},
    }


def summarise(healthy: list[dict], faulty: list[dict], real: list[dict] | None = None) -> dict:
    """The table from the rows of :func:`diagnose_runs` (and :func:`real_rows`): see the module docstring.

    ``smallest_reliable`` is the smallest gamma from which on every size has a detection rate of at
    least :data:`RELIABLE_RATE` and no wrong-motor or early alarm; None where even the largest has not.
    """
    sim = _alarms(healthy, sum(r["duration"] for r in healthy) / 3600.0)
    sim["not_healthy"] = [
        {
            "run": i,
            "controller": r["controller"],
            "reference": r["reference"],
            "verdict": r["verdict"],
            "reason": r["reason"],
        }
        for i, r in enumerate(healthy)
        if r["verdict"] != "healthy"
    ]
    faults = []
    for g in GAMMAS:
        sel = [r for r in faulty if np.isclose(max(r["gamma"]), g)]
        if sel:
            faults.append(_fault_row(g, sel))
    smallest = None
    for f in reversed(faults):
        if f["rate"] is None or f["rate"] < RELIABLE_RATE or f["wrong_motor"] or f["early"]:
            break
        smallest = f["gamma"]
    out = {"simulated": sim, "faults": faults, "smallest_reliable": smallest, "reliable_rate": RELIABLE_RATE}
    if real is not None:
        out["real"] = {**_alarms(real, sum(r["hours"] for r in real)), "logs": real}
    return out


def detection_table(
    healthy: int, faulty: int, *, seed: int = 7, duration: float = 60.0, real=None, workers: int | None = None
) -> dict:
    """Simulate, diagnose and summarise (the whole of ``aero2 detection-table``): a JSON-ready dict.

    ``healthy`` runs from ``seed`` and ``faulty`` runs from ``seed + 1`` (:func:`rig_scenarios`), each
    ``duration`` seconds; ``real``: a folder of real healthy logs (None: none).

    Raises
    ------
    InputError
        Negative run counts, no runs at all, a ``duration`` too short for a fault after 25-40 s
        (``faulty`` > 0 needs > 45 s; healthy runs need >= 20 s), ``real`` not a folder of logs.
    """
    from .progress import progress

    if healthy < 0 or faulty < 0 or healthy + faulty == 0:
        raise InputError(f"--healthy and --faulty must be >= 0 and not both 0; got {healthy}, {faulty}")
    if not math.isfinite(duration) or duration < 20.0 or (faulty and duration <= 45.0):
        raise InputError(
            f"--duration must be >= 20 s (> 45 s with faulty runs: their faults start at 25-40 s); got {duration:g}"
        )
    real_logs = real_rows(real) if real is not None else None
    progress.info("simulating and diagnosing %d healthy and %d faulty runs of %g s ...", healthy, faulty, duration)
    h = diagnose_runs(rig_scenarios(healthy, seed, faulty=False, duration=duration), workers=workers)
    f = diagnose_runs(rig_scenarios(faulty, seed + 1, faulty=True, duration=duration), workers=workers)
    settings = {"healthy": healthy, "faulty": faulty, "seed": seed, "duration": duration, "gammas": list(GAMMAS)}
    return {"format": FORMAT, "settings": settings, **summarise(h, f, real_logs), "runs": {"healthy": h, "faulty": f}}


def check_table(doc, where: str = "--detection") -> dict:
    """``doc`` (a parsed detection-table file) checked for what the report reads; returns it.

    Raises
    ------
    InputError
        Not a detection table of :data:`FORMAT`, or a field of the wrong type.
    """
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InputError(f"{where}: not a detection table (format {FORMAT!r}, from 'aero2 detection-table')")
    num = (int, float)
    sim, faults = doc.get("simulated"), doc.get("faults")
    if (
        not isinstance(sim, dict)
        or not isinstance(sim.get("hours"), num)
        or not isinstance(sim.get("false_alarms"), int)
    ):
        raise InputError(f"{where}: 'simulated' must hold hours and false_alarms")
    if not isinstance(faults, list) or not all(isinstance(f, dict) for f in faults):
        raise InputError(f"{where}: 'faults' must be a list of rows")
    for f in faults:
        for k in ("gamma", "rate", "delay_median", "delay_max", "gamma_error_median"):
            v = f.get(k)
            if not (v is None or (isinstance(v, num) and not isinstance(v, bool) and math.isfinite(v))):
                raise InputError(f"{where}: faults[].{k} must be a number or null; got {v!r}")
    real = doc.get("real")
    if real is not None and (not isinstance(real, dict) or not isinstance(real.get("logs"), list)):
        raise InputError(f"{where}: 'real' must hold a list of logs")
    return doc


def _num(v, spec: str = ".2f") -> str:
    return "—" if v is None else format(v, spec)


def markdown(doc: dict) -> str:
    """The table of ``doc`` (:func:`detection_table`) as the markdown of ``docs/estimator.md`` §14."""
    lines = ["| healthy data | runs | hours | verdicts | false alarms | per hour (95 % upper bound) | max γ̂ |"]
    lines.append("|---|---|---|---|---|---|---|")
    for what, a in (("simulated", doc["simulated"]), ("real", doc.get("real"))):
        if a is None:
            continue
        v = ", ".join(f"{n} {k}" for k, n in a["verdicts"].items() if n)
        lines.append(
            f"| {what} | {a['runs']} | {a['hours']:.2f} | {v} | {a['false_alarms']} | "
            f"{_num(a['per_hour'], '.1f')} (≤ {_num(a['per_hour_upper95'], '.1f')}) | {_num(a['max_gamma_hat'])} |"
        )
    lines += [
        "",
        "| γ | faulty motors | detected | rate (95 % lower bound) | delay median / max [s] "
        "| wrong-motor alarms | alarms before onset | final \\|γ̂ − γ\\| median / max |",
    ]
    lines.append("|---|---|---|---|---|---|---|---|")
    for f in doc["faults"]:
        lines.append(
            f"| {f['gamma']:g} | {f['faulty_motors']} | {f['detected']}/{f['faulty_motors']} | "
            f"{_num(f['rate'])} (≥ {_num(f['rate_lower95'])}) | {_num(f['delay_median'], '.1f')} / "
            f"{_num(f['delay_max'], '.1f')} | {f['wrong_motor']}/{f['runs']} runs | {f['early']} | "
            f"{_num(f['gamma_error_median'], '.3f')} / {_num(f['gamma_error_max'], '.3f')} |"
        )
    s = doc["smallest_reliable"]
    lines += [
        "",
        f"Smallest γ detected reliably (rate ≥ {doc['reliable_rate']:.0%} there and above, no wrong-motor or "
        f"early alarm): {'none' if s is None else format(s, 'g')}.",
    ]
    return "\n".join(lines)
