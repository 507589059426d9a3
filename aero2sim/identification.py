"""Identification of the hardware plant's physical parameters from logged data.

Arrays in, result objects out (no files, no pandas): :mod:`pipeline.calibrate`
turns logs into :class:`Segment` objects and back. Method (``docs/calibration.md``):

1. **Equation error** (:func:`equation_error`): linear least squares on the
   dynamics, sample by sample -- the motor equations ``V = Rm i + km W`` and
   ``Jr W' = km i - c W|W|`` where speed (and current) are logged, then the pitch
   and yaw accelerations (second derivative of the angle by a Savitzky-Golay
   filter) regressed on thrust ``~ W|W|``, rates, ``sat(rate)`` and ``sin(pitch)``.
   Fast, biased by noise; it gives the starting point.
2. **Simulation error** (:func:`calibrate`): many windows of the log (``horizon``
   long, by default 1 s) are simulated at once with
   :class:`~aero2sim.plant.HardwarePlant` -- one plant run per (candidate
   parameter set, window) -- from the measured state at the window start with the
   logged voltages, and ``scipy.optimize.least_squares`` (trust-region
   reflective, bounds) minimises the normalised angle (and speed) errors. The
   Jacobian is computed by forward differences with every perturbed parameter
   set simulated in the same batch.
3. **Uncertainty**: standard errors from the Jacobian with a cluster-robust
   (sandwich) covariance, windows grouped in blocks, so serially correlated
   residuals do not shrink them; optionally a block bootstrap.
4. **Identifiability**: parameters the data cannot excite (yaw never moved,
   motor 1 never driven, no speed sensor for ``km``/``Rm`` ...) are not fitted and
   keep the prior, with the reason; fitted ones whose relative standard error
   exceeds ``max_rel_se`` are reverted to the prior and the rest refitted.

Conventions: angles in the plant frame (``pitch`` positive nose-up for positive
``voltage0``), radians, volts, rad/s; arrays time-major ``(T, 2)`` with columns
(pitch, yaw) or (motor0, motor1). Measurement model per log: ``q_plant = q + offset``
with a fitted pitch offset (encoder zero versus the pitch at which the centre of
mass hangs below the pivot; the plant has no centre-of-mass angle parameter).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares, lsq_linear
from scipy.signal import savgol_filter

from .errors import ParameterError
from .friction import coulomb, dahl_states
from .linear import table1_matrices
from .motor import thrust
from .params import PUBLISHED_A, PUBLISHED_B, HardwareParams
from .plant import HardwarePlant, PaperPlant

__all__ = [
    "FITTABLE",
    "ParamSpec",
    "PARAM_SPECS",
    "Segment",
    "CalibrationResult",
    "fit_percent",
    "derivatives_sg",
    "window_dahl_states",
    "equation_error",
    "calibrate",
    "HardwareModel",
    "LinearModel",
    "model_by_name",
    "estimate_speed",
    "kstep_predictions",
    "score",
    "Score",
    "steady_pitch",
    "natural_frequency",
    "measured_natural_frequency",
    "causal_rates",
    "select_rate_window",
    "excitation",
]

log = logging.getLogger("aero2sim")

#: one pitch encoder count [rad]
_PITCH_COUNT = float(HardwareParams().encoder_resolution[0])


# --------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ParamSpec:
    """How one parameter is searched.

    ``transform="log"``: the search variable is ``log(p / prior)`` (p > 0), bounds
    ``[lo, hi]`` are factors of the prior. ``"lin"``: the variable is
    ``(p - prior) / scale``, bounds absolute values of ``p``. ``"logabs"``: the
    variable is ``log(p / scale)``, bounds absolute values of ``p`` (> 0); for a
    parameter whose prior may be 0 = "off" (the Dahl pre-sliding stiffness), a
    prior below ``lo`` starts the search at ``lo``.
    """

    transform: str
    lo: float
    hi: float
    scale: float = 1.0
    needs: tuple[str, ...] = ()  # excitation needed: "pitch", "yaw", "m0", "m1", "speed", "current"


PARAM_SPECS: dict[str, ParamSpec] = {
    "Kpp": ParamSpec("log", 0.02, 50.0, needs=("pitch", "m0")),
    "Kyy": ParamSpec("log", 0.02, 50.0, needs=("yaw", "m1")),
    "Kpy": ParamSpec("lin", -0.05, 0.05, 1e-3, needs=("pitch", "m1")),
    "Kyp": ParamSpec("lin", -0.05, 0.05, 1e-3, needs=("yaw", "m0")),
    "Ksp": ParamSpec("log", 0.02, 50.0, needs=("pitch",)),
    "Dp": ParamSpec("log", 0.01, 100.0, needs=("pitch",)),
    "Dy": ParamSpec("log", 0.01, 100.0, needs=("yaw",)),
    "coulomb_pitch": ParamSpec("lin", 0.0, 0.05, 1e-3, needs=("pitch",)),
    "coulomb_yaw": ParamSpec("lin", 0.0, 0.05, 1e-3, needs=("yaw",)),
    # Dahl pre-sliding stiffness [N m/rad]: prior 0 = off (smoothed Coulomb friction); searched on a
    # log scale in [1e-4, 0.2] (at 0.2 the pre-sliding zone C/sigma is below an encoder count: Coulomb)
    "presliding_pitch": ParamSpec("logabs", 1e-4, 0.2, 0.01, needs=("pitch",)),
    "presliding_yaw": ParamSpec("logabs", 1e-4, 0.2, 0.01, needs=("yaw",)),
    "km": ParamSpec("log", 0.2, 5.0, needs=("speed",)),
    "Rm": ParamSpec("log", 0.2, 5.0, needs=("current",)),
    "Jr": ParamSpec("log", 0.05, 50.0, needs=("motor",)),
    "motor_drag": ParamSpec("log", 0.05, 50.0, needs=("motor",)),
}
#: Parameters :func:`calibrate` may fit (all others keep the prior).
FITTABLE = tuple(PARAM_SPECS)
_BODY = ("Kpp", "Kyy", "Kpy", "Kyp", "Ksp", "Dp", "Dy", "coulomb_pitch", "coulomb_yaw", "presliding_pitch",
         "presliding_yaw")
#: Dahl pre-sliding stiffness and Coulomb friction of each axis (pitch, yaw)
_DAHL = (("presliding_pitch", "coulomb_pitch"), ("presliding_yaw", "coulomb_yaw"))
#: Search spec of the per-log pitch offset [rad].
OFFSET_SPEC = ParamSpec("lin", -1.2, 1.2, 0.1)
#: Search spec of the Dahl pre-sliding zone ``z_ss = C / sigma`` [rad]: while an axis' pre-sliding
#: stiffness is fitted, its Coulomb torque is searched as ``sigma * z_ss``. Up to 0.05 rad (3 degrees,
#: 23 encoder counts): a pre-sliding zone is a micro-slip range of the bearings and cables; a longer
#: one is not pre-sliding but a hysteretic spring (see docs/calibration.md).
ZSS_SPEC = ParamSpec("logabs", 1e-5, 0.05, 0.01)


def _to_x(spec: ParamSpec, value: float, prior: float) -> float:
    if spec.transform == "log":
        return float(np.log(value / prior))
    if spec.transform == "logabs":
        return float(np.log(max(value, spec.lo) / spec.scale))
    return float((value - prior) / spec.scale)


def _from_x(spec: ParamSpec, x: float, prior: float) -> float:
    if spec.transform == "log":
        return float(prior * np.exp(x))
    if spec.transform == "logabs":
        return float(spec.scale * np.exp(x))
    return float(prior + spec.scale * x)


def _bounds_x(spec: ParamSpec, prior: float) -> tuple[float, float]:
    if spec.transform == "log":
        return float(np.log(spec.lo)), float(np.log(spec.hi))
    if spec.transform == "logabs":
        return float(np.log(spec.lo / spec.scale)), float(np.log(spec.hi / spec.scale))
    return (spec.lo - prior) / spec.scale, (spec.hi - prior) / spec.scale


def _se_value(spec: ParamSpec, value: float, se_x: float) -> float:
    return float(abs(value) * se_x) if spec.transform in ("log", "logabs") else float(spec.scale * se_x)


def _rel_se(spec: ParamSpec, value: float, se: float) -> float:
    """Standard error relative to the value (log scales) or to max(|value|, search scale) (linear ones,
    which may sit at 0)."""
    den = abs(value) if spec.transform in ("log", "logabs") else max(abs(value), spec.scale)
    return float(se / max(den, 1e-300))


# --------------------------------------------------------------------------------------
# data
# --------------------------------------------------------------------------------------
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
        windows when the speed is not logged); see :func:`estimate_speed`.
    V_hist, q_hist : ndarray (T0, 2)
        Voltages and angles of the log before this segment (carried by
        :meth:`slice`): the rotor-speed burn-in uses the voltages, the Dahl
        friction state at a start time is run along the measured angles
        (:func:`dahl_states`).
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
            raise ParameterError(f"Segment arrays differ in shape: q {self.q.shape}, w {self.w.shape}, "
                                 f"V {self.V.shape}")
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
        return self.q.shape[0]

    @property
    def t(self) -> np.ndarray:
        return self.t0 + np.arange(self.n) * self.dt

    def has_speed(self, m: int) -> bool:
        return self.speed is not None and bool(np.isfinite(self.speed[:, m]).all())

    def has_current(self, m: int) -> bool:
        return self.current is not None and bool(np.isfinite(self.current[:, m]).all())

    def slice(self, a: int, b: int) -> "Segment":
        """Samples ``a:b`` as a new segment (voltage history carried along)."""
        cut = lambda x: None if x is None else x[a:b]  # noqa: E731
        hist = np.concatenate([self.V_hist, self.V[:a]]) if a > 0 else self.V_hist
        qh = np.concatenate([self.q_hist, self.q[:a]]) if a > 0 else self.q_hist
        return Segment(self.q[a:b], self.w[a:b], self.V[a:b], self.dt, self.log, cut(self.speed),
                       cut(self.current), self.t0 + a * self.dt, cut(self.speed_hint), hist, qh)

    def decimated(self, f: int, onset: float | None = None, offset: float = 0.0,
                  rate_window: float | None = None) -> "Segment":
        """Every ``f``-th sample, voltages averaged over each block of ``f`` (their impulse kept).

        ``onset`` [s]: a fitted switch-on applied to the voltages first; ``offset``
        [rad]: added to the pitch (so the result needs none); ``rate_window`` [s]:
        rates re-derived from the angles by a centred Savitzky-Golay derivative
        over that window (for fits whose window starts need no causality). The
        angle history (for the Dahl state) is kept at the full rate.
        """
        V = self.V if onset is None else _onset_voltage(self.V, np.array([float(onset)]), self)[0]
        if f <= 1 and onset is None and offset == 0.0:
            return self
        T = (self.n // f) * f
        pick = lambda x: None if x is None else x[:T:f]  # noqa: E731
        mean = lambda x: x[:(x.shape[0] // f) * f].reshape(-1, f, 2).mean(1) if x.size else x  # noqa: E731
        # sample k of the result holds from t_k to t_k + f dt: its voltage is the mean over that block
        q = self.q[:T:f] + np.array([offset, 0.0])
        qh = self.q_hist + np.array([offset, 0.0]) if self.q_hist.size else self.q_hist
        w = self.w if rate_window is None else derivatives_sg(self.q, self.dt, rate_window, 2, 1)
        out = Segment(q, w[:T:f], mean(V[:T]), self.dt * f, self.log, pick(self.speed), pick(self.current),
                      self.t0, pick(self.speed_hint), mean(self.V_hist), qh)
        return out

    def path(self, j: int) -> np.ndarray:
        """Angle ``j`` over the history and the segment (history first)."""
        return np.concatenate([self.q_hist[:, j], self.q[:, j]]) if self.q_hist.size else self.q[:, j]


def fit_percent(y, yhat) -> float:
    """Fit ``100 (1 - ||y - yhat|| / ||y - mean(y)||)`` [%] (NaN if ``y`` is constant)."""
    y = np.asarray(y, float)
    yhat = np.asarray(yhat, float)
    den = np.linalg.norm(y - y.mean())
    if den <= 1e-12 * max(1.0, float(np.abs(y).max(initial=0.0))):
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / den))


def derivatives_sg(x: np.ndarray, dt: float, window: float = 0.1, order: int = 3, deriv: int = 1) -> np.ndarray:
    """Savitzky-Golay derivative of ``x`` (T, ...) along time, window ``window`` seconds."""
    n = x.shape[0]
    wl = int(round(window / dt)) | 1
    wl = max(order + 2 | 1, min(wl, (n - 1) | 1 if n % 2 == 0 else n))
    if wl > n:
        return np.zeros_like(x)
    return savgol_filter(x, wl, order, deriv=deriv, delta=dt, axis=0)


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
    return r[wl - 1:]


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


# --------------------------------------------------------------------------------------
# excitation
# --------------------------------------------------------------------------------------
def excitation(segments: list[Segment], angle_min: float = 0.02, volt_min: float = 0.5) -> dict[str, bool]:
    """Which parts of the model the data excite.

    ``pitch``/``yaw``: the angle spans more than ``angle_min`` rad; ``m0``/``m1``:
    the motor's voltage exceeds ``volt_min`` V somewhere; ``speed``/``current``: a
    driven motor has that channel logged; ``motor``: some motor is driven.
    """
    out = {}
    for j, name in enumerate(("pitch", "yaw")):
        out[name] = any(np.ptp(s.q[:, j]) > angle_min for s in segments)
    for m in range(2):
        out[f"m{m}"] = any(np.abs(s.V[:, m]).max() > volt_min for s in segments)
    driven = [m for m in range(2) if out[f"m{m}"]]
    out["speed"] = any(s.has_speed(m) and np.ptp(s.speed[:, m]) > 5.0 for s in segments for m in driven)
    out["current"] = out["speed"] and any(s.has_current(m) and np.ptp(s.current[:, m]) > 0.02
                                          for s in segments for m in driven)
    out["motor"] = bool(driven)
    return out


_REASONS = {
    "pitch": "the pitch never moved in the calibration data",
    "yaw": "the yaw never moved in the calibration data (axis locked or not excited)",
    "m0": "motor 0 was never driven",
    "m1": "motor 1 was never driven (or its voltage was unreliable and replaced by 0)",
    "speed": "no usable rotor-speed channel (the speed scale is not observable from angles)",
    "current": "no usable motor-current channel (Rm is not observable without current)",
    "motor": "no motor was driven",
}


# --------------------------------------------------------------------------------------
# motor-speed estimate
# --------------------------------------------------------------------------------------
def _motor_step(plant: HardwarePlant, om: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Advance the rotor speeds only, as :meth:`HardwarePlant.step` does (explicit midpoint).

    The motors do not depend on the body state, so their speed can be run ahead
    of a window (``tests/test_identification.py`` checks this against the plant).
    """
    for _ in range(plant.n_sub):
        om = plant.motor.step(om, V, plant.h)[1]
    return om


