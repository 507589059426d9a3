"""Every ``aero2`` command that reads a log, run in process on mutated files (``tests/test_fuzz_commands.py``,
``bench/fuzz_commands.py``).

A case is (command, seed file, byte mutations, variant). :func:`run_case` writes the mutated file,
runs :func:`pipeline.cli.main` on it with the variant's options under a watchdog, and checks what a
user would see:

* the exit code is 0 or 2 (an exception escaping ``main`` is a traceback: the case fails);
* exit 2: nothing on stdout, the last stderr line is ``aero2 COMMAND: error: ...``, and no file in
  the output folder (no partial output, no temp file left);
* exit 0: every output the command was asked for exists, nothing else does, ``--json`` output
  parses;
* no hang: more than :data:`CASE_S` seconds fails the case.

RuntimeWarnings raised during a case are returned, each named by the project line that led to it
(:func:`where_in_project`; the caller decides what to do with them).
Commands and their variants: :data:`VARIANTS`. ``info``, ``diagnose``, ``features`` and
``calibrate`` read the log seeds of :mod:`_fuzz`; ``report`` reads a feature table, so its seeds
are a feature table of the paper's five conditions as Parquet and CSV (:func:`table_seeds`).
"""

from __future__ import annotations

import contextlib
import io
import json
import random
import shutil
import traceback
import warnings
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from _fuzz import mutate, random_ops, scratch, seeds, small_run, suffix, watchdog

from pipeline.cli import main

ROOT = Path(__file__).resolve().parents[1]
#: Watchdog per case [s]: far above the slowest clean case (a feature row, ~0.3 s)
CASE_S = 20.0
COMMANDS = ("info", "diagnose", "features", "calibrate", "report", "predict")


def _params_file() -> Path:
    """A parameter file for ``calibrate --validate`` (the default hardware constants, as calibrate writes them)."""
    from aero2sim.params import HardwareParams
    from pipeline.rigfile import write_rig_file

    p = scratch() / "seed-rig.yaml"
    if not p.is_file():
        write_rig_file(HardwareParams(), p)
    return p


#: command -> variants: (options before/after the file, outputs written into the case's folder)
VARIANTS: dict[str, list[tuple[list[str], list[str]]]] = {
    "info": [([], []), (["--json"], [])],
    "diagnose": [
        (["--json", "--write", "{out}/diag.mcap"], ["diag.mcap"]),
        ([], []),
        (["--write", "{out}/diag.csv"], ["diag.csv"]),
    ],
    "features": [
        (["--out", "{out}/features.parquet", "--workers", "1"], ["features.parquet"]),
        (["--out", "{out}/features.csv", "--workers", "1", "--no-estimator", "--json"], ["features.csv"]),
    ],
    "calibrate": [
        (["--out", "{out}/rig.yaml", "--json"], ["rig.yaml"]),
        (["--holdout", "0", "--out", "{out}/rig.yaml"], ["rig.yaml"]),
        (["--validate", "{log}", "--params", "{params}", "--json"], []),
    ],
    "report": [
        (["--out", "{out}/report.html", "--json"], ["report.html"]),
        (["--out", "{out}/report.html"], ["report.html"]),
    ],
    "predict": [(["--json"], []), ([], [])],  # the shipped model
}


@cache
def table_seeds() -> dict[str, tuple[bytes, str | None]]:
    """A feature table of the paper's five conditions (2 s runs, no estimator), as Parquet and CSV bytes."""
    from aero2sim.scenarios import paper_scenarios
    from aero2sim.simulation import simulate
    from pipeline.features import feature_table
    from pipeline.features.table_io import write_table
    from pipeline.run import runs_from_simulation

    runs = runs_from_simulation(simulate(paper_scenarios(duration=2.0), model="hardware"))
    df = feature_table(runs, [r.meta.scenario for r in runs], estimator=False)
    out = {}
    for ext in ("parquet", "csv"):
        p = scratch() / f"seed-features.{ext}"
        write_table(df, p)
        out[f"table-{ext}"] = (p.read_bytes(), None)
    return out


def seeds_for(command: str) -> dict[str, tuple[bytes, str | None]]:
    return table_seeds() if command == "report" else seeds()


