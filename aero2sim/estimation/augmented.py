"""The paper's augmented-state Kalman filter (eq. 12-18), literally: 6 states, time-varying Riccati.

``method="augmented"`` of :class:`~aero2sim.estimation.AugmentedKalmanFilter`: the state
``[x, gamma]`` with ``A^a_k = [[Ad, N_k], [0, I]]``, ``N_k = -Bd diag(g_k)``, predicted
and corrected per sample with the full covariance, batched over runs with ``einsum``.
Kept as the paper-faithful reference of the two-stage filter; slower.
"""

from __future__ import annotations

import numpy as np

from ._online import OnlineState, Sample, gate_weight

__all__ = ["step_augmented", "relative_gamma"]


def relative_gamma(raw: np.ndarray, c: np.ndarray | None) -> np.ndarray:
    """Fault relative to the baseline effectiveness ``c`` (None = the model), clipped to [0, 1]."""
    if c is None:
        return np.clip(raw, 0.0, 1.0)
    return np.clip(1.0 - (1.0 - raw) / np.maximum(c, 0.05), 0.0, 1.0)


def step_augmented(f, st: OnlineState, u_prev: np.ndarray, y: np.ndarray) -> Sample:
    """One sample of the augmented filter ``f`` (an AugmentedKalmanFilter) on batch state ``st``."""
    d = f.design_
    n, p = st.n, d.terms.p
    m = 4 + p
    Ad, Bd, Dd = d.Ad, d.Bd, d.Dd
    prior = d.terms.prior
    if st.k == 0:
        st.om = np.zeros((n, 2))
        st.x = np.zeros((n, m))
        st.x[:, :4] = y
        P0 = np.zeros((m, m))
        P0[:4, :4] = d.R
        P0[4:, 4:] = np.linalg.inv(prior)
        st.P = np.broadcast_to(P0, (n, m, m)).copy()
        st.base_sum = np.zeros((n, 2))
        gate_weight(d, st, np.zeros((n, 2)), y)
        innov = np.zeros((n, 4))
        w = np.zeros(n)
    else:
        st.om, g, a = f.actuator.step(st.om, u_prev, d.dt)
        a = d.known_accel(a, st.y_prev)
        Fa = np.zeros((n, m, m))  # A^a_k = [[Ad, N_k], [0, I]],  N_k = -Bd diag(g_k)
        Fa[:, :4, :4] = Ad
        Fa[:, :4, 4:6] = -Bd[None] * g[:, None, :]
        if p > 2:
            Fa[:, :4, 6:8] = Dd
        Fa[:, 4:, 4:] = np.eye(p)
        Qa = np.zeros((m, m))
        Qa[:4, :4] = d.Q
        Qa = np.broadcast_to(Qa, (n, m, m)).copy()
        rho = np.minimum((g / f.excitation_knee) ** 2, 1.0)  # random walk scaled by excitation
        Qa[:, 4, 4], Qa[:, 5, 5] = (f.gamma_noise**2 * d.dt * rho).T
        if p > 2:
            Qa[6:, 6:] = np.linalg.inv(prior[2:, 2:]) * d.dt / f.disturbance_memory
        # eq. 14-15: predict
        xp = np.einsum("rij,rj->ri", Fa, st.x)
        xp[:, :4] += g @ Bd.T + a @ Dd.T
        Pp = Fa @ st.P @ Fa.transpose(0, 2, 1) + Qa
        # eq. 16-18: correct (C = [I 0])
        S = Pp[:, :4, :4] + d.R
        K = np.linalg.solve(S, Pp[:, :4, :]).transpose(0, 2, 1)  # Pp C^T S^-1
        w = gate_weight(d, st, u_prev, y)
        K[:, 4:, :] *= w[:, None, None]
        innov = y - xp[:, :4]
        st.x = xp + np.einsum("rij,rj->ri", K, innov)
        IKC = np.broadcast_to(np.eye(m), (n, m, m)).copy()  # Joseph form: valid for the gated gain too
        IKC[:, :, :4] -= K
        st.P = IKC @ Pp @ IKC.transpose(0, 2, 1) + K @ d.R @ K.transpose(0, 2, 1)
        st.P = 0.5 * (st.P + st.P.transpose(0, 2, 1))
        st.x[:, 4:6] = np.clip(st.x[:, 4:6], 0.0, 1.0)  # gamma in [0, 1] (projection)
    gam = st.x[:, 4:6].copy()
    std = np.sqrt(np.maximum(np.diagonal(st.P, axis1=1, axis2=2)[:, 4:6], 0.0))
    c = None
    if d.baseline is not None:
        if d.in_window(st.k * d.dt):
            st.base_sum += 1.0 - gam
            st.base_n += 1
        c = st.base_sum / st.base_n if st.base_n else np.ones((n, 2))
    return Sample(relative_gamma(gam, c), gam, std, st.x[:, :4].copy(), innov, w, st.x[:, 6:].copy(), c)
