"""``aero2 diagnose`` (and the estimator options of ``aero2 simulate``) through ``pipeline.cli.main``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aero2sim.control import LQRController
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
from pipeline.cli import main
from pipeline.logs import read_run, write_run
from pipeline.run import Run, runs_from_simulation


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.fixture(scope="module")
def fault_log(tmp_path_factory):
    """Hardware plant, +-10 % variation, gamma1 = 0.6 abrupt at 12 s, written by ``aero2 simulate``."""
    out = tmp_path_factory.mktemp("diag") / "fault.mcap"
    assert (
        main(
            [
                "-q",
                "simulate",
                "--out",
                str(out),
                "--duration",
                "30",
                "--seed",
                "5",
                "--variation",
                "0.1",
                "--gamma",
                "0,0.6",
                "--onset",
                "12",
            ]
        )
        == 0
    )
    return out


def test_diagnose_json_finds_the_faulty_motor(fault_log, capsys):
    capsys.readouterr()
    assert main(["diagnose", str(fault_log), "--json"]) == 0
    out = _json(capsys)
    m0, m1 = out["motor0"], out["motor1"]
    assert set(m0) >= {"gamma", "detected", "detection_time"}
    assert m1["detected"] is True and 12.0 <= m1["detection_time"] <= 15.0
    assert abs(m1["gamma"] - 0.6) <= 0.05
    # the healthy motor: no alarm; a transient cross-talk while gamma1 converges stays below the allowance
    assert m0["detected"] is False and m0["detection_time"] is None and m0["gamma"] < 0.05
    assert m0["gamma_max"] < 0.25
    # the healthy window is chosen from the log (a third to a half of it until both rotors worked): before the fault
    assert out["model"] == "hardware" and out["baseline"][0] == 0.0 and 10.0 <= out["baseline"][1] <= 12.0
    assert out["verdict"] == "fault" and out["faulty"] is True and "motor1" in out["reason"]


@pytest.mark.slow
def test_diagnose_text_and_write(fault_log, tmp_path, capsys):
    capsys.readouterr()
    copy = tmp_path / "diagnosed.mcap"
    assert main(["diagnose", str(fault_log), "--write", str(copy)]) == 0
    text = capsys.readouterr().out
    assert "motor1: gamma 0.6" in text and "DETECTED at 1" in text and "motor0" in text
    run = read_run(copy)
    assert run.has("gamma0", "gamma1", "detected")
    assert set(np.unique(run.data["detected"])) <= {0.0, 1.0}
    late = run.t >= 15.0
    assert abs(np.median(run.data["gamma1"].to_numpy()[late]) - 0.6) < 0.05
    assert run.data["detected"].to_numpy()[late].mean() > 0.9
    original = read_run(fault_log)
    assert np.array_equal(run.data["pitch"].to_numpy(), original.data["pitch"].to_numpy())
    assert run.labels == original.labels


class _PD(LQRController):
    """Quanser's 2-DOF PD example: independent pitch / yaw PD on the measured states, saturated at 24 V."""

    def __init__(self, kp=(150.0, 100.0), kd=(30.0, 30.0)):
        super().__init__("lqr")
        self.kp, self.kd = np.asarray(kp), np.asarray(kd)

    def step(self, r, y):
        return np.clip(self.kp * (r - y[:, :2]) - self.kd * y[:, 2:], -self.v_max, self.v_max)


@pytest.mark.slow
def test_healthy_saturating_pd_log_with_state_and_voltages_only_is_not_flagged(tmp_path, capsys):
    res = simulate(
        [Scenario(duration=60.0, seed=s, variation=0.1, name="pd") for s in (0, 1)], model="hardware", controller=_PD()
    )
    for r in runs_from_simulation(res):
        sat = (np.abs(r.array(["voltage0", "voltage1"])) >= 24.0 - 1e-9).mean(0)
        assert np.all(sat > 0.1)  # +-24 V for a good part of every step
        keep = ["pitch", "yaw", "pitch_rate", "yaw_rate", "voltage0", "voltage1"]
        path = write_run(
            Run(r.data[keep].copy(), r.meta.__class__(sample_rate=500.0, source="lab")),
            tmp_path / f"pd{r.meta.seed}.csv",
        )
        capsys.readouterr()
        assert main(["diagnose", str(path), "--json"]) == 0
        out = _json(capsys)
        assert out["faulty"] is False, out
        assert max(out["motor0"]["gamma_max"], out["motor1"]["gamma_max"]) < 0.1
        assert max(abs(g) for g in (out["motor0"]["gamma_model"], out["motor1"]["gamma_model"])) < 0.2


