"""Detection table of ``aero2 diagnose`` under real-rig effects: false alarms against detections.

Simulates healthy and faulty runs on hardware plants that carry what real Aero 2 rigs show
(``docs/estimator.md`` §9): yaw and pitch stick-slip (breakaway up to 10 mN m, Coulomb 50-90 % of
it), rotors up to 4x slower than the default (``Jr`` scaled), +-15 % parameter variation,
Quanser's PD lab controller or the LQI, square / random-step / sine references. Each run is
diagnosed exactly as ``aero2 diagnose LOG`` would (uncalibrated: healthy window and reference
from the log itself), with only what a lab logs (angles, rates, references, voltages).

Prints the verdicts of the healthy runs (false alarms per hour) and, per fault size, the
detection rate, the delay after the onset and the alarms on the wrong motor.

    python bench/detection_table.py [--healthy 24] [--faulty 24] [--seed 7]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from aero2sim.params import HardwareParams
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
from pipeline.diagnosis import diagnose_run
from pipeline.run import Run, RunMeta, runs_from_simulation
from pipeline.signals import COMMAND_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS

#: what a lab logs: state, references, voltages
LOGGED = [*STATE_SIGNALS, *REFERENCE_SIGNALS, *COMMAND_SIGNALS]
GAMMAS = (0.1, 0.3, 0.5, 0.7)


def rig_scenarios(n: int, seed: int, *, faulty: bool, duration: float) -> list[tuple[Scenario, str]]:
    """``(scenario, controller)`` pairs: a rig with stiction and slow rotors each, faults after 25-40 s."""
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


def diagnosed(pairs: list[tuple[Scenario, str]]) -> list[dict]:
    """Simulate (one batch per controller) and diagnose each run as ``aero2 diagnose`` does."""
    rows = [None] * len(pairs)
    for ctrl in ("pd", "lqi"):
        idx = [i for i, (_, c) in enumerate(pairs) if c == ctrl]
        if not idx:
            continue
        res = simulate([pairs[i][0] for i in idx], model="hardware", controller=ctrl)
        for i, r in zip(idx, runs_from_simulation(res)):
            run = Run(r.data[LOGGED].copy(), RunMeta(sample_rate=r.meta.sample_rate, source="lab"))
            d = diagnose_run(run)
            sm = d.diagnosis.summary(0)
            rows[i] = {
                "controller": ctrl,
                "gamma": tuple(r.labels.gamma),
                "onset": r.labels.onset,
                "verdict": d.verdict,
                "reason": d.reason,
                "reference": pairs[i][0].reference,
                "detected": [sm[f"motor{m}"]["detected"] for m in range(2)],
                "time": [sm[f"motor{m}"]["detection_time"] for m in range(2)],
                "gamma_max": [sm[f"motor{m}"]["gamma_max"] for m in range(2)],
                "final": [sm[f"motor{m}"]["gamma"] for m in range(2)],
            }
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--healthy", type=int, default=24)
    ap.add_argument("--faulty", type=int, default=24)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    t0 = time.perf_counter()
    healthy = diagnosed(rig_scenarios(a.healthy, a.seed, faulty=False, duration=a.duration))
    faulty = diagnosed(rig_scenarios(a.faulty, a.seed + 1, faulty=True, duration=a.duration))
    if healthy:
        hours = a.healthy * a.duration / 3600.0
        verdicts = {v: sum(r["verdict"] == v for r in healthy) for v in ("healthy", "fault", "unreliable")}
        gmax = max(max(r["gamma_max"]) for r in healthy)
        rate = verdicts["fault"] / hours
        print(f"healthy runs: {a.healthy} x {a.duration:g} s ({hours:.2f} h); verdicts {verdicts}")
        print(f"false alarms: {verdicts['fault']} ({rate:.1f} per hour); max healthy gamma-hat {gmax:.3f}")
        for i, r in enumerate(healthy):
            if r["verdict"] != "healthy":
                print(f"  run {i} ({r['controller']}, {r['reference']}): {r['verdict']}, {r['reason']}")
    print()
    print(
        "| gamma | faulty motors | detected (right motor) | delay median [s] | delay max [s] "
        "| wrong-motor alarms | final gamma-hat error | verdicts |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for g in GAMMAS:
        sel = [r for r in faulty if np.isclose(max(r["gamma"]), g)]
        if not sel:
            continue
        n_m = hit = wrong = 0
        delays, errors = [], []
        for r in sel:
            for m in range(2):
                if r["gamma"][m] > 0:
                    n_m += 1
                    errors.append(abs(r["final"][m] - r["gamma"][m]))
                    if r["detected"][m]:
                        hit += 1
                        delays.append(r["time"][m] - r["onset"])
                elif r["detected"][m]:
                    wrong += 1
        dly = (f"{np.median(delays):.1f}", f"{max(delays):.1f}") if delays else ("-", "-")
        verdicts = {v: sum(r["verdict"] == v for r in sel) for v in ("fault", "unreliable", "healthy")}
        print(
            f"| {g:g} | {n_m} | {hit}/{n_m} | {dly[0]} | {dly[1]} | {wrong}/{len(sel)} runs | "
            f"{np.median(errors):.3f} median, {max(errors):.3f} max | {verdicts} |"
        )
    print(f"\n({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
