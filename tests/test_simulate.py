"""Closed-loop behaviour of batched simulations, asserted from the logged signals."""

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from aero2sim.errors import ParameterError
from aero2sim.faults import SensorFault
from aero2sim.scenarios import Scenario, paper_scenarios, random_scenarios
from aero2sim.simulation import LOGGED_HARDWARE, LOGGED_PAPER, simulate
from pipeline.features import order_amplitude, step_metrics, summarise_steps


def _summary(r, i, axis):
    other = "yaw" if axis == "pitch" else "pitch"
    v = "voltage0" if axis == "pitch" else "voltage1"
    rec = step_metrics(r.t, r.signal(axis)[i], r.signal(f"{axis}_ref")[i], r.signal(f"{other}_ref")[i], r.signal(v)[i])
    return summarise_steps(rec)


@pytest.fixture(scope="module")
def healthy_and_loe():
    scs = [Scenario(duration=100, seed=s, variation=0.1) for s in (0, 1)]
    scs.append(Scenario(duration=100, seed=2, variation=0.1, gamma=(0.7, 0.7)))
    return simulate(scs)


def test_logged_signal_names():
    r = simulate(Scenario(duration=1), model="hardware")
    assert r.names == LOGGED_HARDWARE
    assert r.signals.shape == (1, 500, len(LOGGED_HARDWARE))
    r = simulate(Scenario(duration=1), model="paper")
    assert r.names == LOGGED_PAPER


@pytest.mark.slow
def test_healthy_hardware_tracks_square_wave(healthy_and_loe):
    r = healthy_and_loe
    for i in (0, 1):
        for axis in ("pitch", "yaw"):
            s = _summary(r, i, axis)
            assert s["settled_steps"] >= 3
            assert s["sse"] < 1.0, (i, axis, s)
    assert np.abs(r.signals[:, :, [6, 7]]).max() <= 24.0


@pytest.mark.slow
def test_loss_of_effectiveness_degrades_tracking(healthy_and_loe):
    r = healthy_and_loe
    for axis in ("pitch", "yaw"):
        h = _summary(r, 0, axis)
        f = _summary(r, 2, axis)
        assert f["rise_time"] > 1.2 * h["rise_time"]
        assert f["sse"] > 3 * h["sse"]
    assert np.abs(r.signals[2, :, [6, 7]]).max() <= 24.0


def test_one_blade_break_makes_a_1p_line_symmetric_breaks_do_not():
    scs = paper_scenarios(duration=30)
    r = simulate(scs)
    amp = {}
    for i, sc in enumerate(scs):
        amp[sc.name] = np.mean(
            [order_amplitude(r.signal("angle0")[i], r.signal(s)[i], fs=500) for s in ("accel_x", "accel_y")]
        )
    assert amp["1-blade"] > 4 * amp["healthy"]
    assert amp["1-blade"] > 4 * amp["4-blade"]
    assert amp["1-blade"] > 2.5 * amp["8-blade"]
    # gyro sees the yaw torque of rotor0's rotating force too
    g = [order_amplitude(r.signal("angle0")[i], r.signal("gyro_z")[i], fs=500) for i in (0, 1)]
    assert g[1] > 4 * g[0]


def test_same_seed_same_run_different_seed_different_noise():
    a = simulate(Scenario(duration=5, seed=3, variation=0.1))
    b = simulate(Scenario(duration=5, seed=3, variation=0.1))
    c = simulate(Scenario(duration=5, seed=4, variation=0.1))
    assert_array_equal(a.signals, b.signals)
    j = a.names.index("accel_z")
    assert not np.allclose(a.signals[0, :, j], c.signals[0, :, j])


def test_a_run_does_not_depend_on_its_batch():
    scs = random_scenarios(3, seed=5, duration=4)
    batch = simulate(scs)
    alone = simulate(scs[1])
    assert_array_equal(batch.signals[1], alone.signals[0])


def test_sensor_faults_in_and_out_of_the_loop():
    sc = Scenario(
        duration=15,
        seed=1,
        sensor_faults=[SensorFault("pitch", "bias", 0.05, 3.0), SensorFault("accel_z", "stuck", 0.0, 2.0)],
    )
    r = simulate(sc)
    ok = simulate(sc.replace(sensor_faults=[]))
    # the controller regulates the biased measurement: the true pitch moves away by the bias
    true_shift = r.truth["states"][0, -1000:, 0].mean() - ok.truth["states"][0, -1000:, 0].mean()
    assert true_shift == pytest.approx(-0.05, abs=0.01)
    assert r.signal("pitch")[0, 2000] - ok.signal("pitch")[0, 2000] != 0
    az = r.signal("accel_z")[0]
    assert np.all(az[1000:] == az[1000])
    assert r.labels[0].sensor_fault["faults"][0]["signal"] == "pitch"


