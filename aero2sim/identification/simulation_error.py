"""Simulation error: the multi-step least-squares problem of the calibration.

Many windows of the log (``horizon`` samples long) are simulated at once from the
measured state at each window start with the logged voltages
(:func:`~aero2sim.identification.window_sim.simulate_windows`), and the
normalised angle (and speed, current) errors are the residuals that
``scipy.optimize.least_squares`` minimises under a robust loss. The Jacobian is
computed by forward differences with every perturbed parameter set simulated in
the same batch.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from ..errors import ParameterError
from .segments import breakaway
from .specs import (
    DAHL_PAIRS,
    OFFSET_SPEC,
    ONSET_SPEC,
    PARAM_SPECS,
    RATE_SPEC,
    ZSS_SPEC,
    from_search,
    search_bounds,
    stderr_value,
    to_search,
)
from .window_sim import simulate_windows, window_dahl_states

__all__ = ["SimulationErrorProblem", "LOSSES", "robust_cost", "robust_weighted"]

#: Robust losses of ``scipy.optimize.least_squares`` the calibration accepts.
LOSSES = ("linear", "soft_l1", "huber", "cauchy")


class SimulationErrorProblem:
    """Residuals of the multi-step (simulation-error) fit, batched over candidates.

    Search vector: physical parameters (``names``), pitch offsets (``logs``),
    switch-on times (``onset_logs``) and, if ``fit_rates``, the initial pitch and
    yaw rate of every window (as corrections to the differentiated measurement).
    The window rates only act on their own window, so their Jacobian columns come
    from two extra batch members (all windows' rates perturbed at once).

    Parameters
    ----------
    segments : list of Segment
        Data (one sample period).
    prior : HardwareParams
        Value of everything not searched, and the origin of the search variables.
    names, logs, onset_logs : list of str
        Searched parameters; logs with a pitch offset; logs with a switch-on time.
    horizon, stride, window_step, burn_in : int
        Window length, comparison stride, window spacing and motor burn-in [samples].
    n_sub : int
        Plant substeps per sample.
    weights : list of list of float
        Residual weights per segment (:func:`~aero2sim.identification.excitation.signal_weights`).
    use_speed : bool
        Include the logged rotor speeds and currents in the residuals.
    block : float
        Length of the window blocks treated as independent for the covariance [s].
    fit_rates : bool
        Search the windows' initial rates.

    Attributes
    ----------
    window_ids : ndarray (m,) of int
        Window of each residual (set by :meth:`residuals_batch`).
    block_shapes : list of (W, K, S)
        Residual layout per segment (windows, samples, signals), set by :meth:`residuals_batch`.
    """

    def __init__(
        self,
        segments,
        prior,
        names,
        logs,
        onset_logs,
        *,
        horizon,
        stride,
        n_sub,
        burn_in,
        window_step,
        weights,
        use_speed,
        block=4.0,
        fit_rates=True,
    ):
        self._args = (segments, prior, names, logs, onset_logs)
        self._kw = dict(
            horizon=horizon,
            stride=stride,
            n_sub=n_sub,
            burn_in=burn_in,
            window_step=window_step,
            weights=weights,
            use_speed=use_speed,
            block=block,
            fit_rates=fit_rates,
        )
        self.segments, self.prior, self.names = segments, prior, list(names)
        self.logs, self.onset_logs = list(logs), list(onset_logs)
        self.H, self.stride, self.n_sub, self.burn_in = horizon, stride, n_sub, burn_in
        self.weights, self.use_speed = weights, use_speed
        self.window_step, self.block = window_step, block
        self.starts = []
        for s in segments:
            last = s.n - horizon - 1
            st = np.arange(0, last + 1, window_step) if last >= 0 else np.zeros(0, int)
            self.starts.append(st.astype(int))
        self.n_windows = int(sum(len(s) for s in self.starts))
        # windows starting before the breakaway of an axis at rest (+1 s) carry no angle residual:
        # static friction (stiction) holds the rig at first, which the plant's friction cannot do
        self.skip = [[breakaway(s, j) for j in range(2)] for s in segments]
        # axes whose initial rate is a nuisance parameter (those fitted at all)
        self.rate_axes = [j for j in range(2) if fit_rates and any(w[j] > 0 for w in weights)]
        self.n_glob = len(self.names) + len(self.logs) + len(self.onset_logs)
        self.specs = (
            [PARAM_SPECS[n] for n in self.names]
            + [OFFSET_SPEC] * len(self.logs)
            + [ONSET_SPEC] * len(self.onset_logs)
            + [RATE_SPEC] * (self.n_windows * len(self.rate_axes))
        )
        # Coulomb torque of an axis whose pre-sliding stiffness is fitted: searched as the zone C / sigma
        self.coupled = {
            self.names.index(cn): self.names.index(sn) for sn, cn in DAHL_PAIRS if sn in self.names and cn in self.names
        }
        for i in self.coupled:
            self.specs[i] = ZSS_SPEC
        self.base = [getattr(prior, n) for n in self.names] + [0.0] * (len(self.specs) - len(self.names))
        self._cache = {}
        self._zcache = {}
        self.window_ids = None
        self.block_shapes = []
        self._last_jac = None

    @property
    def n(self):
        """Length of the search vector."""
        return len(self.specs)

    def thinned(self, max_windows: int) -> SimulationErrorProblem:
        """The same problem on at most about ``max_windows`` windows (spread over the data), for start searches.

        Its search vector has the same global part (``x[:n_glob]``); only the window rates differ.
        """
        f = int(np.ceil(self.n_windows / max(max_windows, 1)))
        if f <= 1:
            return self
        kw = dict(self._kw, window_step=self._kw["window_step"] * f)
        return SimulationErrorProblem(*self._args, **kw)

    def restricted(self, names: list, logs: list) -> SimulationErrorProblem:
        """The same problem searching only ``names`` and the pitch offsets of ``logs`` (windows unchanged)."""
        segments, prior, _, _, onset_logs = self._args
        return SimulationErrorProblem(segments, prior, names, logs, onset_logs, **self._kw)

    def bounds(self):
        """``(lo, hi)`` arrays (n,) of the search vector."""
        lo, hi = zip(*[search_bounds(sp, b) for sp, b in zip(self.specs, self.base)]) if self.specs else ((), ())
        return np.array(lo, float), np.array(hi, float)

    def decode(self, x):
        """``(params, offsets, onsets)`` of search vector ``x``: HardwareParams, log -> rad, log -> s."""
        k = len(self.names)
        vals = [from_search(sp, xi, b) for sp, xi, b in zip(self.specs[: self.n_glob], x[: self.n_glob], self.base)]
        for i, si in self.coupled.items():  # C = sigma * z_ss
            vals[i] = vals[si] * vals[i]
        params = self.prior.replace(**dict(zip(self.names, vals[:k])))
        offsets = dict(zip(self.logs, vals[k : k + len(self.logs)]))
        onsets = dict(zip(self.onset_logs, vals[k + len(self.logs) :]))
        return params, offsets, onsets

    def rates(self, x) -> np.ndarray:
        """Initial-rate corrections (n_windows, 2) [rad/s]."""
        out = np.zeros((self.n_windows, 2))
        if self.rate_axes:
            out[:, self.rate_axes] = 0.01 * np.asarray(x[self.n_glob :]).reshape(self.n_windows, -1)
        return out

    def encode(self, params, offsets=None, onsets=None, rates=None):
        """Search vector (n,) of parameters, offsets and onsets (dicts by log) and window rates (n_windows, 2)."""
        offsets, onsets = offsets or {}, onsets or {}
        vals = (
            [getattr(params, n) for n in self.names]
            + [offsets.get(g, 0.0) for g in self.logs]
            + [onsets.get(g, 0.0) for g in self.onset_logs]
        )
        for i, si in self.coupled.items():
            sig = max(vals[si], PARAM_SPECS[self.names[si]].lo)
            vals[i] = max(vals[i], 1e-12) / sig
        x = [to_search(sp, v, b) for sp, v, b in zip(self.specs, vals, self.base)]
        r = np.zeros((self.n_windows, 2)) if rates is None else rates
        return np.concatenate([np.array(x, float), (r[:, self.rate_axes] / 0.01).ravel()])

    def values_se(self, x, cov) -> tuple[list, list]:
        """Physical values and standard errors of ``names`` at ``x`` from a covariance of the search variables."""
        params, _, _ = self.decode(x)
        vals, ses = [], []
        for i, n in enumerate(self.names):
            v = float(getattr(params, n))
            if i in self.coupled:  # log C = log sigma + log z_ss (+ const)
                si = self.coupled[i]
                var = cov[i, i] + cov[si, si] + 2 * cov[i, si]
                se = abs(v) * float(np.sqrt(max(var, 0.0)))
            else:
                se = stderr_value(self.specs[i], v, float(np.sqrt(max(cov[i, i], 0.0))))
            vals.append(v)
            ses.append(se)
        return vals, ses

    def residuals_batch(self, X: np.ndarray, extra_rates=None) -> np.ndarray:
        """Residual vectors (C, m) for candidates ``X`` (C, n).

        ``extra_rates`` (C, 2): added to every window's initial rates of that candidate.
        """
        C = len(X)
        dec = [self.decode(x) for x in X]
        cands = [d[0] for d in dec]
        R0 = np.stack([self.rates(x) for x in X])  # (C, Wtot, 2)
        if extra_rates is not None:
            R0 = R0 + np.asarray(extra_rates)[:, None, :]
        out, wid = [], []
        self.block_shapes = []
        w0 = 0
        for si, (s, st) in enumerate(zip(self.segments, self.starts)):
            if st.size == 0:
                continue
            offs = np.array([d[1].get(s.log, 0.0) for d in dec])
            onset = np.array([d[2][s.log] for d in dec]) if s.log in self.onset_logs else None
            if len(self._zcache) > 4096:
                self._zcache = {}
            z0 = window_dahl_states(cands, s, st, self._zcache)
            Qp, Op, Ip = simulate_windows(
                cands,
                offs,
                s,
                st,
                self.H,
                self.stride,
                self.n_sub,
                self.burn_in,
                onset,
                dw0=R0[:, w0 : w0 + st.size],
                z0=z0,
            )
            idx = st[:, None] + self.stride * np.arange(1, self.H // self.stride + 1)[None, :]  # (W, K)
            parts = []
            for j in range(2):
                wgt = self.weights[si][j]
                if wgt > 0:
                    wv = np.where(st < self.skip[si][j], 0.0, wgt)[None, :, None]
                    parts.append((Qp[..., j] - s.q[idx, j][None]) * wv)
            for m in range(2):
                if self.use_speed and s.has_speed(m) and self.weights[si][2 + m] > 0:
                    parts.append((Op[..., m] - s.speed[idx, m][None]) * self.weights[si][2 + m])
            for m in range(2):
                if self.use_speed and s.has_current(m) and self.weights[si][4 + m] > 0:
                    parts.append((Ip[..., m] - s.current[idx, m][None]) * self.weights[si][4 + m])
            r = np.stack(parts, -1)  # (C, W, K, S)
            out.append(r.reshape(C, -1))
            self.block_shapes.append(r.shape[1:])
            wid.append(np.repeat(np.arange(w0, w0 + st.size), r.shape[2] * r.shape[3]))
            w0 += st.size
        self.window_ids = np.concatenate(wid)
        return np.concatenate(out, 1)

    def fun(self, x):
        """Residual vector (m,) at ``x`` (the last one is cached)."""
        key = x.tobytes()
        if key not in self._cache:
            self._cache = {key: self.residuals_batch(x[None])[0]}
        return self._cache[key]

    def least_squares(self, x0, *, max_nfev: int, loss: str, f_scale: float, tr_solver: str = "lsmr"):
        """``scipy.optimize.least_squares`` from ``x0`` within :meth:`bounds` (trust-region reflective).

        Tolerances ``xtol = ftol = 1e-6``, unit ``x_scale``; returns its ``OptimizeResult``.
        """
        lo, hi = self.bounds()
        return least_squares(
            self.fun,
            x0,
            jac=self.jac,
            bounds=(lo, hi),
            method="trf",
            x_scale=1.0,
            max_nfev=max_nfev,
            xtol=1e-6,
            ftol=1e-6,
            tr_solver=tr_solver,
            loss=loss,
            f_scale=f_scale,
        )

    def jac_at(self, x):
        """Jacobian at ``x`` (reused if it was the last one computed)."""
        if self._last_jac is not None and np.array_equal(self._last_jac[0], x):
            return self._last_jac[1]
        return self.jac(x)

    def jac(self, x, *args):
        """Jacobian (m, n) at ``x`` by forward differences, every perturbed vector simulated in one batch."""
        lo, hi = self.bounds()
        X = [x]
        steps = []
        for i in range(self.n_glob):
            xi = x.copy()
            h = 1e-3 if x[i] + 1e-3 <= hi[i] else -1e-3
            xi[i] += h
            steps.append(h)
            X.append(xi)
        hr = 1e-3  # rad/s
        extra = np.zeros((len(X) + len(self.rate_axes), 2))
        for j in self.rate_axes:
            X.append(x.copy())
            extra[len(X) - 1, j] = hr
        R = self.residuals_batch(np.array(X), extra)
        f0 = R[0]
        self._cache = {x.tobytes(): f0}
        J = np.zeros((f0.size, self.n))
        for i in range(self.n_glob):
            J[:, i] = (R[1 + i] - f0) / steps[i]
        wid = self.window_ids
        na = len(self.rate_axes)
        for k in range(na):
            d = (R[1 + self.n_glob + k] - f0) / hr * 0.01  # per search unit (0.01 rad/s)
            cols = self.n_glob + wid * na + k
            J[np.arange(f0.size), cols] = d
        self._last_jac = (x.copy(), J)
        return J


def _unknown_loss(loss: str) -> ParameterError:
    return ParameterError(f"loss must be one of {', '.join(LOSSES)}; got {loss!r}")


def robust_cost(R: np.ndarray, loss: str, f_scale: float) -> np.ndarray:
    """``least_squares``' cost (C,) of residual rows ``R`` (C, m) under ``loss`` (one of :data:`LOSSES`)."""
    z = (R / f_scale) ** 2
    if loss == "linear":
        rho = z
    elif loss == "soft_l1":
        rho = 2 * (np.sqrt(1 + z) - 1)
    elif loss == "huber":
        rho = np.where(z <= 1, z, 2 * np.sqrt(z) - 1)
    elif loss == "cauchy":
        rho = np.log1p(z)
    else:
        raise _unknown_loss(loss)
    return 0.5 * f_scale**2 * rho.sum(1)


def robust_weighted(J: np.ndarray, r: np.ndarray, loss: str, f_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """IRLS-weighted Jacobian and residuals of a robust loss (identity for ``"linear"``)."""
    if loss == "linear":
        return J, r
    z = (r / f_scale) ** 2
    if loss == "soft_l1":
        w = 1.0 / np.sqrt(1.0 + z)
    elif loss == "huber":
        w = np.where(z <= 1, 1.0, 1.0 / np.sqrt(np.maximum(z, 1e-300)))
    elif loss == "cauchy":
        w = 1.0 / (1.0 + z)
    else:
        raise _unknown_loss(loss)
    sw = np.sqrt(w)
    return J * sw[:, None], r * sw
