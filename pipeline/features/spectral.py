"""Spectral features of a run's attitude: the tracking error's spectral peak and the free pitch oscillation.

* :func:`peak_frequency` -- frequency of the largest Welch-PSD peak of a signal in
  :data:`SPECTRAL_BAND` (the closed-loop counterpart of the paper's Table 6 natural
  frequency);
* :func:`free_oscillation` -- natural frequency and damping of a free (open-loop)
  oscillation, by the damped-sinusoid fit the calibration uses (Table 6).

``docs/features.md`` gives the formulas and why.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import welch

__all__ = ["SPECTRAL_BAND", "MIN_MOTION", "peak_frequency", "free_oscillation"]

#: Band searched for the tracking error's spectral peak [Hz] (above drifts, below the rotors).
SPECTRAL_BAND = (0.05, 3.0)
#: An axis whose angle spans less than this [rad] (a few encoder counts) did not move: no spectral feature.
MIN_MOTION = 0.005


def peak_frequency(x: np.ndarray, fs: float, band=SPECTRAL_BAND) -> float:
    """Frequency [rad/s] of the largest Welch-PSD peak of ``x`` in ``band`` [Hz] (parabolic interpolation).

    Parameters
    ----------
    x : ndarray, shape (T,)
        Uniformly sampled signal (e.g. a tracking error [rad]).
    fs : float
        Sample rate [Hz].
    band : (float, float)
        Frequencies searched [Hz].

    Returns
    -------
    float
        [rad/s]; NaN for fewer than 64 samples, non-finite or constant ``x``, or a band
        of fewer than 3 bins.
    """
    x = np.asarray(x, float)
    if x.size < 64 or not np.isfinite(x).all() or np.ptp(x) == 0:
        return float("nan")
    nper = min(x.size, int(round(20.0 * fs)))  # 20 s segments: 0.05 Hz bins
    f, p = welch(x - x.mean(), fs=fs, nperseg=nper, detrend="linear")
    sel = np.flatnonzero((f >= band[0]) & (f <= band[1]))
    if sel.size < 3:
        return float("nan")
    k = sel[np.argmax(p[sel])]
    if 0 < k < f.size - 1 and p[k - 1] > 0 and p[k + 1] > 0 and p[k] > 0:
        a, b, c = np.log(p[k - 1]), np.log(p[k]), np.log(p[k + 1])
        den = a - 2 * b + c
        off = 0.5 * (a - c) / den if den != 0 else 0.0
        fk = f[k] + np.clip(off, -0.5, 0.5) * (f[1] - f[0])
    else:
        fk = f[k]
    return float(2 * np.pi * fk)


def free_oscillation(y: np.ndarray, fs: float) -> tuple[float, float]:
    """``(omega_n [rad/s], zeta)`` of a free oscillation by the damped-sinusoid fit used in calibration.

    ``aero2sim.identification.measured_natural_frequency`` on the angle ``y`` [rad]
    (shape (T,), sampled at ``fs`` [Hz]) resampled to 100 Hz (the fit needs no more
    for oscillations below 2 Hz); NaN if no oscillation stands out.
    """
    from aero2sim.identification import measured_natural_frequency

    m = measured_natural_frequency(y, 1.0 / fs, max_rate=100.0)
    return float(m["omega_n"]), float(m["zeta"])
