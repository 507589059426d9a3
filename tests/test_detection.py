"""Tests of aero2sim.estimation.detection: the CUSUM / threshold decision on gamma_hat.

The closed-loop requirements are tested on :func:`aero2sim.simulation.simulate` with the
estimator and the detector running online in the loop; the runs are the cached ones of
``_estimation_data.py`` (shared with ``test_estimator.py``). The 50 healthy runs are simulated
compiled and diagnosed over their logs, which is what the loop gives (checked on two of them).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from _estimation_data import (
    DT,
    MISMATCH_GAMMAS,
    ONSET,
    fig7_run,
    logged_gamma,
    logs,
    mismatch_runs,
)
from numpy.testing import assert_allclose

from aero2sim.errors import ParameterError
from aero2sim.estimation import (
    AugmentedKalmanFilter,
    Detection,
    Diagnosis,
    FaultDetector,
    diagnose,
)
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate


# ----------------------------------------------------------------------------- closed loop
@pytest.mark.slow
def test_fig7_detected_within_05s_on_both_motors_online_and_offline():
    res = fig7_run()
    online = res.signal("detected")[0] > 0.5  # the simulator's detector, in the loop
    t_on = res.t[np.argmax(online)]
    det = FaultDetector().run(logged_gamma(res), res.t)  # the same decision over the log
    delay = det.detection_time[0] - ONSET
    assert det.detected.all()
    assert np.all(delay >= 0.0) and np.all(delay <= 0.5), f"detection delays {delay}"
    assert_allclose(t_on, det.detection_time[0].min())
    assert det.summary()["motor1"]["detected"] is True


def _healthy_scenarios(n: int, duration: float) -> list[Scenario]:
    """n healthy hardware runs: random steps, sensor noise, +-10 % variation."""
    return [
        Scenario(duration=duration, reference="steps", seed=1000 + i, variation=0.1, name="healthy") for i in range(n)
    ]


def _healthy_estimator() -> AugmentedKalmanFilter:
    """Nominal constants, the first 10 s as baseline (as ``aero2 diagnose`` runs it)."""
    return AugmentedKalmanFilter.for_model("hardware", baseline=(0.0, ONSET))


@functools.cache
def healthy_runs(n: int = 50):
    """n healthy hardware runs x 60 s in one batch, compiled (no estimator in the loop: it would only
    log, and forces the step-by-step numpy loop, ~50 s here), with the estimator and the detector run
    over the logs -- what they give online, :func:`test_healthy_estimates_in_the_loop_are_the_offline_ones`."""
    res = simulate(_healthy_scenarios(n, 60.0), model="hardware")
    u, y = logs(res)
    gamma = _healthy_estimator().run(u, y).gamma_hat
    return res, gamma, FaultDetector(ignore_before=ONSET).run(gamma, res.t)


@pytest.mark.slow
def test_no_false_detection_on_50_healthy_hardware_runs():
    res, gamma, det = healthy_runs()
    g = gamma[:, res.t >= 1.0]
    assert g.max() < 0.1, f"healthy gamma_hat reached {g.max():.3f} (run {np.argmax(g.max((1, 2)))})"
    assert not det.detected.any(), "false alarm"
    assert not det.active.any()
    u, y = logs(res, slice(0, 10))  # and through diagnose, with its decision over the whole log
    diag = diagnose(u, y, res.t, estimator=_healthy_estimator())
    assert not diag.detection.detected.any()


@pytest.mark.slow
def test_healthy_estimates_in_the_loop_are_the_offline_ones():
    """The estimator and detector online in the loop (two of the healthy runs, 5 s past the baseline):
    the same estimates as over the log, the same plant run as without them, and no alarm in the loop."""
    scs = _healthy_scenarios(2, ONSET + 5.0)
    res = simulate(scs, model="hardware", estimator=_healthy_estimator(), detector=FaultDetector(ignore_before=ONSET))
    u, y = logs(res)
    assert_allclose(logged_gamma(res), _healthy_estimator().run(u, y).gamma_hat, atol=1e-9)
    u0, y0 = logs(simulate(scs, model="hardware"))  # the compiled loop, as healthy_runs simulates
    np.testing.assert_array_equal(u0, u)
    np.testing.assert_array_equal(y0, y)
    assert not (res.signal("detected") > 0).any(), "false alarm in the loop"


@pytest.mark.slow
def test_mismatch_no_false_alarm_and_faults_from_03_detected():
    res = mismatch_runs()
    det = FaultDetector(ignore_before=ONSET).run(logged_gamma(res), res.t)
    G = MISMATCH_GAMMAS
    assert not (det.detected & (G == 0)).any(), "false alarm on a healthy motor"
    assert det.detected[G >= 0.3].all(), "a fault of 0.3 or more was missed"
    assert np.all(det.detection_time[G >= 0.3] >= ONSET)
    online = (res.signal("detected") > 0.5).any(1)
    assert_allclose(online, (G >= 0.3).any(1))


@pytest.mark.slow
def test_diagnose_summarises_after_the_baseline():
    res = mismatch_runs()
    u, y = logs(res, slice(9, 10))  # gamma0 = 0.7 alone
    diag = diagnose(u, y, res.t, estimator=AugmentedKalmanFilter.for_model("hardware", baseline=(0.0, ONSET)))
    assert isinstance(diag, Diagnosis) and diag.warmup == ONSET
    s = diag.summary()
    assert s["motor0"]["detected"] and not s["motor1"]["detected"]
    assert abs(s["motor0"]["gamma"] - 0.7) < 0.05 and s["motor1"]["gamma_max"] < 0.1
    assert ONSET <= s["motor0"]["detection_time"] <= ONSET + 3.0
    assert diag.detected_signal.shape == (1, res.t.size)
    with pytest.raises(ParameterError, match="dt"):
        diagnose(u, y, res.t * 2, estimator=AugmentedKalmanFilter())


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


@pytest.mark.parametrize(
    "height, width, trips", [(0.35, 0.05, False), (0.35, 0.2, True), (0.9, 0.01, False), (0.24, 10.0, False)]
)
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
    k_off = np.argmax(~det.active[int(2.0 / DT) :, 0]) + int(2.0 / DT)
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


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"rule": "glr"}, "rule must be one of"),
        ({"nu": 0.1, "nu_off": 0.2}, "nu_off"),
        ({"h": 0.0}, "h must"),
        ({"on": 0.1, "off": 0.2}, "off must"),
        ({"dt": -1.0}, "dt"),
    ],
)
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
