"""Identification of the hardware plant (aero2sim.identification).

The closed-loop case of issue 5 (``tests/_calibration_data.py``): a PD-controlled rig
with saturating +-24 V steps, logged with state and voltages only, simulated with
HardwarePlant and known (perturbed) parameters; calibrated on the first half,
predicted on the second.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from _calibration_data import TRUE, pd_log, segment

from aero2sim import identification as ident
from aero2sim.errors import ParameterError
from aero2sim.friction import dahl_states
from aero2sim.params import HardwareParams
from aero2sim.plant import HardwarePlant


@pytest.fixture(scope="module")
def pd_calibrator():
    true = HardwareParams().replace(**TRUE)
    t, Y, U, X = pd_log(true)
    seg = segment(Y, U)
    n = seg.n
    train, test = seg.slice(0, n // 2), seg.slice(n // 2, n)
    cal = ident.Calibrator(
        HardwareParams(), free=list(TRUE) + ["km", "Rm", "presliding_pitch", "presliding_yaw"], fit_offsets=False
    ).fit([train])
    return true, U, train, test, cal


@pytest.fixture(scope="module")
def pd_case(pd_calibrator):
    true, U, train, test, cal = pd_calibrator
    return true, U, train, test, cal.result_


# ---- metrics and helpers ---------------------------------------------------------------
def test_fit_percent():
    y = np.sin(np.linspace(0, 10, 200))
    assert ident.fit_percent(y, y) == pytest.approx(100.0)
    assert ident.fit_percent(y, np.full_like(y, y.mean())) == pytest.approx(0.0)
    assert ident.fit_percent(y, y + 2 * (y - y.mean())) == pytest.approx(-100.0)
    assert np.isnan(ident.fit_percent(np.ones(10), np.zeros(10)))


def test_causal_rates_use_no_future_samples_and_are_exact_for_a_parabola():
    dt = 0.002
    t = np.arange(1000) * dt
    q = 0.3 * t**2 - t
    r = ident.causal_rates(q, dt, 0.1)
    k0 = 100  # past the start-up padding
    np.testing.assert_allclose(r[k0:], (0.6 * t - 1.0)[k0:], atol=1e-9)
    q2 = q.copy()
    q2[600:] += 5.0  # change the future
    np.testing.assert_array_equal(ident.causal_rates(q2, dt, 0.1)[:600], r[:600])


def test_select_rate_window_prefers_long_windows_for_quantised_slow_motion():
    dt = 0.002
    t = np.arange(20000) * dt
    q = np.floor((0.05 * np.sin(1.1 * t)) / (2 * np.pi / 2880)) * (2 * np.pi / 2880)
    assert ident.select_rate_window(q, dt) >= 0.3
    fast = 0.3 * np.sin(12 * t)
    assert ident.select_rate_window(fast, dt) <= 0.08


def test_motor_speed_estimate_matches_the_plant():
    """The motor-only integration (window burn-in) must follow HardwarePlant.step exactly."""
    p = HardwareParams().replace(Jr=3e-5)
    dt = 0.002
    V = np.zeros((600, 2))
    V[50:, 0] = 24.0
    V[300:, 1] = -6.0
    plant = HardwarePlant([p], dt=dt, n_sub=2)
    om = np.empty_like(V)
    for k in range(V.shape[0]):
        om[k] = plant.om[0]
        plant.step(V[k][None], np.zeros((1, 2)))
    est = ident.estimate_speed(p, V, dt, n_sub=2, om0=np.zeros(2))
    np.testing.assert_allclose(est, om, rtol=1e-10, atol=1e-9)


def test_window_simulation_equals_single_runs():
    """Batched windows (candidates x start times) give what one plant run per window gives."""
    p = HardwareParams().replace(**TRUE)
    t, Y, U, X = pd_log(p, duration=3.0)
    seg = ident.Segment(X[:, :2], X[:, 2:], U, 0.002, speed=None)
    starts = np.array([100, 700])
    cands = [p, p.replace(Kpp=0.005)]
    Q, _, _ = ident.simulate_windows(cands, np.zeros(2), seg, starts, 200, 10, 2, burn_in=701)
    for c, pc in enumerate(cands):
        for w, s in enumerate(starts):
            pl = HardwarePlant([pc], dt=0.002, n_sub=2)
            pl.set_state(X[s][None])
            pl.om = ident.estimate_speed(pc, U, 0.002, 2)[s][None].copy()  # both start at the steady speed of V[0]
            out = []
            for k in range(200):
                pl.step(U[s + k][None], np.zeros((1, 2)))
                if (k + 1) % 10 == 0:
                    out.append(pl.q[0].copy())
            np.testing.assert_allclose(Q[c, w], np.array(out), atol=1e-9)


# ---- the closed-loop PD case ----------------------------------------------------------------
@pytest.mark.slow
def test_pd_case_recovers_parameters_within_standard_errors(pd_case):
    true, U, train, test, res = pd_case
    assert np.abs(U).max() == pytest.approx(24.0)  # the steps saturate
    assert set(res.fitted) == set(TRUE)
    for name, v in res.fitted.items():
        z = (v["value"] - TRUE[name]) / v["stderr"]
        assert abs(z) < 3.0, f"{name}: fitted {v['value']:.4g} +- {v['stderr']:.2g}, true {TRUE[name]:.4g}"
        assert v["rel_stderr"] < 0.5


@pytest.mark.slow
def test_pd_case_skips_the_long_windows_with_the_reason(pd_case):
    """Feedback voltages change every sample: averaged to 100 Hz ahead of the current limit they would bias
    the gains, so the long-window stage does not run on a closed-loop log (and says so)."""
    res = pd_case[-1]
    assert [s["horizon_s"] for s in res.stages] == [1.0]
    assert any("long-window stage skipped: the voltages change" in n for n in res.notes)


def test_decimated_segment_keeps_the_voltage_impulse_and_applies_onset_and_offset():
    dt = 0.002
    t = np.arange(1000) * dt
    q = np.stack([0.1 * np.sin(t), np.zeros_like(t)], 1)
    V = np.stack([np.where(t >= 0.5, 8.0, 0.0), np.zeros_like(t)], 1)
    seg = ident.Segment(q, np.gradient(q, dt, axis=0), V, dt, "x")
    d = seg.decimated(5, onset=None, offset=0.2, rate_window=0.1)
    assert d.dt == pytest.approx(0.01) and d.n == 200
    assert d.V[:, 0].sum() * d.dt == pytest.approx(V[:, 0].sum() * dt)  # volt-seconds kept
    np.testing.assert_allclose(d.q[:, 0], q[::5, 0] + 0.2)
    np.testing.assert_allclose(d.w[20:-20, 0], 0.1 * np.cos(t[::5][20:-20]), atol=1e-4)  # centred rate
    on = seg.decimated(5, onset=1.0)
    assert on.V[:99, 0].max() == 0.0 and on.V[101:, 0].min() == 8.0


@pytest.mark.slow
def test_long_windows_identify_presliding_on_the_aero2_encoder():
    """The rig of the test below, but with the Aero 2's own 2880-count encoder: the short windows alone
    bias sigma to about half the truth; the long windows (one period, 100 Hz) bring it within 10 %."""
    true, res = _fit_dahl_rig(1)
    assert len(res.stages) == 2, res.notes
    s = res.fitted["presliding_pitch"]
    assert "s windows at 100 Hz" in s["method"]
    # 0.0105 +- 0.0001 (short windows alone: 0.005 +- 0.0014): the bias is gone, but the long-window
    # standard errors are optimistic (few windows, so few clusters; docs/calibration.md, limitations)
    assert s["value"] == pytest.approx(0.01, rel=0.1), s
    for n in ("Kpp", "Ksp"):
        assert res.fitted[n]["value"] == pytest.approx(getattr(true, n), rel=0.05), n


@pytest.mark.slow
def test_pd_case_without_presliding_keeps_the_prior(pd_case):
    """The rig has plain Coulomb friction (sigma = 0): the pre-sliding stiffness is searched and dropped."""
    *_, res = pd_case
    for n in ("presliding_pitch", "presliding_yaw"):
        assert n not in res.fitted
        assert "poorly determined" in res.kept_prior[n] or "stiff end" in res.kept_prior[n]
        assert getattr(res.params, n) == 0.0


def _dahl_log(true: HardwareParams, duration: float = 24.0, dt: float = 0.002, z_out: list | None = None):
    """Open-loop pitch log (voltage0 stepping between levels every 2 s, yaw locked): exact angles and voltages.

    ``z_out`` receives the plant's own pitch friction state at every sample.
    """
    T = int(round(duration / dt))
    levels = (6.0, 7.5, 6.5, 8.0, 7.0, 6.2, 7.8)
    V = np.zeros((T, 2))
    V[:, 0] = [levels[int(k * dt // 2.0) % len(levels)] for k in range(T)]
    plant = HardwarePlant([true], dt=dt, n_sub=2)
    plant.om = true.steady_speed(V[0])[None].copy()
    X = np.empty((T, 4))
    for k in range(T):
        X[k] = plant.states[0]
        if z_out is not None:
            z_out.append(plant.z[0, 0])
        plant.step(V[k][None], np.zeros((1, 2)))
    X[:, 1] = X[:, 3] = 0.0
    return X, V


#: The rig with Dahl friction of the two pre-sliding tests (sigma = 0.01 N m/rad, zone 0.02 rad).
DAHL_RIG = HardwareParams(residual_imbalance=0.0).replace(
    Ksp=0.012, Dp=0.0008, coulomb_pitch=2e-4, presliding_pitch=0.01
)


@functools.cache
def _dahl_rig_log() -> tuple[np.ndarray, np.ndarray]:
    """:func:`_dahl_log` of :data:`DAHL_RIG`, simulated once for the tests that quantise it differently."""
    return _dahl_log(DAHL_RIG)


def _fit_dahl_rig(finer: int):
    """Fit Kpp, Ksp, Dp, C and sigma from the prior to :data:`DAHL_RIG`'s log, pitch quantised by an
    encoder ``finer`` times finer than the Aero 2's; ``(true params, CalibrationResult)``."""
    X, V = _dahl_rig_log()
    X = X.copy()
    r = 2 * np.pi / (finer * DAHL_RIG.pitch_counts)
    X[:, 0] = np.round((X[:, 0] + 0.37 * r) / r) * r
    free = ["Kpp", "Ksp", "Dp", "coulomb_pitch", "presliding_pitch"]
    return DAHL_RIG, ident.Calibrator(HardwareParams(), free=free, fit_offsets=False).fit([segment(X, V)]).result_


