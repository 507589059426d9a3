"""Savitzky-Golay smoothing and derivatives along the first axis: :func:`scipy.signal.savgol_filter`'s own
computation (``mode="interp"``), bit for bit, without importing :mod:`scipy.signal`.

Importing :mod:`scipy.signal` costs ~0.55 s of CPU (it loads scipy.stats and scipy.interpolate) and was the
largest single start-up cost of ``aero2 diagnose`` (its sign detection takes two derivatives). This module
repeats scipy's steps with the pieces they are made of -- :func:`scipy.linalg.lstsq` for the coefficients,
:func:`scipy.ndimage.convolve1d` for the interior, the same polynomial fits for the edges -- so the numbers
are the same (``tests/test_filters.py`` compares them with ``array_equal``); ~0.07 s to import.
"""

from __future__ import annotations

from math import factorial

import numpy as np

__all__ = ["savgol_filter"]

_EPS = np.finfo(np.float64).eps


def _lstsq(a: np.ndarray, b: np.ndarray, rcond: float) -> np.ndarray:
    from scipy.linalg import lstsq

    return lstsq(a, b, cond=rcond)[0]


def _coeffs(window_length: int, polyorder: int, deriv: int, delta: float) -> np.ndarray:
    """``scipy.signal.savgol_coeffs(window_length, polyorder, deriv, delta)`` (``use="conv"``), odd windows."""
    pos = window_length // 2
    x = np.arange(-pos, window_length - pos, dtype=np.float64)[::-1]
    A = x ** np.arange(polyorder + 1, dtype=np.float64).reshape(-1, 1)
    y = np.zeros(polyorder + 1)
    y[deriv] = float(factorial(deriv)) / (delta**deriv)
    return _lstsq(A, y, _EPS * max(A.shape))


def _fit_edge(x, start: int, stop: int, lo: int, hi: int, polyorder: int, deriv: int, delta: float, y) -> None:
    """Samples ``lo:hi`` of ``y`` from the polynomial fitted to ``x[start:stop]`` (scipy's ``_fit_edge``)."""
    edge = x[start:stop].reshape(stop - start, -1)
    t = np.arange(0, stop - start, dtype=x.dtype)
    powers = np.arange(polyorder + 1, dtype=t.dtype)[::-1]
    lhs = t[:, None] ** powers[None, :]
    scale = np.sqrt(np.sum(lhs * lhs, axis=0))
    lhs /= scale
    p = (_lstsq(lhs, edge, t.shape[0] * _EPS).T / scale).T
    if deriv > 0:
        n = p.shape[0]
        if n <= deriv:
            p = np.zeros_like(p[:1])
        else:
            dp = p[:-deriv].copy()
            for k in range(deriv):
                dp *= np.arange(n - k - 1, deriv - k - 1, -1, dtype=p.dtype).reshape((n - deriv,) + (1,) * (p.ndim - 1))
            p = dp
    i = np.arange(lo - start, hi - start, dtype=p.dtype).reshape(-1, 1)
    v = np.zeros_like(i)
    for j in range(p.shape[0]):
        v = v * i + p[j]
    y[lo:hi] = (v / (delta**deriv)).reshape((hi - lo,) + y.shape[1:])


def savgol_filter(x, window_length: int, polyorder: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """``scipy.signal.savgol_filter(x, window_length, polyorder, deriv, delta, axis=0)`` (``mode="interp"``).

    Parameters
    ----------
    x : array_like (T, ...)
        Samples along the first axis (float64).
    window_length : int
        Odd window, at most ``T``, above ``polyorder``.
    polyorder, deriv : int
        Polynomial order and derivative order.
    delta : float
        Sample spacing [s].
    """
    from scipy.ndimage import convolve1d

    x = np.asarray(x, dtype=np.float64)
    if window_length % 2 == 0 or not polyorder < window_length <= x.shape[0]:
        raise ValueError(f"window_length must be odd, above polyorder and at most {x.shape[0]}; got {window_length}")
    if deriv > polyorder:
        return np.zeros_like(x)  # scipy's coefficients are then all zero
    y = convolve1d(x, _coeffs(window_length, polyorder, deriv, delta), axis=0, mode="constant")
    half, n = window_length // 2, x.shape[0]
    _fit_edge(x, 0, window_length, 0, half, polyorder, deriv, delta, y)
    _fit_edge(x, n - window_length, n, n - half, n, polyorder, deriv, delta, y)
    return y
