"""``aero2 diagnose`` on a 60 s, 500 Hz MCAP log as a whole process, beside the mcap library's bare iteration
of the same file in a process of its own, in the same run.

Figures (issue 13 targets in brackets), each the best of ``--repeat`` processes, wall and CPU time (user +
system of the process; on a loaded machine the wall time also counts the waits for a core):

* ``python -m pipeline.cli diagnose LOG`` (start-up, reading, the healthy reference, the estimate) [<= 1.0 s
  wall, faster than the bare iteration];
* ``python -c "for _ in make_reader(f).iter_messages(): pass"`` (imports included): the mcap library alone.

With ``--base DIR`` (another source tree, e.g. ``git archive main | tar -x -C DIR``) that tree's diagnose is timed
too, the two in turn, and the ratio printed.

Run: ``python bench/bench_diagnose.py [--repeat 3] [--seconds 60] [--log FILE] [--base DIR]`` (default: a simulated
run with a blade break at half time, written to a temporary MCAP file).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_BARE = "import sys\nfrom mcap.reader import make_reader\nwith open(sys.argv[1], 'rb') as f:\n" + (
    "    for _ in make_reader(f).iter_messages():\n        pass\n"
)


def process(cmd: list[str], repeat: int, tree: Path = ROOT) -> tuple[float, float]:
    """(best wall, best CPU) [s] of ``repeat`` runs of ``cmd`` (``tree``'s packages first on the path)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    walls, cpus = [], []
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=tree, env=env)
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return min(walls), min(cpus)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--log", type=Path, help="an MCAP log to diagnose instead of a simulated one")
    ap.add_argument("--base", type=Path, help="also time another source tree's diagnose (e.g. main's), in turn")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = a.log
        if log is None:
            log = Path(tmp) / "run.mcap"
            sim = [sys.executable, "-m", "pipeline.cli", "simulate", "--out", str(log), "--duration", str(a.seconds)]
            subprocess.run(sim + ["--blades", "1,0", "--onset", str(a.seconds / 2)], check=True, capture_output=True,
                           cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
        diag = [sys.executable, "-m", "pipeline.cli", "diagnose", str(log.resolve())]
        trees = [ROOT] + ([a.base.resolve()] if a.base else [])
        for tree in trees:
            process(diag, 1, tree)  # warm-up (numba's cache)
        load0 = os.getloadavg()[0]
        times: dict = {tree: [] for tree in trees}
        for _ in range(a.repeat):  # the trees in turn, so that a change of load touches both
            for tree in trees:
                times[tree].append(process(diag, 1, tree))
        d_wall, d_cpu = (min(x) for x in zip(*times[ROOT]))
        b_wall, b_cpu = process([sys.executable, "-c", _BARE, str(log)], a.repeat)
        load1 = os.getloadavg()[0]
    ok = lambda good: "OK" if good else "MISSED"  # noqa: E731
    name = log.name if a.log else f"simulated {a.seconds:g} s, 500 Hz, MCAP"
    print(f"log: {name} (load average {load0:.1f} -> {load1:.1f})")
    print(f"aero2 diagnose : wall {d_wall:.2f} s, CPU {d_cpu:.2f} s (target <= 1.0 s): {ok(d_wall <= 1.0)}")
    if a.base:
        o_wall, o_cpu = (min(x) for x in zip(*times[a.base.resolve()]))
        print(f"base tree      : wall {o_wall:.2f} s, CPU {o_cpu:.2f} s ({a.base}); this / base: wall "
              f"{d_wall / o_wall:.2f}, CPU {d_cpu / o_cpu:.2f}")  # fmt: skip
    print(f"bare iteration : wall {b_wall:.2f} s, CPU {b_cpu:.2f} s (mcap library, whole process)")
    print(f"diagnose / bare: wall {d_wall / b_wall:.2f}, CPU {d_cpu / b_cpu:.2f} (target < 1): {ok(d_wall < b_wall)}")


if __name__ == "__main__":
    main()
