"""What :meth:`AugmentedKalmanFilter.run <aero2sim.estimation.AugmentedKalmanFilter.run>` returns.

Array convention: runs x time x signals, SI units, radians (``aero2sim``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import CONTROL_RATE

__all__ = ["EstimatorResult"]


@dataclass
class EstimatorResult:
    """Output of :meth:`AugmentedKalmanFilter.run` (runs x time x signals).

    Attributes
    ----------
    gamma_hat : ndarray (runs, T, 2)
        Loss-of-effectiveness estimates in [0, 1] (relative to the baseline
        effectiveness if a baseline window was given).
    gamma_raw : ndarray (runs, T, 2)
        Unclipped estimates relative to the model.
    gamma_std : ndarray (runs, T, 2)
        Standard deviation of ``gamma_raw`` the filter reports (its own belief).
    state_hat : ndarray (runs, T, 4)
        Filtered ``[pitch, yaw, pitch_rate, yaw_rate]`` [rad, rad/s].
    innovation : ndarray (runs, T, 4)
        ``y_k - x_hat_{k|k-1}`` with the parameter estimate of ``k-1`` [rad, rad/s].
    weight : ndarray (runs, T)
        Weight of each sample in the fault update: 0 where gated out, else 1.
    extras : ndarray (runs, T, e)
        Slow-stage extra parameters, named by ``extra_names`` (empty if none).
    baseline : ndarray (runs, 2) or None
        Healthy effectiveness ``c`` per motor fitted in the baseline window.
    extra_names : tuple of str
        Names of the ``extras`` columns (:data:`EXTRA_TERMS`).
    dt : float
        Sample period [s].
    axis_weight : ndarray (runs, T, 2) or None
        Weight of the pitch and yaw measurement rows: 0 while the axis was held
        (``stick_gate``), else 1 (two-stage filter only).
    gamma_model : ndarray (runs, T, 2) or None
        Unclipped estimates against the model itself -- the filter without its
        slow stage (no baseline window, no disturbance) -- with
        ``run(..., against_model=True)``; None otherwise.
    """

    gamma_hat: np.ndarray
    gamma_raw: np.ndarray
    gamma_std: np.ndarray
    state_hat: np.ndarray
    innovation: np.ndarray
    weight: np.ndarray
    extras: np.ndarray
    baseline: np.ndarray | None = None
    extra_names: tuple = ()
    dt: float = 1.0 / CONTROL_RATE
    gamma_model: np.ndarray | None = None
    axis_weight: np.ndarray | None = None

    @property
    def t(self) -> np.ndarray:
        """Sample times [s], shape (T,)."""
        return np.arange(self.gamma_hat.shape[-2]) * self.dt

    @property
    def final(self) -> np.ndarray:
        """Last estimate per run and motor, shape (runs, 2) (or (2,))."""
        return self.gamma_hat[..., -1, :]

    @property
    def disturbance(self) -> np.ndarray | None:
        """Estimated additive pitch/yaw accelerations [rad/s^2] (..., T, 2), if estimated."""
        if "d_pitch" not in self.extra_names:
            return None
        i = self.extra_names.index("d_pitch")
        return self.extras[..., [i, i + 1]]
