"""First- and second-order recursive filters along one axis, compiled: :func:`scipy.signal.lfilter` bit for bit.

The estimator's whole-log recursions (:mod:`aero2sim.estimation._modal`, ``_recursions``, the actuator's
rotor lag) and the simulator's gust filter are filters with at most two poles and one zero. Here they
run as numba loops written in the order of operations of scipy's direct-form-II-transposed C loop
(``lfilter.c.src``: ``y = z0 + b0 x``, ``z0 = z1 + x b1 - y a1``, ``z1 = x b2 - y a2``), so the numbers
are lfilter's to the last bit (``tests/test_filters.py``), and importing them costs numba (~0.2 s of CPU)
instead of :mod:`scipy.signal` (~0.55 s: it loads scipy.stats and scipy.interpolate), which dominated
the start of ``aero2 diagnose``. Compiled with ``cache=True`` (``docs/performance.md``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["lfilter"]


def lfilter(b, a, x: np.ndarray, axis: int = -1, zi: np.ndarray | None = None):
    """``scipy.signal.lfilter(b, a, x, axis, zi)`` for ``len(a) <= 3`` and ``len(b) <= len(a)``, float64.

    Parameters
    ----------
    b, a : sequence of float
        Numerator and denominator coefficients (``a[0] != 0``; both are divided by it, as lfilter does).
    x : ndarray
        Input (any shape); filtered along ``axis``.
    axis : int
    zi : ndarray, optional
        Initial delay values, shape of ``x`` with ``axis`` of length ``len(a) - 1`` (lfilter's ``zi``).

    Returns
    -------
    y : ndarray
        Same shape as ``x``; with ``zi``, ``(y, zf)`` as lfilter returns them.
    """
    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    order = max(a.size, b.size)
    if order > 3 or b.size > a.size:
        raise ValueError(f"lfilter here takes up to two poles and no more zeros than poles; got b {b}, a {a}")
    bb, aa = np.zeros(3), np.zeros(3)
    bb[: b.size], aa[: a.size] = b / a[0], a / a[0]  # lfilter normalises by a[0] (exact for a[0] = 1)
    x = np.asarray(x, dtype=float)
    axis = axis % x.ndim
    view = _time_second(x, axis)  # (pre, T, ...)
    xm = view.reshape(view.shape[0], view.shape[1], int(np.prod(view.shape[2:], dtype=int)))
    z = np.zeros((xm.shape[0], max(order - 1, 1), xm.shape[2]))
    if zi is not None:
        z[:, : order - 1] = _time_second(np.asarray(zi, dtype=float), axis).reshape(xm.shape[0], order - 1, xm.shape[2])
    y = np.empty(xm.shape)
    if order == 1:
        y[:] = xm * bb[0]
    elif xm.shape[1]:
        from .estimator_loops import filter2

        filter2(bb, aa, order - 1, np.ascontiguousarray(xm), z, y)
    out = _time_back(y.reshape(view.shape), axis)
    if zi is None:
        return out
    return out, _time_back(z[:, : order - 1].reshape((view.shape[0], order - 1) + view.shape[2:]), axis)


def _time_second(x: np.ndarray, axis: int) -> np.ndarray:
    """A view of ``x`` with ``axis`` second (a leading axis of 1 when it is the first)."""
    return x[None] if axis == 0 else np.moveaxis(x, axis, 1)


def _time_back(v: np.ndarray, axis: int) -> np.ndarray:
    """The inverse of :func:`_time_second`."""
    return v[0] if axis == 0 else np.moveaxis(v, 1, axis)
