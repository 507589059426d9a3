"""LQR design and the paper model's closed loop (FACTS.md numbers)."""

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from aero2sim.control import LQRController, equilibrium, lqr_gain
from aero2sim.errors import ParameterError
from aero2sim.params import LQR_Q, LQR_R, PUBLISHED_A, PUBLISHED_B
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate

K_FACTS = np.array([[103.04, -29.13, 87.18, -21.34], [38.10, 81.56, 26.36, 50.39]])


def test_lqr_gain_matches_facts():
    assert_allclose(lqr_gain(), K_FACTS, atol=0.006)


def test_lqr_gain_solves_riccati():
    K, P, _ = ct.lqr(PUBLISHED_A, PUBLISHED_B, LQR_Q, LQR_R)
    A, B, Q, R = PUBLISHED_A, PUBLISHED_B, LQR_Q, LQR_R
    residual = A.T @ P + P @ A - P @ B @ np.linalg.solve(R, B.T) @ P + Q
    assert_allclose(residual, 0, atol=1e-8)
    assert_allclose(lqr_gain(), np.linalg.solve(R, B.T @ P))


@pytest.mark.parametrize("weights", [None, (100.0, 300.0)])
def test_lqr_gain_is_python_controls_bit_for_bit(weights):
    """lqr_gain solves the ARE as python-control's lqr does (without slycot), to the last bit."""
    pytest.importorskip("control")
    try:
        import slycot  # noqa: F401

        pytest.skip("python-control uses slycot here, another ARE solver")
    except ImportError:
        pass
    A, B, Q = PUBLISHED_A, PUBLISHED_B, LQR_Q
    if weights is not None:  # the LQI design's augmented plant
        A = np.block([[A, np.zeros((4, 2))], [np.eye(2, 4), np.zeros((2, 2))]])
        B = np.vstack([B, np.zeros((2, 2))])
        Q = np.diag(list(np.diag(LQR_Q)) + list(weights))
    K, _, _ = ct.lqr(A, B, Q, LQR_R)
    assert np.array_equal(lqr_gain(A, B, Q, LQR_R), np.asarray(K))


def test_closed_loop_poles_match_facts():
    poles = np.sort_complex(np.linalg.eigvals(PUBLISHED_A - PUBLISHED_B @ lqr_gain()))
    expected = np.sort_complex(np.array([-1.137 + 1.260j, -1.137 - 1.260j, -1.537 + 1.540j, -1.537 - 1.540j]))
    assert_allclose(poles, expected, atol=2e-3)


def test_equilibrium_input_holds_the_model_still():
    M = equilibrium()
    r = np.array([0.3, -0.7])
    x = np.array([r[0], r[1], 0, 0])
    assert_allclose(PUBLISHED_A @ x + PUBLISHED_B @ (M @ r), 0, atol=1e-12)


@pytest.mark.parametrize("axis,final,overshoot,rise", [(0, 0.892, 5.8, 1.19), (1, 1.0, 4.1, 1.0)])
def test_paper_model_step_reproduces_facts(axis, final, overshoot, rise):
    amp = (0.1, 0.0) if axis == 0 else (0.0, 0.1)
    sc = Scenario(duration=30, reference="square", pitch_half=100, yaw_half=100, pitch_amp=amp[0], yaw_amp=amp[1])
    r = simulate(sc, model="paper", controller="lqr", saturate=False)
    y = r.signal(("pitch", "yaw")[axis])[0]
    info = ct.step_info(y, r.t, yfinal=y[-1])
    assert y[-1] / 0.1 == pytest.approx(final, abs=0.001)
    assert info["Overshoot"] == pytest.approx(overshoot, abs=0.1)
    assert info["RiseTime"] == pytest.approx(rise, abs=0.01)


def test_feedforward_removes_pitch_error_on_the_design_model():
    sc = Scenario(duration=30, reference="square", pitch_half=100, yaw_half=100, pitch_amp=0.1, yaw_amp=0.0)
    r = simulate(sc, model="paper", controller="lqr_ff", saturate=False)
    assert r.signal("pitch")[0, -1] == pytest.approx(0.1, rel=1e-4)


