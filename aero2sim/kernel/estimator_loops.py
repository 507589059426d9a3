"""Compiled loops of the estimator's whole-log recursions (numba, ``cache=True``; imported on first use).

* :func:`filter2` -- the loop of :func:`aero2sim.kernel.filters.lfilter` (scipy's, bit for bit);
* :func:`modal_modes` -- the modes' filters of the first stage (:meth:`aero2sim.estimation._modal.ModalForm.solve`)
  in place, a complex pair's input and its two second-order filters in one loop: :func:`filter2`'s steps,
  bit for bit;
* :func:`matvec` -- stacked matrix-vector products ``A v`` in the order of operations of
  :func:`aero2sim.estimation._recursions.mv` (bit for bit), without its temporaries;
* :func:`windowed_least_squares` -- the slow stage of the two-stage filter with a baseline window
  (:func:`aero2sim.estimation._offline.run_two_stage`): its running information sums and one solve per
  sample, without the (runs, T, p, p) arrays the numpy form builds (p = 17 on the hardware model).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy", nogil=True)
def filter2(b, a, nz, x, z, y):
    """Direct form II transposed with ``nz`` (1 or 2) delays, as scipy's C loop: ``x``, ``y`` (n, T, m),
    delays ``z`` (n, >= nz, m) updated in place to the final ones."""
    n, T, m = x.shape
    b0, b1, b2 = b[0], b[1], b[2]
    a1, a2 = a[1], a[2]
    for r in range(n):
        for j in range(m):
            z0 = z[r, 0, j]
            z1 = z[r, 1, j] if nz == 2 else 0.0
            if nz == 1:
                for k in range(T):
                    xn = x[r, k, j]
                    yn = z0 + b0 * xn
                    z0 = xn * b1 - yn * a1
                    y[r, k, j] = yn
            else:
                for k in range(T):
                    xn = x[r, k, j]
                    yn = z0 + b0 * xn
                    z0 = z1 + xn * b1 - yn * a1
                    z1 = xn * b2 - yn * a2
                    y[r, k, j] = yn
                z[r, 1, j] = z1
            z[r, 0, j] = z0


@njit(cache=True, error_model="numpy", nogil=True)
def modal_modes(E, pair, row0, row1, mu_re, mu_im, a1, a2):
    """Filter the modal coordinates ``E`` (m, n, T, c) in place along T, from zero delays: per block ``b`` a
    real mode ``E[row0[b]]`` through ``1 / (1 + a1[b] q^-1)``; a pair (``pair[b]``) ``er, ei = E[row0[b]],
    E[row1[b]]`` as ``er_k - (mu_re er_{k-1} + mu_im ei_{k-1})`` and ``ei_k - (mu_re ei_{k-1} - mu_im
    er_{k-1})`` through ``1 / (1 + a1[b] q^-1 + a2[b] q^-2)``, each filter :func:`filter2`'s steps with
    ``b = (1, 0, 0)`` (what :meth:`ModalForm.solve_numpy` hands to ``lfilter``)."""
    _, n, T, c = E.shape
    b0, b1, b2 = 1.0, 0.0, 0.0
    zr0 = np.empty(c)
    zr1 = np.empty(c)
    zi0 = np.empty(c)
    zi1 = np.empty(c)
    pr = np.empty(c)
    pi = np.empty(c)
    for b in range(pair.shape[0]):
        i0, i1 = row0[b], row1[b]
        A1, A2, mr, mi = a1[b], a2[b], mu_re[b], mu_im[b]
        for r in range(n):
            zr0[:] = 0.0
            zr1[:] = 0.0
            zi0[:] = 0.0
            zi1[:] = 0.0
            for k in range(T):
                for j in range(c):
                    if not pair[b]:
                        xn = E[i0, r, k, j]
                        yn = zr0[j] + b0 * xn
                        zr0[j] = xn * b1 - yn * A1
                        E[i0, r, k, j] = yn
                        continue
                    er, ei = E[i0, r, k, j], E[i1, r, k, j]
                    xr, xi = er, ei
                    if k > 0:
                        xr = er - (mr * pr[j] + mi * pi[j])
                        xi = ei - (mr * pi[j] - mi * pr[j])
                    pr[j], pi[j] = er, ei
                    yn = zr0[j] + b0 * xr
                    zr0[j] = zr1[j] + xr * b1 - yn * A1
                    zr1[j] = xr * b2 - yn * A2
                    E[i0, r, k, j] = yn
                    yn = zi0[j] + b0 * xi
                    zi0[j] = zi1[j] + xi * b1 - yn * A1
                    zi1[j] = xi * b2 - yn * A2
                    E[i1, r, k, j] = yn


@njit(cache=True, error_model="numpy", nogil=True)
def matvec(A, v, out):
    """``out[r, k] = A[r, k] @ v[r, k]`` for ``A`` (n, T, m, p), ``v`` (n, T, p), ``out`` (n, T, m), ``p >= 1``:
    per element ``A[..., 0] v_0``, then ``+ A[..., j] v_j`` for j = 1 .. p-1, as :func:`mv` sums them."""
    n, T, m, p = A.shape
    for r in range(n):
        for k in range(T):
            for i in range(m):
                acc = A[r, k, i, 0] * v[r, k, 0]
                for j in range(1, p):
                    acc += A[r, k, i, j] * v[r, k, j]
                out[r, k, i] = acc


@njit(cache=True, error_model="numpy", nogil=True)
def _solve_into(A, b, x):
    """``x = A^-1 b`` for a small square ``A`` (copied, not changed): Gaussian elimination with partial
    pivoting (LAPACK's ``dgesv`` algorithm; the last bits may differ from it)."""
    p = b.shape[0]
    M = A.copy()
    v = b.copy()
    for j in range(p):
        piv = j
        big = np.abs(M[j, j])
        for i in range(j + 1, p):
            if np.abs(M[i, j]) > big:
                big = np.abs(M[i, j])
                piv = i
        if piv != j:
            for k in range(p):
                M[j, k], M[piv, k] = M[piv, k], M[j, k]
            v[j], v[piv] = v[piv], v[j]
        inv = 1.0 / M[j, j]
        for i in range(j + 1, p):
            f = M[i, j] * inv
            if f != 0.0:
                for k in range(j + 1, p):
                    M[i, k] -= f * M[j, k]
                v[i] -= f * v[j]
    for j in range(p - 1, -1, -1):
        acc = v[j]
        for k in range(j + 1, p):
            acc -= M[j, k] * x[k]
        x[j] = acc / M[j, j]


@njit(cache=True, error_model="numpy", nogil=True)
def windowed_least_squares(SU, Ur, rr, w, win, last, prior, th):
    """The slow stage learning inside a window: ``th`` (n, T, p) written.

    For each run and sample ``k < last``: ``S_k = sum_{j<=k} c_j SU_j^T Ur_j``, ``s_k = sum_{j<=k} c_j
    SU_j^T rr_j`` with ``c_j = w_j win_j``, and ``th_k = (prior + S_k)^-1 s_k``; from ``last`` on ``th``
    stays at ``th_{last-1}``. ``SU``, ``Ur`` (n, T, m, p), ``rr`` (n, T, m), ``w`` (n, T), ``win`` (T,)
    bool, ``prior`` (p, p). A sample with ``c_j = 0`` adds nothing, so its solution is the previous one.
    """
    n, T, m, p = SU.shape
    S = np.zeros((p, p))
    s = np.zeros(p)
    L = np.empty((p, p))
    x = np.empty(p)
    for r in range(n):
        S[:, :] = 0.0
        s[:] = 0.0
        for k in range(last):
            c = w[r, k] if win[k] else 0.0
            if c != 0.0:
                for i in range(p):
                    for j in range(p):
                        a = 0.0
                        for q in range(m):
                            a += SU[r, k, q, i] * Ur[r, k, q, j]
                        S[i, j] += a * c
                    a = 0.0
                    for q in range(m):
                        a += SU[r, k, q, i] * rr[r, k, q]
                    s[i] += a * c
            if c != 0.0 or k == 0:
                for i in range(p):
                    for j in range(p):
                        L[i, j] = prior[i, j] + S[i, j]
                _solve_into(L, s, x)
            for i in range(p):
                th[r, k, i] = x[i]
        for k in range(last, T):
            for i in range(p):
                th[r, k, i] = th[r, last - 1, i]
