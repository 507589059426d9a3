"""Feature extraction (pipeline.features) and ``aero2 features``."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from aero2sim.scenarios import paper_scenarios
from aero2sim.simulation import simulate
from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.features import (
    LABEL_COLUMNS,
    FeatureExtractor,
    feature_names,
    feature_table,
    label_table,
    peak_frequency,
    run_features,
    step_metrics,
    summarise_steps,
)
from pipeline.logs import write_run
from pipeline.run import Run, runs_from_simulation


@pytest.fixture(scope="module")
def paper_runs():
    sc = paper_scenarios(duration=60.0, seed=3)
    runs = runs_from_simulation(simulate(sc))
    return runs, [s.name for s in sc]


@pytest.fixture(scope="module")
def short_runs():
    """The paper's five conditions, 20 s each: enough for the extractor's contract (same numbers as the
    table, labels apart, scikit-learn pipeline), a third of the 60 s runs' extraction time."""
    sc = paper_scenarios(duration=20.0, seed=3)
    return runs_from_simulation(simulate(sc)), [s.name for s in sc]


@pytest.fixture(scope="module")
def table(paper_runs):
    runs, names = paper_runs
    return feature_table(runs, names)


@pytest.mark.slow
def test_table_layout_and_labels(table, paper_runs):
    runs, names = paper_runs
    assert list(table.index) == names
    assert list(table.columns) == feature_names() + list(LABEL_COLUMNS)
    assert table.attrs["missing"] == {}
    assert table.loc["healthy", "label_location"] == "none"
    assert table.loc["1-blade", "label_location"] == "motor0"
    assert table.loc["8-blade", "label_blades1"] == 4
    assert table.loc["1-blade", "label_gamma0"] == pytest.approx(runs[1].labels.gamma[0])
    # a simulated run carries every signal: no NaN feature but the open-loop ones (these runs are closed loop)
    closed = [c for c in feature_names() if not c.startswith("pitch_free_")]
    assert not table[closed].isna().any().any(), table.columns[table.isna().any()].tolist()
    assert table[["pitch_free_omega_n", "pitch_free_zeta"]].isna().all().all()


def test_extractor_gives_the_table_s_features_and_labels_apart(short_runs):
    runs, names = short_runs
    full = feature_table(runs, names, estimator=False)
    ext = FeatureExtractor(estimator=False)
    X = ext.fit(runs).transform(runs, names)
    pd.testing.assert_frame_equal(X, full[feature_names()])  # the same numbers, no label column
    assert X.attrs == full.attrs
    assert list(ext.get_feature_names_out()) == feature_names() and ext.n_features_out_ == X.shape[1]
    pd.testing.assert_frame_equal(ext.labels(runs, names), full[list(LABEL_COLUMNS)])
    pd.testing.assert_frame_equal(label_table(runs, names), full[list(LABEL_COLUMNS)])
    assert list(ext.fit_transform(runs[:2]).index) == ["run0", "run1"]


def test_extractor_follows_the_scikit_learn_contract(short_runs):
    from sklearn.base import clone
    from sklearn.impute import SimpleImputer
    from sklearn.pipeline import make_pipeline
    from sklearn.tree import DecisionTreeClassifier

    runs, _ = short_runs
    ext = FeatureExtractor(estimator=False, skip=2.0)
    assert clone(ext).get_params() == ext.get_params()
    assert ext.set_params(skip=1.0).skip == 1.0
    y = label_table(runs)["label_location"]
    pipe = make_pipeline(
        FeatureExtractor(estimator=False),
        SimpleImputer(keep_empty_features=True),
        DecisionTreeClassifier(random_state=0),
    )
    assert list(pipe.fit(runs, y).predict(runs)) == list(y)  # a tree memorises its five training runs
    for kw, msg in (
        ({"model": "toy"}, "model must be one of"),
        ({"skip": -1.0}, "skip must be a number >= 0"),
        ({"steady_window": 0.0}, "steady_window must be a number > 0"),
    ):
        with pytest.raises(InputError, match=msg):
            FeatureExtractor(**kw).fit(runs)
    with pytest.raises(InputError, match="item 1 is a str"):
        FeatureExtractor().fit([runs[0], "run.mcap"])


