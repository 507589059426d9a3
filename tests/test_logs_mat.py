"""MAT files (Quanser Simulink layouts), the validation policy, and ``aero2 ingest``."""

from __future__ import annotations

import io
import json
import re

import numpy as np
import pandas as pd
import pytest
import scipy.io as sio
from _log_data import FS, pd_2dof

from pipeline.cli import main
from pipeline.errors import InputError, LogFormatError, MissingSignalError
from pipeline.logs import read_run
from pipeline.logs.mat import read_mat
from pipeline.logs.validate import validate_run
from pipeline.run import FaultLabels, Run, RunMeta


def save(path, variables, compress=True):
    sio.savemat(path, variables, do_compression=compress)
    return path


def test_quanser_7xN_autodetected(tmp_path, caplog):
    X = pd_2dof()
    path = save(tmp_path / "pd.mat", {"DataPDControl": X})
    with caplog.at_level("INFO", logger="pipeline"):
        run = read_run(path)
    assert "using preset quanser-pd-2dof on variable DataPDControl" in caplog.text
    assert run.meta.source == "mat" and run.meta.sample_rate == FS
    assert run.meta.extra["variable"] == "DataPDControl" and run.meta.extra["mapping"]["auto_detected"]
    for row, name in enumerate(["voltage0", "pitch_ref", "pitch", "voltage1", "yaw_ref", "yaw"], start=1):
        np.testing.assert_array_equal(run.data[name].to_numpy(), X[row])
    np.testing.assert_array_equal(run.t, X[0])
    # rates derived, and said so
    want = 0.2 * 2 * np.pi * 0.5 * np.cos(2 * np.pi * 0.5 * X[0])
    np.testing.assert_allclose(run.data["pitch_rate"].to_numpy()[20:-20], want[20:-20], rtol=1e-3, atol=1e-6)
    assert any(w.startswith("pitch_rate was not logged: derived from pitch by a Savitzky-Golay") for w in run.warnings)
    assert "pitch_rate" in run.meta.extra["derived_signals"]


