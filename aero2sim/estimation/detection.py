"""Fault detection and isolation from loss-of-effectiveness estimates, batched.

The estimator (:class:`~aero2sim.estimation.AugmentedKalmanFilter`) gives ``gamma_hat`` per motor; this
module turns it into a decision per motor -- fault / no fault -- and the time the
fault was declared. Isolation is per motor by construction: each motor has its
own estimate and its own decision.

Rule (``docs/estimator.md`` for the tuning and the numbers):

``rule="cusum"`` (default)
    One-sided CUSUM of the excess of ``gamma_hat`` over an allowance ``nu``::

        S_k = max(0, S_{k-1} + w_k (gamma_hat_k - nu) dt)       [s]
        alarm when S_k >= h

    It integrates evidence, so a brief spike (the estimate's reaction to an
    unmodelled transient at a reference step) must be large *and* long to trip
    it, while a real fault of size ``gamma`` trips it within
    ``h/(gamma - nu)`` seconds of the estimate rising. Once active, a lower
    CUSUM ``L_k = max(0, L_{k-1} + w_k (nu_off - gamma_hat_k) dt)`` clears the
    alarm when ``L_k >= h`` (hysteresis: ``nu_off < nu``).
``rule="threshold"``
    Alarm when ``gamma_hat > on`` has held for ``min_duration``; clear when
    ``gamma_hat < off`` has held for ``min_duration``.

``w_k`` is an optional per-sample weight in [0, 1] (e.g. the estimator's
``weight``): where the estimator was gated (mechanical stop, saturation) the
decision statistics hold their value instead of reacting.

``detected`` latches the first alarm; ``active`` follows the hysteresis.
Array convention: runs x time x motors, seconds (``aero2sim``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import check_option, check_range
from ..errors import ParameterError
from ..params import CONTROL_RATE
from ._checks import check_runs

__all__ = ["RULES", "Detection", "FaultDetector"]


RULES = ("cusum", "threshold")


def _lindley(x: np.ndarray) -> np.ndarray:
    """``S_k = max(0, S_{k-1} + x_k)`` with ``S_{-1} = 0``, vectorised."""
    C = np.cumsum(x)
    return C - np.minimum(0.0, np.minimum.accumulate(C))


@dataclass
class Detection:
    """Decision per run and motor.

    Attributes
    ----------
    detected : ndarray of bool (runs, 2)
        A fault was declared at some time (latched).
    detection_time : ndarray (runs, 2)
        Time of the first alarm [s] (NaN where none).
    active : ndarray of bool (runs, T, 2) or None
        Alarm state over time with hysteresis (offline :meth:`FaultDetector.run` only).
    statistic : ndarray (runs, T, 2) or None
        The decision statistic (CUSUM ``S`` [s], or time above ``on`` [s]).
    """

    detected: np.ndarray
    detection_time: np.ndarray
    active: np.ndarray | None = None
    statistic: np.ndarray | None = None

    def summary(self, run: int = 0) -> dict:
        """``{"motor0": {"detected": bool, "detection_time": float | None}, "motor1": ...}`` for one run."""
        out = {}
        for m in range(2):
            tm = float(self.detection_time[run, m])
            out[f"motor{m}"] = {"detected": bool(self.detected[run, m]), "detection_time": None if np.isnan(tm) else tm}
        return out


def _per_motor(name: str, value) -> float | tuple[float, float]:
    """A level in [0, 1]: one number, or one per motor (a tuple, broadcast over (..., 2))."""
    arr = check_range(name, value, 0.0, 1.0)
    if arr.ndim == 0:
        return float(arr)
    if arr.shape != (2,):
        raise ParameterError(f"{name} must be a number or one per motor (2); got {value!r}")
    return (float(arr[0]), float(arr[1]))


class FaultDetector:
    """Batched per-motor fault decision on ``gamma_hat`` time series.

    Parameters
    ----------
    rule : {"cusum", "threshold"}
        Decision rule (module docstring).
    nu : float
        CUSUM allowance: the level of ``gamma_hat`` a healthy rig may show
        (estimation noise, closed-loop quantisation effects and model error).
        Default 0.25 (healthy runs peak below 0.1, +-10 % mismatched ones
        without a baseline below 0.2).
    nu_off : float
        CUSUM level below which the alarm clears. Default 0.1.
    h : float
        CUSUM decision threshold [s]. Default 0.01: a spike to 0.35 must last
        0.1 s to trip it; ``gamma = 0.7`` trips it ~0.03 s after the estimate
        has passed ``nu``.
    on, off : float
        ``threshold`` rule: alarm and clear levels. Defaults 0.25 and 0.15.
    min_duration : float
        ``threshold`` rule: how long a level must hold [s]. Default 0.15.
    dt : float
        Sample period [s].
    t0 : float
        Time of the first sample [s] (for ``detection_time``).
    ignore_before : float
        Do not decide during the first seconds after reset (the estimator's
        start-up) [s]. Default 0.5.
    """

    def __init__(
        self,
        rule: str = "cusum",
        *,
        nu: float = 0.25,
        nu_off: float = 0.1,
        h: float = 0.01,
        on: float = 0.25,
        off: float = 0.15,
        min_duration: float = 0.15,
        dt: float = 1.0 / CONTROL_RATE,
        t0: float = 0.0,
        ignore_before: float = 0.5,
    ):
        self.rule = check_option("rule", rule, RULES)
        self.nu = _per_motor("nu", nu)
        self.nu_off = _per_motor("nu_off", nu_off)
        if np.any(np.asarray(self.nu_off) > np.asarray(self.nu)):
            raise ParameterError(f"nu_off must not exceed nu ({self.nu}); got {nu_off!r}")
        self.h = float(check_range("h", h, 0.0, np.inf, inclusive=False))
        self.on = float(check_range("on", on, 0.0, 1.0))
        self.off = float(check_range("off", off, 0.0, 1.0))
        if self.off > self.on:
            raise ParameterError(f"off must not exceed on ({self.on}); got {off!r}")
        self.min_duration = float(check_range("min_duration", min_duration, 0.0, np.inf))
        self.dt = float(check_range("dt", dt, 0.0, 1.0, inclusive=False))
        self.t0 = float(check_range("t0", t0))
        self.ignore_before = float(check_range("ignore_before", ignore_before, 0.0, np.inf))
        self._n = None

    # ------------------------------------------------------------------ online
    def reset(self, n_runs: int) -> None:
        """Start a new batch of ``n_runs`` runs."""
        n = check_runs(n_runs)
        self._n, self._k = n, 0
        self._up = np.zeros((n, 2))
        self._down = np.zeros((n, 2))
        self._active = np.zeros((n, 2), bool)
        self._time = np.full((n, 2), np.nan)

    def step(self, gamma_hat, weight=None) -> np.ndarray:
        """Update with one sample; returns the alarm state ``active`` (runs, 2) bool.

        Parameters
        ----------
        gamma_hat : array_like (runs, 2)
            Estimates in [0, 1].
        weight : array_like (runs,) or (runs, 2), optional
            Per-sample weight in [0, 1] (0 = hold the statistics).
        """
        if self._n is None:
            raise ParameterError("call reset(n_runs) before step()")
        g = np.asarray(gamma_hat, dtype=float)
        if g.shape != (self._n, 2):
            raise ParameterError(f"gamma_hat must have shape ({self._n}, 2); got {g.shape}")
        w = self._weight(weight, (self._n,))
        t = self.t0 + self._k * self.dt
        if t < self.t0 + self.ignore_before:
            w = np.zeros_like(w)
        dt = self.dt
        if self.rule == "cusum":
            self._up = np.maximum(0.0, self._up + w * (g - self.nu) * dt)
            self._down = np.where(self._active, np.maximum(0.0, self._down + w * (self.nu_off - g) * dt), 0.0)
            rise = ~self._active & (self._up >= self.h)
            fall = self._active & (self._down >= self.h)
        else:
            hold = w > 0
            self._up = np.where(hold, np.where(g > self.on, self._up + dt, 0.0), self._up)
            self._down = np.where(hold, np.where(g < self.off, self._down + dt, 0.0), self._down)
            rise = ~self._active & (self._up >= self.min_duration - 1e-12) & (w > 0)
            fall = self._active & (self._down >= self.min_duration - 1e-12) & (w > 0)
        self._active = (self._active | rise) & ~fall
        if self.rule == "cusum":
            self._up = np.where(fall, 0.0, self._up)
        self._time = np.where(rise & np.isnan(self._time), t, self._time)
        self._k += 1
        self.statistic_ = self._up.copy()
        return self._active.copy()

    @property
    def detection(self) -> Detection:
        """Decision so far (online use)."""
        if self._n is None:
            raise ParameterError("call reset(n_runs) before reading detection")
        return Detection(~np.isnan(self._time), self._time.copy())

    def _weight(self, weight, shape) -> np.ndarray:
        if weight is None:
            return np.ones(shape + (2,))
        w = np.asarray(weight, dtype=float)
        if w.shape == shape:
            w = np.repeat(w[..., None], 2, axis=-1)
        if w.shape != shape + (2,):
            raise ParameterError(f"weight must have shape {shape} or {shape + (2,)}; got {w.shape}")
        if np.any(~np.isfinite(w)) or np.any(w < 0) or np.any(w > 1):
            raise ParameterError("weight must lie in [0, 1]")
        return w

    # ------------------------------------------------------------------ offline
    def run(self, gamma_hat, t=None, weight=None) -> Detection:
        """Decide over whole records (the same recursion as :meth:`step`).

        Parameters
        ----------
        gamma_hat : array_like (runs, T, 2) or (T, 2)
            Estimates in [0, 1], e.g. :attr:`EstimatorResult.gamma_hat`.
        t : array_like (T,), optional
            Sample times [s], uniform; default ``t0 + k dt``. Sets ``t0`` and
            ``dt`` for this call.
        weight : array_like (runs, T) or (runs, T, 2), optional
            Per-sample weights (e.g. :attr:`EstimatorResult.weight`).

        Returns
        -------
        Detection
        """
        g = np.asarray(gamma_hat, dtype=float)
        single = g.ndim == 2
        if single:
            g = g[None]
            if weight is not None:
                weight = np.asarray(weight, float)[None]
        if g.ndim != 3 or g.shape[-1] != 2:
            raise ParameterError(f"gamma_hat must have shape (runs, T, 2) or (T, 2); got {np.shape(gamma_hat)}")
        if not np.all(np.isfinite(g)):
            raise ParameterError("gamma_hat must be finite")
        n, T = g.shape[:2]
        saved = (self.t0, self.dt)
        if t is not None:
            t = np.asarray(t, dtype=float)
            if t.shape != (T,):
                raise ParameterError(f"t must have shape ({T},) like gamma_hat's time axis; got {t.shape}")
            if T > 1:
                d = np.diff(t)
                if np.any(d <= 0) or np.ptp(d) > 1e-6 * max(d.mean(), 1e-12) + 1e-9:
                    raise ParameterError("t must be uniformly increasing")
                self.dt = float(d.mean())
            self.t0 = float(t[0])
        w = self._weight(weight, (n, T))
        try:
            if self.rule == "cusum":
                det = self._run_cusum(g, w)
            else:
                det = self._run_by_steps(g, w)
        finally:
            self.t0, self.dt = saved
        if single:
            det = Detection(det.detected[0], det.detection_time[0], det.active[0], det.statistic[0])
        return det

    def _run_by_steps(self, g, w) -> Detection:
        n, T = g.shape[:2]
        self.reset(n)
        active = np.empty((n, T, 2), bool)
        stat = np.empty((n, T, 2))
        for k in range(T):  # the threshold rule's counters: a plain loop, vectorised over runs
            active[:, k] = self.step(g[:, k], w[:, k])
            stat[:, k] = self.statistic_
        return Detection(~np.isnan(self._time), self._time.copy(), active, stat)

    def _run_cusum(self, g, w) -> Detection:
        """The CUSUM of :meth:`step` over whole records, one alarm episode at a time.

        Between resets ``S_k = max(0, S_{k-1} + x_k)`` equals ``C_k - min(0, min_{j<=k} C_j)``
        with ``C`` the cumulative sum of the increments (Lindley), so each episode is
        a few vectorised passes.
        """
        n, T = g.shape[:2]
        t = self.t0 + np.arange(T) * self.dt
        w = np.where((t < self.t0 + self.ignore_before)[None, :, None], 0.0, w)
        inc_up = w * (g - self.nu) * self.dt
        inc_dn = w * (self.nu_off - g) * self.dt
        active = np.zeros((n, T, 2), bool)
        stat = np.zeros((n, T, 2))
        first = np.full((n, 2), np.nan)
        for r in range(n):
            for m in range(2):
                up, dn = inc_up[r, :, m], inc_dn[r, :, m]
                pos = 0
                while pos < T:
                    S = _lindley(up[pos:])
                    hit = np.nonzero(S >= self.h)[0]
                    if hit.size == 0:
                        stat[r, pos:, m] = S
                        break
                    k = pos + int(hit[0])  # rise
                    if np.isnan(first[r, m]):
                        first[r, m] = t[k]
                    L = _lindley(dn[k + 1 :])
                    fall = np.nonzero(L >= self.h)[0]
                    f = T if fall.size == 0 else k + 1 + int(fall[0])
                    active[r, k:f, m] = True
                    stat[r, pos:f, m] = S[: f - pos]
                    if f < T:
                        stat[r, f, m] = 0.0  # reset on clearing
                    pos = f + 1
        return Detection(~np.isnan(first), first, active, stat)

    def __repr__(self) -> str:
        if self.rule == "cusum":
            return f"FaultDetector(rule='cusum', nu={self.nu}, nu_off={self.nu_off}, h={self.h})"
        return f"FaultDetector(rule='threshold', on={self.on}, off={self.off}, min_duration={self.min_duration})"
