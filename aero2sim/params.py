"""Model parameters of the Quanser Aero 2 in its 2-DOF helicopter configuration.

Three sources, kept apart so every result can say which it used:

* :data:`TABLE1` -- the paper's Table 1 (physical constants of eq. 1-2);
* :data:`PUBLISHED_A`, :data:`PUBLISHED_B`, :data:`PUBLISHED_C` -- the paper's
  state-space matrices of eq. 3-4, exactly as printed (they do not all follow
  from Table 1, see ``docs/model.md``);
* :class:`HardwareParams` -- constants of the real rig (motors, encoders, IMU,
  propellers) from the Aero 2 user manual, used by the hardware-like plant.

State convention (used throughout ``aero2sim``): ``x = [pitch, yaw, pitch_rate,
yaw_rate]`` in rad and rad/s; input ``u = [V0, V1]`` in volts (motor0 = front /
main rotor, pitch; motor1 = back / tail rotor, yaw).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from .motor import DCMotor, steady_speed, thrust_coefficient

__all__ = [
    "Table1",
    "TABLE1",
    "PUBLISHED_A",
    "PUBLISHED_B",
    "PUBLISHED_C",
    "LQR_Q",
    "LQR_R",
    "CONTROL_RATE",
    "paper_matrices",
    "G",
    "PLANT_MODELS",
    "MOTOR_ARMATURE_INERTIA",
    "HardwareParams",
    "STATE_NAMES",
    "INPUT_NAMES",
]

STATE_NAMES = ("pitch", "yaw", "pitch_rate", "yaw_rate")
INPUT_NAMES = ("voltage0", "voltage1")

#: Plant models of the simulator and the estimator: the published matrices, Table 1's, the hardware plant.
PLANT_MODELS = ("paper", "table1", "hardware")

#: Control and logging rate of Quanser's Aero 2 models and Python API [Hz].
CONTROL_RATE = 500.0


@dataclass(frozen=True)
class Table1:
    """The paper's Table 1 (units as printed there; gains in N/V)."""

    Dt: float = 0.1674  # pivot to rotor centre [m]
    Kpp: float = 0.00321  # main-rotor thrust gain on pitch [N/V]
    Ksp: float = 0.00744  # pitch stiffness [N m / rad]
    Dp: float = 0.00199  # pitch viscous damping [N m s / rad]
    Jp: float = 0.0232  # pitch inertia [kg m^2]
    Kyy: float = 0.00610  # tail-rotor thrust gain on yaw [N/V]
    Dy: float = 0.00192  # yaw viscous damping [N m s / rad]
    Jy: float = 0.0238  # yaw inertia [kg m^2]
    Kyp: float = -0.00319  # main-rotor (reaction) gain on yaw [N/V]
    Kpy: float = 0.00137  # tail-rotor (reaction) gain on pitch [N/V]


TABLE1 = Table1()

#: Eq. 3 of the paper, as printed.
PUBLISHED_A = np.array(
    [
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-0.3190, 0.0, -0.1164, 0.0],
        [0.0, 0.0, 0.0, -0.1386],
    ]
)
#: Eq. 3 of the paper, as printed [rad/s^2 per V].
PUBLISHED_B = np.array(
    [
        [0.0, 0.0],
        [0.0, 0.0],
        [0.0216, 0.01154],
        [-0.01336, 0.052],
    ]
)
#: Eq. 4 of the paper: all four states are measured.
PUBLISHED_C = np.eye(4)

#: Standard gravity [m/s^2].
G = 9.80665

#: Inertia of the motor's own rotor (armature) [kg m^2] (Quanser Aero 2 manual, FACTS.md): the part of
#: ``HardwareParams.Jr`` no blade break removes.
MOTOR_ARMATURE_INERTIA = 4.0e-6

#: LQR weights of the paper (section II-C).
LQR_Q = np.diag([150.0, 75.0, 0.0, 0.0])
LQR_R = np.diag([0.01, 0.01])