@pytest.mark.slow
def test_faults_move_the_features_they_should(table):
    h, one, eight = table.loc["healthy"], table.loc["1-blade"], table.loc["8-blade"]
    # one broken blade unbalances rotor 0: once-per-revolution vibration
    assert one["rotor0_1p_accel"] > 4 * h["rotor0_1p_accel"]
    assert one["rotor0_1p_gyro"] > 4 * h["rotor0_1p_gyro"]
    # less blade area: the rotors spin faster at the same voltage
    assert eight["speed0_mean"] > 1.1 * h["speed0_mean"] and eight["speed1_mean"] > 1.1 * h["speed1_mean"]
    # the estimator sees the thrust loss (labels: effective gamma 0.31 per rotor)
    assert h["gamma0_median"] < 0.05 and h["detected0"] == 0.0
    assert eight["gamma0_median"] > 0.15 and eight["gamma1_median"] > 0.15
    assert eight["pitch_rise_time"] > h["pitch_rise_time"]


@pytest.mark.slow
def test_time_response_features_are_the_step_metrics(paper_runs, table):
    run = paper_runs[0][0]
    d = run.data
    rec = step_metrics(
        run.t,
        d["pitch"].to_numpy(),
        d["pitch_ref"].to_numpy(),
        other_ref=d["yaw_ref"].to_numpy(),
        voltage=d["voltage0"].to_numpy(),
    )
    s = summarise_steps(rec)
    for k in ("rise_time", "overshoot", "sse", "sd", "voltage_sd"):
        assert table.loc["healthy", f"pitch_{k}"] == pytest.approx(s[k])


def test_a_step_in_the_last_sample_has_no_response_to_measure():
    """Found by fuzzing: a reference that changes at the log's last sample (python-control needs two samples)."""
    t = np.arange(50) / 500.0
    ref = np.zeros(50)
    ref[-1] = 0.3
    (rec,) = step_metrics(t, np.zeros(50), ref)
    assert np.isnan(rec["rise_time"]) and np.isnan(rec["overshoot"])


def test_missing_signal_groups_give_nan_and_are_listed(paper_runs):
    run = paper_runs[0][1]
    keep = ["pitch", "yaw", "pitch_rate", "yaw_rate", "voltage0", "voltage1"]
    bare = Run(run.data[keep].copy(), run.meta, run.labels)
    df = feature_table([bare], ["bare"], estimator=False)
    assert df.attrs["missing"] == {"bare": ["reference", "motor", "imu"]}
    for c in ("pitch_rise_time", "rotor0_1p_accel", "speed0_mean", "gamma0_median"):
        assert np.isnan(df.loc["bare", c]), c
    assert np.isfinite(df.loc["bare", "pitch_peak_freq"])  # deviation from the mean angle instead


def test_peak_frequency_of_a_damped_oscillation():
    fs = 500.0
    t = np.arange(0, 60, 1 / fs)
    x = 0.1 * np.exp(-0.02 * t) * np.sin(1.2 * t) + 0.001 * np.random.default_rng(0).standard_normal(t.size)
    assert peak_frequency(x, fs) == pytest.approx(1.2, rel=0.03)
    assert np.isnan(peak_frequency(np.zeros(5000), fs))


def test_locked_axis_has_no_spectral_feature(paper_runs):
    run = paper_runs[0][0]
    d = run.data.copy()
    d["yaw"] = 0.0
    d["yaw_rate"] = 0.0
    f = run_features(Run(d, run.meta, run.labels), estimator=False)
    assert np.isnan(f["yaw_peak_freq"]) and np.isfinite(f["pitch_peak_freq"])


