"""``aero2 train`` and ``aero2 predict`` through ``pipeline.cli.main``: logs in, a model file, answers out."""

from __future__ import annotations

import json
import pickle

import pytest
from _classify_data import TINY, synthetic_table

from pipeline.classify import load_model, save_model, train_model
from pipeline.classify.fingerprint import fingerprint_matches
from pipeline.classify.modelfile import default_model_path
from pipeline.cli import main

PREDICT_KEYS = {"location", "kind", "severity", "probabilities", "missing_signals", "windows", "model", "verdict"}


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.fixture(scope="module")
def small_model(tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "m.skops"
    return save_model(train_model(synthetic_table(40), sets=("motor",), settings=TINY, fingerprint=False), path)


@pytest.fixture(scope="module")
def sim_logs(tmp_path_factory):
    """Four designed training runs of 20 s, written as MCAP by ``aero2 simulate``."""
    out = tmp_path_factory.mktemp("logs")
    args = ["-q", "simulate", "--scenario", "train", "--runs", "4", "--duration", "20", "--seed", "3", "--out"]
    assert main([*args, str(out)]) == 0
    return sorted(out.glob("*.mcap"))


def test_predict_refuses_bad_input_with_one_line(small_model, tmp_path, capsys):
    text = tmp_path / "notes.mcap"
    text.write_text("not a log")
    assert main(["predict", str(text), "--model", str(small_model)]) == 2
    assert "notes.mcap" in _one_error_line(capsys)
    pk = tmp_path / "model.skops"
    pk.write_bytes(pickle.dumps({"a": 1}))
    assert main(["predict", str(text), "--model", str(pk)]) == 2
    assert "never unpickles" in _one_error_line(capsys)
    assert main(["train", str(text), "--out", str(tmp_path / "m.pkl")]) == 2
    assert ".skops" in _one_error_line(capsys)
    assert not (tmp_path / "m.pkl").exists()


def test_predict_scores_a_labelled_table(small_model, tmp_path, capsys):
    from pipeline.features import write_table

    table = tmp_path / "held.parquet"
    write_table(synthetic_table(12, seed=5), table, "--table")
    metrics = tmp_path / "metrics.json"
    assert main(["predict", str(table), "--model", str(small_model), "--metrics", str(metrics)]) == 0
    doc = json.loads(metrics.read_text())
    assert doc["n_test"] == 12 and doc["location"]["labels"][0] == "none"
    assert "location" in capsys.readouterr().out
    # the false-alarm check: extra healthy runs counted into "healthy", never into the accuracies
    healthy = tmp_path / "healthy.parquet"
    extra = synthetic_table(24, seed=6)
    write_table(extra[extra["label_location"] == "none"], healthy, "--table")
    both = tmp_path / "both.json"
    assert (
        main(["predict", str(table), "--healthy", str(healthy), "--model", str(small_model), "--metrics", str(both)])
        == 0
    )
    doc2 = json.loads(both.read_text())
    assert doc2["healthy"]["runs"] == doc["healthy"]["runs"] + 6
    assert doc2["location"] == doc["location"]
    capsys.readouterr()
    # --healthy with logs, or a faulty table as --healthy: one line, exit 2, no metrics written
    assert (
        main(
            [
                "predict",
                str(table),
                "--healthy",
                str(table),
                "--model",
                str(small_model),
                "--metrics",
                str(tmp_path / "x.json"),
            ]
        )
        == 2
    )
    assert "faulty runs" in _one_error_line(capsys)
    assert not (tmp_path / "x.json").exists()


@pytest.mark.slow
def test_train_from_logs_then_predict_json(sim_logs, tmp_path, capsys):
    model = tmp_path / "logs.skops"
    assert main(["train", *map(str, sim_logs), "--out", str(model), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["runs"] == 4
    assert main(["predict", str(sim_logs[0]), "--model", str(model), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out.splitlines()[0])
    assert PREDICT_KEYS <= set(doc)
    assert set(doc["severity"] or {"motor0": 0, "motor1": 0}) == {"motor0", "motor1"}
    assert doc["missing_signals"] == [] and len(doc["windows"]) == 2
    # a plain Quanser log (state and command only): judged by the state set, the rest listed as missing
    from pipeline.classify import predict_runs
    from pipeline.logs import read_run
    from pipeline.signals import COMMAND_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS

    run = read_run(sim_logs[0])
    keep = [c for c in run.data.columns if c in (*STATE_SIGNALS, *COMMAND_SIGNALS, *REFERENCE_SIGNALS)]
    run.data = run.data[keep]
    (plain,) = predict_runs([run], ["plain"], load_model(model))
    assert plain.verdict.signal_set == "state" and {"speed0", "angle1", "accel_z"} <= set(plain.missing_signals)
    # labels from a CSV instead of the logs' metadata; a log the CSV lacks is refused
    csv = tmp_path / "labels.csv"
    csv.write_text("log,blades0,blades1,gamma0\n" + "".join(f"{p.stem},0,0,0\n" for p in sim_logs[:3]))
    assert main(["train", *map(str, sim_logs), "--labels", str(csv), "--out", str(tmp_path / "c.skops")]) == 2
    assert sim_logs[3].name in _one_error_line(capsys)


@pytest.mark.slow
def test_shipped_model_is_current_and_predicts_out_of_the_box(sim_logs, capsys):
    path = default_model_path()
    assert path.is_file(), "no shipped model: run `dvc repro train` and copy models/diagnosis.skops there"
    model = load_model()
    assert fingerprint_matches(model.info.get("fingerprint")), (
        f"the shipped model was built by other feature code: `dvc repro train && cp models/diagnosis.skops {path}`"
    )
    assert path.stat().st_size < 8e6
    assert main(["predict", str(sim_logs[1]), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["model"]["file"] == str(path)


@pytest.mark.slow
def test_real_healthy_logs_are_never_called_a_motor_fault(real_logs, capsys):
    logs = sorted(real_logs.glob("*.mat"))
    assert main(["predict", *map(str, logs), "--json"]) == 0
    docs = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(docs) == len(logs)
    for d in docs:
        assert d["location"] in ("none", "unknown"), (d["log"], d["location"], d["probabilities"]["location"])


def test_state_only_fault_on_an_uncalibrated_rig_the_estimator_finds_healthy_is_not_named(sim_logs, monkeypatch):
    """The rule of predict_runs: with state and command alone, a classifier's motor fault that the estimator (against
    the log's own healthy stretch) does not confirm is unknown unless the rig is calibrated (--params)."""
    from pipeline.classify import predict as pred
    from pipeline.classify.model import DiagnosisModel, Verdict
    from pipeline.logs import read_run
    from pipeline.signals import COMMAND_SIGNALS, REFERENCE_SIGNALS, STATE_SIGNALS

    model = train_model(synthetic_table(40), sets=("state",), settings=TINY, fingerprint=False)
    run = read_run(sim_logs[0])
    run.data = run.data[[c for c in run.data.columns if c in (*STATE_SIGNALS, *COMMAND_SIGNALS, *REFERENCE_SIGNALS)]]
    probs = {"location": {"none": 0.05, "motor0": 0.0, "motor1": 0.95, "both": 0.0}, "kind": {}}

    def motor1(self, table, name):
        return [Verdict("motor1", "actuator", None, probs, "state") for _ in range(len(table))]

    monkeypatch.setattr(DiagnosisModel, "predict_frame", motor1)
    monkeypatch.setattr(pred, "_estimator_verdict", lambda *a: {"verdict": "healthy", "reason": ""})
    (p,) = pred.predict_runs([run], ["plain"], model)
    assert p.verdict.location == "unknown" and p.verdict.novelty == pred.NOMINAL_ONLY
    assert p.verdict.guess == {"location": "motor1", "kind": "actuator"}
    assert all(w.location == "unknown" for _, _, w in p.windows)
    assert "calibrate the rig" in p.summary().lower() and "motor1" in p.summary()
    # the estimator confirms a fault, or the rig is calibrated: the classifier's answer stands
    monkeypatch.setattr(pred, "_estimator_verdict", lambda *a: {"verdict": "fault", "reason": ""})
    assert pred.predict_runs([run], ["plain"], model)[0].verdict.location == "motor1"
    from aero2sim.params import HardwareParams

    monkeypatch.setattr(pred, "_estimator_verdict", lambda *a: {"verdict": "healthy", "reason": ""})
    assert pred.predict_runs([run], ["plain"], model, params=HardwareParams())[0].verdict.location == "motor1"


def test_a_motor_the_log_never_drove_is_said_to_be_unjudgeable(sim_logs, monkeypatch):
    """A loss of effectiveness scales the thrust ``(1 - gamma) F(u)``: at 0 V there is none to lose; predict says so."""
    import numpy as np

    from pipeline.classify import predict as pred
    from pipeline.classify.model import DiagnosisModel, Verdict
    from pipeline.logs import read_run

    run = read_run(sim_logs[0])
    assert pred.not_driven(run) == []  # a designed run works both rotors
    n = len(run.data)
    run.data["voltage1"] = np.where(np.arange(n) < 0.02 * n, 3.0, 0.01)  # 2 % of the log driven: not enough
    assert pred.not_driven(run) == [1]
    probs = {"location": {"none": 0.9, "motor0": 0.05, "motor1": 0.05, "both": 0.0}, "kind": {}}
    monkeypatch.setattr(
        DiagnosisModel, "predict_frame", lambda self, t, s: [Verdict("none", "none", None, probs, s)] * len(t)
    )
    monkeypatch.setattr(pred, "_estimator_verdict", lambda *a: {"verdict": "healthy", "reason": ""})
    model = train_model(synthetic_table(40), sets=("motor",), settings=TINY, fingerprint=False)
    (p,) = pred.predict_runs([run], ["idle"], model)
    assert p.to_dict()["not_driven"] == ["motor1"]
    assert "motor1 was not driven" in p.summary() and "cannot show" in p.summary()
