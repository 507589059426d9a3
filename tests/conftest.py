"""Shared fixtures: where the real Aero 2 logs are.

Real logs (``../shared/real`` beside the project, or the folder named by the
``AERO2_REAL_LOGS`` environment variable, which is then the only place looked at) are not part of
the project: tests that need them ask for the ``real_logs`` or ``real_log`` fixture and skip,
saying why, where the folder is absent -- a user's fresh clone (``tests/test_skips.py``).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

_ROOT = Path(__file__).resolve().parents[1]


def _find_real_dir() -> Path | None:
    env = os.environ.get("AERO2_REAL_LOGS")  # when set, the only place looked at (a missing folder: a fresh clone)
    candidates = [Path(env)] if env is not None else [p / "shared" / "real" for p in _ROOT.parents[:3]]
    return next((c for c in candidates if (c / "NO_WEIGHTS_4V.mat").is_file()), None)


#: Folder of the real Aero 2 logs, or None where absent.
REAL_DIR = _find_real_dir()
_WHY = (
    "the real Aero 2 logs are not here (they sit in ../shared/real beside the project, or set "
    "AERO2_REAL_LOGS); this test runs only where they are"
)


def _real_log(name: str) -> Path:
    if REAL_DIR is None or not (REAL_DIR / name).is_file():
        pytest.skip(f"{name}: {_WHY}")
    return REAL_DIR / name


@pytest.fixture(scope="session")
def real_log():
    """``real_log(name)`` -> path of one real log; skips the calling test (with the reason) where absent."""
    return _real_log


@pytest.fixture(scope="session")
def real_logs() -> Path:
    """The folder of real Aero 2 logs; skips (with the reason) where it is absent."""
    if REAL_DIR is None:
        pytest.skip(_WHY)
    return REAL_DIR


@pytest.fixture(scope="session")
def real_dir_or_none() -> Path | None:
    """The folder of real Aero 2 logs, or None (for tests that run either way)."""
    return REAL_DIR


@pytest.fixture(scope="session")
def simulated_rig(tmp_path_factory):
    """One ``aero2 calibrate`` of a simulated rig's log (``_calibration_data.calibrate_simulated_rig``),
    shared by the calibration CLI and report tests."""
    from _calibration_data import calibrate_simulated_rig

    return calibrate_simulated_rig(tmp_path_factory.mktemp("rig"))


# ----------------------------------------------------------------------------- CPU time per test
# ``--durations`` is wall time, which on a shared machine measures the neighbours as much as the test;
# ``--cpu-durations=N`` lists the N tests that used the most CPU (this process and the subprocesses it
# waited for, setup + call + teardown) and the total (docs/testing.md).
def pytest_addoption(parser):
    parser.addoption(
        "--cpu-durations",
        type=int,
        default=None,
        metavar="N",
        help="list the N tests using the most CPU time (self + waited-for children) and the total",
    )


def _cpu_seconds() -> float:
    import resource

    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


_CPU: dict[str, float] = {}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if item.config.getoption("--cpu-durations") is None:
        yield
        return
    t0 = _cpu_seconds()
    yield
    _CPU[item.nodeid] = _cpu_seconds() - t0


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    n = config.getoption("--cpu-durations")
    if n is None:
        return
    tr = terminalreporter
    tr.write_sep("=", f"most CPU time (top {n} of {len(_CPU)} tests)")
    for nodeid, s in sorted(_CPU.items(), key=lambda kv: -kv[1])[:n]:
        tr.write_line(f"{s:8.2f}s cpu  {nodeid}")
    tr.write_line(f"{sum(_CPU.values()):8.2f}s cpu  total of the tests ({_cpu_seconds():.2f}s for the whole session)")
