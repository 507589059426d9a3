"""Uniform time grids for logged signals: rate estimation, gaps, resampling, rates.

A :class:`~pipeline.run.Run` is uniformly sampled; foreign logs often are not
(messages stamped by a non-real-time process, topics at different rates, dropped
samples). This module puts them on one grid:

* the rate estimate is 1 / (mean of the steps shorter than 1.8 median steps):
  robust to gaps, unbiased under jitter; snapped to the nearest integer Hz when
  within the estimate's uncertainty of it;
* continuous signals are linearly interpolated (``numpy.interp``); wrapped rotor
  angles (``angle0``, ``angle1``, in [0, 2 pi)) are unwrapped, interpolated and
  wrapped again; the discrete ``detected`` flag is held (previous value);
* a gap is a step longer than ``gap_factor`` (default 5) times the median step;
  gaps are interpolated across and reported.

Angular rates missing from a log are derived by :func:`derive_rate`
(Savitzky-Golay differentiator).

Times are seconds, arrays are 1-D of shape (T,) unless stated.
"""

from __future__ import annotations

import math
from collections.abc import Mapping as TMapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..signals import HELD_SIGNALS, WRAPPED_SIGNALS

__all__ = [
    "GAP_FACTOR",
    "MAX_GRID_GROWTH",
    "RATE_WINDOW_S",
    "Gap",
    "estimate_rate",
    "is_uniform",
    "find_gaps",
    "interpolate",
    "uniform_grid",
    "merge_streams",
    "derive_rate",
    "rate_window",
]

#: A step longer than this many median steps is a gap.
GAP_FACTOR = 5.0
#: A resampled grid may hold at most this many times the samples of the longest stream.
MAX_GRID_GROWTH = 20
#: Length of the Savitzky-Golay differentiator window [s].
RATE_WINDOW_S = 0.04


@dataclass(frozen=True)
class Gap:
    """A missing stretch in a signal's time stamps: starts at ``start`` [s], lasts ``length`` [s]."""

    start: float
    length: float
    stream: str = ""

    def __str__(self) -> str:
        where = f" in {self.stream}" if self.stream else ""
        return f"gap of {self.length:.4g} s{where} at t = {self.start:.4g} s"


def estimate_rate(t: np.ndarray) -> float:
    """Sample rate [Hz] from time stamps ``t`` [s], snapped to an integer when the stamps allow.

    The step is the mean of the steps shorter than 1.8 median steps: robust to gaps
    and lost samples like the median, but unbiased under timing jitter (the
    jittered steps telescope). The rate is rounded to an integer when it lies
    within 0.02 % plus the jitter's uncertainty (step range / step / count) of one.

    Raises
    ------
    InputError
        Fewer than two distinct time stamps.
    """
    t = np.asarray(t, dtype=np.float64)
    dt = np.diff(t)
    dt = dt[dt > 0]
    if dt.size == 0:
        raise InputError("cannot estimate a sample rate: fewer than two distinct time stamps")
    med = float(np.median(dt))
    regular = dt[dt < 1.8 * med]  # drop gaps and lost samples; jitter telescopes out of the mean
    step = float(regular.mean())
    rate = 1.0 / step
    # snap to an integer rate only within what the jitter leaves uncertain (+ 0.02 %)
    tol = 2e-4 + float(np.ptp(regular)) / step / regular.size
    near = round(rate)
    if near >= 1 and abs(rate - near) <= tol * near:
        return float(near)
    return float(f"{rate:.6g}")


def is_uniform(t: np.ndarray, rtol: float = 0.01) -> bool:
    """True if every step of ``t`` is within ``rtol`` of the median step (and all steps > 0)."""
    dt = np.diff(np.asarray(t, dtype=np.float64))
    if dt.size == 0:
        return True
    med = float(np.median(dt))
    return bool(med > 0 and np.all(np.abs(dt - med) <= rtol * med))


