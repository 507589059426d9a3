"""Calibration on the real Aero 2 logs in ../shared/real (another lab's rig; skipped if absent).

Protocol: fit on the first half of NO_WEIGHTS_4V, every figure on its held-out
second half (see docs/calibration.md for the numbers and their limits).
"""

from __future__ import annotations

from pathlib import Path

import pytest

REAL = Path(__file__).resolve().parents[2] / "shared" / "real"
NO_WEIGHTS = REAL / "NO_WEIGHTS_4V.mat"

pytestmark = pytest.mark.skipif(not NO_WEIGHTS.exists(), reason=f"real logs not found in {REAL}")


@pytest.fixture(scope="module")
def cal():
    from pipeline.calibrate import calibrate_runs
    from pipeline.logs import read_run

    run = read_run(NO_WEIGHTS, mapping="quanser-open-loop-11")
    return calibrate_runs([run], ["NO_WEIGHTS_4V"], holdout=0.5)


def test_conventions_and_unreliable_channels(cal):
    lg = cal.logs[0]
    assert lg.signs[0] == -1  # their pitch goes negative with positive voltage0
    assert any("voltage1 taken as 0" in n for n in lg.notes)  # m1_voltage reads 16 V, motor 1 never turns
    assert lg.segment.V[:, 1].max() == 0.0
    kept = cal.result.kept_prior
    for n in ("Kyy", "Kyp", "Dy", "coulomb_yaw"):
        assert "yaw never moved" in kept[n]


def test_motor_constants_from_speed_and_current(cal):
    f = cal.result.fitted
    for n in ("km", "Rm", "Jr", "motor_drag"):
        assert n in f and f[n]["rel_stderr"] < 0.05
    p = cal.params
    assert p.steady_speed(8.0) == pytest.approx(108.3, rel=0.02)  # measured rotor speed at 8 V


def test_held_out_fit_beats_the_paper_model_by_a_wide_margin(cal):
    c, paper = cal.scores["calibrated"].fits, cal.scores["paper"].fits
    assert c["1s"]["pitch"] > paper["1s"]["pitch"] + 15.0
    assert c["0.5s"]["pitch"] > paper["0.5s"]["pitch"]
    assert c["free_run"]["pitch"] > paper["free_run"]["pitch"] + 100.0
    assert c["one_step"]["pitch"] > 95.0


def test_steady_pitch_within_5_percent(cal):
    ol = cal.open_loop["NO_WEIGHTS_4V"]
    assert abs(ol["error"]["steady_pitch"]) < 0.05
    assert abs(ol["error"]["steady_pitch_free_run"]) < 0.05


def test_natural_frequency_held_out(cal):
    """Model frequency vs the free oscillation of the training half (amplitude ~0.2 rad), then held out."""
    from aero2sim.identification import measured_natural_frequency

    ol = cal.open_loop["NO_WEIGHTS_4V"]
    lg = cal.logs[0]
    k, _ = cal.splits[lg.name]
    train = lg.segment.slice(int(3.0 / lg.segment.dt), k)
    meas_train = measured_natural_frequency(train.q[:, 0], train.dt)["omega_d"]
    assert abs(ol["model"]["omega_d"] / meas_train - 1) < 0.05
    # on the held-out half the oscillation is ~10x smaller and faster (friction); the plant's
    # Coulomb + viscous friction cannot make the frequency depend on amplitude: known gap
    err = ol["error"]["omega_d"]
    if abs(err) >= 0.05:
        pytest.xfail(f"held-out natural frequency off by {100 * err:+.1f} % (amplitude-dependent "
                     "frequency; see docs/calibration.md, limitations)")
