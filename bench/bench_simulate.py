"""Speed of the simulator (compiled kernel), beside its peers measured in the same run.

Figures (issue 13 targets in brackets):

* kernel, 200 runs x 60 s, hardware plant, random scenarios, 1 and 2 processes (library call);
* one 60 s run after the first call [<= 0.2 s];
* the numpy reference loop on the same runs (the kernel's oracle), per simulated second;
* python-control ``input_output_response`` on the same closed loop, one run each, best of several
  [kernel >= 1,000x faster per simulated second];
* the one-time compile (a fresh numba cache directory, in a subprocess) and the load of that cache
  by a later process;
* where a run's time goes in the CLI's worker tasks (CPU per run: simulating, splitting into a Run,
  writing its Parquet log), and what the CLI's parent spends alone (imports, loading the compiled loop,
  the interpreter's exit, without and with ``gc.freeze()`` first);
* from the CLI: ``aero2 simulate --scenario random --runs 200 --duration 60 --format parquet`` as a
  whole process [>= 5,000x real time, <= 2.4 s], wall and CPU time (the process and its workers).

On a machine shared with other work the wall times swing with the load; the one-run and peer figures
are therefore also taken as CPU time (``time.process_time``, best of several), which the load moves much
less, and the ratio is given both ways.

The peer is the same continuous closed loop (plant ODE incl. motor dynamics, thrust ~
Omega|Omega|, friction, 1P imbalance; continuous LQI on the true state) as a
``control.nlsys`` with a scalar right-hand side, integrated by ``input_output_response``
(solve_ivp, RK45, steps capped at 2 ms). It does less than ours (no quantisation, no sensors),
so the ratio is conservative.

Usage: python bench/bench_simulate.py [--runs 200] [--duration 60] [--peer-duration 5] [--no-cli]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import control as ct
import numpy as np

from aero2sim.control import LQRController
from aero2sim.params import HardwareParams
from aero2sim.scenarios import random_scenarios
from aero2sim.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]


def ours(n_runs: int, duration: float, workers: int = 1, engine: str = "auto", clock=time.perf_counter) -> float:
    scs = random_scenarios(n_runs, seed=0, duration=duration)
    t0 = clock()
    simulate(scs, model="hardware", workers=workers, engine=engine)
    return clock() - t0


def _python(code: str, env: dict | None = None) -> float:
    """Wall time [s] of ``code`` in a fresh interpreter (the figure it prints)."""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env={**os.environ, **(env or {})}, cwd=ROOT
    )
    if out.returncode:
        raise RuntimeError(out.stderr)
    return float(out.stdout.split()[-1])


_FIRST_CALL = """
import time
t0 = time.perf_counter()
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
simulate([Scenario(duration=1.0)], engine="compiled")
print(time.perf_counter() - t0)
"""


def compile_cost() -> tuple[float, float]:
    """(first call with an empty cache, first call of a later process) [s], each in a fresh interpreter."""
    with tempfile.TemporaryDirectory() as cache:
        env = {"NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        return _python(_FIRST_CALL, env), _python(_FIRST_CALL, env)


def cli(n_runs: int, duration: float) -> tuple[float, float]:
    """(wall time, CPU time of the process and its workers) [s] of the whole ``aero2 simulate ... --format
    parquet`` process; the CPU time says what a machine without other load would need, at most."""
    import resource

    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "pipeline.cli", "simulate", "--scenario", "random", "--runs", str(n_runs)]
        cmd += ["--duration", str(duration), "--format", "parquet", "--out", out]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def stages(n_runs: int, duration: float) -> dict[str, float]:
    """CPU time [s] per run of each step of the CLI's worker tasks (:data:`pipeline.simulation.COMPILED_TASK`
    runs a task): simulating, splitting the result into Runs, writing each run's Parquet log. This process
    first takes the workers' memory settings (:func:`aero2sim.workers.keep_freed_memory`)."""
    from aero2sim.workers import keep_freed_memory
    from pipeline.logs import write_run
    from pipeline.run import runs_from_simulation
    from pipeline.simulation import COMPILED_TASK

    keep_freed_memory()

    scs = random_scenarios(n_runs, seed=0, duration=duration)
    clock, cost = time.process_time, dict.fromkeys(("simulate", "split", "write"), 0.0)
    with tempfile.TemporaryDirectory() as out:
        for k in range(0, n_runs, COMPILED_TASK):
            t0 = clock()
            res = simulate(scs[k : k + COMPILED_TASK], model="hardware")
            t1 = clock()
            runs = runs_from_simulation(res)
            t2 = clock()
            for i, r in enumerate(runs):
                write_run(r, Path(out) / f"run{k + i:04d}.parquet")
            t3 = clock()
            cost["simulate"] += t1 - t0
            cost["split"] += t2 - t1
            cost["write"] += t3 - t2
    return {k: v / n_runs for k, v in cost.items()}


