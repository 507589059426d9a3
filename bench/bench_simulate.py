"""Speed of the batched hardware-plant simulation, against python-control in the same run.

Targets (issue 2): 200 runs x 60 s at 500 Hz in <= 10 s on 2 cores (>= 1,200x real time
in aggregate), and >= 100x faster per simulated second than python-control's
``input_output_response`` on the same closed loop (hardware plant + LQI).

The peer is the same continuous closed loop (plant ODE incl. motor dynamics, thrust ~
Omega|Omega|, friction, 1P imbalance; continuous LQI on the true state) as a
``control.nlsys`` with a scalar right-hand side, integrated by ``input_output_response``
(solve_ivp, RK45 defaults). It does less than ours (no quantisation, no sensors), so the
ratio is conservative.

Usage: python bench/bench_simulate.py [--runs 200] [--duration 60] [--peer-duration 5]
"""

from __future__ import annotations

import argparse
import math
import time

import control as ct
import numpy as np

from aero2sim.control import LQRController
from aero2sim.params import HardwareParams
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate


def ours(n_runs: int, duration: float, workers: int = 1) -> float:
    scs = [Scenario(duration=duration, seed=i, variation=0.1, blades=(i % 3, 0)) for i in range(n_runs)]
    t0 = time.perf_counter()
    simulate(scs, model="hardware", workers=workers)
    return time.perf_counter() - t0


def peer_system(p: HardwareParams) -> ct.NonlinearIOSystem:
    ctl = LQRController("lqi", v_max=None)
    K, Ki, M = ctl.K_, ctl.Ki_, ctl.M_
    w_op = p.omega_op
    U0 = p.residual_imbalance
    ref = (math.radians(20.0), math.radians(45.0))

    def rhs(t, x, u, params):
        th, ps, dth, dps, om0, om1, ph0, ph1, xi0, xi1 = x
        r0 = ref[0] if (t // 10.0) % 2 == 0 else -ref[0]
        r1 = ref[1] if (t // 12.5) % 2 == 0 else -ref[1]
        e = (r0 - th, r1 - ps)
        v = []
        for j in range(2):
            vj = (
                K[j, 0] * e[0]
                + K[j, 1] * e[1]
                - K[j, 2] * dth
                - K[j, 3] * dps
                + M[j, 0] * r0
                + M[j, 1] * r1
                - Ki[j, 0] * xi0
                - Ki[j, 1] * xi1
            )
            v.append(min(24.0, max(-24.0, vj)))
        dom, g = [], []
        for j, om in enumerate((om0, om1)):
            i = min(p.i_max, max(-p.i_max, (v[j] - p.km * om) / p.Rm))
            dom.append((p.km * i - p.motor_drag * om * abs(om)) / p.Jr)
            g.append(p.v_op * om * abs(om) / w_op**2)
        fric = lambda w, c: c * max(-1.0, min(1.0, w / 0.01))  # noqa: E731
        tp = (
            p.Dt * (p.Kpp * g[0] + p.Kpy * g[1])
            - p.Dp * dth
            - fric(dth, p.coulomb_pitch)
            - p.Ksp * math.sin(th)
            + p.hub_height * U0 * om0 * om0 * math.cos(ph0)
            - p.Dt * U0 * om1 * om1 * math.cos(ph1)
            + math.copysign(p.Jr, p.Kpy) * dom[1]
        )
        ty = (
            p.Dt * (p.Kyp * g[0] + p.Kyy * g[1])
            - p.Dy * dps
            - fric(dps, p.coulomb_yaw)
            + p.Dt * U0 * om0 * om0 * math.sin(ph0)
            + math.copysign(p.Jr, p.Kyp) * dom[0]
        )
        return [dth, dps, tp / p.Jp, ty / p.Jy, dom[0], dom[1], om0, om1, th - r0, ps - r1]

    return ct.nlsys(rhs, None, inputs=0, states=10, outputs=10, name="aero2_closed_loop")


def peer(duration: float) -> float:
    """python-control's input_output_response; steps capped at our 2 ms integration step.

    Without the cap RK45 (rtol 1e-3) steps over the rotor's 1P forcing and the 500 Hz
    detail the sensors need; with it both integrate the same dynamics on the same grid.
    """
    sys = peer_system(HardwareParams())
    T = np.arange(0.0, duration, 1.0 / 500.0)
    t0 = time.perf_counter()
    ct.input_output_response(sys, T, 0, X0=np.zeros(10), solve_ivp_kwargs={"max_step": 2e-3})
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--peer-duration", type=float, default=5.0)
    ap.add_argument("--workers", type=int, default=2, help="processes (the machine has 2 cores)")
    a = ap.parse_args()
    ours(4, 2.0)  # warm-up (imports, caches)
    t_one_proc = ours(a.runs, a.duration, 1)
    t_ours = ours(a.runs, a.duration, a.workers)
    t_one = ours(1, a.duration)
    t_peer = peer(a.peer_duration)
    sim_s = a.runs * a.duration
    ours_rate = sim_s / t_ours  # simulated seconds per wall second, aggregate
    peer_rate = a.peer_duration / t_peer
    print(
        f"ours : {a.runs} runs x {a.duration:g} s, 1 process: {t_one_proc:.2f} s "
        f"-> {sim_s / t_one_proc:,.0f}x real time"
    )
    print(
        f"ours : {a.runs} runs x {a.duration:g} s, {a.workers} processes: {t_ours:.2f} s -> {ours_rate:,.0f}x "
        f"real time (target <= 10 s, >= 1,200x): {'OK' if t_ours <= 10 and ours_rate >= 1200 else 'MISSED'}"
    )
    print(f"ours : 1 run x {a.duration:g} s in {t_one:.2f} s -> {a.duration / t_one:,.0f}x real time")
    print(
        f"peer : python-control input_output_response, 1 run x {a.peer_duration:g} s in {t_peer:.2f} s "
        f"-> {peer_rate:,.1f}x real time"
    )
    ratio = ours_rate / peer_rate
    print(
        f"ratio: ours/peer per simulated second = {ratio:,.0f}x (target >= 100x): {'OK' if ratio >= 100 else 'MISSED'}"
    )


if __name__ == "__main__":
    main()
