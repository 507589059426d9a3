"""Tests of aero2sim.estimation: the fault filter (paper eq. 12-18) and accommodation (eq. 19).

The requirements of issue 3 are tested in closed loop on :func:`aero2sim.simulation.simulate`
(the paper model for Fig. 7, the hardware plant with +-10 % parameter variation for the
rest), with the estimator stepping online in the loop as the simulator calls it. The unit
tests of the filter's algebra use exact open-loop records of the paper model.
"""

from __future__ import annotations

import functools

import control as ct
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
    true_params,
    voltages,
)
from numpy.testing import assert_allclose

from aero2sim.errors import ParameterError
from aero2sim.estimation import (
    ActuatorModel,
    AugmentedKalmanFilter,
    EstimatorResult,
    accommodate,
    discretise,
    measurement_noise,
)
from aero2sim.linear import model_matrices
from aero2sim.motor import DCMotor
from aero2sim.params import PUBLISHED_A, PUBLISHED_B, HardwareParams
from aero2sim.plant import HardwarePlant
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
from pipeline.features import step_metrics, summarise_steps

RES = HardwareParams().encoder_resolution  # pitch / yaw encoder steps [rad]


def _open_loop(u, gamma, T):
    """Open-loop record of the paper model under inputs u (T, 2) and fault gamma (2,), exact sensors."""
    Ad, Bd, _ = discretise(PUBLISHED_A, PUBLISHED_B, DT)
    x = np.zeros(4)
    X = np.empty((T, 4))
    for k in range(T):
        X[k] = x
        x = Ad @ x + Bd @ ((1 - np.asarray(gamma)) * u[k])
    return X


# ----------------------------------------------------------------------------- model and noise
def test_discretisation_matches_python_control():
    Ad, Bd, Dd = discretise(PUBLISHED_A, PUBLISHED_B, DT)
    sysd = ct.c2d(ct.ss(PUBLISHED_A, PUBLISHED_B, np.eye(4), 0), DT, "zoh")
    assert_allclose(Ad, sysd.A, rtol=1e-12, atol=1e-15)
    assert_allclose(Bd, sysd.B, rtol=1e-12, atol=1e-15)
    E = np.zeros((4, 2))
    E[2, 0] = E[3, 1] = 1.0  # an acceleration input is a unit column on the rate rows
    assert_allclose(Dd, ct.c2d(ct.ss(PUBLISHED_A, E, np.eye(4), 0), DT, "zoh").B, rtol=1e-12, atol=1e-15)


def test_measurement_noise_matches_simulated_encoder_and_tachometer():
    angle_sd, rate_sd = measurement_noise(tach_cutoff=50.0)
    assert_allclose(angle_sd, RES / np.sqrt(12))
    rng = np.random.default_rng(0)
    T = 50_000
    t = np.arange(T) * DT
    x = 0.3 * np.sin(2 * np.pi * 0.05 * t)[:, None] + np.cumsum(rng.normal(0, 2e-4, (T, 2)), 0)
    q = RES * np.floor(x / RES)
    a = np.exp(-2 * np.pi * 50 * DT)
    from scipy.signal import lfilter

    rate_q = lfilter([1 - a], [1, -a], np.diff(q, axis=0, prepend=q[:1]) / DT, axis=0)
    rate_x = lfilter([1 - a], [1, -a], np.diff(x, axis=0, prepend=x[:1]) / DT, axis=0)
    assert_allclose((q - x).std(0), angle_sd, rtol=0.1)
    assert_allclose((rate_q - rate_x)[100:].std(0), rate_sd, rtol=0.25)


def test_tachometer_cutoff_follows_the_plant():
    f = AugmentedKalmanFilter()
    assert f.tach_cutoff == HardwareParams().tach_cutoff
    assert_allclose(f.rate_noise, measurement_noise(tach_cutoff=HardwareParams().tach_cutoff)[1])
    hw = AugmentedKalmanFilter.for_model("hardware", HardwareParams(tach_cutoff=2.0))
    assert hw.tach_cutoff == 2.0 and not hw.use_rates  # angles only: the tachometer adds no information