def estimate_speed(params: HardwareParams, V: np.ndarray, dt: float, n_sub: int = 2,
                   om0: np.ndarray | None = None) -> np.ndarray:
    """Rotor speeds (T, 2) from the voltages (T, 2) by the motor model alone.

    Starts at ``om0`` (default: steady speed of the first voltage); the speed at
    sample ``k`` is the one reached under ``V[:k]``.
    """
    V = np.asarray(V, float)
    plant = HardwarePlant([params], dt=dt, n_sub=n_sub)
    om = params.steady_speed(V[0])[None, :] if om0 is None else np.asarray(om0, float).reshape(1, 2)
    out = np.empty_like(V)
    for k in range(V.shape[0]):
        out[k] = om[0]
        om = _motor_step(plant, om, V[k:k + 1])
    return out


# --------------------------------------------------------------------------------------
# Dahl friction state along a measured path
# --------------------------------------------------------------------------------------
# --------------------------------------------------------------------------------------
# batched window simulation
# --------------------------------------------------------------------------------------
def _window_sim(cands: list[HardwareParams], offsets: np.ndarray, seg: Segment, starts: np.ndarray, H: int,
                stride: int, n_sub: int, burn_in: int, onset: np.ndarray | None = None,
                dw0: np.ndarray | None = None, z0: np.ndarray | None = None):
    """Simulate ``len(cands) x len(starts)`` windows at once.

    ``z0`` (C, W, 2): Dahl friction state at each window start (default: run along
    the measured angles, :func:`dahl_states`). Returns predicted angles (plant
    frame minus offset) at ``starts + stride*k`` (k = 1..H//stride), shape
    (C, W, K, 2), and speeds (C, W, K, 2).
    """
    C, W = len(cands), len(starts)
    K = H // stride
    plist = [p for p in cands for _ in range(W)]
    plant = HardwarePlant(plist, dt=seg.dt, n_sub=n_sub)
    off = np.repeat(np.asarray(offsets, float), W)  # (C*W,)
    st = np.tile(starts, C)
    q0 = seg.q[st].copy()
    q0[:, 0] += off
    w0 = seg.w[st] if dw0 is None else seg.w[st] + np.asarray(dw0).reshape(C * W, 2)
    plant.set_state(np.concatenate([q0, w0], 1))
    Vfull = seg.V
    Vdrive = np.tile(Vfull[None], (C, 1, 1)) if onset is None else _onset_voltage(Vfull, onset, seg)
    # initial rotor speeds: measured where logged, else motor-only burn-in over the past voltages
    om = np.zeros((C * W, 2))
    need = [m for m in range(2) if not seg.has_speed(m)]
    if need:
        hist = np.concatenate([np.tile(seg.V_hist[None], (C, 1, 1)), Vdrive], 1) if seg.V_hist.size else Vdrive
        h0 = seg.V_hist.shape[0]
        ci = np.repeat(np.arange(C), W)
        b = int(burn_in)
        idx0 = h0 + st - b
        first = hist[ci, np.maximum(idx0, 0)]
        om_b = _steady_batch(plant, first)
        for k in range(b):
            idx = idx0 + k
            Vk = hist[ci, np.clip(idx, 0, None)]
            om_b = np.where((idx >= 0)[:, None], _motor_step(plant, om_b, Vk), om_b)
        om[:, need] = om_b[:, need]
    for m in range(2):
        if seg.has_speed(m):
            om[:, m] = seg.speed[st, m]
    plant.om = om
    if plant.dahl:
        if z0 is None:
            z0 = window_dahl_states(cands, seg, starts)
        plant.z = np.asarray(z0, float).reshape(C * W, 2).copy()
    ci = np.repeat(np.arange(C), W)
    gam = np.zeros((C * W, 2))
    Qp = np.empty((K, C * W, 2))
    Op = np.empty((K, C * W, 2))
    Ip = np.empty((K, C * W, 2))
    for k in range(H):
        plant.step(Vdrive[ci, st + k], gam)
        if (k + 1) % stride == 0:
            j = (k + 1) // stride - 1
            Qp[j] = plant.q
            Op[j] = plant.om
            Ip[j] = plant.motor.current(plant.om, Vdrive[ci, st + k + 1])
    Qp[..., 0] -= off
    Qp = Qp.transpose(1, 0, 2).reshape(C, W, K, 2)
    Op = Op.transpose(1, 0, 2).reshape(C, W, K, 2)
    Ip = Ip.transpose(1, 0, 2).reshape(C, W, K, 2)
    return Qp, Op, Ip


