"""What the fault estimator assumes happens between the voltage command and the torque.

The paper's linear model takes volts straight to torque (``g = clip(V)``). On the
hardware plant and a real Aero 2 the rotor speed follows a DC motor with a current
limit, thrust grows as ``Omega|Omega|`` and speed changes make reaction torques;
:class:`ActuatorModel` carries either model, for one sample (the online filter) and for
whole records (the offline filter), with the sensitivities to each motor's ``km`` and
``Jr`` the model calibration needs. The motor itself is :class:`aero2sim.motor.DCMotor`.
Array convention: runs x time x motors, SI units (``aero2sim``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._validation import check_range
from ..errors import ParameterError
from ..kernel.filters import lfilter
from ..motor import DCMotor, thrust
from ..params import HardwareParams
from ._recursions import tv_filter

__all__ = ["ActuatorModel"]


@dataclass(frozen=True)
class ActuatorModel:
    """What the filter assumes happens between the command and the torque.

    The linear model of the paper takes volts straight to torque. This model
    turns the voltage ``V`` applied over one sample into the *thrust-equivalent
    voltage* ``g`` (the voltage that would make the same thrust on the linear
    model) and into a known *reaction acceleration* from rotor-speed changes::

        V_sat    = clip(V, -v_max, v_max)
        Omega    : DC-motor ODE driven by V_sat           (``motor`` given)
        g        = k_T Omega|Omega|  at the sample's midpoint speed
        a_react  = reaction * dOmega/dt  (rotor 0 -> yaw, rotor 1 -> pitch)

    The fault scales ``g`` (``(1 - gamma) g``), not the reaction term.
    Without a motor (the default) ``g = V_sat`` and there is no reaction: the
    paper's model.

    Parameters
    ----------
    v_max : float
        Amplifier saturation [V].
    thrust_coefficient : float, optional
        ``k_T`` [V s^2/rad^2] of the thrust map ``g = k_T Omega|Omega|``
        (:func:`aero2sim.motor.thrust`). Needed with ``motor``, meaningless without.
    reaction : (float, float)
        Reaction acceleration gains [rad/s^2 per rad/s^2 of rotor acceleration]:
        ``(yaw per rotor 0, pitch per rotor 1)``. Need ``motor``.
    motor : DCMotor, optional
        Integrate the rotor speed with the DC-motor ODE (current limit and
        drag included): what :meth:`hardware` uses, because the reaction
        torque ``Jr Omega'`` of a current-limited step is the largest single
        torque on the yaw axis.
    reverse_thrust : (float, float), optional
        Reverse/forward thrust ratio per propeller (:func:`aero2sim.motor.thrust`); None: symmetric.
    """

    v_max: float = 24.0
    thrust_coefficient: float | None = None
    reaction: tuple[float, float] = (0.0, 0.0)
    motor: DCMotor | None = None
    reverse_thrust: tuple | None = None

    #: parameters of :meth:`apply_with_sensitivities` (relative changes of each motor's constants)
    SENSITIVITY_PARAMETERS = ("km", "Jr")

    def __post_init__(self):
        check_range("v_max", self.v_max, 0.0, np.inf, inclusive=False)
        if len(tuple(self.reaction)) != 2:
            raise ParameterError(f"reaction must be two gains; got {self.reaction!r}")
        if self.motor is None:
            if self.thrust_coefficient is not None or any(self.reaction):
                raise ParameterError(
                    "thrust_coefficient and reaction act on the rotor speed: they need a motor "
                    "(ActuatorModel(motor=DCMotor(...)))"
                )
            return
        if not isinstance(self.motor, DCMotor):
            raise ParameterError(f"motor must be a DCMotor or None; got {type(self.motor).__name__}")
        if self.thrust_coefficient is None:
            raise ParameterError("a motor needs thrust_coefficient (the k_T of g = k_T Omega|Omega|)")
        check_range("thrust_coefficient", self.thrust_coefficient, 0.0, np.inf, inclusive=False)

    @classmethod
    def hardware(cls, params: HardwareParams | None = None, rotor_inertia=(1.0, 1.0)) -> ActuatorModel:
        """The hardware plant's actuator (``docs/model.md`` §2): thrust ``~ Omega|Omega|``.

        The rotor speed follows the plant's DC-motor ODE (:class:`DCMotor`,
        current limit included), the thrust is the plant's
        ``k_T Omega|Omega|`` with ``k_T = v_op / Omega_op^2``
        (:attr:`HardwareParams.thrust_coefficient`: equal to the linear model at
        ``v_op``), and the reaction gains are ``sign(K) Jr / J`` of the rotor's
        drag reaction. ``rotor_inertia`` scales ``Jr`` per motor (motor0, motor1): the
        rotors of real rigs differ, and their lag is what a log without speed
        channels shows of them (``docs/estimator.md`` §7).
        """
        p = params or HardwareParams()
        s = check_range("rotor_inertia", rotor_inertia, 0.0, np.inf, inclusive=False).reshape(-1)
        if s.shape != (2,):
            raise ParameterError(f"rotor_inertia needs one scale per motor; got {rotor_inertia!r}")
        Jr = p.Jr * s
        react = (float(np.sign(p.Kyp) * Jr[0] / p.Jy), float(np.sign(p.Kpy) * Jr[1] / p.Jp))
        motor = DCMotor.from_params(p) if np.all(s == 1.0) else DCMotor(p.km, p.Rm, Jr, p.motor_drag, p.i_max)
        rho = p.reverse_thrust
        return cls(
            v_max=p.v_max,
            thrust_coefficient=p.thrust_coefficient,
            reaction=react,
            motor=motor,
            reverse_thrust=None if rho is None else tuple(float(x) for x in rho),
        )

    @property
    def is_linear(self) -> bool:
        """True if ``g = clip(V)`` and there is no reaction term (no motor)."""
        return self.motor is None

    @property
    def has_reaction(self) -> bool:
        """True if rotor accelerations make known reaction accelerations."""
        return bool(any(self.reaction))

    # -- one sample (online) and whole records (offline) are the same algebra
    def _thrust(self, om):
        return thrust(
            om, self.thrust_coefficient, None if self.reverse_thrust is None else np.asarray(self.reverse_thrust)
        )

    def _react(self, dom):
        """(runs, [T,] 2) rotor accelerations -> (pitch, yaw) reaction accelerations."""
        ry, rp = self.reaction
        return np.stack([rp * dom[..., 1], ry * dom[..., 0]], -1)

    def step(self, om: np.ndarray, v: np.ndarray, dt: float):
        """Advance one sample of ``dt`` [s] with ``v`` (runs, 2) [V] held.

        Returns
        -------
        om_next : ndarray (runs, 2)
            Rotor speeds at the end of the sample [rad/s] (the clipped voltage without a motor).
        g : ndarray (runs, 2)
            Thrust-equivalent voltage over the sample [V].
        a_react : ndarray (runs, 2)
            Known (pitch, yaw) reaction accelerations [rad/s^2].
        """
        vs = np.clip(v, -self.v_max, self.v_max)
        if self.motor is None:
            return vs, vs, np.zeros_like(vs)
        om_mid, om_next = self.motor.step(om, vs, dt)
        return om_next, self._thrust(om_mid), self._react((om_next - om) / dt)

    def apply(self, v: np.ndarray, dt: float, om0: np.ndarray | None = None):
        """Whole records ``v`` (runs, T, 2) [V] -> ``(g, a_react)``, both (runs, T, 2) (see :meth:`step`).

        ``om0`` (runs, 2) are the rotor speeds at the first sample [rad/s] (default 0).
        """
        vs = np.clip(v, -self.v_max, self.v_max)
        if self.motor is None:
            return vs, np.zeros_like(vs)
        om, om_mid = self._integrate(vs, dt, om0)
        return self._thrust(om_mid), self._react(np.diff(om, axis=1) / dt)

    # -- steady state (for accommodation in thrust space)
    def steady_thrust(self, v) -> np.ndarray:
        """Thrust-equivalent voltage [V] a constant voltage ``v`` [V] makes once the rotor has settled."""
        v = np.clip(np.asarray(v, float), -self.v_max, self.v_max)
        if self.motor is None:
            return v
        return self._thrust(self.motor.steady_speed(v))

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
            raise ParameterError("the actuator's steady thrust is not increasing in the voltage; it cannot be inverted")
        return np.interp(g, gt, v)

    # -- the motor's rotor speeds and their sensitivities to km and Jr
    def _thrust_slope(self, om):
        """``d g / d Omega`` (central difference of the thrust map)."""
        d = 1e-3 * (1.0 + np.abs(om))
        return (self._thrust(om + d) - self._thrust(om - d)) / (2 * d)

    def _need_motor(self) -> DCMotor:
        if self.motor is None:
            raise ParameterError("motor sensitivities need a DCMotor actuator (ActuatorModel(motor=...))")
        return self.motor

    def apply_with_sensitivities(self, v: np.ndarray, dt: float, om0=None):
        """:meth:`apply` and the sensitivities of ``g`` and of each rotor's reaction to ``log km`` and
        ``log Jr`` of its motor, from one integration of the motor ODE.

        Parameters
        ----------
        v : ndarray (runs, T, 2)
            Applied voltages [V].
        dt : float
            Sample period [s].
        om0 : ndarray (runs, 2), optional
            Rotor speeds at the first sample [rad/s] (default 0).

        Returns
        -------
        g, a_react : ndarray (runs, T, 2)
            As :meth:`apply`.
        dg : ndarray (runs, T, 2, 2)
            ``d g_i / d log theta`` [V] for motor ``i`` (axis 2) and parameter ``theta``
            in :attr:`SENSITIVITY_PARAMETERS` (axis 3).
        da : ndarray (runs, T, 2, 2)
            ``d a_i / d log theta`` [rad/s^2]: rotor ``i``'s reaction acceleration (on yaw
            for rotor 0, on pitch for rotor 1) with the gains of :attr:`reaction`.
        """
        m = self._need_motor()
        vs = np.clip(v, -self.v_max, self.v_max)
        om, om_mid = self._integrate(vs, dt, om0)
        g, a = self._thrust(om_mid), self._react(np.diff(om, axis=1) / dt)
        o = om[:, :-1]
        h, hh = dt, 0.5 * dt
        _, d1, p1 = m.rate(o, vs, derivative=True, parameters=True)
        _, d2, p2 = m.rate(om_mid, vs, derivative=True, parameters=True)
        dphi = (1.0 + h * d2 * (1.0 + hh * d1))[..., None]  # (runs, T, 2, 1)
        drive = h * (p2 + d2[..., None] * hh * p1)
        n, T = v.shape[:2]
        sens = tv_filter(
            np.broadcast_to(dphi, drive.shape).reshape(n, T, 4), drive.reshape(n, T, 4), np.zeros((n, 4))
        ).reshape(n, T, 2, 2)  # s_{k+1}
        s_k = np.concatenate([np.zeros((n, 1, 2, 2)), sens[:, :-1]], 1)
        s_mid = s_k + hh * (d1[..., None] * s_k + p1)
        dg = self._thrust_slope(om_mid)[..., None] * s_mid
        gains = np.array([self.reaction[0], self.reaction[1]])[:, None]  # rotor 0 -> yaw, rotor 1 -> pitch
        da = gains * (sens - s_k) / dt
        return g, a, dg, da

    def step_sensitivities(self, om: np.ndarray, s: np.ndarray, v: np.ndarray, dt: float):
        """One sample of the sensitivities of :meth:`apply_with_sensitivities`: ``(s_next, dg, da)``
        from speed ``om`` (runs, 2) [rad/s] and sensitivities ``s`` (runs, 2, 2) at the start of the sample."""
        m = self._need_motor()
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

    def rotor_speeds(self, v: np.ndarray, dt: float, om0=None) -> tuple[np.ndarray, np.ndarray]:
        """Rotor speeds of the motor ODE over whole records of voltages ``v`` (runs, T, 2) [V].

        Returns
        -------
        om : ndarray (runs, T + 1, 2)
            Speeds at the sample times [rad/s], ``om[:, 0] = om0`` (default 0).
        om_mid : ndarray (runs, T, 2)
            Speeds at the sample midpoints [rad/s] (what the thrust is taken at).
        """
        self._need_motor()
        return self._integrate(np.clip(v, -self.v_max, self.v_max), dt, om0)

    def _integrate(self, v: np.ndarray, dt: float, om0, tol: float = 1e-6, max_iter: int = 30):
        """:meth:`rotor_speeds` of saturated voltages ``v``.

        The sequential midpoint recursion ``om_{k+1} = Phi(om_k, v_k)`` solved for
        the whole record at once by Newton's method on the trajectory (waveform
        Newton): each iteration linearises ``Phi`` along the current guess and
        solves the linear time-varying recursion ``d_{k+1} = Phi'_k d_k + e_k``
        in closed form (:func:`~._recursions.tv_filter`). The motor is strongly
        contracting (``Phi' ~ 0.9``) and Newton's error squares each iteration:
        3-5 iterations reach a last correction below ``tol`` [rad/s], leaving an
        error below 1e-10 rad/s; a record that does not converge is integrated
        sample by sample.
        """
        m = self.motor
        n, T, _ = v.shape
        z0 = np.zeros((n, 2)) if om0 is None else np.asarray(om0, float)
        # first guess: each sample's steady speed (back-EMF and drag, no current limit) through the
        # small-signal lag at the record's mean speed (a Wiener model of the motor)
        steady = m.steady_speed(v)
        alpha = float(np.exp(-dt / np.mean(m.time_constant(float(np.mean(np.abs(steady)))))))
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
            delta = tv_filter(dphi, o + h * f2 - om[:, 1:], np.zeros((n, 2)))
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
