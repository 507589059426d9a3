"""Diagnosis that holds on real rigs (docs/estimator.md §14): the PD false alarm reproduced in
simulation and removed, faults still found under stiction, real healthy logs never a fault."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aero2sim.estimation import AugmentedKalmanFilter, FaultDetector, diagnose
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate
from pipeline.cli import main
from pipeline.diagnosis import diagnose_run
from pipeline.run import Run, RunMeta, runs_from_simulation
from pipeline.signals import COMMAND_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS

#: what a lab logs: state, references, voltages
LOGGED = [*STATE_SIGNALS, *REFERENCE_SIGNALS, *COMMAND_SIGNALS]
#: the real PD rig as far as the log shows it: a yaw held by friction against a few volts, slow rotors
STICKY = {"static_pitch": 0.0015, "static_yaw": 0.008, "coulomb_pitch": 0.001, "coulomb_yaw": 0.005, "Jr": 3.3e-5}


def _pd_runs(gamma=(0.0, 0.0), onset=0.0, seed=3, rig=STICKY, **fault):
    """Quanser's PD loop on a sticky rig, the PD log's square wave (+-20 deg / +-45 deg, 57.6 s)."""
    sc = Scenario(
        duration=57.6,
        pitch_amp=-np.deg2rad(20),
        yaw_amp=-np.deg2rad(45),
        variation=0.1,
        gamma=gamma,
        onset=onset,
        rig=rig,
        seed=seed,
        **fault,
    )
    (r,) = runs_from_simulation(simulate([sc], model="hardware", controller="pd"))
    return Run(r.data[LOGGED].copy(), RunMeta(sample_rate=r.meta.sample_rate, source="lab"))


@pytest.mark.slow
def test_a_known_breakaway_holds_a_stuck_axis_in_the_estimator():
    """A rig file's static friction (Karnopp's stick phase in the first stage): on a sticky rig under PD,
    with the rig's own constants, the held yaw's innovations stay near the encoder's resolution and the
    healthy estimate stays small; without the breakaway the model drifts through every hold."""
    import dataclasses

    from aero2sim.params import HardwareParams

    sc = Scenario(duration=30.0, pitch_amp=-np.deg2rad(20), yaw_amp=-np.deg2rad(45), rig=STICKY, seed=3)
    (r,) = runs_from_simulation(simulate([sc], model="hardware", controller="pd"))
    a = r.array(STATE_SIGNALS + COMMAND_SIGNALS)
    y, u = a[:, :4], a[:, 4:]
    p = dataclasses.replace(HardwareParams(), **STICKY)
    t = r.t - r.t[0]
    out = {}
    for name, kw in (("known", {}), ("none", {"breakaway": (0.0, 0.0)})):
        res = AugmentedKalmanFilter.for_model("hardware", p, dt=1.0 / r.meta.sample_rate, **kw).run(u, y)
        held = (res.axis_weight[:, 1] == 0) & (t > 1.0)
        out[name] = (np.sqrt(np.mean(res.innovation[held, 1] ** 2)), np.abs(res.gamma_raw[t > 1.0]).max())
    assert out["known"][0] < 0.5 * out["none"][0], out
    assert out["known"][1] < 0.1, out


@pytest.mark.slow
def test_a_weak_reverse_thrust_is_selected_from_the_healthy_window():
    """Motor 1's propeller at half thrust in reverse (the real PD rig calibrates to 0.52): the symmetric
    model wanders on it; the reference selects the ratio from the healthy window, the verdict is healthy
    and gamma-hat stays small; a symmetric rig keeps 1."""
    weak = _pd_runs(rig={**STICKY, "reverse_thrust1": 0.5})
    d = diagnose_run(weak)
    assert d.reference.reverse_thrust == (1.0, 0.5), d.reference
    assert d.verdict == "healthy", d.reason
    assert d.diagnosis.gamma_hat[0][d.diagnosis.settled].max() < 0.1
    assert any("reverse thrust" in w for w in d.warnings)
    assert diagnose_run(_pd_runs(seed=4)).reference.reverse_thrust == (1.0, 1.0)


@pytest.fixture(scope="module")
def healthy_pd():
    return _pd_runs()


@pytest.mark.slow
def test_the_pd_false_alarm_is_reproduced_without_the_gate_and_gone_with_it(healthy_pd):
    run = healthy_pd
    u = run.array(["voltage0", "voltage1"])
    y = run.array(LOGGED[:4])
    dt = 1.0 / run.meta.sample_rate
    # the estimator as it was: a healthy first 10 s, no stuck-axis gate, no friction terms
    old = AugmentedKalmanFilter.for_model("hardware", dt=dt, baseline=(0.0, 10.0), stick_gate=False, rig_terms=False)
    d_old = diagnose(u, y, run.t, estimator=old, detector=FaultDetector(dt=dt))
    assert d_old.detection.detected[0].any()  # the real log's false alarm, in simulation
    d = diagnose_run(run)
    assert d.verdict == "healthy", d.reason
    assert not d.diagnosis.detection.detected[0].any()
    assert d.diagnosis.gamma_hat[0].max() < d.reference.allowance[0] + 0.05


@pytest.mark.slow
def test_a_fault_under_stiction_is_found_on_the_right_motor():
    d = diagnose_run(_pd_runs(gamma=(0.0, 0.5), onset=35.0))
    assert d.verdict == "fault" and "motor1" in d.reason
    det = d.diagnosis.detection
    assert det.detected[0, 1] and not det.detected[0, 0]
    assert 35.0 < det.detection_time[0, 1] < 47.0  # a fault that starts in a hold waits for motion
    assert abs(d.diagnosis.gamma_hat[0, -1, 1] - 0.5) < 0.1


@pytest.mark.slow
def test_the_verdict_is_unreliable_where_the_healthy_window_is_not_steady():
    """Motor1 losing half its thrust every other 3 s from the start: no stretch of the log is a
    steady healthy rig, the cross-validated spread says so, and nothing is judged."""
    from aero2sim.estimation.reference import fit_reference

    run = _pd_runs(gamma=(0.0, 0.5), onset=0.0, profile="intermittent", period=6.0, duty=0.5)
    # under the symmetric propellers of the model (no reverse-thrust selection)
    y, u, dt = run.array(STATE_SIGNALS)[:, :4], run.array(COMMAND_SIGNALS), 1.0 / run.meta.sample_rate
    ref = fit_reference(u, y, dt, reverse_grid=(1.0,))
    assert ref.spread[1] > 0.5 and ref.reverse_thrust == (1.0, 1.0)
    d = diagnose_run(run, reference=ref)
    assert d.verdict == "unreliable", (d.verdict, d.reason, d.reference.spread)
    assert "motor1" in d.reason and "calibrate" in d.reason
    # the limit, stated: with no healthy stretch in the log, a weaker reverse thrust can explain part of
    # the wandering; the default reference then selects one and says so (docs/estimator.md section 14)
    auto = diagnose_run(run)
    if auto.reference.reverse_thrust != (1.0, 1.0):
        assert any("reverse thrust" in w for w in auto.warnings)


@pytest.mark.slow
def test_real_healthy_logs_are_never_a_fault(real_logs, capsys):
    """Every real log here is healthy: no verdict 'fault', no motor detected, whatever the rig."""
    logs = sorted(real_logs.glob("*.mat"))
    assert logs
    for path in logs:
        capsys.readouterr()
        assert main(["diagnose", str(path), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["verdict"] in ("healthy", "unreliable"), (path.name, out["reason"])
        assert out["faulty"] is False and not out["motor0"]["detected"] and not out["motor1"]["detected"]
        assert out["reason"]


@pytest.mark.slow
@pytest.mark.parametrize("cut", [(0.0, 57.7), (0.0, 28.8)])
def test_the_real_pd_log_and_its_first_half_are_healthy(real_log, cut):
    """Issue 11's bar on Quanser's healthy PD log: verdict healthy, gamma-hat < 0.1 on both motors (the
    whole log and its first half; the other cuts are held to 'never a fault' below)."""
    from pipeline.logs import read_run

    r = read_run(real_log("DataPDControlRef.mat"))
    t = r.t - r.t[0]
    part = r.data[(t >= cut[0]) & (t < cut[1])]
    part.index = part.index - part.index[0]
    d = diagnose_run(Run(part, r.meta, r.labels))
    assert d.verdict == "healthy", d.reason
    assert d.diagnosis.gamma_hat[0][d.diagnosis.settled].max() < 0.1


@pytest.mark.slow
@pytest.mark.parametrize("cut", [(0.0, 28.8), (28.8, 57.7), (0.0, 20.0), (20.0, 40.0), (37.6, 57.7)])
def test_cuts_of_the_real_pd_log_are_never_a_fault(real_log, cut):
    """Quanser's healthy PD log, each half and 20 s windows, each diagnosed as a log of its own."""
    from pipeline.logs import read_run

    r = read_run(real_log("DataPDControlRef.mat"))
    t = r.t - r.t[0]
    part = r.data[(t >= cut[0]) & (t < cut[1])]
    part.index = part.index - part.index[0]
    d = diagnose_run(Run(part, r.meta, r.labels))
    assert d.verdict in ("healthy", "unreliable"), d.reason
    assert not d.diagnosis.detection.detected[0].any()
