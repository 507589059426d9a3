"""In a fresh clone (no real logs beside it) every test that needs a real log skips and says why."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _files_asking_for_real_logs() -> list[str]:
    """The test files that name a real-log fixture: a test can only ask for one by its name (collecting
    only these, not all ~60 modules, saves their imports; ``_only_real_logs`` keeps their real-log tests)."""
    return [
        str(p.relative_to(ROOT))
        for p in sorted((ROOT / "tests").glob("test_*.py"))
        if re.search(r"\breal_logs?\b", p.read_text(encoding="utf-8"))
    ]


@pytest.mark.slow
def test_real_log_tests_skip_with_the_reason(tmp_path):
    files = _files_asking_for_real_logs()
    assert "tests/test_calibrate_real.py" in files and "tests/test_real_logs.py" in files
    env = {
        **os.environ,
        "AERO2_REAL_LOGS": str(tmp_path / "absent"),
        "PYTHONPATH": f"{ROOT / 'tests'}{os.pathsep}{ROOT}",
    }
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "_only_real_logs", "-p", "no:cacheprovider", "-rs", *files],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    out = proc.stdout
    assert proc.returncode == 0, out + proc.stderr
    skipped = int(re.search(r"(\d+) skipped", out).group(1))
    assert skipped >= 10 and " passed" not in out and " failed" not in out, out
    lines = [ln for ln in out.splitlines() if ln.startswith("SKIPPED")]
    assert len(lines) >= 1, out  # -rs (pyproject's addopts) lists them, grouped by reason
    for ln in lines:
        assert "the real Aero 2 logs are not here" in ln and "AERO2_REAL_LOGS" in ln, ln