def test_transposed_matrix_and_explicit_rows_mapping_with_units(tmp_path):
    X = pd_2dof(1000)
    Xd = X.copy()
    Xd[3] = np.degrees(X[3])  # pitch logged in degrees
    Xd[0] = X[0] * 1000  # time in ms
    path = save(tmp_path / "deg.mat", {"log": Xd.T, "other": np.eye(3)}, compress=False)
    run = read_mat(path, "log:t[ms],voltage0,pitch_ref,pitch[deg],voltage1,_,yaw")
    np.testing.assert_allclose(run.data["pitch"].to_numpy(), X[3], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(run.t, X[0], rtol=1e-12)
    assert "yaw_ref" not in run.data
    assert any("transposed" in w for w in run.warnings)
    # degrees without the unit: refused, with the fix in the message
    with pytest.raises(InputError, match=r"pitch reaches 11\.46.*degrees\? add \[deg\] to the mapping"):
        read_mat(path, "log:t[ms],voltage0,pitch_ref,pitch,voltage1,_,yaw")


def test_to_workspace_structs(tmp_path):
    X = pd_2dof(800)
    s = {"time": X[0], "signals": {"values": X[1:].T, "dimensions": 6, "label": ""}, "blockName": "pd/To Workspace"}
    run = read_mat(save(tmp_path / "s.mat", {"ScopeData": s}))  # struct = [time; values'] -> 7 rows -> preset
    np.testing.assert_array_equal(run.data["yaw"].to_numpy(), X[6])
    # a struct with a list of signals: by position it is [time; pitch; yaw] -- no voltages
    s2 = {"time": X[0], "signals": [{"values": X[3], "label": "pitch"}, {"values": X[6], "label": "yaw"}]}
    path = save(tmp_path / "s2.mat", {"S": s2, "v0": X[1], "v1": X[4]})
    with pytest.raises(MissingSignalError, match=r"lacks required signal\(s\) voltage0, voltage1"):
        read_mat(path, "S:t,pitch,yaw")
    # by name: struct paths (list elements by index) and plain vectors
    run2 = read_mat(path, "S.time=time,S.signals.0.values=pitch,S.signals.1.values=yaw,v0=voltage0,v1=voltage1")
    np.testing.assert_array_equal(run2.data["pitch"].to_numpy(), X[3])
    np.testing.assert_array_equal(run2.data["voltage1"].to_numpy(), X[4])
    with pytest.raises(InputError, match=r"S.signals has no field '5'"):
        read_mat(path, "S.time=time,S.signals.5.values=pitch,S.signals.1.values=yaw,v0=voltage0,v1=voltage1")


def test_named_vectors(tmp_path):
    X = pd_2dof(600)
    v = {"t": X[0], "pitch": X[3], "yaw": X[6], "voltage0": X[1], "voltage1": X[4], "notes": "x"}
    run = read_mat(save(tmp_path / "v.mat", v))  # canonical names need no mapping
    np.testing.assert_array_equal(run.data["voltage1"].to_numpy(), X[4])
    w = {"clock": X[0], "theta_deg": np.degrees(X[3]), "psi": X[6], "vp": X[1], "vy": X[4]}
    run2 = read_mat(save(tmp_path / "w.mat", w), "clock=time,theta_deg=pitch[deg],psi=yaw,vp=voltage0,vy=voltage1")
    np.testing.assert_allclose(run2.data["pitch"].to_numpy(), X[3], atol=1e-14)


def test_mat_errors(tmp_path):
    p = tmp_path / "e.mat"
    p.write_bytes(b"")
    with pytest.raises(LogFormatError, match="empty"):
        read_mat(p)
    p.write_bytes(b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(512, b" ") + b"\x89HDF\r\n\x1a\n" + bytes(600))
    with pytest.raises(LogFormatError, match=r"v7\.3 \(HDF5\).*save\(file, '-v7'\)"):
        read_run(p)
    X = pd_2dof(300)
    save(p, {"a": X, "b": X})
    with pytest.raises(LogFormatError, match="several variables fit a preset"):
        read_mat(p)
    with pytest.raises(InputError, match=r"no variable 'A'; did you mean 'a'\?"):
        read_mat(p, "A:t,voltage0,pitch_ref,pitch,voltage1,yaw_ref,yaw")
    with pytest.raises(InputError, match="describes 11 rows but no variable has 11"):
        read_mat(p, "quanser-open-loop-11")
    save(p, {"junk": np.arange(12.0).reshape(3, 4)})
    with pytest.raises(LogFormatError, match=r"cannot tell which variable.*junk \(3x4 float64\).*--map"):
        read_mat(p)
    X[0, 100:] = X[0, 100:][::-1]  # time row wrong
    save(p, {"d": X})
    with pytest.raises(InputError, match="time goes backwards at .* is the time row/column right"):
        read_mat(p)


@pytest.mark.parametrize("compress", [False, True])
@pytest.mark.parametrize("frac", [0.25, 0.5, 0.9])
def test_truncated_mat_is_a_pipeline_error(tmp_path, compress, frac):
    raw = io.BytesIO()
    sio.savemat(raw, {"data": pd_2dof(2000)}, do_compression=compress)
    p = tmp_path / "cut.mat"
    p.write_bytes(raw.getvalue()[: int(len(raw.getvalue()) * frac)])
    with pytest.raises(LogFormatError, match="damaged or truncated"):
        read_run(p)


# ----------------------------------------------------------------------------- validate_run policy
def draft(n: int = 1000, **cols) -> Run:
    t = cols.pop("t", np.arange(n) / FS)
    base = {"pitch": 0.1 * np.sin(t), "yaw": 0.2 * t, "voltage0": np.full(n, 2.0), "voltage1": np.full(n, -1.0)}
    base.update(cols)
    return Run(pd.DataFrame(base, index=pd.Index(t, name="time")), RunMeta(sample_rate=float("nan"), source="test"))


def test_validate_clean_run_only_derives_rates():
    run = validate_run(draft())
    assert list(run.data.columns) == ["pitch", "yaw", "pitch_rate", "yaw_rate", "voltage0", "voltage1"]
    assert run.meta.sample_rate == FS
    np.testing.assert_allclose(run.data["yaw_rate"], 0.2, atol=1e-9)
    assert len(run.warnings) == 2
    with pytest.raises(MissingSignalError, match="pitch_rate, yaw_rate"):
        validate_run(draft(), derive_rates=False)


def test_validate_time_repairs_and_refusals():
    t = np.arange(1000) / FS
    t2 = t.copy()
    t2[[10, 11]] = t2[[11, 10]]  # one swapped pair: sorted
    run = validate_run(draft(t=t2))
    assert np.all(np.diff(run.t) > 0) and any("out of order at 1 step" in w for w in run.warnings)
    d = draft()
    dup = pd.concat([d.data.iloc[:500], d.data.iloc[499:]])  # one identical duplicate row
    run = validate_run(Run(dup, d.meta))
    assert len(run.data) == 1000 and any("identical duplicate rows" in w for w in run.warnings)
    t3 = np.round(t, 2)  # 10 ms stamps at 500 Hz: most stamps repeat with other values
    with pytest.raises(InputError, match="time repeats at .* too coarse"):
        validate_run(draft(t=t3, pitch=np.sin(t)))
    t4 = t.copy()
    t4[5] = np.nan
    run = validate_run(draft(t=t4))  # the row goes, and the one-sample hole is resampled over
    assert len(run.data) == 1000 and any("dropped 1 sample(s) with NaN/inf time" in w for w in run.warnings)
    assert run.meta.extra["resample"]["method"] == "linear"
    with pytest.raises(LogFormatError, match="no samples"):
        validate_run(Run(d.data.iloc[:0], d.meta))
    with pytest.raises(LogFormatError, match="at least 2"):
        validate_run(Run(d.data.iloc[:1], d.meta))


def test_validate_nonfinite_values():
    p = 0.1 * np.sin(np.arange(1000) / FS)
    q = p.copy()
    q[[100, 500]] = [np.nan, np.inf]
    run = validate_run(draft(pitch=q))
    np.testing.assert_allclose(run.data["pitch"].to_numpy(), p, atol=1e-6)
    assert any("pitch: 2 NaN/inf sample(s) linearly interpolated" in w for w in run.warnings)
    q[:50] = np.nan
    with pytest.raises(InputError, match=r"pitch is NaN/inf at 52 of 1000 samples \(5\.2 %"):
        validate_run(draft(pitch=q))
    run = validate_run(draft(speed0=np.full(1000, np.nan)))  # optional and empty: dropped
    assert "speed0" not in run.data and any("dropped speed0" in w for w in run.warnings)


@pytest.mark.parametrize(
    "signal, value, hint",
    [
        ("pitch", 57.3, r"\[deg\]"),
        ("pitch", 1440.0, r"\[counts:2880\]"),
        ("yaw", 720.0, r"\[deg\]"),
        ("voltage0", 12000.0, r"\[mV\]"),
        ("current0", 450.0, r"\[mA\]"),
        ("speed0", 3000.0, r"\[rpm\]"),
        ("pitch_rate", 120.0, r"\[deg/s\]"),
        ("voltage1", 1e9, "check the mapping"),
    ],
)
def test_validate_absurd_units(signal, value, hint):
    n = 1000
    col = np.zeros(n)
    col[n // 2] = value
    with pytest.raises(InputError, match=re.escape(f"{signal} reaches {value:.4g}") + f".*{hint}"):
        validate_run(draft(**{signal: col}))


def test_validate_resamples_uneven_time_and_flags_silent_motor():
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0, 2, 1000))
    run = validate_run(draft(t=t, pitch=np.sin(t), speed1=np.zeros(1000), voltage1=np.full(1000, 16.0)))
    assert run.meta.extra["resample"]["method"] == "linear"
    assert any("non-uniform sample times" in w for w in run.warnings)
    assert any("voltage1 is 16 V (median) but speed1 stays below 1 rad/s" in w for w in run.warnings)


