"""docs/api.md runs as written: every ```python block, in order, in one namespace, in a temporary folder."""

import os
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"


@pytest.mark.slow
def test_api_tour_runs(tmp_path, monkeypatch, real_dir_or_none):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) >= 5
    work = tmp_path / "project"  # run as a user does, from the project folder: ../shared/real beside it
    work.mkdir()
    if real_dir_or_none is not None:
        (tmp_path / "shared").mkdir()
        (tmp_path / "shared" / "real").symlink_to(real_dir_or_none)
    monkeypatch.chdir(work)
    namespace: dict = {}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{DOC.name} block {i + 1}", "exec"), namespace)  # noqa: S102
    assert Path("loe.mcap").is_file() and os.path.getsize("loe.mcap") > 0
