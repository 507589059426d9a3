"""The one signal schema: every canonical signal of a :class:`~pipeline.run.Run`, once.

Convention (the pipeline's one time-series layout): a Run's data is a
:class:`pandas.DataFrame` indexed by time [s] (index name ``"time"``), one float64
column per signal, in SI units and radians; motor0 is the front/main rotor (pitch),
motor1 the back/tail rotor (yaw), as in the paper. ``docs/log-format.md`` has the
table of signals.

Each canonical signal is one :class:`Signal` record (name, group, unit, dimension,
plausibility limit, whether it is required, MCAP field); the signals of a group
travel together on one native MCAP topic (:class:`SignalGroup`). Every reader,
writer, validator, mapping, ``aero2 info`` and the feature code take their lists
from here.

Required signals, one answer
----------------------------
Every Run carries the state and command signals (:data:`REQUIRED_SIGNALS`:
``pitch, yaw, pitch_rate, yaw_rate, voltage0, voltage1``): the native writers and
readers (MCAP, CSV, Parquet) and the estimator need all six. The two rates are
*derivable* (:attr:`Signal.derived_from`): a foreign log (MAT, foreign MCAP,
mapped tables) rarely logs them, so its validation
(:func:`pipeline.logs.validate.validate_run`) derives them from the angles, and
such a log must supply only :data:`LOG_REQUIRED_SIGNALS` (``pitch, yaw, voltage0,
voltage1``). The native readers never derive anything, so a native log must hold
all of :data:`REQUIRED_SIGNALS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from aero2sim.params import HardwareParams

from .errors import InputError

__all__ = [
    "Limit",
    "Signal",
    "SignalGroup",
    "LIMITS",
    "SIGNALS",
    "GROUPS",
    "CANONICAL_SIGNALS",
    "STATE_SIGNALS",
    "REFERENCE_SIGNALS",
    "COMMAND_SIGNALS",
    "MOTOR_SIGNALS",
    "IMU_SIGNALS",
    "DIAGNOSIS_SIGNALS",
    "REQUIRED_SIGNALS",
    "LOG_REQUIRED_SIGNALS",
    "DERIVED_SIGNALS",
    "WRAPPED_SIGNALS",
    "HELD_SIGNALS",
    "signal",
    "group",
    "limited_by",
    "is_canonical",
    "canonical_order",
]


@dataclass(frozen=True)
class Limit:
    """Plausible magnitude of one kind of signal, and the units a larger value suggests.

    Attributes
    ----------
    name : str
        Kind of signal (``"pitch"``, ``"rate"``, ``"voltage"``...).
    max_abs : float
        Largest plausible ``|value|`` in the SI unit ``unit``.
    unit : str
        SI unit of ``max_abs``.
    hints : tuple of (str, float)
        ``(unit, largest plausible value in that unit)``, in order: a value beyond
        ``max_abs`` but within the first hint's bound was probably logged in that unit.
    """

    name: str
    max_abs: float
    unit: str
    hints: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class Signal:
    """One canonical signal.

    Attributes
    ----------
    name : str
        Column name in a Run (``"pitch"``).
    group : str
        Signal group and native MCAP topic it travels on (``"state"``, ...).
    unit : str
        SI unit (``"rad"``, ``"rad/s"``, ``"V"``, ``"A"``, ``"m/s^2"``, ``"1"``).
    dimension : str
        Quantity measured (``"angle"``, ``"rate"``, ``"voltage"``, ``"current"``,
        ``"accel"``, ``"any"``): which units a mapping may convert from.
    description : str
        Short description (written into the MCAP JSON Schema with the unit).
    field : str
        Message field on the group's MCAP topic (``pitch_ref`` is ``pitch`` on
        ``/aero2/reference``).
    required : bool
        Every Run carries it (see the module docstring).
    derived_from : str or None
        The signal it can be derived from when a foreign log lacks it (a rate from
        its angle).
    limit : Limit or None
        Plausibility limit checked on ingest.
    interpolation : {"linear", "wrapped", "hold"}
        How it is resampled: linearly; as an angle wrapped to [0, 2 pi) (unwrapped,
        interpolated, wrapped again); or holding the previous value (a flag).
    """

    name: str
    group: str
    unit: str
    dimension: str
    description: str
    field: str
    required: bool = False
    derived_from: str | None = None
    limit: Limit | None = None
    interpolation: str = "linear"


@dataclass(frozen=True)
class SignalGroup:
    """Signals that travel together: one native MCAP topic.

    Attributes
    ----------
    name : str
        Group name (``"state"``).
    topic : str
        Native MCAP topic (``"/aero2/state"``).
    schema_name : str
        Name of the topic's JSON Schema (``"aero2.State"``).
    description : str
        Description of the topic's JSON Schema.
    required : bool
        Every native log has this topic.
    signals : tuple of Signal
        The group's signals, in canonical order.
    """

    name: str
    topic: str
    schema_name: str
    description: str
    required: bool
    signals: tuple[Signal, ...]

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the group's signals, in canonical order."""
        return tuple(s.name for s in self.signals)

    @property
    def fields(self) -> tuple[tuple[str, str], ...]:
        """``(MCAP message field, Run column)`` pairs."""
        return tuple((s.field, s.name) for s in self.signals)


