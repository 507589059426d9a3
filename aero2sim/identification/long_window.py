"""Helpers of the long-window stage: the body's slow dynamics refit over long windows of an open-loop log.

On open-loop logs (voltages piecewise constant, :data:`LONG_MAX_CHANGES`) the
short windows see too little of the slow oscillation and of its
amplitude-dependent friction; the long-window stage refits the body parameters
over windows of one oscillation period (:func:`oscillation_period`) at 100 Hz,
if the short-window model predicts that far ahead at all (:func:`window_fit`,
:data:`LONG_GATE`).
"""

from __future__ import annotations

import numpy as np

from ..params import HardwareParams
from .open_loop import measured_natural_frequency
from .prediction import fit_percent
from .segments import Segment, breakaway
from .window_sim import simulate_windows

__all__ = [
    "LONG_GATE",
    "LONG_MAX_CHANGES",
    "LONG_RATE_WINDOW",
    "voltage_change_fraction",
    "oscillation_period",
    "window_fit",
]

#: Minimum fit [%] of the short-window model ``long_horizon`` s ahead for the long-window stage to run
#: (below 0 the replay is worse than the mean: the logged voltages do not keep the model near the data).
LONG_GATE = 0.0
#: The long-window stage runs on open-loop experiments only: voltages piecewise constant, changing in at most
#: this fraction of the samples (there the average over ``long_dt`` is the voltage itself).
LONG_MAX_CHANGES = 0.02
#: Centred rate estimate at the starts of the long windows [s] (offline: no causality needed, no lag).
LONG_RATE_WINDOW = 0.3


def voltage_change_fraction(segments: list[Segment]) -> float:
    """Largest fraction of samples, over the segments, at which a voltage changes (by more than 1 mV).

    Near 0 for an open-loop experiment (piecewise-constant voltages), near 1 under feedback.
    """
    return max(
        float(np.mean(np.any(np.abs(np.diff(s.V, axis=0)) > 1e-3, axis=1))) if s.n > 1 else 0.0 for s in segments
    )


def oscillation_period(
    segments: list[Segment], exc: dict, lo: float = 3.0, hi: float = 20.0, default: float = 6.0
) -> float:
    """One period [s] of the dominant 0.05-2 Hz oscillation of the longest segment's moved angles.

    The long-window stage sees the oscillation's frequency and its amplitude-dependent friction
    over one whole period; clipped to ``[lo, hi]``; ``default`` if no oscillation stands out.
    """
    s = max(segments, key=lambda g: g.n)
    periods = []
    for j, ax in enumerate(("pitch", "yaw")):
        if not exc[ax] or s.n * s.dt < 2 * lo:
            continue
        y = s.q[breakaway(s, j) :, j]
        w = measured_natural_frequency(y, s.dt, fmin=0.05, fmax=2.0, max_rate=100.0)["omega_d"]
        if np.isfinite(w) and w > 0:
            periods.append(2 * np.pi / w)
    return float(np.clip(max(periods), lo, hi)) if periods else default


def window_fit(params: HardwareParams, segments: list[Segment], H: int, step: int, stride: int, burn_in: float) -> dict:
    """Fit [%] of the angles over windows of ``H`` samples (every ``stride``-th sample, windows every ``step``),
    pooled; windows before an axis breaks away from rest are left out, as in the fit.

    ``burn_in`` [s]: motor-only run before each window. Returns ``{"pitch": %, "yaw": %}``
    (None for an axis without windows).
    """
    ys, yh = {0: [], 1: []}, {0: [], 1: []}
    for s in segments:
        st = np.arange(0, s.n - H - 1, step)
        if st.size == 0:
            continue
        Qp, _, _ = simulate_windows([params], np.zeros(1), s, st, H, stride, 1, int(round(burn_in / s.dt)))
        idx = st[:, None] + stride * np.arange(1, H // stride + 1)[None, :]
        for j in range(2):
            use = st >= breakaway(s, j)
            ys[j].append(s.q[idx[use], j].ravel())
            yh[j].append(Qp[0, use, :, j].ravel())
    out = {}
    for j, ax in enumerate(("pitch", "yaw")):
        y = np.concatenate(ys[j]) if ys[j] else np.zeros(0)
        out[ax] = fit_percent(y, np.concatenate(yh[j])) if y.size else None
    return out