_PARENT = """
import resource, sys, time
c = time.process_time
t0 = c()
import pipeline.cli, pipeline.simulation, pyarrow.parquet  # what the command's parent imports
from aero2sim.kernel import load
t1 = c()
load()  # the compiled loop, loaded before the fork
t2 = c()
sys.argv = ["aero2", "simulate", "--runs", "1", "--duration", "1", "--out", sys.argv[1]]
import contextlib, io
with contextlib.redirect_stdout(io.StringIO()):
    pipeline.cli.main(sys.argv[1:])
if sys.argv[-1].endswith("frozen.parquet"):
    import gc
    gc.freeze()
r = resource.getrusage(resource.RUSAGE_SELF)
print(t1 - t0, t2 - t1, r.ru_utime + r.ru_stime)
"""


def parent_costs(rounds: int = 3) -> tuple[float, float, float, float]:
    """CPU [s] the CLI's parent spends alone, in fresh interpreters (medians of ``rounds``): importing what it
    imports, loading the compiled loop, and exiting (from the command's end to the process's end), the
    last without and with ``gc.freeze()`` before the exit (the interpreter's last collections then skip
    every object the process holds)."""
    import resource
    import statistics

    imports, loads, exits, frozen = [], [], [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(rounds):
            for name, sink in (("plain.parquet", exits), ("frozen.parquet", frozen)):
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                res = subprocess.run(
                    [sys.executable, "-c", _PARENT, str(Path(out) / name)],
                    capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                )  # fmt: skip
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                if res.returncode:
                    raise RuntimeError(res.stderr)
                t_imp, t_load, at_end = map(float, res.stdout.split()[-3:])
                total = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
                sink.append(total - at_end)
                imports.append(t_imp)
                loads.append(t_load)
    med = statistics.median
    return med(imports), med(loads), med(exits), med(frozen)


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


def peer(duration: float, clock=time.perf_counter) -> float:
    """python-control's input_output_response; steps capped at our 2 ms integration step.

    Without the cap RK45 (rtol 1e-3) steps over the rotor's 1P forcing and the 500 Hz
    detail the sensors need; with it both integrate the same dynamics on the same grid.
    """
    sys = peer_system(HardwareParams())
    T = np.arange(0.0, duration, 1.0 / 500.0)
    t0 = clock()
    ct.input_output_response(sys, T, 0, X0=np.zeros(10), solve_ivp_kwargs={"max_step": 2e-3})
    return clock() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--peer-duration", type=float, default=5.0)
    ap.add_argument("--reference-runs", type=int, default=20, help="runs of the numpy reference (x --duration)")
    ap.add_argument("--workers", type=int, default=2, help="processes (the machine has 2 cores)")
    ap.add_argument("--no-cli", action="store_true", help="skip the whole-process CLI figures")
    a = ap.parse_args()
    first, later = compile_cost()
    print(f"compile: first call with an empty numba cache {first:.1f} s; a later process loads it: {later:.2f} s")
    ours(2, 1.0)  # warm-up in this process (imports, cache load)
    t_one = min(ours(1, a.duration) for _ in range(5))
    cpu_one = min(ours(1, a.duration, clock=time.process_time) for _ in range(5))
    t_proc = ours(a.runs, a.duration, 1)
    t_par = ours(a.runs, a.duration, a.workers)
    t_ref = ours(a.reference_runs, a.duration, 1, engine="numpy")
    t_ker = ours(a.reference_runs, a.duration, 1, engine="compiled")
    t_peer = min(peer(a.peer_duration) for _ in range(2))
    cpu_peer = min(peer(a.peer_duration, clock=time.process_time) for _ in range(2))
    sim = a.runs * a.duration
    rate = sim / t_par
    peer_rate = a.peer_duration / t_peer
    ok = lambda good: "OK" if good else "MISSED"  # noqa: E731
    print(f"kernel: {a.runs} runs x {a.duration:g} s, 1 process: {t_proc:.2f} s -> {sim / t_proc:,.0f}x real time")
    print(f"kernel: {a.runs} runs x {a.duration:g} s, {a.workers} processes: {t_par:.2f} s -> {rate:,.0f}x real time")
    print(f"kernel: 1 run x {a.duration:g} s after the first call: {t_one:.3f} s (target <= 0.2 s): {ok(t_one <= 0.2)}")
    ref_sim = a.reference_runs * a.duration
    print(
        f"numpy reference: {a.reference_runs} runs x {a.duration:g} s: {t_ref:.2f} s ({ref_sim / t_ref:,.0f}x real "
        f"time); kernel on the same runs {t_ker:.2f} s: {t_ref / t_ker:,.1f}x faster"
    )
    print(
        f"peer : python-control input_output_response, 1 run x {a.peer_duration:g} s in {t_peer:.2f} s "
        f"-> {peer_rate:,.1f}x real time"
    )
    ratio = (a.duration / t_one) / peer_rate
    cpu_ratio = (a.duration / cpu_one) / (a.peer_duration / cpu_peer)
    print(
        f"ratio: one run, kernel / peer per simulated second (best of 5 and of 2) = {ratio:,.0f}x wall time, "
        f"{cpu_ratio:,.0f}x CPU time (one run {cpu_one * 1e3:.1f} ms CPU, the peer {cpu_peer:.2f} s CPU) "
        f"(target >= 1,000x): {ok(ratio >= 1000)} wall, {ok(cpu_ratio >= 1000)} CPU; "
        f"the batch in one process: {(sim / t_proc) / peer_rate:,.0f}x"
    )
    st = stages(20, a.duration)
    print(
        "task : CPU per run in the CLI's worker tasks: "
        + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in st.items())
        + f"; {sum(st.values()) * 1e3:.1f} ms in all ({a.runs} runs on {a.workers} cores: "
        f"{sum(st.values()) * a.runs / a.workers:.2f} s, start-up aside)"
    )
    imp, load_s, exit_s, exit_frozen = parent_costs()
    print(
        f"parent: CPU alone in the CLI's parent: imports {imp:.2f} s, loading the compiled loop {load_s:.2f} s, "
        f"the interpreter's exit {exit_s:.2f} s ({exit_frozen:.2f} s after gc.freeze())"
    )
    if not a.no_cli:
        t_cli, cpu_cli = cli(a.runs, a.duration)
        print(
            f"CLI  : aero2 simulate --runs {a.runs} --duration {a.duration:g} --format parquet, whole process: "
            f"{t_cli:.2f} s -> {sim / t_cli:,.0f}x real time (target <= 2.4 s, >= 5,000x): {ok(t_cli <= 2.4)}; "
            f"CPU {cpu_cli:.2f} s (on {a.workers} idle cores no less than {cpu_cli / a.workers:.2f} s)"
        )


if __name__ == "__main__":
    main()
