"""The compiled loop of :func:`aero2sim.kernel.filters.lfilter` (numba, ``cache=True``; imported on first use)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy")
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
