"""The fault filter's design: discrete model, noise, steady-state gain, modes, terms and gates.

Everything here is fixed once the settings of an
:class:`~aero2sim.estimation.AugmentedKalmanFilter` are: :class:`FilterDesign` holds it,
and both evaluations of the two-stage filter -- per sample (:mod:`._online`) and over
whole logs (:mod:`._offline`) -- and the paper's augmented filter (:mod:`.augmented`)
read their matrices and small per-sample rules (known accelerations, gates,
forgetting) from it, so the two cannot drift apart.
Array convention: runs x time x signals, SI units, radians (``aero2sim``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_are

from ..errors import ParameterError
from ..friction import coulomb as coulomb_friction
from ..linear import ACCEL_INPUT, zoh
from ..params import CONTROL_RATE, HardwareParams
from ._modal import ModalForm
from ._offline import ROW_AXIS
from ._recursions import causal_mean, causal_span, holdoff
from ._terms import ParameterTerms, extra_names

__all__ = ["discretise", "measurement_noise", "FilterDesign"]

_DEFAULT = HardwareParams()


def discretise(A, B, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Ad, Bd, Dd)``: :func:`aero2sim.linear.zoh` of the voltages and of pitch/yaw accelerations
    (``ACCEL_INPUT``) held over a sample, discretised together."""
    Ad, BD = zoh(A, np.hstack([np.asarray(B, float), ACCEL_INPUT]), dt)
    return Ad, BD[:, :2], BD[:, 2:]


def measurement_noise(
    counts=(_DEFAULT.pitch_counts, _DEFAULT.yaw_counts), tach_cutoff: float = 50.0, dt: float = 1.0 / CONTROL_RATE
) -> tuple[np.ndarray, np.ndarray]:
    """Standard deviations of encoder angles and software-tachometer rates.

    An encoder of ``n`` counts/rev quantises with step ``q = 2 pi / n``: error
    variance ``q^2/12``. The tachometer differentiates the quantised angle and
    low-passes it (first order, coefficient ``a = exp(-2 pi fc dt)``); for white
    quantisation error its output variance is
    ``(q^2/12) * 2 (1 - a)^2 / ((1 + a) dt^2)``.

    Parameters
    ----------
    counts : (int, int)
        Pitch and yaw encoder counts per revolution.
    tach_cutoff : float
        Tachometer low-pass cutoff [Hz].
    dt : float
        Sample period [s].

    Returns
    -------
    angle_sd : ndarray (2,)
        [rad].
    rate_sd : ndarray (2,)
        [rad/s].
    """
    q = 2 * np.pi / np.asarray(counts, float)
    var = q**2 / 12.0
    a = np.exp(-2 * np.pi * tach_cutoff * dt)
    return np.sqrt(var), np.sqrt(var * 2 * (1 - a) ** 2 / ((1 + a) * dt**2))


def _key(a) -> tuple:
    """A hashable copy of an array (the cache key of :func:`_first_stage`)."""
    return tuple(np.asarray(a, float).ravel().tolist()) + (np.shape(a),)


def _array(key: tuple) -> np.ndarray:
    return np.array(key[:-1], float).reshape(key[-1])


@functools.lru_cache(maxsize=64)
def _first_stage(A, B, dt, angle_noise, rate_noise, accel_noise):
    """The first stage of a filter: discrete model, covariances, steady-state gain and modes.

    Cached: a diagnosis builds many filters on one model (a grid of rotor lags, folds of a
    window) and only the actuator differs; the Riccati equation and the matrix exponential
    are solved once. Arguments are :func:`_key` tuples.
    """
    Ad, Bd, Dd = discretise(_array(A), _array(B), dt)
    R = np.diag(np.r_[_array(angle_noise), _array(rate_noise)] ** 2)
    Q = accel_noise**2 * Dd @ Dd.T + 1e-14 * np.eye(4)
    P = solve_discrete_are(Ad.T, np.eye(4), Q, R)  # a-priori steady covariance
    S = P + R
    Kx = np.linalg.solve(S, P).T  # P S^-1 (both symmetric)
    Sinv = np.linalg.inv(S)
    IK = np.eye(4) - Kx
    F = Ad @ IK
    mu, W = np.linalg.eig(F)
    if np.any(np.abs(mu) >= 1.0) or np.linalg.cond(W) > 1e8:
        raise ParameterError(
            "accel_noise/angle_noise/rate_noise give a first-stage filter that is "
            "unstable or not diagonalisable; change them"
        )
    modal = ModalForm.from_eig(mu, W, np.linalg.inv(W))
    for a in (Ad, Bd, Dd, Q, R, Kx, Sinv, IK, F):
        a.setflags(write=False)  # shared between filters: read-only
    return Ad, Bd, Dd, Q, R, Kx, Sinv, IK, F, modal