def window_dahl_states(cands: list[HardwareParams], seg: Segment, starts: np.ndarray, cache=None) -> np.ndarray:
    """Dahl state (C, W, 2) of every candidate at every window start, from the measured angles.

    Parameter sets sharing (sigma, C) of an axis share one pass along the path;
    ``cache`` (a dict) keeps passes between calls (key: segment, axis, sigma, C).
    """
    h0 = seg.q_hist.shape[0]
    at = np.asarray(starts, int) + h0
    out = np.zeros((len(cands), len(at), 2))
    for j, (sn, cn) in enumerate(_DAHL):
        keys = [(float(getattr(p, sn)), float(getattr(p, cn))) for p in cands]
        todo = sorted({k for k in keys if k[0] > 0})
        if not todo:
            continue
        got = {}
        miss = []
        for k in todo:
            ck = (id(seg), j, k, at.tobytes()) if cache is not None else None
            if ck is not None and ck in cache:
                got[k] = cache[ck]
            else:
                miss.append(k)
        if miss:
            Z = dahl_states(seg.path(j), [k[0] for k in miss], [k[1] for k in miss], at)
            for k, zrow in zip(miss, Z):
                got[k] = zrow
                if cache is not None:
                    cache[(id(seg), j, k, at.tobytes())] = zrow
        for c, k in enumerate(keys):
            if k[0] > 0:
                out[c, :, j] = got[k]
    return out


def _steady_batch(plant: HardwarePlant, V: np.ndarray) -> np.ndarray:
    """Steady rotor speeds for voltages (runs, 2), from the plant's per-run constants."""
    return plant.motor.steady_speed(V)


def _onset_voltage(V: np.ndarray, onset: np.ndarray, seg: Segment) -> np.ndarray:
    """Voltages (C, T, 2) switched on at ``onset`` [s, log time] per candidate (linear within a sample)."""
    t = seg.t
    ramp = np.clip((t[None, :] - onset[:, None]) / seg.dt, 0.0, 1.0)  # (C, T)
    return V[None] * ramp[..., None]


# --------------------------------------------------------------------------------------
# equation error
# --------------------------------------------------------------------------------------
def equation_error(segments: list[Segment], prior: HardwareParams, free: set[str], *, exc: dict,
                   accel_window: float = 0.1) -> tuple[HardwareParams, dict]:
    """Linear least-squares fit of the dynamics, sample by sample (stage 1).

    Returns updated parameters (only those in ``free``; out-of-bound values are
    clipped to the search bounds) and a dict of diagnostics.
    """
    p = prior
    info: dict = {}
    # --- motors ---
    rows_w = []
    for s in segments:
        for m in range(2):
            if not (s.has_speed(m) and np.abs(s.V[:, m]).max() > 0.5):
                continue
            W = derivatives_sg(s.speed[:, m], s.dt, 0.05, 2, 0)
            dW = derivatives_sg(s.speed[:, m], s.dt, 0.05, 2, 1)
            cur = s.current[:, m] if s.has_current(m) else None
            rows_w.append((s.V[:, m], W, dW, cur))
    if rows_w and "km" in free | {"Jr", "motor_drag"}:
        V = np.concatenate([r[0] for r in rows_w])
        W = np.concatenate([r[1] for r in rows_w])
        dW = np.concatenate([r[2] for r in rows_w])
        have_i = all(r[3] is not None for r in rows_w)
        km, Rm = p.km, p.Rm
        if have_i:
            i = np.concatenate([r[3] for r in rows_w])
            ok = np.abs(i) < 0.95 * p.i_max
            if "Rm" in free and "km" in free:
                sol = np.linalg.lstsq(np.c_[i[ok], W[ok]], V[ok], rcond=None)[0]
                Rm, km = float(sol[0]), float(sol[1])
            elif "km" in free:
                km = float(np.linalg.lstsq(W[ok, None], V[ok] - p.Rm * i[ok], rcond=None)[0][0])
            a = lsq_linear(np.c_[i, -W * np.abs(W)], dW, bounds=([1e-9, 0.0], [np.inf, np.inf])).x
            Jr = km / a[0]
            c = a[1] * Jr
        else:
            a = lsq_linear(np.c_[V, -W, -W * np.abs(W)], dW, bounds=([1e-9, 0, 0], [np.inf] * 3)).x
            if "km" in free and a[1] > 0:
                km = float(a[1] / a[0])
            Jr = km / (a[0] * Rm)
            c = a[2] * Jr
        upd = {"km": km, "Rm": Rm, "Jr": Jr, "motor_drag": c}
        p = p.replace(**{k: _clip_param(k, v, prior) for k, v in upd.items() if k in free})
        info["motor"] = {k: float(getattr(p, k)) for k in upd}
    # --- body: per axis, acceleration on thrust, rate, sat(rate), sin(pitch) ---
    for j, axis in enumerate(("pitch", "yaw")):
        names = (("Kpp", "Kpy", "Dp", "coulomb_pitch", "Ksp") if j == 0 else ("Kyp", "Kyy", "Dy", "coulomb_yaw"))
        if not (set(names) & free) or not exc[axis]:
            continue
        X, y = [], []
        for s in segments:
            om = s.speed_hint
            if om is None:
                V = np.concatenate([s.V_hist, s.V]) if s.V_hist.size else s.V
                om = estimate_speed(p, V, s.dt)[s.V_hist.shape[0]:]
            if s.speed is not None:
                om = np.where(np.isfinite(s.speed), s.speed, om)
            q = derivatives_sg(s.q[:, j], s.dt, accel_window, 3, 0)
            w = derivatives_sg(s.q[:, j], s.dt, accel_window, 3, 1)
            a = derivatives_sg(s.q[:, j], s.dt, accel_window, 3, 2)
            keep = np.ones(s.n, bool)
            if j == 0:  # not at the stop
                keep &= np.abs(q) < 0.98 * p.pitch_limit
            g = thrust(om, p.thrust_coefficient)
            cols = [g[:, 0], g[:, 1], -w, -coulomb(w, 1.0)]
            if j == 0:
                cols.append(-np.sin(q))
            X.append(np.c_[tuple(cols)][keep])
            y.append(a[keep])
        X, y = np.concatenate(X), np.concatenate(y)
        J = p.Jp if j == 0 else p.Jy
        scale = np.abs(X).max(0) + 1e-12
        lo = [-np.inf, -np.inf, 0.0, 0.0] + ([0.0] if j == 0 else [])
        hi = [np.inf] * len(lo)
        coef = lsq_linear(X / scale, y, bounds=(lo, hi)).x / scale
        Dt = p.Dt
        vals = {names[0]: coef[0] * J / Dt, names[1]: coef[1] * J / Dt, names[2]: coef[2] * J,
                names[3]: coef[3] * J}
        if j == 0:
            vals["Ksp"] = coef[4] * J
        upd = {k: _clip_param(k, v, prior) for k, v in vals.items() if k in free}
        p = p.replace(**upd)
        info[axis] = {k: float(v) for k, v in vals.items()}
    return p, info


def _clip_param(name: str, value: float, prior: HardwareParams) -> float:
    spec = PARAM_SPECS[name]
    p0 = getattr(prior, name)
    if spec.transform == "log":
        if not np.isfinite(value) or value <= 0:
            return p0
        return float(np.clip(value, p0 * spec.lo, p0 * spec.hi))
    if spec.transform == "logabs":
        return float(np.clip(value, spec.lo, spec.hi)) if np.isfinite(value) else p0
    return float(np.clip(value, spec.lo, spec.hi)) if np.isfinite(value) else p0


