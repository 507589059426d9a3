"""What a parameter file is scored on (:func:`pipeline.calibration.validate.scoring_segment`), shared by
``aero2 calibrate --validate`` and the report's rig section: held-out part, signs, offset, switch-on."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from _calibration_data import TRUE, pd_log

from aero2sim.params import HardwareParams
from pipeline.calibration import CalibrationError, scoring_segment
from pipeline.run import Run, RunMeta

DT = 0.002


def _run(pitch, yaw, v0, v1, name="rig-a"):
    t = np.arange(pitch.size) * DT
    df = pd.DataFrame({"pitch": pitch, "yaw": yaw, "voltage0": v0, "voltage1": v1}, index=pd.Index(t, name="time"))
    return Run(df, RunMeta(sample_rate=1 / DT, source="simulation", extra={"file": f"/logs/{name}.csv"}))


@pytest.fixture(scope="module")
def pd_run():
    """A 4 s closed-loop PD log of the simulated rig, pitch sign flipped (signs -1, 1)."""
    t, Y, U, _ = pd_log(HardwareParams().replace(**TRUE), duration=4.0, seed=3)
    return _run(-Y[:, 0], Y[:, 1], U[:, 0], U[:, 1])


def _step_run(duration=3.0, on=0.8):
    """A constant-voltage log (the switch-on was not logged): the pitch rises from ``on`` [s]."""
    t = np.arange(int(duration / DT)) * DT
    pitch = np.where(t > on, 0.4 * (1 - np.exp(-(t - on) / 0.3)), 0.0)
    return _run(pitch, np.zeros_like(t), np.full_like(t, 8.0), np.zeros_like(t), name="step")


def _src(name="rig-a", **kw):
    return {"name": name, "signs": [-1, 1], "pitch_offset": 0.01, "train_samples": 500, **kw}


def test_no_calibration_scores_the_whole_log_with_detected_signs(pd_run):
    sc = scoring_segment(pd_run)
    assert sc.log.name == "rig-a" and not sc.trained_on and not sc.held_out
    assert sc.segment is sc.log.segment and sc.segment.n == pd_run.t.size
    assert sc.pitch_offset == 0.0 and sc.onset is None
    assert tuple(sc.log.signs) == (-1, 1)  # detected from the data


def test_a_calibration_log_is_cut_to_its_held_out_part_with_its_own_settings(pd_run):
    # the calibration's logs disagree on the signs: this log's recorded ones are used, not "auto"
    meta = {"source_logs": [_src(signs=[1, 1]), _src("rig-b", signs=[-1, 1], pitch_offset=0.05)]}
    sc = scoring_segment(pd_run, meta)
    assert sc.trained_on and sc.held_out
    assert sc.segment.n == pd_run.t.size - 500 and sc.segment.t0 == pytest.approx(500 * DT)
    assert tuple(sc.log.signs) == (1, 1) and sc.pitch_offset == pytest.approx(0.01)
    assert any("held-out part only" in n for n in sc.notes)


def test_another_log_takes_the_calibrations_agreed_signs_and_median_offset(pd_run):
    meta = {"source_logs": [_src("x", pitch_offset=0.02), _src("y", pitch_offset=0.04), _src("z", pitch_offset=0.1)]}
    sc = scoring_segment(pd_run, meta)
    assert not sc.trained_on and not sc.held_out and sc.segment.n == pd_run.t.size
    assert tuple(sc.log.signs) == (-1, 1) and sc.pitch_offset == pytest.approx(0.04)
    assert scoring_segment(pd_run, meta, pitch_offset=0.3, signs=(1, 1)).pitch_offset == 0.3


def test_a_calibration_log_without_a_held_out_part_is_refused_or_drawn_whole(pd_run):
    n = pd_run.t.size
    meta = {"source_logs": [_src(train_samples=n - int(1.4 / DT))]}  # 1.4 s left: under the 1.5 s needed
    with pytest.raises(CalibrationError, match="no held-out part to score"):
        scoring_segment(pd_run, meta)
    sc = scoring_segment(pd_run, meta, whole_if_no_holdout=True)
    assert sc.trained_on and not sc.held_out and sc.segment.n == n
    assert "the fit saw it" in sc.part


def test_under_1_2_s_to_score_is_refused(pd_run):
    short = Run(pd_run.data.iloc[: int(1.1 / DT)], pd_run.meta)
    with pytest.raises(CalibrationError, match=r"at least 1.2 s needed"):
        scoring_segment(short)
    with pytest.raises(CalibrationError, match=r"at least 1.2 s needed"):
        scoring_segment(short, {"source_logs": [_src(train_samples=10)]}, whole_if_no_holdout=True)


def test_a_constant_voltage_log_gets_its_recorded_or_a_guessed_switch_on():
    run = _step_run()
    guessed = scoring_segment(run)
    assert guessed.log.constant_voltage
    assert 0.3 < guessed.onset < 0.8  # 0.3 s before the pitch moves 3 counts
    recorded = scoring_segment(run, {"source_logs": [_src("step", signs=[1, 1], onset=0.77, train_samples=200)]})
    assert recorded.onset == pytest.approx(0.77) and recorded.held_out
    assert recorded.segment.n == run.t.size - 200