def find_gaps(t: np.ndarray, factor: float = GAP_FACTOR, stream: str = "") -> list[Gap]:
    """Steps of ``t`` longer than ``factor`` times the median step."""
    t = np.asarray(t, dtype=np.float64)
    dt = np.diff(t)
    if dt.size == 0:
        return []
    med = float(np.median(dt[dt > 0])) if np.any(dt > 0) else 0.0
    if med <= 0:
        return []
    idx = np.flatnonzero(dt > factor * med)
    return [Gap(float(t[i]), float(dt[i]), stream) for i in idx]


def interpolate(t: np.ndarray, x: np.ndarray, grid: np.ndarray, name: str = "") -> np.ndarray:
    """Values of signal ``name`` sampled at ``t`` [s], on ``grid`` [s].

    Linear for continuous signals, unwrap-interpolate-wrap for wrapped rotor angles,
    previous value for ``detected``. ``t`` must be increasing.
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.size == grid.size and np.array_equal(t, grid):
        return x.copy()
    if name in HELD_SIGNALS:
        i = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, t.size - 1)
        return x[i]
    if name in WRAPPED_SIGNALS:
        return np.mod(np.interp(grid, t, np.unwrap(x)), 2.0 * math.pi)
    return np.interp(grid, t, x)


def uniform_grid(start: float, stop: float, rate: float) -> np.ndarray:
    """Times ``start, start + 1/rate, ...`` up to ``stop`` (inclusive within 1e-9 of a step) [s]."""
    n = int(math.floor((stop - start) * rate + 1e-6)) + 1
    return start + np.arange(max(n, 0), dtype=np.float64) / rate


@dataclass
class MergeResult:
    """Result of :func:`merge_streams`.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Uniform grid [s].
    signals : dict of str -> ndarray, shape (T,)
    rate : float
        [Hz]
    info : dict
        JSON-friendly notes for ``RunMeta.extra["resample"]``.
    warnings : list of str
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    rate: float
    info: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def merge_streams(
    streams: TMapping[str, tuple[np.ndarray, dict[str, np.ndarray]]],
    rate: float | None = None,
    gap_factor: float = GAP_FACTOR,
    max_listed_gaps: int = 5,
) -> MergeResult:
    """Put signals from several streams (topics) on one uniform grid.

    Parameters
    ----------
    streams : mapping of str -> (t, {signal: values})
        Per stream: increasing time stamps [s], shape (T_i,), and its signals, each
        shape (T_i,).
    rate : float, optional
        Grid rate [Hz]; default: the highest of the streams' estimated rates (so no
        stream is decimated).
    gap_factor : float
        Steps longer than this many median steps are reported as gaps.

    Returns
    -------
    MergeResult
        The grid spans the time all streams cover (latest start to earliest end);
        when every stream already shares one uniform time base, values are copied
        unchanged (``info["method"] == "none"``).
    """
    if not streams:
        raise InputError("no streams to merge")
    rates, gaps = {}, []
    for name, (t, _) in streams.items():
        if len(t) < 2:
            raise InputError(f"{name}: fewer than two samples")
        rates[name] = estimate_rate(t)
        gaps += find_gaps(t, gap_factor, name)
    times = [np.asarray(t, dtype=np.float64) for t, _ in streams.values()]
    shared = all(t.size == times[0].size and np.array_equal(t, times[0]) for t in times[1:])
    warnings: list[str] = []
    if shared and is_uniform(times[0]) and (rate is None or abs(rate - rates[next(iter(rates))]) < 1e-9 * rate):
        grid = times[0]
        out = {k: np.asarray(v, dtype=np.float64) for _, sig in streams.values() for k, v in sig.items()}
        fs = float(rate or next(iter(rates.values())))
        method = "none"
    else:
        fs = float(rate or max(rates.values()))
        start = max(float(t[0]) for t in times)
        stop = min(float(t[-1]) for t in times)
        if stop <= start:
            raise InputError(
                "the streams do not overlap in time: "
                + ", ".join(f"{n} {float(t[0]):.3f}-{float(t[-1]):.3f} s" for n, t in zip(streams, times))
            )
        n_in = max(t.size for t in times)
        n_grid = (stop - start) * fs
        if not math.isfinite(n_grid) or n_grid > max(MAX_GRID_GROWTH * n_in, 1000):
            raise InputError(
                f"time stamps span {stop - start:.4g} s, which at {fs:g} Hz would be {n_grid:.3g} samples for "
                f"{n_in} logged ones: damaged time stamps, or the wrong time source?"
            )
        grid = uniform_grid(start, stop, fs)
        out = {
            k: interpolate(t, v, grid, k)
            for (t, sig) in zip(times, (s for _, s in streams.values()))
            for k, v in sig.items()
        }
        method = "linear"
        lost = max(float(t[-1]) - float(t[0]) for t in times) - (stop - start)
        if lost > 2.0 / fs:
            warnings.append(
                f"streams cover different spans; kept the common {start:.3f}-{stop:.3f} s "
                f"({lost:.3g} s outside it dropped)"
            )
        nonuni = [n for n, t in zip(streams, times) if not is_uniform(t)]
        if nonuni:
            warnings.append(
                f"non-uniform sample times in {', '.join(nonuni)}: resampled to {fs:g} Hz by linear interpolation"
            )
        elif len(times) > 1:
            warnings.append(f"streams on different time bases: resampled to {fs:g} Hz by linear interpolation")
    for g in gaps[:max_listed_gaps]:
        warnings.append(f"{g} (> {gap_factor:g}x the median step; interpolated across)")
    if len(gaps) > max_listed_gaps:
        warnings.append(f"... and {len(gaps) - max_listed_gaps} more gaps")
    info = {
        "method": method,
        "rate_hz": fs,
        "original_rate_hz": rates,
        "gap_factor": gap_factor,
        "gaps": [{"stream": g.stream, "start_s": g.start, "length_s": g.length} for g in gaps[:100]],
        "n_gaps": len(gaps),
    }
    return MergeResult(grid, out, fs, info, warnings)