def paper_matrices() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return copies of the published ``(A, B, C)`` of eq. 3-4."""
    return PUBLISHED_A.copy(), PUBLISHED_B.copy(), PUBLISHED_C.copy()


@dataclass(frozen=True)
class HardwareParams:
    """Physical constants of the hardware-like plant (SI units).

    Body constants default to Table 1; motor, sensor and propeller constants to
    the Aero 2 user manual (``docs/model.md`` gives each formula and source).
    Every field can be varied per run (see :func:`aero2sim.scenarios.vary`).
    """

    # --- body (Table 1) ---
    Dt: float = TABLE1.Dt
    Jp: float = TABLE1.Jp
    Jy: float = TABLE1.Jy
    Dp: float = TABLE1.Dp
    Dy: float = TABLE1.Dy
    Ksp: float = TABLE1.Ksp
    Kpp: float = TABLE1.Kpp
    Kyy: float = TABLE1.Kyy
    Kyp: float = TABLE1.Kyp
    Kpy: float = TABLE1.Kpy
    coulomb_pitch: float = 5.0e-5  # Coulomb friction torque [N m]
    coulomb_yaw: float = 5.0e-5  # [N m]
    #: breakaway (static friction) torque [N m]: stick-slip friction where > 0, else smoothed Coulomb
    static_pitch: float = 0.0
    static_yaw: float = 0.0
    #: Dahl pre-sliding stiffness [N m/rad]; 0 = plain (smoothed) Coulomb friction
    presliding_pitch: float = 0.0
    presliding_yaw: float = 0.0
    pitch_limit: float = 1.72  # mechanical stop |pitch| [rad] (measured, shared/real)
    body_mass: float = 1.07  # [kg]
    # --- motors (Allied Motion CL40 16705) ---
    Rm: float = 8.4  # armature resistance [ohm]
    km: float = 0.042  # back-EMF / torque constant [V s/rad = N m/A]
    Jr: float = 1.1e-5  # rotor + propeller inertia [kg m^2] (gives ~50 ms lag)
    motor_drag: float = 2.7e-7  # propeller drag torque coefficient [N m s^2]
    v_max: float = 24.0  # amplifier saturation [V]
    i_max: float = 2.0  # amplifier peak current limit [A]
    #: voltage at which thrust matches the paper's linear gains (secant) [V]
    v_op: float = 8.0
    #: reverse / forward thrust of each propeller at equal speed (1 = symmetric): motor0, motor1
    reverse_thrust0: float = 1.0
    reverse_thrust1: float = 1.0
    # --- propellers (8 blades, 3D printed) ---
    n_blades: int = 8
    blade_mass: float = 1.0e-3  # mass of one blade [kg]
    rotor_radius: float = 0.0635  # tip radius [m]
    hub_radius: float = 0.012  # blade root radius [m]
    hub_height: float = 0.03  # rotor plane offset from the arm axis [m]
    residual_imbalance: float = 2.0e-6  # healthy rotor m*e [kg m]
    # --- sensors ---
    pitch_counts: int = 2880
    yaw_counts: int = 4096
    motor_counts: int = 2048
    tach_cutoff: float = 5.0  # software tachometer low-pass [Hz] (matches Table 4 voltage SD)
    imu_offset: tuple[float, float, float] = (0.0, 0.0, 0.05)  # IMU from pivot [m]
    accel_range: float = 8 * G  # [m/s^2]
    gyro_range: float = np.deg2rad(500.0)  # [rad/s]
    accel_noise: float = 0.02  # white noise SD per sample [m/s^2]
    gyro_noise: float = np.deg2rad(0.05)  # [rad/s]
    current_noise: float = 0.005  # [A]
    structural_gain: float = 1.0  # share of rotor force reaching the IMU as vibration

    def replace(self, **changes) -> HardwareParams:
        """Return a copy with some fields changed (unknown names raise)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain dict of all fields (tuples become lists)."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_dict(cls, d: dict) -> HardwareParams:
        """Inverse of :meth:`to_dict`; unknown keys raise ``ValueError``."""
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown hardware parameter(s): {sorted(unknown)}")
        kw = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
        return cls(**kw)

    # ----- derived quantities -----
    def steady_speed(self, voltage: np.ndarray | float, drag_scale=1.0) -> np.ndarray:
        """Steady rotor speed [rad/s] for a constant voltage [V] (:func:`aero2sim.motor.steady_speed`)."""
        return steady_speed(voltage, self.km, self.Rm, self.motor_drag * np.asarray(drag_scale, dtype=float))

    @property
    def omega_op(self) -> float:
        """Rotor speed at :attr:`v_op` [rad/s]."""
        return float(self.steady_speed(self.v_op))

    @property
    def thrust_coefficient(self) -> float:
        """``v_op / omega_op^2``: thrust-equivalent volts per ``Omega|Omega|`` (:func:`aero2sim.motor.thrust`)."""
        return thrust_coefficient(self.v_op, self.omega_op)

    @property
    def reverse_thrust(self) -> np.ndarray | None:
        """``(rho0, rho1)`` of :func:`aero2sim.motor.thrust`, or None for symmetric propellers."""
        rho = np.array([self.reverse_thrust0, self.reverse_thrust1])
        return None if np.all(rho == 1.0) else rho

    @property
    def sticks(self) -> bool:
        """A breakaway torque is set on either axis (stick-slip friction, :func:`aero2sim.friction.stick_slip`)."""
        return self.static_pitch > 0 or self.static_yaw > 0

    @property
    def encoder_resolution(self) -> np.ndarray:
        """Pitch and yaw encoder steps [rad]: ``2 pi / counts``."""
        return np.array([2 * np.pi / self.pitch_counts, 2 * np.pi / self.yaw_counts])

    @property
    def motor_time_constant(self) -> float:
        """Small-signal speed time constant at ``v_op`` [s]."""
        return float(DCMotor.from_params(self).time_constant(self.omega_op))
