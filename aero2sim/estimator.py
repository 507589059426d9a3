"""Loss-of-effectiveness estimation: the paper's augmented-state Kalman filter (eq. 12-18).

The plant of eq. 9-11, ``x' = A x + B (1 - Gamma) u``, discretised exactly at the
control rate (zero-order hold: ``Ad = e^{A dt}``, ``Bd = int_0^dt e^{A s} ds B``)::

    x_{k+1} = Ad x_k + Bd u_k + N_k gamma,      N_k = -Bd diag(u_k)
    y_k     = x_k + v_k                          (C = I, all four states measured)

with the fault vector ``gamma = [gamma0, gamma1]`` a random walk. Two
implementations of the same model, one interface (:class:`AugmentedKalmanFilter`):

``method="two-stage"`` (default)
    The separate-bias form of the augmented filter (Friedland's two-stage
    filter): a steady-state Kalman filter for ``x`` that ignores ``gamma``, the
    sensitivity ``U_k = d x_pred / d gamma`` (``U_{k+1} = F U_k + N_k``), and a
    weighted least-squares estimate of ``gamma`` from the first stage's
    innovations ``r_k = U_k gamma + e_k`` with exponential forgetting (memory
    ``gamma_memory``). Every part but a 2x2 solve is a linear time-invariant
    filter of the inputs, so :meth:`~AugmentedKalmanFilter.run` evaluates a
    whole log with :func:`scipy.signal.lfilter` on the modes of ``F`` (thousands
    of times faster than real time); :meth:`~AugmentedKalmanFilter.step` does
    the identical recursion one sample at a time, batched over runs.
``method="augmented"``
    The 6-state filter exactly as eq. 12-18 print it (time-varying Riccati
    recursion on ``A^a_k = [[Ad, N_k], [0, I]]``), batched over runs with
    ``einsum``. Kept as the paper-faithful reference; slower.

Options beyond the paper (``docs/estimator.md`` compares them with numbers):
an actuator model (:class:`ActuatorModel`: saturation, the DC-motor ODE with its
current limit (:class:`DCMotor`), thrust ``~ Omega|Omega|``, rotor reaction
torques) so the filter sees the thrust the hardware makes; known accelerations
of the ``sin(pitch)`` spring and Coulomb friction; angles-only measurement; an
additive acceleration disturbance per axis estimated jointly; a healthy-baseline
window that calibrates the model and estimates gamma relative to it; gating at
the mechanical pitch stop and (optionally) in saturation.
:meth:`AugmentedKalmanFilter.for_model` configures all of it for one plant model.

Array convention: runs x time x signals, SI units, radians (``aero2sim``).
Timing convention (as in :func:`aero2sim.simulate.simulate`): ``u[:, k]`` is the
voltage applied over ``[t_k, t_{k+1})``; ``y[:, k]`` is measured at ``t_k``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import solve_discrete_are
from scipy.signal import lfilter

from ._validation import check_option, check_range
from .errors import ParameterError
from .friction import coulomb as coulomb_friction
from .linear import ACCEL_INPUT, LINEAR_MODELS, model_matrices, zoh
from .motor import DCMotor, thrust
from .params import CONTROL_RATE, PUBLISHED_A, PUBLISHED_B, HardwareParams

_DEFAULT = HardwareParams()

__all__ = [
    "METHODS",
    "EXTRA_TERMS",
    "MOTOR_TERMS",
    "CALIBRATIONS",
    "DCMotor",
    "ActuatorModel",
    "EstimatorResult",
    "AugmentedKalmanFilter",
    "measurement_noise",
    "discretise",
    "MODELS",
]

METHODS = ("two-stage", "augmented")
#: plant models :meth:`AugmentedKalmanFilter.for_model` knows (as :data:`aero2sim.simulate.MODELS`)
MODELS = LINEAR_MODELS
#: rate measurement SD standing for "not measured" (use_rates=False) [rad/s]
_IGNORED_RATE_SD = 1.0e3



def discretise(A, B, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Ad, Bd, Dd)``: :func:`aero2sim.linear.zoh` of the voltages and of pitch/yaw accelerations
    (``ACCEL_INPUT``) held over a sample, discretised together."""
    Ad, BD = zoh(A, np.hstack([np.asarray(B, float), ACCEL_INPUT]), dt)
    return Ad, BD[:, :2], BD[:, 2:]


# ----------------------------------------------------------------------------- helpers
def measurement_noise(counts=(_DEFAULT.pitch_counts, _DEFAULT.yaw_counts), tach_cutoff: float = 50.0,
                      dt: float = 1.0 / CONTROL_RATE) -> tuple[np.ndarray, np.ndarray]:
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