@pytest.mark.slow
def test_cli_writes_the_table_of_a_directory(paper_runs, tmp_path, capsys):
    runs, names = paper_runs
    d = tmp_path / "logs"
    for r, n in zip(runs[:2], names[:2]):
        write_run(r, d / f"{n}.mcap")
    out = tmp_path / "f.parquet"
    assert main(["features", str(d), "--out", str(out), "--no-estimator"]) == 0
    df = pd.read_parquet(out)
    assert sorted(df.index) == sorted(names[:2])
    assert np.isnan(df["gamma0_median"]).all()  # --no-estimator
    assert df.loc["1-blade", "rotor0_1p_accel"] > 4 * df.loc["healthy", "rotor0_1p_accel"]
    two = tmp_path / "f2.parquet"
    assert main(["features", str(d), "--out", str(two), "--no-estimator", "--workers", "2"]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(two), df)  # same table whatever the number of processes
    csv = tmp_path / "f.csv"
    assert main(["features", str(d / "healthy.mcap"), "--out", str(csv), "--no-estimator", "--json"]) == 0
    assert '"rows": 1' in capsys.readouterr().out
    assert pd.read_csv(csv, index_col=0).shape == (1, df.shape[1])


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["features", "nope.mcap", "--out", "OUT.parquet"], "no such file or directory"),
        (["features", "EMPTY", "--out", "OUT.parquet"], "no logs"),
        (["features", "BAD", "--out", "OUT.parquet"], "bad.mcap"),
        (["features", "EMPTY", "--out", "OUT.txt"], "--out must end in"),
        pytest.param(
            ["features", "MIXED", "--out", "OUT.parquet", "--workers", "2"], "bad.mcap", marks=pytest.mark.slow
        ),
        pytest.param(
            ["features", "MIXED", "--out", "OUT.parquet", "--workers", "-1"],
            "--workers must be >= 0",
            marks=pytest.mark.slow,
        ),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(paper_runs, tmp_path, capsys, argv, msg):
    (tmp_path / "empty").mkdir()
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "bad.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 40)
    mixed = tmp_path / "mixed"  # an unreadable log among good ones, read in a worker process
    if "MIXED" in argv:  # writing the 60 s log is most of the cost of a case: only where it is read
        mixed.mkdir()
        (mixed / "bad.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 40)
        write_run(paper_runs[0][0], mixed / "good.mcap")
    sub = {
        "EMPTY": str(tmp_path / "empty"),
        "BAD": str(bad),
        "MIXED": str(mixed),
        "OUT.parquet": str(tmp_path / "out.parquet"),
        "OUT.txt": str(tmp_path / "out.txt"),
    }
    assert main([sub.get(a, a) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1, err
    assert not list(tmp_path.glob("out*")) and not list(tmp_path.glob(".out*"))


def test_real_open_loop_log(real_log):
    from pipeline.logs import read_run

    run = read_run(real_log("NO_WEIGHTS_4V.mat"))  # preset detected from the layout
    warn = []
    f = run_features(run, warnings=warn)
    assert f["pitch_peak_freq"] == pytest.approx(1.05, rel=0.05)  # the free oscillation (docs/calibration.md)
    assert f["speed0_mean"] == pytest.approx(108.3, rel=0.02)
    assert np.isnan(f["yaw_peak_freq"])  # yaw locked
    assert np.isnan(f["pitch_rise_time"])  # no reference: open loop
    # this lab's pitch goes down with positive voltage0: read from the log, diagnosed in aero2's convention
    assert any("pitch sign flipped" in w for w in warn)


@pytest.mark.slow
def test_free_decay_gives_the_open_loop_natural_frequency():
    """Table 6's quantity: controller off, released from 0.35 rad; the hardware plant's small-angle
    frequency is sqrt(Ksp / Jp) (0.566 rad/s with Table 1), a little lower at 0.35 rad (sin spring)."""
    from dataclasses import replace

    from aero2sim.params import HardwareParams

    sc = [replace(s, reference="freedecay") for s in paper_scenarios(duration=40.0, seed=1)[:2]]
    runs = runs_from_simulation(simulate(sc))
    p = HardwareParams()
    w0 = np.sqrt(p.Ksp / p.Jp)
    for r in runs:
        f = run_features(r, estimator=False)
        assert f["pitch_free_omega_n"] == pytest.approx(w0, rel=0.02)
        assert 0.0 < f["pitch_free_zeta"] < 0.5
        assert np.isnan(f["pitch_rise_time"])  # no reference steps in open loop
