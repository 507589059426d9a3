"""What the classifier's training and scoring know about a fault's visibility: the rows' fault activity,
the separable subset, the motor-comparison features, the faint-row filter and the naming threshold."""

from __future__ import annotations

import numpy as np
import pandas as pd
from _classify_data import FAST, synthetic_table

from aero2sim.design import DesignedRun, separable_gamma
from aero2sim.scenarios import Scenario
from pipeline.classify import evaluate, train_model
from pipeline.classify.dataset import with_activity
from pipeline.classify.schema import DERIVED, SET_FEATURES, feature_matrix


def _loe(gamma=0.3, onset=20.0, profile="abrupt", variation=0.15, **kw) -> DesignedRun:
    sc = Scenario(duration=30.0, gamma=(gamma, 0.0), onset=onset, profile=profile, variation=variation, **kw)
    return DesignedRun(sc, "lqi", (0, 0), "actuator")


def test_activity_follows_the_fault_profile():
    run = _loe(onset=20.0)
    assert run.activity(0.0, 10.0) == 0.0 and run.activity(20.0, 30.0) == 1.0
    assert abs(run.activity(0.0, 30.0) - 1 / 3) < 0.02
    ramp = _loe(onset=8.0, profile="incipient", ramp=8.0)
    assert ramp.activity(0.0, 10.0) < 0.05  # barely started by the window's end
    blinking = _loe(onset=0.0, profile="intermittent", period=4.0, duty=0.5)
    assert abs(blinking.activity(0.0, 20.0) - 0.5) < 0.05
    healthy = DesignedRun(Scenario(duration=30.0), "lqi", (0, 0), "healthy")
    assert healthy.activity(0.0, 30.0) == 0.0 and healthy.separable(0.0, 30.0)


def test_a_loss_of_effectiveness_acts_only_where_its_motor_is_driven():
    t = np.arange(0.0, 30.0, 0.002)
    v = np.zeros((t.size, 2))
    run = _loe(onset=0.0)  # motor0 faulty from the start
    assert run.activity(0.0, 30.0, t, v) == 0.0 and not run.separable(0.0, 30.0, run.activity(0.0, 30.0, t, v))
    v[t >= 15.0, 0] = 3.0  # motor0 driven in the second half only
    assert abs(run.activity(0.0, 30.0, t, v) - 0.5) < 0.01 and run.activity(15.0, 30.0, t, v) == 1.0
    v[:, 0], v[:, 1] = 0.0, 5.0  # only the healthy motor driven: the fault still cannot act
    assert run.activity(0.0, 30.0, t, v) == 0.0
    # broken blades on a rotor that never turns: nothing to see either
    blades = DesignedRun(Scenario(duration=30.0, blades=(0, 2)), "lqi", (0, 0), "propeller")
    assert blades.activity(0.0, 30.0) == 1.0 and blades.activity(0.0, 30.0, t, np.zeros((t.size, 2))) == 0.0
    assert blades.activity(0.0, 30.0, t, v) == 1.0  # motor1 driven throughout
    # the table labels follow the logged voltages
    idx = pd.MultiIndex.from_tuples([("r", "all")], names=["run", "segment"])
    out = with_activity(pd.DataFrame({"t_start": [0.0], "t_stop": [30.0]}, index=idx), {"r": run}, {"r": (t, v)})
    assert out["label_active"].tolist() == [0.0] and out["label_separable"].tolist() == [False]


def test_separable_gamma_grows_with_the_rigs_variation_and_rules_follow_it():
    g10, g15 = separable_gamma(0.10), separable_gamma(0.15)
    assert separable_gamma(0.0) == 0.0 and 0.15 < g10 < g15 < 0.6
    assert separable_gamma(0.15, speed_logged=False) > g15  # the speed modelled from the command adds km, Rm, drag
    # there from the start: separable only when it exceeds the rig's variation
    assert not _loe(gamma=0.1, onset=0.0).separable(0.0, 30.0)
    assert _loe(gamma=0.6, onset=0.0).separable(0.0, 30.0)
    # a healthy stretch before the onset in the same row: before and after on the same rig
    assert _loe(gamma=0.1, onset=5.0).separable(0.0, 30.0)
    assert not _loe(gamma=0.6, onset=25.0).separable(0.0, 30.0)  # acts in less than half the stretch
    # blades on one motor: the motor0/motor1 ratios cancel the variation
    one = DesignedRun(Scenario(duration=30.0, blades=(2, 0), variation=0.15), "lqi", (0, 0), "propeller")
    assert one.separable(0.0, 30.0)
    # 2+2 spread (no imbalance) at a small fraction: inside the healthy drag range 1 +- v
    sym = dict(duration=30.0, blades=(2, 2), pattern="spread", variation=0.15)
    assert not DesignedRun(Scenario(break_fraction=0.25, **sym), "lqi", (0, 0), "propeller_both").separable(0, 30)
    assert DesignedRun(Scenario(break_fraction=1.0, **{**sym, "blades": (4, 4)}), "lqi").separable(0, 30)


