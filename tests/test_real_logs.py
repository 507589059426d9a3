"""The published Aero 2 logs in ../shared/real ingest with the preset and give plausible physics.

Skipped when the files are absent (they are not part of the repository).
"""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.logs import read_run


@pytest.fixture(scope="module")
def runs(real_logs):
    return {
        name: read_run(real_logs / f"{name}.mat") for name in ("NO_WEIGHTS_4V", "WEIGHT_11_74_4V", "SATURATION_ANGLE")
    }


def test_preset_autodetected_and_signals(runs):
    for name, run in runs.items():
        assert run.meta.extra["mapping"]["origin"] == "preset quanser-open-loop-11", name
        assert run.meta.sample_rate == 500.0
        assert set(run.signals) >= {
            "pitch",
            "yaw",
            "pitch_rate",
            "yaw_rate",
            "voltage0",
            "voltage1",
            "speed0",
            "current0",
            "accel_x",
            "accel_z",
        }
        assert any("m1_voltage" in w and "unreliable" in w for w in run.warnings)
        assert any("pitch_rate was not logged" in w for w in run.warnings)
        assert any("motor 1 does not respond" in w for w in run.warnings)


def test_no_weights_4v_settles_near_minus_057_rad(runs):
    run = runs["NO_WEIGHTS_4V"]
    assert run.duration == pytest.approx(88.8, abs=0.05)
    pitch = run.data["pitch"].to_numpy()
    assert np.mean(pitch[-500:]) == pytest.approx(-0.57, abs=0.02)
    assert np.median(run.data["speed0"].to_numpy()[-2500:]) == pytest.approx(108.0, abs=2.0)
    assert np.median(run.data["voltage0"]) == 8.0  # as logged, although the name says 4 V
    # lightly damped open-loop oscillation, period near 6 s: zero crossings about the final value
    t, x = run.t, pitch - np.mean(pitch[-500:])
    sel = (t > 5) & (t < 60)
    crossings = t[sel][:-1][np.diff(np.sign(x[sel])) != 0]
    period = 2 * np.median(np.diff(crossings))
    assert 4.5 < period < 7.5
    # the derived rate integrates back to the angle
    rate = run.data["pitch_rate"].to_numpy()
    integral = np.concatenate([[0], np.cumsum((rate[1:] + rate[:-1]) / 2 * np.diff(t))])
    assert np.max(np.abs(integral + pitch[0] - pitch)) < 0.01


def test_weight_and_saturation_logs(runs):
    w = runs["WEIGHT_11_74_4V"]
    assert np.mean(w.data["pitch"].to_numpy()[-500:]) == pytest.approx(-1.8, abs=0.1)
    assert np.median(w.data["speed0"].to_numpy()[-2500:]) == pytest.approx(57.0, abs=2.0)
    s = runs["SATURATION_ANGLE"]
    assert s.duration == pytest.approx(5.0, abs=0.01)
    assert np.median(s.data["voltage0"]) == 24.0
    assert s.data["pitch"].to_numpy()[-1] == pytest.approx(-1.72, abs=0.03)  # the mechanical stop


@pytest.mark.slow
def test_ingest_cli_on_real_log(tmp_path, capsys, real_log):
    out = tmp_path / "nw.mcap"
    assert main(["ingest", str(real_log("NO_WEIGHTS_4V.mat")), "--out", str(out), "--labels", "blades=0,0"]) == 0
    assert "m1_voltage" in capsys.readouterr().err
    back = read_run(out)
    src = read_run(real_log("NO_WEIGHTS_4V.mat"))
    np.testing.assert_array_equal(back.data["pitch"].to_numpy(), src.data["pitch"].to_numpy())
    np.testing.assert_array_equal(back.t, src.t)
    assert back.meta.source == "mat"
