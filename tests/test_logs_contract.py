"""Every reader behind read_run returns the same kind of Run (the contract of pipeline.logs)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import scipy.io as sio
from _log_data import mcap_bytes, pd_2dof, write_ros2

from pipeline.logs import read_run, write_run
from pipeline.run import Run, RunMeta
from pipeline.signals import REQUIRED_SIGNALS, canonical_order


def _native(path):
    n = 300
    t = np.arange(n) / 500.0
    data = pd.DataFrame(
        {c: np.sin(t + i) for i, c in enumerate(REQUIRED_SIGNALS + ("speed0", "pitch_ref"))},
        index=pd.Index(t, name="time"),
    )
    write_run(Run(data, RunMeta(sample_rate=500.0, source="simulation")), path)


WRITERS = {
    "native.mcap": _native,
    "native.csv": _native,
    "native.parquet": _native,
    "foreign-json.mcap": lambda p: p.write_bytes(mcap_bytes(n=300)),
    "ros2.mcap": lambda p: write_ros2(p, n=300),
    "quanser.mat": lambda p: sio.savemat(p, {"DataPDControl": pd_2dof(300)}),
}


@pytest.mark.parametrize("name", list(WRITERS))
def test_every_reader_returns_a_canonical_uniform_run(tmp_path, name):
    p = tmp_path / name
    WRITERS[name](p)
    run = read_run(p)
    assert isinstance(run, Run)
    assert run.data.index.name == "time" and run.data.index.dtype == np.float64
    assert list(run.data.columns) == canonical_order(run.data.columns)
    assert all(run.data[c].dtype == np.float64 for c in run.data.columns)
    assert run.has(*REQUIRED_SIGNALS), run.signals
    assert np.isfinite(run.meta.sample_rate) and run.meta.sample_rate > 0
    assert (np.diff(run.t) > 0).all() and len(run.data) >= 250