def test_with_activity_labels_every_row_of_its_run():
    idx = pd.MultiIndex.from_tuples([("r", "all"), ("r", "w0"), ("r", "w2")], names=["run", "segment"])
    t = pd.DataFrame({"t_start": [0.0, 0.0, 20.0], "t_stop": [30.0, 10.0, 30.0]}, index=idx)
    out = with_activity(t, {"r": _loe(onset=20.0)})
    assert out["label_active"].round(2).tolist() == [0.33, 0.0, 1.0]
    # gamma 0.3 < separable_gamma(0.15) and no healthy stretch before the onset inside w2: not separable
    assert out["label_separable"].tolist() == [False, False, False]
    big = with_activity(t, {"r": _loe(gamma=0.6, onset=20.0)})
    assert big["label_separable"].tolist() == [False, False, True]


def test_derived_features_compare_the_motors():
    t = synthetic_table(4, seed=5)
    t["motor0_drag"], t["motor1_drag"] = 0.9, 0.9  # a rig whose drag is 10 % low on both: ratio 1
    t.loc[t.index[0], "motor1_drag"] = -1.0  # not a drag: the ratio is NaN, not a number
    X = feature_matrix(t, ["drag_ratio", "drag_mean", "motor0_drag"])
    assert np.allclose(X[1:, 0], 0.0) and np.isnan(X[0, 0]) and np.allclose(X[1:, 1], 0.9)
    assert np.array_equal(X[:, 2], t["motor0_drag"].to_numpy())
    for s in SET_FEATURES.values():  # every derived feature a set reads is computable from that set's stored ones
        stored = [c for c in s if c not in DERIVED]
        assert np.isfinite(feature_matrix(synthetic_table(2).assign(**dict.fromkeys(stored, 1.0)), s)).all()


def test_faint_rows_are_left_out_and_separable_scores_are_reported():
    t = synthetic_table(40, seed=6)
    t["label_active"] = np.where(t["label_kind"] == "none", 0.0, 1.0)
    t["label_separable"] = True
    faint = t.index[(t["label_kind"] != "none").to_numpy()][:6]
    t.loc[faint, "label_active"] = 0.1
    model = train_model(t, settings=FAST, fingerprint=False)
    assert model.info["rows"] == len(t) - len(faint)
    held = synthetic_table(20, seed=7)
    held["label_separable"] = np.arange(len(held)) % 2 == 0
    doc = evaluate(model, held, ranking=False).metrics()
    assert set(doc["separable"]) == {"full", "motor", "state"}
    # naming needs more than the fault threshold; in between, 'unknown' says why
    assert model.threshold_ <= model.info["name_threshold"] <= 0.95
    for v in model.predict_frame(held, "full"):
        p = 1.0 - v.probabilities["location"]["none"]
        if v.location in ("motor0", "motor1", "both"):
            assert p >= model.info["name_threshold"]
        if v.novelty.startswith("uncertain"):
            assert v.location == "unknown" and model.threshold_ <= p < model.info["name_threshold"]


def test_an_uncertain_answer_says_so_in_plain_words():
    from pipeline.classify.model import Verdict
    from pipeline.classify.predict import LogPrediction

    probs = {"location": {"none": 0.2, "motor0": 0.7, "motor1": 0.05, "both": 0.05}, "kind": {}}
    why = "uncertain: P(fault) 0.80 is below 0.95, which healthy training logs reached"
    v = Verdict("unknown", "unknown", None, probs, "full", why, {"location": "motor0", "kind": "propeller"})
    text = LogPrediction("run1", v, [], [], {}).summary()
    assert text.startswith("run1: possible fault (motor0), not named") and "0.95" in text
    assert "unlike anything" not in text
