"""pytest plugin for ``tests/test_skips.py``: keep only the tests that ask for a real log (``-p _only_real_logs``)."""

from __future__ import annotations

REAL_FIXTURES = {"real_log", "real_logs"}


def pytest_collection_modifyitems(config, items):
    keep = [it for it in items if REAL_FIXTURES & set(getattr(it, "fixturenames", ()))]
    config.hook.pytest_deselected(items=[it for it in items if it not in keep])
    items[:] = keep
