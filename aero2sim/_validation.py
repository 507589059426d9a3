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
