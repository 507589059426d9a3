"""The sample logs of data/samples: small, what make_samples.py says they are, the real one under its notice."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io as sio

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data" / "samples"
LOGS = ("quanser_pd_2dof.mat", "rig_run1.mat", "rig_run2.mat", "rig_run3.mat", "lab_logger.csv")


def test_samples_are_few_and_small():
    sizes = {p.name: p.stat().st_size for p in SAMPLES.iterdir()}
    assert set(LOGS) <= set(sizes)
    assert sum(sizes.values()) < 1_000_000, sizes  # in git, cloned by everyone


def test_the_real_sample_carries_its_licence():
    notice = (SAMPLES / "LICENSE-Quanser.txt").read_text(encoding="utf-8")
    assert "BSD 3-Clause" in notice and "Copyright (c) 2025, Quanser Consulting Inc" in notice
    assert "DataPDControlRef.mat" in notice
    assert "LICENSE-Quanser.txt" in (SAMPLES / "README.md").read_text(encoding="utf-8")


def test_the_real_sample_is_an_untouched_cut(real_log):
    """quanser_pd_2dof.mat is the first 20 s of Quanser's file, every value as recorded."""
    full = sio.loadmat(real_log("DataPDControlRef.mat"))["DataPDControl"]
    cut = sio.loadmat(SAMPLES / "quanser_pd_2dof.mat")["DataPDControl"]
    assert cut.shape == (7, 10001)
    np.testing.assert_array_equal(cut, full[:, : cut.shape[1]])
    assert cut[0, -1] - cut[0, 0] == pytest.approx(20.0)


@pytest.mark.slow
def test_make_samples_rebuilds_the_simulated_ones_byte_for_byte(tmp_path):
    subprocess.run(
        [sys.executable, str(SAMPLES / "make_samples.py"), "--out", str(tmp_path), "--real", str(tmp_path / "none")],
        cwd=ROOT,
        check=True,
        capture_output=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    for name in LOGS[1:]:
        assert (tmp_path / name).read_bytes() == (SAMPLES / name).read_bytes(), name
