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
