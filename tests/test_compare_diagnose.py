"""``bench/compare_diagnose.py``'s comparison of two ``--json`` outputs: numbers by relative difference,
everything else (strings, flags, None, NaN, keys, lengths) exactly."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

_PATH = Path(__file__).resolve().parents[1] / "bench" / "compare_diagnose.py"
_spec = importlib.util.spec_from_file_location("compare_diagnose", _PATH)
compare = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(compare)


def test_equal_outputs_differ_by_nothing():
    a = {"verdict": "fault", "motor0": {"gamma": [0.1, None, math.nan], "detected": True}, "n": 3}
    assert compare.differences(a, {**a}) == (0.0, [])


def test_numbers_are_compared_relatively_and_the_rest_exactly():
    rel, other = compare.differences({"g": [1.0, 2e-4]}, {"g": [1.0 + 1e-12, 2e-4 * (1 + 1e-8)]})
    assert 0.9e-8 < rel < 1.1e-8 and other == []
    _, other = compare.differences({"v": "fault", "d": True}, {"v": "healthy", "d": False})
    assert sorted(other) == [".d: True != False", ".v: 'fault' != 'healthy'"]
    _, other = compare.differences({"a": [1, 2]}, {"a": [1]})
    assert other == [".a: 2 items != 1"]
    _, other = compare.differences({"a": 1.0}, {"b": 1.0})
    assert other and other[0].startswith(": keys")
    _, other = compare.differences({"x": math.nan}, {"x": 0.5})
    assert other == [".x: nan != 0.5"]
