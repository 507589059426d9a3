"""Builders shared by the calibration tests (and ``bench/bench_calibrate.py``): a simulated PD-controlled rig.

The closed-loop case of issue 5: a PD-controlled rig with saturating +-24 V steps,
logged with state and voltages only, simulated with HardwarePlant and known
(perturbed) parameters :data:`TRUE`. :func:`calibrate_simulated_rig` is the one ``aero2 calibrate``
of such a log that the CLI and report tests share (``tests/conftest.py``'s ``simulated_rig``).
"""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aero2sim import identification as ident
from aero2sim.params import HardwareParams
from aero2sim.plant import HardwarePlant
from aero2sim.sensors import EncoderTach

#: the "real" rig of the synthetic tests: every fittable body/motor constant moved off the prior
TRUE = dict(
    Kpp=0.0042,
    Kyy=0.0050,
    Kyp=-0.0026,
    Kpy=0.0011,
    Ksp=0.0095,
    Dp=0.0035,
    Dy=0.0028,
    coulomb_pitch=3e-4,
    coulomb_yaw=2e-4,
    Jr=2.2e-5,
    motor_drag=2.0e-7,
)
LEVELS_P = (0.0, 0.3, -0.2, 0.35, -0.3, 0.1, 0.25, -0.35)
LEVELS_Y = (0.0, 0.9, -0.6, 1.0, -0.9, 0.4)


def pd_log(params: HardwareParams, duration: float = 40.0, seed: int = 0, dt: float = 0.002):
    """PD step log of a simulated rig: (t, measured [pitch, yaw, rates], voltages, true states).

    Pitch steps every 4 s, yaw steps every 5.5 s; V0 = 60 e_p - 25 w_p + 4,
    V1 = 40 e_y - 30 w_y + 0.6 V0 (yaw feed-forward of the main rotor's reaction),
    both saturated at +-24 V; encoders quantised, rates by the software tachometer.
    """
    rng = np.random.default_rng(seed)
    T = int(round(duration / dt))
    t = np.arange(T) * dt
    pr = np.array([LEVELS_P[int(x // 4.0) % len(LEVELS_P)] for x in t])
    yr = np.array([LEVELS_Y[int(x // 5.5) % len(LEVELS_Y)] for x in t])
    plant = HardwarePlant([params], dt=dt, n_sub=2)
    res = np.array([2 * np.pi / params.pitch_counts, 2 * np.pi / params.yaw_counts])
    sens = EncoderTach(1, res, rng.uniform(0, 1, (1, 2)) * res, fc=50.0, dt=dt)
    Y, U, X = np.empty((T, 4)), np.empty((T, 2)), np.empty((T, 4))
    g = np.zeros((1, 2))
    for k in range(T):
        X[k] = plant.states[0]
        y = sens.measure(plant.q, plant.w)[0]
        Y[k] = y
        v0 = 60 * (pr[k] - y[0]) - 25 * y[2] + 4.0
        v1 = 40 * (yr[k] - y[1]) - 30 * y[3] + 0.6 * v0
        U[k] = np.clip([v0, v1], -24.0, 24.0)
        plant.step(U[k][None], g)
    return t, Y, U, X


def segment(Y, U, dt=0.002, name="pd"):
    """A Segment of measured angles ``Y[:, :2]`` and voltages ``U``, rates by causal Savitzky-Golay."""
    q = Y[:, :2]
    w = np.stack([ident.causal_rates(q[:, j], dt, ident.select_rate_window(q[:, j], dt)) for j in range(2)], 1)
    return ident.Segment(q, w, U, dt, log=name)


def write_pd_log(path, seed: int, duration: float = 14.0, flip_pitch: bool = False) -> Path:
    """:func:`pd_log` of the :data:`TRUE` rig written as a log file (format from the suffix), pitch
    negated with ``flip_pitch`` (a rig whose positive pitch is the plant's negative)."""
    import pandas as pd

    from pipeline.logs import write_run
    from pipeline.run import Run, RunMeta

    true = HardwareParams().replace(**TRUE)
    t, Y, U, _ = pd_log(true, duration=duration, seed=seed)
    df = pd.DataFrame(
        {
            "pitch": -Y[:, 0] if flip_pitch else Y[:, 0],
            "yaw": Y[:, 1],
            "pitch_rate": Y[:, 2],
            "yaw_rate": Y[:, 3],
            "voltage0": U[:, 0],
            "voltage1": U[:, 1],
        },
        index=pd.Index(t, name="time"),
    )
    write_run(Run(df, RunMeta(sample_rate=500.0, source="simulation")), path)
    return Path(path)


@dataclass(frozen=True)
class CalibratedRig:
    """One ``aero2 calibrate LOG --out RIG --report REPORT --json`` of a simulated rig, and what it said."""

    log: Path  #: the calibration log: 14 s, pitch flipped
    other: Path  #: another log of the same rig (8 s, pitch flipped), for --validate
    rig: Path  #: the rig file written
    report: Path  #: the calibration report written
    code: int  #: the command's exit code
    summary: dict  #: its --json output
    err: str  #: what it wrote on stderr


def calibrate_simulated_rig(folder: Path) -> CalibratedRig:
    """Write two logs of the :data:`TRUE` rig (pitch flipped) into ``folder`` and calibrate on the first,
    through :func:`pipeline.cli.main` (the fit takes most of half a minute: done once per session)."""
    from pipeline.cli import main

    log = write_pd_log(folder / "rig-a.csv", seed=1, flip_pitch=True)
    other = write_pd_log(folder / "rig-b.csv", seed=2, duration=8.0, flip_pitch=True)
    rig, report = folder / "rig.yaml", folder / "report.html"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["calibrate", str(log), "--out", str(rig), "--report", str(report), "--json"])
    summary = json.loads(out.getvalue()) if code == 0 else {}
    return CalibratedRig(log, other, rig, report, code, summary, err.getvalue())