def test_dahl_states_follow_the_plant():
    """The friction state run along a path equals the plant's own z (Dahl is rate-independent)."""
    p = HardwareParams(residual_imbalance=0.0, presliding_pitch=0.01, coulomb_pitch=2e-4, Ksp=0.012)
    Z: list = []
    X, V = _dahl_log(p, duration=6.0, z_out=Z)  # the plant's own z, recorded along the same run
    at = np.arange(0, V.shape[0], 250)
    z = dahl_states(X[:, 0], [p.presliding_pitch], [p.coulomb_pitch], at)[0]
    zss = p.coulomb_pitch / p.presliding_pitch
    np.testing.assert_allclose(z, np.array(Z)[at], atol=0.02 * zss)
    assert np.abs(z).max() <= zss * (1 + 1e-9)
    assert not dahl_states(X[:, 0], [0.0], [2e-4], at).any()  # sigma = 0: no Dahl state


@pytest.mark.slow
def test_presliding_stiffness_recovered_within_its_standard_error():
    """A rig with Dahl friction (sigma = 0.01 N m/rad, zone 0.02 rad): sigma and C fitted jointly from the prior 0.

    Pitch quantised by a 16x finer encoder than the Aero 2's (46080 counts/rev, 0.14 mrad; rates
    causal estimates with per-window corrections). With the Aero 2's own 2880 counts (the zone is
    9 counts) the same log gives sigma at about half the truth (docs/calibration.md, limitations).
    """
    true, res = _fit_dahl_rig(16)
    f = res.fitted
    assert "presliding_pitch" in f, res.kept_prior
    s = f["presliding_pitch"]
    assert abs(s["value"] - 0.01) < 2 * s["stderr"]
    assert s["value"] == pytest.approx(0.01, rel=0.1)
    for n in ("Kpp", "Ksp", "coulomb_pitch"):
        assert f[n]["value"] == pytest.approx(getattr(true, n), rel=0.05), n
    assert "presliding_yaw" in res.kept_prior


