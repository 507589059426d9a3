"""A log without labels is unlabelled, never "healthy": reading, writing, info, ingest, feature labels."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import scipy.io as sio
from _log_data import pd_2dof

from aero2sim.labels import FaultLabels
from pipeline.cli import main
from pipeline.errors import LogFormatError
from pipeline.features.table import label_columns
from pipeline.logs import read_run, write_run
from pipeline.run import UNLABELLED, Run, RunMeta


def _run(labels=None, n: int = 200) -> Run:
    t = np.arange(n) / 500.0
    cols = {c: np.sin(t + i) for i, c in enumerate(("pitch", "yaw", "pitch_rate", "yaw_rate", "voltage0", "voltage1"))}
    return Run(pd.DataFrame(cols, index=pd.Index(t, name="time")), RunMeta(sample_rate=500.0, source="mat"), labels)


@pytest.fixture
def quanser_mat(tmp_path):
    p = tmp_path / "rig.mat"
    sio.savemat(p, {"DataPDControl": pd_2dof(1500)})
    return p


def test_a_run_is_unlabelled_by_default():
    r = Run(_run().data, RunMeta(sample_rate=500.0))
    assert r.labels is None and not r.labelled and r.location == UNLABELLED


@pytest.mark.parametrize("suffix", [".mcap", ".csv", ".parquet"])
@pytest.mark.parametrize("labels", [None, FaultLabels(), FaultLabels(blades=(1, 0), gamma=(0.07, 0.0))])
def test_labels_and_their_absence_survive_every_native_format(tmp_path, suffix, labels):
    back = read_run(write_run(_run(labels), tmp_path / f"r{suffix}"))
    assert back.labels == labels  # None stays None; healthy stays healthy
    assert back.location == (UNLABELLED if labels is None else labels.location)


def test_the_record_keeps_its_keys_and_types_both_ways():
    """Same keys, string values, for labelled and unlabelled runs; an unlabelled record's ``labels`` is
    empty, which a reader from before this distinction took for healthy (as it took every unlabelled log)."""
    a, b = _run(FaultLabels()).metadata_record(), _run(None).metadata_record()
    assert a.keys() == b.keys() and all(isinstance(v, str) for v in (*a.values(), *b.values()))
    assert b["labels"] == "" and b["location"] == UNLABELLED
    assert json.loads(a["labels"])["blades"] == [0, 0] and a["location"] == "none"
    assert Run.parse_metadata_record(b)[1] is None and Run.parse_metadata_record(a)[1] == FaultLabels()
    assert Run.parse_metadata_record({"sample_rate": "500.0"})[1] is None  # a record with no labels key


def test_a_record_whose_labels_are_not_an_object_is_a_format_error(tmp_path):
    p = write_run(_run(None), tmp_path / "r.csv")
    p.write_text(p.read_text().replace("# aero2.labels: \n", "# aero2.labels: [1, 2]\n"))
    with pytest.raises(LogFormatError, match="labels must be a JSON object"):
        read_run(p)


def test_info_on_an_ingested_real_layout_log_says_unlabelled(tmp_path, quanser_mat, capsys):
    """Issue 14, item 5: an ingested rig log showed 'blades 0, 0; gamma 0, 0' as if labelled healthy."""
    out = tmp_path / "run.mcap"
    assert main(["ingest", str(quanser_mat), "--out", str(out), "--map", "quanser-pd-2dof"]) == 0
    assert "unlabelled (--labels sets what is known)" in capsys.readouterr().out
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "labels      unlabelled: the log records no fault labels" in text
    assert "blades" not in text and "gamma" not in text
    assert main(["info", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["labels"] is None


def test_ingest_labels_make_a_log_labelled(tmp_path, quanser_mat, capsys):
    out = tmp_path / "run.mcap"
    assert main(["ingest", str(quanser_mat), "--out", str(out), "--labels", "blades=0,0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["location"] == "none"
    assert read_run(out).labels == FaultLabels()
    assert main(["info", str(out)]) == 0
    assert "location none; blades 0, 0; gamma 0, 0" in capsys.readouterr().out


def test_feature_labels_of_an_unlabelled_run_are_missing_not_healthy():
    cols = label_columns(_run(None))
    assert cols["label_location"] is None
    assert all(np.isnan(v) for k, v in cols.items() if k != "label_location")
    assert label_columns(_run(FaultLabels()))["label_location"] == "none"
