"""Sensors of the Aero 2: encoders, software tachometers, motor channels, IMU.

The angle encoders and tachometers feed the controller, so :class:`EncoderTach`
runs inside the closed loop. Everything only logged (motor speed, current,
rotor angle, IMU) is computed after the loop from the recorded true trajectory,
vectorised over time and runs (:class:`MotorTach`, :func:`imu_channels`).
Those work on time-major blocks (Tb, runs, ...). Formulas: ``docs/model.md``.
"""

from __future__ import annotations

import numpy as np

from .params import CONTROL_RATE, G, HardwareParams

_ENCODER_RESOLUTION = tuple(HardwareParams().encoder_resolution)

__all__ = ["quantise", "lowpass_coefficient", "EncoderTach", "MotorTach", "imu_channels"]


def quantise(x, resolution, offset=0.0):
    """Encoder reading ``resolution * floor((x + offset)/resolution)`` [same unit as x].

    ``offset`` in [0, resolution) is the (unknown) sub-count position at power-on,
    so a reading starts at 0 for ``x = 0``.
    """
    return resolution * np.floor((x + offset) / resolution)


def lowpass_coefficient(fc: float, dt: float) -> float:
    """``a = 1 - exp(-2 pi fc dt)`` of the tachometers' first-order low-pass ``y += a (x - y)``."""
    return 1.0 - np.exp(-2.0 * np.pi * fc * dt)


class EncoderTach:
    """Quantised pitch/yaw encoders and software tachometers (in the loop).

    Parameters
    ----------
    resolution : (float, float)
        Pitch and yaw encoder resolution [rad/count] (2 pi/2880, 2 pi/4096).
    offsets : ndarray (runs, 2)
        Sub-count offsets in [0, resolution).
    fc : float
        Tachometer first-order low-pass cutoff [Hz].
    dt : float
        Sample period [s].
    exact : bool
        If True, report the true states (the paper model's ``y = C x``).
    """

    def __init__(
        self,
        n_runs: int,
        resolution=_ENCODER_RESOLUTION,
        offsets=None,
        fc: float = 50.0,
        dt: float = 1.0 / CONTROL_RATE,
        exact: bool = False,
    ):
        self.res = np.asarray(resolution, float)
        self.off = np.zeros((n_runs, 2)) if offsets is None else np.asarray(offsets, float)
        self.a = lowpass_coefficient(fc, dt)
        self.dt = float(dt)
        self.exact = exact
        self._prev = None
        self._rate = np.zeros((n_runs, 2))

    def measure(self, angles: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Measured ``[pitch, yaw, pitch_rate, yaw_rate]`` (runs, 4) from true angles and rates (runs, 2)."""
        if self.exact:
            return np.concatenate([angles, rates], 1)
        ang = quantise(angles, self.res, self.off)
        if self._prev is None:
            self._prev = ang
        self._rate += self.a * ((ang - self._prev) / self.dt - self._rate)
        self._prev = ang
        return np.concatenate([ang, self._rate], 1)


class MotorTach:
    """Motor encoders (``counts``/rev) and their software tachometers, fed block by block.

    :meth:`step` takes the true unwrapped rotor angles of a block of samples,
    shape (Tb, runs, 2), and returns the encoder angle wrapped to [0, 2 pi) and
    the tachometer speed [rad/s] (backward difference + first-order low-pass at
    ``fc``), carrying the filter state across blocks.
    """

    def __init__(self, n_runs: int, counts: int, offsets, dt: float, fc: float):
        self.res = 2 * np.pi / counts
        self.off = np.asarray(offsets, float)
        self.dt = float(dt)
        a = lowpass_coefficient(fc, dt)
        self.b, self.a = np.array([a]), np.array([1.0, -(1.0 - a)])
        self._zi = np.zeros((1, n_runs, 2))
        self._prev = None

    def step(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        from scipy.signal import lfilter

        q = quantise(phi, self.res, self.off)
        prev = q[:1] if self._prev is None else self._prev
        raw = np.diff(q, axis=0, prepend=prev) / self.dt
        speed, self._zi = lfilter(self.b, self.a, raw, axis=0, zi=self._zi)
        self._prev = q[-1:]
        return np.mod(q, 2 * np.pi), speed


def imu_channels(q, w, dw, f_rotor, p, accel_noise=None, gyro_noise=None):
    """Accelerometer [m/s^2] and gyro [rad/s] in the body frame (x fwd, y left, z up).

    Parameters
    ----------
    q, w, dw : ndarray (..., 2)
        Pitch/yaw angles, rates and accelerations.
    f_rotor : ndarray (..., 2) complex
        Rotating 1P force of rotor 0 (in the body x-y plane) and rotor 1 (z-x
        plane) [N].
    p : HardwareParams
        IMU position, ranges, body mass and structural gain (first run's set).
    accel_noise, gyro_noise : ndarray (..., 3) or None
        Additive white noise, already scaled.

    Returns
    -------
    accel, gyro : ndarray (..., 3)
    """
    th, dth, ddth = q[..., 0], w[..., 0], dw[..., 0]
    dps, ddps = w[..., 1], dw[..., 1]
    s, c = np.sin(th), np.cos(th)
    # nose-up pitch is a rotation about -y in this right-handed frame
    om = np.stack([dps * s, -dth, dps * c], -1)
    ax, ay, az = ddps * s + dps * dth * c, -ddth, ddps * c - dps * dth * s
    wx, wy, wz = om[..., 0], om[..., 1], om[..., 2]
    rx, ry, rz = (float(v) for v in p.imu_offset)
    # a = alpha x r + omega x (omega x r), written out; omega . r for the triple product
    wr = wx * rx + wy * ry + wz * rz
    ww = wx * wx + wy * wy + wz * wz
    acc = np.stack(
        [
            ay * rz - az * ry + wx * wr - rx * ww + G * s,
            az * rx - ax * rz + wy * wr - ry * ww,
            ax * ry - ay * rx + wz * wr - rz * ww + G * c,
        ],
        -1,
    )
    k = p.structural_gain / p.body_mass
    f0, f1 = f_rotor[..., 0], f_rotor[..., 1]
    acc[..., 0] += k * (f0.real + f1.imag)
    acc[..., 1] += k * f0.imag
    acc[..., 2] += k * f1.real
    gyro = om.copy()
    if accel_noise is not None:
        acc += accel_noise
    if gyro_noise is not None:
        gyro += gyro_noise
    # 16-bit converters over +-range
    ares, gres = p.accel_range / 32768.0, p.gyro_range / 32768.0
    acc = np.clip(np.round(acc / ares) * ares, -p.accel_range, p.accel_range - ares)
    gyro = np.clip(np.round(gyro / gres) * gres, -p.gyro_range, p.gyro_range - gres)
    return acc, gyro
