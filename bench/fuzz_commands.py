"""Fuzz every ``aero2`` command that reads a log: ``--cases`` mutated files (default 10,000), in process.

The commands take turns (``info``, ``diagnose``, ``features``, ``calibrate``, ``report``); each case
writes one mutated seed file (MCAP, MAT, CSV; a feature table for ``report``) and runs
``pipeline.cli.main`` on it with one of the command's option sets, then checks: exit 0 or 2, no
traceback, no hang (a watchdog per case), on exit 2 one error line and no output file, on exit 0
exactly the outputs asked for (``tests/_fuzz_commands.py``). Prints per command the cases, exit
codes, RuntimeWarnings and time, then every failing case (exit status 1 if any).

Run: ``python bench/fuzz_commands.py [--cases 10000] [--seed 0]`` (5-6 min per 10,000 cases on one
core; 9 min with the machine shared).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from _fuzz_commands import COMMANDS, cases, run_case  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    exits: dict[str, Counter] = defaultdict(Counter)
    warned: dict[str, Counter] = defaultdict(Counter)
    spent: Counter = Counter()
    failures = []
    t0 = time.perf_counter()
    for i, case in enumerate(cases(args.cases, seed=args.seed)):
        t = time.perf_counter()
        try:
            out = run_case(case)
        except AssertionError as e:
            failures.append(str(e))
            exits[case.command]["fail"] += 1
        else:
            exits[case.command][out.rc] += 1
            for w in out.warnings:
                warned[case.command][w] += 1
        spent[case.command] += time.perf_counter() - t
        if (i + 1) % 1000 == 0:
            print(f"{i + 1} cases, {len(failures)} failing, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    print(f"{args.cases} cases (seed {args.seed}) in {time.perf_counter() - t0:.0f} s")
    print(f"{'command':10s} {'cases':>6s} {'exit 0':>7s} {'exit 2':>7s} {'failing':>8s} {'warned':>7s} {'ms/case':>8s}")
    for cmd in COMMANDS:
        n = sum(exits[cmd].values())
        print(
            f"{cmd:10s} {n:6d} {exits[cmd][0]:7d} {exits[cmd][2]:7d} {exits[cmd]['fail']:8d} "
            f"{sum(warned[cmd].values()):7d} {1e3 * spent[cmd] / max(n, 1):8.1f}"
        )
    for cmd in COMMANDS:
        for w, k in warned[cmd].most_common(5):
            print(f"  {cmd}: {k} x RuntimeWarning {w}")
    for f in failures[:50]:
        print("FAIL", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
