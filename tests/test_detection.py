"""Tests of aero2sim.detection: the CUSUM / threshold decision on gamma_hat.

Closed-loop data come from the private simulator of ``test_estimator.py``
(imported; cached, so both modules share the runs).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from numpy.testing import assert_allclose

from aero2sim.detection import Detection, FaultDetector
from aero2sim.errors import ParameterError
from aero2sim.estimator import ActuatorModel, AugmentedKalmanFilter
from test_estimator import (DT, MISMATCH_GAMMAS, ONSET, closed_loop, estimate, fig7_data, healthy_data,  # noqa: I001
                            mismatch_data, mismatched_models)


# ----------------------------------------------------------------------------- closed loop
def test_fig7_detected_within_05s_on_both_motors():
    d = fig7_data()
    res = estimate("fig7")
    det = FaultDetector().run(res.gamma_hat, d["t"])
    assert det.detected.all()
    delay = det.detection_time[0] - ONSET
    assert np.all(delay >= 0.0) and np.all(delay <= 0.5), f"detection delays {delay}"
    assert det.summary()["motor1"]["detected"] is True


def test_fig7_detected_online_in_the_loop():
    """The same decision made sample by sample, as the simulator will: estimator.step -> detector.step."""
    d = fig7_data()
    T = int(12 / DT)
    est, det = AugmentedKalmanFilter(), FaultDetector()
    est.reset(1)
    det.reset(1)
    u_prev = np.zeros((1, 2))
    for k in range(T):
        g = est.step(u_prev, d["y"][:, k])
        det.step(g, est.weight_)
        u_prev = d["u"][:, k]
    tm = det.detection.detection_time[0]
    assert np.all((tm >= ONSET) & (tm <= ONSET + 0.5)), tm


def test_no_false_detection_on_20_healthy_runs_with_steps_and_noise():
    d = healthy_data()
    res = estimate("healthy")
    det = FaultDetector().run(res.gamma_hat, d["t"], weight=res.weight)
    assert not det.detected.any(), f"false alarms at {det.detection_time[det.detected]}"


def test_mismatch_no_false_alarm_and_faults_from_03_detected():
    d = mismatch_data()
    G = MISMATCH_GAMMAS
    for kind in ("default", "robust"):  # without and with the baseline window
        det = FaultDetector().run(estimate("mismatch", kind).gamma_hat, d["t"])
        assert not (det.detected & (G == 0)).any(), "false alarm on a healthy motor"
        assert det.detected[G >= 0.3].all(), "a fault of 0.3 or more was missed"
        assert np.all(det.detection_time[G >= 0.3] >= ONSET)


@functools.lru_cache(maxsize=None)
def _lagged_healthy():
    n = 6
    A, B = mismatched_models(n, np.random.default_rng(11))
    return closed_loop(60.0, (0.0, 0.0), n_runs=n, A_true=A, B_true=B, lag=0.04, seed=5)


def test_reference_steps_with_motor_lag_and_mismatch_do_not_trip():
    """The paper's spikes at reference changes: an unmodelled 40 ms thrust lag plus +-10 % mismatch."""
    d = _lagged_healthy()
    res = AugmentedKalmanFilter().run(d["u"], d["y"])
    assert res.gamma_hat[:, d["t"] > 1.0].max() > 0.05  # the spikes are there ...
    det = FaultDetector().run(res.gamma_hat, d["t"])
    assert not det.detected.any()  # ... and do not trip the CUSUM
    # modelling the lag removes most of the spike
    lagged = AugmentedKalmanFilter(actuator=ActuatorModel(lag=0.04)).run(d["u"], d["y"])
    assert lagged.gamma_hat[:, d["t"] > 1.0].max() < res.gamma_hat[:, d["t"] > 1.0].max()


# ----------------------------------------------------------------------------- the rule itself
def _step_series(level=0.7, t_on=2.0, T=5.0):
    t = np.arange(int(T / DT)) * DT
    g = np.where(t >= t_on, level, 0.0)
    return t, np.stack([g, np.zeros_like(g)], -1)


def test_cusum_delay_is_h_over_excess():
    t, g = _step_series(0.7)
    det = FaultDetector(nu=0.25, h=0.01).run(g, t)
    assert det.detected.tolist() == [True, False]
    assert_allclose(det.detection_time[0] - 2.0, 0.01 / (0.7 - 0.25), atol=2 * DT)
    assert np.isnan(det.detection_time[1])


