"""``aero2 diagnose --json`` of this tree against another tree's on the same logs: every number within a
relative tolerance, everything else equal (the check that a speed-up left the diagnosis as it was).

Run: ``python bench/compare_diagnose.py --base DIR LOG [LOG ...] [--rtol 1e-9] [--predict]``.
``DIR`` is a source tree of the project (e.g. ``git archive main | tar -x -C /tmp/base``); each log is
diagnosed by a fresh ``python -m pipeline.cli diagnose LOG --json`` with ``PYTHONPATH`` set to that tree
and to this one. ``--predict`` also compares ``aero2 predict LOG --json``; ``--cache DIR`` keeps the base tree's outputs
(a log is named by its file name there). Prints one line per log and
command (the largest relative difference of any number) and exits 1 if any differs beyond ``--rtol``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def output(tree: Path, args: list[str], cache: Path | None = None) -> object:
    """The JSON ``python -m pipeline.cli ARGS`` prints with ``tree``'s packages imported (the tree's own
    path in it written ``<tree>``); kept in ``cache`` (a directory) if given and read from it if there."""
    if cache is not None:
        key = cache / ("_".join(Path(x).name for x in args) + ".json")
        if key.exists():
            return json.loads(key.read_text())
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", *args], capture_output=True, text=True, cwd=tree, env=env
    )
    if done.returncode != 0:
        raise SystemExit(f"{tree}: {' '.join(args)} failed ({done.returncode}): {done.stderr.strip()[-400:]}")
    text = done.stdout.replace(str(tree), "<tree>")
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
        key.write_text(text)
    return json.loads(text)


_WORST: list = [(0.0, "", 0.0, 0.0)]  # the largest relative difference seen: (rel, where, a, b)


def differences(a, b, path: str = "") -> tuple[float, list[str]]:
    """(largest relative difference of any number, the places where anything else differs) of two JSON values."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
        return 0.0, [] if a == b else [f"{path}: {a!r} != {b!r}"]
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) or math.isnan(b):
            return 0.0, [] if math.isnan(a) and math.isnan(b) else [f"{path}: {a!r} != {b!r}"]
        if a == b:
            return 0.0, []
        rel = abs(a - b) / max(abs(a), abs(b))
        _WORST[0] = max(_WORST[0], (rel, path, a, b))
        return rel, []
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return 0.0, [f"{path}: {len(a)} items != {len(b)}"]
        items = [differences(x, y, f"{path}[{i}]") for i, (x, y) in enumerate(zip(a, b))]
    elif isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return 0.0, [f"{path}: keys {sorted(a)} != {sorted(b)}"]
        items = [differences(a[k], b[k], f"{path}.{k}") for k in a]
    else:
        return 0.0, [f"{path}: {type(a).__name__} != {type(b).__name__}"]
    return max((r for r, _ in items), default=0.0), [m for _, ms in items for m in ms]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, required=True, help="the source tree to compare with")
    ap.add_argument("logs", nargs="+", type=Path)
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--predict", action="store_true", help="also compare aero2 predict --json")
    ap.add_argument("--cache", type=Path, help="keep the base tree's outputs here (and reuse them)")
    a = ap.parse_args()
    commands = [["diagnose"]] + ([["predict"]] if a.predict else [])
    bad = False
    for log in a.logs:
        for cmd in commands:
            args = [*cmd, str(log.resolve()), "--json"]
            _WORST[0] = (0.0, "", 0.0, 0.0)
            rel, other = differences(output(a.base.resolve(), args, a.cache), output(ROOT, args))
            ok = rel <= a.rtol and not other
            bad |= not ok
            where = f" at {_WORST[0][1]} ({_WORST[0][2]!r} vs {_WORST[0][3]!r})" if rel else ""
            print(
                f"{'same' if ok else 'DIFFERENT'}  {cmd[0]:8s} {log.name}: largest relative difference {rel:.3g}{where}"
            )
            for m in other[:10]:
                print(f"    {m}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