@dataclass(frozen=True, eq=False)
class FilterDesign:
    """The fixed algebra of one filter (:meth:`build` from its settings).

    Attributes
    ----------
    dt : float
        Sample period [s].
    Ad, Bd, Dd : ndarray (4, 4), (4, 2), (4, 2)
        Discrete model (:func:`discretise`): state, voltage and acceleration inputs.
    Q, R : ndarray (4, 4)
        Process and measurement covariances.
    Kx : ndarray (4, 4)
        Steady-state first-stage Kalman gain; ``IK = I - Kx``, ``F = Ad IK``.
    Sinv : ndarray (4, 4)
        Inverse of the steady innovation covariance.
    modal : ModalForm
        ``F`` on its modes (the offline first stage).
    terms : ParameterTerms
        The parameter vector and its regressors.
    slow : bool
        The two-stage filter has a slow stage (a baseline window or a disturbance).
    lam_d : float
        Forgetting factor of the slow stage without a baseline window.
    hold_n : int
        Gate hold-off [samples].
    stick_n : int or None
        Stuck-axis gate (:meth:`axis_weights`): window [samples] over which an axis whose angle
        spans no more than ``stick_tol`` counts as held (by stiction, or at rest); None: off.
    stick_tol : ndarray (2,)
        Span of a held axis' angle [rad] (pitch, yaw).
    stick_load : float
        Acceleration the model must predict on a held axis for it to count as stuck [rad/s^2].
    A_rate, B_rate : ndarray (2, 4), (2, 2)
        The rate rows of the continuous model (the accelerations it predicts).
    info_ref : ndarray (2,)
        Information of a steady sample at the excitation knee, per motor.
    """

    dt: float
    Ad: np.ndarray
    Bd: np.ndarray
    Dd: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    Kx: np.ndarray
    Sinv: np.ndarray
    IK: np.ndarray
    F: np.ndarray
    modal: ModalForm
    terms: ParameterTerms
    slow: bool
    lam_d: float
    hold_n: int
    info_ref: np.ndarray
    # the settings of the per-sample rules below
    baseline: tuple | None
    gamma_memory: float
    spring_gain: float | None
    coulomb: np.ndarray
    breakaway: np.ndarray
    coulomb_speed: float
    pitch_stop: float | None
    saturation_gate: float | None
    stick_n: int | None = None
    stick_tol: np.ndarray | None = None
    stick_load: float = 0.0
    A_rate: np.ndarray | None = None
    B_rate: np.ndarray | None = None

    @classmethod
    def build(cls, f) -> FilterDesign:
        """The design of an :class:`~aero2sim.estimation.AugmentedKalmanFilter` ``f`` (its settings)."""
        dt = f.dt
        Ad, Bd, Dd, Q, R, Kx, Sinv, IK, F, modal = _first_stage(
            _key(f.A), _key(f.B), dt, _key(f.angle_noise), _key(f.rate_noise), float(f.accel_noise)
        )
        two_stage = f.method == "two-stage"
        slow = two_stage and (f.baseline is not None or f.disturbance)
        names = extra_names(
            model_calibration=f.baseline is not None and f.calibrate == "model" and two_stage,
            disturbance=f.disturbance,
            baseline=f.baseline is not None,
            has_motor=f.actuator.motor is not None,
            has_reaction=f.actuator.has_reaction,
            rig_terms=f.rig_terms,
        )
        terms = ParameterTerms.build(
            names,
            f.A,
            f.B,
            Bd,
            Dd,
            relative=slow and f.baseline is not None,
            gamma_prior_std=f.gamma_prior_std,
            calibration_prior=f.calibration_prior,
            offset_prior=f.offset_prior,
            friction_prior=f.friction_prior,
            friction_speed=f.coulomb_speed,
        )
        # information of a steady sample at excitation_knee volts, per motor
        Uss = np.linalg.solve(np.eye(4) - F, -Bd * f.excitation_knee)
        return cls(
            dt=dt,
            Ad=Ad,
            Bd=Bd,
            Dd=Dd,
            Q=Q,
            R=R,
            Kx=Kx,
            Sinv=Sinv,
            IK=IK,
            F=F,
            modal=modal,
            terms=terms,
            slow=slow,
            lam_d=1.0 - dt / f.disturbance_memory,
            hold_n=int(round(f.holdoff / dt)),
            info_ref=np.einsum("ip,ij,jp->p", Uss, Sinv, Uss),
            baseline=f.baseline,
            gamma_memory=f.gamma_memory,
            spring_gain=float(f.A[2, 0]) if f.spring == "sin" else None,
            coulomb=f.coulomb,
            breakaway=f.breakaway,
            coulomb_speed=f.coulomb_speed,
            pitch_stop=f.pitch_stop,
            saturation_gate=0.98 * f.actuator.v_max if f.gate_saturation else None,
            stick_n=max(2, int(round(f.stick_window / dt))) if f.stick_gate else None,
            stick_tol=f.stick_counts * 2 * np.pi / np.asarray(f.counts, float),
            stick_load=f.stick_load,
            A_rate=np.asarray(f.A, float)[2:].copy(),
            B_rate=np.asarray(f.B, float)[2:].copy(),
        )

    # ------------------------------------------------------------------ per-sample rules
    def known_accel(self, a: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Known accelerations (..., 2) [rad/s^2] over a sample: reaction ``a`` plus the spring's
        nonlinearity ``A[2,0] (sin(pitch) - pitch)`` at the measured pitch (``spring="sin"``) and the
        Coulomb friction at the measured rates ``y`` (..., 4)."""
        if self.spring_gain is None and not self.coulomb.any():
            return a
        out = a.copy()
        if self.spring_gain is not None:
            th = y[..., 0]
            out[..., 0] += self.spring_gain * (np.sin(th) - th)
        if self.coulomb.any():
            out -= coulomb_friction(y[..., 2:], self.coulomb, speed=self.coulomb_speed)
        return out

    def gated(self, u: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(runs, T) True where a sample must not update the fault estimate (mechanical stop,
        saturation), from voltages ``u`` (runs, T, 2) and measurements ``y`` (runs, T, 4)."""
        raw = np.zeros(y.shape[:2], bool)
        if self.pitch_stop is not None:
            raw |= np.abs(y[..., 0]) >= self.pitch_stop
        if self.saturation_gate is not None:
            raw |= np.any(np.abs(u) >= self.saturation_gate, axis=-1)
        return raw

    def model_acceleration(self, x: np.ndarray, g: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Pitch and yaw accelerations (..., 2) [rad/s^2] the nominal model predicts at state ``x``
        (..., 4) under thrust-equivalent voltages ``g`` (..., 2) and known accelerations ``a`` (..., 2)."""
        return x @ self.A_rate.T + g @ self.B_rate.T + a

    def stuck(self, q: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """(runs, T, 2) True where an axis is stuck: its angle ``q`` (runs, T, 2) spanned no more than
        ``stick_tol`` over the last ``stick_n`` samples (causal; the first samples compare with what
        there is) while the model's acceleration ``accel`` (runs, T, 2), averaged over the same
        samples, is at least ``stick_load``. Such an axis is held by something the model lacks
        (stiction): its rows say nothing of the thrust on it. An axis at rest where the model
        predicts rest is informative and not stuck."""
        if self.stick_n is None:
            return np.zeros(q.shape, bool)
        load = np.abs(causal_mean(accel, self.stick_n)) >= self.stick_load
        return (causal_span(q, self.stick_n) <= self.stick_tol) & load

    def axis_weights(self, stuck: np.ndarray) -> np.ndarray:
        """Per-axis weights (runs, T, 2) of the pitch and yaw measurement rows in the fault update:
        0 while an axis is stuck (``stuck``, :meth:`stuck`) and for the hold-off after, else 1."""
        return np.stack([holdoff(stuck[..., j], self.hold_n) for j in range(2)], -1)

    def hold(self, held: np.ndarray, y: np.ndarray, g: np.ndarray, ak: np.ndarray):
        """Karnopp's stick phase on held axes: ``(ak_held, holding)``.

        Where ``held`` (..., 2), the static friction (up to :attr:`breakaway`) opposes what the model
        says acts on the axis (:meth:`model_acceleration` at the measured state ``y`` under ``g``,
        ``ak``): ``ak_held = ak - clip(accel, -breakaway, breakaway)``; ``holding`` (..., 2) is True
        where it cancels it entirely (no parameter then moves the axis). ``(ak, None)`` where nothing is
        held or no breakaway is known."""
        if not held.any() or not self.breakaway.any():
            return ak, None
        acc = self.model_acceleration(y, g, ak)
        fric = np.where(held, np.clip(acc, -self.breakaway, self.breakaway), 0.0)
        return ak - fric, held & (np.abs(acc) < self.breakaway)

    @staticmethod
    def held_regressors(reg: np.ndarray, holding: np.ndarray | None) -> np.ndarray:
        """Sensitivity inputs ``reg`` (..., 4, cols) with the rows of a wholly held axis zeroed."""
        if holding is None:
            return reg
        return reg * (~holding[..., ROW_AXIS])[..., None]

    def forgetting(self, Mf: np.ndarray) -> np.ndarray:
        """Per-motor forgetting factors (..., 2) from the fast-stage information (..., 2, 2)."""
        rho = np.minimum(np.diagonal(Mf, axis1=-2, axis2=-1) / self.info_ref, 1.0)
        return 1.0 - (self.dt / self.gamma_memory) * rho

    def in_window(self, t) -> np.ndarray | bool:
        """True at times ``t`` [s after reset] inside the baseline window (False without one)."""
        if self.baseline is None:
            return False
        return (t >= self.baseline[0]) & (t < self.baseline[1])
