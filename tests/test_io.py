"""Output files: an unwritable or impossible ``--out`` names the target (never the hidden temp file),
is refused before the work, and leaves nothing behind."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from pipeline import _io
from pipeline._io import atomic_write, check_writable
from pipeline.cli import main
from pipeline.errors import InputError


def _unwritable_dir(tmp_path: Path) -> Path:
    """A directory this process cannot create files in (root ignores modes: then /sys, if it refuses)."""
    if os.geteuid() != 0:
        d = tmp_path / "ro"
        d.mkdir()
        d.chmod(0o555)
        return d
    d = Path("/sys")
    try:
        fd, p = tempfile.mkstemp(dir=d)
    except OSError:
        return d
    os.close(fd)
    os.unlink(p)
    pytest.skip("no directory here refuses writes to this (root) process")


def test_an_unwritable_out_directory_names_the_target(tmp_path, capsys):
    d = _unwritable_dir(tmp_path)
    target = d / "run.mcap"
    assert main(["simulate", "--out", str(target), "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"aero2 simulate: error: Permission denied: {target}"]
    assert ".tmp" not in err[0]


def test_atomic_write_names_the_target_when_the_temp_file_cannot_be_made(tmp_path, monkeypatch):
    def refuse(*a, dir=None, **k):
        raise PermissionError(13, "Permission denied", os.path.join(dir, ".run.mcap.x1y2.tmp"))

    monkeypatch.setattr(_io.tempfile, "mkstemp", refuse)
    target = tmp_path / "run.mcap"
    with pytest.raises(PermissionError) as e, atomic_write(target) as f:
        f.write(b"x")
    assert e.value.filename == str(target) and e.value.strerror == "Permission denied"
    with pytest.raises(PermissionError) as e:
        check_writable(target)
    assert e.value.filename == str(target)


def test_a_file_where_a_directory_should_be(tmp_path, capsys):
    (tmp_path / "afile").write_text("")
    for out in (tmp_path / "afile" / "run.mcap", tmp_path / "afile" / "sub" / "run.mcap"):
        assert main(["simulate", "--out", str(out), "--duration", "1"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"aero2 simulate: error: cannot write {out}: {tmp_path / 'afile'} is a file, not a directory"]
        with pytest.raises(InputError, match="is a file, not a directory"), atomic_write(out) as f:
            f.write(b"x")


def test_the_output_is_checked_before_the_work(tmp_path, capsys, monkeypatch):
    """calibrate would fail on --report only after a long fit; it refuses at once, with nothing written."""
    import pipeline.calibration as cal

    monkeypatch.setattr(cal, "RigCalibrator", None)  # reaching the fit would be a TypeError (a bug)
    (tmp_path / "afile").write_text("")
    log = tmp_path / "log.csv"
    log.write_text("time,pitch,yaw,voltage0,voltage1\n0,0,0,0,0\n0.002,0,0,0,0\n")
    argv = ["calibrate", str(log), "--out", str(tmp_path / "rig.yaml"), "--report", str(tmp_path / "afile" / "r.html")]
    assert main(argv) == 2
    assert "is a file, not a directory" in capsys.readouterr().err
    assert not (tmp_path / "rig.yaml").exists()


def test_check_writable_leaves_nothing_behind(tmp_path):
    target = tmp_path / "new" / "deeper" / "x.parquet"
    assert check_writable(target) == target
    assert list(tmp_path.iterdir()) == []  # no directory made, no probe left
    (tmp_path / "d").mkdir()
    with pytest.raises(InputError, match="is a directory"):
        check_writable(tmp_path / "d")