# ----------------------------------------------------------------------------- actuator
@dataclass(frozen=True)
class ActuatorModel:
    """What the filter assumes happens between the command and the torque.

    The linear model of the paper takes volts straight to torque. This model
    turns the voltage ``V`` applied over one sample into the *thrust-equivalent
    voltage* ``g`` (the voltage that would make the same thrust on the linear
    model) and into a known *reaction acceleration* from rotor-speed changes::

        V_sat    = clip(V, -v_max, v_max)
        Omega    : DC-motor ODE driven by V_sat           (``motor`` given), or
                   first-order lag towards speed_map(V_sat) (``lag``, a Wiener model)
        g        = thrust_map(Omega over the sample)
        a_react  = reaction * dOmega/dt  (rotor 0 -> yaw, rotor 1 -> pitch)

    The fault scales ``g`` (``(1 - gamma) g``), not the reaction term.
    With the defaults (no motor, ``speed_map = thrust_map = identity``,
    ``lag = 0``, ``reaction = 0``) ``g = V_sat``: the paper's model.

    Parameters
    ----------
    v_max : float
        Amplifier saturation [V].
    lag : float
        Rotor-speed time constant of the Wiener model [s] (0 = none); not
        used with ``motor``.
    speed_map, thrust_map : callable or None
        Vectorised maps V -> steady speed [rad/s] (Wiener model only) and
        speed -> thrust-equivalent voltage [V]; None = identity.
    reaction : (float, float)
        Reaction acceleration gains [rad/s^2 per rad/s^2 of rotor acceleration]:
        ``(yaw per rotor 0, pitch per rotor 1)``.
    motor : DCMotor, optional
        Integrate the rotor speed with the DC-motor ODE (current limit and
        drag included) instead of the Wiener model: what
        :meth:`hardware` uses, because the reaction torque ``Jr Omega'`` of a
        current-limited step is the largest single torque on the yaw axis.
    """

    v_max: float = 24.0
    lag: float = 0.0
    speed_map: Callable | None = None
    thrust_map: Callable | None = None
    reaction: tuple[float, float] = (0.0, 0.0)
    motor: DCMotor | None = None

    def __post_init__(self):
        check_range("v_max", self.v_max, 0.0, np.inf, inclusive=False)
        check_range("lag", self.lag, 0.0, 10.0)
        if len(tuple(self.reaction)) != 2:
            raise ParameterError(f"reaction must be two gains; got {self.reaction!r}")
        for name in ("speed_map", "thrust_map"):
            f = getattr(self, name)
            if f is not None and not callable(f):
                raise ParameterError(f"{name} must be callable or None; got {type(f).__name__}")
        if self.motor is not None:
            if not isinstance(self.motor, DCMotor):
                raise ParameterError(f"motor must be a DCMotor or None; got {type(self.motor).__name__}")
            if self.lag or self.speed_map is not None:
                raise ParameterError("give either motor (the DC-motor ODE) or lag/speed_map (a Wiener model), "
                                     "not both")

    @classmethod
    def hardware(cls, params: HardwareParams | None = None, *, wiener: bool = False) -> ActuatorModel:
        """The hardware plant's actuator (``docs/model.md`` §2): thrust ``~ Omega|Omega|``.

        The rotor speed follows the plant's DC-motor ODE (:class:`DCMotor`,
        current limit included), ``thrust_map`` is
        ``v_op (Omega/Omega_op)|Omega/Omega_op|`` (equal to the linear model at
        ``v_op``), and the reaction gains are ``sign(K) Jr / J`` of the rotor's
        drag reaction. ``wiener=True`` gives the older approximation: a
        first-order lag at the small-signal time constant towards
        :meth:`HardwareParams.steady_speed` (no current limit).
        """
        p = params or HardwareParams()
        w_op = p.omega_op
        v_op = p.v_op

        def speed_map(v, _p=p):
            return _p.steady_speed(v)

        def thrust_map(om, _w=w_op, _v=v_op):
            s = om / _w
            return _v * s * np.abs(s)

        react = (float(np.sign(p.Kyp) * p.Jr / p.Jy), float(np.sign(p.Kpy) * p.Jr / p.Jp))
        if wiener:
            return cls(v_max=p.v_max, lag=p.motor_time_constant, speed_map=speed_map, thrust_map=thrust_map,
                       reaction=react)
        return cls(v_max=p.v_max, thrust_map=thrust_map, reaction=react, motor=DCMotor.from_params(p))

    @property
    def is_linear(self) -> bool:
        """True if ``g = clip(V)`` and there is no reaction term."""
        return (self.lag == 0 and self.speed_map is None and self.thrust_map is None
                and self.motor is None and not any(self.reaction))

    @property
    def has_reaction(self) -> bool:
        """True if rotor accelerations make known reaction accelerations."""
        return bool(any(self.reaction))

    # -- internals: one sample (online) and whole records (offline) are the same algebra
    def _alpha_beta(self, dt: float) -> tuple[float, float]:
        if self.lag <= 0:
            return 0.0, 0.0
        a = float(np.exp(-dt / self.lag))
        return a, (self.lag / dt) * (1.0 - a)

    def _speed(self, v):
        v = np.clip(v, -self.v_max, self.v_max)
        return v if self.speed_map is None else np.asarray(self.speed_map(v), float)

    def _thrust(self, om):
        return om if self.thrust_map is None else np.asarray(self.thrust_map(om), float)

    def _react(self, dom):
        """(runs, [T,] 2) rotor accelerations -> (pitch, yaw) reaction accelerations."""
        ry, rp = self.reaction
        return np.stack([rp * dom[..., 1], ry * dom[..., 0]], -1)

    def step(self, om: np.ndarray, v: np.ndarray, dt: float):
        """Advance the speed state one sample: returns ``(om_next, g, a_react)``."""
        if self.motor is not None:
            vs = np.clip(v, -self.v_max, self.v_max)
            om_mid = om + 0.5 * dt * self.motor.rate(om, vs)
            om_next = om + dt * self.motor.rate(om_mid, vs)
            return om_next, self._thrust(om_mid), self._react((om_next - om) / dt)
        a, b = self._alpha_beta(dt)
        target = self._speed(v)
        om_next = target + (om - target) * a
        g = self._thrust(target + (om - target) * b)
        return om_next, g, self._react((om_next - om) / dt)

    def apply(self, v: np.ndarray, dt: float, om0: np.ndarray | None = None):
        """Whole records ``v`` (runs, T, 2) -> ``(g, a_react)``, both (runs, T, 2)."""
        if self.motor is not None:
            om, om_mid = self._motor_records(np.clip(v, -self.v_max, self.v_max), dt, om0)
            return self._thrust(om_mid), self._react(np.diff(om, axis=1) / dt)
        a, b = self._alpha_beta(dt)
        target = self._speed(v)
        if a == 0.0:
            om_start = np.concatenate([np.zeros_like(target[:, :1]) if om0 is None else om0[:, None],
                                       target[:, :-1]], 1)
            g = self._thrust(target)
            return g, self._react((target - om_start) / dt)
        z0 = np.zeros(target.shape[::2]) if om0 is None else np.asarray(om0, float)
        # om_{k+1} = a om_k + (1 - a) target_k,   om_0 = z0
        om_next = lfilter([1.0 - a], [1.0, -a], target, axis=1, zi=(a * z0)[:, None, :])[0]
        om = np.concatenate([z0[:, None, :], om_next[:, :-1]], 1)
        g = self._thrust(target + (om - target) * b)
        return g, self._react((om_next - om) / dt)

    # -- steady state (for accommodation in thrust space)
    def steady_thrust(self, v) -> np.ndarray:
        """Thrust-equivalent voltage [V] a constant voltage ``v`` [V] makes once the rotor has settled."""
        v = np.clip(np.asarray(v, float), -self.v_max, self.v_max)
        if self.motor is not None:
            return self._thrust(self.motor.steady_speed(v))
        return self._thrust(self._speed(v))

    @cached_property
    def _steady_table(self) -> tuple[np.ndarray, np.ndarray]:
        v = np.linspace(-self.v_max, self.v_max, 9601)
        return v, self.steady_thrust(v)

    def steady_voltage(self, g) -> np.ndarray:
        """Inverse of :meth:`steady_thrust`: the constant voltage [V] (within ``+-v_max``) whose
        settled thrust-equivalent voltage is ``g`` [V] (``+-v_max`` where ``g`` is out of reach)."""
        g = np.asarray(g, float)
        if self.is_linear:
            return np.clip(g, -self.v_max, self.v_max)
        v, gt = self._steady_table
        if not np.all(np.diff(gt) > 0):
            raise ParameterError("the actuator's steady thrust is not increasing in the voltage; "
                                 "it cannot be inverted")
        return np.interp(g, gt, v)

    #: parameters of :meth:`motor_sensitivities` (relative changes of each motor's constants)
    SENSITIVITY_PARAMETERS = ("km", "Jr")

    def _thrust_slope(self, om):
        """``d thrust_map / d Omega`` (central difference; thrust maps are smooth)."""
        if self.thrust_map is None:
            return np.ones_like(om)
        d = 1e-3 * (1.0 + np.abs(om))
        return (self._thrust(om + d) - self._thrust(om - d)) / (2 * d)

    def motor_sensitivities(self, v: np.ndarray, dt: float, om0=None):
        """Sensitivities of ``g`` and of each rotor's reaction to ``log km`` and ``log Jr`` of its motor.

        Parameters
        ----------
        v : ndarray (runs, T, 2)
            Applied voltages [V].
        dt : float
            Sample period [s].

        Returns
        -------
        dg : ndarray (runs, T, 2, 2)
            ``d g_i / d log theta`` [V] for motor ``i`` (axis 2) and parameter ``theta``
            in :attr:`SENSITIVITY_PARAMETERS` (axis 3).
        da : ndarray (runs, T, 2, 2)
            ``d a_i / d log theta`` [rad/s^2]: rotor ``i``'s reaction acceleration (on yaw
            for rotor 0, on pitch for rotor 1) with the gains of :attr:`reaction`.
        """
        return self._apply_with_sensitivities(v, dt, om0)[2:]

    def _apply_with_sensitivities(self, v, dt, om0=None):
        """:meth:`apply` and :meth:`motor_sensitivities` from one integration: ``(g, a, dg, da)``."""
        if self.motor is None:
            raise ParameterError("motor sensitivities need a DCMotor actuator (ActuatorModel(motor=...))")
        m = self.motor
        vs = np.clip(v, -self.v_max, self.v_max)
        om, om_mid = self._motor_records(vs, dt, om0)
        g, a = self._thrust(om_mid), self._react(np.diff(om, axis=1) / dt)
        o = om[:, :-1]
        h, hh = dt, 0.5 * dt
        _, d1, p1 = m.rate(o, vs, derivative=True, parameters=True)
        _, d2, p2 = m.rate(om_mid, vs, derivative=True, parameters=True)
        dphi = (1.0 + h * d2 * (1.0 + hh * d1))[..., None]  # (runs, T, 2, 1)
        drive = h * (p2 + d2[..., None] * hh * p1)
        n, T = v.shape[:2]
        sens = _tv_filter(np.broadcast_to(dphi, drive.shape).reshape(n, T, 4), drive.reshape(n, T, 4),
                          np.zeros((n, 4))).reshape(n, T, 2, 2)  # s_{k+1}
        s_k = np.concatenate([np.zeros((n, 1, 2, 2)), sens[:, :-1]], 1)
        s_mid = s_k + hh * (d1[..., None] * s_k + p1)
        dg = self._thrust_slope(om_mid)[..., None] * s_mid
        gains = np.array([self.reaction[0], self.reaction[1]])[:, None]  # rotor 0 -> yaw, rotor 1 -> pitch
        da = gains * (sens - s_k) / dt
        return g, a, dg, da

    def step_sensitivities(self, om: np.ndarray, s: np.ndarray, v: np.ndarray, dt: float):
        """One sample of :meth:`motor_sensitivities`: ``(s_next, dg, da)`` from speed ``om`` (runs, 2)
        and sensitivities ``s`` (runs, 2, 2) at the start of the sample."""
        m = self.motor
        vs = np.clip(v, -self.v_max, self.v_max)
        hh = 0.5 * dt
        f1, d1, p1 = m.rate(om, vs, derivative=True, parameters=True)
        om_mid = om + hh * f1
        _, d2, p2 = m.rate(om_mid, vs, derivative=True, parameters=True)
        s_mid = s + hh * (d1[..., None] * s + p1)
        s_next = s + dt * (d2[..., None] * s_mid + p2)
        dg = self._thrust_slope(om_mid)[..., None] * s_mid
        gains = np.array([self.reaction[0], self.reaction[1]])[:, None]
        return s_next, dg, gains * (s_next - s) / dt

    def _motor_records(self, v: np.ndarray, dt: float, om0, tol: float = 1e-6, max_iter: int = 30):
        """Rotor speeds ``om`` (runs, T+1, 2) and sample midpoints (runs, T, 2) of the motor ODE.

        The sequential midpoint recursion ``om_{k+1} = Phi(om_k, v_k)`` solved for
        the whole record at once by Newton's method on the trajectory (waveform
        Newton): each iteration linearises ``Phi`` along the current guess and
        solves the linear time-varying recursion ``d_{k+1} = Phi'_k d_k + e_k``
        in closed form (:func:`_tv_filter`). The motor is strongly contracting
        (``Phi' ~ 0.9``) and Newton's error squares each iteration: 3-5 iterations
        reach a last correction below ``tol`` [rad/s], leaving an error below 1e-10
        rad/s; a record that does not converge is integrated sample by sample.
        """
        m = self.motor
        n, T, _ = v.shape
        z0 = np.zeros((n, 2)) if om0 is None else np.asarray(om0, float)
        # first guess: each sample's steady speed (back-EMF and drag, no current limit) through the
        # small-signal lag at the record's mean speed (a Wiener model of the motor)
        a_ = m.km * m.km / m.Rm
        b_ = m.km * np.abs(v) / m.Rm
        steady = np.sign(v) * 2 * b_ / (a_ + np.sqrt(a_ * a_ + 4 * m.drag * b_))
        tau = m.Jr / (a_ + 2.0 * m.drag * float(np.mean(np.abs(steady))))
        alpha = float(np.exp(-dt / tau))
        guess = lfilter([1.0 - alpha], [1.0, -alpha], steady, axis=1, zi=(alpha * z0)[:, None, :])[0]
        om = np.concatenate([z0[:, None], guess], 1)
        h, hh = dt, 0.5 * dt
        for _ in range(max_iter):
            o = om[:, :-1]
            f1, d1 = m.rate(o, v, derivative=True)
            om_mid = o + hh * f1
            f2, d2 = m.rate(om_mid, v, derivative=True)
            dphi = 1.0 + h * d2 * (1.0 + hh * d1)
            if np.any(dphi <= 0.0):
                break  # not contracting (an unusual motor): fall back to the plain recursion
            delta = _tv_filter(dphi, o + h * f2 - om[:, 1:], np.zeros((n, 2)))
            om[:, 1:] += delta
            if np.abs(delta).max() <= tol:  # quadratic convergence: the error left is ~ tol^2 / scale
                o = om[:, :-1]
                return om, o + hh * m.rate(o, v)
        om = np.empty((n, T + 1, 2))
        om[:, 0] = z0
        mid = np.empty((n, T, 2))
        for k in range(T):
            o = om[:, k]
            mid[:, k] = o + hh * m.rate(o, v[:, k])
            om[:, k + 1] = o + h * m.rate(mid[:, k], v[:, k])
        return om, mid


