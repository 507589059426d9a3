"""The data preparation of ``bench/classify_baselines.py`` on a few tiny designed runs.

The bench's feature table must be the DVC one (:func:`pipeline.classify.simulate_table` of the same
design), and the baselines' raw panels must hold the same runs, in the same order, with the same
labels. tsfresh and sktime are the bench's optional peers (the ``bench`` extra): their parts skip
where absent.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from aero2sim.design import heldout_design, train_design
from pipeline.classify import simulate_table
from pipeline.classify.schema import LOCATIONS, SET_SIGNALS

pytestmark = pytest.mark.slow  # simulates 4 short runs and extracts their features (~5 s)

_PATH = Path(__file__).resolve().parents[1] / "bench" / "classify_baselines.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("classify_baselines", _PATH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["classify_baselines"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def split(bench):
    return bench.prepare(2, 2, 4.0, seed=3, workers=1, paper=False)


def test_split_is_the_designs_runs_with_their_labels(bench, split):
    assert split.train_names == [f"run{i:05d}-{d.fault_class}" for i, d in enumerate(train_design(2, 3, 4.0))]
    held = heldout_design(2, 3, 4.0, paper=False)
    assert split.held_names == [f"run{i:05d}-{d.fault_class}" for i, d in enumerate(held)]
    assert [r.meta.seed for r in split.held] == [d.scenario.seed for d in held]
    assert set(split.y_train) | set(split.y_held) <= set(LOCATIONS)
    assert [r.labels.location for r in split.train] == list(split.y_train)


def test_our_table_is_the_dvc_table(bench, split):
    ours = bench.our_table(split.train, split.train_names, split.train_design)
    dvc = simulate_table(train_design(2, 3, 4.0), workers=1)
    pd.testing.assert_frame_equal(ours, dvc, check_like=False)
    bench.check_labels(ours, split.train_names, split.y_train)
    with pytest.raises(AssertionError, match="labels differ"):
        bench.check_labels(ours, split.train_names, np.array(["none", "nonsense"]))


def test_panels_crop_subsample_and_keep_the_run_order(bench, split):
    sig = SET_SIGNALS["full"]
    x = bench.panel(split.held, sig, 4.0)
    fs = split.held[0].meta.sample_rate
    assert x.shape == (2, 15, int(round(4.0 * fs)))
    np.testing.assert_array_equal(x[1, sig.index("pitch")], split.held[1].data["pitch"].to_numpy()[: x.shape[2]])
    y = bench.panel(split.held, sig, 4.0, rate=100.0, last=1.0)
    step = int(round(fs / 100.0))
    assert y.shape == (2, 15, len(range(0, int(round(fs)), step)))
    np.testing.assert_array_equal(y[0, 0], x[0, 0, -int(round(fs)) :][::step])
    with pytest.raises(ValueError, match="shorter"):
        bench.panel(split.held, sig, 5.0)
    long = bench.long_frame(y, sig)
    assert list(long.columns) == ["id", "time", *sig] and len(long) == y.shape[0] * y.shape[2]
    np.testing.assert_array_equal(long.loc[long["id"] == 1, "yaw"].to_numpy(), y[1, sig.index("yaw")])


def test_tsfresh_rows_follow_the_runs(bench, split):
    pytest.importorskip("tsfresh", reason="tsfresh is the bench's optional peer (pip install -e '.[bench]')")
    from tsfresh.feature_extraction import MinimalFCParameters

    sig = SET_SIGNALS["state"]
    x = bench.panel(split.train, sig, 4.0)
    f = bench.tsfresh_features(x, sig, MinimalFCParameters())
    assert f.shape[0] == 2 and f.shape[1] == 10 * len(sig)
    assert np.isclose(f.loc[1, "pitch__mean"], x[1, 0].mean())


def test_minirocket_gives_one_row_per_run(bench, split):
    pytest.importorskip("sktime", reason="sktime is the bench's optional peer (pip install -e '.[bench]')")
    x = bench.panel(split.train, SET_SIGNALS["state"], 4.0, rate=100.0)
    z = np.asarray(bench.minirocket(0).fit(x).transform(x))
    assert z.shape[0] == 2 and z.shape[1] > 9000 and np.isfinite(z).all()
