"""Calibration on the real Aero 2 logs in ../shared/real (another lab's rig; skipped if absent).

Protocol: fit on the first half of NO_WEIGHTS_4V, every figure on its held-out
second half (see docs/calibration.md for the numbers and their limits).
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # one calibration of a real log (about a minute)


@pytest.fixture(scope="module")
def rig(real_log):
    from pipeline.calibration import RigCalibrator
    from pipeline.logs import read_run

    run = read_run(real_log("NO_WEIGHTS_4V.mat"), mapping="quanser-open-loop-11")
    return RigCalibrator(holdout=0.5).fit([run], ["NO_WEIGHTS_4V"]), run


@pytest.fixture(scope="module")
def cal(rig):
    return rig[0].calibration_


def test_conventions_and_unreliable_channels(cal):
    lg = cal.logs[0]
    assert lg.signs[0] == -1  # their pitch goes negative with positive voltage0
    assert any("voltage1 taken as 0" in n for n in lg.notes)  # m1_voltage reads 16 V, motor 1 never turns
    assert lg.segment.V[:, 1].max() == 0.0
    kept = cal.result.kept_prior
    for n in ("Kyy", "Kyp", "Dy", "coulomb_yaw", "presliding_yaw"):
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
    # the long-window stage trades a few points of 1 s fit (36.8 % with short windows only) for the
    # frequency and the free run; it must not give up more than that
    assert c["1s"]["pitch"] >= 31.0
    assert c["0.5s"]["pitch"] > paper["0.5s"]["pitch"]
    assert c["free_run"]["pitch"] > paper["free_run"]["pitch"] + 100.0
    assert c["one_step"]["pitch"] > 95.0


def test_steady_pitch_within_5_percent(cal):
    ol = cal.open_loop["NO_WEIGHTS_4V"]
    assert abs(ol["error"]["steady_pitch"]) < 0.05
    assert abs(ol["error"]["steady_pitch_free_run"]) < 0.05


def test_presliding_stiffness_searched_and_reported(cal):
    """The pre-sliding stiffness is searched (grid + short fits, then the joint fit) and, where the data
    do not determine it, kept at the prior 0 with the reason."""
    res = cal.result
    assert any(n.startswith("presliding_pitch: started from") for n in res.notes)
    if "presliding_pitch" in res.fitted:
        f = res.fitted["presliding_pitch"]
        assert 0.0 < f["value"] <= 0.2 and f["rel_stderr"] <= 1.0
    else:
        assert (
            "poorly determined" in res.kept_prior["presliding_pitch"]
            or "stiff end" in res.kept_prior["presliding_pitch"]
        )
        assert cal.params.presliding_pitch == 0.0


def _free_run_frequency(cal, seg):
    """Same estimator on the calibrated model's free run over ``seg`` (from its first measured state)."""
    from aero2sim.identification import HardwareModel, measured_natural_frequency

    lg = cal.logs[0]
    m = HardwareModel(cal.params, cal.result.offset(lg.name), 2, onset=cal.result.onsets.get(lg.name))
    y = m.windows(seg, np.array([0]), seg.n - 1)[0][:, 0]
    return measured_natural_frequency(y, seg.dt)["omega_d"]


def test_natural_frequency_held_out(cal):
    """Model vs measured frequency, like with like: the estimator applied to the model's free run.

    Training half (from the first peak, amplitude 0.23 -> 0.04 rad) and held-out half (0.035 -> 0.002
    rad): the measured frequency rises with decreasing amplitude (pre-sliding friction), which the
    long-window stage identifies (short windows alone gave -13 %).
    """
    from aero2sim.identification import measured_natural_frequency

    ol = cal.open_loop["NO_WEIGHTS_4V"]
    lg = cal.logs[0]
    k, _ = cal.splits[lg.name]
    train = lg.segment.slice(int(3.0 / lg.segment.dt), k)
    meas_train = measured_natural_frequency(train.q[:, 0], train.dt)["omega_d"]
    assert abs(_free_run_frequency(cal, train) / meas_train - 1) < 0.05
    # the open-loop check compares the free run's frequency (not a linearisation)
    assert ol["error"]["omega_d"] == pytest.approx(ol["model_free_run"]["omega_d"] / ol["measured"]["omega_d"] - 1)
    err = ol["error"]["omega_d"]
    assert abs(err) < 0.05, f"held-out natural frequency off by {100 * err:+.1f} %"
    assert abs(ol["error"]["steady_pitch_free_run"]) < 0.05


def test_long_window_stage_ran_and_improved_its_own_fit(cal):
    st = cal.result.stages
    assert st[0]["horizon_s"] == 1.0
    assert 5.0 < st[1]["horizon_s"] < 7.0  # "auto": one period of the oscillation (about 6 s)
    assert st[1]["fit_after"]["pitch"] > st[1]["fit_before"]["pitch"]
    assert "s windows at 100 Hz" in cal.result.fitted["presliding_pitch"]["method"]
    assert "method" not in cal.result.fitted["km"]  # the motor constants stay with the short windows


def test_score_on_a_training_log_uses_its_held_out_part_only(rig, cal):
    """RigCalibrator.score is ``calibrate --validate`` with this calibration's metadata: the training log
    is scored on its held-out half, with its own pitch offset, and agrees with the calibration's figures."""
    calibrator, run = rig
    out = calibrator.score(run, name="NO_WEIGHTS_4V", score_step=2.0)  # sparse starts: the free run is compared
    assert out["scored"].startswith("held-out part only")
    assert out["pitch_offset"] == cal.result.offset("NO_WEIGHTS_4V")
    assert out["fit_free_run"] == cal.scores["calibrated"].fits["free_run"]
