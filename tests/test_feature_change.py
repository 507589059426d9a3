"""The estimator features of issue 12's before/after comparison: the largest rise of gamma-hat within a
stretch (``pipeline.features.change``) and the rotor lag taken from the logged speed and current."""

from __future__ import annotations

import numpy as np
import pytest

from aero2sim.design import healthy_design, heldout_design, train_design
from aero2sim.faults import SensorFault
from aero2sim.params import HardwareParams
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
from pipeline.features.change import largest_rise, weighted_rise
from pipeline.features.segments import BalanceSignals, logged_rotor_inertia
from pipeline.run import runs_from_simulation

FS = 500.0
_P = HardwareParams()


def test_largest_rise_measures_a_step_and_cancels_the_level():
    rng = np.random.default_rng(0)
    t = np.arange(0, 20, 1 / FS)
    base = 0.4 + 0.05 * rng.standard_normal(t.size)  # a rig whose own level is 0.4 against the nominal model
    assert abs(largest_rise(base, FS)) < 0.02
    step = base + 0.3 * (t >= 12.0)
    assert largest_rise(step, FS) == pytest.approx(0.3, abs=0.02)
    # a short excursion at the very end does not outweigh a long step in the middle
    spike = step + 0.6 * (t >= 19.8)
    assert largest_rise(spike, FS) == pytest.approx(0.3, abs=0.05)
    assert largest_rise(0.5 - 0.2 * (t >= 10.0), FS) == pytest.approx(0.0, abs=0.2)  # falls only: small or negative
    assert np.isnan(largest_rise(base[: int(3 * FS)], FS))  # shorter than two 2 s sides
    assert np.isnan(largest_rise(np.zeros(0), FS))


def test_weighted_rise_counts_only_what_the_estimator_believed():
    rng = np.random.default_rng(1)
    t = np.arange(0, 20, 1 / FS)
    g = 0.4 + 0.3 * (t >= 12.0) + 0.01 * rng.standard_normal(t.size)
    sd = np.full(t.size, 0.05)
    z = weighted_rise(g, sd, FS)
    # equal weights: the unweighted step's statistic d sqrt(n_a n_b / n) over the SD, n counted in samples
    na, nb = (t >= 12.0).sum(), (t < 12.0).sum()
    assert z == pytest.approx(0.3 * np.sqrt(na * nb / t.size) / 0.05, rel=0.05)
    assert weighted_rise(g, 2 * sd, FS) == pytest.approx(z / 2, rel=1e-9)  # twice the doubt, half the evidence
    # the same rise made of samples the estimator did not believe (an axis held: its SD 1) barely counts
    doubt = np.where(t >= 12.0, 1.0, 0.05)
    assert weighted_rise(g, doubt, FS) < 0.1 * z
    # a believed rise beside a disbelieved jump: the jump does not win
    jump = g + 0.6 * ((t >= 4.0) & (t < 8.0))
    sd_jump = np.where((t >= 4.0) & (t < 8.0), 5.0, 0.05)
    assert weighted_rise(jump, sd_jump, FS) == pytest.approx(z, rel=0.1)
    assert np.isnan(weighted_rise(g[: int(3 * FS)], sd[: int(3 * FS)], FS))
    assert np.isnan(weighted_rise(g, np.full(t.size, np.inf), FS))  # no weight anywhere
    with pytest.raises(ValueError, match="shape"):
        weighted_rise(g, sd[:10], FS)


def _signals(run):
    return BalanceSignals(
        run.array(["pitch", "yaw"]),
        run.array(["pitch_rate", "yaw_rate"]),
        FS,
        _P,
        run.array(["voltage0", "voltage1"]),
        speed=run.array(["speed0", "speed1"]),
        current=run.array(["current0", "current1"]),
    )


def test_rotor_inertia_is_read_from_the_logged_speed_and_current():
    sc = Scenario(duration=20.0, seed=3, rig={"Jr": 3.0 * _P.Jr})
    run = runs_from_simulation(simulate([sc], model="hardware"))[0]
    s = logged_rotor_inertia(_signals(run))
    assert s[0] == pytest.approx(3.0, rel=0.25) and s[1] == pytest.approx(3.0, rel=0.25)
    assert logged_rotor_inertia(None) == (1.0, 1.0)


