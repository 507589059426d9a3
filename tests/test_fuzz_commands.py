"""Fuzz every command that reads a log, in process through ``main(argv)`` (``tests/_fuzz_commands.py``).

1,100 mutated files (220 per command: ``info``, ``diagnose``, ``features``, ``calibrate`` on the MCAP,
MAT and CSV seeds, ``report`` on a feature table as Parquet and CSV), each exit 0 or 2, no traceback,
no hang, no partial output, no RuntimeWarning: about 25 s, marked slow. A 25-case sample runs in
the fast suite. ``python bench/fuzz_commands.py`` runs 10,000 cases.
"""

from __future__ import annotations

import warnings

import pytest
from _fuzz import small_run
from _fuzz_commands import COMMANDS, cases, clean_runs, run_case

from pipeline.cli import main
from pipeline.logs import write_csv

PER_COMMAND = 220
#: RuntimeWarnings known to reach the user, by the source line that leads to them; each has a strict
#: xfail test below, which fails (XPASS) once the line is fixed: then drop it from here.
KNOWN = {}


def _run(batch) -> None:
    warned = {}
    for case in batch:
        for w in run_case(case).warnings:
            if not any(k in w for k in KNOWN):
                warned.setdefault(w, str(case))
    assert not warned, "RuntimeWarnings reached the user:\n" + "\n".join(f"{w}  ({c})" for w, c in warned.items())


def test_a_sample_of_mutated_logs_through_the_log_commands():
    _run(cases(25, seed=7, commands=("info", "diagnose", "features", "calibrate")))


@pytest.mark.slow
def test_the_seeds_reach_the_work():
    """Unmutated, every seed is read and worked on (exit 0), so mutations start from a log that gets far;
    ``calibrate`` refuses them for length (a fit needs 1.5 s of training data and takes seconds)."""
    for (cmd, name), out in clean_runs().items():
        assert out.rc == (2 if cmd == "calibrate" else 0), (cmd, name)
        assert not [w for w in out.warnings if not any(k in w for k in KNOWN)], (cmd, name, out.warnings)


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS)
def test_fuzz_command(command):
    # predict runs the diagnosis and the model on each case (~1.4 s): fewer cases keep the suite's time
    n = PER_COMMAND if command != "predict" else 60
    _run(cases(n, seed=COMMANDS.index(command), commands=(command,)))


def test_diagnose_a_log_shorter_than_the_warmup_warns_nothing(tmp_path, capsys):
    p = tmp_path / "short.csv"
    write_csv(small_run(150), p)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = main(["diagnose", str(p)])
    capsys.readouterr()
    assert rc in (0, 2)
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)]
