"""Benchmark of ``aero2 calibrate`` (not a test): time and accuracy on a 60 s, 500 Hz log.

Run ``python bench/bench_calibrate.py``. Prints, for a synthetic PD step log
(saturating +-24 V steps, state and voltages only, perturbed true parameters):
the calibration time for the whole log and for its first half, the largest
|fitted - true| / standard error, the held-out fits per model, and the
z-scores over a few seeds (how honest the standard errors are). With
``../shared/real`` present it also times and scores the real NO_WEIGHTS_4V log.
Issue 5 asks for <= 30 s per 60 s log on the 2-core machine.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from _calibration_data import TRUE, pd_log, segment  # noqa: E402

from aero2sim import identification as ident  # noqa: E402
from aero2sim.params import HardwareParams  # noqa: E402


def main(seeds=(0, 1, 2)) -> None:
    true = HardwareParams().replace(**TRUE)
    zs = []
    for seed in seeds:
        t0 = time.perf_counter()
        _, Y, U, _ = pd_log(true, duration=60.0, seed=seed)
        t_sim = time.perf_counter() - t0
        seg = segment(Y, U)
        n = seg.n
        t0 = time.perf_counter()
        res_all = ident.Calibrator(HardwareParams(), fit_offsets=False).fit([seg]).result_
        t_all = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = ident.Calibrator(HardwareParams(), fit_offsets=False).fit([seg.slice(0, n // 2)]).result_
        t_half = time.perf_counter() - t0
        z = {k: (v["value"] - TRUE[k]) / v["stderr"] for k, v in res.fitted.items() if k in TRUE}
        zs.extend(z.values())
        test = seg.slice(n // 2, n)
        fits = {
            name: ident.score(m, [test], start_step=0.1).fits
            for name, m in (
                ("calibrated", ident.HardwareModel(res.params)),
                ("paper", ident.model_by_name("paper")),
                ("table1", ident.model_by_name("table1")),
                ("prior", ident.HardwareModel(HardwareParams())),
            )
        }
        pres = {n: res_all.kept_prior.get(n, "fitted") for n in ("presliding_pitch", "presliding_yaw")}
        print(f"   pre-sliding stiffness (truth 0): {pres}")
        print(
            f"seed {seed}: simulate 60 s {t_sim:.1f} s; calibrate 60 s log {t_all:.1f} s "
            f"(nfev {res_all.nfev}), first 30 s {t_half:.1f} s (nfev {res.nfev}); max |z| "
            f"{max(abs(v) for v in z.values()):.2f}"
        )
        for name, f in fits.items():
            print(f"   {name:10s} " + "  ".join(f"{h}: {f[h]['pitch']:.1f}/{f[h]['yaw']:.1f}" for h in f))
    zs = np.array(zs)
    print(
        f"z-scores over {len(seeds)} seeds x {len(TRUE)} parameters: mean {zs.mean():+.2f}, "
        f"sd {zs.std():.2f} (1 if the standard errors are right), max |z| {np.abs(zs).max():.2f}"
    )
    real = Path(__file__).resolve().parents[2] / "shared" / "real" / "NO_WEIGHTS_4V.mat"
    if real.exists():
        from pipeline.calibration import RigCalibrator
        from pipeline.logs import read_run

        t0 = time.perf_counter()
        cal = (
            RigCalibrator(holdout=0.5)
            .fit([read_run(real, mapping="quanser-open-loop-11")], ["NO_WEIGHTS_4V"])
            .calibration_
        )
        dt = time.perf_counter() - t0
        print(f"real NO_WEIGHTS_4V (88.8 s, first half fitted): {dt:.1f} s including scoring")
        for name, s in cal.scores.items():
            print(f"   {name:10s} " + "  ".join(f"{h}: {s.fits[h]['pitch']:.1f}" for h in s.fits))
        ol = cal.open_loop.get("NO_WEIGHTS_4V") or {}
        if ol:
            e = ol["error"]
            print(
                f"   natural frequency (free run vs measured) {100 * e['omega_d']:+.1f} %, steady pitch "
                f"{100 * e['steady_pitch_free_run']:+.1f} %; presliding_pitch "
                f"{cal.result.fitted.get('presliding_pitch', {}).get('value', 'kept prior')}"
            )


if __name__ == "__main__":
    main()