@pytest.mark.slow
def test_pd_case_keeps_unobservable_motor_constants_with_reason(pd_case):
    *_, res = pd_case
    assert "rotor-speed" in res.kept_prior["km"]
    assert "current" in res.kept_prior["Rm"]
    assert res.params.km == HardwareParams().km and res.params.Rm == HardwareParams().Rm


@pytest.mark.slow
def test_pd_case_predicts_the_held_out_half(pd_case):
    true, U, train, test, res = pd_case
    cal = ident.score(ident.HardwareModel(res.params), [test], start_step=0.1)
    paper = ident.score(ident.model_by_name("paper"), [test], start_step=0.1)
    for ax in ("pitch", "yaw"):
        assert cal.fits["1s"][ax] >= 90.0
        assert cal.fits["1s"][ax] > paper.fits["1s"][ax] + 10.0
        assert cal.fits["one_step"][ax] > 99.0
    assert cal.fits["free_run"]["pitch"] > 80.0


@pytest.mark.slow
def test_calibrator_follows_the_estimator_contract(pd_calibrator):
    """Settings stay as given (the resolved long horizon is not written back), fit returns the fitted
    object, params_ is the result's, and score() is the k-step score of the calibrated plant."""
    *_, test, cal = pd_calibrator
    assert cal.long_horizon == "auto" and cal.free[-1] == "presliding_yaw"
    assert cal.params_ is cal.result_.params
    part = test.slice(0, 1500)
    got = cal.score(part, start_step=0.5)
    want = ident.score(ident.HardwareModel(cal.result_.params), [part], start_step=0.5)
    assert got.fits == want.fits and got.model == "calibrated"


