"""Builders shared by the calibration tests (and ``bench/bench_calibrate.py``): a simulated PD-controlled rig.

The closed-loop case of issue 5: a PD-controlled rig with saturating +-24 V steps,
logged with state and voltages only, simulated with HardwarePlant and known
(perturbed) parameters :data:`TRUE`.
"""

from __future__ import annotations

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
