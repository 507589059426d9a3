"""Tests of aero2sim.estimator (paper eq. 12-18) and aero2sim.accommodation (eq. 19).

The closed loops here run on a small private simulator (:func:`closed_loop`,
below): the published linear model discretised exactly at 500 Hz, the paper's
LQR with reference feedforward, +-24 V saturation, input ``(1 - gamma) u``,
quantised encoders (2880 / 4096 counts) and software tachometers (backward
difference + first-order 50 Hz low-pass). It is kept apart from
``aero2sim.simulate`` on purpose, so it can be swapped for it later.
"""

from __future__ import annotations

import functools

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.linalg import expm

from aero2sim.accommodation import Accommodator, accommodate
from aero2sim.errors import ParameterError
from aero2sim.estimator import ActuatorModel, AugmentedKalmanFilter, EstimatorResult, discretise, measurement_noise
from aero2sim.params import LQR_Q, LQR_R, PUBLISHED_A, PUBLISHED_B, HardwareParams

DT = 1.0 / 500.0
RES = np.array([2 * np.pi / 2880, 2 * np.pi / 4096])
ONSET = 10.0


# ----------------------------------------------------------------------------- private simulator
def square_reference(t, pitch_deg=20.0, yaw_deg=45.0):
    """Pitch +-pitch_deg switching every 10 s, yaw +-yaw_deg every 12.5 s, (T, 2) [rad]."""
    rp = np.deg2rad(pitch_deg) * np.where((t // 10.0) % 2 == 0, 1.0, -1.0)
    ry = np.deg2rad(yaw_deg) * np.where((t // 12.5) % 2 == 0, 1.0, -1.0)
    return np.stack([rp, ry], -1)


def step_reference(t, rng):
    """Random levels (pitch +-20 deg, yaw +-45 deg) held 3-10 s, (T, 2) [rad]."""
    out = np.zeros((t.size, 2))
    for j, amp in enumerate(np.deg2rad([20.0, 45.0])):
        t0 = 0.0
        while t0 <= t[-1]:
            hold = rng.uniform(3.0, 10.0)
            out[(t >= t0) & (t < t0 + hold), j] = rng.uniform(-amp, amp)
            t0 += hold
    return out


def closed_loop(duration=60.0, gamma=(0.0, 0.0), onset=ONSET, *, n_runs=1, ref=None, A_true=None, B_true=None,
                accel_noise=0.0, seed=0, estimator=None, accommodator=None, exact=False, v_max=24.0, lag=0.0):
    """Batched closed loop; returns dict of t (T,), y, u, x (runs, T, .), gamma (runs, T, 2), gamma_hat.

    Order of one period (as in aero2sim.simulate): y_k = sensors(x_k);
    g_k = estimator.step(u_{k-1}, y_k); u_k = sat(accommodate(K (x_ss(r) - y_k) + u_ss(r), g_k));
    x_{k+1} = Ad x_k + Bd (1 - gamma) u_k  (through a first-order thrust lag if ``lag`` > 0 [s]).
    """
    A, B = PUBLISHED_A, PUBLISHED_B
    K, _, _ = ct.lqr(A, B, LQR_Q, LQR_R)
    M_ff = -np.linalg.solve(B[2:], A[2:, :2])  # u_ss = M_ff r
    T = int(round(duration / DT))
    t = np.arange(T) * DT
    A_true = np.broadcast_to(A if A_true is None else A_true, (n_runs, 4, 4))
    B_true = np.broadcast_to(B if B_true is None else B_true, (n_runs, 4, 2))
    Ad = np.empty((n_runs, 4, 4))
    Bd = np.empty((n_runs, 4, 2))
    for i in range(n_runs):
        Mx = np.zeros((6, 6))
        Mx[:4, :4], Mx[:4, 4:] = A_true[i], B_true[i]
        E = expm(Mx * DT)
        Ad[i], Bd[i] = E[:4, :4], E[:4, 4:]
    r = np.broadcast_to(square_reference(t) if ref is None else ref, (n_runs, T, 2))
    g_true = np.broadcast_to(np.asarray(gamma, float), (n_runs, 2))
    rng = np.random.default_rng(seed)
    off = rng.uniform(0, 1, (n_runs, 2)) * RES  # encoder sub-count offsets
    a = np.exp(-2 * np.pi * 50.0 * DT)
    x = np.zeros((n_runs, 4))  # starts at rest, as the rig does
    ang_prev = RES * np.floor((x[:, :2] + off) / RES)
    rate = np.zeros((n_runs, 2))
    Y, U, X, G, GH = (np.empty((n_runs, T, m)) for m in (4, 2, 4, 2, 2))
    if estimator is not None:
        estimator.reset(n_runs)
    u_prev = np.zeros((n_runs, 2))
    gh = np.zeros((n_runs, 2))
    thrust = np.zeros((n_runs, 2))
    a_lag = np.exp(-DT / lag) if lag > 0 else 0.0
    for k in range(T):
        if exact:
            y = x.copy()
        else:
            ang = RES * np.floor((x[:, :2] + off) / RES)
            rate = a * rate + (1 - a) * (ang - ang_prev) / DT
            ang_prev = ang
            y = np.concatenate([ang, rate], 1)
        if estimator is not None:
            gh = estimator.step(u_prev, y)
        e = np.concatenate([r[:, k] - y[:, :2], -y[:, 2:]], 1)
        u = e @ K.T + r[:, k] @ M_ff.T
        if accommodator is not None:
            u = accommodator(u, gh)
        u = np.clip(u, -v_max, v_max)
        g = g_true if t[k] >= onset else np.zeros_like(g_true)
        Y[:, k], U[:, k], X[:, k], G[:, k], GH[:, k] = y, u, x, g, gh
        thrust = a_lag * thrust + (1 - a_lag) * (1 - g) * u
        x = np.einsum("rij,rj->ri", Ad, x) + np.einsum("rij,rj->ri", Bd, thrust)
        if accel_noise:
            x[:, 2:] += rng.normal(0.0, accel_noise * DT, (n_runs, 2))
        u_prev = u
    return {"t": t, "y": Y, "u": U, "x": X, "gamma": G, "gamma_hat": GH}


def mismatched_models(n, rng, spread=0.1):
    """Per-run A, B with the nonzero rate-row entries scaled by U(1 - spread, 1 + spread)."""
    A = np.repeat(PUBLISHED_A[None], n, 0).copy()
    B = np.repeat(PUBLISHED_B[None], n, 0).copy()
    for i in range(n):
        for a, b in ((2, 0), (2, 2), (3, 3)):
            A[i, a, b] *= rng.uniform(1 - spread, 1 + spread)
        B[i, 2:] *= rng.uniform(1 - spread, 1 + spread, (2, 2))
    return A, B


#: gamma cases of the mismatch test: each motor alone and both, four sizes, plus healthy runs
MISMATCH_GAMMAS = np.array([np.array(w) * g for g in (0.1, 0.3, 0.5, 0.7) for w in ((1, 0), (0, 1), (1, 1))]
                           + [(0.0, 0.0)] * 4)


@functools.lru_cache(maxsize=None)
def fig7_data():
    """Paper Fig. 7: Gamma = [0.7, 0.7] abrupt at 10 s, square wave, quantised sensors, 60 s."""
    return closed_loop(60.0, (0.7, 0.7))


@functools.lru_cache(maxsize=None)
def healthy_data(n=20):
    """n healthy runs (seeds 0..n-1 in one batch): random steps, process noise, random encoder offsets."""
    t = np.arange(int(60 / DT)) * DT
    refs = np.stack([step_reference(t, np.random.default_rng(100 + s)) for s in range(n)])
    return closed_loop(60.0, (0.0, 0.0), n_runs=n, ref=refs, accel_noise=0.05, seed=7)


@functools.lru_cache(maxsize=None)
def mismatch_data():
    """+-10 % random mismatch of A and B per run, faults of MISMATCH_GAMMAS at 10 s."""
    n = len(MISMATCH_GAMMAS)
    A, B = mismatched_models(n, np.random.default_rng(1))
    return closed_loop(60.0, MISMATCH_GAMMAS, n_runs=n, A_true=A, B_true=B, seed=3)


def robust_filter(**kw):
    """The estimator for a plant whose model is only known to +-10 %: baseline window before the onset."""
    return AugmentedKalmanFilter(baseline=(0.0, ONSET), **kw)


@functools.lru_cache(maxsize=None)
def estimate(data: str, kind: str = "default"):
    """Cached offline estimate of one data set ("fig7", "healthy", "mismatch") by one filter kind."""
    d = {"fig7": fig7_data, "healthy": healthy_data, "mismatch": mismatch_data}[data]()
    est = robust_filter() if kind == "robust" else AugmentedKalmanFilter()
    return est.run(d["u"], d["y"])


# ----------------------------------------------------------------------------- model and noise
def test_discretisation_matches_python_control():
    Ad, Bd, Dd = discretise(PUBLISHED_A, PUBLISHED_B, DT)
    sysd = ct.c2d(ct.ss(PUBLISHED_A, PUBLISHED_B, np.eye(4), 0), DT, "zoh")
    assert_allclose(Ad, sysd.A, rtol=1e-12, atol=1e-15)
    assert_allclose(Bd, sysd.B, rtol=1e-12, atol=1e-15)
    # an acceleration input is a unit column on the rate rows
    E = np.zeros((4, 2))
    E[2, 0] = E[3, 1] = 1.0
    assert_allclose(Dd, ct.c2d(ct.ss(PUBLISHED_A, E, np.eye(4), 0), DT, "zoh").B, rtol=1e-12, atol=1e-15)


def test_measurement_noise_matches_simulated_encoder_and_tachometer():
    angle_sd, rate_sd = measurement_noise()
    assert_allclose(angle_sd, RES / np.sqrt(12))
    # a slow random motion through the quantiser and tachometer gives about these SDs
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


def test_first_stage_is_the_steady_state_kalman_filter():
    f = AugmentedKalmanFilter()
    # the gain solves the DARE: P = Ad (P - P (P + R)^-1 P) Ad^T + Q
    from scipy.linalg import solve_discrete_are

    Pp = solve_discrete_are(f.Ad_.T, np.eye(4), f.Q_, f.R_)
    assert_allclose(f.Kx_, Pp @ np.linalg.inv(Pp + f.R_), rtol=1e-8, atol=1e-12)
    assert np.all(np.abs(np.linalg.eigvals(f.F_)) < 1.0)


# ----------------------------------------------------------------------------- online = offline
@pytest.mark.parametrize("kw", [
    {},
    {"baseline": (0.0, 1.5)},
    {"disturbance": True},
    {"actuator": ActuatorModel.hardware(), "gate_saturation": True},
    {"pitch_stop": 0.2, "excitation_knee": 3.0},
], ids=["default", "baseline", "disturbance", "hardware-actuator", "knee+stop"])
def test_step_by_step_equals_offline_run(kw):
    d = fig7_data()
    T = 2500  # 5 s, with the start-up transient
    u, y = d["u"][:, :T], d["y"][:, :T]
    f = AugmentedKalmanFilter(**kw)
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
    assert_allclose(f.innovation_[0], res.innovation[0, -1], atol=1e-9)


def test_run_accepts_single_record_and_batches_independently():
    d = fig7_data()
    u, y = d["u"][0, :3000], d["y"][0, :3000]
    f = AugmentedKalmanFilter()
    one = f.run(u, y)
    assert one.gamma_hat.shape == (3000, 2) and one.state_hat.shape == (3000, 4)
    both = f.run(np.stack([u, 0.5 * u]), np.stack([y, y]), chunk=1)
    assert isinstance(both, EstimatorResult)
    assert_allclose(both.gamma_hat[0], one.gamma_hat, atol=1e-12)
    assert not np.allclose(both.gamma_hat[1], one.gamma_hat)


# ----------------------------------------------------------------------------- paper Fig. 7
def test_fig7_both_motors_within_003_from_3s_after_onset():
    d = fig7_data()
    res = estimate("fig7")
    late = d["t"] >= ONSET + 3.0
    err = np.abs(res.gamma_hat[0, late] - 0.7).max(0)
    assert np.all(err <= 0.03), f"max |gamma_hat - 0.7| from 13 s on: {err}"
    # motor1 (back rotor) is not worse than motor0 (the paper's was, from the coupling)
    assert err[1] <= 0.03
    # and before the fault the estimate stays near zero
    pre = (d["t"] > 1.0) & (d["t"] < ONSET)
    assert res.gamma_hat[0, pre].max() < 0.05


def test_fig7_with_the_paper_augmented_filter():
    d = fig7_data()
    T = int(20 / DT)  # the per-step Riccati filter is slow: 20 s is enough
    res = AugmentedKalmanFilter(method="augmented").run(d["u"][:, :T], d["y"][:, :T])
    late = d["t"][:T] >= ONSET + 3.0
    assert np.abs(res.gamma_hat[0, late] - 0.7).max() <= 0.03


def test_coupling_must_be_modelled_for_motor1():
    """With the cross terms of B dropped (a decoupled model), motor1's estimate is biased."""
    d = fig7_data()
    B_diag = PUBLISHED_B.copy()
    B_diag[2, 1] = B_diag[3, 0] = 0.0
    late = d["t"] >= ONSET + 3.0
    full = estimate("fig7").gamma_hat[0, late]
    diag = AugmentedKalmanFilter(B=B_diag).run(d["u"], d["y"]).gamma_hat[0, late]
    assert np.abs(full[:, 1] - 0.7).max() <= 0.03
    assert np.abs(diag[:, 1] - 0.7).max() > 0.1


# ----------------------------------------------------------------------------- healthy runs
def test_healthy_runs_stay_below_01_after_first_second():
    d = healthy_data()
    res = estimate("healthy")
    after = d["t"] >= 1.0
    worst = res.gamma_hat[:, after].max()
    assert worst < 0.1, f"healthy gamma_hat reached {worst:.3f}"


# ----------------------------------------------------------------------------- model mismatch
def test_mismatch_10pct_within_005_with_baseline_calibration():
    d = mismatch_data()
    res = estimate("mismatch", "robust")
    late = d["t"] >= ONSET + 3.0
    err = np.abs(res.gamma_hat[:, late] - MISMATCH_GAMMAS[:, None, :]).max(1)
    assert err.max() <= 0.05, f"max error per case:\n{np.round(err, 3)}"
    healthy = np.all(MISMATCH_GAMMAS == 0, axis=1)
    assert res.gamma_hat[healthy][:, d["t"] >= 1.0].max() < 0.1


def test_gain_error_is_a_fault_without_baseline():
    """A 10 % weaker B column looks exactly like gamma = 0.1; the baseline window removes it."""
    B = PUBLISHED_B.copy()
    B[:, 0] *= 0.9
    d = closed_loop(25.0, (0.0, 0.0), B_true=B, onset=1e9)
    after = d["t"] >= 12.0
    plain = AugmentedKalmanFilter().run(d["u"], d["y"])
    assert_allclose(np.median(plain.gamma_raw[0, after, 0]), 0.1, atol=0.02)
    base = robust_filter(calibrate="gain").run(d["u"], d["y"])
    assert np.abs(base.gamma_hat[0, after]).max() < 0.03
    assert_allclose(base.baseline[0, 0], 0.9, atol=0.02)


# ----------------------------------------------------------------------------- observability
def _open_loop(u, gamma, T):
    """Open-loop record of the paper model under inputs u (T, 2) and fault gamma (2,), exact sensors."""
    Ad, Bd, _ = discretise(PUBLISHED_A, PUBLISHED_B, DT)
    x = np.zeros(4)
    X = np.empty((T, 4))
    for k in range(T):
        X[k] = x
        x = Ad @ x + Bd @ ((1 - np.asarray(gamma)) * u[k])
    return X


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
    # held for 21 s (14 memories) without excitation; not exactly, since the per-motor forgetting
    # of the cross information is an approximation (docs/estimator.md)
    assert_allclose(res.gamma_hat[k29, 1], 0.6, atol=0.05)
    assert res.gamma_std[k29, 1] <= 1.5 * res.gamma_std[k8, 1]  # nothing learned, nothing forgotten
    assert_allclose(res.gamma_hat[k29, 0], 0.3, atol=0.02)  # the excited motor goes on being estimated
    # with plain forgetting (knee far below any input) the information decays: the estimate
    # becomes uncertain (its SD grows to the prior's) and free to wander with noise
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


# ----------------------------------------------------------------------------- actuator model
def test_hardware_actuator_is_linear_at_v_op_and_lags():
    p = HardwareParams()
    act = ActuatorModel.hardware(p)
    assert not act.is_linear and ActuatorModel().is_linear
    v = np.full((1, 3000, 2), p.v_op)
    g, a = act.apply(v, DT)
    assert_allclose(g[0, -1], p.v_op, rtol=1e-6)  # secant match at the operating point
    k63 = np.argmax(g[0, :, 0] > (1 - np.exp(-1)) ** 2 * p.v_op)  # speed at 63 % -> thrust (0.63)^2
    assert_allclose(k63 * DT, p.motor_time_constant, rtol=0.1)
    assert a[0, 0, 1] != 0.0 and a[0, -1, 1] == pytest.approx(0.0, abs=1e-9)  # reaction only while spinning up
    g4, _ = act.apply(np.full((1, 3000, 2), 4.0), DT)
    assert g4[0, -1, 0] < 4.0  # thrust ~ speed^2: below the linear model under v_op


# ----------------------------------------------------------------------------- accommodation
def test_accommodate_formula_cap_and_saturation():
    u = np.array([[6.0, -3.0], [20.0, 1.0]])
    g = np.array([[0.5, 0.0], [0.5, 0.99]])
    out = accommodate(u, g)
    assert_allclose(out, [[12.0, -3.0], [24.0, 10.0]])  # 40 V saturated; 0.99 capped at 0.9
    # estimates outside [0, 1] act as their clipped values (0 and the cap)
    assert_allclose(accommodate(u, np.array([[-0.2, 1.5], [0.0, 0.0]])), [[6.0, -24.0], [20.0, 1.0]])
    assert_allclose(Accommodator(enabled=False)(np.array([[30.0, -2.0]]), np.array([[0.5, 0.5]])), [[24.0, -2.0]])
    acc = Accommodator(only_detected=True)
    assert_allclose(acc(u, g, active=np.array([[False, True], [True, False]])), [[6.0, -3.0], [24.0, 1.0]])


@pytest.mark.parametrize("call, match", [
    (lambda: accommodate(np.zeros((1, 2)), np.zeros((1, 2)), gamma_cap=1.0), "gamma_cap"),
    (lambda: accommodate(np.zeros((1, 3)), np.zeros((1, 2))), "u must have shape"),
    (lambda: accommodate(np.zeros((2, 2)), np.zeros((3, 2))), "gamma_hat"),
    (lambda: accommodate(np.zeros((1, 2)), np.zeros((1, 2)), v_max=0), "v_max"),
    (lambda: Accommodator(only_detected=True)(np.zeros((1, 2)), np.zeros((1, 2))), "active"),
])
def test_accommodation_errors_name_the_argument(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def _step_metrics(t, y, t_step, window=8.0):
    m = (t >= t_step) & (t < t_step + window)
    yy, tt = y[m], t[m] - t_step
    z = (yy - yy[0]) / (yy[-500:].mean() - yy[0])
    rise = tt[np.argmax(z >= 0.9)] - tt[np.argmax(z >= 0.1)]
    return rise, max(0.0, z.max() - 1.0) * 100.0


def test_accommodation_restores_rise_time_and_overshoot():
    """gamma = 0.5 on either motor, accommodation on: within 15 % of healthy, |V| <= 24.

    Steps of +-5 deg pitch / +-10 deg yaw: the healthy rig then needs at most
    (1 - gamma) 24 V most of the time, so the fault is accommodable at all (a step
    that saturates a healthy rig cannot be restored with half the thrust; see
    docs/estimator.md). Exact measurements, as the paper model's sensors.
    """
    t = np.arange(int(40 / DT)) * DT
    ref = square_reference(t, 5.0, 10.0)
    G = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
    d = closed_loop(40.0, G, n_runs=3, ref=ref, exact=True, estimator=AugmentedKalmanFilter(),
                    accommodator=Accommodator())
    assert np.abs(d["u"]).max() <= 24.0 + 1e-12
    for axis, t_step in ((0, 20.0), (1, 25.0)):
        rise0, os0 = _step_metrics(t, d["x"][0, :, axis], t_step)
        for i in (1, 2):
            rise, os_ = _step_metrics(t, d["x"][i, :, axis], t_step)
            assert abs(rise / rise0 - 1) <= 0.15, (axis, i, rise, rise0)
            assert abs(os_ / os0 - 1) <= 0.15, (axis, i, os_, os0)
    # without accommodation the same fault visibly degrades the loop
    plain = closed_loop(40.0, G[1:2], ref=ref, exact=True)
    _, os_plain = _step_metrics(t, plain["x"][0, :, 0], 20.0)
    _, os0 = _step_metrics(t, d["x"][0, :, 0], 20.0)
    assert os_plain > 1.5 * os0


# ----------------------------------------------------------------------------- argument checks
@pytest.mark.parametrize("kw, match", [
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
])
def test_constructor_errors_name_the_argument(kw, match):
    with pytest.raises(ParameterError, match=match):
        AugmentedKalmanFilter(**kw)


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
