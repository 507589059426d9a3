"""The two-stage filter one sample at a time, batched over runs (what the closed-loop simulator calls).

The same recursion as the whole-log evaluation (:mod:`._offline`), written per sample:
the first stage predicts and corrects the state with the steady-state gain, the
sensitivities ``U`` follow it, the slow stage accumulates its information (inside the
baseline window, or with forgetting) and the fast stage updates gamma (the Kalman
update of a random walk with per-motor forgetting). The layout of the parameter vector
and its algebra are :class:`~._terms.ParameterTerms`' (shared with the offline path).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._offline import ROW_AXIS
from ._recursions import inv2

__all__ = ["OnlineState", "Sample", "gate_weight", "step_two_stage"]


@dataclass
class OnlineState:
    """Recursion state of one batch (see :meth:`AugmentedKalmanFilter.reset`)."""

    n: int
    k: int = 0
    om: np.ndarray | None = None  # actuator speed state (runs, 2)
    msens: np.ndarray | None = None  # motor speed sensitivities to log km, log Jr (runs, 2, 2)
    y_prev: np.ndarray | None = None  # last measurement (runs, 4) (for the spring correction)
    x: np.ndarray | None = None  # first-stage filtered state (runs, 4) / augmented state
    V: np.ndarray | None = None  # sensitivity d x_filt / d theta (runs, 4, p)
    lam_f: np.ndarray | None = None  # fast-stage information (runs, 2, 2)
    lam_s: np.ndarray | None = None  # slow-stage information (runs, p, p)
    xi_s: np.ndarray | None = None
    theta: np.ndarray | None = None  # whole parameter vector in the nominal basis (runs, p)
    gam: np.ndarray | None = None  # fast-stage gamma (relative to the baseline in relative mode) (runs, 2)
    P: np.ndarray | None = None  # augmented covariance
    since_gate: np.ndarray | None = None  # samples since the gate was last closed
    base_sum: np.ndarray | None = None  # augmented method: sum of 1 - gamma over the window
    base_n: int = 0
    th_s: np.ndarray | None = None  # last slow-stage solution (runs, p)
    qbuf: np.ndarray | None = None  # the last stick_n angles (runs, stick_n, 2), a ring buffer
    abuf: np.ndarray | None = None  # the last stick_n model accelerations (runs, stick_n, 2)
    since_held: np.ndarray | None = None  # samples since each axis was last held (runs, 2)


@dataclass
class Sample:
    """What one step of a filter yields, per run (the ``*_`` attributes of the filter)."""

    gamma_hat: np.ndarray  # (runs, 2) in [0, 1]
    gamma_raw: np.ndarray  # (runs, 2)
    gamma_std: np.ndarray  # (runs, 2)
    state_hat: np.ndarray  # (runs, 4)
    innovation: np.ndarray  # (runs, 4)
    weight: np.ndarray  # (runs,)
    extras: np.ndarray  # (runs, e)
    baseline: np.ndarray | None  # (runs, 2)
    axis_weight: np.ndarray | None = None  # (runs, 2)


def gate_weight(design, st: OnlineState, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Weight (runs,) of this sample in the fault update: 0 while gated or within the hold-off."""
    raw = design.gated(u[:, None, :], y[:, None, :])[:, 0]
    if st.since_gate is None:
        st.since_gate = np.full(st.n, np.iinfo(np.int64).max // 4)
    st.since_gate = np.where(raw, 0, st.since_gate + 1)
    return (st.since_gate > design.hold_n).astype(float)


def axis_weight(design, st: OnlineState, y: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Per-axis weights (runs, 2) of the pitch and yaw rows (:meth:`FilterDesign.axis_weights`, per sample),
    ``accel`` (runs, 2) the nominal model's accelerations at this sample."""
    q = y[:, :2]
    if design.stick_n is None:
        return np.ones_like(q)
    if st.qbuf is None:  # the first sample: the window holds it alone, as the offline padding does
        st.qbuf = np.repeat(q[:, None, :], design.stick_n, axis=1)
        st.abuf = np.repeat(accel[:, None, :], design.stick_n, axis=1)
        st.since_held = np.full(q.shape, np.iinfo(np.int64).max // 4)
    st.qbuf[:, st.k % design.stick_n] = q
    st.abuf[:, st.k % design.stick_n] = accel
    load = np.abs(st.abuf.mean(axis=1)) >= design.stick_load
    held = ((st.qbuf.max(axis=1) - st.qbuf.min(axis=1)) <= design.stick_tol) & load
    st.since_held = np.where(held, 0, st.since_held + 1)
    return (st.since_held > design.hold_n).astype(float)


def _solve_slow(design, st: OnlineState) -> np.ndarray:
    tm = design.terms
    if not design.slow:
        return np.zeros((st.n, tm.p))
    if design.baseline is not None and st.th_s is not None and st.k * design.dt >= design.baseline[1] + design.dt:
        return st.th_s  # frozen after the window
    st.th_s = np.linalg.solve(st.lam_s, st.xi_s[..., None])[..., 0]
    return st.th_s


def step_two_stage(f, st: OnlineState, u_prev: np.ndarray, y: np.ndarray) -> Sample:
    """One sample of the two-stage filter ``f`` (an AugmentedKalmanFilter) on batch state ``st``."""
    d, tm = f.design_, f.design_.terms
    n, p = st.n, tm.p
    Ad, Bd, Dd = d.Ad, d.Bd, d.Dd
    pf = tm.prior[:2, :2]
    if st.k == 0:
        st.om = np.zeros((n, 2))
        st.msens = np.zeros((n, 2, 2))
        st.x = y.copy()
        st.V = np.zeros((n, 4, tm.n_cols))
        st.lam_f = np.broadcast_to(pf, (n, 2, 2)).copy()
        st.lam_s = np.broadcast_to(tm.prior, (n, p, p)).copy()
        st.xi_s = np.zeros((n, p))
        st.theta = np.zeros((n, tm.n_cols))
        gate_weight(d, st, np.zeros((n, 2)), y)  # the gate's memory starts here
        aw = axis_weight(d, st, y, d.model_acceleration(y, np.zeros((n, 2)), np.zeros((n, 2))))
        innov = np.zeros((n, 4))
        w = np.zeros(n)
        th_s = _solve_slow(d, st)
        cov = inv2(st.lam_f)
        gam = np.zeros((n, 2))
    else:
        sens = None
        if st.k == 1:  # the rotors at the first sample (the first command is known only now)
            om0 = f.initial_rotor_speed(u_prev)
            st.om = np.zeros((n, 2)) if om0 is None else om0
        if tm.needs_sensitivities:
            st.msens, dg, da = f.actuator.step_sensitivities(st.om, st.msens, u_prev, d.dt)
            sens = (dg, da)
        st.om, g, a = f.actuator.step(st.om, u_prev, d.dt)
        ak = d.known_accel(a, st.y_prev)
        held = np.zeros((n, 2), bool) if st.since_held is None else st.since_held == 0  # at the last sample
        akh, holding = d.hold(held, st.y_prev, g, ak)
        xp = st.x @ Ad.T + g @ Bd.T + akh @ Dd.T
        U = np.matmul(Ad, st.V) + d.held_regressors(tm.regressors(g, st.x, a, sens), holding)
        r = y - xp
        innov = r - np.matmul(U, st.theta[:, :, None])[:, :, 0]
        st.x = xp + r @ d.Kx.T
        st.V = np.matmul(d.IK, U)
        w = gate_weight(d, st, u_prev, y)
        aw = axis_weight(d, st, y, d.model_acceleration(y, g, ak))
        rows = aw[:, ROW_AXIS]  # (runs, 4): 0 on the rows of a held axis
        Up = U[:, :, :p] * rows[:, :, None]  # the parameters' columns (no shadows)
        rm = r * rows
        SU = np.matmul(d.Sinv, Up)
        SUt = SU.transpose(0, 2, 1)
        M = np.matmul(SUt, Up)
        M = M * w[:, None, None]
        b = np.matmul(SUt, rm[:, :, None])[:, :, 0] * w[:, None]
        if d.slow:
            if d.baseline is not None:
                win = float(d.in_window(st.k * d.dt))
                st.lam_s = st.lam_s + win * M
                st.xi_s = st.xi_s + win * b
            else:
                ld = d.lam_d
                st.lam_s = ld * st.lam_s + M + (1.0 - ld) * tm.prior
                st.xi_s = ld * st.xi_s + b
        th_s = _solve_slow(d, st)
        if d.slow:  # fast stage: gamma alone, on the innovations less the slow stage's model
            th_e = tm.slow_effective(th_s)
            Ug = tm.gamma_columns(U, th_s) * rows[:, :, None]
            SUg = np.matmul(d.Sinv, Ug)
            M = np.matmul(SUg.transpose(0, 2, 1), Ug) * w[:, None, None]
            rf = rm - np.matmul(Up, th_e[:, :, None])[:, :, 0]
            b = np.matmul(SUg.transpose(0, 2, 1), rf[:, :, None])[:, :, 0] * w[:, None]
        lam = d.forgetting(M)  # (runs, 2)
        sq = np.sqrt(lam)
        st.lam_f = sq[:, :, None] * sq[:, None, :] * st.lam_f + M
        # estimate form (the Kalman update of the random walk): consistent with any per-motor
        # forgetting, unlike an information vector forgotten at other rates than the matrix
        cov = inv2(st.lam_f)
        g_prev = st.gam
        gam = g_prev + np.matmul(cov, (b - np.matmul(M, g_prev[:, :, None])[:, :, 0])[:, :, None])[:, :, 0]
    st.gam = gam
    st.theta = tm.total_theta(gam, th_s)
    xhat = st.x + np.matmul(st.V, st.theta[:, :, None])[:, :, 0]
    std = np.sqrt(np.clip(np.diagonal(cov, axis1=1, axis2=2), 0.0, f.gamma_prior_std**2))
    c = 1.0 - th_s[:, :2] if d.baseline is not None else None
    return Sample(np.clip(gam, 0.0, 1.0), st.theta[:, :2].copy(), std, xhat, innov, w, th_s[:, 2:].copy(), c, aw)
