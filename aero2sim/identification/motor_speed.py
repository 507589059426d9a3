"""Rotor speed from the voltages when it is not logged: the motor model run alone.

The motor is :class:`aero2sim.motor.DCMotor`, as the hardware plant holds it
(:attr:`aero2sim.plant.HardwarePlant.motor`); nothing here re-states its equations.
"""

from __future__ import annotations

import numpy as np

from ..params import HardwareParams
from ..plant import HardwarePlant

__all__ = ["motor_step", "estimate_speed"]


def motor_step(plant: HardwarePlant, om: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Rotor speeds (runs, 2) [rad/s] one sample after ``om`` under voltages ``V`` (runs, 2) [V].

    The rotor alone, advanced as :meth:`~aero2sim.plant.HardwarePlant.step` does it:
    ``plant.n_sub`` explicit-midpoint steps of :meth:`aero2sim.motor.DCMotor.step`
    with the plant's per-run motor constants. The motors do not depend on the body
    state, so their speed can be run ahead of a window
    (``tests/test_identification.py`` checks this against the plant).
    """
    for _ in range(plant.n_sub):
        om = plant.motor.step(om, V, plant.h)[1]
    return om


def estimate_speed(
    params: HardwareParams, V: np.ndarray, dt: float, n_sub: int = 2, om0: np.ndarray | None = None
) -> np.ndarray:
    """Rotor speeds (T, 2) [rad/s] from the voltages ``V`` (T, 2) [V] by the motor model alone.

    Starts at ``om0`` (2,) (default: steady speed of the first voltage); the speed at
    sample ``k`` is the one reached under ``V[:k]``, with ``n_sub`` substeps per
    sample period ``dt`` [s] (:func:`motor_step`).
    """
    V = np.asarray(V, float)
    plant = HardwarePlant([params], dt=dt, n_sub=n_sub)
    om = params.steady_speed(V[0])[None, :] if om0 is None else np.asarray(om0, float).reshape(1, 2)
    out = np.empty_like(V)
    for k in range(V.shape[0]):
        out[k] = om[0]
        om = motor_step(plant, om, V[k : k + 1])
    return out
