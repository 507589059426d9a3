"""Speed of the fault estimator on 60 s, 500 Hz logs: real-time factors and ratios to peers.

Run: ``python bench/bench_estimator.py [--runs 50] [--repeat 3] [--peer-seconds 5]``

All numbers come from one process, on logs simulated with :func:`aero2sim.simulation.simulate`
(60 s, square-wave reference, gamma = 0.3 / 0.5 from 20 s): the paper model for the
paper-model filter and its peers, the hardware plant for the hardware-model filter.

* ``run``   -- :meth:`AugmentedKalmanFilter.run` (two-stage, whole log vectorised over time),
  one log and ``--runs`` logs;
* ``step``  -- the same filter called sample by sample, batched over ``--runs`` runs (what
  the closed-loop simulator does);
* ``augmented (paper eq. 12-18)`` -- the 6-state filter with its time-varying Riccati
  recursion, batched with numpy;
* peers, one run, per step: ``filterpy`` (``filterpy.kalman.KalmanFilter`` predict/update on
  the same 6-state model; skipped if filterpy is not installed) and a plain numpy loop.

The real-time factor is simulated seconds / wall seconds (aggregate over runs). Peers and
per-step filters are timed on ``--peer-seconds`` of log and scaled to 60 s.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from aero2sim.estimation import AugmentedKalmanFilter
from aero2sim.scenarios import Scenario
from aero2sim.simulation import STATE, simulate

DURATION = 60.0


def logs(model: str, n_runs: int):
    """(u, y, dt) of ``n_runs`` simulated 60 s logs: (runs, T, 2), (runs, T, 4)."""
    scs = [Scenario(duration=DURATION, gamma=(0.3, 0.5), onset=20.0, seed=i) for i in range(n_runs)]
    res = simulate(scs, model=model, controller="lqr_ff" if model == "paper" else "lqi")
    u = np.stack([res.signal("voltage0"), res.signal("voltage1")], -1)
    y = np.stack([res.signal(k) for k in STATE], -1)
    return u, y, 1.0 / res.sample_rate


def peer_model(f: AugmentedKalmanFilter):
    """The 6-state augmented model (eq. 13) of the paper filter ``f``: F(u), Q, R, H."""
    Q = np.zeros((6, 6))
    Q[:4, :4] = f.Q_
    Q[4:, 4:] = np.eye(2) * f.gamma_noise**2 * f.dt
    H = np.hstack([np.eye(4), np.zeros((4, 2))])
    return Q, f.R_, H


def plain_loop_akf(u: np.ndarray, y: np.ndarray, f: AugmentedKalmanFilter) -> np.ndarray:
    """Peer: a per-step, single-run augmented KF written the straightforward way in numpy."""
    Ad, Bd = f.Ad_, f.Bd_
    Q, R, H = peer_model(f)
    x = np.concatenate([y[0], [0.0, 0.0]])
    P = np.diag([*np.diag(R), 1.0, 1.0])
    out = np.zeros((len(y), 2))
    for k in range(1, len(y)):
        F = np.eye(6)
        F[:4, :4] = Ad
        F[:4, 4:] = -Bd * u[k - 1]
        x = F @ x
        x[:4] += Bd @ u[k - 1]
        P = F @ P @ F.T + Q
        S = H @ P @ H.T + R
        K = P @ H.T @ np.linalg.inv(S)
        x = x + K @ (y[k] - H @ x)
        P = (np.eye(6) - K @ H) @ P
        out[k] = np.clip(x[4:], 0, 1)
    return out


def filterpy_akf(u: np.ndarray, y: np.ndarray, f: AugmentedKalmanFilter) -> np.ndarray | None:
    """Peer: the same 6-state filter with ``filterpy.kalman.KalmanFilter`` (None if not installed)."""
    try:
        from filterpy.kalman import KalmanFilter
    except ImportError:
        return None
    Q, R, H = peer_model(f)
    kf = KalmanFilter(dim_x=6, dim_z=4, dim_u=2)
    kf.x = np.concatenate([y[0], [0.0, 0.0]])[:, None]
    kf.P = np.diag([*np.diag(R), 1.0, 1.0])
    kf.Q, kf.R, kf.H = Q, R, H
    B = np.zeros((6, 2))
    B[:4] = f.Bd_
    out = np.zeros((len(y), 2))
    F = np.eye(6)
    F[:4, :4] = f.Ad_
    for k in range(1, len(y)):
        F[:4, 4:] = -f.Bd_ * u[k - 1]
        kf.predict(u=u[k - 1][:, None], B=B, F=F)
        kf.update(y[k][:, None])
        out[k] = np.clip(kf.x[4:, 0], 0, 1)
    return out


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def steps(est: AugmentedKalmanFilter, u: np.ndarray, y: np.ndarray, T: int) -> None:
    est.reset(u.shape[0])
    up = np.zeros((u.shape[0], 2))
    for k in range(T):
        est.step(up, y[:, k])
        up = u[:, k]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50, help="batch size (default 50)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions, best time kept (default 3)")
    ap.add_argument(
        "--peer-seconds",
        type=float,
        default=5.0,
        help="seconds of log the per-step filters process (timed, then scaled to 60 s)",
    )
    args = ap.parse_args(argv)
    n = args.runs
    up, yp, dt = logs("paper", n)
    uh, yh, _ = logs("hardware", n)
    T = up.shape[1]
    Tp = int(args.peer_seconds / dt)
    scale = DURATION / args.peer_seconds
    paper = AugmentedKalmanFilter.for_model("paper")
    hw = AugmentedKalmanFilter.for_model("hardware")
    hw_base = AugmentedKalmanFilter.for_model("hardware", baseline=(0.0, 10.0))
    aug = AugmentedKalmanFilter(method="augmented")
    rows = []

    def add(name, wall, runs, scaled=1.0):
        rows.append((name, runs, wall * scaled, runs * DURATION / (wall * scaled)))

    r = args.repeat
    add("run, paper model, 1 log", best_of(lambda: paper.run(up[:1], yp[:1]), r), 1)
    add(f"run, paper model, {n} logs", best_of(lambda: paper.run(up, yp), max(1, r - 1)), n)
    add("run, hardware model, 1 log", best_of(lambda: hw.run(uh[:1], yh[:1]), r), 1)
    add(f"run, hardware model, {n} logs", best_of(lambda: hw.run(uh, yh), max(1, r - 1)), n)
    add("run, hardware + baseline calibration, 1 log", best_of(lambda: hw_base.run(uh[:1], yh[:1]), r), 1)
    add(f"step, paper model, {n} runs batched", best_of(lambda: steps(paper, up, yp, Tp), 1), n, scale)
    add(f"step, hardware model, {n} runs batched", best_of(lambda: steps(hw, uh, yh, Tp), 1), n, scale)
    add("augmented (paper eq. 12-18), 1 run", best_of(lambda: steps(aug, up[:1], yp[:1], Tp), 1), 1, scale)
    add(f"augmented (paper eq. 12-18), {n} runs", best_of(lambda: steps(aug, up, yp, Tp), 1), n, scale)
    have_filterpy = filterpy_akf(up[0, :10], yp[0, :10], aug) is not None
    if have_filterpy:
        add(
            "filterpy KalmanFilter (peer), 1 run",
            best_of(lambda: filterpy_akf(up[0, :Tp], yp[0, :Tp], aug), 1),
            1,
            scale,
        )
    add(
        "plain numpy per-step loop (peer), 1 run",
        best_of(lambda: plain_loop_akf(up[0, :Tp], yp[0, :Tp], aug), 1),
        1,
        scale,
    )

    late = np.arange(T) * dt >= 30.0
    g_paper = paper.run(up[:1], yp[:1]).gamma_hat[0, late].mean(0)
    g_hw = hw.run(uh[:1], yh[:1]).gamma_hat[0, late].mean(0)
    g_peer = plain_loop_akf(up[0], yp[0], aug)[late].mean(0)
    print(f"logs: {DURATION:.0f} s at {1 / dt:.0f} Hz ({T} samples); batch {n} runs")
    print(
        f"mean gamma over 30-60 s (true 0.3, 0.5): paper filter {g_paper.round(3)}, "
        f"hardware filter on the hardware plant {g_hw.round(3)}, plain peer {g_peer.round(3)}"
    )
    print(f"{'implementation':48s} {'runs':>5s} {'wall [s]':>10s} {'x real time':>12s}")
    for name, runs, wall, rtf in rows:
        print(f"{name:48s} {runs:5d} {wall:10.4f} {rtf:12.0f}")
    peers = [row for row in rows if "(peer)" in row[0]]
    for peer in peers:
        print(f"ratios to {peer[0]} ({peer[3]:.0f}x real time):")
        for name, _, _, rtf in rows:
            if "(peer)" not in name:
                print(f"  {name:46s} {rtf / peer[3]:10.1f}x")


if __name__ == "__main__":
    main()
