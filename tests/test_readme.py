"""Every command of the README and of docs/quickstart.md runs as written from a fresh clone.

The ``aero2`` lines run in process, in the page's order, in a directory holding only what a
clone holds that they read (``data/samples``), with short run lengths where a flag allows
(``tests/_doc_commands.py``). Each must exit 0 with no traceback and no RuntimeWarning. The
README's ``dvc repro --quiet`` runs in a copy of the project (shorter runs through
``params.yaml``, Fig. 7's at 18 s, numba's cache of the kernel copied beside it), and must not end
with dvc's ``dvc push`` hint: there is no remote.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from _doc_commands import ROOT, commands, fresh_clone, run_aero2, short_duration

README = ROOT / "README.md"
QUICKSTART = ROOT / "docs" / "quickstart.md"


def _split_and(argv: list[str]) -> list[list[str]]:
    out, cur = [], []
    for tok in argv:
        if tok == "&&":
            out.append(cur)
            cur = []
        else:
            cur.append(tok)
    return [*out, cur]


def _extras() -> set[str]:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = text.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    return set(re.findall(r"^(\w+)\s*=", section, re.M))


def _run_page(page: Path, tmp_path, monkeypatch, capsys) -> list[tuple[str, str]]:
    """Run the page's commands; return (aero2 line, its stdout) per line run. pip lines are checked, not
    run (no network)."""
    monkeypatch.chdir(fresh_clone(tmp_path))
    ran = []
    for line in commands(page):
        for argv in _split_and(line):
            head = argv[0]
            if head == "aero2":
                rc, out, err, runtime = run_aero2(argv, capsys)
                assert rc == 0, f"{' '.join(argv)} -> exit {rc}: {err}"
                assert "Traceback" not in err, err
                assert not runtime, f"{' '.join(argv)}: {[str(w.message) for w in runtime]}"
                if argv[1] == "calibrate" and "--validate" not in argv:  # never silent for half a minute
                    assert "aero2 calibrate: fitting the plant on" in err and "fitted in" in err, err
                    assert "higher is better" in out, out
                ran.append((" ".join(argv), out))
            elif head == "pip":
                assert argv[:3] == ["pip", "install", "-e"], argv
                extras = re.fullmatch(r"\.(?:\[([\w,]+)\])?", argv[3])
                assert extras, argv
                assert set(filter(None, (extras.group(1) or "").split(","))) <= _extras(), argv
            elif argv[:3] == ["python", "-m", "pytest"] or head in ("dvc", "git", "cd"):
                pass  # the suite itself; dvc: test_dvc_repro_quietly; git/cd: the clone itself
            else:
                raise AssertionError(f"{page.name}: a command this test does not know how to check: {argv}")
    return ran


@pytest.mark.slow
def test_readme_commands_run_as_written(tmp_path, monkeypatch, capsys):
    ran = _run_page(README, tmp_path, monkeypatch, capsys)
    assert len(ran) >= 14  # every aero2 example, not a silent subset
    for out in ("run.mcap", "diag.mcap", "report.html", "quanser.mcap", "lab.mcap", "rig.yaml", "cal.html"):
        assert Path(out).is_file(), out
    assert len(list(Path("train").iterdir())) == 3


@pytest.mark.slow
def test_quickstart_is_five_commands_that_run(tmp_path, monkeypatch, capsys):
    cmds = [c for line in commands(QUICKSTART) for c in _split_and(line) if c[0] not in ("git", "cd")]
    assert len(cmds) == 5, cmds
    ran = dict(_run_page(QUICKSTART, tmp_path, monkeypatch, capsys))
    assert list(ran)[-1].startswith("aero2 diagnose")
    quoted = re.search(r"```text\n(.*?)\n```", QUICKSTART.read_text(encoding="utf-8"), re.S).group(1)
    assert ran["aero2 diagnose quanser.mcap"].splitlines()[0] == quoted  # the page says what it prints


def test_readme_examples_read_the_committed_samples():
    """The files the examples read exist in git's tree (data/samples is not a DVC output)."""
    used = {t for line in commands(README) + commands(QUICKSTART) for t in line if t.startswith("data/samples/")}
    assert used, "the README should show the sample logs"
    for t in used:
        assert (ROOT / t).is_file(), t
    ignored = (ROOT / "data" / ".gitignore").read_text().split()
    assert "/samples" not in ignored and not any(t.startswith("/samples") for t in ignored)


