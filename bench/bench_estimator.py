"""Speed of the fault estimator on 60 s, 500 Hz logs: real-time factors and ratios to peers.

Run: ``python bench/bench_estimator.py [--runs 200] [--repeat 3]``

Measured in one process, on the same synthetic log (the paper model in closed
loop is not needed for timing: open-loop square-wave voltages through the
published model, quantised encoders, software tachometers):

* ``two-stage run``      -- :meth:`AugmentedKalmanFilter.run` (default method),
  one log and ``--runs`` logs batched;
* ``two-stage step``     -- the same filter called sample by sample, batched
  over ``--runs`` (what the closed-loop simulator does);
* ``augmented (paper)``  -- ``method="augmented"``: eq. 12-18 with the
  time-varying Riccati recursion, batched with numpy;
* ``plain loop (peer)``  -- a straightforward per-step, per-run numpy Kalman
  filter of the same 6-state model (filterpy-style: ``F @ P @ F.T + Q``,
  ``np.linalg.inv`` of the innovation covariance), no batching.

The real-time factor is simulated seconds / wall seconds (aggregate over runs).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from aero2sim.estimator import AugmentedKalmanFilter, discretise
from aero2sim.params import PUBLISHED_A, PUBLISHED_B

DT = 1.0 / 500.0
DURATION = 60.0


def synthetic_log(n_runs: int, seed: int = 0):
    """(u, y) of shape (runs, T, 2), (runs, T, 4): 60 s, 500 Hz, gamma = 0.3 / 0.5 from 20 s."""
    rng = np.random.default_rng(seed)
    T = int(DURATION / DT)
    t = np.arange(T) * DT
    Ad, Bd, _ = discretise(PUBLISHED_A, PUBLISHED_B, DT)
    u = np.stack([4 + 3 * np.sign(np.sin(2 * np.pi * t / 7)), 1 + 2 * np.sign(np.sin(2 * np.pi * t / 5))], -1)
    u = np.repeat(u[None], n_runs, 0) + rng.normal(0, 0.5, (n_runs, T, 2))
    gam = np.where(t[:, None] >= 20.0, [0.3, 0.5], 0.0)
    x = np.zeros((n_runs, 4))
    X = np.empty((n_runs, T, 4))
    for k in range(T):
        X[:, k] = x
        x = x @ Ad.T + ((1 - gam[k]) * u[:, k]) @ Bd.T
    res = 2 * np.pi / np.array([2880, 4096])
    ang = res * np.floor(X[..., :2] / res)
    a = np.exp(-2 * np.pi * 50 * DT)
    from scipy.signal import lfilter

    rate = lfilter([1 - a], [1, -a], np.diff(ang, axis=1, prepend=ang[:, :1]) / DT, axis=1)
    return u, np.concatenate([ang, rate], -1)


def plain_loop_akf(u: np.ndarray, y: np.ndarray, f: AugmentedKalmanFilter) -> np.ndarray:
    """The peer: a per-step, single-run augmented KF written the straightforward way."""
    Ad, Bd = f.Ad_, f.Bd_
    Q = np.zeros((6, 6))
    Q[:4, :4] = f.Q_
    Q[4:, 4:] = np.eye(2) * f.gamma_noise**2 * DT
    R = f.R_
    H = np.hstack([np.eye(4), np.zeros((4, 2))])
    x = np.concatenate([y[0], [0.0, 0.0]])
    P = np.diag([*np.diag(R), 1.0, 1.0])
    out = np.empty((len(y), 2))
    out[0] = 0.0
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


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="batch size (default 200)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions, best time kept (default 3)")
    ap.add_argument("--peer-seconds", type=float, default=5.0,
                    help="seconds of log the slow peers process (timed, then scaled to 60 s)")
    args = ap.parse_args(argv)
    n = args.runs
    u, y = synthetic_log(n)
    u1, y1 = u[:1], y[:1]
    T = u.shape[1]
    f = AugmentedKalmanFilter()
    rows = []

    def add(name, seconds_of_log, wall, runs):
        rows.append((name, runs, wall, runs * seconds_of_log / wall))

    add("two-stage run, 1 log", DURATION, best_of(lambda: f.run(u1, y1), args.repeat), 1)
    add(f"two-stage run, {n} logs batched", DURATION, best_of(lambda: f.run(u, y), max(1, args.repeat - 1)), n)

    Tp = int(args.peer_seconds / DT)

    def steps(est, uu, yy, Tn):
        est.reset(uu.shape[0])
        up = np.zeros((uu.shape[0], 2))
        for k in range(Tn):
            est.step(up, yy[:, k])
            up = uu[:, k]

    add(f"two-stage step, {n} runs (simulator loop)", args.peer_seconds,
        best_of(lambda: steps(f, u, y, Tp), 1), n)
    add("two-stage step, 1 run", args.peer_seconds, best_of(lambda: steps(f, u1, y1, Tp), 1), 1)
    aug = AugmentedKalmanFilter(method="augmented")
    add("augmented (paper eq. 12-18), 1 run", args.peer_seconds, best_of(lambda: steps(aug, u1, y1, Tp), 1), 1)
    add(f"augmented (paper eq. 12-18), {n} runs", args.peer_seconds, best_of(lambda: steps(aug, u, y, Tp), 1), n)
    add("plain per-step loop (peer), 1 run", args.peer_seconds,
        best_of(lambda: plain_loop_akf(u1[0, :Tp], y1[0, :Tp], aug), 1), 1)

    # agreement (same model, same log): the fast filter and the peer estimate the same gamma
    g_fast = f.run(u1, y1).gamma_hat[0]
    g_peer = plain_loop_akf(u1[0], y1[0], aug)
    late = np.arange(T) * DT >= 30.0
    print(f"log: {DURATION:.0f} s at {1 / DT:.0f} Hz ({T} samples); batch {n} runs")
    print(f"gamma at 30-60 s (true 0.3, 0.5): two-stage {g_fast[late].mean(0).round(3)}, "
          f"plain peer {g_peer[late].mean(0).round(3)}")
    print(f"{'implementation':48s} {'runs':>5s} {'wall [s]':>10s} {'x real time':>12s}")
    for name, runs, wall, rtf in rows:
        print(f"{name:48s} {runs:5d} {wall:10.4f} {rtf:12.0f}")
    peer = rows[-1][3]
    print("ratios (real-time factor / plain per-step peer):")
    for name, runs, wall, rtf in rows[:-1]:
        print(f"  {name:46s} {rtf / peer:10.1f}x")
    print(f"  two-stage run, 1 log vs paper augmented, 1 run  {rows[0][3] / rows[4][3]:10.1f}x")


if __name__ == "__main__":
    main()
