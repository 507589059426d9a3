"""Friction of the bearings: Karnopp stick-slip in the hardware plant (aero2sim.friction)."""

import numpy as np

from aero2sim.friction import STICK_SPEED, stick_slip
from aero2sim.params import HardwareParams
from aero2sim.plant import HardwarePlant


def test_stick_slip_law():
    rate = np.array([0.0, 0.0, 0.0, 0.5, -0.5, 0.5 * STICK_SPEED])
    applied = np.array([0.004, -0.009, 0.009, 0.0, 0.001, -0.002])
    fric, stuck = stick_slip(rate, applied, static=0.008, sliding=0.005)
    np.testing.assert_array_equal(stuck, [True, False, False, False, False, True])
    np.testing.assert_allclose(fric, [0.004, -0.005, 0.005, 0.005, -0.005, -0.002])


def _hold(static, torque, seconds=2.0):
    """Yaw axis released at rest under a constant disturbance torque (motors off)."""
    p = HardwareParams(static_yaw=static, coulomb_yaw=0.004, Kyp=0.0, Kpy=0.0, Ksp=0.0)
    plant = HardwarePlant([p])
    plant.set_state([0.0, 0.3, 0.0, 0.0])
    tau = np.array([[0.0, torque]])
    for _ in range(int(seconds * 500)):
        plant.step(np.zeros((1, 2)), np.zeros((1, 2)), tau)
    return plant


def test_axis_held_below_breakaway_and_sliding_above():
    held = _hold(0.008, 0.007)
    assert held.q[0, 1] == 0.3 and held.w[0, 1] == 0.0  # not one bit of motion
    free = _hold(0.008, 0.009)
    # breaks away, then slides with the Coulomb torque: a = (9 - 4) mN m / Jy - viscous
    assert free.q[0, 1] > 0.3 + 0.5 * 0.8 * (0.005 / HardwareParams().Jy) * 2.0**2
    plain = _hold(0.0, 0.007)  # no breakaway torque: smoothed Coulomb, the torque wins
    assert plain.q[0, 1] > 0.35


def test_sliding_axis_comes_to_rest_and_stays():
    p = HardwareParams(static_yaw=0.006, coulomb_yaw=0.004, Kyp=0.0, Kpy=0.0)
    plant = HardwarePlant([p])
    plant.set_state([0.0, 0.0, 0.0, 0.4])
    for _ in range(2000):
        plant.step(np.zeros((1, 2)), np.zeros((1, 2)))
    stop = plant.q[0, 1]
    assert plant.w[0, 1] == 0.0 and 0.0 < stop < 0.4 * 0.4 / (2 * 0.004 / p.Jy) * 1.01
    for _ in range(500):
        plant.step(np.zeros((1, 2)), np.zeros((1, 2)))
    assert plant.q[0, 1] == stop


def test_presliding_stiffness_takes_precedence_over_a_breakaway_torque():
    """An axis with both keeps Dahl friction: the calibration may search both without a conflict."""
    both = HardwarePlant([HardwareParams(static_yaw=0.01, presliding_yaw=0.01, coulomb_yaw=0.004)])
    assert both.static[0, 1] == 0.0 and both.dahl and not both.stick


def test_a_dahl_axis_of_a_stick_slip_run_does_not_stick():
    """Pitch with a breakaway torque, yaw with a pre-sliding stiffness: under a torque below its Coulomb
    level the yaw deflects on its Dahl spring (torque / sigma), it is never frozen as stuck."""
    p = HardwareParams(static_pitch=0.002, presliding_yaw=0.05, coulomb_yaw=0.004, Kyp=0.0, Kpy=0.0, Ksp=0.0)
    plant = HardwarePlant([p])
    assert plant.stick and plant.dahl
    plant.set_state([0.0, 0.3, 0.0, 0.0])
    tau = np.array([[0.0, 0.002]])
    for _ in range(1000):
        plant.step(np.zeros((1, 2)), np.zeros((1, 2)), tau)
    assert 0.3 + 0.01 < plant.q[0, 1] < 0.3 + 3 * 0.002 / 0.05  # it moved, within a few spring deflections
