"""Logged data in the plant's conventions: :class:`Segment`, and the rates and markers derived from it.

A :class:`Segment` is a contiguous stretch of one log, time-major arrays ``(T, 2)``
with columns (pitch, yaw) or (motor0, motor1), radians, volts, rad/s, the pitch
sign-corrected so that positive ``voltage0`` raises it. Rates come from the
angles: :func:`causal_rates` (Savitzky-Golay end-point derivative, no look-ahead)
over a window picked per log by :func:`select_rate_window`, or centred
:func:`derivatives_sg` where causality does not matter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..params import HardwareParams
from ._savgol import savgol_filter

__all__ = [
    "PITCH_COUNT",
    "Segment",
    "derivatives_sg",
    "causal_rates",
    "RATE_WINDOWS",
    "select_rate_window",
    "onset_voltage",
    "breakaway",
    "guess_onset",
]

#: One pitch encoder count [rad] (2 pi / 2880).
PITCH_COUNT = float(HardwareParams().encoder_resolution[0])


@dataclass
class Segment:
    """A contiguous stretch of one log in the plant's conventions (time-major arrays).

    Attributes
    ----------
    q : ndarray (T, 2)
        Pitch and yaw [rad], sign-corrected (positive ``voltage0`` raises the
        pitch), before the log's pitch offset.
    w : ndarray (T, 2)
        Their rates [rad/s] (derived from ``q``, see :func:`derivatives_sg`).
    V : ndarray (T, 2)
        Applied voltages [V] (held over each sample period).
    dt : float
        Sample period [s].
    log : str
        Name of the source log (key of its pitch offset).
    speed : ndarray (T, 2) or None
        Rotor speeds [rad/s]; columns of unusable channels NaN.
    current : ndarray (T, 2) or None
        Motor currents [A]; columns of unusable channels NaN.
    t0 : float
        Time of the first sample in the source log [s].
    speed_hint : ndarray (T, 2) or None
        Rotor speed estimated from the whole log's voltages (used to start
        windows when the speed is not logged); see
        :func:`~aero2sim.identification.estimate_speed`.
    V_hist, q_hist : ndarray (T0, 2)
        Voltages and angles of the log before this segment (carried by
        :meth:`slice`): the rotor-speed burn-in uses the voltages, the Dahl
        friction state at a start time is run along the measured angles
        (:func:`aero2sim.friction.dahl_states`).
    """

    q: np.ndarray
    w: np.ndarray
    V: np.ndarray
    dt: float
    log: str = "log"
    speed: np.ndarray | None = None
    current: np.ndarray | None = None
    t0: float = 0.0
    speed_hint: np.ndarray | None = None
    V_hist: np.ndarray | None = None  # voltages of the log before this segment (T0, 2)
    q_hist: np.ndarray | None = None  # angles of the log before this segment (T0, 2)

    def __post_init__(self):
        for name in ("q", "w", "V"):
            a = np.asarray(getattr(self, name), float)
            if a.ndim != 2 or a.shape[1] != 2:
                raise ParameterError(f"Segment.{name} must have shape (T, 2); got {a.shape}")
            if not np.isfinite(a).all():
                raise ParameterError(f"Segment.{name} holds NaN or inf")
            setattr(self, name, a)
        if not (self.q.shape == self.w.shape == self.V.shape):
            raise ParameterError(
                f"Segment arrays differ in shape: q {self.q.shape}, w {self.w.shape}, V {self.V.shape}"
            )
        for name in ("speed", "current", "speed_hint"):
            a = getattr(self, name)
            if a is not None:
                a = np.asarray(a, float)
                if a.shape != self.q.shape:
                    raise ParameterError(f"Segment.{name} must have shape {self.q.shape}; got {a.shape}")
                setattr(self, name, a)
        if self.V_hist is None:
            self.V_hist = np.zeros((0, 2))
        if self.q_hist is None:
            self.q_hist = np.zeros((0, 2))
        if not self.dt > 0:
            raise ParameterError(f"Segment.dt must be > 0; got {self.dt}")

    @property
    def n(self) -> int:
        """Number of samples ``T``."""
        return self.q.shape[0]

    @property
    def t(self) -> np.ndarray:
        """Sample times (T,) [s, log time]."""
        return self.t0 + np.arange(self.n) * self.dt

    def has_speed(self, m: int) -> bool:
        """Motor ``m``'s rotor speed is logged (finite throughout)."""
        return self.speed is not None and bool(np.isfinite(self.speed[:, m]).all())

    def has_current(self, m: int) -> bool:
        """Motor ``m``'s current is logged (finite throughout)."""
        return self.current is not None and bool(np.isfinite(self.current[:, m]).all())

    def slice(self, a: int, b: int) -> Segment:
        """Samples ``a:b`` as a new segment (voltage history carried along)."""
        cut = lambda x: None if x is None else x[a:b]  # noqa: E731
        hist = np.concatenate([self.V_hist, self.V[:a]]) if a > 0 else self.V_hist
        qh = np.concatenate([self.q_hist, self.q[:a]]) if a > 0 else self.q_hist
        return Segment(
            self.q[a:b],
            self.w[a:b],
            self.V[a:b],
            self.dt,
            self.log,
            cut(self.speed),
            cut(self.current),
            self.t0 + a * self.dt,
            cut(self.speed_hint),
            hist,
            qh,
        )

    def decimated(
        self, f: int, onset: float | None = None, offset: float = 0.0, rate_window: float | None = None
    ) -> Segment:
        """Every ``f``-th sample, voltages averaged over each block of ``f`` (their impulse kept).

        ``onset`` [s]: a fitted switch-on applied to the voltages first; ``offset``
        [rad]: added to the pitch (so the result needs none); ``rate_window`` [s]:
        rates re-derived from the angles by a centred Savitzky-Golay derivative
        over that window (for fits whose window starts need no causality). The
        angle history (for the Dahl state) is kept at the full rate.
        """
        V = self.V if onset is None else onset_voltage(self.V, np.array([float(onset)]), self)[0]
        if f <= 1 and onset is None and offset == 0.0:
            return self
        T = (self.n // f) * f
        pick = lambda x: None if x is None else x[:T:f]  # noqa: E731
        mean = lambda x: x[: (x.shape[0] // f) * f].reshape(-1, f, 2).mean(1) if x.size else x  # noqa: E731
        # sample k of the result holds from t_k to t_k + f dt: its voltage is the mean over that block
        q = self.q[:T:f] + np.array([offset, 0.0])
        qh = self.q_hist + np.array([offset, 0.0]) if self.q_hist.size else self.q_hist
        w = self.w if rate_window is None else derivatives_sg(self.q, self.dt, rate_window, 2, 1)
        out = Segment(
            q,
            w[:T:f],
            mean(V[:T]),
            self.dt * f,
            self.log,
            pick(self.speed),
            pick(self.current),
            self.t0,
            pick(self.speed_hint),
            mean(self.V_hist),
            qh,
        )
        return out

    def path(self, j: int) -> np.ndarray:
        """Angle ``j`` over the history and the segment (history first)."""
        return np.concatenate([self.q_hist[:, j], self.q[:, j]]) if self.q_hist.size else self.q[:, j]


def derivatives_sg(x: np.ndarray, dt: float, window: float = 0.1, order: int = 3, deriv: int = 1) -> np.ndarray:
    """Savitzky-Golay derivative of ``x`` (T, ...) along time, window ``window`` seconds."""
    n = x.shape[0]
    wl = int(round(window / dt)) | 1
    wl = max(order + 2 | 1, min(wl, (n - 1) | 1 if n % 2 == 0 else n))
    if wl > n:
        return np.zeros_like(x)
    return savgol_filter(x, wl, order, deriv=deriv, delta=dt)


def causal_rates(q: np.ndarray, dt: float, window: float, order: int = 2) -> np.ndarray:
    """Rate at each sample from the samples up to it only: Savitzky-Golay end-point derivative.

    A polynomial of ``order`` is fitted to the last ``window`` seconds and
    differentiated at its last point, so the rate at ``t`` uses no data after
    ``t`` (the "measured state" of a k-step prediction must not peek ahead).
    The first samples use the first value as the past (a log starting at rest).
    """
    from scipy.signal import lfilter, savgol_coeffs

    q = np.asarray(q, float)
    wl = max(order + 2, int(round(window / dt)) + 1)
    c = savgol_coeffs(wl, order, deriv=1, delta=dt, pos=wl - 1, use="dot")
    pad = np.repeat(q[:1], wl - 1, axis=0)
    x = np.concatenate([pad, q], 0)
    r = lfilter(c[::-1], [1.0], x, axis=0)
    return r[wl - 1 :]


#: Candidate windows of :func:`select_rate_window` [s].
RATE_WINDOWS = (0.02, 0.04, 0.08, 0.16, 0.32, 0.64, 1.0)


def select_rate_window(q: np.ndarray, dt: float, lead: float = 0.1, windows=RATE_WINDOWS) -> float:
    """Window of :func:`causal_rates` that best predicts ``q`` ``lead`` seconds ahead by ``q + rate * lead``.

    Short windows pass encoder quantisation and noise, long ones lag fast
    motion; this picks the trade-off from the log itself.
    """
    q = np.asarray(q, float)
    m = max(1, int(round(lead / dt)))
    if q.shape[0] <= m + 2:
        return float(windows[0])
    best, err_best = windows[0], np.inf
    for w in windows:
        r = causal_rates(q, dt, w)
        e = q[m:] - q[:-m] - r[:-m] * (m * dt)
        err = float(np.mean(e * e))
        if err < err_best:
            best, err_best = w, err
    return float(best)


def onset_voltage(V: np.ndarray, onset: np.ndarray, seg: Segment) -> np.ndarray:
    """Voltages (C, T, 2) switched on at ``onset`` (C,) [s, log time] per candidate (linear within a sample).

    ``V`` (T, 2) [V] are the segment's voltages; before the switch-on they are 0.
    """
    t = seg.t
    ramp = np.clip((t[None, :] - onset[:, None]) / seg.dt, 0.0, 1.0)  # (C, T)
    return V[None] * ramp[..., None]


def breakaway(seg: Segment, j: int, settle: float = 1.0) -> int:
    """First sample index after which axis ``j`` is free: 0 unless the segment starts at rest.

    At rest means: the angle stays within 2 encoder counts for the first 0.1 s.
    The breakaway is where the angle first leaves that band; ``settle`` seconds
    are added.
    """
    q = seg.q[:, j]
    band = 2 * PITCH_COUNT
    n0 = min(seg.n, max(2, int(round(0.1 / seg.dt))))
    if np.ptp(q[:n0]) > band:
        return 0
    moved = np.abs(q - q[0]) > band
    if not moved.any():
        return 0
    return int(np.argmax(moved) + round(settle / seg.dt))


def guess_onset(segments: list[Segment], name: str) -> float:
    """Switch-on time guess [s, log time] of the constant-voltage log ``name`` (its first segment).

    Where motor 0's speed is logged: 0.02 s before it first exceeds 5 % of its
    maximum; else 0.3 s before the pitch first moves by more than 3 encoder
    counts (not before the segment's start). The start value of the fitted
    switch-on time, and the switch-on used to score such a log.
    """
    segs = [s for s in segments if s.log == name]
    s = segs[0]
    if s.has_speed(0) and np.ptp(s.speed[:, 0]) > 5:
        k = int(np.argmax(np.abs(s.speed[:, 0]) > 0.05 * np.abs(s.speed[:, 0]).max()))
        return float(s.t[k] - 0.02)
    moved = np.abs(s.q[:, 0] - s.q[0, 0]) > 3 * PITCH_COUNT
    k = int(np.argmax(moved)) if moved.any() else 0
    return float(max(s.t[0], s.t[k] - 0.3))