# ----------------------------------------------------------------------------- result
@dataclass
class EstimatorResult:
    """Output of :meth:`AugmentedKalmanFilter.run` (runs x time x signals).

    Attributes
    ----------
    gamma_hat : ndarray (runs, T, 2)
        Loss-of-effectiveness estimates in [0, 1] (relative to the baseline
        effectiveness if a baseline window was given).
    gamma_raw : ndarray (runs, T, 2)
        Unclipped estimates relative to the model.
    gamma_std : ndarray (runs, T, 2)
        Standard deviation of ``gamma_raw`` the filter reports (its own belief).
    state_hat : ndarray (runs, T, 4)
        Filtered ``[pitch, yaw, pitch_rate, yaw_rate]`` [rad, rad/s].
    innovation : ndarray (runs, T, 4)
        ``y_k - x_hat_{k|k-1}`` with the parameter estimate of ``k-1`` [rad, rad/s].
    weight : ndarray (runs, T)
        Weight of each sample in the fault update: 0 where gated out, else 1.
    extras : ndarray (runs, T, e)
        Slow-stage extra parameters, named by ``extra_names`` (empty if none).
    baseline : ndarray (runs, 2) or None
        Healthy effectiveness ``c`` per motor fitted in the baseline window.
    extra_names : tuple of str
        Names of the ``extras`` columns (:data:`EXTRA_TERMS`).
    dt : float
        Sample period [s].
    """

    gamma_hat: np.ndarray
    gamma_raw: np.ndarray
    gamma_std: np.ndarray
    state_hat: np.ndarray
    innovation: np.ndarray
    weight: np.ndarray
    extras: np.ndarray
    baseline: np.ndarray | None = None
    extra_names: tuple = ()
    dt: float = 1.0 / CONTROL_RATE

    @property
    def t(self) -> np.ndarray:
        """Sample times [s], shape (T,)."""
        return np.arange(self.gamma_hat.shape[-2]) * self.dt

    @property
    def final(self) -> np.ndarray:
        """Last estimate per run and motor, shape (runs, 2) (or (2,))."""
        return self.gamma_hat[..., -1, :]

    @property
    def disturbance(self) -> np.ndarray | None:
        """Estimated additive pitch/yaw accelerations [rad/s^2] (..., T, 2), if estimated."""
        if "d_pitch" not in self.extra_names:
            return None
        i = self.extra_names.index("d_pitch")
        return self.extras[..., [i, i + 1]]


# ----------------------------------------------------------------------------- filter
#: Extra parameters the slow stage can estimate besides gamma: name -> (axis the
#: acceleration acts on, regressor signal). Signals: g0/g1 thrust-equivalent
#: voltages, x0..x3 filtered states, "one" a constant, r0/r1 the actuator's
#: reaction accelerations of pitch / yaw (the react_* terms are used only when
#: the actuator has reaction torques).
EXTRA_TERMS = {
    "b_pitch_u1": (0, "g1"),  # pitch acceleration per volt of motor 1 (B[2, 1] error)
    "b_yaw_u0": (1, "g0"),  # yaw acceleration per volt of motor 0 (B[3, 0] error)
    "a_pitch_angle": (0, "x0"),  # A[2, 0] error (stiffness / gravity)
    "a_pitch_rate": (0, "x2"),  # A[2, 2] error (pitch damping)
    "a_yaw_rate": (1, "x3"),  # A[3, 3] error (yaw damping)
    "d_pitch": (0, "one"),  # additive pitch acceleration [rad/s^2]
    "d_yaw": (1, "one"),  # additive yaw acceleration [rad/s^2]
    "react_pitch": (0, "r0"),  # relative error of rotor 1's reaction torque on pitch (Jr/Jp)
    "react_yaw": (1, "r1"),  # relative error of rotor 0's reaction torque on yaw (Jr/Jy)
}
#: Motor constants the ``model`` calibration fits when the actuator integrates the
#: DC-motor ODE: name -> (motor, parameter of :meth:`ActuatorModel.motor_sensitivities`); each a
#: relative error acting through the motor's thrust and its rotor's reaction torque.
MOTOR_TERMS = {"km0": (0, 0), "km1": (1, 0), "Jr0": (0, 1), "Jr1": (1, 1)}
SPRINGS = ("linear", "sin")
#: constructor defaults of :meth:`AugmentedKalmanFilter.for_model` on the hardware model (besides the
#: plant's own constants): a longer fault memory, measured in docs/estimator.md section 6
_HARDWARE_DEFAULTS: dict = {"gamma_memory": 3.0}
CALIBRATIONS = ("model", "gain")


@dataclass
class _Online:
    """Recursion state of one batch (see :meth:`AugmentedKalmanFilter.reset`)."""

    n: int
    k: int = 0
    om: np.ndarray | None = None  # actuator speed state (runs, 2)
    msens: np.ndarray | None = None  # motor speed sensitivities to log km, log Jr (runs, 2, 2)
    y_prev: np.ndarray | None = None  # last measurement (runs, 4) (for the spring correction)
    x: np.ndarray | None = None  # first-stage filtered state (runs, 4) / augmented state
    V: np.ndarray | None = None  # sensitivity d x_filt / d theta (runs, 4, p)
    lam_f: np.ndarray | None = None  # fast-stage information (runs, 2, 2)
    lam_s: np.ndarray | None = None  # slow-stage information (runs, p, p)
    xi_s: np.ndarray | None = None
    theta: np.ndarray | None = None  # whole parameter vector in the nominal basis (runs, p)
    gam: np.ndarray | None = None  # fast-stage gamma (relative to the baseline in relative mode) (runs, 2)
    P: np.ndarray | None = None  # augmented covariance
    since_gate: np.ndarray | None = None  # samples since the gate was last closed
    base_sum: np.ndarray | None = None  # augmented method: sum of 1 - gamma over the window
    base_n: int = 0
    th_s: np.ndarray | None = None  # last slow-stage solution (runs, p)