def derive_rate(t: np.ndarray, angle: np.ndarray, window_s: float = RATE_WINDOW_S) -> np.ndarray:
    """Angular rate [rad/s] of ``angle`` [rad] sampled uniformly at ``t`` [s].

    A Savitzky-Golay differentiator (``scipy.signal.savgol_filter``, polynomial
    order 2, ``deriv=1``) over a window of ``window_s`` (odd sample count, at least
    5): a local quadratic least-squares fit, i.e. a central difference through a
    low-pass. At 500 Hz the default 0.04 s (21 samples) passes the body dynamics
    (< 5 Hz) within 5 % of an ideal differentiator, has its -3 dB point near
    14 Hz, and turns pitch-encoder quantisation (2 pi/2880 rad) into about
    0.011 rad/s rms of rate noise. It attenuates rotor-frequency (1P, 10-20 Hz)
    content, so vibration features should use the angles or the IMU, not derived
    rates. The angle is unwrapped first, so a log wrapped to (-pi, pi] gives no
    spikes. Fewer than 5 samples: ``numpy.gradient``.
    """
    from scipy.signal import savgol_filter

    t = np.asarray(t, dtype=np.float64)
    x = np.unwrap(np.asarray(angle, dtype=np.float64))
    if t.size < 2:
        return np.zeros_like(x)
    dt = float(np.median(np.diff(t)))
    n = rate_window(x.size, 1.0 / dt if dt > 0 else 0.0, window_s)
    if n < 5:
        return np.gradient(x, t)
    return savgol_filter(x, n, 2, deriv=1, delta=dt, mode="interp")


def rate_window(n_samples: int, rate: float, window_s: float = RATE_WINDOW_S) -> int:
    """Odd sample count of :func:`derive_rate`'s window: ``window_s`` at ``rate`` [Hz], >= 5, <= the run."""
    n = max(5, int(round(window_s * rate)) | 1) if rate > 0 else 5
    if n_samples < n:
        n = n_samples if n_samples % 2 else n_samples - 1
    return n