# --------------------------------------------------------------------------------------
# result
# --------------------------------------------------------------------------------------
@dataclass
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    params : HardwareParams
        Calibrated parameters (fitted ones changed, all others the prior's).
    prior : HardwareParams
    fitted : dict name -> {"value", "stderr", "prior", "rel_stderr"}
    kept_prior : dict name -> reason
    offsets : dict log -> {"value", "stderr"}
        Pitch offset of each log [rad] (``q_plant = q + offset``).
    onsets : dict log -> float
        Fitted switch-on time of logs whose voltage was constant from the first sample.
    stage1 : dict
        Equation-error estimates (starting point).
    cost, n_windows, nfev, elapsed : diagnostics
    stages : list of dict
        The simulation-error stages run: horizon, sample period, windows, evaluations, fitted names
        (and, for the long-window stage, the training fit at its horizon before and after).
    bootstrap : dict or None
        Bootstrap standard errors (if requested).
    notes : list of str
    """

    params: HardwareParams
    prior: HardwareParams
    fitted: dict
    kept_prior: dict
    offsets: dict
    onsets: dict = field(default_factory=dict)
    stage1: dict = field(default_factory=dict)
    cost: float = float("nan")
    n_windows: int = 0
    nfev: int = 0
    elapsed: float = 0.0
    bootstrap: dict | None = None
    notes: list = field(default_factory=list)
    stages: list = field(default_factory=list)

    @property
    def stderr(self) -> dict[str, float]:
        return {k: v["stderr"] for k, v in self.fitted.items()}

    def offset(self, log_name: str) -> float:
        return float(self.offsets.get(log_name, {}).get("value", 0.0))


# --------------------------------------------------------------------------------------
# simulation-error calibration
# --------------------------------------------------------------------------------------
class _Problem:
    """Residuals of the multi-step (simulation-error) fit, batched over candidates.

    Search vector: physical parameters (``names``), pitch offsets (``logs``),
    switch-on times (``onset_logs``) and, if ``fit_rates``, the initial pitch and
    yaw rate of every window (as corrections to the differentiated measurement).
    The window rates only act on their own window, so their Jacobian columns come
    from two extra batch members (all windows' rates perturbed at once).
    """

    def __init__(self, segments, prior, names, logs, onset_logs, *, horizon, stride, n_sub, burn_in,
                 window_step, weights, use_speed, block=4.0, fit_rates=True):
        self._args = (segments, prior, names, logs, onset_logs)
        self._kw = dict(horizon=horizon, stride=stride, n_sub=n_sub, burn_in=burn_in, window_step=window_step,
                        weights=weights, use_speed=use_speed, block=block, fit_rates=fit_rates)
        self.segments, self.prior, self.names = segments, prior, list(names)
        self.logs, self.onset_logs = list(logs), list(onset_logs)
        self.H, self.stride, self.n_sub, self.burn_in = horizon, stride, n_sub, burn_in
        self.weights, self.use_speed = weights, use_speed
        self.window_step, self.block = window_step, block
        self.starts = []
        for s in segments:
            last = s.n - horizon - 1
            st = np.arange(0, last + 1, window_step) if last >= 0 else np.zeros(0, int)
            self.starts.append(st.astype(int))
        self.n_windows = int(sum(len(s) for s in self.starts))
        # windows starting before the breakaway of an axis at rest (+1 s) carry no angle residual:
        # static friction (stiction) holds the rig at first, which the plant's friction cannot do
        self.skip = [[_breakaway(s, j) for j in range(2)] for s in segments]
        # axes whose initial rate is a nuisance parameter (those fitted at all)
        self.rate_axes = [j for j in range(2) if fit_rates and any(w[j] > 0 for w in weights)]
        self.n_glob = len(self.names) + len(self.logs) + len(self.onset_logs)
        self.specs = [PARAM_SPECS[n] for n in self.names] + [OFFSET_SPEC] * len(self.logs) + \
            [ParamSpec("lin", -1e9, 1e9, 0.05)] * len(self.onset_logs) + \
            [ParamSpec("lin", -3.0, 3.0, 0.01)] * (self.n_windows * len(self.rate_axes))
        # Coulomb torque of an axis whose pre-sliding stiffness is fitted: searched as the zone C / sigma
        self.coupled = {self.names.index(cn): self.names.index(sn) for sn, cn in _DAHL
                        if sn in self.names and cn in self.names}
        for i in self.coupled:
            self.specs[i] = ZSS_SPEC
        self.base = [getattr(prior, n) for n in self.names] + [0.0] * (len(self.specs) - len(self.names))
        self._cache = {}
        self._zcache = {}
        self._wid = None
        self._last_jac = None

    @property
    def n(self):
        return len(self.specs)

    def thinned(self, max_windows: int) -> _Problem:
        """The same problem on at most about ``max_windows`` windows (spread over the data), for start searches.

        Its search vector has the same global part (``x[:n_glob]``); only the window rates differ.
        """
        f = int(np.ceil(self.n_windows / max(max_windows, 1)))
        if f <= 1:
            return self
        kw = dict(self._kw, window_step=self._kw["window_step"] * f)
        return _Problem(*self._args, **kw)

    def bounds(self):
        lo, hi = zip(*[_bounds_x(sp, b) for sp, b in zip(self.specs, self.base)]) if self.specs else ((), ())
        return np.array(lo, float), np.array(hi, float)

    def decode(self, x):
        k = len(self.names)
        vals = [_from_x(sp, xi, b) for sp, xi, b in zip(self.specs[:self.n_glob], x[:self.n_glob], self.base)]
        for i, si in self.coupled.items():  # C = sigma * z_ss
            vals[i] = vals[si] * vals[i]
        params = self.prior.replace(**dict(zip(self.names, vals[:k])))
        offsets = dict(zip(self.logs, vals[k:k + len(self.logs)]))
        onsets = dict(zip(self.onset_logs, vals[k + len(self.logs):]))
        return params, offsets, onsets

    def rates(self, x) -> np.ndarray:
        """Initial-rate corrections (n_windows, 2) [rad/s]."""
        out = np.zeros((self.n_windows, 2))
        if self.rate_axes:
            out[:, self.rate_axes] = 0.01 * np.asarray(x[self.n_glob:]).reshape(self.n_windows, -1)
        return out

    def encode(self, params, offsets=None, onsets=None, rates=None):
        offsets, onsets = offsets or {}, onsets or {}
        vals = [getattr(params, n) for n in self.names] + [offsets.get(g, 0.0) for g in self.logs] + \
            [onsets.get(g, 0.0) for g in self.onset_logs]
        for i, si in self.coupled.items():
            sig = max(vals[si], PARAM_SPECS[self.names[si]].lo)
            vals[i] = max(vals[i], 1e-12) / sig
        x = [_to_x(sp, v, b) for sp, v, b in zip(self.specs, vals, self.base)]
        r = np.zeros((self.n_windows, 2)) if rates is None else rates
        return np.concatenate([np.array(x, float), (r[:, self.rate_axes] / 0.01).ravel()])

    def values_se(self, x, cov) -> tuple[list, list]:
        """Physical values and standard errors of ``names`` at ``x`` from a covariance of the search variables."""
        params, _, _ = self.decode(x)
        vals, ses = [], []
        for i, n in enumerate(self.names):
            v = float(getattr(params, n))
            if i in self.coupled:  # log C = log sigma + log z_ss (+ const)
                si = self.coupled[i]
                var = cov[i, i] + cov[si, si] + 2 * cov[i, si]
                se = abs(v) * float(np.sqrt(max(var, 0.0)))
            else:
                se = _se_value(self.specs[i], v, float(np.sqrt(max(cov[i, i], 0.0))))
            vals.append(v)
            ses.append(se)
        return vals, ses

    def residuals_batch(self, X: np.ndarray, extra_rates=None) -> np.ndarray:
        """Residual vectors (C, m) for candidates ``X`` (C, n).

        ``extra_rates`` (C, 2): added to every window's initial rates of that candidate.
        """
        C = len(X)
        dec = [self.decode(x) for x in X]
        cands = [d[0] for d in dec]
        R0 = np.stack([self.rates(x) for x in X])  # (C, Wtot, 2)
        if extra_rates is not None:
            R0 = R0 + np.asarray(extra_rates)[:, None, :]
        out, wid = [], []
        self._shapes = []
        w0 = 0
        for si, (s, st) in enumerate(zip(self.segments, self.starts)):
            if st.size == 0:
                continue
            offs = np.array([d[1].get(s.log, 0.0) for d in dec])
            onset = np.array([d[2][s.log] for d in dec]) if s.log in self.onset_logs else None
            if len(self._zcache) > 4096:
                self._zcache = {}
            z0 = window_dahl_states(cands, s, st, self._zcache)
            Qp, Op, Ip = _window_sim(cands, offs, s, st, self.H, self.stride, self.n_sub, self.burn_in, onset,
                                     dw0=R0[:, w0:w0 + st.size], z0=z0)
            idx = st[:, None] + self.stride * np.arange(1, self.H // self.stride + 1)[None, :]  # (W, K)
            parts = []
            for j in range(2):
                wgt = self.weights[si][j]
                if wgt > 0:
                    wv = np.where(st < self.skip[si][j], 0.0, wgt)[None, :, None]
                    parts.append((Qp[..., j] - s.q[idx, j][None]) * wv)
            for m in range(2):
                if self.use_speed and s.has_speed(m) and self.weights[si][2 + m] > 0:
                    parts.append((Op[..., m] - s.speed[idx, m][None]) * self.weights[si][2 + m])
            for m in range(2):
                if self.use_speed and s.has_current(m) and self.weights[si][4 + m] > 0:
                    parts.append((Ip[..., m] - s.current[idx, m][None]) * self.weights[si][4 + m])
            r = np.stack(parts, -1)  # (C, W, K, S)
            out.append(r.reshape(C, -1))
            self._shapes.append(r.shape[1:])
            wid.append(np.repeat(np.arange(w0, w0 + st.size), r.shape[2] * r.shape[3]))
            w0 += st.size
        self._wid = np.concatenate(wid)
        return np.concatenate(out, 1)

    def fun(self, x):
        key = x.tobytes()
        if key not in self._cache:
            self._cache = {key: self.residuals_batch(x[None])[0]}
        return self._cache[key]

    def jac_at(self, x):
        """Jacobian at ``x`` (reused if it was the last one computed)."""
        if self._last_jac is not None and np.array_equal(self._last_jac[0], x):
            return self._last_jac[1]
        return self.jac(x)

    def jac(self, x, *args):
        lo, hi = self.bounds()
        X = [x]
        steps = []
        for i in range(self.n_glob):
            xi = x.copy()
            h = 1e-3 if x[i] + 1e-3 <= hi[i] else -1e-3
            xi[i] += h
            steps.append(h)
            X.append(xi)
        hr = 1e-3  # rad/s
        extra = np.zeros((len(X) + len(self.rate_axes), 2))
        for k, j in enumerate(self.rate_axes):
            X.append(x.copy())
            extra[len(X) - 1, j] = hr
        R = self.residuals_batch(np.array(X), extra)
        f0 = R[0]
        self._cache = {x.tobytes(): f0}
        J = np.zeros((f0.size, self.n))
        for i in range(self.n_glob):
            J[:, i] = (R[1 + i] - f0) / steps[i]
        wid = self._wid
        na = len(self.rate_axes)
        for k, j in enumerate(self.rate_axes):
            d = (R[1 + self.n_glob + k] - f0) / hr * 0.01  # per search unit (0.01 rad/s)
            cols = self.n_glob + wid * na + k
            J[np.arange(f0.size), cols] = d
        self._last_jac = (x.copy(), J)
        return J


def _breakaway(seg: Segment, j: int, settle: float = 1.0) -> int:
    """First sample index after which axis ``j`` is free: 0 unless the segment starts at rest.

    At rest means: the angle stays within 2 encoder counts for the first 0.1 s.
    The breakaway is where the angle first leaves that band; ``settle`` seconds
    are added.
    """
    q = seg.q[:, j]
    band = 2 * _PITCH_COUNT
    n0 = min(seg.n, max(2, int(round(0.1 / seg.dt))))
    if np.ptp(q[:n0]) > band:
        return 0
    moved = np.abs(q - q[0]) > band
    if not moved.any():
        return 0
    return int(np.argmax(moved) + round(settle / seg.dt))


def _cluster_cov(J: np.ndarray, r: np.ndarray, clusters: np.ndarray, dof: int) -> np.ndarray:
    """Cluster-robust (sandwich) covariance of least-squares estimates."""
    JtJ = J.T @ J
    Ainv = np.linalg.pinv(JtJ)
    meat = np.zeros_like(JtJ)
    ug = np.unique(clusters)
    for g in ug:
        m = clusters == g
        sg = J[m].T @ r[m]
        meat += np.outer(sg, sg)
    G = len(ug)
    corr = G / max(G - 1, 1) * (len(r) - 1) / max(len(r) - dof, 1)
    return corr * Ainv @ meat @ Ainv


def calibrate(
    segments: list[Segment],
    prior: HardwareParams | None = None,
    *,
    free=None,
    fit_offsets: bool = True,
    onset_logs=(),
    horizon: float = 1.0,
    window_step: float | None = None,
    stride: int = 10,
    n_sub: int = 1,
    burn_in: float = 1.0,
    block: float = 2.0,
    max_rel_se: float = 1.0,
    max_offset_se: float = 0.05,
    max_nfev: int = 40,
    n_boot: int = 0,
    seed: int = 0,
    use_speed: bool = True,
    fit_rates: bool = True,
    pitch_limit: float | None = None,
    long_horizon: float | str | None = "auto",
    long_dt: float = 0.01,
    tr_solver: str = "lsmr",
    loss: str = "soft_l1",
    f_scale: float = 0.1,
) -> CalibrationResult:
    """Fit the hardware plant to logged segments (equation error, then simulation error).

    Parameters
    ----------
    segments : list of Segment
        Training data (all from one rig configuration).
    prior : HardwareParams, optional
        Starting point and value of every parameter not fitted (default: the
        manual's and Table 1's values).
    free : iterable of str, optional
        Parameters to consider (default :data:`FITTABLE`); those the data do not
        excite are dropped with a reason in ``kept_prior``.
    fit_offsets : bool
        Fit a pitch offset per log (needs pitch excitation).
    onset_logs : iterable of str
        Logs whose voltage is constant from the first sample: their switch-on
        time is fitted.
    horizon : float
        Window length of the simulation-error fit [s].
    window_step : float, optional
        Spacing of window starts [s] (default ``horizon``: windows tile the data).
    stride : int
        Compare every ``stride``-th sample of a window.
    n_sub : int
        Plant substeps per sample in the fit (the plant's explicit midpoint rule
        at the 2 ms sample period is accurate enough: fits with 1 and 2 substeps
        agree within a tenth of a standard error on the synthetic PD case).
    burn_in : float
        Motor-only run before each window when the speed is not logged [s].
    block : float
        Length of the window blocks treated as independent for the standard errors [s].
    max_rel_se : float
        Fitted parameters with a larger relative standard error keep the prior.
    max_offset_se : float
        Pitch offsets with a larger standard error [rad] are fixed at 0 (checked first).
    max_nfev : int
        Iteration cap of ``least_squares``.
    n_boot : int
        Block-bootstrap replicates (0: none).
    seed : int
        Seed of the bootstrap.
    use_speed : bool
        Include logged rotor speeds in the simulation error.
    fit_rates : bool
        Estimate each window's initial pitch/yaw rate with the parameters
        (differentiated encoder angles are noisy; their errors would bias damping
        and friction).
    pitch_limit : float, optional
        Measured pitch stop (plant frame) to set; else the prior's.
    tr_solver : {"lsmr", "exact"}
        Trust-region subproblem solver of ``least_squares``.
    loss, f_scale
        Robust loss of ``least_squares`` on the normalised residuals (each signal
        divided by its standard deviation over the segment): windows the model
        cannot follow (e.g. stiction at a start from rest) are down-weighted
        instead of bending every parameter.

    Returns
    -------
    CalibrationResult
    """
    t_start = time.perf_counter()
    if not segments:
        raise ParameterError("calibrate needs at least one Segment")
    dts = {round(s.dt, 12) for s in segments}
    if len(dts) != 1:
        raise ParameterError(f"all segments must share one sample period; got {sorted(dts)}")
    dt = segments[0].dt
    prior = prior or HardwareParams()
    if pitch_limit is not None:
        prior = prior.replace(pitch_limit=float(pitch_limit))
    free = set(FITTABLE if free is None else free)
    unknown = free - set(FITTABLE)
    if unknown:
        raise ParameterError(f"cannot fit {sorted(unknown)}; fittable parameters: {', '.join(FITTABLE)}")
    exc = excitation(segments)
    kept = {}
    for name in sorted(set(FITTABLE)):
        if name not in free:
            kept[name] = "not requested"
            continue
        missing = [n for n in PARAM_SPECS[name].needs if not exc[n]]
        if missing:
            kept[name] = "; ".join(_REASONS[m] for m in missing)
    names = [n for n in FITTABLE if n in free and n not in kept]
    notes = []
    H = int(round(horizon / dt))
    if H < stride:
        raise ParameterError(f"horizon {horizon} s is shorter than {stride} samples")
    step = int(round((window_step if window_step is not None else horizon) / dt))
    # ---- stage 1 ----
    sim_prior = prior.replace(residual_imbalance=0.0)
    p1, info1 = equation_error(segments, sim_prior, set(names), exc=exc)
    # ---- weights: 1/scale of each signal (signals that never moved are left out) ----
    weights = _signal_weights(segments, exc)
    if not any(w[0] > 0 or w[1] > 0 for w in weights):
        notes.append("no angle moved: nothing to fit by simulation error; the prior is kept")
    logs = sorted({s.log for s in segments}) if (fit_offsets and exc["pitch"]) else []
    onset_logs = [g for g in onset_logs if any(s.log == g for s in segments)]
    fit_kw = dict(stride=stride, n_sub=n_sub)

    def solve(segs, wts, names_s, logs_s, onset_s, H_s, step_s, p_start, off_start, on_start, use_speed_s,
              blk, eq_start=None, rates_s=fit_rates):
        """Simulation-error fit over windows of ``H_s`` samples; parameters the data do not determine keep
        the prior (see ``max_rel_se``), offsets that are not determined are fixed at 0, and the rest refit.

        Returns ``(problem, x, J, cov, nfev)``: the last problem solved, its solution, robust Jacobian and
        covariance (empty/zero when nothing was fitted)."""
        dt_s = segs[0].dt
        kw = dict(fit_kw, horizon=H_s, window_step=max(step_s, 1), weights=wts, use_speed=use_speed_s, block=blk,
                  burn_in=int(round(burn_in / dt_s)), fit_rates=rates_s)
        prob = _Problem(segs, sim_prior, names_s, logs_s, onset_s, **kw)
        if prob.n_windows == 0:
            raise ParameterError(f"the calibration data are shorter than one {H_s * dt_s:g} s window")
        lo, hi = prob.bounds()
        if prob.n == 0 or not any(w[0] > 0 or w[1] > 0 for w in wts):
            return prob, np.clip(prob.encode(p_start, off_start, on_start), lo, hi), np.zeros((0, 0)), \
                np.zeros((prob.n, prob.n)), 0
        if eq_start is not None:  # the equation-error estimates, where they predict better than the start
            x_a = np.clip(prob.encode(p_start, off_start, on_start), lo, hi)
            x_b = np.clip(prob.encode(eq_start, off_start, on_start), lo, hi)
            costs = 0.5 * np.sum(prob.residuals_batch(np.stack([x_a, x_b])) ** 2, 1)
            x0 = x_b if costs[1] <= costs[0] else x_a
            if costs[1] > costs[0]:
                notes.append("equation-error estimates predicted worse than the prior; started from the prior")
        else:
            x0 = np.clip(prob.encode(p_start, off_start, on_start), lo, hi)
        nfev_s = 0
        x0 = _dahl_start(prob, x0, loss, f_scale, notes)
        for attempt in range(5):
            sol = least_squares(prob.fun, x0, jac=prob.jac, bounds=(lo, hi), method="trf", x_scale=1.0,
                                max_nfev=max_nfev, xtol=1e-6, ftol=1e-6, tr_solver=tr_solver, loss=loss,
                                f_scale=f_scale)
            nfev_s += sol.nfev
            res_x = sol.x
            J, r = _robust(prob.jac_at(res_x), prob.fun(res_x), loss, f_scale)
            cov = _cov(prob, J, r)
            if attempt == 4:  # four rounds of reverting done: the last pruned problem is solved, not pruned again
                break
            se = np.sqrt(np.maximum(np.diag(cov), 0))
            # 1. pitch offsets first: an offset the data cannot pin down trades off against the
            #    thrust gain and stiffness (only the equilibrium and the local stiffness are seen)
            k0 = len(prob.names)
            bad_off = [g for j, g in enumerate(prob.logs) if not OFFSET_SPEC.scale * se[k0 + j] <= max_offset_se]
            bad = []
            if not bad_off:
                vals, ses = prob.values_se(res_x, cov)
                for i, n in enumerate(prob.names):
                    spec = PARAM_SPECS[n]
                    val, sev = vals[i], ses[i]
                    rel = _rel_se(spec, val, sev)
                    if spec.transform == "logabs" and _zone_unresolved(prob, res_x, n):
                        bad.append((n, None))  # at the stiff end: no pre-sliding zone seen
                    elif not np.isfinite(rel) or rel > max_rel_se:
                        if spec.transform != "logabs" and np.isfinite(sev) and \
                                abs(val - getattr(sim_prior, n)) > PRIOR_REJECT_Z * sev:
                            continue  # weak, but the data reject the prior: the estimate is kept
                        bad.append((n, rel))
            if not bad and not bad_off:
                break
            for g in bad_off:
                j = prob.logs.index(g)
                notes.append(f"pitch offset of {g} not determined by the data (standard error "
                             f"{OFFSET_SPEC.scale * se[k0 + j]:.3g} rad > {max_offset_se:g} rad): fixed at 0")
            for n, rel in bad:
                if rel is None:
                    kept[n] = ("at the stiff end: the pre-sliding zone C/sigma came out below one encoder count "
                               f"(or sigma at its bound {PARAM_SPECS[n].hi:g} N m/rad): indistinguishable from "
                               "plain Coulomb friction, which is kept")
                else:
                    kept[n] = (f"poorly determined by these data (relative standard error {100 * rel:.0f} % "
                               f"> {100 * max_rel_se:.0f} %)")
            keep_names = [n for n in prob.names if n not in dict(bad)]
            p_cur, off_cur, on_cur = prob.decode(res_x)
            rates_cur = prob.rates(res_x)
            p_cur = p_cur.replace(**{n: getattr(sim_prior, n) for n, _ in bad})
            if bad_off and eq_start is not None:  # back to the equation-error start for what the offset distorted
                p_cur = p_cur.replace(**{n: getattr(eq_start, n) for n in keep_names if n in _BODY})
            prob = _Problem(segs, sim_prior, keep_names, [g for g in prob.logs if g not in bad_off], onset_s, **kw)
            lo, hi = prob.bounds()
            x0 = np.clip(prob.encode(p_cur, off_cur, on_cur, rates_cur), lo, hi)
            if prob.n == 0:
                return prob, x0, np.zeros((0, 0)), np.zeros((0, 0)), nfev_s
            x0 = _dahl_start(prob, x0, loss, f_scale, notes)
        return prob, res_x, J, cov, nfev_s

    # ---- stage 2: simulation error over short windows (all parameters) ----
    prob, res_x, J, cov, nfev = solve(segments, weights, names, logs, onset_logs, H, step, sim_prior, {},
                                      {g: _guess_onset(segments, g) for g in onset_logs}, use_speed, block,
                                      eq_start=p1)
    params, offsets, onsets = prob.decode(res_x)
    stages = [{"horizon_s": horizon, "dt_s": dt, "windows": prob.n_windows, "nfev": nfev,
               "fitted": list(prob.names)}]
    # per fitted parameter: the stage whose (problem, solution, covariance) gives its value and error
    owner = {n: (prob, res_x, cov) for n in prob.names}
    # ---- stage 3: the body's slow dynamics over long windows ----
    body = [n for n in names if n in _BODY]
    changes = max(float(np.mean(np.any(np.abs(np.diff(s.V, axis=0)) > 1e-3, axis=1))) if s.n > 1 else 0.0
                  for s in segments)
    if long_horizon == "auto" and body and prob.n and J.size and changes <= LONG_MAX_CHANGES:
        long_horizon = round(_oscillation_period(segments, exc), 2)
        notes.append(f"long windows of {long_horizon:g} s: one period of the oscillation in the training data")
    if long_horizon and body and prob.n and J.size and changes > LONG_MAX_CHANGES:
        notes.append(f"long-window stage skipped: the voltages change in {100 * changes:.0f} % of the samples "
                     "(feedback control): the short windows see the slow dynamics through the loop, and "
                     f"averaging the voltages to {long_dt:g} s ahead of the motors' current limit would bias "
                     "the gains")
    elif long_horizon and body and prob.n and J.size:
        f = max(1, int(round(long_dt / dt)))
        segL = [s.decimated(f, onset=onsets.get(s.log), offset=offsets.get(s.log, 0.0), rate_window=LONG_RATE_WINDOW)
                for s in segments]
        HL = int(round(long_horizon / (dt * f)))
        stepL = max(HL // 2, 1)
        ok = [s for s in segL if s.n > HL + 1]
        fitL = _window_fit(params, ok, HL, stepL, stride, burn_in) if ok else {}
        moved = [ax for ax in ("pitch", "yaw") if exc[ax]]
        if not ok:
            notes.append(f"long-window stage skipped: no segment is longer than {long_horizon:g} s")
        elif any(fitL.get(ax) is None or fitL[ax] < LONG_GATE for ax in moved):
            notes.append(f"long-window stage skipped: with the logged voltages replayed, the short-window fit "
                         f"predicts the angles {long_horizon:g} s ahead at "
                         + ", ".join(f"{ax} " + ("n/a" if fitL.get(ax) is None else f"{fitL[ax]:.0f} %")
                                     for ax in moved)
                         + f" (< {LONG_GATE:g} %): the log does not determine the slow dynamics without its "
                         "feedback (closed loop), and the short-window estimates are kept")
        else:
            for n in body:
                kept.pop(n, None)
            # a stiffness reverted by the short windows starts again from the prior 0 (searched by the grid)
            wL = _signal_weights(ok, exc, speed=False)
            probL, xL, _, covL, nfevL = solve(ok, wL, body, [], [], HL, stepL, params, {}, {}, False,
                                              max(block, long_horizon), rates_s=False)
            pL, _, _ = probL.decode(xL)
            params = params.replace(**{n: getattr(pL, n) for n in body})
            for n in body:
                owner.pop(n, None)
            owner.update({n: (probL, xL, covL) for n in probL.names})
            nfev += nfevL
            after = _window_fit(params, ok, HL, stepL, stride, burn_in)
            stages.append({"horizon_s": long_horizon, "dt_s": dt * f, "windows": probL.n_windows, "nfev": nfevL,
                           "fitted": list(probL.names),
                           "fit_before": {k: round(v, 2) for k, v in fitL.items() if v is not None},
                           "fit_after": {k: round(v, 2) for k, v in after.items() if v is not None}})
            notes.append(f"long-window stage: {probL.n_windows} windows of {long_horizon:g} s at "
                         f"{1 / (dt * f):g} Hz refit {', '.join(probL.names) or 'nothing'}; fit "
                         f"{long_horizon:g} s ahead (training) "
                         + ", ".join(f"{ax} {fitL[ax]:.1f} -> {after[ax]:.1f} %" for ax in moved))
    params = params.replace(residual_imbalance=prior.residual_imbalance)
    fitted, off_out = {}, {}
    boot = None
    r0 = prob.fun(res_x) if prob.n and J.size else None
    cost = float(0.5 * r0 @ r0) if r0 is not None else float("nan")
    if n_boot and prob.n and J.size:
        boot = _bootstrap(prob, res_x, n_boot, seed, block, dt)
        _, boot_se = prob.values_se(res_x, np.atleast_2d(np.cov(boot.T)))
        boot_se = dict(zip(prob.names, boot_se))
    for n in names:
        if n not in owner:
            continue
        pr, x, c = owner[n]
        vals, ses = pr.values_se(x, c)
        i = pr.names.index(n)
        spec = PARAM_SPECS[n]
        val, sev = vals[i], ses[i]
        fitted[n] = {"value": val, "stderr": sev, "prior": float(getattr(prior, n)),
                     "rel_stderr": _rel_se(spec, val, sev)}
        if pr is not prob:
            fitted[n]["method"] = (f"simulation error, {long_horizon:.3g} s windows at "
                                   f"{1 / pr.segments[0].dt:.0f} Hz")
        if boot is not None and n in boot_se and pr is prob:
            fitted[n]["bootstrap_stderr"] = boot_se[n]
    se = np.sqrt(np.maximum(np.diag(cov), 0)) if cov.size else np.zeros(prob.n)
    k = len(prob.names)
    for j, g in enumerate(prob.logs):
        off_out[g] = {"value": float(offsets[g]), "stderr": float(OFFSET_SPEC.scale * se[k + j])}
    for g in sorted({s.log for s in segments}):
        off_out.setdefault(g, {"value": 0.0, "stderr": None})
    kept_out = {n: kept[n] for n in FITTABLE if n in kept and n not in fitted}
    return CalibrationResult(params=params, prior=prior, fitted=fitted, kept_prior=kept_out, offsets=off_out,
                             onsets={g: float(v) for g, v in onsets.items()}, stage1=info1, cost=cost,
                             n_windows=sum(s["windows"] for s in stages), nfev=nfev,
                             elapsed=time.perf_counter() - t_start,
                             bootstrap=None if boot is None else {"replicates": n_boot}, notes=notes, stages=stages)


def _signal_weights(segments: list[Segment], exc: dict, speed: bool = True) -> list[list[float]]:
    """Residual weight (1/scale) of pitch, yaw, speeds and currents per segment; 0 for signals that never moved."""
    weights = []
    for s in segments:
        w = []
        for j, ax in enumerate(("pitch", "yaw")):
            w.append(1.0 / max(np.std(s.q[:, j]), 0.01) if exc[ax] and np.ptp(s.q[:, j]) > 0.02 else 0.0)
        for m in range(2):
            ok = speed and s.has_speed(m) and np.ptp(s.speed[:, m]) > 5.0
            w.append(0.5 / max(np.std(s.speed[:, m]), 0.05 * np.abs(s.speed[:, m]).mean(), 1.0) if ok else 0.0)
        for m in range(2):
            ok = speed and s.has_speed(m) and s.has_current(m) and np.ptp(s.speed[:, m]) > 5.0
            w.append(0.5 / max(np.std(s.current[:, m]), 0.05 * np.abs(s.current[:, m]).mean(), 0.01) if ok else 0.0)
        weights.append(w)
    return weights


def _oscillation_period(segments: list[Segment], exc: dict, lo: float = 3.0, hi: float = 20.0,
                        default: float = 6.0) -> float:
    """One period [s] of the dominant 0.05-2 Hz oscillation of the longest segment's moved angles.

    The long-window stage sees the oscillation's frequency and its amplitude-dependent friction
    over one whole period; clipped to ``[lo, hi]``; ``default`` if no oscillation stands out.
    """
    s = max(segments, key=lambda g: g.n)
    periods = []
    for j, ax in enumerate(("pitch", "yaw")):
        if not exc[ax] or s.n * s.dt < 2 * lo:
            continue
        y = s.q[_breakaway(s, j):, j]
        w = measured_natural_frequency(y, s.dt, fmin=0.05, fmax=2.0, max_rate=100.0)["omega_d"]
        if np.isfinite(w) and w > 0:
            periods.append(2 * np.pi / w)
    return float(np.clip(max(periods), lo, hi)) if periods else default


def _window_fit(params: HardwareParams, segments: list[Segment], H: int, step: int, stride: int,
                burn_in: float) -> dict:
    """Fit [%] of the angles over windows of ``H`` samples (every ``stride``-th sample, windows every ``step``),
    pooled; windows before an axis breaks away from rest are left out, as in the fit."""
    ys, yh = {0: [], 1: []}, {0: [], 1: []}
    for s in segments:
        st = np.arange(0, s.n - H - 1, step)
        if st.size == 0:
            continue
        Qp, _, _ = _window_sim([params], np.zeros(1), s, st, H, stride, 1, int(round(burn_in / s.dt)))
        idx = st[:, None] + stride * np.arange(1, H // stride + 1)[None, :]
        for j in range(2):
            use = st >= _breakaway(s, j)
            ys[j].append(s.q[idx[use], j].ravel())
            yh[j].append(Qp[0, use, :, j].ravel())
    out = {}
    for j, ax in enumerate(("pitch", "yaw")):
        y = np.concatenate(ys[j]) if ys[j] else np.zeros(0)
        out[ax] = fit_percent(y, np.concatenate(yh[j])) if y.size else None
    return out


def _zone_unresolved(prob: _Problem, x: np.ndarray, name: str) -> bool:
    """The fitted pre-sliding zone ``C / sigma`` of ``name``'s axis is below one encoder count, or sigma at its bound."""
    params, _, _ = prob.decode(x)
    j = 0 if name == "presliding_pitch" else 1
    sig = float(getattr(params, name))
    C = float(getattr(params, _DAHL[j][1]))
    count = 2 * np.pi / (params.pitch_counts if j == 0 else params.yaw_counts)
    return sig >= 0.95 * PARAM_SPECS[name].hi or C / max(sig, 1e-300) < count


#: Start grid of the Dahl pre-sliding stiffness [N m/rad] and of the pre-sliding zone C / sigma [rad]
DAHL_GRID_SIGMA = (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.2)
DAHL_GRID_ZONE = (1e-3, 3e-3, 1e-2, 3e-2)
#: A parameter whose relative standard error exceeds ``max_rel_se`` keeps the prior only where the prior
#: lies within this many standard errors of the estimate (else the data reject the prior: a damping
#: estimated near 0 +- its error is not "undetermined" when the prior is 3 errors away).
PRIOR_REJECT_Z = 2.0
#: Minimum fit [%] of the short-window model ``long_horizon`` s ahead for the long-window stage to run
#: (below 0 the replay is worse than the mean: the logged voltages do not keep the model near the data).
LONG_GATE = 0.0
#: The long-window stage runs on open-loop experiments only: voltages piecewise constant, changing in at most
#: this fraction of the samples (there the average over ``long_dt`` is the voltage itself).
LONG_MAX_CHANGES = 0.02
#: Centred rate estimate at the starts of the long windows [s] (offline: no causality needed, no lag).
LONG_RATE_WINDOW = 0.3


def _robust_cost(R: np.ndarray, loss: str, f_scale: float) -> np.ndarray:
    """``least_squares``' cost of residual rows ``R`` (C, m) under ``loss``."""
    z = (R / f_scale) ** 2
    if loss == "linear":
        rho = z
    elif loss == "soft_l1":
        rho = 2 * (np.sqrt(1 + z) - 1)
    elif loss == "huber":
        rho = np.where(z <= 1, z, 2 * np.sqrt(z) - 1)
    elif loss == "cauchy":
        rho = np.log1p(z)
    else:
        raise ParameterError(f"loss must be one of linear, soft_l1, huber, cauchy; got {loss!r}")
    return 0.5 * f_scale**2 * rho.sum(1)


def _dahl_start(prob: _Problem, x0: np.ndarray, loss: str, f_scale: float, notes: list, n_starts: int = 1,
                nfev_start: int = 8, max_windows: int = 16) -> np.ndarray:
    """Start value of each pre-sliding stiffness being fitted (and its axis' Coulomb torque).

    The prior 0 ("off") is not a point of the search (it is the smoothed-Coulomb
    limit, reached at the stiff end of the range), and the cost has several
    minima in (stiffness, zone), each needing the stiffness ``Ksp`` and the
    damping to move with it. So: every combination of :data:`DAHL_GRID_SIGMA`,
    the pre-sliding zones :data:`DAHL_GRID_ZONE` (if the Coulomb torque is
    fitted; else the current torque), ``Ksp`` (with ``Kpp``: same equilibrium)
    x 1 or 0.96 and the axis' viscous damping x 1 or 0.5 is simulated in one
    batch; from the best
    point of each of the ``n_starts`` best stiffnesses, and from the stiff end
    (plain Coulomb friction), a short ``least_squares`` run (``nfev_start``
    evaluations, all parameters free) is made, and the cheapest end point is the
    start of the full fit. The search runs on at most ``max_windows`` windows
    spread over the data (it only picks a start). A stiffness already inside the range (a prior from a
    parameter file) is kept as the start.
    """
    full, x_full = prob, x0
    prob = full.thinned(max_windows)
    x0 = np.concatenate([x_full[:full.n_glob], np.zeros(prob.n - prob.n_glob)])
    lo, hi = prob.bounds()
    for sn, cn in _DAHL:
        if sn not in prob.names:
            continue
        params, offs, ons = prob.decode(x0)
        if getattr(params, sn) > 1.001 * PARAM_SPECS[sn].lo:
            continue
        rates = prob.rates(x0)
        zones = DAHL_GRID_ZONE if cn in prob.names else (None,)
        # the friction takes over part of the spring and of the damping: scale them with it
        dn, kn = ("Dp", "Ksp") if sn == "presliding_pitch" else ("Dy", None)
        kf = (1.0, 0.96) if kn in prob.names else (1.0,)
        df = (1.0, 0.5) if dn in prob.names else (1.0,)
        grid, X = [], []
        for sg in DAHL_GRID_SIGMA:
            for zz in zones:
                c = getattr(params, cn) if zz is None else sg * zz
                for a in kf:
                    for b in df:
                        ch = {sn: sg, cn: c}
                        if a != 1.0:  # stiffness and thrust gain together: the same equilibrium
                            ch.update(Ksp=params.Ksp * a, Kpp=params.Kpp * a if "Kpp" in prob.names else params.Kpp)
                        if b != 1.0:
                            ch[dn] = getattr(params, dn) * b
                        grid.append((sg, c))
                        X.append(np.clip(prob.encode(params.replace(**ch), offs, ons, rates), lo, hi))
        X = np.stack(X)
        cost = _robust_cost(prob.residuals_batch(X), loss, f_scale)
        best = {}
        for k in np.argsort(cost):
            best.setdefault(grid[k][0], int(k))
        stiff = max(DAHL_GRID_SIGMA)
        picks = [best[sg] for sg in list(best)[:n_starts]]
        if best[stiff] not in picks:
            picks.append(best[stiff])
        ends = []
        for k in picks:
            sol = least_squares(prob.fun, X[k], jac=prob.jac, bounds=(lo, hi), method="trf", x_scale=1.0,
                                max_nfev=nfev_start, xtol=1e-6, ftol=1e-6, tr_solver="lsmr", loss=loss,
                                f_scale=f_scale)
            ends.append((float(sol.cost), k, sol.x))
        _, k, x0 = min(ends, key=lambda e: e[0])
        p_end, _, _ = prob.decode(x0)
        notes.append(f"{sn}: started from {grid[k][0]:g} N m/rad, {cn} {grid[k][1]:.3g} N m (best of "
                     f"{len(picks)} short fits from a grid of {len(grid)}; costs "
                     + ", ".join(f"{e[0]:.5g}" for e in ends) + f"); at {getattr(p_end, sn):.4g} N m/rad after it"
                     + (f"; on {prob.n_windows} of the {full.n_windows} windows" if prob is not full else ""))
    flo, fhi = full.bounds()
    return np.clip(np.concatenate([x0[:full.n_glob], x_full[full.n_glob:]]), flo, fhi)


def _robust(J: np.ndarray, r: np.ndarray, loss: str, f_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """IRLS-weighted Jacobian and residuals of a robust loss (identity for ``"linear"``)."""
    if loss == "linear":
        return J, r
    z = (r / f_scale) ** 2
    if loss == "soft_l1":
        w = 1.0 / np.sqrt(1.0 + z)
    elif loss == "huber":
        w = np.where(z <= 1, 1.0, 1.0 / np.sqrt(np.maximum(z, 1e-300)))
    elif loss == "cauchy":
        w = 1.0 / (1.0 + z)
    else:
        raise ParameterError(f"loss must be one of linear, soft_l1, huber, cauchy; got {loss!r}")
    sw = np.sqrt(w)
    return J * sw[:, None], r * sw


def _cov(prob: _Problem, J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Covariance of the search variables.

    Cluster-robust (sandwich), clusters being blocks of ``prob.block`` seconds of
    consecutive windows, where there are at least :data:`MIN_CLUSTERS` of them;
    with fewer (a few long windows) the sandwich has almost no degrees of freedom
    and comes out far too small, so the ordinary covariance ``s^2 (J'J)^-1`` is
    inflated by the residuals' autocorrelation within windows instead
    (:func:`_autocorrelation_factor`).
    """
    per = max(1, int(round(prob.block / (prob.window_step * prob.segments[0].dt))))
    clusters = prob._wid // per
    if np.unique(clusters).size >= MIN_CLUSTERS:
        return _cluster_cov(J, r, clusters, J.shape[1])
    dof = max(r.size - J.shape[1], 1)
    s2 = float(r @ r) / dof
    return s2 * _autocorrelation_factor(r, prob._shapes) * np.linalg.pinv(J.T @ J)


#: Fewest independent clusters for the sandwich covariance (below: autocorrelation-inflated covariance).
MIN_CLUSTERS = 8


def _autocorrelation_factor(r: np.ndarray, shapes: list) -> float:
    """Variance inflation ``1 + 2 sum_k (1 - k/K) rho_k`` (>= 1) of residuals correlated along each window.

    ``r`` is laid out as blocks of shape (windows, K samples, signals) per segment (``shapes``);
    ``rho_k`` is the lag-``k`` autocorrelation along the samples, pooled over windows and signals
    (Bartlett weights, all lags of a window).
    """
    c = None
    i = 0
    for W, K, S in shapes:
        x = r[i:i + W * K * S].reshape(W, K, S)
        i += W * K * S
        ck = np.array([np.sum(x[:, k:] * x[:, :K - k]) for k in range(K)])
        c = ck if c is None else c + ck  # one horizon per problem: every window has K samples
    if c is None or c[0] <= 0:
        return 1.0
    K = c.size
    rho = c[1:] / c[0]
    return float(max(1.0, 1.0 + 2.0 * np.sum((1.0 - np.arange(1, K) / K) * rho)))


def _bootstrap(prob: _Problem, x: np.ndarray, n_boot: int, seed: int, block: float, dt: float) -> np.ndarray:
    """Block-bootstrap replicates (n_boot, n) of the search vector: resample window blocks, one Gauss-Newton
    refit each."""
    rng = np.random.default_rng(seed)
    J = prob.jac(x)
    r = prob.fun(x)
    wid = prob._wid
    bl = wid // max(1, int(round(block / (prob.window_step * dt))))
    ub = np.unique(bl)
    reps = []
    for _ in range(n_boot):
        pick = rng.choice(ub, size=ub.size, replace=True)
        counts = np.bincount(np.searchsorted(ub, pick), minlength=ub.size)
        wts = counts[np.searchsorted(ub, bl)].astype(float)
        Jw = J * np.sqrt(wts)[:, None]
        rw = r * np.sqrt(wts)
        dx = np.linalg.lstsq(Jw, -rw, rcond=None)[0]
        reps.append(x + dx)
    return np.array(reps)


def _guess_onset(segments: list[Segment], name: str) -> float:
    """Switch-on time guess of a constant-voltage log: speed rise, else first pitch motion minus 0.1 s."""
    segs = [s for s in segments if s.log == name]
    s = segs[0]
    if s.has_speed(0) and np.ptp(s.speed[:, 0]) > 5:
        k = int(np.argmax(np.abs(s.speed[:, 0]) > 0.05 * np.abs(s.speed[:, 0]).max()))
        return float(s.t[k] - 0.02)
    moved = np.abs(s.q[:, 0] - s.q[0, 0]) > 3 * _PITCH_COUNT
    k = int(np.argmax(moved)) if moved.any() else 0
    return float(max(s.t[0], s.t[k] - 0.3))


# --------------------------------------------------------------------------------------
# models for prediction (batched over start times)
# --------------------------------------------------------------------------------------
class HardwareModel:
    """The hardware plant with given parameters and a pitch offset, for k-step prediction."""

    name = "calibrated"

    def __init__(self, params: HardwareParams, offset: float = 0.0, n_sub: int = 2, name: str | None = None,
                 onset: float | None = None):
        self.params = params.replace(residual_imbalance=0.0)
        self.offset = float(offset)
        self.n_sub = n_sub
        self.onset = onset
        if name:
            self.name = name

    def windows(self, seg: Segment, starts: np.ndarray, H: int) -> np.ndarray:
        """Predicted angles (W, H, 2) at ``starts + 1 .. starts + H``."""
        om_hint = seg.speed_hint
        if om_hint is None:
            V = np.concatenate([seg.V_hist, seg.V]) if seg.V_hist.size else seg.V
            om_hint = estimate_speed(self.params, V, seg.dt, self.n_sub)[seg.V_hist.shape[0]:]
        s2 = replace(seg, speed_hint=om_hint)
        plant = HardwarePlant([self.params] * len(starts), dt=seg.dt, n_sub=self.n_sub)
        q0 = seg.q[starts].copy()
        q0[:, 0] += self.offset
        plant.set_state(np.concatenate([q0, seg.w[starts]], 1))
        om = om_hint[starts].copy()
        for m in range(2):
            if s2.has_speed(m):
                om[:, m] = seg.speed[starts, m]
        plant.om = om
        if plant.dahl:  # friction state run along the measured angles up to each start (causal)
            plant.z = window_dahl_states([self.params], seg, starts)[0]
        gam = np.zeros((len(starts), 2))
        V = seg.V
        if self.onset is not None:
            V = _onset_voltage(V, np.array([self.onset]), seg)[0]
        out = np.empty((len(starts), H, 2))
        idx_max = seg.n - 1
        for k in range(H):
            plant.step(V[np.minimum(starts + k, idx_max)], gam)
            out[:, k] = plant.q
        out[..., 0] -= self.offset
        return out


class LinearModel:
    """A linear state-space model (the paper's or Table 1's), for k-step prediction."""

    def __init__(self, A, B, name: str):
        self.A, self.B, self.name = np.asarray(A, float), np.asarray(B, float), name

    def windows(self, seg: Segment, starts: np.ndarray, H: int) -> np.ndarray:
        plant = PaperPlant(len(starts), self.A, self.B, dt=seg.dt)
        plant.set_state(np.concatenate([seg.q[starts], seg.w[starts]], 1))
        gam = np.zeros((len(starts), 2))
        out = np.empty((len(starts), H, 2))
        idx_max = seg.n - 1
        for k in range(H):
            plant.step(seg.V[np.minimum(starts + k, idx_max)], gam)
            out[:, k] = plant.x[:, :2]
        return out


def model_by_name(name: str):
    """``"paper"`` (published A, B) or ``"table1"`` (A, B from Table 1) as a :class:`LinearModel`."""
    if name == "paper":
        return LinearModel(PUBLISHED_A, PUBLISHED_B, "paper")
    if name == "table1":
        A, B, _ = table1_matrices()
        return LinearModel(A, B, "table1")
    raise ParameterError(f"model must be 'paper' or 'table1'; got {name!r}")


# --------------------------------------------------------------------------------------
# scoring
# --------------------------------------------------------------------------------------
@dataclass
class Score:
    """Fit figures of one model on one set of segments.

    ``fits[horizon_name][signal]`` in percent (None where the signal never moved);
    ``free_run`` is the trajectory of each segment simulated from its first sample.
    """

    model: str
    fits: dict
    horizons: dict
    free_run: list = field(default_factory=list)
    n_starts: int = 0
    traces: dict = field(default_factory=dict)  # horizon -> list per segment of (sample index (n,), yhat (n, 2))

    def to_dict(self) -> dict:
        return {"model": self.model, "horizons_s": self.horizons, "n_starts": self.n_starts,
                **{f"fit_{k}": v for k, v in self.fits.items()}}


HORIZONS = {"one_step": None, "0.1s": 0.1, "0.5s": 0.5, "1s": 1.0}


def kstep_predictions(model, seg: Segment, H: int, start_step: int) -> tuple[np.ndarray, np.ndarray]:
    """Predictions ``(W, H, 2)`` from start times every ``start_step`` samples, and the starts."""
    starts = np.arange(0, seg.n - H, max(1, start_step))
    if starts.size == 0:
        return np.zeros((0, H, 2)), starts
    return model.windows(seg, starts, H), starts


def _moved(y: np.ndarray, tol: float = 0.02) -> bool:
    return bool(np.ptp(y) > tol)


def score(model, segments: list[Segment], *, start_step: float = 0.05, horizons=None,
          free_run: bool = True) -> Score:
    """k-step-ahead and free-run fit of ``model`` on ``segments``.

    For each horizon h (one sample, 0.1, 0.5, 1 s by default): from the measured
    state at start times every ``start_step`` seconds, simulate with the logged
    voltages and compare the angles at t + h; fit pooled over all start times
    (``fit = 100 (1 - ||y - yhat|| / ||y - mean(y)||)``). Free run: each segment
    simulated from its first sample to its end.
    """
    horizons = dict(HORIZONS if horizons is None else horizons)
    dt = segments[0].dt
    hs = {k: (1 if v is None else max(1, int(round(v / dt)))) for k, v in horizons.items()}
    Hmax = max(hs.values())
    ys = {k: [] for k in hs}
    yh = {k: [] for k in hs}
    traces = {k: [] for k in hs}
    n_starts = 0
    for seg in segments:
        P, starts = kstep_predictions(model, seg, Hmax, max(1, int(round(start_step / dt))))
        n_starts += starts.size
        for k, h in hs.items():
            if starts.size:
                ys[k].append(seg.q[starts + h])
                yh[k].append(P[:, h - 1])
                traces[k].append((starts + h, P[:, h - 1]))
    fits = {}
    for k in hs:
        if not ys[k]:
            fits[k] = {"pitch": None, "yaw": None}
            continue
        Y, Yh = np.concatenate(ys[k]), np.concatenate(yh[k])
        fits[k] = {ax: (_nan_none(fit_percent(Y[:, j], Yh[:, j])) if _moved(Y[:, j]) else None)
                   for j, ax in enumerate(("pitch", "yaw"))}
    runs = []
    if free_run:
        Y, Yh = [], []
        for seg in segments:
            if seg.n < 2:
                continue
            P = model.windows(seg, np.array([0]), seg.n - 1)[0]
            runs.append(np.concatenate([seg.q[:1], P]))
            Y.append(seg.q)
            Yh.append(runs[-1])
        Y, Yh = np.concatenate(Y), np.concatenate(Yh)
        fits["free_run"] = {ax: (_nan_none(fit_percent(Y[:, j], Yh[:, j])) if _moved(Y[:, j]) else None)
                            for j, ax in enumerate(("pitch", "yaw"))}
    return Score(model=getattr(model, "name", "model"), fits=fits,
                 horizons={k: hs[k] * dt for k in hs}, free_run=runs, n_starts=n_starts, traces=traces)


def _nan_none(v: float):
    return None if not np.isfinite(v) else round(float(v), 3)


# --------------------------------------------------------------------------------------
# open-loop characteristics
# --------------------------------------------------------------------------------------
def steady_pitch(params: HardwareParams, V: np.ndarray, offset: float = 0.0) -> float:
    """Equilibrium pitch [rad, log frame] of the plant for constant voltages ``V`` (2,) (no friction)."""
    p = params
    om = p.steady_speed(np.asarray(V, float))
    g = thrust(om, p.thrust_coefficient)
    tau = p.Dt * (p.Kpp * g[0] + p.Kpy * g[1])
    s = np.clip(tau / p.Ksp, -1.0, 1.0)
    return float(np.clip(np.arcsin(s), -p.pitch_limit, p.pitch_limit) - offset)


def natural_frequency(params: HardwareParams, V: np.ndarray) -> float:
    """Undamped pitch natural frequency [rad/s] linearised at the equilibrium for voltages ``V``."""
    th = steady_pitch(params, V)
    return float(np.sqrt(max(params.Ksp * np.cos(th), 0.0) / params.Jp))


def measured_natural_frequency(y: np.ndarray, dt: float, fmin: float = 0.1, fmax: float = 2.0,
                               max_rate: float | None = None) -> dict:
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
    return {"omega_d": float(w), "omega_n": wn, "zeta": float(s / wn) if wn > 0 else float("nan"),
            "amplitude": float(abs(a))}