# ---- identifiability and errors -------------------------------------------------------------
@pytest.mark.slow
def test_unexcited_yaw_keeps_prior_and_says_why():
    p = HardwareParams().replace(Ksp=0.01)
    dt = 0.002
    T = 4000
    V = np.zeros((T, 2))
    V[:, 0] = np.where((np.arange(T) // 700) % 2 == 0, 6.0, 9.0)
    plant = HardwarePlant([p], dt=dt, n_sub=2)
    plant.om = p.steady_speed(V[0])[None].copy()
    X = np.empty((T, 4))
    for k in range(T):
        X[k] = plant.states[0]
        plant.step(V[k][None], np.zeros((1, 2)))
    X[:, 1] = 0.0  # yaw locked
    X[:, 3] = 0.0
    seg = ident.Segment(X[:, :2], X[:, 2:], V, dt)
    res = (
        ident.Calibrator(
            HardwareParams(), free=["Ksp", "Dp", "Kpp", "Dy", "Kyy", "Kyp"], fit_offsets=False, fit_rates=False
        )
        .fit([seg])
        .result_
    )
    for n in ("Dy", "Kyy", "Kyp"):
        assert "yaw never moved" in res.kept_prior[n]
        assert getattr(res.params, n) == getattr(HardwareParams(), n)
    assert "motor 1" in res.kept_prior["Kyy"]
    assert abs(res.params.Ksp - 0.01) < 3 * res.fitted["Ksp"]["stderr"] + 1e-4


def test_input_errors():
    q = np.zeros((100, 2))
    with pytest.raises(ParameterError, match="shape"):
        ident.Segment(q, q[:50], q, 0.002)
    with pytest.raises(ParameterError, match="NaN"):
        ident.Segment(np.full((100, 2), np.nan), q, q, 0.002)
    with pytest.raises(ParameterError, match="at least one Segment"):
        ident.Calibrator().fit([])
    seg = ident.Segment(q, q, q, 0.002)
    with pytest.raises(ParameterError, match="cannot fit"):
        ident.Calibrator(free=["Jp"]).fit([seg])
    with pytest.raises(ParameterError, match="shorter than one"):
        ident.Calibrator().fit([seg])
    with pytest.raises(ParameterError, match="paper"):
        ident.model_by_name("nope")
