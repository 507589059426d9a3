"""Argument checks of the estimation package: shapes, finiteness, batch sizes (errors name the argument)."""

from __future__ import annotations

import numpy as np

from .._validation import check_range
from ..errors import ParameterError

__all__ = ["check_runs", "check_matrix", "check_pair", "check_batch", "check_records"]


def check_runs(n_runs) -> int:
    """``n_runs`` of a ``reset``: a positive integer (not a bool)."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, (int, np.integer)) or n_runs < 1:
        raise ParameterError(f"n_runs must be a positive integer; got {n_runs!r}")
    return int(n_runs)


def check_matrix(name: str, value, shape) -> np.ndarray:
    """A finite float array of exactly ``shape``."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ParameterError(f"{name} must have shape {shape}; got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite")
    return arr


def check_pair(name: str, value, positive: bool = True) -> np.ndarray:
    """A number or (pitch, yaw) pair, as a (2,) array: > 0 (``positive``) or >= 0."""
    arr = check_range(name, value, 0.0, np.inf, inclusive=not positive)
    if arr.ndim == 0:
        arr = np.full(2, float(arr))
    if arr.shape != (2,):
        raise ParameterError(f"{name} must be a number or a (pitch, yaw) pair; got shape {arr.shape}")
    return arr


def check_batch(name: str, value, n: int, m: int) -> np.ndarray:
    """One sample of ``n`` runs: finite (n, m) (a (m,) vector is one run)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.shape != (n, m):
        raise ParameterError(f"{name} must have shape ({n}, {m}) (runs, {m}); got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite")
    return arr


def check_records(u, y):
    """Whole records: ``(u (runs, T, 2), y (runs, T, 4), single)``; (T, .) inputs get a runs axis."""
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    single = u.ndim == 2
    if single:
        u, y = u[None], y[None]
    if u.ndim != 3 or u.shape[-1] != 2:
        raise ParameterError(f"u must have shape (runs, T, 2) or (T, 2); got {u.shape}")
    if y.ndim != 3 or y.shape[-1] != 4:
        raise ParameterError(f"y must have shape (runs, T, 4) or (T, 4), like u; got {y.shape}")
    if y.shape[:2] != u.shape[:2]:
        raise ParameterError(f"u and y must share runs and time; got {u.shape[:2]} and {y.shape[:2]}")
    if u.shape[1] < 2:
        raise ParameterError(f"u and y need at least 2 samples; got {u.shape[1]}")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise ParameterError("u and y must be finite (no NaN or inf)")
    return u, y, single
