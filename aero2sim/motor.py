"""The Aero 2's rotor drive: DC motor, propeller drag and thrust, written once.

Every part of ``aero2sim`` that needs the rotor -- the hardware plant, the fault
estimator's actuator model and the identification -- uses this module
(``docs/model.md`` section 2 has the physics and the reasons)::

    i          = clip((V - km Omega) / Rm, -i_max, i_max)     armature current [A]
    Jr Omega'  = km i - c Omega|Omega|                        rotor speed [rad/s]
    g          = k_T Omega|Omega| (rho where Omega < 0)         thrust-equivalent voltage [V]
    k_T        = v_op / Omega_op^2

Armature inductance is neglected (``Lm/Rm = 0.14 ms`` against a 50 ms mechanical
lag). ``g`` is the voltage that makes the same thrust on the paper's linear model
(thrust is matched to the paper's gains at the operating voltage ``v_op``). A propeller
spun backwards makes less thrust than forwards: ``rho`` is the reverse/forward thrust ratio
at equal speed (1 for a symmetric propeller; ``docs/model.md`` section 2.2).

:class:`DCMotor` holds the constants of one motor or of a batch (arrays of any
shape that broadcast against the speeds, e.g. (runs, 2)). The arithmetic is
written in one order so that a run gives the same bits in any batch.
Array convention: ``aero2sim`` (runs x time x motors, SI units).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._validation import check_range
from .errors import ParameterError

__all__ = ["steady_speed", "thrust_coefficient", "thrust", "DCMotor"]


def steady_speed(voltage, km, Rm, drag) -> np.ndarray:
    """Settled rotor speed [rad/s] at a constant voltage [V] (no current limit).

    Solves ``km (V - km W) / Rm = c W|W|`` (motor torque = propeller drag) as the
    root of ``c W^2 + a W - b`` (``a = km^2/Rm``, ``b = km |V| / Rm``) written
    ``2 b / (a + sqrt(a^2 + 4 c b))``, which stays exact as ``c -> 0``.
    """
    v = np.asarray(voltage, dtype=float)
    c = np.asarray(drag, dtype=float)
    a = km * km / Rm
    b = km * np.abs(v) / Rm
    return np.sign(v) * (2 * b / (a + np.sqrt(a * a + 4 * c * b)))


def thrust_coefficient(v_op, omega_op):
    """``k_T = v_op / Omega_op^2`` [V s^2/rad^2]: thrust-equivalent volts per ``Omega|Omega|``."""
    return v_op / omega_op**2


def thrust(om, k_T, reverse=None) -> np.ndarray:
    """Thrust-equivalent voltage ``k_T Omega|Omega|`` [V] of rotor speeds ``om`` [rad/s].

    ``reverse`` (per motor, broadcast against ``om``): thrust share where ``Omega < 0``
    (None: symmetric, 1 everywhere).
    """
    g = k_T * (om * np.abs(om))
    if reverse is None:
        return g
    return np.where(om < 0, g * reverse, g)


@dataclass(frozen=True, eq=False)
class DCMotor:
    """A DC motor driving a propeller (or a batch of them).

    Parameters
    ----------
    km : float or ndarray
        Torque / back-EMF constant [N m/A = V s/rad].
    Rm : float or ndarray
        Armature resistance [ohm].
    Jr : float or ndarray
        Rotor + propeller inertia [kg m^2].
    drag : float or ndarray
        Propeller drag coefficient ``c`` [N m s^2].
    i_max : float or ndarray
        Amplifier current limit [A] (``inf`` = none).

    Array-valued constants (one per run and motor) broadcast against the speeds.
    """

    km: float | np.ndarray = 0.042
    Rm: float | np.ndarray = 8.4
    Jr: float | np.ndarray = 1.1e-5
    drag: float | np.ndarray = 2.7e-7
    i_max: float | np.ndarray = 2.0
    # derived once: 1/Rm, km/Jr, c/Jr (the plant's hot loop multiplies by them)
    inv_Rm: np.ndarray = field(init=False, repr=False)
    kt_J: np.ndarray = field(init=False, repr=False)
    kd: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        for name in ("km", "Rm", "Jr"):
            check_range(name, getattr(self, name), 0.0, np.inf, inclusive=False)
        check_range("drag", self.drag, 0.0, np.inf)
        if not np.all(np.asarray(self.i_max, float) > 0):
            raise ParameterError(f"i_max must be positive; got {self.i_max!r}")
        object.__setattr__(self, "inv_Rm", 1.0 / self.Rm)
        object.__setattr__(self, "kt_J", self.km / self.Jr)
        object.__setattr__(self, "kd", self.drag / self.Jr)

    @classmethod
    def from_params(cls, p, drag_scale=1.0, inertia_removed=0.0) -> DCMotor:
        """The motor of a :class:`~aero2sim.params.HardwareParams` set.

        ``drag_scale`` multiplies the drag (broken blades keep a share ``eta_Q`` of it) and
        ``inertia_removed`` [kg m^2] is subtracted from ``Jr`` (the mass of broken blades).
        """
        return cls(km=p.km, Rm=p.Rm, Jr=p.Jr - inertia_removed, drag=p.motor_drag * drag_scale, i_max=p.i_max)

    def current(self, om, v) -> np.ndarray:
        """Armature current [A] at speed ``om`` [rad/s] and voltage ``v`` [V], limited to ``+-i_max``."""
        return np.minimum(np.maximum((v - self.km * om) * self.inv_Rm, -self.i_max), self.i_max)

    def rate(self, om, v, derivative: bool = False, parameters: bool = False):
        """``Omega'`` [rad/s^2] at speed ``om`` [rad/s] and voltage ``v`` [V].

        With ``derivative`` also ``dOmega'/dOmega`` [1/s]; with ``parameters`` also the
        derivatives with respect to ``log km`` and ``log Jr``, stacked on a last axis of
        length 2 [rad/s^2].
        """
        i_free = (v - self.km * om) * self.inv_Rm
        i = np.minimum(np.maximum(i_free, -self.i_max), self.i_max)
        f = self.kt_J * i - self.kd * (om * np.abs(om))
        if not (derivative or parameters):
            return f
        out = [f]
        free = np.abs(i_free) < self.i_max
        back_emf = self.kt_J * self.km * self.inv_Rm  # km^2 / (Rm Jr)
        if derivative:
            out.append(np.where(free, -back_emf, 0.0) - 2.0 * self.kd * np.abs(om))
        if parameters:
            f_km = self.kt_J * i - np.where(free, back_emf, 0.0) * om
            out.append(np.stack([f_km, -f], -1))
        return tuple(out)

    def step(self, om, v, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One explicit-midpoint (RK2) step of ``h`` seconds with ``v`` held: ``(om_mid, om_next)``.

        The plant integrates the rotor with exactly this rule, so a model that calls it
        sees the plant's rotor speed for the same constants.
        """
        om_mid = om + 0.5 * h * self.rate(om, v)
        return om_mid, om + h * self.rate(om_mid, v)

    def steady_speed(self, v) -> np.ndarray:
        """Settled speed [rad/s] at a constant voltage ``v`` [V] (:func:`steady_speed`)."""
        return steady_speed(v, self.km, self.Rm, self.drag)

    def time_constant(self, om) -> np.ndarray:
        """Small-signal speed time constant [s] at speed ``om`` [rad/s]: ``Jr / (km^2/Rm + 2 c |Omega|)``."""
        return self.Jr / (self.km * self.km / self.Rm + 2.0 * self.drag * np.abs(om))
