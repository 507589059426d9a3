"""Error of the physics blade index (``rotor{m}_imbalance_blade``) on simulated single-break runs.

Draws single-break runs of the held-out conditions (``aero2sim.design.HELDOUT_SPEC``: unseen seeds,
+-15 % variation, noise 1-3x, gusts, every controller and reference, break fraction 0.25-1, residual
imbalance 0.5-2x the default times the simulator's U(0.5, 1.5)), full sensors, 30 s each, and prints
the error of ``arg U`` against the broken blade's opposite ``2 pi b / 8 + pi``, with the in-plane
factors of :func:`pipeline.features.vibration.plane_factors` (``new``) and with the bare-force factors
of ``ROTOR_PLANES`` (``old``, main's before this bench), by rotor, break fraction, residual/break
imbalance ratio, rotor speed, reference and controller. ``--residual 0`` removes the healthy residual
imbalance (the fit's own error). Run: ``python bench/blade_index.py --runs 48`` (~4 s per run).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from aero2sim.design import FAULT_CLASSES, HELDOUT_SPEC, design
from aero2sim.faults import blade_break_effects, broken_blade_indices
from aero2sim.params import HardwareParams
from pipeline.features._filters import zero_phase
from pipeline.features.targets import blade_index
from pipeline.features.vibration import ROTOR_PLANES, fit_coefficient, rotor_imbalance, synchronous_regressors
from pipeline.simulation import simulate_design


def single_breaks(n: int, seed: int, residual: float) -> list:
    """``n`` held-out-condition runs, each with one broken blade on one motor; residual imbalance x ``residual``."""
    spec = replace(HELDOUT_SPEC, shares=tuple(1.0 if c == "propeller" else 0.0 for c in FAULT_CLASSES))
    out = []
    for dr in design(n, spec, seed):
        sc = dr.scenario
        rig = dict(sc.rig, residual_imbalance=sc.rig["residual_imbalance"] * residual)
        out.append(replace(dr, scenario=replace(sc, blades=(1, 0) if sc.blades[0] else (0, 1), rig=rig)))
    return out


def coefficients(run, m: int) -> dict:
    fs = float(run.meta.sample_rate)
    c, s, turned = synchronous_regressors(run.data[f"angle{m}"].to_numpy(float), run.data[f"speed{m}"].to_numpy(float))
    return {
        a: fit_coefficient(c, s, turned, zero_phase(run.data[a].to_numpy(float), "highpass", 2.0, fs))
        for a in ("accel_x", "accel_y", "accel_z")
    }


def old_imbalance(coef: dict, m: int, p: HardwareParams) -> complex:
    return complex(np.mean([coef[k] / f for k, f in ROTOR_PLANES[m].items()]) * p.body_mass / p.structural_gain)


def summary(label: str, err: np.ndarray) -> str:
    a = np.abs(err)
    return (
        f"{label:28s} n={a.size:3d} exact {np.mean(a < 22.5):.3f} within-one {np.mean(a < 67.5):.3f}"
        f" |err| median {np.median(a):5.1f} p90 {np.quantile(a, 0.9):5.1f} max {a.max():5.1f} deg"
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=48)
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--residual", type=float, default=1.0, help="residual imbalance multiplier (0: none)")
    ap.add_argument("--fraction", type=float, default=None, help="one break fraction for every run")
    args = ap.parse_args(argv)
    p = HardwareParams()
    d = single_breaks(args.runs, args.seed, args.residual)
    if args.fraction is not None:
        d = [replace(r, scenario=replace(r.scenario, break_fraction=args.fraction)) for r in d]
    runs = simulate_design(d)
    rows = []
    for dr, run in zip(d, runs):
        m = 0 if dr.scenario.blades[0] else 1
        coef = coefficients(run, m)
        want = 2 * np.pi * blade_index(run, m) / 8 + np.pi
        U_break = abs(blade_break_effects(broken_blade_indices(1), dr.scenario.break_fraction, p).imbalance)
        errs = [
            np.rad2deg(np.angle(u * np.exp(-1j * want)))
            for u in (old_imbalance(coef, m, p), rotor_imbalance(coef, m, p))
        ]
        rows.append(
            dict(
                m=m,
                old=errs[0],
                new=errs[1],
                fraction=dr.scenario.break_fraction,
                ratio=dr.scenario.rig["residual_imbalance"] / U_break,
                speed=float(np.mean(np.abs(run.data[f"speed{m}"].to_numpy(float)))),
                reference=dr.scenario.reference,
                controller=dr.controller,
            )
        )
    col = lambda k: np.array([r[k] for r in rows])  # noqa: E731
    groups = [("all", np.ones(len(rows), bool))]
    groups += [(f"rotor{m}", col("m") == m) for m in (0, 1)]
    groups += [
        (f"fraction {lo:.2f}-{hi:.2f}", (col("fraction") >= lo) & (col("fraction") < hi))
        for lo, hi in ((0.25, 0.4), (0.4, 0.6), (0.6, 1.01))
    ]
    groups += [
        (f"residual/break {lo}-{hi}", (col("ratio") >= lo) & (col("ratio") < hi))
        for lo, hi in ((0, 0.1), (0.1, 0.2), (0.2, 1.0))
    ]
    groups += [
        (f"speed {lo}-{hi} rad/s", (col("speed") >= lo) & (col("speed") < hi))
        for lo, hi in ((0, 80), (80, 120), (120, 1e9))
    ]
    groups += [(f"reference {k}", col("reference") == k) for k in sorted(set(col("reference")))]
    groups += [(f"controller {k}", col("controller") == k) for k in sorted(set(col("controller")))]
    for name in ("old", "new"):
        what = "ROTOR_PLANES, force only" if name == "old" else "plane_factors, force + body rotation"
        print(f"--- {name} factors ({what})")
        for label, sel in groups:
            if sel.any():
                print(summary(label, col(name)[sel]))
    print("--- per run: rotor, fraction, residual/break, speed, old err, new err [deg]")
    for r in rows:
        print(
            f"m{r['m']} f={r['fraction']:.2f} ratio={r['ratio']:.2f} speed={r['speed']:5.0f} {r['reference']:6s}"
            f" {r['controller']:6s} old={r['old']:6.1f} new={r['new']:6.1f}"
        )


if __name__ == "__main__":
    main()