# ----------------------------------------------------------------------------- aero2 ingest
def test_ingest_cli_mat_to_mcap(tmp_path, capsys):
    X = pd_2dof(1500)
    src = save(tmp_path / "pd.mat", {"DataPDControl": X})
    out = tmp_path / "run.mcap"
    rc = main(["ingest", str(src), "--out", str(out), "--labels", "blades=1,0,gamma=0.25,0,onset=1.5", "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    summary = json.loads(cap.out)
    assert summary["samples"] == 1500 and summary["mapping"] == "preset quanser-pd-2dof"
    assert "derived from pitch" in cap.err  # warnings on stderr
    back = read_run(out)
    np.testing.assert_array_equal(back.data["pitch"].to_numpy(), X[3])
    assert back.labels == FaultLabels(blades=(1, 0), gamma=(0.25, 0.0), onset=1.5)
    assert any("derived" in w for w in back.meta.extra["ingest_warnings"])
    # explicit preset, JSON labels, human-readable line
    rc = main(
        [
            "ingest",
            str(src),
            "--out",
            str(tmp_path / "b.mcap"),
            "--map",
            "quanser-pd-2dof",
            "--labels",
            '{"blades": [0, 2], "gamma": [0, 0.5]}',
        ]
    )
    cap = capsys.readouterr()
    assert rc == 0 and cap.out.startswith(f"wrote {tmp_path / 'b.mcap'}: 1500 samples x 8 signals at 500 Hz")
    assert read_run(tmp_path / "b.mcap").labels.location == "motor1"


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--map", "quanser-pd-2dfo"], "did you mean 'quanser-pd-2dof'"),
        (["--labels", "blades=1"], "blades needs two values"),
        (["--labels", "colour=red"], "unknown key 'colour'"),
        (["--labels", "blades=9,0"], "blades must be 0-8"),
        (["--labels", "{bad json"], "not valid JSON"),
        (["--map", "data:t,pitch,pitch"], "pitch is mapped twice"),
        (["--out", "o.txt"], "cannot tell the output format"),
    ],
)
def test_ingest_cli_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, msg):
    src = save(tmp_path / "pd.mat", {"data": pd_2dof(200)})
    out = tmp_path / "o.mcap"
    rc = main(["ingest", str(src), "--out", str(out), *argv])  # a second --out wins
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("aero2 ingest: error:") and msg in err[0]
    assert not out.exists()


def test_ingest_cli_refuses_bad_files(tmp_path, capsys):
    src = save(tmp_path / "pd.mat", {"data": pd_2dof(200)})
    csv = tmp_path / "run.csv"
    assert main(["ingest", str(src), "--out", str(csv)]) == 0
    capsys.readouterr()
    bad = tmp_path / "x.mat"
    bad.write_bytes(b"MATLAB 5.0 MAT-file" + bytes(200))
    assert main(["ingest", str(bad), "--out", str(tmp_path / "o.mcap")]) == 2
    assert main(["ingest", str(tmp_path / "missing.mat"), "--out", str(tmp_path / "o.mcap")]) == 2
    assert main(["ingest", str(csv), "--out", str(csv)]) == 2
    errs = capsys.readouterr().err.strip().splitlines()
    assert len(errs) == 3 and all(e.startswith("aero2 ingest: error:") for e in errs)
    assert "damaged or truncated MAT file" in errs[0] and "no such file" in errs[1]
    assert "is the input file" in errs[2]
