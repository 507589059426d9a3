"""The first-stage filter ``s_{k+1} = F s_k + h_k`` on the modes of ``F``: whole records at once.

The two-stage filter's first stage and its sensitivities are linear time-invariant
filters of the inputs; on the eigenvectors of ``F`` (4 x 4, stable, diagonalisable)
they become scalar first-order filters (:func:`scipy.signal.lfilter`'s arithmetic, compiled:
:func:`aero2sim.kernel.filters.lfilter`), a complex-conjugate pair filtered in real arithmetic.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..kernel.filters import lfilter

__all__ = ["ModalForm"]


@dataclass(frozen=True, eq=False)
class ModalForm:
    """Real modal coordinates of a (4, 4) matrix ``F`` with eigenvalues ``mu``, eigenvectors ``W``.

    Attributes
    ----------
    P : ndarray (m, 4)
        Projection rows onto the kept modal coordinates (real and imaginary parts of a pair).
    Q : ndarray (4, m)
        Reconstruction of the state from them.
    blocks : tuple of (kind, rows, mu)
        ``("real", (i,), mu)`` or ``("pair", (i, j), mu)``: which rows of ``P`` a mode filters.
    """

    P: np.ndarray
    Q: np.ndarray
    blocks: tuple

    @classmethod
    def from_eig(cls, mu: np.ndarray, W: np.ndarray, Winv: np.ndarray) -> ModalForm:
        """The form of ``F = W diag(mu) Winv``: real modes, and one of each complex-conjugate pair (doubled)."""
        keep, scale, used = [], [], set()
        for i, m in enumerate(mu):
            if i in used:
                continue
            if abs(m.imag) < 1e-12 * max(abs(m), 1e-300):
                keep.append(i), scale.append(1.0)
                continue
            j = min((j for j in range(4) if j != i and j not in used), key=lambda j: abs(mu[j] - np.conj(m)))
            used.update((i, j))
            keep.append(i), scale.append(2.0)
        # the same in real arithmetic: projection rows P (m, 4), reconstruction Q (4, m), filter blocks
        P, Q, blocks = [], [], []
        for i, sc in zip(keep, scale):
            v, wv = Winv[i], W[:, i]
            if sc == 1.0:
                blocks.append(("real", (len(P),), complex(mu[i])))
                P.append(v.real)
                Q.append(wv.real)
            else:  # s = 2 Re(w z) = 2 (w_r z_r - w_i z_i)
                blocks.append(("pair", (len(P), len(P) + 1), complex(mu[i])))
                P += [v.real, v.imag]
                Q += [2 * wv.real, -2 * wv.imag]
        return cls(np.array(P), np.array(Q).T.copy(), tuple(blocks))

    @functools.cached_property
    def _mode_filters(self) -> tuple:
        """``(pair, row0, row1, mu_re, mu_im, a1, a2)`` of each block for
        :func:`~aero2sim.kernel.estimator_loops.modal_modes`: the denominators :meth:`solve` gives
        ``lfilter``, ``[1, -mu]`` or ``[1, -2 Re(mu), |mu|^2]``."""
        pair = np.array([kind == "pair" for kind, _, _ in self.blocks])
        row0 = np.array([rows[0] for _, rows, _ in self.blocks], dtype=np.int64)
        row1 = np.array([rows[-1] for _, rows, _ in self.blocks], dtype=np.int64)
        mu = [m for _, _, m in self.blocks]
        a1 = np.array([-2.0 * m.real if p else -m.real for m, p in zip(mu, pair)])
        a2 = np.array([abs(m) ** 2 if p else 0.0 for m, p in zip(mu, pair)])
        return pair, row0, row1, np.array([m.real for m in mu]), np.array([m.imag for m in mu]), a1, a2

    def solve(self, h: np.ndarray) -> np.ndarray:
        """Solve ``s_{k+1} = F s_k + h_k``, ``s_0 = h_{-1}`` for all k at once.

        ``h`` (runs, T, 4, c) holds the initial value in ``h[:, 0]`` and the
        input ``h_{k-1}`` in ``h[:, k]``; returns ``s`` (runs, T, 4, c). On the
        eigenvectors of ``F`` the recursion is scalar first-order filters; a
        complex-conjugate pair ``mu, conj(mu)`` is filtered in real arithmetic, its
        modal coordinate ``z = e/(1 - mu q^-1)`` as two real second-order filters
        ``z = e (1 - conj(mu) q^-1) / (1 - 2 Re(mu) q^-1 + |mu|^2 q^-2)``.

        The basis changes are BLAS products; the modes' filters run compiled, in place
        (:func:`~aero2sim.kernel.estimator_loops.modal_modes`), the same steps as :meth:`solve_numpy`
        (bit for bit, ``tests/test_filters.py``) without its temporaries.
        """
        from ..kernel.estimator_loops import modal_modes

        n, T, _, c = h.shape
        h2 = np.moveaxis(h, 2, 0).reshape(4, -1)  # (4, n*T*c): one BLAS product per basis change
        E = np.ascontiguousarray(self.P @ h2, dtype=float).reshape(-1, n, T, c)
        modal_modes(E, *self._mode_filters)
        s = self.Q @ E.reshape(E.shape[0], -1)
        return np.moveaxis(s.reshape(4, n, T, c), 0, 2)

    def solve_numpy(self, h: np.ndarray) -> np.ndarray:
        """:meth:`solve` with the modes' filters by :func:`~aero2sim.kernel.filters.lfilter` (the reference)."""
        n, T, _, c = h.shape
        h2 = np.moveaxis(h, 2, 0).reshape(4, -1)
        E = (self.P @ h2).reshape(-1, n, T, c)
        for kind, rows, mu in self.blocks:
            if kind == "real":
                E[rows[0]] = lfilter([1.0], [1.0, -mu.real], E[rows[0]], axis=1)
                continue
            er, ei = E[rows[0]], E[rows[1]]
            xr, xi = er.copy(), ei.copy()
            xr[:, 1:] -= mu.real * er[:, :-1] + mu.imag * ei[:, :-1]
            xi[:, 1:] -= mu.real * ei[:, :-1] - mu.imag * er[:, :-1]
            den = [1.0, -2.0 * mu.real, abs(mu) ** 2]
            E[rows[0]] = lfilter([1.0], den, xr, axis=1)
            E[rows[1]] = lfilter([1.0], den, xi, axis=1)
        s = self.Q @ E.reshape(E.shape[0], -1)
        return np.moveaxis(s.reshape(4, n, T, c), 0, 2)