@pytest.mark.slow
def test_dvc_repro_quietly(tmp_path):
    """``dvc repro --quiet`` in a copy of the project: every stage runs, no ``dvc push`` hint."""
    pytest.importorskip("dvc", reason="dvc is in the 'pipeline' extra: pip install -e '.[dev,pipeline]'")
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    files = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")
    copy = tmp_path / "project"
    for f in filter(None, files):
        src = ROOT / os.fsdecode(f)
        if src.is_file():
            (copy / os.fsdecode(f)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, copy / os.fsdecode(f))
    params = copy / "params.yaml"
    text = re.sub(r"duration: \d+", "duration: 3", params.read_text())
    # the detection table: two healthy runs of 20 s (its faulty runs need > 45 s; the stage's own test has them)
    text = re.sub(
        r"(?ms)^detection:.*?(?=^\S)", "detection:\n  healthy: 2\n  faulty: 0\n  seed: 7\n  duration: 20\n", text
    )
    # the classifier's sets: enough runs for every class and the 3-fold CV, not the 700 of the real pipeline
    train = re.search(r"(?ms)^train:.*?(?=^\S|\Z)", text).group(0)
    small = re.sub(
        r"runs: \d+", "runs: 60", re.sub(r"heldout: \d+", "heldout: 20", re.sub(r"healthy: \d+", "healthy: 10", train))
    )
    text = text.replace(train, small)
    params.write_text(text)
    # Fig. 7's two runs at the README test's 18 s, not 60 s (its cmd has no duration parameter)
    stages = copy / "dvc.yaml"
    fig7 = "aero2 simulate --scenario fig7 --out data/fig7"
    assert fig7 in stages.read_text(), "dvc.yaml's fig7 stage changed: shorten its runs here again"
    stages.write_text(stages.read_text().replace(fig7, f"{fig7} --duration {short_duration(fig7.split())}"))
    # numba's cache of the compiled kernel, as this checkout holds it (the suite's earlier tests compiled it):
    # the copy then loads the loop instead of compiling it again (~20 s of CPU); numba checks each entry
    # against its source file's size and time (copy2 keeps them) and compiles afresh where they differ
    for cached in ROOT.glob("aero2sim/**/__pycache__/*.nb[ic]"):
        target = copy / cached.relative_to(ROOT)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(cached, target)
    bin_dir = tmp_path / "bin"  # `aero2` of this checkout, whatever is installed
    bin_dir.mkdir()
    shim = bin_dir / "aero2"
    shim.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m pipeline.cli "$@"\n')
    shim.chmod(0o755)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", "PYTHONPATH": str(copy)}
    git = ["git", "-c", "user.email=test@example.org", "-c", "user.name=test"]
    for cmd in (["init", "-q"], ["add", "-A"], ["commit", "-qm", "copy"]):
        subprocess.run([*git, *cmd], cwd=copy, check=True, env=env)
    dvc = [sys.executable, "-m", "dvc"]
    proc = subprocess.run([*dvc, "repro", "--quiet"], cwd=copy, capture_output=True, text=True, env=env)
    said = proc.stdout + proc.stderr
    assert proc.returncode == 0, said
    assert "dvc push" not in said and "remote storage" not in said
    assert "report -> reports/index.html" in proc.stdout  # the stages' own lines still show
    assert (copy / "reports" / "index.html").is_file()