def test_the_false_alarm_set_is_healthy_and_shares_no_run():
    check = healthy_design(30, seed=0)
    assert {d.fault_class for d in check} == {"healthy"}
    assert {d.scenario.variation for d in check} == {0.15}  # the held-out conditions
    seeds = {d.scenario.seed for d in check}
    others = {d.scenario.seed for d in heldout_design(100, seed=0, paper=False) + train_design(100, seed=0)}
    assert not seeds & others


def _consistency(sensor_faults=(), seed=5):
    from pipeline.classify.schema import COLUMNS
    from pipeline.features.segments import segment_features

    sc = Scenario(duration=20.0, seed=seed, sensor_faults=list(sensor_faults))
    run = runs_from_simulation(simulate([sc], model="hardware"))[0]
    return segment_features(run, None, names=[c for c in COLUMNS if "_kin_" in c or c.endswith("_step")])[0]


def test_sensor_consistency_is_quiet_on_a_healthy_rig_and_names_the_faulty_sensor():
    healthy = _consistency()
    for k in ("pitch_kin", "yaw_kin", "rotor0_kin", "rotor1_kin", "gyro_z_kin"):
        assert healthy[f"{k}_step"] < 0.01 and healthy[f"{k}_drift"] < 1e-3, k
    assert healthy["accel_x_step"] < 0.1 and healthy["motor0_elec_step"] < 0.3
    bias = _consistency([SensorFault("pitch_rate", "bias", 0.05, 8.0)])
    assert bias["pitch_kin_drift"] > 0.02 and bias["yaw_kin_drift"] < 1e-3  # the ramp of a rate bias, on its own axis
    step = _consistency([SensorFault("yaw", "bias", 0.08, 10.0)])
    assert step["yaw_kin_step"] == pytest.approx(0.08, rel=0.3) and step["pitch_kin_step"] < 0.01
    stuck = _consistency([SensorFault("speed1", "stuck", 0.0, 9.0)])
    assert stuck["rotor1_kin_step"] > 10 * max(healthy["rotor1_kin_step"], 0.1) and stuck["rotor0_kin_step"] < 0.1
    acc = _consistency([SensorFault("accel_x", "bias", 0.5, 10.0)])
    assert acc["accel_x_step"] == pytest.approx(0.5, rel=0.3) and acc["accel_y_step"] < 0.1
    cur = _consistency([SensorFault("current0", "bias", 0.1, 10.0)])
    assert cur["motor0_elec_step"] > 2 * healthy["motor0_elec_step"]


def test_kinematic_consistency_is_quiet_under_another_rate_filter():
    """A real rig's rate comes from its own filter (not the simulator's first-order one): a healthy log must
    stay below the dead zone of two encoder steps."""
    from scipy.signal import butter, lfilter

    from pipeline.features.consistency import DEAD_STEPS, kinematic_residual, residual_features

    sc = Scenario(duration=20.0, seed=7)
    run = runs_from_simulation(simulate([sc], model="hardware"))[0]
    pitch = run.array(["pitch"])[:, 0]
    b, a = butter(2, 30.0, fs=FS)  # a second-order 30 Hz rate filter of the encoder differences
    rate = lfilter(b, a, np.gradient(pitch, 1.0 / FS))
    q = _P.encoder_resolution[0]
    f = residual_features("pitch_kin", kinematic_residual(rate, pitch, FS), FS, quantum=q)
    assert f["pitch_kin_step"] == 0.0 and f["pitch_kin_peak"] == 0.0 and f["pitch_kin_drift"] < 1e-3
    # ... and a bias that starts in the stretch still shows, less the dead zone
    on = np.arange(pitch.size) / FS >= 10.0
    g = residual_features("pitch_kin", kinematic_residual(rate, pitch + 0.02 * on, FS), FS, quantum=q)
    assert g["pitch_kin_step"] == pytest.approx(0.02 - DEAD_STEPS * q, abs=0.004)


def test_quanser_pd_log_is_consistent(real_log):
    from pipeline.classify.schema import COLUMNS
    from pipeline.features.segments import segment_features
    from pipeline.logs import read_run

    run = read_run(real_log("DataPDControlRef.mat"))
    f = segment_features(run, None, names=[c for c in COLUMNS if "_kin_" in c])[0]
    assert all(f[f"{ax}_kin_{s}"] == 0.0 for ax in ("pitch", "yaw") for s in ("step", "peak")), f
    assert np.isnan(f["rotor0_kin_step"])  # no rotor encoders in that log
