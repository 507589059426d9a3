"""The code base stays lint- and format-clean (ruff, configured in pyproject.toml) and its rooms small."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ruff(*args: str) -> subprocess.CompletedProcess:
    exe = shutil.which("ruff")
    cmd = [exe, *args] if exe else [sys.executable, "-m", "ruff", *args]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)


@pytest.mark.parametrize("args", [("check", "."), ("format", "--check", ".")], ids=["lint", "format"])
def test_ruff_clean(args):
    res = _ruff(*args)
    assert res.returncode == 0, res.stdout + res.stderr


def test_no_module_over_650_lines():
    big = {
        str(p.relative_to(ROOT)): n
        for pkg in ("aero2sim", "pipeline")
        for p in (ROOT / pkg).rglob("*.py")
        if (n := len(p.read_text().splitlines())) > 650
    }
    assert not big, big


def _imports(path: Path) -> set[str]:
    import ast

    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_layers_import_downwards_only():
    """aero2sim never imports pipeline; no library module imports the CLI layer (pipeline.commands)."""
    up = []
    for p in (ROOT / "aero2sim").rglob("*.py"):
        up += [f"{p.relative_to(ROOT)}: {m}" for m in _imports(p) if m.split(".")[0] == "pipeline"]
    for p in (ROOT / "pipeline").rglob("*.py"):
        if "commands" in p.parts or p.name == "cli.py":
            continue
        up += [f"{p.relative_to(ROOT)}: {m}" for m in _imports(p) if m.startswith("pipeline.commands")]
        text = p.read_text()
        up += [
            f"{p.relative_to(ROOT)}: relative import of commands"
            for line in text.splitlines()
            if line.lstrip().startswith("from .") and ".commands" in line
        ]
    assert not up, up


def test_cli_start_imports_nothing_heavy():
    """``aero2 --help`` builds every parser without scipy, pandas, python-control, sklearn or matplotlib."""
    code = (
        "import sys, pipeline.cli as c; c.build_parser(); "
        "print(sorted(m for m in ('scipy', 'pandas', 'control', 'sklearn', 'matplotlib', 'pyarrow', 'mcap') "
        "if m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]", res.stdout