def where_in_project() -> str:
    """The innermost frame of the project's own code on the stack: ``path:line: source`` (for a warning)."""
    for fr in reversed(traceback.extract_stack()):
        p = Path(fr.filename).resolve()
        if ROOT in p.parents and p.parent.name != "tests":
            return f"{p.relative_to(ROOT)}:{fr.lineno}: {fr.line}"
    return "outside the project"


@dataclass
class Case:
    """One fuzz case: ``command`` on seed ``seed`` mutated by ``ops`` (``variant`` indexes :data:`VARIANTS`)."""

    command: str
    seed: str
    ops: list
    variant: int

    def __str__(self) -> str:
        return f"{self.command}[{self.variant}] on {self.seed} mutated by {self.ops!r}"


@dataclass
class Outcome:
    rc: int
    warnings: list[str] = field(default_factory=list)


def cases(n: int, seed: int = 0, commands=COMMANDS) -> list[Case]:
    """``n`` cases, the commands in turn, seeds, variants and mutations drawn from ``random.Random(seed)``."""
    rng = random.Random(seed)
    out = []
    for i in range(n):
        cmd = commands[i % len(commands)]
        names = sorted(seeds_for(cmd))
        out.append(Case(cmd, rng.choice(names), random_ops(rng), rng.randrange(len(VARIANTS[cmd]))))
    return out


def argv_of(case: Case, log: Path, out: Path, mapping: str | None) -> tuple[list[str], list[str]]:
    opts, outputs = VARIANTS[case.command][case.variant]
    subst = {"{out}": str(out), "{log}": str(log), "{params}": str(_params_file())}
    opts = [subst.get(o, o).replace("{out}", str(out)) for o in opts]
    files = [] if "--validate" in opts else [str(log)]
    mapping_opt = ["--map", mapping] if mapping else []
    return ["-q", case.command, *files, *opts, *mapping_opt], outputs


def run_case(case: Case, where: Path | None = None) -> Outcome:
    """Run ``case``; raise AssertionError (naming the case) if the user would see something wrong."""
    raw, mapping = seeds_for(case.command)[case.seed]
    where = where or scratch()
    log = where / f"case-{case.seed}{suffix(case.seed)}"
    if case.command == "report":
        log = where / f"case.{case.seed.split('-')[1]}"
    log.write_bytes(mutate(raw, case.ops))
    out = where / "out"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir()
    argv, outputs = argv_of(case, log, out, mapping)
    so, se = io.StringIO(), io.StringIO()
    caught: list[str] = []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda message, category, *a, **k: (
            caught.append(f"{where_in_project()}: {message}") if issubclass(category, RuntimeWarning) else None
        )
        with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se), watchdog(CASE_S):
            try:
                rc = main(argv)
            except BaseException as e:
                raise AssertionError(f"{case}: aero2 {' '.join(argv)} raised {type(e).__name__}: {e}") from e
    stdout, stderr = so.getvalue(), se.getvalue()
    left = sorted(p.name for p in out.iterdir())
    what = f"{case}: aero2 {' '.join(argv)} -> exit {rc}"
    assert rc in (0, 2), f"{what}\n{stderr}"
    assert "Traceback" not in stderr, f"{what}\n{stderr}"
    if rc == 2:
        lines = stderr.strip().splitlines()
        assert lines and lines[-1].startswith(f"aero2 {case.command}: error: "), f"{what}: stderr {stderr!r}"
        assert stdout == "", f"{what}: printed {stdout!r} before failing"
        assert not left, f"{what}: left {left} behind"
    else:
        assert left == sorted(outputs), f"{what}: outputs {left}, expected {outputs}"
        if "--json" in argv:
            json.loads(stdout)
    return Outcome(rc, caught)


def clean_runs() -> dict[tuple[str, str], Outcome]:
    """Every seed unmutated through each command (the variants in turn): (command, seed) -> outcome."""
    out = {}
    for cmd in COMMANDS:
        for i, name in enumerate(sorted(seeds_for(cmd))):
            out[cmd, name] = run_case(Case(cmd, name, [], i % len(VARIANTS[cmd])))
    return out


__all__ = ["CASE_S", "COMMANDS", "VARIANTS", "Case", "Outcome", "cases", "clean_runs", "run_case", "small_run"]
