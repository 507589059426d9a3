"""The two-stage filter over whole logs at once: every recursion vectorised along time.

The same recursion as the per-sample step (:mod:`._online`): the first stage and the
sensitivities are linear time-invariant filters of the inputs (solved on the modes of
``F``, :class:`~._modal.ModalForm`), the slow stage a cumulative or exponentially
forgotten sum, the fast stage's information three scalar time-varying filters and its
estimate an affine recursion (a parallel prefix scan). Only a 2x2 solve per sample
remains, so a 60 s log takes milliseconds.
"""

from __future__ import annotations

import numpy as np

from ._recursions import affine_scan2, forget, holdoff, inv2, lmul, mv, quad, tv_filter, tvec

__all__ = ["ROW_AXIS", "axis_weights", "run_two_stage"]

#: the axis of each measurement row ``[pitch, yaw, pitch_rate, yaw_rate]``
ROW_AXIS = [0, 1, 0, 1]


def _fast_stage(d, Mf: np.ndarray, bf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gamma (runs, T, 2) and its covariance (runs, T, 2, 2) from the per-sample information ``Mf``
    (runs, T, 2, 2) and information vector ``bf`` (runs, T, 2) of the fast stage (design ``d``)."""
    lam = d.forgetting(Mf)  # (n, T, 2); sample 0 has M = 0 -> 1
    pf = d.terms.prior[:2, :2]
    # the information matrix: three scalar recursions in one pass
    a3 = np.stack([lam[..., 0], lam[..., 1], np.sqrt(lam[..., 0] * lam[..., 1])], -1)
    x3 = np.stack([Mf[..., 0, 0], Mf[..., 1, 1], Mf[..., 0, 1]], -1)
    z3 = tv_filter(a3, x3, np.array([pf[0, 0], pf[1, 1], pf[0, 1]]))
    Lf = np.empty_like(Mf)
    Lf[..., 0, 0], Lf[..., 1, 1], Lf[..., 0, 1] = z3[..., 0], z3[..., 1], z3[..., 2]
    Lf[..., 1, 0] = z3[..., 2]
    cov = inv2(Lf)
    # the estimate: gamma_k = gamma_{k-1} + cov_k (b_k - M_k gamma_{k-1}), gamma_{-1} = 0, an affine
    # recursion with data-only coefficients, solved by a parallel prefix scan
    Amat = -np.matmul(cov, Mf)
    Amat[..., 0, 0] += 1.0
    Amat[..., 1, 1] += 1.0
    return affine_scan2(Amat, mv(cov, bf)), cov


def _plain_information(d, U: np.ndarray, r: np.ndarray, wv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fast-stage information ``(Mf, bf)`` of gamma alone against the model: sensitivities ``U``
    (runs, T, 4, 2), innovations ``r`` (runs, T, 4), weights ``wv`` (runs, T, 1)."""
    SU = lmul(d.Sinv, U)
    return quad(SU, U) * wv[..., None], tvec(SU, r) * wv


def _inputs(f, u: np.ndarray, y: np.ndarray, sensitivities: bool):
    """What the filter ``f`` feeds on besides the measurements: ``(g, a, sens, ak, held)`` -- the actuator's
    thrust-equivalent voltages and reaction accelerations (runs, T, 2), its motor sensitivities (or None),
    the known accelerations and the held axes of the stick gate (runs, T, 2)."""
    d = f.design_
    sens = None
    om0 = f.initial_rotor_speed(u[:, 0])
    if sensitivities:
        g, a, dg, da = f.actuator.apply_with_sensitivities(u, d.dt, om0)
        sens = (dg, da)
    else:
        g, a = f.actuator.apply(u, d.dt, om0)
    ak = d.known_accel(a, y)
    # held axes (the stick gate; data only: the measured angles' span and the model's acceleration at the
    # measured state under what acted up to the sample) and the static friction that holds them
    shift = lambda x: np.concatenate([np.zeros_like(x[:, :1]), x[:, :-1]], 1)  # noqa: E731
    held = d.stuck(y[..., :2], d.model_acceleration(y, shift(g), shift(ak)))  # (n, T, 2)
    return g, a, sens, ak, held


def axis_weights(f, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The per-axis weights (runs, T, 2) a pass of the filter ``f`` over ``u`` (runs, T, 2), ``y`` (runs,
    T, 4) gives (:attr:`EstimatorResult.axis_weight`, the stick gate), without the pass: they depend on the
    data and the actuator model only, not on the filter's estimates."""
    return f.design_.axis_weights(_inputs(f, u, y, False)[4])


def run_two_stage(f, u: np.ndarray, y: np.ndarray, against_model: bool = False) -> dict:
    """The two-stage filter ``f`` (an AugmentedKalmanFilter) over records ``u`` (runs, T, 2) [V] and
    ``y`` (runs, T, 4); returns the fields of :class:`~.result.EstimatorResult` (runs first).

    ``against_model``: also ``gamma_model``, the estimate of the same filter without its slow
    stage (no baseline window, no disturbance), from the same first stage. Its sensitivities are
    the first two columns of ``U``, recomputed on their own so that every operation is the one
    the plain filter does: the numbers are that filter's, bit for bit.
    """
    d, tm = f.design_, f.design_.terms
    n, T = u.shape[:2]
    dt, p = d.dt, tm.p
    Ad, Bd, Dd, Kx = d.Ad, d.Bd, d.Dd, d.Kx
    t = np.arange(T) * dt
    g, a, sens, ak, held = _inputs(f, u, y, tm.needs_sensitivities)
    akh, holding = d.hold(held, y, g, ak)
    # stage 1: xp_{k+1} = F xp_k + Ad Kx y_k + Bd g_k + Dd a_k,  xp_0 = y_0
    h = np.empty((n, T, 4, 1))
    h[:, 0, :, 0] = y[:, 0]
    h[:, 1:, :, 0] = (y @ (Ad @ Kx).T + g @ Bd.T + akh @ Dd.T)[:, :-1]
    xp = d.modal.solve(h)[..., 0]
    r = y - xp  # first-stage innovations (r_0 = 0)
    xf = xp + r @ Kx.T
    # sensitivities: U_{k+1} = F U_k + D diag(s_k),  U_0 = 0
    h = np.zeros((n, T, 4, tm.n_cols))
    h[:, 1:] = d.held_regressors(tm.regressors(g, xf, a, sens), holding)[:, :-1]
    U = d.modal.solve(h)
    V = lmul(d.IK, U)
    h_model = np.ascontiguousarray(h[..., :2]) if against_model and d.slow else None  # gamma's columns
    # weights: gates (sample 0 never updates) and the information knee
    raw = d.gated(np.concatenate([np.zeros((n, 1, 2)), u[:, :-1]], 1), y)
    w = holdoff(raw, d.hold_n)
    w[:, 0] = 0.0
    aw = d.axis_weights(held)  # (n, T, 2): 0 where stuck and for the hold-off after
    rows = aw[..., ROW_AXIS]  # (n, T, 4)
    Ur, rr = U[..., :p] * rows[..., None], r * rows  # the parameters' columns (no shadows), the innovations
    wv = w[..., None]
    if d.slow:
        SU = lmul(d.Sinv, Ur)
        if d.baseline is not None:
            # the slow stage learns only inside the window and is frozen after it: running sums of the
            # information inside the window and one solve per sample, compiled (kernel.estimator_loops)
            from ..kernel.estimator_loops import windowed_least_squares

            win = d.in_window(t)
            last = min(max(int(np.nonzero(win)[0][-1]) + 1 if win.any() else 1, 1), T)
            th_s = np.empty((n, T, p))
            c = np.ascontiguousarray
            windowed_least_squares(
                c(SU), c(Ur), c(rr), c(w, dtype=float), c(win, dtype=np.bool_), last, c(tm.prior), th_s
            )
        else:
            SUt = np.swapaxes(SU, -1, -2)
            M = np.matmul(SUt, Ur) * wv[..., None]
            b = np.matmul(SUt, rr[..., None])[..., 0] * wv
            Ls = forget(M, d.lam_d, tm.prior)
            th_s = np.linalg.solve(Ls, forget(b, d.lam_d, None)[..., None])[..., 0]
        # fast stage: gamma alone, on the innovations less the slow stage's model
        Ug = tm.gamma_columns(U, th_s) * rows[..., None]
        SUg = lmul(d.Sinv, Ug)
        Mf = quad(SUg, Ug) * wv[..., None]
        bf = tvec(SUg, rr - mv(Ur, tm.slow_effective(th_s))) * wv
    else:
        th_s = np.zeros((n, T, p))
        Mf, bf = _plain_information(d, Ur, rr, wv)
    gam, cov = _fast_stage(d, Mf, bf)
    theta = tm.total_theta(gam, th_s)
    theta_prev = np.concatenate([np.zeros((n, 1, tm.n_cols)), theta[:, :-1]], 1)
    innov = r - mv(U, theta_prev)
    xhat = xf + mv(V, theta)
    c = 1.0 - th_s[..., :2] if d.baseline is not None else None
    out = {
        "gamma_hat": np.clip(gam, 0.0, 1.0),
        "gamma_raw": theta[..., :2],
        "gamma_std": np.sqrt(np.clip(np.diagonal(cov, axis1=-2, axis2=-1), 0.0, f.gamma_prior_std**2)),
        "state_hat": xhat,
        "innovation": innov,
        "weight": w,
        "axis_weight": aw,
        "extras": th_s[..., 2:],
        "baseline": None if c is None else c[:, -1],
        "gamma_model": None,
    }
    if against_model:
        # without a slow stage the filter is the plain one: gamma_raw is already against the model
        out["gamma_model"] = (
            out["gamma_raw"]
            if h_model is None
            else _fast_stage(d, *_plain_information(d, d.modal.solve(h_model) * rows[..., None], rr, wv))[0]
        )
    return out