def test_saturation_and_anti_windup():
    c = LQRController("lqi", v_max=24.0)
    c.reset(1)
    y = np.zeros((1, 4))
    r = np.array([[1.0, 0.0]])  # huge error: output saturates
    for _ in range(1000):
        u = c.step(r, y)
    assert np.all(np.abs(u) <= 24.0)
    # integrators of a run pushed into saturation hold still
    assert_allclose(c._xi, 0.0)


def test_integrator_removes_constant_input_bias():
    """An LQI loop on the linear model with a 10 % weaker actuator still reaches the reference."""
    sc = Scenario(
        duration=40, reference="square", pitch_half=100, yaw_half=100, pitch_amp=0.2, yaw_amp=0.3, gamma=(0.1, 0.1)
    )
    r = simulate(sc, model="paper", controller="lqi")
    assert r.signal("pitch")[0, -1] == pytest.approx(0.2, abs=2e-4)
    assert r.signal("yaw")[0, -1] == pytest.approx(0.3, abs=2e-4)
    r2 = simulate(sc, model="paper", controller="lqr_ff")
    assert abs(r2.signal("pitch")[0, -1] - 0.2) > 1e-3  # without integral the bias stays


def test_bad_controller_name():
    with pytest.raises(ParameterError, match="controller must be one of"):
        LQRController("pid")


def test_pd_controller_is_the_identified_lab_law():
    """PD on the encoder angle with a bilinear filtered derivative, as fitted to Quanser's log."""
    from scipy.signal import cont2discrete, lfilter

    from aero2sim.control import QUANSER_PD, PDController

    dt = 0.002
    t = np.arange(500) * dt
    ang = np.stack([0.2 * np.sin(3 * t), -0.4 * np.sin(2 * t) ** 2], 1)
    pd = PDController(v_max=None)
    pd.reset(1)
    ref = np.array([[0.1, -0.2]])
    u = np.array([pd.step(ref, np.c_[ang[k : k + 1], np.zeros((1, 2))])[0] for k in range(t.size)])
    for j in range(2):
        num, den, _ = cont2discrete(([QUANSER_PD["wc"][j], 0], [1, QUANSER_PD["wc"][j]]), dt, method="bilinear")
        deriv = lfilter(num.ravel(), den, ang[:, j] - ang[0, j])
        expect = QUANSER_PD["kp"][j] * (ref[0, j] - ang[:, j]) - QUANSER_PD["kd"][j] * deriv
        np.testing.assert_allclose(u[:, j], expect, rtol=1e-10, atol=1e-10)
    sat = PDController()
    sat.reset(1)
    assert np.all(np.abs(sat.step(np.array([[1.0, 1.0]]), np.zeros((1, 4)))) == 24.0)


def test_simulated_pd_loop_sticks_on_yaw_during_a_hold():
    """Under PD (no integral) the yaw holds a reference error; with a breakaway torque it comes to a dead
    stop short of the friction-free equilibrium, as Quanser's real PD log shows."""
    from aero2sim.params import HardwareParams
    from aero2sim.scenarios import Scenario
    from aero2sim.simulation import simulate

    stuck = HardwareParams(static_yaw=0.008, coulomb_yaw=0.005)
    res = [
        simulate(Scenario(duration=10.0, reference="square", seed=1), controller="pd", params=p)
        for p in (HardwareParams(), stuck)
    ]
    hold = slice(3000, 5000)  # 6-10 s: both axes hold their first reference
    err = [float(np.mean(r.signal("yaw_ref")[0, hold] - r.signal("yaw")[0, hold])) for r in res]
    at_rest = [float(np.mean(r.truth["states"][0, hold, 3] == 0.0)) for r in res]
    assert 0.05 < err[0] < err[1] and at_rest[0] == 0.0 and at_rest[1] > 0.5