# the encoder-count hints name the Aero 2's encoders (HardwareParams: 2880, 4096 and 2048 counts/rev)
_PITCH = Limit("pitch", math.pi, "rad", (("deg", 200.0), (f"counts:{HardwareParams.pitch_counts}", 1500.0)))
_YAW = Limit("yaw", 100.0, "rad", (("deg", 6000.0), (f"counts:{HardwareParams.yaw_counts}", 7e4)))
_RATE = Limit("rate", 50.0, "rad/s", (("deg/s", 3000.0),))
_SPEED = Limit("speed", 1000.0, "rad/s", (("rpm", 1e4), (f"counts:{HardwareParams.motor_counts}", 2e5)))
_VOLTAGE = Limit("voltage", 30.0, "V", (("mV", 3e4),))
_CURRENT = Limit("current", 10.0, "A", (("mA", 1e4),))
_ACCEL = Limit("accel", 200.0, "m/s^2", (("mg", 2e4),))
#: Plausibility limits, in the order validation checks them.
LIMITS: tuple[Limit, ...] = (_PITCH, _YAW, _RATE, _SPEED, _VOLTAGE, _CURRENT, _ACCEL)


def _group(
    name: str, topic: str, schema_name: str, description: str, *signals: tuple, required: bool = False
) -> SignalGroup:
    """A group from ``(name, unit, dimension, description, field or None, limit, **extra)`` rows."""
    recs = []
    for row in signals:
        sname, unit, dim, what, fld, limit, *extra = row
        kw = extra[0] if extra else {}
        recs.append(Signal(sname, name, unit, dim, what, fld or sname, required=required, limit=limit, **kw))
    return SignalGroup(name, topic, schema_name, description, required, tuple(recs))


#: The signal groups, in canonical order (= native MCAP topics).
GROUPS: tuple[SignalGroup, ...] = (
    _group(
        "state",
        "/aero2/state",
        "aero2.State",
        "Measured attitude and rates of the Quanser Aero 2 (one message per sample)",
        ("pitch", "rad", "angle", "pitch angle", None, _PITCH),
        ("yaw", "rad", "angle", "yaw angle", None, _YAW),
        ("pitch_rate", "rad/s", "rate", "pitch rate", None, _RATE, {"derived_from": "pitch"}),
        ("yaw_rate", "rad/s", "rate", "yaw rate", None, _RATE, {"derived_from": "yaw"}),
        required=True,
    ),
    _group(
        "reference",
        "/aero2/reference",
        "aero2.Reference",
        "Attitude reference given to the controller",
        ("pitch_ref", "rad", "angle", "pitch reference", "pitch", _PITCH),
        ("yaw_ref", "rad", "angle", "yaw reference", "yaw", _YAW),
    ),
    _group(
        "command",
        "/aero2/command",
        "aero2.Command",
        "Voltages sent to the motor amplifiers",
        ("voltage0", "V", "voltage", "voltage sent to motor 0 (front/main rotor, pitch)", None, _VOLTAGE),
        ("voltage1", "V", "voltage", "voltage sent to motor 1 (back/tail rotor, yaw)", None, _VOLTAGE),
        required=True,
    ),
    _group(
        "motor",
        "/aero2/motor",
        "aero2.Motor",
        "Rotor speeds, motor currents and rotor angles",
        ("speed0", "rad/s", "rate", "rotor speed, motor 0", None, _SPEED),
        ("speed1", "rad/s", "rate", "rotor speed, motor 1", None, _SPEED),
        ("current0", "A", "current", "motor current, motor 0", None, _CURRENT),
        ("current1", "A", "current", "motor current, motor 1", None, _CURRENT),
        (
            "angle0",
            "rad",
            "angle",
            "rotor angle from the motor-0 encoder, wrapped to [0, 2pi)",
            None,
            None,
            {"interpolation": "wrapped"},
        ),
        (
            "angle1",
            "rad",
            "angle",
            "rotor angle from the motor-1 encoder, wrapped to [0, 2pi)",
            None,
            None,
            {"interpolation": "wrapped"},
        ),
    ),
    _group(
        "imu",
        "/aero2/imu",
        "aero2.Imu",
        "IMU accelerations and angular rates",
        ("accel_x", "m/s^2", "accel", "IMU acceleration, x", None, _ACCEL),
        ("accel_y", "m/s^2", "accel", "IMU acceleration, y", None, _ACCEL),
        ("accel_z", "m/s^2", "accel", "IMU acceleration, z", None, _ACCEL),
        ("gyro_x", "rad/s", "rate", "IMU angular rate, x", None, _RATE),
        ("gyro_y", "rad/s", "rate", "IMU angular rate, y", None, _RATE),
        ("gyro_z", "rad/s", "rate", "IMU angular rate, z", None, _RATE),
    ),
    _group(
        "diagnosis",
        "/aero2/diagnosis",
        "aero2.Diagnosis",
        "Output of the fault estimator",
        ("gamma0", "1", "any", "estimated loss of effectiveness, motor 0 (0 healthy ... 1 dead)", None, None),
        ("gamma1", "1", "any", "estimated loss of effectiveness, motor 1 (0 healthy ... 1 dead)", None, None),
        ("detected", "1", "any", "fault detected flag (0 or 1)", None, None, {"interpolation": "hold"}),
    ),
)

