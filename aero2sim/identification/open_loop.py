"""Open-loop characteristics of the pitch: the plant's equilibrium and natural frequency, and a measured one.

:func:`steady_pitch` and :func:`natural_frequency` are the model's (no friction,
linearised at the equilibrium); :func:`measured_natural_frequency` fits a damped
sinusoid to a logged (or simulated) angle and is the estimator the calibration's
open-loop check and the features' ``pitch_free_omega_n`` share.
"""

from __future__ import annotations

import numpy as np

from ..motor import thrust
from ..params import HardwareParams

__all__ = ["steady_pitch", "natural_frequency", "measured_natural_frequency"]


def steady_pitch(params: HardwareParams, V: np.ndarray, offset: float = 0.0) -> float:
    """Equilibrium pitch [rad, log frame] of the plant for constant voltages ``V`` (2,) (no friction)."""
    p = params
    om = p.steady_speed(np.asarray(V, float))
    g = thrust(om, p.thrust_coefficient, p.reverse_thrust)
    tau = p.Dt * (p.Kpp * g[0] + p.Kpy * g[1])
    s = np.clip(tau / p.Ksp, -1.0, 1.0)
    return float(np.clip(np.arcsin(s), -p.pitch_limit, p.pitch_limit) - offset)


def natural_frequency(params: HardwareParams, V: np.ndarray) -> float:
    """Undamped pitch natural frequency [rad/s] linearised at the equilibrium for voltages ``V``."""
    th = steady_pitch(params, V)
    return float(np.sqrt(max(params.Ksp * np.cos(th), 0.0) / params.Jp))


def measured_natural_frequency(
    y: np.ndarray, dt: float, fmin: float = 0.1, fmax: float = 2.0, max_rate: float | None = None
) -> dict:
    """Dominant frequency and damping of an oscillation ``y`` (T,) by a damped-sinusoid fit.

    Searches ``fmin..fmax`` Hz (default 0.1-2 Hz = 0.63-12.6 rad/s: above slow
    drifts, below rotor and structural lines). Starts from the periodogram peak; fits
    ``c + a e^{-s t} cos(w t + phi) + d t``. Returns ``{"omega_d", "omega_n", "zeta", "amplitude"}``
    ([rad/s]; NaN if no oscillation stands out). ``max_rate`` [Hz]: fit every k-th sample only,
    ``k = round(1 / (dt max_rate))`` (a 2 Hz oscillation needs no more than 100 Hz; the fit is faster).
    """
    from scipy.optimize import curve_fit

    y = np.asarray(y, float)
    if max_rate is not None:
        k = max(1, int(round(1.0 / (dt * max_rate))))
        y, dt = y[::k], dt * k
    n = y.size
    t = np.arange(n) * dt
    x = y - y.mean()
    nfft = 1 << int(np.ceil(np.log2(max(n, 2) * 8)))
    X = np.abs(np.fft.rfft(x * np.hanning(n), nfft))
    f = np.fft.rfftfreq(nfft, dt)
    sel = (f >= fmin) & (f <= fmax)
    if not sel.any() or X[sel].max() <= 0:
        return {"omega_d": float("nan"), "omega_n": float("nan"), "zeta": float("nan"), "amplitude": 0.0}
    k = np.flatnonzero(sel)[np.argmax(X[sel])]
    w0 = 2 * np.pi * f[k]
    amp0 = 2 * X[k] / np.hanning(n).sum()

    def model(tt, c, a, s, w, ph, d):
        return c + a * np.exp(-s * tt) * np.cos(w * tt + ph) + d * tt

    best = None
    for ph0 in (0.0, np.pi / 2, np.pi, 3 * np.pi / 2):
        try:
            popt, _ = curve_fit(model, t, y, p0=[y.mean(), amp0, 0.05, w0, ph0, 0.0], maxfev=4000)
        except (RuntimeError, ValueError):
            continue
        err = np.sum((model(t, *popt) - y) ** 2)
        if best is None or err < best[0]:
            best = (err, popt)
    if best is None:
        return {"omega_d": float(w0), "omega_n": float(w0), "zeta": float("nan"), "amplitude": float(amp0)}
    _, (c, a, s, w, ph, d) = best
    w = abs(w)
    wn = float(np.hypot(w, s))
    return {
        "omega_d": float(w),
        "omega_n": wn,
        "zeta": float(s / wn) if wn > 0 else float("nan"),
        "amplitude": float(abs(a)),
    }
