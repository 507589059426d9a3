"""Diagnosis of whole logs: the fault estimator and the detector in one call (:func:`diagnose`).

Array convention: runs x time x motors, seconds (``aero2sim``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .detection import Detection, FaultDetector
from .kalman import AugmentedKalmanFilter

__all__ = ["Diagnosis", "diagnose"]


@dataclass
class Diagnosis:
    """Estimates and decisions of one :func:`diagnose` call (runs x time x motors).

    Attributes
    ----------
    t : ndarray (T,)
        Sample times [s].
    gamma_hat : ndarray (runs, T, 2)
        Loss-of-effectiveness estimates in [0, 1].
    gamma_raw : ndarray (runs, T, 2)
        Unclipped estimates relative to the estimator's nominal model (a value
        far outside [0, 1] means the model does not fit the log at all, e.g. a
        different sign convention).
    weight : ndarray (runs, T)
        The estimator's per-sample weight (0 where it was gated).
    detection : Detection
        Per-motor decision (``active`` over time included).
    warmup : float
        Time after which the summary statistics are taken [s] (the estimator's
        start-up, or the end of its baseline window).
    baseline : ndarray (runs, 2) or None
        Healthy effectiveness the estimator calibrated in its baseline window.
    gamma_model : ndarray (runs, T, 2) or None
        Unclipped estimates against the model itself (the estimator without
        its baseline window), with ``diagnose(..., against_model=True)``.
    gamma_std : ndarray (runs, T, 2) or None
        The estimator's own standard deviation of ``gamma_raw`` (its belief; large where
        the data carried little about the thrust, e.g. while an axis was held).
    """

    t: np.ndarray
    gamma_hat: np.ndarray
    gamma_raw: np.ndarray
    weight: np.ndarray
    detection: Detection
    warmup: float = 0.0
    baseline: np.ndarray | None = None
    gamma_model: np.ndarray | None = None
    gamma_std: np.ndarray | None = None

    @property
    def detected_signal(self) -> np.ndarray:
        """(runs, T) 1.0 while either motor's alarm is active, else 0.0 (the log's ``detected``)."""
        return np.any(self.detection.active, axis=-1).astype(float)

    @property
    def settled(self) -> np.ndarray:
        """(T,) bool: the samples after :attr:`warmup` (every sample of a log shorter than it)."""
        after = self.t >= self.t[0] + self.warmup
        return after if after.any() else np.ones_like(after)

    def summary(self, run: int = 0) -> dict:
        """Per motor: final, mean and max estimate after :attr:`warmup`, decision and its time.

        ``{"motor0": {"gamma": float, "gamma_mean": float, "gamma_max": float,
        "detected": bool, "detection_time": float | None}, "motor1": {...}}``
        """
        after = self.settled
        det = self.detection.summary(run)
        out = {}
        for m in range(2):
            g = self.gamma_hat[run, :, m]
            out[f"motor{m}"] = {
                "gamma": float(g[-1]),
                "gamma_mean": float(g[after].mean()),
                "gamma_max": float(g[after].max()),
                **det[f"motor{m}"],
            }
        return out


def diagnose(u, y, t=None, *, estimator=None, detector=None, against_model: bool = False) -> Diagnosis:
    """Estimate both rotors' loss of effectiveness over whole logs and decide fault / no fault.

    Parameters
    ----------
    u : array_like (runs, T, 2) or (T, 2)
        Applied voltages [V] (``u[:, k]`` held over ``[t_k, t_{k+1})``).
    y : array_like (runs, T, 4) or (T, 4)
        Measured ``[pitch, yaw, pitch_rate, yaw_rate]`` [rad, rad/s].
    t : array_like (T,), optional
        Uniform sample times [s]; default ``k * estimator.dt``.
    estimator : AugmentedKalmanFilter, optional
        Default: the paper model's (``AugmentedKalmanFilter()``); its ``dt`` must
        match the sample period of ``t``.
    detector : FaultDetector, optional
        Default ``FaultDetector()``. No decision is taken inside the estimator's
        baseline window (the model is being calibrated there).
    against_model : bool
        Also the estimate against the model itself (:attr:`Diagnosis.gamma_model`,
        :meth:`AugmentedKalmanFilter.run`), from the same pass.

    Returns
    -------
    Diagnosis
        With a leading runs axis (also for (T, .) inputs).
    """
    est = AugmentedKalmanFilter() if estimator is None else estimator
    det = FaultDetector() if detector is None else detector
    if not hasattr(est, "run") or not hasattr(est, "dt"):
        raise ParameterError(f"estimator must be an AugmentedKalmanFilter; got {type(est).__name__}")
    if not isinstance(det, FaultDetector):
        raise ParameterError(f"detector must be a FaultDetector; got {type(det).__name__}")
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    if u.ndim == 2:
        u, y = u[None], y[None]
    T = u.shape[1] if u.ndim == 3 else 0
    if t is None:
        t = np.arange(T) * est.dt
    t = np.asarray(t, dtype=float)
    if t.shape != (T,):
        raise ParameterError(f"t must have shape ({T},) like the logs' time axis; got {t.shape}")
    if T > 1 and abs(float(np.mean(np.diff(t))) - est.dt) > 1e-6 * est.dt:
        raise ParameterError(
            f"the estimator's dt ({est.dt:g} s) does not match the sample period of t "
            f"({float(np.mean(np.diff(t))):g} s)"
        )
    res = est.run(u, y, against_model=True) if against_model else est.run(u, y)
    warmup = max(det.ignore_before, 1.0)
    weight = res.weight
    if getattr(est, "baseline", None) is not None:
        warmup = max(warmup, float(est.baseline[1]))
        weight = weight * (t - t[0] >= est.baseline[1])[None, :]
    detection = det.run(res.gamma_hat, t, weight=weight)
    return Diagnosis(
        t=t,
        gamma_hat=res.gamma_hat,
        gamma_raw=res.gamma_raw,
        weight=res.weight,
        detection=detection,
        warmup=warmup,
        baseline=res.baseline,
        gamma_model=res.gamma_model,
        gamma_std=res.gamma_std,
    )