#: Every canonical signal, in canonical order.
SIGNALS: tuple[Signal, ...] = tuple(s for g in GROUPS for s in g.signals)
_BY_NAME = {s.name: s for s in SIGNALS}
_GROUP_BY_NAME = {g.name: g for g in GROUPS}

#: Canonical signal names, in canonical order.
CANONICAL_SIGNALS: tuple[str, ...] = tuple(_BY_NAME)
STATE_SIGNALS, REFERENCE_SIGNALS, COMMAND_SIGNALS, MOTOR_SIGNALS, IMU_SIGNALS, DIAGNOSIS_SIGNALS = (
    g.names for g in GROUPS
)
#: Signals every Run carries (state and command).
REQUIRED_SIGNALS: tuple[str, ...] = tuple(s.name for s in SIGNALS if s.required)
#: Required signals that can be derived from others when a foreign log lacks them (the rates).
DERIVED_SIGNALS: tuple[str, ...] = tuple(s.name for s in SIGNALS if s.required and s.derived_from)
#: Signals a foreign log must supply (the required ones that cannot be derived).
LOG_REQUIRED_SIGNALS: tuple[str, ...] = tuple(n for n in REQUIRED_SIGNALS if n not in DERIVED_SIGNALS)
#: Rotor angles wrapped to [0, 2 pi).
WRAPPED_SIGNALS: tuple[str, ...] = tuple(s.name for s in SIGNALS if s.interpolation == "wrapped")
#: Discrete signals resampled by holding the previous value.
HELD_SIGNALS: tuple[str, ...] = tuple(s.name for s in SIGNALS if s.interpolation == "hold")


def is_canonical(name) -> bool:
    """True if ``name`` is a canonical signal name."""
    return name in _BY_NAME


def signal(name: str) -> Signal:
    """The :class:`Signal` record of ``name``.

    Raises
    ------
    InputError
        ``name`` is not a canonical signal.
    """
    try:
        return _BY_NAME[name]
    except (KeyError, TypeError):
        raise InputError(f"{name!r} is not a canonical signal (allowed: {', '.join(CANONICAL_SIGNALS)})") from None


def group(name: str) -> SignalGroup:
    """The :class:`SignalGroup` called ``name`` (``"state"``, ``"imu"``...).

    Raises
    ------
    InputError
        No such group.
    """
    try:
        return _GROUP_BY_NAME[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown signal group {name!r} (groups: {', '.join(_GROUP_BY_NAME)})") from None


def limited_by(limit: Limit) -> tuple[str, ...]:
    """Names of the signals checked against ``limit``, in canonical order."""
    return tuple(s.name for s in SIGNALS if s.limit is limit)


def canonical_order(columns) -> list[str]:
    """Canonical signals first, in :data:`CANONICAL_SIGNALS` order, then the rest in their order."""
    cols = list(columns)
    known = [c for c in CANONICAL_SIGNALS if c in cols]
    return known + [c for c in cols if c not in _BY_NAME]
