"""The classifier (``pipeline.classify``): training, model files, prediction rules, novelty, scores.

Fast tests use a synthetic labelled table whose features carry the labels in the physical
direction (a broken blade lowers that rotor's thrust ratio, raises its gamma-hat); the slow ones
simulate and read logs (``tests/test_classify_cli.py``).
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import numpy as np
import pytest
from _classify_data import FAST, TINY, synthetic_table

from pipeline.classify import DiagnosisModel, evaluate, load_model, save_model, train_model
from pipeline.classify.heads import CalibratedTrees
from pipeline.classify.modelfile import model_document
from pipeline.classify.novelty import NoveltyCheck
from pipeline.classify.schema import DERIVED, SET_FEATURES, missing_signals, signal_set_of
from pipeline.errors import InputError
from pipeline.features.table import FEATURE_VERSION
from pipeline.signals import COMMAND_SIGNALS, STATE_SIGNALS


@pytest.fixture(scope="module")
def table():
    return synthetic_table()


@pytest.fixture(scope="module")
def model(table):
    return train_model(table, settings=FAST, fingerprint=False)


@pytest.fixture(scope="module")
def saved_motor_model(table, tmp_path_factory):
    """A tiny one-set model and its file: trained and written once for the model-file tests."""
    model = train_model(table, sets=("motor",), settings=TINY, fingerprint=False)
    return model, save_model(model, tmp_path_factory.mktemp("model") / "m.skops")


def test_signal_sets_follow_the_signals_a_log_has():
    state = list(STATE_SIGNALS) + list(COMMAND_SIGNALS)
    assert signal_set_of(state) == "state"
    assert signal_set_of(state + ["speed0", "speed1", "current0", "current1"]) == "motor"
    assert signal_set_of(["pitch"]) is None
    assert "angle0" in missing_signals(state) and "pitch" not in missing_signals(state)
    assert set(SET_FEATURES["state"]) < set(SET_FEATURES["motor"]) < set(SET_FEATURES["full"])


def test_model_learns_separable_faults_and_answers_consistently(model, table):
    held = synthetic_table(40, seed=1)
    ev = evaluate(model, held, ranking=True)
    full = ev.sets["full"]
    assert full.location_accuracy > 0.9
    assert full.healthy_called_faulty == 0
    # the thrust ratios carry the location: they lead the permutation ranking
    assert ev.ranking.index[0].startswith(("balance_", "gamma"))
    for v in model.predict_frame(held, "full"):
        if v.location in ("none", "unknown"):
            continue
        for m in range(2):
            sev = v.severity[f"motor{m}"]
            on = v.location in (f"motor{m}", "both")
            assert (sev.blades >= 1) == (on and v.kind == "propeller")
            assert on or sev.gamma == 0.0
        assert abs(sum(v.probabilities["location"].values()) - 1.0) < 1e-9


def test_out_of_fold_calibration_and_threshold(model):
    head = model.models_["full"].heads_["location"]
    assert head.oof_ is not None and np.allclose(head.oof_.sum(1), 1.0)
    assert 0.5 <= model.threshold_ <= 0.8


def test_metrics_document_has_the_report_shape(model):
    doc = evaluate(model, synthetic_table(20, seed=2)).metrics()
    for head in ("location", "kind"):
        d = doc[head]
        assert {"accuracy", "macro_f1", "labels", "confusion"} <= set(d)
        assert np.array(d["confusion"]).shape == (len(d["labels"]), len(d["labels"]))
    assert set(doc["blades"]["motor0"]) >= {"exact", "mae"} and "mae" in doc["gamma"]["motor1"]
    assert {"feature", "importance", "std"} == set(doc["ranking"][0])
    assert doc["n_train"] == 80 and doc["n_test"] == 20


def test_false_alarm_check_adds_its_healthy_runs(model):
    held = synthetic_table(20, seed=2)
    extra = synthetic_table(40, seed=3)
    extra = extra[extra["label_location"] == "none"]
    ev = evaluate(model, held, healthy=extra, ranking=False)
    doc = ev.metrics()
    n_extra = extra.index.get_level_values(0).nunique()
    assert doc["healthy"]["check"]["runs"] == n_extra == 10
    assert doc["healthy"]["runs"] == doc["healthy"]["held_out"]["runs"] + n_extra
    assert doc["sets"]["full"]["healthy_runs"] == doc["healthy"]["runs"]
    called = [v.location for v in model.predict_frame(extra.xs("all", level=1), "full")]
    assert doc["healthy"]["check"]["called_faulty"] == sum(c in ("motor0", "motor1", "both") for c in called)
    # accuracies stay those of the held-out set alone
    assert doc["location"]["accuracy"] == evaluate(model, held, ranking=False).metrics()["location"]["accuracy"]
    with pytest.raises(InputError, match="faulty runs"):
        evaluate(model, held, healthy=synthetic_table(8, seed=4), ranking=False)


def test_novelty_flags_what_training_never_saw(model, table):
    odd = synthetic_table(4, seed=3)
    odd["balance_w_thrust0"] = 25.0  # a rotor 25x stronger than nominal: another rig
    verdicts = model.predict_frame(odd, "full")
    assert all(v.location == "unknown" and "balance_w_thrust0" in v.novelty for v in verdicts)
    stored = [c for c in SET_FEATURES["state"] if c not in DERIVED]
    check = NoveltyCheck().fit(table[stored].to_numpy(float), stored)
    novel, _ = check.check(table[stored].to_numpy(float))
    assert novel.mean() < 0.05  # training rows are (almost all) not novel


def test_novelty_lets_more_sensor_evidence_through_but_not_a_negative_one(table):
    names = ["pitch_kin_step", "balance_w_thrust0"]
    X = table[names].to_numpy(float, copy=True)
    X[:, 0] = np.linspace(0.0, 0.05, len(X))  # healthy 0, the training's sensor faults up to 0.05
    plain = NoveltyCheck().fit(X, names)
    check = NoveltyCheck().fit(X, names, evidence=["pitch_kin_step"])
    far = X[:3].copy()
    far[:, 0] = 0.9  # a sensor far more inconsistent than any in training
    assert plain.check(far)[0].all() and "pitch_kin_step" in plain.check(far)[1][0]
    assert not check.check(far)[0].any()  # the same evidence, more of it: not another rig
    assert np.allclose(check.scores(far), check.scores(np.where(far > check.hi_, check.hi_, far)))
    neg = X[:3].copy()
    neg[:, 0] = -0.9
    assert check.check(neg)[0].all()  # below the range: still novel
    back = NoveltyCheck.from_state(check.to_state())
    assert not back.check(far)[0].any()


def test_model_file_round_trip_and_refusals(table, saved_motor_model, tmp_path):
    model, path = saved_motor_model
    back = load_model(path)
    a = model.predict_frame(table.iloc[:6], "motor")
    b = back.predict_frame(table.iloc[:6], "motor")
    assert [v.to_dict() for v in a] == [v.to_dict() for v in b]
    # another feature schema: refused with one line naming the versions
    import skops.io as sio

    doc = model_document(model)
    doc["feature_version"] = FEATURE_VERSION - 1
    other = tmp_path / "other.skops"
    other.write_bytes(sio.dumps(doc))
    with pytest.raises(InputError, match="feature version"):
        load_model(other)
    doc = model_document(model)
    doc["format_version"] = 1  # the boosted-tree draft's layout
    other.write_bytes(sio.dumps(doc))
    with pytest.raises(InputError, match="format version 1"):
        load_model(other)
    # a pickle is never unpickled
    pk = tmp_path / "m2.skops"
    pk.write_bytes(pickle.dumps({"format": "aero2-diagnosis-model"}))
    with pytest.raises(InputError, match="never unpickles"):
        load_model(pk)
    with pytest.raises(InputError, match="must end in .skops"):
        save_model(model, tmp_path / "m.pkl")


def test_training_refuses_bad_tables(table):
    with pytest.raises(InputError, match="label"):
        train_model(table.drop(columns=["label_location"]), settings=FAST, fingerprint=False)
    old = table.copy()
    old.attrs = {"feature_version": FEATURE_VERSION - 1}
    with pytest.raises(InputError, match="feature version"):
        train_model(old, settings=FAST, fingerprint=False)
    with pytest.raises(InputError, match="signal sets"):
        DiagnosisModel(sets=("imu",)).fit(table)


def test_load_model_remembers_the_file_but_gives_every_caller_its_own_model(
    table, saved_motor_model, tmp_path, monkeypatch
):
    import shutil

    import skops.io as sio

    model, shared = saved_motor_model
    path = Path(shutil.copy(shared, tmp_path / "mine.skops"))  # a path no other test has loaded (remembered)
    reads = []
    real_load = sio.load
    monkeypatch.setattr(sio, "load", lambda *a, **k: reads.append(1) or real_load(*a, **k))
    first = load_model(path)
    expected = [v.to_dict() for v in first.predict_frame(table.iloc[:6], "motor")]
    # a caller changes everything it can reach: info, threshold, a head's fitted estimator, the novelty bounds
    first.info["file"] = "elsewhere"
    first.threshold_ = 0.0
    setm = first.models_["motor"]
    setm.novelty_.lo_[:] = np.inf  # in place: every row would now be novel
    trees = [h for h in setm.heads_.values() if isinstance(h, CalibratedTrees)]
    assert trees
    trees[0].trees_.estimators_.clear()  # the fitted forest, emptied in place
    del first.models_["motor"]
    second = load_model(path)
    assert second is not first and len(reads) == 1  # read once, remembered
    assert "motor" in second.models_ and second.threshold_ == model.threshold_
    assert second.info["file"] == str(path)
    assert [v.to_dict() for v in second.predict_frame(table.iloc[:6], "motor")] == expected
    os.utime(path, ns=(1, 1))  # the file changed (another modification time): read again
    load_model(path)
    assert len(reads) == 2
