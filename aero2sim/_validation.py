"""Argument checks shared by the public entry points of :mod:`aero2sim`."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .errors import ParameterError


def check_option(name: str, value, allowed: Iterable):
    """Return ``value`` if it is one of ``allowed``, else raise naming all three."""
    allowed = tuple(allowed)
    if value not in allowed:
        raise ParameterError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return value


def check_range(name: str, value, lo=-np.inf, hi=np.inf, *, inclusive=True) -> np.ndarray:
    """Return ``value`` as a float array after checking it is finite and in [lo, hi]."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite; got {value!r}")
    bad = (arr < lo) | (arr > hi) if inclusive else (arr <= lo) | (arr >= hi)
    if np.any(bad):
        br = "[]" if inclusive else "()"
        raise ParameterError(f"{name} must lie in {br[0]}{lo}, {hi}{br[1]}; got {value!r}")
    return arr


def check_pair(name: str, value, lo=-np.inf, hi=np.inf, n_runs: int | None = None) -> np.ndarray:
    """Per-motor pair: scalar, (2,) or (n_runs, 2) -> float array of shape (n_runs, 2)."""
    arr = check_range(name, value, lo, hi)
    if arr.ndim == 0:
        arr = np.full(2, float(arr))
    if arr.ndim == 1:
        if arr.shape != (2,):
            raise ParameterError(f"{name} must have one value per motor (2); got shape {arr.shape}")
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(f"{name} must have shape (runs, 2); got {arr.shape}")
    if n_runs is not None:
        if arr.shape[0] == 1:
            arr = np.repeat(arr, n_runs, axis=0)
        elif arr.shape[0] != n_runs:
            raise ParameterError(f"{name} has {arr.shape[0]} rows for {n_runs} runs")
    return arr