class AugmentedKalmanFilter:
    """Batched estimator of the loss of effectiveness of both rotors (paper eq. 12-18).

    Parameters
    ----------
    A : array_like (4, 4), optional
        Continuous state matrix of the model (default: the paper's published A);
        :func:`model_matrices` gives those of the other plant models.
    B : array_like (4, 2), optional
        Continuous input matrix (default: the published B).
    dt : float
        Control period [s] (default 1/500).
    method : {"two-stage", "augmented"}
        Implementation (module docstring). Same model; ``"two-stage"`` is fast
        and has every option; ``"augmented"`` is eq. 12-18 literally (no
        ``baseline`` model calibration).
    accel_noise : float
        Process noise: SD of an unmodelled pitch/yaw acceleration held over each
        sample [rad/s^2], ``Q_x = accel_noise^2 Dd Dd^T``. Default 0.03 (about
        6 % of the acceleration 24 V on motor 0 makes): the first stage then
        trusts the model over ~0.2 s, long enough to integrate the fault's
        effect well above the encoder resolution, short enough to follow an
        abrupt fault within ~0.3 s (``docs/estimator.md`` has the trade-off).
    angle_noise : float or (float, float)
        Measurement SD of the angles [rad]. Default 1.5e-3, 2.4x (pitch) and
        3.4x (yaw) the white quantisation value of :func:`measurement_noise`:
        quantisation error is not white at the slow speeds of a hold, and in
        closed loop it reaches the input through the feedback, which biases the
        fault estimate at reference steps; the inflated value keeps healthy
        runs below 0.1 (``docs/estimator.md``).
    rate_noise : float or (float, float), optional
        Measurement SD of the rates [rad/s]; default from the encoder
        resolution and tachometer cutoff (:func:`measurement_noise`): 0.020 /
        0.014 rad/s for pitch / yaw at 5 Hz.
    counts : (int, int)
        Pitch / yaw encoder counts per revolution (for the default rate noise).
    tach_cutoff : float, optional
        Software-tachometer cutoff [Hz] (for the default rate noise); default
        the plant's, :attr:`HardwareParams.tach_cutoff` (5 Hz).
    use_rates : bool
        Use the measured rates (default). False: angles only (the rates get an
        SD of 1e3 rad/s): a software tachometer's rate is a lagged, filtered
        difference of the encoder angle, so it brings no information the angle
        does not, only a lag the model does not have (``for_model("hardware")``).
    spring : {"linear", "sin"}
        Pitch spring ``A[2,0] pitch`` (the paper's) or ``A[2,0] sin(pitch)``
        (gravity on the centre-of-mass offset; the hardware plant's), the
        difference fed as a known acceleration at the measured pitch.
    coulomb : float or (float, float)
        Coulomb friction as accelerations [rad/s^2] (``C/J`` per axis), fed as
        the known ``-coulomb sat(rate/coulomb_speed)`` at the measured rates.
        Default 0 (none).
    coulomb_speed : float
        Rate over which the friction reaches its full value [rad/s] (default 0.02).
    gamma_memory : float
        ``"two-stage"``: time constant of the exponential forgetting of the fault
        estimate [s] (forgetting factor ``1 - dt/gamma_memory``), equivalent to
        the random walk of gamma. Default 1.5 s: fast enough to detect an abrupt
        0.7 fault in < 0.5 s (Fig. 7); ``for_model("hardware")`` uses 3 s, quieter
        under +-10 % model error.
    gamma_noise : float
        ``"augmented"``: SD of the random-walk increment of gamma per sqrt(s)
        (``Q_gamma = gamma_noise^2 dt``, scaled by excitation). Default 0.02.
    gamma_prior_std : float
        Prior SD of gamma around 0 at reset; also the bound on the estimate's SD
        when a motor is not excited (the covariance bound). Default 1.
    disturbance : bool
        Also estimate an additive acceleration per axis in the slow stage
        (memory ``disturbance_memory``; within the ``baseline`` window if given).
    disturbance_memory : float
        Memory of the slow stage without a baseline window [s] (default 20 s,
        spanning sign changes of the inputs so ``d`` and ``gamma u`` separate).
    actuator : ActuatorModel, optional
        Default: the paper's (``g = clip(V, +-24)``). ``ActuatorModel.hardware()``
        for the hardware plant or a real rig.
    baseline : (float, float), optional
        Window ``(t0, t1)`` [s after reset] assumed healthy. The slow stage fits
        the model there (``calibrate``) and each motor's effectiveness
        ``c = 1 - gamma``; from then on the calibration is frozen and gamma is
        estimated *relative to the calibrated healthy rig*: it scales each
        rotor's calibrated effect (``c_i`` times its column of ``B`` plus the
        corrections driven by its thrust). A gain error of the model is
        otherwise indistinguishable from a fault.
    calibrate : {"model", "gain"}
        What the baseline window fits: ``"gain"`` only ``c``; ``"model"`` also
        the cross-coupling gains, stiffness, both dampings, an offset per axis,
        the rotor reaction gains (:data:`EXTRA_TERMS`) and, with a DC-motor
        actuator, each motor's ``km`` and ``Jr`` (:data:`MOTOR_TERMS`). Needs
        excitation (a reference step) in the window; unexcited terms stay at
        their prior (zero correction).
    pitch_stop : float or None
        Gate the fault update while ``|pitch| >= pitch_stop`` [rad] (the rig's
        mechanical stop is at 1.72 rad); default 1.62. None disables.
    gate_saturation : bool
        Also gate while either command is within 2 % of ``actuator.v_max``.
    holdoff : float
        Keep the gate closed this long after its cause ends [s] (default 0.3).
    calibration_prior : float
        Prior SD of each calibrated A/B correction relative to its nominal
        entry (default 0.1: the model is believed to within ~10 %).
    offset_prior : float
        Prior SD of the calibrated offsets ``d`` [rad/s^2] (default 0.003,
        about 2 % of the acceleration 8 V makes on pitch): offsets are nearly
        collinear with ``gamma u`` and the stiffness at steady state, so they
        are only allowed where the data insist.
    excitation_knee : float
        Forgetting follows excitation [V]: a sample forgets old information on
        motor ``i`` in proportion to the information it brings, relative to a
        steady sample at ``excitation_knee`` volts (at most 1). An unexcited
        motor therefore neither forgets nor learns: its estimate and its
        uncertainty hold (the random walk of gamma is scaled by excitation).
        Default 0.3 V (the back rotor holds the yaw at about 1.2 V).

    Attributes
    ----------
    Ad_, Bd_, Dd_ : ndarray
        Discrete model (:func:`discretise`).
    Kx_ : ndarray (4, 4)
        Steady-state first-stage Kalman gain.
    Q_, R_ : ndarray (4, 4)
        Process and measurement covariances.
    extra_names_ : tuple of str
        Names of the slow stage's extra parameters.

    Notes
    -----
    The fault of motor ``i`` is observable only while ``u_i != 0``; otherwise its
    information does not grow, the estimate holds, and its reported SD grows up
    to ``gamma_prior_std``. :meth:`for_model` builds the filter for a plant
    model. See ``docs/estimator.md``.
    """

    def __init__(self, A=None, B=None, dt: float = 1.0 / CONTROL_RATE, *, method: str = "two-stage",
                 accel_noise: float = 0.03, angle_noise=1.5e-3, rate_noise=None,
                 counts=(_DEFAULT.pitch_counts, _DEFAULT.yaw_counts),
                 tach_cutoff: float | None = None, use_rates: bool = True, spring: str = "linear",
                 coulomb=(0.0, 0.0), coulomb_speed: float = 0.02, 
                 gamma_memory: float = 1.5, gamma_noise: float = 0.02,
                 gamma_prior_std: float = 1.0, disturbance: bool = False, disturbance_memory: float = 20.0,
                 actuator: ActuatorModel | None = None, baseline=None, calibrate: str = "model",
                 pitch_stop: float | None = 1.62, gate_saturation: bool = False, holdoff: float = 0.3,
                 excitation_knee: float = 0.3, calibration_prior: float = 0.1, offset_prior: float = 0.003):
        self.method = check_option("method", method, METHODS)
        A = PUBLISHED_A if A is None else A
        B = PUBLISHED_B if B is None else B
        self.A = _matrix("A", A, (4, 4))
        self.B = _matrix("B", B, (4, 2))
        self.dt = float(check_range("dt", dt, 0.0, 1.0, inclusive=False))
        self.accel_noise = float(check_range("accel_noise", accel_noise, 0.0, np.inf, inclusive=False))
        self.gamma_memory = float(check_range("gamma_memory", gamma_memory, 2 * self.dt, np.inf))
        self.gamma_noise = float(check_range("gamma_noise", gamma_noise, 0.0, np.inf))
        self.gamma_prior_std = float(check_range("gamma_prior_std", gamma_prior_std, 0.0, np.inf,
                                                 inclusive=False))
        self.disturbance = bool(disturbance)
        self.disturbance_memory = float(check_range("disturbance_memory", disturbance_memory, self.dt, np.inf))
        if actuator is not None and not isinstance(actuator, ActuatorModel):
            raise ParameterError(f"actuator must be an ActuatorModel or None; got {type(actuator).__name__}")
        self.actuator = actuator or ActuatorModel()
        if baseline is not None:
            b = check_range("baseline", baseline, 0.0, np.inf)
            if b.shape != (2,) or not b[1] > b[0]:
                raise ParameterError(f"baseline must be a window (t0, t1) with t1 > t0 >= 0; got {baseline!r}")
            baseline = (float(b[0]), float(b[1]))
        self.baseline = baseline
        self.calibrate = check_option("calibrate", calibrate, CALIBRATIONS)
        self.pitch_stop = None if pitch_stop is None else float(
            check_range("pitch_stop", pitch_stop, 0.0, np.inf, inclusive=False))
        self.gate_saturation = bool(gate_saturation)
        self.holdoff = float(check_range("holdoff", holdoff, 0.0, np.inf))
        self.excitation_knee = float(check_range("excitation_knee", excitation_knee, 0.0, np.inf,
                                                 inclusive=False))
        self.calibration_prior = float(check_range("calibration_prior", calibration_prior, 0.0, np.inf,
                                                   inclusive=False))
        self.offset_prior = float(check_range("offset_prior", offset_prior, 0.0, np.inf, inclusive=False))
        if self.method == "augmented" and baseline is not None and calibrate == "model":
            raise ParameterError("method='augmented' supports only calibrate='gain' with a baseline window; "
                                 "use method='two-stage' for calibrate='model'")
        self.tach_cutoff = float(check_range("tach_cutoff", HardwareParams().tach_cutoff if tach_cutoff is None
                                             else tach_cutoff, 0.0, np.inf, inclusive=False))
        self.use_rates = bool(use_rates)
        self.spring = check_option("spring", spring, SPRINGS)
        self.coulomb = _pair("coulomb", coulomb, positive=False)
        self.coulomb_speed = float(check_range("coulomb_speed", coulomb_speed, 0.0, np.inf, inclusive=False))
        a_sd, r_sd = measurement_noise(counts, self.tach_cutoff, self.dt)
        self.angle_noise = _pair("angle_noise", a_sd if angle_noise is None else angle_noise)  # None: white value
        if not self.use_rates:
            if rate_noise is not None:
                raise ParameterError("rate_noise has no effect with use_rates=False; give one of them")
            r_sd = np.full(2, _IGNORED_RATE_SD)
        self.rate_noise = _pair("rate_noise", r_sd if rate_noise is None else rate_noise)
        self._design()
        self._st: _Online | None = None

    @classmethod
    def for_model(cls, model: str = "paper", params: HardwareParams | None = None,
                  **overrides) -> AugmentedKalmanFilter:
        """The estimator configured for one plant model (what ``aero2 simulate`` / ``diagnose`` use).

        Parameters
        ----------
        model : {"paper", "table1", "hardware"}
            ``paper`` / ``table1``: the linear model (:func:`model_matrices`),
            actuator ``g = clip(V)``, measured rates used (the simulator's
            paper-type plants measure the exact states). ``hardware``: the
            linearised body of ``params`` with the known nonlinearities of the
            hardware plant and of a real rig (``docs/estimator.md`` §5):
            DC-motor rotor speeds with the current limit, thrust
            ``~ Omega|Omega|``, rotor reaction torques
            (:meth:`ActuatorModel.hardware`), the ``sin(pitch)`` spring, and
            the angles only (``use_rates=False``: a software tachometer's rate
            is a lagged function of the encoder angle, no extra information).
        params : HardwareParams, optional
            Rig constants (e.g. from ``aero2 calibrate``); ``hardware`` only.
        **overrides
            Any constructor argument (e.g. ``baseline=(0, 10)``).

        Returns
        -------
        AugmentedKalmanFilter
        """
        check_option("model", model, MODELS)
        if params is not None and not isinstance(params, HardwareParams):
            raise ParameterError(f"params must be a HardwareParams or None; got {type(params).__name__}")
        A, B = model_matrices(model, params)
        kw: dict = {"A": A, "B": B}
        p = params or HardwareParams()
        if model == "hardware":
            kw.update(actuator=ActuatorModel.hardware(p), use_rates=False, spring="sin",
                      coulomb=(p.coulomb_pitch / p.Jp, p.coulomb_yaw / p.Jy),
                      counts=(p.pitch_counts, p.yaw_counts), tach_cutoff=p.tach_cutoff,
                      **_HARDWARE_DEFAULTS)
        else:
            kw.update(actuator=ActuatorModel(v_max=p.v_max))
        kw.update(overrides)
        return cls(**kw)

    # ------------------------------------------------------------------ design
    def _design(self) -> None:
        dt = self.dt
        self.Ad_, self.Bd_, self.Dd_ = discretise(self.A, self.B, dt)
        R = np.diag(np.r_[self.angle_noise, self.rate_noise] ** 2)
        Q = self.accel_noise**2 * self.Dd_ @ self.Dd_.T + 1e-14 * np.eye(4)
        self.R_, self.Q_ = R, Q
        P = solve_discrete_are(self.Ad_.T, np.eye(4), Q, R)  # a-priori steady covariance
        S = P + R
        self.Kx_ = np.linalg.solve(S, P).T  # P S^-1 (both symmetric)
        self.Sinv_ = np.linalg.inv(S)
        self.IK_ = np.eye(4) - self.Kx_
        self.F_ = self.Ad_ @ self.IK_
        mu, W = np.linalg.eig(self.F_)
        if np.any(np.abs(mu) >= 1.0) or np.linalg.cond(W) > 1e8:
            raise ParameterError("accel_noise/angle_noise/rate_noise give a first-stage filter that is "
                                 "unstable or not diagonalisable; change them")
        self.mu_, self.W_, self.Winv_ = mu, W, np.linalg.inv(W)
        # modes to filter: real ones, and one of each complex-conjugate pair (doubled)
        keep, scale, used = [], [], set()
        for i, m in enumerate(mu):
            if i in used:
                continue
            if abs(m.imag) < 1e-12 * max(abs(m), 1e-300):
                keep.append(i), scale.append(1.0)
                continue
            j = min((j for j in range(4) if j != i and j not in used), key=lambda j: abs(mu[j] - np.conj(m)))
            used.update((i, j))
            keep.append(i), scale.append(2.0)
        self.modes_ = (np.array(keep), np.array(scale))
        # the same in real arithmetic: projection rows P (m, 4), reconstruction Q (4, m), filter blocks
        P, Q, blocks = [], [], []
        for i, sc in zip(keep, scale):
            v, wv = self.Winv_[i], self.W_[:, i]
            if sc == 1.0:
                blocks.append(("real", (len(P),), complex(mu[i])))
                P.append(v.real)
                Q.append(wv.real)
            else:  # s = 2 Re(w z) = 2 (w_r z_r - w_i z_i)
                blocks.append(("pair", (len(P), len(P) + 1), complex(mu[i])))
                P += [v.real, v.imag]
                Q += [2 * wv.real, -2 * wv.imag]
        self.modal_P_, self.modal_Q_ = np.array(P), np.array(Q).T.copy()
        self.modal_blocks_ = tuple(blocks)
        self.lam_d_ = 1.0 - dt / self.disturbance_memory
        # slow-stage extras
        names = []
        if self.baseline is not None and self.calibrate == "model" and self.method == "two-stage":
            names += [k for k in EXTRA_TERMS if not k.startswith("react_") or self.actuator.has_reaction]
        elif self.disturbance:
            names += ["d_pitch", "d_yaw"]
        if names and self.baseline is not None and self.actuator.motor is not None:
            names += list(MOTOR_TERMS)  # the motor's constants, through the ODE's sensitivities
        self.extra_names_ = tuple(names)
        self.slow_ = self.method == "two-stage" and (self.baseline is not None or self.disturbance)
        self.p_ = 2 + len(names)
        # regressor terms: U column, direction (4,) and signal; a parameter's column is the sum of its
        # terms. Motor constants act through two terms (thrust and reaction); the thrust term also
        # gets a "shadow" column of its own (after the p parameter columns) so the fault can scale it.
        terms = [(0, -self.Bd_[:, 0], "g0"), (1, -self.Bd_[:, 1], "g1")]
        prior = [self.gamma_prior_std**-2] * 2
        rotor_parts: tuple[list, list] = ([], [])  # per rotor: (parameter index, U column) pairs
        b_scale = np.abs(self.B[2:]).max()
        shadow = self.p_
        for j, name in enumerate(names, start=2):
            if name in MOTOR_TERMS:
                i, q = MOTOR_TERMS[name]
                terms.append((j, self.Bd_[:, i], f"dg{i}{q}"))
                terms.append((j, self.Dd_[:, 1 - i], f"da{i}{q}"))  # rotor 0 reacts on yaw, rotor 1 on pitch
                terms.append((shadow, self.Bd_[:, i], f"dg{i}{q}"))
                rotor_parts[i].append((j, shadow))
                shadow += 1
                prior.append(self.calibration_prior ** -2)
                continue
            axis, sg = EXTRA_TERMS[name]
            terms.append((j, self.Dd_[:, axis], sg))
            nominal = {"b_pitch_u1": self.B[2, 1], "b_yaw_u0": self.B[3, 0], "a_pitch_angle": self.A[2, 0],
                       "a_pitch_rate": self.A[2, 2], "a_yaw_rate": self.A[3, 3]}.get(name)
            if name.startswith("d_"):
                sd = self.offset_prior
            elif name.startswith("react_"):  # relative already
                sd = self.calibration_prior
            else:  # relative to the nominal entry (or to the largest input gain if it is zero)
                sd = self.calibration_prior * (abs(nominal) if nominal else 0.1 * b_scale)
            prior.append(max(sd, 1e-9) ** -2)
            if sg in ("g0", "g1"):  # a correction of a rotor's thrust effect: the fault scales it too
                rotor_parts[int(sg[1])].append((j, j))
        self.terms_ = tuple(terms)
        self.n_cols_ = shadow
        self.sig_ = tuple(dict.fromkeys(t[2] for t in terms))
        # relative mode (a baseline window): the fault scales each rotor's *calibrated* effect, i.e.
        # its column of B (times the window's effectiveness) plus the calibrated corrections driven
        # by that rotor's thrust
        self.relative_ = self.slow_ and self.baseline is not None
        self.rotor_parts_ = tuple(tuple(r) if self.relative_ else () for r in rotor_parts)
        self.needs_sensitivities_ = any(t[2].startswith("d") and t[2][1] in "ga" for t in terms)
        self.prior_ = np.diag(prior)
        self.hold_n_ = int(round(self.holdoff / dt))
        # information of a steady sample at excitation_knee volts, per motor
        Uss = np.linalg.solve(np.eye(4) - self.F_, -self.Bd_ * self.excitation_knee)
        self.info_ref_ = np.einsum("ip,ij,jp->p", Uss, self.Sinv_, Uss)

    def _regressors(self, g, xf, a, sens=None) -> np.ndarray:
        """Inputs ``sum_terms direction * signal`` (..., 4, n_cols) of the sensitivity recursion.

        From thrust-equivalent volts ``g`` (..., 2), filtered states ``xf`` (..., 4), reaction
        accelerations ``a`` (..., 2) and, for the motor terms, the actuator's sensitivities
        ``sens = (dg, da)`` (..., 2, 2) each.
        """
        sig = {}
        for sname in self.sig_:
            if sname == "one":
                v = np.ones(g.shape[:-1])
            elif sname[0] == "g":
                v = g[..., int(sname[1])]
            elif sname[0] == "r":
                v = a[..., int(sname[1])]
            elif sname[0] == "d":  # dg{i}{q} / da{i}{q}: motor sensitivities
                v = sens[0 if sname[1] == "g" else 1][..., int(sname[2]), int(sname[3])]
            else:
                v = xf[..., int(sname[1])]
            sig[sname] = v
        cols: list = [None] * self.n_cols_
        for col, direction, sname in self.terms_:
            term = sig[sname][..., None] * direction
            cols[col] = term if cols[col] is None else cols[col] + term
        return np.stack(cols, -1)

    def _known_accel(self, a: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Known accelerations (..., 2) [rad/s^2] over a sample: reaction ``a`` plus the spring's
        nonlinearity ``A[2,0] (sin(pitch) - pitch)`` at the measured pitch (``spring="sin"``)."""
        if self.spring == "linear" and not self.coulomb.any():
            return a
        out = a.copy()
        if self.spring == "sin":
            th = y[..., 0]
            out[..., 0] += self.A[2, 0] * (np.sin(th) - th)
        if self.coulomb.any():
            out -= self.coulomb * np.clip(y[..., 2:] * (1.0 / self.coulomb_speed), -1.0, 1.0)
        return out

    def _window(self, t) -> np.ndarray | bool:
        if self.baseline is None:
            return False
        return (t >= self.baseline[0]) & (t < self.baseline[1])

    # ------------------------------------------------------------------ online
    def reset(self, n_runs: int) -> None:
        """Start a new batch of ``n_runs`` runs (the next :meth:`step` initialises from ``y``)."""
        if isinstance(n_runs, bool) or not isinstance(n_runs, (int, np.integer)) or n_runs < 1:
            raise ParameterError(f"n_runs must be a positive integer; got {n_runs!r}")
        self._st = _Online(n=int(n_runs))

    def step(self, u_prev, y) -> np.ndarray:
        """One sample: predict with ``u_prev``, correct with ``y``.

        Parameters
        ----------
        u_prev : array_like (runs, 2)
            Voltages applied over the last period [V] (post-accommodation,
            post-saturation; ignored on the first call after :meth:`reset`).
        y : array_like (runs, 4)
            Measured ``[pitch, yaw, pitch_rate, yaw_rate]`` [rad, rad/s].

        Returns
        -------
        gamma_hat : ndarray (runs, 2)
            Current estimates in [0, 1]. Also set by the call: ``gamma_raw_``,
            ``gamma_std_``, ``state_hat_``, ``innovation_``, ``weight_``,
            ``extras_`` (runs, len(extra_names_)) and ``baseline_`` (runs, 2).
        """
        st = self._st
        if st is None:
            raise ParameterError("call reset(n_runs) before step()")
        u_prev = _batch("u_prev", u_prev, st.n, 2)
        y = _batch("y", y, st.n, 4)
        if self.method == "two-stage":
            gam, raw, std, xhat, innov, w, extras, c = self._step_two_stage(st, u_prev, y)
            out = np.clip(gam, 0.0, 1.0) if self.relative_ else _relative(raw, None)
        else:
            raw, std, xhat, innov, w, extras, c = self._step_augmented(st, u_prev, y)
            out = _relative(raw, c)
        self.gamma_raw_, self.gamma_std_, self.state_hat_ = raw, std, xhat
        self.innovation_, self.weight_, self.extras_, self.baseline_ = innov, w, extras, c
        st.y_prev = y
        st.k += 1
        return out

    def _gate_online(self, st: _Online, u: np.ndarray, y: np.ndarray, xf: np.ndarray) -> np.ndarray:
        raw = self._gate_raw(u[:, None, :], y[:, None, :], xf[:, None, :])[:, 0]
        if st.since_gate is None:
            st.since_gate = np.full(st.n, np.iinfo(np.int64).max // 4)
        st.since_gate = np.where(raw, 0, st.since_gate + 1)
        return (st.since_gate > self.hold_n_).astype(float)

    def _gate_raw(self, u: np.ndarray, y: np.ndarray, xf: np.ndarray) -> np.ndarray:
        """(runs, T) True where a sample must not update the fault estimate."""
        raw = np.zeros(y.shape[:2], bool)
        if self.pitch_stop is not None:
            raw |= np.abs(y[..., 0]) >= self.pitch_stop
        if self.gate_saturation:
            raw |= np.any(np.abs(u) >= 0.98 * self.actuator.v_max, axis=-1)
        return raw

    def _forgetting(self, Mf: np.ndarray) -> np.ndarray:
        """Per-motor forgetting factors (..., 2) from the fast-stage information (..., 2, 2)."""
        rho = np.minimum(np.diagonal(Mf, axis1=-2, axis2=-1) / self.info_ref_, 1.0)
        return 1.0 - (self.dt / self.gamma_memory) * rho

    def _step_two_stage(self, st: _Online, u_prev, y):
        n, p = st.n, self.p_
        Ad, Bd, Dd = self.Ad_, self.Bd_, self.Dd_
        pf = self.prior_[:2, :2]
        if st.k == 0:
            st.om = np.zeros((n, 2))
            st.msens = np.zeros((n, 2, 2))
            st.x = y.copy()
            st.V = np.zeros((n, 4, self.n_cols_))
            st.lam_f = np.broadcast_to(pf, (n, 2, 2)).copy()
            st.lam_s = np.broadcast_to(self.prior_, (n, p, p)).copy()
            st.xi_s = np.zeros((n, p))
            st.theta = np.zeros((n, self.n_cols_))
            self._gate_online(st, np.zeros((n, 2)), y, y)  # the gate's memory starts here
            innov = np.zeros((n, 4))
            w = np.zeros(n)
        else:
            sens = None
            if self.needs_sensitivities_:
                st.msens, dg, da = self.actuator.step_sensitivities(st.om, st.msens, u_prev, self.dt)
                sens = (dg, da)
            st.om, g, a = self.actuator.step(st.om, u_prev, self.dt)
            xp = st.x @ Ad.T + g @ Bd.T + self._known_accel(a, st.y_prev) @ Dd.T
            U = np.matmul(Ad, st.V) + self._regressors(g, st.x, a, sens)
            r = y - xp
            innov = r - np.matmul(U, st.theta[:, :, None])[:, :, 0]
            st.x = xp + r @ self.Kx_.T
            st.V = np.matmul(self.IK_, U)
            Up = U[:, :, :p]  # the parameters' columns (no shadows)
            SU = np.matmul(self.Sinv_, Up)
            SUt = SU.transpose(0, 2, 1)
            M = np.matmul(SUt, Up)
            w = self._gate_online(st, u_prev, y, st.x)
            M = M * w[:, None, None]
            b = np.matmul(SUt, r[:, :, None])[:, :, 0] * w[:, None]
            if self.slow_:
                if self.baseline is not None:
                    win = float(self._window(st.k * self.dt))
                    st.lam_s = st.lam_s + win * M
                    st.xi_s = st.xi_s + win * b
                else:
                    ld = self.lam_d_
                    st.lam_s = ld * st.lam_s + M + (1.0 - ld) * self.prior_
                    st.xi_s = ld * st.xi_s + b
            th_s = self._solve_slow(st)
            if self.slow_:  # fast stage: gamma alone, on the innovations less the slow stage's model
                th_e = self._slow_effective(th_s)
                Ug = self._gamma_columns(U, th_s)
                SUg = np.matmul(self.Sinv_, Ug)
                M = np.matmul(SUg.transpose(0, 2, 1), Ug) * w[:, None, None]
                rf = r - np.matmul(Up, th_e[:, :, None])[:, :, 0]
                b = np.matmul(SUg.transpose(0, 2, 1), rf[:, :, None])[:, :, 0] * w[:, None]
            lam = self._forgetting(M)  # (runs, 2)
            sq = np.sqrt(lam)
            st.lam_f = sq[:, :, None] * sq[:, None, :] * st.lam_f + M
            # estimate form (the Kalman update of the random walk): consistent with any per-motor
            # forgetting, unlike an information vector forgotten at other rates than the matrix
            cov = _inv2(st.lam_f)
            g_prev = st.gam
            gam = g_prev + np.matmul(cov, (b - np.matmul(M, g_prev[:, :, None])[:, :, 0])[:, :, None])[:, :, 0]
        if st.k == 0:
            th_s = self._solve_slow(st)
            cov = _inv2(st.lam_f)
            gam = np.zeros((n, 2))
        st.gam = gam
        st.theta = self._total_theta(gam, th_s)
        xhat = st.x + np.matmul(st.V, st.theta[:, :, None])[:, :, 0]
        std = np.sqrt(np.clip(np.diagonal(cov, axis1=1, axis2=2), 0.0, self.gamma_prior_std**2))
        c = 1.0 - th_s[:, :2] if self.baseline is not None else None
        return gam, st.theta[:, :2].copy(), std, xhat, innov, w, th_s[:, 2:].copy(), c

    def _slow_effective(self, th_s: np.ndarray) -> np.ndarray:
        """The slow-stage parameters the fast stage takes as known (..., p): all of them in relative
        mode (the calibrated healthy model, the window's gamma included), else the extras only."""
        if self.relative_:
            return th_s
        out = th_s.copy()
        out[..., :2] = 0.0
        return out

    def _gamma_columns(self, U: np.ndarray, th_s: np.ndarray) -> np.ndarray:
        """Sensitivities (..., 4, 2) of the prediction to the fast-stage gamma.

        In relative mode gamma scales each rotor's calibrated effect:
        ``(1 - th_i) U_i - sum_j th_j U_j`` over the extras ``j`` driven by rotor ``i``'s thrust.
        """
        if not self.relative_:
            return U[..., :2]
        cols = []
        for i in range(2):
            c = U[..., i] * (1.0 - th_s[..., None, i])
            for j, col in self.rotor_parts_[i]:
                c = c - U[..., col] * th_s[..., None, j]
            cols.append(c)
        return np.stack(cols, -1)

    def _total_theta(self, gam: np.ndarray, th_s: np.ndarray) -> np.ndarray:
        """Fast gamma and slow parameters as one vector (..., n_cols) on the columns of ``U``:
        ``U @ theta`` is the whole modelled effect (shadow columns included)."""
        tot = np.zeros(th_s.shape[:-1] + (self.n_cols_,))
        tot[..., :self.p_] = self._slow_effective(th_s)
        if not self.relative_:
            tot[..., :2] = gam
            return tot
        for i in range(2):
            tot[..., i] += gam[..., i] * (1.0 - th_s[..., i])
            for j, col in self.rotor_parts_[i]:
                tot[..., col] -= gam[..., i] * th_s[..., j]
        return tot

    def _solve_slow(self, st: _Online) -> np.ndarray:
        if not self.slow_:
            return np.zeros((st.n, self.p_))
        if self.baseline is not None and st.th_s is not None and st.k * self.dt >= self.baseline[1] + self.dt:
            return st.th_s  # frozen after the window
        st.th_s = np.linalg.solve(st.lam_s, st.xi_s[..., None])[..., 0]
        return st.th_s

    # ------------------------------------------------------------------ augmented (paper)
    def _step_augmented(self, st: _Online, u_prev, y):
        n, p = st.n, self.p_
        m = 4 + p
        Ad, Bd, Dd = self.Ad_, self.Bd_, self.Dd_
        if st.k == 0:
            st.om = np.zeros((n, 2))
            st.x = np.zeros((n, m))
            st.x[:, :4] = y
            P0 = np.zeros((m, m))
            P0[:4, :4] = self.R_
            P0[4:, 4:] = np.linalg.inv(self.prior_)
            st.P = np.broadcast_to(P0, (n, m, m)).copy()
            st.base_sum = np.zeros((n, 2))
            self._gate_online(st, np.zeros((n, 2)), y, y)
            innov = np.zeros((n, 4))
            w = np.zeros(n)
        else:
            st.om, g, a = self.actuator.step(st.om, u_prev, self.dt)
            a = self._known_accel(a, st.y_prev)
            Fa = np.zeros((n, m, m))  # A^a_k = [[Ad, N_k], [0, I]],  N_k = -Bd diag(g_k)
            Fa[:, :4, :4] = Ad
            Fa[:, :4, 4:6] = -Bd[None] * g[:, None, :]
            if p > 2:
                Fa[:, :4, 6:8] = Dd
            Fa[:, 4:, 4:] = np.eye(p)
            Qa = np.zeros((m, m))
            Qa[:4, :4] = self.Q_
            Qa = np.broadcast_to(Qa, (n, m, m)).copy()
            rho = np.minimum((g / self.excitation_knee) ** 2, 1.0)  # random walk scaled by excitation
            Qa[:, 4, 4], Qa[:, 5, 5] = (self.gamma_noise**2 * self.dt * rho).T
            if p > 2:
                Qa[6:, 6:] = np.linalg.inv(self.prior_[2:, 2:]) * self.dt / self.disturbance_memory
            # eq. 14-15: predict
            xp = np.einsum("rij,rj->ri", Fa, st.x)
            xp[:, :4] += g @ Bd.T + a @ Dd.T
            Pp = Fa @ st.P @ Fa.transpose(0, 2, 1) + Qa
            # eq. 16-18: correct (C = [I 0])
            S = Pp[:, :4, :4] + self.R_
            K = np.linalg.solve(S, Pp[:, :4, :]).transpose(0, 2, 1)  # Pp C^T S^-1
            w = self._gate_online(st, u_prev, y, xp[:, :4])
            K[:, 4:, :] *= w[:, None, None]
            innov = y - xp[:, :4]
            st.x = xp + np.einsum("rij,rj->ri", K, innov)
            IKC = np.broadcast_to(np.eye(m), (n, m, m)).copy()  # Joseph form: valid for the gated gain too
            IKC[:, :, :4] -= K
            st.P = IKC @ Pp @ IKC.transpose(0, 2, 1) + K @ self.R_ @ K.transpose(0, 2, 1)
            st.P = 0.5 * (st.P + st.P.transpose(0, 2, 1))
            st.x[:, 4:6] = np.clip(st.x[:, 4:6], 0.0, 1.0)  # gamma in [0, 1] (projection)
        gam = st.x[:, 4:6].copy()
        std = np.sqrt(np.maximum(np.diagonal(st.P, axis1=1, axis2=2)[:, 4:6], 0.0))
        c = None
        if self.baseline is not None:
            if self._window(st.k * self.dt):
                st.base_sum += 1.0 - gam
                st.base_n += 1
            c = st.base_sum / st.base_n if st.base_n else np.ones((n, 2))
        return gam, std, st.x[:, :4].copy(), innov, w, st.x[:, 6:].copy(), c

    # ------------------------------------------------------------------ offline
    def run(self, u, y, *, chunk: int = 1) -> EstimatorResult:
        """Estimate over whole logs (the same recursion as :meth:`step`).

        Parameters
        ----------
        u : array_like (runs, T, 2) or (T, 2)
            Applied voltages [V]; ``u[:, k]`` held over ``[t_k, t_{k+1})``.
        y : array_like (runs, T, 4) or (T, 4)
            Measured ``[pitch, yaw, pitch_rate, yaw_rate]`` [rad, rad/s].
        chunk : int
            Runs processed together (``"two-stage"`` only). The work is
            vectorised over time; one run at a time (default) keeps the arrays
            in cache and is fastest.

        Returns
        -------
        EstimatorResult
            With a leading runs axis, dropped again for (T, .) inputs.
        """
        u, y, single = _records(u, y)
        chunk = max(int(chunk), 1)
        if self.method == "augmented":
            parts = [self._run_by_steps(u, y)]
        else:
            chunk = max(1, min(chunk, int(4e7 // (u.shape[1] * self.p_**2 * 4))))  # bound the (runs, T, p, p) arrays
            parts = [self._run_two_stage(u[i:i + chunk], y[i:i + chunk]) for i in range(0, u.shape[0], chunk)]
        fields_ = ("gamma_hat", "gamma_raw", "gamma_std", "state_hat", "innovation", "weight", "extras",
                   "baseline")
        cat = {f: None if parts[0][f] is None else np.concatenate([q[f] for q in parts], 0) for f in fields_}
        if single:
            cat = {f: None if v is None else v[0] for f, v in cat.items()}
        return EstimatorResult(**cat, extra_names=self.extra_names_, dt=self.dt)

    def _run_by_steps(self, u, y) -> dict:
        n, T = u.shape[:2]
        saved = self._st
        self.reset(n)
        e = len(self.extra_names_) if self.method == "two-stage" else self.p_ - 2
        out = {k: np.empty((n, T) + s) for k, s in (("gamma_hat", (2,)), ("gamma_raw", (2,)), ("gamma_std", (2,)),
                                                     ("state_hat", (4,)), ("innovation", (4,)), ("weight", ()),
                                                     ("extras", (e,)))}
        u_prev = np.zeros((n, 2))
        try:
            for k in range(T):
                out["gamma_hat"][:, k] = self.step(u_prev, y[:, k])
                out["gamma_raw"][:, k], out["gamma_std"][:, k] = self.gamma_raw_, self.gamma_std_
                out["state_hat"][:, k], out["innovation"][:, k] = self.state_hat_, self.innovation_
                out["weight"][:, k], out["extras"][:, k] = self.weight_, self.extras_
                u_prev = u[:, k]
        finally:
            self._st = saved
        out["baseline"] = self.baseline_
        return out

    def _modal(self, h: np.ndarray) -> np.ndarray:
        """Solve ``s_{k+1} = F s_k + h_k``, ``s_0 = h_{-1}`` for all k at once.

        ``h`` (runs, T, 4, c) holds the initial value in ``h[:, 0]`` and the
        input ``h_{k-1}`` in ``h[:, k]``; returns ``s`` (runs, T, 4, c). On the
        eigenvectors of ``F`` the recursion is scalar first-order filters; a
        complex-conjugate pair ``mu, conj(mu)`` is filtered in real arithmetic, its
        modal coordinate ``z = e/(1 - mu q^-1)`` as two real second-order filters
        ``z = e (1 - conj(mu) q^-1) / (1 - 2 Re(mu) q^-1 + |mu|^2 q^-2)``.
        """
        n, T, _, c = h.shape
        h2 = np.moveaxis(h, 2, 0).reshape(4, -1)  # (4, n*T*c): one BLAS product per basis change
        E = (self.modal_P_ @ h2).reshape(-1, n, T, c)
        for kind, rows, mu in self.modal_blocks_:
            if kind == "real":
                E[rows[0]] = lfilter([1.0], [1.0, -mu.real], E[rows[0]], axis=1)
                continue
            er, ei = E[rows[0]], E[rows[1]]
            xr, xi = er.copy(), ei.copy()
            xr[:, 1:] -= mu.real * er[:, :-1] + mu.imag * ei[:, :-1]
            xi[:, 1:] -= mu.real * ei[:, :-1] - mu.imag * er[:, :-1]
            den = [1.0, -2.0 * mu.real, abs(mu) ** 2]
            E[rows[0]] = lfilter([1.0], den, xr, axis=1)
            E[rows[1]] = lfilter([1.0], den, xi, axis=1)
        s = self.modal_Q_ @ E.reshape(E.shape[0], -1)
        return np.moveaxis(s.reshape(4, n, T, c), 0, 2)

    def _run_two_stage(self, u, y) -> dict:
        n, T = u.shape[:2]
        dt, p = self.dt, self.p_
        Ad, Bd, Dd, Kx = self.Ad_, self.Bd_, self.Dd_, self.Kx_
        t = np.arange(T) * dt
        sens = None
        if self.needs_sensitivities_:
            g, a, dg, da = self.actuator._apply_with_sensitivities(u, dt)
            sens = (dg, da)
        else:
            g, a = self.actuator.apply(u, dt)
        ak = self._known_accel(a, y)
        # stage 1: xp_{k+1} = F xp_k + Ad Kx y_k + Bd g_k + Dd a_k,  xp_0 = y_0
        h = np.empty((n, T, 4, 1))
        h[:, 0, :, 0] = y[:, 0]
        h[:, 1:, :, 0] = (y @ (Ad @ Kx).T + g @ Bd.T + ak @ Dd.T)[:, :-1]
        xp = self._modal(h)[..., 0]
        r = y - xp  # first-stage innovations (r_0 = 0)
        xf = xp + r @ Kx.T
        # sensitivities: U_{k+1} = F U_k + D diag(s_k),  U_0 = 0
        h = np.zeros((n, T, 4, self.n_cols_))
        h[:, 1:] = self._regressors(g, xf, a, sens)[:, :-1]
        U = self._modal(h)
        V = _lmul(self.IK_, U)
        # weights: gates (sample 0 never updates) and the information knee
        raw = self._gate_raw(np.concatenate([np.zeros((n, 1, 2)), u[:, :-1]], 1), y, xf)
        w = _holdoff(raw, self.hold_n_)
        w[:, 0] = 0.0
        Ur, rr = U[..., :p], r  # the parameters' columns (no shadows), the innovations
        SU = _lmul(self.Sinv_, Ur)
        SUt = np.swapaxes(SU, -1, -2)  # slow stage only
        wv = w[..., None]
        if self.slow_:
            if self.baseline is not None:
                # the slow stage learns only inside the window and is frozen after it
                win = self._window(t)
                last = min(max(int(np.nonzero(win)[0][-1]) + 1 if win.any() else 1, 1), T)
                Mw = np.matmul(SUt[:, :last], Ur[:, :last]) * (wv[:, :last, :, None] * win[None, :last, None, None])
                bw = np.matmul(SUt[:, :last], rr[:, :last, :, None])[..., 0] * (wv[:, :last] * win[None, :last, None])
                Ls = self.prior_ + np.cumsum(Mw, axis=1)
                th_s = np.empty((n, T, p))
                th_s[:, :last] = np.linalg.solve(Ls, np.cumsum(bw, axis=1)[..., None])[..., 0]
                th_s[:, last:] = th_s[:, last - 1:last]
            else:
                M = np.matmul(SUt, Ur) * wv[..., None]
                b = np.matmul(SUt, rr[..., None])[..., 0] * wv
                Ls = _forget(M, self.lam_d_, self.prior_)
                th_s = np.linalg.solve(Ls, _forget(b, self.lam_d_, None)[..., None])[..., 0]
            # fast stage: gamma alone, on the innovations less the slow stage's model
            Ug = self._gamma_columns(U, th_s)
            SUg = _lmul(self.Sinv_, Ug)
            Mf = _quad(SUg, Ug) * wv[..., None]
            bf = _tvec(SUg, rr - _mv(Ur, self._slow_effective(th_s))) * wv
        else:
            th_s = np.zeros((n, T, p))
            Mf = _quad(SU, Ur) * wv[..., None]
            bf = _tvec(SU, rr) * wv
        lam = self._forgetting(Mf)  # (n, T, 2); sample 0 has M = 0 -> 1
        pf = self.prior_[:2, :2]
        # the information matrix: three scalar recursions in one pass
        a3 = np.stack([lam[..., 0], lam[..., 1], np.sqrt(lam[..., 0] * lam[..., 1])], -1)
        x3 = np.stack([Mf[..., 0, 0], Mf[..., 1, 1], Mf[..., 0, 1]], -1)
        z3 = _tv_filter(a3, x3, np.array([pf[0, 0], pf[1, 1], pf[0, 1]]))
        Lf = np.empty_like(Mf)
        Lf[..., 0, 0], Lf[..., 1, 1], Lf[..., 0, 1] = z3[..., 0], z3[..., 1], z3[..., 2]
        Lf[..., 1, 0] = z3[..., 2]
        cov = _inv2(Lf)
        # the estimate: gamma_k = gamma_{k-1} + cov_k (b_k - M_k gamma_{k-1}), gamma_{-1} = 0, an affine
        # recursion with data-only coefficients, solved by a parallel prefix scan
        Amat = -np.matmul(cov, Mf)
        Amat[..., 0, 0] += 1.0
        Amat[..., 1, 1] += 1.0
        gam = _affine_scan2(Amat, _mv(cov, bf))
        theta = self._total_theta(gam, th_s)
        theta_prev = np.concatenate([np.zeros((n, 1, self.n_cols_)), theta[:, :-1]], 1)
        innov = r - _mv(U, theta_prev)
        xhat = xf + _mv(V, theta)
        c = 1.0 - th_s[..., :2] if self.baseline is not None else None
        return {"gamma_hat": np.clip(gam, 0.0, 1.0) if self.relative_ else _relative(gam, None),
                "gamma_raw": theta[..., :2],
                "gamma_std": np.sqrt(np.clip(np.diagonal(cov, axis1=-2, axis2=-1), 0.0, self.gamma_prior_std**2)),
                "state_hat": xhat, "innovation": innov, "weight": w, "extras": th_s[..., 2:],
                "baseline": None if c is None else c[:, -1]}

    def __repr__(self) -> str:
        return (f"AugmentedKalmanFilter(method={self.method!r}, dt={self.dt}, accel_noise={self.accel_noise}, "
                f"gamma_memory={self.gamma_memory}, disturbance={self.disturbance}, baseline={self.baseline}, "
                f"calibrate={self.calibrate!r})")


def _relative(raw: np.ndarray, c: np.ndarray | None) -> np.ndarray:
    """Fault relative to the baseline effectiveness ``c`` (None = the model), clipped to [0, 1]."""
    if c is None:
        return np.clip(raw, 0.0, 1.0)
    return np.clip(1.0 - (1.0 - raw) / np.maximum(c, 0.05), 0.0, 1.0)


# ----------------------------------------------------------------------------- small helpers
def _lmul(Mat: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``Mat @ X`` for a constant (4, 4) ``Mat`` and stacked X (..., 4, c), as one BLAS product."""
    return np.moveaxis(np.tensordot(Mat, X, axes=([1], [-2])), 0, -2)


def _quad(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^T B`` for stacked (..., m, p) and (..., m, q) -> (..., p, q) (loops over the small axes)."""
    p, q = A.shape[-1], B.shape[-1]
    out = np.empty(A.shape[:-2] + (p, q))
    for i in range(p):
        for j in range(q):
            out[..., i, j] = _tvec(A[..., i:i + 1], B[..., j])[..., 0]
    return out


def _tvec(A: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``A^T r`` for stacked (..., m, p) and (..., m) -> (..., p)."""
    out = A[..., 0, :] * r[..., 0:1]
    for i in range(1, A.shape[-2]):
        out += A[..., i, :] * r[..., i:i + 1]
    return out


def _mv(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``A v`` for stacked (..., m, p) and (..., p) -> (..., m)."""
    if A.shape[-1] == 0:
        return np.zeros(A.shape[:-1])
    out = A[..., :, 0] * v[..., 0:1]
    for j in range(1, A.shape[-1]):
        out += A[..., :, j] * v[..., j:j + 1]
    return out


def _tv_filter(a: np.ndarray, x: np.ndarray, z0) -> np.ndarray:
    """``z_k = a_k z_{k-1} + x_k`` along axis 1 with ``z_{-1} = z0``; a in (0, 1], shapes (runs, T, ...).

    Closed form ``z_k = e^{L_k} (z0 + sum_j x_j e^{-L_j})`` with ``L_k = sum_{i<=k} log a_i``,
    evaluated in blocks short enough that ``e^{-L}`` cannot overflow.
    """
    la = np.log(a)
    step = max(float(-la.min()), 1e-300)
    B = max(1, int(500.0 / step))
    T = x.shape[1]
    out = np.empty(x.shape)
    z = np.broadcast_to(np.asarray(z0, float), (x.shape[0],) + x.shape[2:]).copy()
    for s in range(0, T, B):
        L = np.cumsum(la[:, s:s + B], axis=1)
        out[:, s:s + B] = np.exp(L) * (z[:, None] + np.cumsum(x[:, s:s + B] * np.exp(-L), axis=1))
        z = out[:, min(s + B, T) - 1]
    return out


def _affine_scan2(A: np.ndarray, c: np.ndarray, block: int = 64) -> np.ndarray:
    """``x_k = A_k x_{k-1} + c_k`` along axis 1 with ``x_{-1} = 0``; A (runs, T, 2, 2), c (runs, T, 2).

    Blocked scan: the prefix maps inside blocks of ``block`` samples are composed
    sequentially (vectorised over the blocks), the blocks' end states by a parallel
    prefix scan (:func:`_affine_scan_hs`), and each sample then from its block's start.
    """
    n, T = c.shape[:2]
    L = max(1, min(int(block), T))
    nb = -(-T // L)
    Tp = nb * L
    a = np.zeros((n, Tp, 2, 2))
    a[:, :T] = A
    a[:, T:, 0, 0] = a[:, T:, 1, 1] = 1.0
    cc = np.zeros((n, Tp, 2))
    cc[:, :T] = c
    a = a.reshape(n, nb, L, 2, 2)
    cc = cc.reshape(n, nb, L, 2)
    P = np.empty_like(a)
    q = np.empty_like(cc)
    P[:, :, 0], q[:, :, 0] = a[:, :, 0], cc[:, :, 0]
    p00, p01, p10, p11 = (a[:, :, 0, i, j].copy() for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    q0, q1 = cc[:, :, 0, 0].copy(), cc[:, :, 0, 1].copy()
    for j in range(1, L):
        b00, b01, b10, b11 = a[:, :, j, 0, 0], a[:, :, j, 0, 1], a[:, :, j, 1, 0], a[:, :, j, 1, 1]
        p00, p01, p10, p11 = (b00 * p00 + b01 * p10, b00 * p01 + b01 * p11,
                              b10 * p00 + b11 * p10, b10 * p01 + b11 * p11)
        q0, q1 = b00 * q0 + b01 * q1 + cc[:, :, j, 0], b10 * q0 + b11 * q1 + cc[:, :, j, 1]
        P[:, :, j, 0, 0], P[:, :, j, 0, 1], P[:, :, j, 1, 0], P[:, :, j, 1, 1] = p00, p01, p10, p11
        q[:, :, j, 0], q[:, :, j, 1] = q0, q1
    end = _affine_scan_hs(P[:, :, -1], q[:, :, -1])  # state at the end of each block
    start = np.concatenate([np.zeros((n, 1, 2)), end[:, :-1]], 1)[:, :, None, :]
    x = q + P[..., 0] * start[..., 0:1] + P[..., 1] * start[..., 1:2]
    return x.reshape(n, Tp, 2)[:, :T]


def _affine_scan_hs(A: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``x_k = A_k x_{k-1} + c_k`` along axis 1 with ``x_{-1} = 0``; A (runs, T, 2, 2), c (runs, T, 2).

    Hillis-Steele prefix scan of the affine maps ``(A_k, c_k)``: ``log2(T)`` vectorised
    passes, each composing every map with the one ``2^j`` samples earlier.
    """
    a00, a01, a10, a11 = (np.ascontiguousarray(A[..., i, j]) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    c0, c1 = np.ascontiguousarray(c[..., 0]), np.ascontiguousarray(c[..., 1])
    T = c0.shape[1]
    d = 1
    while d < T:
        # (A2, c2) o (A1, c1) = (A2 A1, A2 c1 + c2): A2 = later samples [d:], A1 = earlier [:-d]
        b00, b01, b10, b11 = a00[:, d:], a01[:, d:], a10[:, d:], a11[:, d:]
        e00, e01, e10, e11 = a00[:, :-d], a01[:, :-d], a10[:, :-d], a11[:, :-d]
        f0, f1 = c0[:, :-d], c1[:, :-d]
        n0 = c0[:, d:] + b00 * f0 + b01 * f1
        n1 = c1[:, d:] + b10 * f0 + b11 * f1
        if 2 * d < T:  # the maps themselves are needed for the next level only
            m00 = b00 * e00 + b01 * e10
            m01 = b00 * e01 + b01 * e11
            m10 = b10 * e00 + b11 * e10
            m11 = b10 * e01 + b11 * e11
            a00[:, d:], a01[:, d:], a10[:, d:], a11[:, d:] = m00, m01, m10, m11
        c0[:, d:], c1[:, d:] = n0, n1
        d *= 2
    return np.stack([c0, c1], -1)


def _forget(x: np.ndarray, lam: float, prior: np.ndarray | None) -> np.ndarray:
    """``L_k = lam L_{k-1} + x_k + (1 - lam) prior`` with ``L_0 = prior`` (x_0 ignored), along axis 1."""
    drive = x.copy()
    if prior is not None:
        drive += (1.0 - lam) * prior
        drive[:, 0] = prior
    else:
        drive[:, 0] = 0.0
    return lfilter([1.0], [1.0, -lam], drive, axis=1)


def _inv2(L: np.ndarray) -> np.ndarray:
    """Inverse of stacked symmetric 2x2 matrices (..., 2, 2)."""
    a, b, c = L[..., 0, 0], L[..., 0, 1], L[..., 1, 1]
    det = a * c - b * b
    out = np.empty_like(L)
    out[..., 0, 0] = c / det
    out[..., 1, 1] = a / det
    out[..., 0, 1] = out[..., 1, 0] = -b / det
    return out


def _holdoff(raw: np.ndarray, n_hold: int) -> np.ndarray:
    """Weights (runs, T): 0 where ``raw`` is True or was within the last ``n_hold`` samples."""
    T = raw.shape[1]
    idx = np.where(raw, np.arange(T)[None, :], -(10**12))
    last = np.maximum.accumulate(idx, axis=1)
    return ((np.arange(T)[None, :] - last) > n_hold).astype(float)


def _matrix(name: str, value, shape) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ParameterError(f"{name} must have shape {shape}; got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite")
    return arr


def _pair(name: str, value, positive: bool = True) -> np.ndarray:
    arr = check_range(name, value, 0.0, np.inf, inclusive=not positive)
    if arr.ndim == 0:
        arr = np.full(2, float(arr))
    if arr.shape != (2,):
        raise ParameterError(f"{name} must be a number or a (pitch, yaw) pair; got shape {arr.shape}")
    return arr


def _batch(name: str, value, n: int, m: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.shape != (n, m):
        raise ParameterError(f"{name} must have shape ({n}, {m}) (runs, {m}); got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite")
    return arr


def _records(u, y):
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    single = u.ndim == 2
    if single:
        u, y = u[None], y[None]
    if u.ndim != 3 or u.shape[-1] != 2:
        raise ParameterError(f"u must have shape (runs, T, 2) or (T, 2); got {u.shape}")
    if y.ndim != 3 or y.shape[-1] != 4:
        raise ParameterError(f"y must have shape (runs, T, 4) or (T, 4), like u; got {y.shape}")
    if y.shape[:2] != u.shape[:2]:
        raise ParameterError(f"u and y must share runs and time; got {u.shape[:2]} and {y.shape[:2]}")
    if u.shape[1] < 2:
        raise ParameterError(f"u and y need at least 2 samples; got {u.shape[1]}")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise ParameterError("u and y must be finite (no NaN or inf)")
    return u, y, single
