"""The shell commands of a Markdown page, run as a newcomer would run them (``tests/test_readme.py``).

:func:`commands` takes every line of the page's ```` ```bash ```` blocks; :func:`run_aero2` runs an
``aero2 ...`` line in process through :func:`pipeline.cli.main`, as written except for run lengths:
``--duration`` (added to ``aero2 simulate`` where absent) becomes :func:`short_duration` and
``--runs`` becomes 3, which only a flag allows. Everything else -- paths, options, order -- is the
page's.
"""

from __future__ import annotations

import re
import shlex
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_BLOCK = re.compile(r"```bash\n(.*?)```", re.S)


def commands(page: Path) -> list[list[str]]:
    """Every command of the page's bash blocks, split as the shell would (comments dropped)."""
    out = []
    for block in _BLOCK.findall(page.read_text(encoding="utf-8")):
        for line in block.splitlines():
            argv = shlex.split(line, comments=True)
            if argv:
                out.append(argv)
    return out


def short_duration(argv: list[str]) -> str:
    """Run length for a simulate command: 3 s, or 3 s past its fault onset; Fig. 7's 18 s (its fault at 10 s,
    and the report's Fig. 7 findings read the runs from 15 s on: a shorter run leaves them no samples)."""
    if "fig7" in argv:
        return "18"
    onset = float(argv[argv.index("--onset") + 1]) if "--onset" in argv else 0.0
    return f"{onset + 3.0:g}"


def shortened(argv: list[str]) -> list[str]:
    """``argv`` (without the leading ``aero2``) with short ``--duration`` and ``--runs``."""
    args = list(argv[1:])
    if args and args[0] == "simulate":
        if "--duration" in args:
            args[args.index("--duration") + 1] = short_duration(argv)
        else:
            args += ["--duration", short_duration(argv)]
    if "--runs" in args:
        args[args.index("--runs") + 1] = "3"
    return args


def run_aero2(argv: list[str], capsys) -> tuple[int, str, str, list]:
    """Run one ``aero2`` command line in process: (exit code, stdout, stderr, RuntimeWarnings raised)."""
    from pipeline.cli import main

    assert argv[0] == "aero2", argv
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = main(shortened(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err, [w for w in caught if issubclass(w.category, RuntimeWarning)]


def fresh_clone(tmp_path: Path) -> Path:
    """A working directory holding what a fresh clone holds that the commands read: ``data/samples``."""
    work = tmp_path / "clone"
    (work / "data").mkdir(parents=True)
    (work / "data" / "samples").symlink_to(ROOT / "data" / "samples", target_is_directory=True)
    return work