@pytest.mark.parametrize("height, width, trips", [(0.35, 0.05, False), (0.35, 0.2, True), (0.9, 0.01, False),
                                                  (0.24, 10.0, False)])
def test_cusum_spike_must_be_large_and_long(height, width, trips):
    t = np.arange(int(4 / DT)) * DT
    g = np.zeros((t.size, 2))
    g[(t >= 2.0) & (t < 2.0 + width), 0] = height
    assert FaultDetector().run(g, t).detected[0] == trips


def test_cusum_hysteresis_clears_and_detection_latches():
    t = np.arange(int(6 / DT)) * DT
    g = np.zeros((t.size, 2))
    g[(t >= 1.0) & (t < 3.0), 0] = 0.7
    det = FaultDetector(nu=0.25, nu_off=0.1, h=0.01).run(g, t)
    assert det.active[int(2.0 / DT), 0] and not det.active[-1, 0]
    k_off = np.argmax(~det.active[int(2.0 / DT):, 0]) + int(2.0 / DT)
    assert_allclose(t[k_off] - 3.0, 0.01 / 0.1, atol=2 * DT)
    assert det.detected[0] and det.detection_time[0] < 1.1  # latched


def test_weight_zero_holds_the_statistic():
    t, g = _step_series(0.7, t_on=1.0)
    w = np.ones(t.size)
    w[t >= 1.0] = 0.0  # estimator gated from the onset on
    det = FaultDetector().run(g, t, weight=w)
    assert not det.detected.any()
    w[t >= 3.0] = 1.0
    det = FaultDetector().run(g, t, weight=w)
    assert det.detected[0] and det.detection_time[0] >= 3.0


def test_ignore_before_startup():
    t = np.arange(int(2 / DT)) * DT
    g = np.full((t.size, 2), 0.9)
    det = FaultDetector(ignore_before=0.5).run(g, t)
    assert det.detected.all() and np.all(det.detection_time >= 0.5)


def test_threshold_rule_needs_min_duration():
    t = np.arange(int(4 / DT)) * DT
    g = np.zeros((t.size, 2))
    g[(t >= 1.0) & (t < 1.1), 0] = 0.5  # 0.1 s: too short
    g[t >= 2.0, 1] = 0.5
    det = FaultDetector("threshold", on=0.25, off=0.15, min_duration=0.15).run(g, t)
    assert det.detected.tolist() == [False, True]
    assert_allclose(det.detection_time[1], 2.15, atol=2 * DT)


def test_online_equals_offline_and_batches():
    rng = np.random.default_rng(0)
    t = np.arange(3000) * DT
    g = np.clip(np.cumsum(rng.normal(0, 0.02, (3, t.size, 2)), 1), 0, 1)
    off = FaultDetector().run(g, t)
    on = FaultDetector()
    on.reset(3)
    act = np.stack([on.step(g[:, k]) for k in range(t.size)], 1)
    assert (act == off.active).all()
    assert_allclose(on.detection.detection_time, off.detection_time)
    assert isinstance(off, Detection) and off.detected.shape == (3, 2)


@pytest.mark.parametrize("kw, match", [
    ({"rule": "glr"}, "rule must be one of"),
    ({"nu": 0.1, "nu_off": 0.2}, "nu_off"),
    ({"h": 0.0}, "h must"),
    ({"on": 0.1, "off": 0.2}, "off must"),
    ({"dt": -1.0}, "dt"),
])
def test_constructor_errors_name_the_argument(kw, match):
    with pytest.raises(ParameterError, match=match):
        FaultDetector(**kw)


def test_run_and_step_errors_name_the_argument():
    det = FaultDetector()
    with pytest.raises(ParameterError, match="reset"):
        det.step(np.zeros((1, 2)))
    with pytest.raises(ParameterError, match="gamma_hat must have shape"):
        det.run(np.zeros((10, 3)))
    with pytest.raises(ParameterError, match="t must have shape"):
        det.run(np.zeros((10, 2)), t=np.arange(9) * DT)
    with pytest.raises(ParameterError, match="uniformly"):
        det.run(np.zeros((3, 2)), t=np.array([0.0, 0.1, 0.5]))
    with pytest.raises(ParameterError, match="weight"):
        det.run(np.zeros((1, 10, 2)), weight=np.full((1, 10), 2.0))