def test_first_stage_is_the_steady_state_kalman_filter():
    f = AugmentedKalmanFilter()
    from scipy.linalg import solve_discrete_are

    Pp = solve_discrete_are(f.Ad_.T, np.eye(4), f.Q_, f.R_)
    assert_allclose(f.Kx_, Pp @ np.linalg.inv(Pp + f.R_), rtol=1e-8, atol=1e-12)
    assert np.all(np.abs(np.linalg.eigvals(f.F_)) < 1.0)


def test_model_matrices_of_the_hardware_plant():
    p = HardwareParams()
    A, B = model_matrices("hardware", p)
    assert_allclose(B[2, 0], p.Kpp * p.Dt / p.Jp)
    assert_allclose(B[3, 0], p.Kyp * p.Dt / p.Jy)  # eq. 2's "Jp" read as Jy
    assert_allclose(A[2, 0], -p.Ksp / p.Jp)
    assert_allclose(model_matrices("paper")[1], PUBLISHED_B)


# ----------------------------------------------------------------------------- actuator = the plant's motor
def test_dc_motor_model_integrates_exactly_what_the_plant_does():
    """Same ODE, same midpoint rule: the estimator's rotor speed and thrust are the hardware plant's."""
    p = HardwareParams()
    rng = np.random.default_rng(1)
    T = 3000
    V = np.clip(np.repeat(rng.uniform(-30, 30, (T // 100, 2)), 100, 0) + rng.normal(0, 3, (T, 2)), -24, 24)
    plant = HardwarePlant([p])
    om = np.empty((T, 2))
    for k in range(T):
        om[k] = plant.om[0]
        plant.step(V[k][None], np.zeros((1, 2)))
    act = ActuatorModel.hardware(p)
    om_est, mid = act.rotor_speeds(V[None], DT)
    assert_allclose(om_est[0, :T], om, rtol=0, atol=1e-7)
    g, _ = act.apply(V[None], DT)
    assert_allclose(g[0], plant.g_coef[0] * mid[0] * np.abs(mid[0]), rtol=1e-9, atol=1e-9)
    assert np.abs(np.diff(om, axis=0)).max() / DT > 0.9 * p.km * p.i_max / p.Jr  # the current limit acts


def test_actuator_online_equals_offline_and_sensitivities_match_finite_differences():
    p = HardwareParams()
    rng = np.random.default_rng(0)
    T = 2500
    V = np.stack(
        [6 * np.sign(np.sin(np.arange(T) * DT * 2)) + rng.normal(0, 3, T), np.where(np.arange(T) < 1000, 24.0, -10.0)],
        -1,
    )[None]
    act = ActuatorModel.hardware(p)
    g, a, dg, da = act.apply_with_sensitivities(V, DT)
    om, s = np.zeros((1, 2)), np.zeros((1, 2, 2))
    for k in range(T):
        s, dg_k, da_k = act.step_sensitivities(om, s, V[:, k], DT)
        om, g_k, a_k = act.step(om, V[:, k], DT)
        assert_allclose(g_k, g[:, k], atol=1e-9)
        assert_allclose(dg_k, dg[:, k], atol=1e-7)
    eps = 1e-6
    for j, name in enumerate(ActuatorModel.SENSITIVITY_PARAMETERS):
        motor = DCMotor.from_params(p.replace(**{name: getattr(p, name) * (1 + eps)}))
        g2, a2 = ActuatorModel(
            v_max=act.v_max, thrust_coefficient=act.thrust_coefficient, reaction=act.reaction, motor=motor
        ).apply(V, DT)
        assert_allclose((g2 - g) / eps, dg[..., j], atol=1e-3 * np.abs(dg[..., j]).max())
        assert_allclose((a2[..., 1] - a[..., 1]) / eps, da[..., 0, j], atol=1e-3 * np.abs(da).max())


def test_steady_thrust_is_the_hardware_secant_gain_and_inverts():
    p = HardwareParams()
    act = ActuatorModel.hardware(p)
    assert_allclose(act.steady_thrust(p.v_op), p.v_op, rtol=1e-9)  # the paper's gains hold at v_op
    assert act.steady_thrust(4.0) < 4.0 < 16.0 < act.steady_thrust(16.0)  # thrust ~ Omega|Omega|
    v = np.linspace(-24, 24, 97)
    assert_allclose(act.steady_voltage(act.steady_thrust(v)), v, atol=1e-3)
    assert ActuatorModel().is_linear and not act.is_linear


# ----------------------------------------------------------------------------- online = offline
@functools.cache
def _short_hardware_run():
    sc = Scenario(duration=5.0, seed=3, variation=0.1, gamma=(0.4, 0.2), onset=2.0)
    return simulate(sc, model="hardware")


@pytest.mark.parametrize(
    "make",
    [
        lambda: AugmentedKalmanFilter(),
        lambda: AugmentedKalmanFilter(baseline=(0.0, 1.5)),
        lambda: AugmentedKalmanFilter(disturbance=True),
        lambda: AugmentedKalmanFilter(pitch_stop=0.2, excitation_knee=3.0),
        lambda: AugmentedKalmanFilter.for_model("hardware"),
        lambda: AugmentedKalmanFilter.for_model("hardware", baseline=(0.0, 1.5)),
        lambda: AugmentedKalmanFilter.for_model("hardware", gate_saturation=True),
    ],
    ids=["paper", "baseline", "disturbance", "knee+stop", "hardware", "hardware+baseline", "hardware+gate"],
)
def test_step_by_step_equals_offline_run(make):
    u, y = logs(_short_hardware_run())
    T = u.shape[1]
    f = make()
    res = f.run(u, y)
    f.reset(1)
    g = np.empty((T, 2))
    xs = np.empty((T, 4))
    u_prev = np.zeros((1, 2))
    for k in range(T):
        g[k] = f.step(u_prev, y[:, k])[0]
        xs[k] = f.state_hat_[0]
        u_prev = u[:, k]
    assert_allclose(g, res.gamma_hat[0], atol=1e-9)
    assert_allclose(xs, res.state_hat[0], atol=1e-9)
    assert_allclose(f.gamma_raw_[0], res.gamma_raw[0, -1], atol=1e-9)
    assert_allclose(f.innovation_[0], res.innovation[0, -1], atol=1e-9)


@pytest.mark.parametrize(
    "kw",
    [{"baseline": (0.0, 1.5)}, {"baseline": (0.0, 1.5), "calibrate": "gain"}, {"disturbance": True}, {}],
    ids=["model", "gain", "disturbance", "plain"],
)
def test_one_pass_gives_the_estimate_against_the_model(kw):
    """``run(against_model=True)``: the filter without its slow stage, bit for bit, from the same pass."""
    u, y = logs(_short_hardware_run())
    res = AugmentedKalmanFilter.for_model("hardware", **kw).run(u, y, against_model=True)
    np.testing.assert_array_equal(res.gamma_model, AugmentedKalmanFilter.for_model("hardware").run(u, y).gamma_raw)
    assert AugmentedKalmanFilter.for_model("hardware", **kw).run(u, y).gamma_model is None
    with pytest.raises(ParameterError, match="two-stage"):
        AugmentedKalmanFilter(method="augmented").run(u, y, against_model=True)


@pytest.mark.slow
def test_run_accepts_single_record_and_batches_independently():
    u, y = logs(fig7_run())
    u, y = u[0, :3000], y[0, :3000]
    f = AugmentedKalmanFilter()
    one = f.run(u, y)
    assert one.gamma_hat.shape == (3000, 2) and one.state_hat.shape == (3000, 4)
    both = f.run(np.stack([u, 0.5 * u]), np.stack([y, y]))
    assert isinstance(both, EstimatorResult)
    assert_allclose(both.gamma_hat[0], one.gamma_hat, atol=1e-12)
    assert not np.allclose(both.gamma_hat[1], one.gamma_hat)


# ----------------------------------------------------------------------------- paper Fig. 7
@pytest.mark.slow
def test_fig7_both_motors_within_003_from_3s_after_onset():
    res = fig7_run()
    g = logged_gamma(res)[0]
    late = res.t >= ONSET + 3.0
    err = np.abs(g[late] - 0.7).max(0)
    assert np.all(err <= 0.03), f"max |gamma_hat - 0.7| from 13 s on: {err}"  # motor1 not worse than motor0
    pre = (res.t > 1.0) & (res.t < ONSET)
    assert g[pre].max() < 0.05
    u, y = logs(res)  # the online estimates are exactly what the offline run gives on the log
    assert_allclose(AugmentedKalmanFilter.for_model("paper").run(u, y).gamma_hat[0], g, atol=1e-9)


@pytest.mark.slow
def test_fig7_with_the_paper_augmented_filter():
    u, y = logs(fig7_run())
    T = int(20 / DT)  # the per-step Riccati filter is slow: 20 s is enough
    res = AugmentedKalmanFilter(method="augmented").run(u[:, :T], y[:, :T])
    late = fig7_run().t[:T] >= ONSET + 3.0
    assert np.abs(res.gamma_hat[0, late] - 0.7).max() <= 0.03


@pytest.mark.slow
def test_coupling_must_be_modelled_for_motor1():
    """With the cross terms of B dropped (a decoupled model), motor1's estimate is biased."""
    res = fig7_run()
    u, y = logs(res)
    B_diag = PUBLISHED_B.copy()
    B_diag[2, 1] = B_diag[3, 0] = 0.0
    late = res.t >= ONSET + 3.0
    diag = AugmentedKalmanFilter(B=B_diag).run(u, y).gamma_hat[0, late]
    assert np.abs(logged_gamma(res)[0, late, 1] - 0.7).max() <= 0.03
    assert np.abs(diag[:, 1] - 0.7).max() > 0.1


def test_unequal_faults_do_not_bias_each_other():
    """Per-motor forgetting must not leak one motor's fault into the other's estimate."""
    T = int(40 / DT)
    t = np.arange(T) * DT
    u = np.stack([4 + 3 * np.sign(np.sin(2 * np.pi * t / 7)), 0.4 + 2 * np.sign(np.sin(2 * np.pi * t / 5))], -1)
    u[t > 20, 1] *= 0.05  # motor 1 barely excited later: it forgets slower than motor 0
    y = _open_loop(u, (0.0, 0.7), T)
    res = AugmentedKalmanFilter().run(u, y)
    late = t >= 10
    assert np.abs(res.gamma_hat[late, 0]).max() < 0.005
    assert np.abs(res.gamma_hat[late, 1] - 0.7).max() < 0.005


# ----------------------------------------------------------------------------- hardware plant
@pytest.mark.slow
def test_hardware_mismatch_10pct_within_005_from_3s_after_onset():
    """Nominal constants in the estimator, +-10 % in the plant, the first 10 s as healthy baseline."""
    res = mismatch_runs()
    late = res.t >= ONSET + 3.0
    err = np.abs(logged_gamma(res)[:, late] - MISMATCH_GAMMAS[:, None, :]).max(1)
    assert err.max() <= 0.05, f"max error per case:\n{np.round(err, 3)}"
    assert np.abs(voltages(res)).max() <= 24.0


@pytest.mark.slow
def test_hardware_model_is_the_plant():
    """With the plant's own constants (no baseline) the estimate is right to about the encoder's resolution."""
    res = mismatch_runs()
    u, y = logs(res)
    late = res.t >= ONSET + 3.0
    for i in range(len(MISMATCH_GAMMAS)):
        est = AugmentedKalmanFilter.for_model("hardware", true_params(res, i), stick_gate=False)  # no stiction
        g = est.run(u[i], y[i]).gamma_hat
        assert np.abs(g[late] - MISMATCH_GAMMAS[i]).max() <= 0.025, i


@pytest.mark.slow
def test_model_error_is_a_fault_without_baseline():
    """+-10 % mismatch reads as gamma of order 0.1 without the baseline window; linear gains are far worse."""
    res = mismatch_runs()
    u, y = logs(res)
    late = res.t >= ONSET + 3.0
    plain = AugmentedKalmanFilter.for_model("hardware").run(u, y).gamma_hat
    assert np.abs(plain[:, late] - MISMATCH_GAMMAS[:, None, :]).max() > 0.1
    linear = AugmentedKalmanFilter(*model_matrices("hardware")).run(u, y).gamma_hat  # paper's linear thrust
    assert np.abs(linear[:, late] - MISMATCH_GAMMAS[:, None, :]).max() > 0.5


# ----------------------------------------------------------------------------- observability
def test_unexcited_motor_holds_its_estimate():
    """Without excitation gamma_i is unobservable: the estimate and its information must hold."""
    T = int(30 / DT)
    t = np.arange(T) * DT
    u = np.zeros((T, 2))
    u[:, 0] = 3.0 * np.sign(np.sin(2 * np.pi * t / 4.0)) + 0.5
    u[:, 1] = np.where(t < 8.0, 2.0 * np.sign(np.sin(2 * np.pi * t / 3.0)), 0.0)  # motor 1 off after 8 s
    y = _open_loop(u, (0.3, 0.6), T)
    res = AugmentedKalmanFilter().run(u, y)
    k8, k29 = int(8 / DT) - 1, int(29 / DT)
    assert_allclose(res.gamma_hat[k8], (0.3, 0.6), atol=0.02)
    assert_allclose(res.gamma_hat[k29, 1], 0.6, atol=0.02)  # held for 21 s (14 memories)
    assert res.gamma_std[k29, 1] <= 1.5 * res.gamma_std[k8, 1]  # nothing learned, nothing forgotten
    assert_allclose(res.gamma_hat[k29, 0], 0.3, atol=0.02)  # the excited motor goes on being estimated
    # with plain forgetting (knee far below any input) the information decays
    plain = AugmentedKalmanFilter(excitation_knee=1e-6).run(u, y)
    assert plain.gamma_std[k29, 1] > 3 * res.gamma_std[k29, 1]


def test_estimate_is_clipped_to_unit_interval():
    T = int(6 / DT)
    t = np.arange(T) * DT
    u = np.stack([4 * np.sign(np.sin(2 * np.pi * t / 2)), 3 * np.sign(np.cos(2 * np.pi * t / 2))], 1)
    y = _open_loop(1.3 * u, (0.0, 0.0), T)  # 30 % more thrust than modelled: gamma_raw ~ -0.3
    res = AugmentedKalmanFilter().run(u, y)
    assert res.gamma_raw[-1].max() < -0.2
    assert np.all(res.gamma_hat >= 0.0) and np.all(res.gamma_hat <= 1.0)


def test_pitch_stop_gates_the_update():
    """Resting on the stop the rotor pushes and nothing moves: ungated, that reads as a dead rotor."""
    T = int(6 / DT)
    u = np.full((T, 2), [24.0, 0.5])
    y = np.zeros((T, 4))
    y[:, 0] = -1.72  # on the stop (the other lab's SATURATION_ANGLE log: 24 V, pitch at -1.72 rad)
    gated = AugmentedKalmanFilter().run(u, y)
    assert np.all(gated.weight == 0.0)
    assert gated.gamma_hat.max() < 1e-9
    ungated = AugmentedKalmanFilter(pitch_stop=None).run(u, y)
    assert ungated.gamma_hat[-1, 0] > 0.5


# ----------------------------------------------------------------------------- accommodation
def test_accommodate_formula_cap_and_saturation():
    u = np.array([[6.0, -3.0], [20.0, 1.0]])
    g = np.array([[0.5, 0.0], [0.5, 0.99]])
    assert_allclose(accommodate(u, g), [[12.0, -3.0], [24.0, 10.0]])  # 40 V saturated; 0.99 capped at 0.9
    assert_allclose(accommodate(u, np.array([[-0.2, 1.5], [0.0, 0.0]])), [[6.0, -24.0], [20.0, 1.0]])
    assert_allclose(accommodate(u, g, v_max=None)[1, 0], 40.0)


def test_accommodation_in_thrust_space_restores_the_thrust():
    """On a thrust ~ Omega|Omega| rotor the settled thrust, not the voltage, is divided by 1 - gamma_hat."""
    act = ActuatorModel.hardware()
    u = np.array([[3.0, -5.0], [8.0, 1.0]])
    g = np.array([[0.5, 0.3], [0.2, 0.6]])
    cmd = accommodate(u, g, actuator=act)
    assert_allclose(act.steady_thrust(cmd) * (1 - g), act.steady_thrust(u), rtol=1e-4)
    assert np.all(np.abs(cmd) < np.abs(u / (1 - g)))  # less than eq. 19 in volts: thrust grows faster than V
    assert_allclose(accommodate(u, g, actuator=ActuatorModel()), accommodate(u, g))  # linear: eq. 19


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: accommodate(np.zeros((1, 2)), np.zeros((1, 2)), gamma_cap=1.0), "gamma_cap"),
        (lambda: accommodate(np.zeros((1, 3)), np.zeros((1, 2))), "u must have shape"),
        (lambda: accommodate(np.zeros((2, 2)), np.zeros((3, 2))), "gamma_hat"),
        (lambda: accommodate(np.zeros((1, 2)), np.zeros((1, 2)), v_max=0), "v_max"),
    ],
)
def test_accommodation_errors_name_the_argument(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def _step_summary(res, i, axis, t_from):
    other = "yaw" if axis == "pitch" else "pitch"
    v = "voltage0" if axis == "pitch" else "voltage1"
    rec = step_metrics(
        res.t, res.signal(axis)[i], res.signal(f"{axis}_ref")[i], res.signal(f"{other}_ref")[i], res.signal(v)[i]
    )
    return summarise_steps([r for r in rec if r["t0"] >= t_from])


@functools.cache
def accommodation_runs():
    """Hardware plant: healthy, gamma0 = 0.5, gamma1 = 0.5 at 10 s; +-5 / +-10 deg square wave; 45 s.

    Without accommodation the estimator only logs, so those runs are simulated compiled without it (the
    same plant run, ``test_detection.py``); with it, the estimator runs online and feeds the controller.
    """
    kw = dict(duration=45.0, seed=1, onset=ONSET, pitch_amp=float(np.deg2rad(5.0)), yaw_amp=float(np.deg2rad(10.0)))
    scs = [Scenario(**kw), Scenario(gamma=(0.5, 0.0), **kw), Scenario(gamma=(0.0, 0.5), **kw)]
    return {
        False: simulate(scs, model="hardware"),
        True: simulate(scs, model="hardware", estimator=AugmentedKalmanFilter.for_model("hardware"), accommodate=True),
    }


@pytest.mark.slow
def test_accommodation_restores_rise_time_and_overshoot_on_the_hardware_plant():
    """gamma = 0.5 on either motor, accommodation on: pitch and yaw within 15 % of healthy, |V| <= 24.

    Steps of +-5 deg pitch / +-10 deg yaw: a healthy rig then needs at most about
    (1 - gamma) 24 V, so the fault is accommodable at all; the +-20 / +-45 deg square wave
    saturates the healthy rig for most of the rise, which half the thrust cannot restore
    (docs/estimator.md has both).
    """
    runs = accommodation_runs()
    healthy, acc = runs[False], runs[True]
    assert np.abs(voltages(acc)).max() <= 24.0 + 1e-12
    for axis in ("pitch", "yaw"):
        h = _step_summary(healthy, 0, axis, ONSET + 5.0)
        assert h["steps"] >= 2
        for i in (1, 2):
            m = _step_summary(acc, i, axis, ONSET + 5.0)
            assert abs(m["rise_time"] / h["rise_time"] - 1) <= 0.15, (axis, i, m["rise_time"], h["rise_time"])
            assert abs(m["overshoot"] / h["overshoot"] - 1) <= 0.15, (axis, i, m["overshoot"], h["overshoot"])
    g = logged_gamma(acc)[:, acc.t >= ONSET + 3.0]
    assert_allclose(np.median(g, 1), [[0, 0], [0.5, 0], [0, 0.5]], atol=0.02)  # fed what was applied
    # without accommodation the fault slows the faulty axis
    for axis, i in (("pitch", 1), ("yaw", 2)):
        slow = _step_summary(healthy, i, axis, ONSET + 5.0)["rise_time"]
        fixed = _step_summary(acc, i, axis, ONSET + 5.0)["rise_time"]
        h = _step_summary(healthy, 0, axis, ONSET + 5.0)["rise_time"]
        assert abs(fixed / h - 1) < abs(slow / h - 1)


# ----------------------------------------------------------------------------- argument checks
@pytest.mark.parametrize(
    "kw, match",
    [
        ({"method": "ekf"}, "method must be one of"),
        ({"A": np.zeros((3, 3))}, "A must have shape"),
        ({"B": np.zeros((4, 3))}, "B must have shape"),
        ({"dt": 0.0}, "dt"),
        ({"accel_noise": -1.0}, "accel_noise"),
        ({"gamma_memory": 0.0}, "gamma_memory"),
        ({"baseline": (5.0, 1.0)}, "baseline"),
        ({"calibrate": "all"}, "calibrate must be one of"),
        ({"angle_noise": (1e-3, 1e-3, 1e-3)}, "angle_noise"),
        ({"actuator": "hardware"}, "actuator"),
        ({"method": "augmented", "baseline": (0.0, 5.0)}, "calibrate='gain'"),
        ({"spring": "cubic"}, "spring must be one of"),
        ({"coulomb": -1.0}, "coulomb"),
        ({"use_rates": False, "rate_noise": 0.1}, "rate_noise"),
        ({"tach_cutoff": 0.0}, "tach_cutoff"),
    ],
)
def test_constructor_errors_name_the_argument(kw, match):
    with pytest.raises(ParameterError, match=match):
        AugmentedKalmanFilter(**kw)


def test_factory_and_actuator_errors_name_the_argument():
    with pytest.raises(ParameterError, match="model must be one of"):
        AugmentedKalmanFilter.for_model("quadrotor")
    with pytest.raises(ParameterError, match="params"):
        AugmentedKalmanFilter.for_model("hardware", params={"km": 0.04})
    with pytest.raises(ParameterError, match="need a motor"):
        ActuatorModel(reaction=(0.1, 0.1))
    with pytest.raises(ParameterError, match="Jr"):
        DCMotor(Jr=0.0)
    with pytest.raises(ParameterError, match="DCMotor"):
        ActuatorModel().apply_with_sensitivities(np.zeros((1, 5, 2)), DT)


def test_step_and_run_errors_name_the_argument():
    f = AugmentedKalmanFilter()
    with pytest.raises(ParameterError, match="reset"):
        f.step(np.zeros((1, 2)), np.zeros((1, 4)))
    f.reset(2)
    with pytest.raises(ParameterError, match="y must have shape"):
        f.step(np.zeros((2, 2)), np.zeros((2, 3)))
    with pytest.raises(ParameterError, match="u_prev must have shape"):
        f.step(np.zeros((3, 2)), np.zeros((2, 4)))
    with pytest.raises(ParameterError, match="finite"):
        f.step(np.zeros((2, 2)), np.full((2, 4), np.nan))
    with pytest.raises(ParameterError, match="n_runs"):
        f.reset(0)
    with pytest.raises(ParameterError, match="share runs and time"):
        f.run(np.zeros((1, 10, 2)), np.zeros((1, 9, 4)))
    with pytest.raises(ParameterError, match="u must have shape"):
        f.run(np.zeros((10, 3)), np.zeros((10, 4)))
