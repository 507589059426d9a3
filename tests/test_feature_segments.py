"""Stretches of a log (``pipeline.features.segments``): a stretch or a log shorter than the warm-up the
statistics leave out is summarised over its second half, and says so -- through ``aero2 features`` and
``aero2 predict`` on 1 s and 2 s logs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aero2sim.scenarios import paper_scenarios
from aero2sim.simulation import simulate
from pipeline.cli import main
from pipeline.features.segments import segment_features
from pipeline.logs import write_run
from pipeline.run import runs_from_simulation

NOTE = "ends inside the start-up (1 s)"


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A 1 s and a 2 s log of the paper's 1-blade condition (motor 0 faulty from the start), as files."""
    d = tmp_path_factory.mktemp("short")
    out = {}
    for dur in (1.0, 2.0):
        (sc,) = [s for s in paper_scenarios(duration=dur, seed=4) if s.name == "1-blade"]
        (run,) = runs_from_simulation(simulate([sc]))
        out[dur] = (run, write_run(run, d / f"short{dur:g}.parquet"))
    return out


def test_a_stretch_inside_the_start_up_is_summarised_over_its_second_half(logs):
    run, _ = logs[2.0]
    notes: list = []
    short, whole = segment_features(
        run, [(0.0, 0.6), (0.0, np.inf)], names=["pitch_track_rms", "speed0_mean"], warnings=notes
    )
    t = run.t - run.t[0]
    y, ref, sp = (run.data[c].to_numpy(float) for c in ("pitch", "pitch_ref", "speed0"))
    inside = t < 0.6 - 1e-9
    half = inside & (t >= 0.5 * t[inside][-1])  # the second half of [0, 0.6)
    assert short["pitch_track_rms"] == pytest.approx(np.sqrt(np.mean((y - ref)[half] ** 2)), rel=1e-12)
    assert short["speed0_mean"] == pytest.approx(np.mean(np.abs(sp[half])), rel=1e-12)
    after = t >= 1.0  # the whole 2 s log has 1 s past the start-up: no shortening
    assert whole["pitch_track_rms"] == pytest.approx(np.sqrt(np.mean((y - ref)[after] ** 2)), rel=1e-12)
    assert len(notes) == 1 and "0.00-0.60 s ends inside the start-up (1 s)" in notes[0]


def test_features_of_a_1_s_log_are_numbers_with_the_reason(logs, tmp_path, capsys):
    out = tmp_path / "f.csv"
    paths = [str(p) for _, p in logs.values()]
    assert main(["features", *paths, "--out", str(out), "--workers", "1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    one, two = doc["warnings"].get("short1", []), doc["warnings"].get("short2", [])
    assert any(NOTE in n for n in one) and any("estimator's warm-up" in n for n in one)
    assert not any("ends inside" in n for n in two)  # 2 s: 1 s past the start-up, nothing shortened
    import pandas as pd

    table = pd.read_csv(out, index_col=0)
    for c in ("pitch_track_rms", "yaw_track_rms", "speed0_mean", "current0_mean", "gamma0_median", "gamma0_p90"):
        assert np.isfinite(table.loc["short1", c]), c  # NaN before: no sample after the 1 s start-up
    # the estimate over the second half sees the fault (gamma 0.5 in the 1-blade condition's motor 0)
    assert table.loc["short1", "gamma0_median"] > table.loc["short1", "gamma1_median"]


@pytest.mark.slow  # the shipped 5 MB model's first read and check is most of it (~4 s CPU)
def test_predict_on_a_1_s_log_answers_and_says_why_the_statistics_are_short(logs, capsys):
    _, path = logs[1.0]
    assert main(["predict", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["log"] == "short1" and doc["verdict"]
    assert any(NOTE in n for n in doc["warnings"])
