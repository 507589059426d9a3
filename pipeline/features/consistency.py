"""Sensor consistency: what two logged signals that measure the same motion say about each other.

A sensor fault (bias, drift, stuck value, outliers; :class:`aero2sim.faults.SensorFault`) breaks a
redundancy the rig's physics holds whatever its constants:

* **kinematic**: a rate and the angle it is the derivative of -- ``pitch_rate`` and ``pitch``,
  ``yaw_rate`` and ``yaw``, each rotor's ``speed`` and its encoder ``angle``, the gyro's ``z`` and the
  yaw (``gyro_z = yaw' cos(pitch)``, ``docs/model.md``). The integrated residual
  ``e(t) = integral(rate) dt - (angle(t) - angle(t0))`` stays within the rate filter's lag of 0 on a healthy
  rig (the logged rates are filtered encoder differences: unit DC gain), and a fault moves it: a rate bias
  ``b`` makes it a ramp of slope ``b``, an angle bias a step of ``-b``, a stuck angle the true motion, an
  angle outlier a one-sample jump;
* **electrical**: ``V = Rm i + km Omega`` per motor (inductance neglected), fitted per stretch with an
  intercept so the rig's own constants cancel; a current or speed bias that starts in the stretch is a step
  of the residual;
* **gravity**: the accelerometer minus gravity in the body frame, ``a - g (sin pitch, 0, cos pitch)``; a bias
  that starts in the stretch is a step.

The kinematic residuals lose a dead zone of :data:`DEAD_STEPS` encoder steps first (a real rig's rate filter
leaves a step or two where the simulator's leaves none). Per residual, over a stretch: ``*_step``, the largest
step either way (:func:`largest_rise` of ``e`` and of ``-e``, the larger) [signal unit x s for kinematic, V,
m/s^2]; ``*_drift``, the magnitude of the least-squares slope of ``e`` [rad/s]; ``*_peak``, the largest one-
sample change of ``e`` [rad].
"""

from __future__ import annotations

import numpy as np

from .change import largest_rise

__all__ = ["DEAD_STEPS", "KINEMATIC_PAIRS", "kinematic_residual", "residual_features", "step_either_way"]

#: Kinematic pairs: feature prefix -> (rate signal, angle signal). ``gyro_z`` is divided by ``cos(pitch)``.
KINEMATIC_PAIRS = {
    "pitch_kin": ("pitch_rate", "pitch"),
    "yaw_kin": ("yaw_rate", "yaw"),
    "rotor0_kin": ("speed0", "angle0"),
    "rotor1_kin": ("speed1", "angle1"),
    "gyro_z_kin": ("gyro_z", "yaw"),
}


def kinematic_residual(rate: np.ndarray, angle: np.ndarray, fs: float) -> np.ndarray:
    """``e = cumsum(rate) / fs - (angle - angle[0])`` [rad] of a stretch (trapezoidal sum; ``angle`` unwrapped by
    the caller where it wraps), less its least-squares fit ``c0 + tau (rate - rate[0])``.

    The fit takes out the rate filter's lag: a rate ``r`` lagging the angle's derivative by ``tau`` integrates to
    the angle delayed by ``tau``, so ``e = -tau (r - r[0])`` on a healthy rig whatever ``tau`` (a tachometer's
    ~10 ms at 300 rad/s is a few radians). A bias, a drift or a stuck value is not of that shape and stays."""
    rate = np.asarray(rate, float)
    inc = 0.5 * (rate[1:] + rate[:-1]) / fs
    e = np.concatenate(([0.0], np.cumsum(inc)))
    e = e - (np.asarray(angle, float) - float(angle[0]))
    if e.size < 3:
        return e
    X = np.stack([np.ones_like(rate), rate - rate[0]], 1)
    return e - X @ np.linalg.lstsq(X, e, rcond=None)[0]


def step_either_way(e: np.ndarray, fs: float) -> float:
    """The larger of the largest upward and the largest downward step of ``e`` (NaN where too short)."""
    up, down = largest_rise(e, fs), largest_rise(-e, fs)
    return float(np.nanmax([up, down])) if np.isfinite([up, down]).any() else float("nan")


#: Dead zone of the kinematic residuals, in encoder steps: a real rig's rate filter is not the simulator's, and
#: where it differs the residual moves by a step or two of the encoder (Quanser's PD log: one); nothing below
#: it is evidence. The designed angle faults start at 4.6 steps (0.01 rad of pitch).
DEAD_STEPS = 2.0


def residual_features(prefix: str, e: np.ndarray, fs: float, quantum: float = 0.0) -> dict:
    """``{prefix}_step``, ``{prefix}_drift`` and ``{prefix}_peak`` of residual ``e`` (T,).

    ``quantum``: the resolution of the residual's unit [e.g. rad per encoder step]; :data:`DEAD_STEPS` of it are
    taken off ``step`` and ``peak`` (and off ``drift`` as that much per stretch), floored at 0."""
    dead = DEAD_STEPS * float(quantum)
    cut = lambda x: float(max(0.0, x - dead)) if np.isfinite(x) else float("nan")  # noqa: E731
    out = {f"{prefix}_step": cut(step_either_way(e, fs))}
    if e.size >= 3:
        t = np.arange(e.size) / fs
        tc = t - t.mean()
        slope = abs(np.dot(tc, e - e.mean()) / np.dot(tc, tc))
        out[f"{prefix}_drift"] = float(max(0.0, slope - dead / max(t[-1], 1.0 / fs)))
        out[f"{prefix}_peak"] = cut(np.max(np.abs(np.diff(e))))
    else:
        out[f"{prefix}_drift"] = out[f"{prefix}_peak"] = float("nan")
    return out