@pytest.mark.slow
@pytest.mark.parametrize("name", ["NO_WEIGHTS_4V.mat", "WEIGHT_11_74_4V.mat", "SATURATION_ANGLE.mat"])
def test_real_open_loop_logs_are_not_flagged(name, capsys, real_log):
    """Another lab's rig, open loop, only motor 0 driven (the voltage1 row is a constant 16 V)."""
    path = real_log(name)
    assert main(["diagnose", str(path), "--json"]) == 0
    out = _json(capsys)
    assert out["faulty"] is False and out["verdict"] == "healthy"
    assert out["motor1"]["driven"] is False and out["motor1"]["gamma"] == 0.0  # no estimate: a warning says so
    assert out["motor0"]["driven"] is True and not out["motor0"]["detected"]
    assert any("not driven" in w for w in out["warnings"])


@pytest.mark.parametrize(
    "name, content, msg",
    [
        ("missing.mcap", None, "no such file"),
        ("empty.mcap", b"", "empty"),
        ("junk.mcap", b"\x89MCAP0\r\n" + bytes(range(256)) * 4, ""),
        ("nostate.csv", b"time,voltage0,voltage1\n0,1,2\n0.002,1,2\n", "pitch"),
    ],
)
def test_diagnose_bad_log_exits_2_with_one_line(tmp_path, capsys, name, content, msg):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    assert main(["diagnose", str(path)]) == 2
    line = _one_error_line(capsys)
    assert line.startswith("aero2 diagnose: error:") and msg in line


def test_diagnose_nan_signals_and_bad_options_exit_2(fault_log, tmp_path, capsys):
    run = read_run(fault_log)
    run.data.iloc[100:110, run.data.columns.get_loc("pitch")] = np.nan
    bad = write_run(run, tmp_path / "nan.csv")
    assert main(["diagnose", str(bad)]) == 2
    assert "NaN" in _one_error_line(capsys)
    assert main(["diagnose", str(fault_log), "--write", str(tmp_path / "x.txt")]) == 2
    assert "--write" in _one_error_line(capsys)
    assert main(["diagnose", str(fault_log), "--baseline", "5,1"]) == 2
    assert "T0 < T1" in capsys.readouterr().err
    assert main(["diagnose", str(fault_log), "--params", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml" in _one_error_line(capsys)


def test_diagnose_without_baseline_and_with_the_true_model(fault_log, capsys):
    capsys.readouterr()
    assert main(["diagnose", str(fault_log), "--json", "--baseline", "none"]) == 0
    out = _json(capsys)
    assert out["baseline"] is None and out["motor1"]["detected"] is True
    assert main(["diagnose", str(fault_log), "--json", "--model", "paper"]) == 0
    assert _json(capsys)["model"] == "paper"


@pytest.mark.slow
def test_simulate_fig7_writes_two_runs_and_the_figure(tmp_path, capsys):
    d = tmp_path / "fig7"
    assert main(["simulate", "--scenario", "fig7", "--out", str(d), "--duration", "20", "--json"]) == 0
    summary = _json(capsys)
    assert sorted(p.name for p in d.iterdir()) == ["fig7-accommodation.mcap", "fig7-no-accommodation.mcap", "fig7.png"]
    assert summary["model"] == "paper" and summary["controller"] == "lqr_ff"
    assert (d / "fig7.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for item in summary["runs"]:
        assert np.allclose(item["gamma_hat"], 0.7, atol=0.03)
        assert 10.0 <= item["detection_time"] <= 10.5
    on, off = read_run(d / "fig7-accommodation.mcap"), read_run(d / "fig7-no-accommodation.mcap")
    assert on.meta.extra["accommodation"] is True and off.meta.extra["accommodation"] is False
    assert on.labels.gamma == (0.7, 0.7) and on.has("gamma0", "gamma1", "detected")
    late = on.t >= 15.0
    err_on = np.abs(on.array(["pitch"])[late, 0] - on.array(["pitch_ref"])[late, 0]).mean()
    err_off = np.abs(off.array(["pitch"])[late, 0] - off.array(["pitch_ref"])[late, 0]).mean()
    assert err_on < err_off
    assert main(["diagnose", str(d / "fig7-no-accommodation.mcap"), "--json"]) == 0
    out = _json(capsys)
    assert out["baseline"] is None  # the paper model is exact: no baseline window
    assert all(10.0 <= out[m]["detection_time"] <= 10.5 for m in ("motor0", "motor1"))


@pytest.mark.slow
def test_simulate_estimate_on_the_hardware_model_logs_estimates_and_decision(tmp_path):
    out = tmp_path / "est.mcap"
    assert (
        main(
            [
                "-q",
                "simulate",
                "--out",
                str(out),
                "--duration",
                "14",
                "--estimate",
                "--gamma",
                "0.5,0",
                "--onset",
                "5",
                "--baseline",
                "0,5",
            ]
        )
        == 0
    )
    run = read_run(out)
    assert run.has("gamma0", "gamma1", "detected")
    late = run.t >= 8.0
    assert abs(np.median(run.data["gamma0"].to_numpy()[late]) - 0.5) < 0.05
    assert run.data["detected"].to_numpy()[run.t < 5.0].max() == 0.0
    assert run.data["detected"].to_numpy()[late].mean() > 0.9
