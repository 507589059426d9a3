"""Rotor-synchronous vibration analysis (order tracking).

A broken blade makes a force rotating with the rotor (1P, order 1). The rotor
speed of an Aero 2 wanders with the command, so in a plain spectrum the 1P line
is smeared over tens of hertz; resampled at uniform rotor angle (computed order
tracking), it stays one sharp line at order 1 whatever the speed does.
``docs/model.md`` (*Vibration*) gives the reasoning.
"""

from __future__ import annotations

import numpy as np

__all__ = ["unwrap_rotor_angle", "order_spectrum", "order_amplitude"]


def unwrap_rotor_angle(angle: np.ndarray) -> np.ndarray:
    """Unwrap a rotor encoder angle in [0, 2 pi) (shape (T,)) to a continuous angle [rad]."""
    return np.unwrap(np.asarray(angle, dtype=float))


def order_spectrum(
    angle: np.ndarray,
    x: np.ndarray,
    fs: float | None = None,
    highpass: float = 2.0,
    samples_per_rev: int = 16,
    min_revs: int = 8,
):
    """Amplitude spectrum of ``x`` against rotor order.

    Parameters
    ----------
    angle : ndarray (T,)
        Rotor angle [rad], wrapped or unwrapped (``angle0``/``angle1``).
    x : ndarray (T,)
        Signal sampled at the same instants (e.g. ``accel_y``, ``gyro_z``).
    fs : float, optional
        Sample rate [Hz]; with ``highpass`` removes the slow body motion (gravity
        and manoeuvre terms, far larger than the vibration) before resampling,
        so it cannot leak into the orders.
    highpass : float
        Zero-phase Butterworth high-pass cutoff [Hz] (used when ``fs`` is given).
    samples_per_rev : int
        Angular resampling density; orders up to ``samples_per_rev / 2``.
    min_revs : int
        Fewest revolutions needed; fewer gives empty arrays.

    Returns
    -------
    orders : ndarray (K,)
        Orders (cycles per revolution).
    amplitude : ndarray (K,)
        Single-sided amplitude of ``x`` per order, in the unit of ``x``.

    Notes
    -----
    Only the stretches where the rotor turns one way are used (the one with the
    most revolutions), since order is undefined where the rotor reverses.
    """
    phi = unwrap_rotor_angle(angle)
    x = np.asarray(x, dtype=float)
    if fs is not None and highpass and x.size > 30:
        from scipy.signal import butter, sosfiltfilt

        x = sosfiltfilt(butter(4, highpass, "highpass", fs=fs, output="sos"), x)
    if phi.size < 4:
        return np.zeros(0), np.zeros(0)
    # use the direction in which the rotor turned furthest, monotone part only
    dphi = np.diff(phi)
    sign = 1.0 if dphi[dphi > 0].sum() >= -dphi[dphi < 0].sum() else -1.0
    keep = np.concatenate([[False], sign * dphi > 0])
    phi_m = np.cumsum(np.where(keep, sign * np.diff(phi, prepend=phi[0]), 0.0))
    xs = x[keep]
    ps = phi_m[keep]
    if ps.size < 4 or ps[-1] - ps[0] < 2 * np.pi * min_revs:
        return np.zeros(0), np.zeros(0)
    n_rev = int((ps[-1] - ps[0]) // (2 * np.pi))
    grid = ps[0] + np.arange(n_rev * samples_per_rev) * (2 * np.pi / samples_per_rev)
    xr = np.interp(grid, ps, xs)
    xr = xr - xr.mean()
    win = np.hanning(xr.size)
    spec = np.abs(np.fft.rfft(xr * win)) * 2.0 / win.sum()
    orders = np.fft.rfftfreq(xr.size, d=1.0 / samples_per_rev)
    return orders, spec


def order_amplitude(angle: np.ndarray, x: np.ndarray, order: float = 1.0, width: float = 0.05, **kw) -> float:
    """Largest amplitude of ``x`` within ``order +- width`` (see :func:`order_spectrum`); nan if too short."""
    o, a = order_spectrum(angle, x, **kw)
    band = np.abs(o - order) <= width
    return float(a[band].max()) if band.any() else float("nan")
