"""Vectorised scans of the two-stage filter: whole records at once, no Python loop over time.

Each function evaluates a linear recursion along the time axis (axis 1) of stacked
arrays (runs, T, ...) in closed form or by a prefix scan, and the small stacked-matrix
products the filter needs (``A^T B``, ``A v``, ``Mat @ X``) as loops over the small axes.
Used by the offline two-stage evaluation (:mod:`._offline`), the actuator's motor
sensitivities and the online recursion (:func:`inv2`).
"""

from __future__ import annotations

import numpy as np

from ..kernel.filters import lfilter

__all__ = [
    "lmul",
    "quad",
    "tvec",
    "mv",
    "tv_filter",
    "affine_scan2",
    "affine_scan_hs",
    "forget",
    "inv2",
    "holdoff",
    "causal_span",
    "causal_mean",
]


def lmul(Mat: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``Mat @ X`` for a constant (4, 4) ``Mat`` and stacked X (..., 4, c), as one BLAS product."""
    return np.moveaxis(np.tensordot(Mat, X, axes=([1], [-2])), 0, -2)


def quad(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^T B`` for stacked (..., m, p) and (..., m, q) -> (..., p, q) (loops over the small axes)."""
    p, q = A.shape[-1], B.shape[-1]
    out = np.empty(A.shape[:-2] + (p, q))
    for i in range(p):
        for j in range(q):
            out[..., i, j] = tvec(A[..., i : i + 1], B[..., j])[..., 0]
    return out


def tvec(A: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``A^T r`` for stacked (..., m, p) and (..., m) -> (..., p)."""
    out = A[..., 0, :] * r[..., 0:1]
    for i in range(1, A.shape[-2]):
        out += A[..., i, :] * r[..., i : i + 1]
    return out


def mv(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``A v`` for stacked (..., m, p) and (..., p) -> (..., m)."""
    if A.shape[-1] == 0:
        return np.zeros(A.shape[:-1])
    big = A.ndim == 4 and v.ndim == 3 and A.shape[:2] == v.shape[:2] and A.shape[1] * A.shape[3] >= 4096
    if big and A.dtype == v.dtype == np.float64:
        # whole records: the compiled loop, same sums in the same order (no (runs, T, m) temporary per column)
        from ..kernel.estimator_loops import matvec

        out = np.empty(A.shape[:-1])
        matvec(A, v, out)
        return out
    out = A[..., :, 0] * v[..., 0:1]
    for j in range(1, A.shape[-1]):
        out += A[..., :, j] * v[..., j : j + 1]
    return out


def tv_filter(a: np.ndarray, x: np.ndarray, z0) -> np.ndarray:
    """``z_k = a_k z_{k-1} + x_k`` along axis 1 with ``z_{-1} = z0``; a in (0, 1], shapes (runs, T, ...).

    Closed form ``z_k = e^{L_k} (z0 + sum_j x_j e^{-L_j})`` with ``L_k = sum_{i<=k} log a_i``,
    evaluated in blocks short enough that ``e^{-L}`` cannot overflow.
    """
    la = np.log(a)
    step = max(float(-la.min()), 1e-300)
    B = max(1, int(500.0 / step))
    T = x.shape[1]
    out = np.empty(x.shape)
    z = np.broadcast_to(np.asarray(z0, float), (x.shape[0],) + x.shape[2:]).copy()
    for s in range(0, T, B):
        L = np.cumsum(la[:, s : s + B], axis=1)
        out[:, s : s + B] = np.exp(L) * (z[:, None] + np.cumsum(x[:, s : s + B] * np.exp(-L), axis=1))
        z = out[:, min(s + B, T) - 1]
    return out


def affine_scan2(A: np.ndarray, c: np.ndarray, block: int = 64) -> np.ndarray:
    """``x_k = A_k x_{k-1} + c_k`` along axis 1 with ``x_{-1} = 0``; A (runs, T, 2, 2), c (runs, T, 2).

    Blocked scan: the prefix maps inside blocks of ``block`` samples are composed
    sequentially (vectorised over the blocks), the blocks' end states by a parallel
    prefix scan (:func:`affine_scan_hs`), and each sample then from its block's start.
    """
    n, T = c.shape[:2]
    L = max(1, min(int(block), T))
    nb = -(-T // L)
    Tp = nb * L
    a = np.zeros((n, Tp, 2, 2))
    a[:, :T] = A
    a[:, T:, 0, 0] = a[:, T:, 1, 1] = 1.0
    cc = np.zeros((n, Tp, 2))
    cc[:, :T] = c
    a = a.reshape(n, nb, L, 2, 2)
    cc = cc.reshape(n, nb, L, 2)
    P = np.empty_like(a)
    q = np.empty_like(cc)
    P[:, :, 0], q[:, :, 0] = a[:, :, 0], cc[:, :, 0]
    p00, p01, p10, p11 = (a[:, :, 0, i, j].copy() for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    q0, q1 = cc[:, :, 0, 0].copy(), cc[:, :, 0, 1].copy()
    for j in range(1, L):
        b00, b01, b10, b11 = a[:, :, j, 0, 0], a[:, :, j, 0, 1], a[:, :, j, 1, 0], a[:, :, j, 1, 1]
        p00, p01, p10, p11 = (
            b00 * p00 + b01 * p10,
            b00 * p01 + b01 * p11,
            b10 * p00 + b11 * p10,
            b10 * p01 + b11 * p11,
        )
        q0, q1 = b00 * q0 + b01 * q1 + cc[:, :, j, 0], b10 * q0 + b11 * q1 + cc[:, :, j, 1]
        P[:, :, j, 0, 0], P[:, :, j, 0, 1], P[:, :, j, 1, 0], P[:, :, j, 1, 1] = p00, p01, p10, p11
        q[:, :, j, 0], q[:, :, j, 1] = q0, q1
    end = affine_scan_hs(P[:, :, -1], q[:, :, -1])  # state at the end of each block
    start = np.concatenate([np.zeros((n, 1, 2)), end[:, :-1]], 1)[:, :, None, :]
    x = q + P[..., 0] * start[..., 0:1] + P[..., 1] * start[..., 1:2]
    return x.reshape(n, Tp, 2)[:, :T]


def affine_scan_hs(A: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``x_k = A_k x_{k-1} + c_k`` along axis 1 with ``x_{-1} = 0``; A (runs, T, 2, 2), c (runs, T, 2).

    Hillis-Steele prefix scan of the affine maps ``(A_k, c_k)``: ``log2(T)`` vectorised
    passes, each composing every map with the one ``2^j`` samples earlier.
    """
    a00, a01, a10, a11 = (np.ascontiguousarray(A[..., i, j]) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    c0, c1 = np.ascontiguousarray(c[..., 0]), np.ascontiguousarray(c[..., 1])
    T = c0.shape[1]
    d = 1
    while d < T:
        # (A2, c2) o (A1, c1) = (A2 A1, A2 c1 + c2): A2 = later samples [d:], A1 = earlier [:-d]
        b00, b01, b10, b11 = a00[:, d:], a01[:, d:], a10[:, d:], a11[:, d:]
        e00, e01, e10, e11 = a00[:, :-d], a01[:, :-d], a10[:, :-d], a11[:, :-d]
        f0, f1 = c0[:, :-d], c1[:, :-d]
        n0 = c0[:, d:] + b00 * f0 + b01 * f1
        n1 = c1[:, d:] + b10 * f0 + b11 * f1
        if 2 * d < T:  # the maps themselves are needed for the next level only
            m00 = b00 * e00 + b01 * e10
            m01 = b00 * e01 + b01 * e11
            m10 = b10 * e00 + b11 * e10
            m11 = b10 * e01 + b11 * e11
            a00[:, d:], a01[:, d:], a10[:, d:], a11[:, d:] = m00, m01, m10, m11
        c0[:, d:], c1[:, d:] = n0, n1
        d *= 2
    return np.stack([c0, c1], -1)


def forget(x: np.ndarray, lam: float, prior: np.ndarray | None) -> np.ndarray:
    """``L_k = lam L_{k-1} + x_k + (1 - lam) prior`` with ``L_0 = prior`` (x_0 ignored), along axis 1."""
    drive = x.copy()
    if prior is not None:
        drive += (1.0 - lam) * prior
        drive[:, 0] = prior
    else:
        drive[:, 0] = 0.0
    return lfilter([1.0], [1.0, -lam], drive, axis=1)


def inv2(L: np.ndarray) -> np.ndarray:
    """Inverse of stacked symmetric 2x2 matrices (..., 2, 2)."""
    a, b, c = L[..., 0, 0], L[..., 0, 1], L[..., 1, 1]
    det = a * c - b * b
    out = np.empty_like(L)
    out[..., 0, 0] = c / det
    out[..., 1, 1] = a / det
    out[..., 0, 1] = out[..., 1, 0] = -b / det
    return out


def holdoff(raw: np.ndarray, n_hold: int) -> np.ndarray:
    """Weights (runs, T): 0 where ``raw`` is True or was within the last ``n_hold`` samples."""
    T = raw.shape[1]
    idx = np.where(raw, np.arange(T)[None, :], -(10**12))
    last = np.maximum.accumulate(idx, axis=1)
    return ((np.arange(T)[None, :] - last) > n_hold).astype(float)


def causal_span(x: np.ndarray, n: int) -> np.ndarray:
    """``max - min`` of ``x`` (runs, T, ...) over the last ``n`` samples, sample k included (fewer at the start)."""
    from scipy.ndimage import maximum_filter1d, minimum_filter1d

    pad = np.concatenate([np.repeat(x[:, :1], n - 1, axis=1), x], axis=1)
    org = (n - 1) // 2  # the window [k - n + 1, k] of the padded record ends at its sample k + n - 1
    hi = maximum_filter1d(pad, n, axis=1, origin=org)[:, n - 1 :]
    lo = minimum_filter1d(pad, n, axis=1, origin=org)[:, n - 1 :]
    return hi - lo


def causal_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Mean of ``x`` (runs, T, ...) over the last ``n`` samples, sample k included (the first sample
    repeated before the start, as :func:`causal_span` does)."""
    pad = np.concatenate([np.repeat(x[:, :1], n - 1, axis=1), x], axis=1)
    c = np.cumsum(pad, axis=1)
    out = c[:, n - 1 :].copy()
    out[:, 1:] -= c[:, :-n]
    return out / n