def test_incipient_fault_truth_and_labels():
    r = simulate(Scenario(duration=10, gamma=(0.5, 0.0), onset=2.0, profile="incipient", ramp=4.0))
    g = r.truth["gamma"][0, :, 0]
    assert g[r.t < 2].max() == 0 and g[-1] == pytest.approx(0.5) and g[2000] == pytest.approx(0.25, abs=0.01)
    assert r.labels[0].gamma[0] == pytest.approx(0.5) and r.labels[0].onset == 2.0


def test_blade_labels_include_effective_gamma():
    r = simulate(Scenario(duration=1, blades=(4, 0)))
    lab = r.labels[0]
    assert lab.blades == (4, 0) and 0 < lab.gamma[0] < 0.5 and lab.gamma[1] == 0


def test_free_decay_runs_open_loop():
    r = simulate(Scenario(duration=20, reference="freedecay"))
    assert np.all(r.signal("voltage0") == 0)
    p = r.signal("pitch")[0]
    assert p[0] == pytest.approx(0.35, abs=0.01) and abs(p[-1]) < 0.3


def test_errors():
    with pytest.raises(ParameterError, match="share one duration"):
        simulate([Scenario(duration=1), Scenario(duration=2)])
    with pytest.raises(ParameterError, match="model must be one of"):
        simulate(Scenario(duration=1), model="quadrotor")
    with pytest.raises(ParameterError, match="needs an estimator"):
        simulate(Scenario(duration=1), accommodate=True)
    with pytest.raises(ParameterError, match="gamma"):
        Scenario(gamma=(1.5, 0))


def test_workers_give_identical_results():
    scs = random_scenarios(4, seed=11, duration=3)
    a = simulate(scs)
    b = simulate(scs, workers=2)
    assert_array_equal(a.signals, b.signals)
    assert_array_equal(a.truth["states"], b.truth["states"])
    assert a.meta == b.meta and a.labels == b.labels
    with pytest.raises(ParameterError, match="workers"):
        simulate(scs, workers=0)


def test_a_scenario_names_its_own_rig():
    """Scenario.rig replaces hardware parameters for that run only (here a 3x slower rotor), and is recorded."""
    res = simulate([Scenario(duration=1.0, rig={"Jr": 3.3e-5}, seed=4), Scenario(duration=1.0, seed=4)])
    speed = np.abs(res.truth["speed"][:, 25, 0])  # 50 ms after the first command
    assert speed[0] < 0.7 * speed[1]
    assert res.meta[0]["rig"] == {"Jr": 3.3e-5} and "rig" not in res.meta[1]
    with pytest.raises(ParameterError, match="unknown hardware parameter"):
        Scenario(rig={"Jx": 1.0})


@pytest.mark.parametrize(
    "half",
    [(10.0, 12.5), (0.7, 3e-3), (-2.0, 1.0), (0.0, 1.0), (1e-300, 1.0), (np.inf, 1.0), (np.nan, 1.0)],
)
def test_square_reference_parity_is_the_remainder_formula(half):
    """The square reference's integer parity gives the bits ``floor(t / half) % 2 == 0`` gives, and falls
    back to that formula where floor(t / half) is not a whole number held in int64 (0, tiny, inf, NaN)."""
    from aero2sim.scenarios import reference_signal

    sc = Scenario(duration=60.0, pitch_half=half[0], yaw_half=half[1])
    t = np.arange(30_000) / 500.0
    with np.errstate(all="ignore"):  # a zero or NaN half divides by zero, as it always did
        want = np.array([sc.pitch_amp, sc.yaw_amp]) * np.where(np.floor(t[:, None] / np.array(half)) % 2 == 0, 1, -1.0)
        got = reference_signal(sc, t, np.random.default_rng(0))
    assert got.tobytes() == want.tobytes()


def test_worker_memory_settings_take_on_glibc():
    """The workers' malloc settings (aero2sim.workers.keep_freed_memory) are taken by glibc, in a fresh
    process (they are process-wide); elsewhere the call says it changed nothing."""
    import platform
    import subprocess
    import sys

    code = "from aero2sim.workers import keep_freed_memory; print(keep_freed_memory())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == str(platform.libc_ver()[0] == "glibc")
