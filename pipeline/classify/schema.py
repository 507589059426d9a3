"""What the classifier reads: signal sets, the feature columns each may use, the targets it predicts.

A log from a plain Quanser setup has state and command only; another lab logs motor speeds and
currents; an instrumented rig adds rotor encoders and an IMU. A model trained on every feature
cannot judge a log without the IMU by pretending its vibration was average (imputation would
invent the very evidence that decides a blade break), so the classifier holds one model per
*signal set* (:data:`SIGNAL_SETS`), each trained only on the features that set's signals give,
and a log is judged by the richest set it carries (:func:`signal_set_of`). Held-out accuracy is
reported per set.

The feature columns are the physical, reference-independent ones (``docs/classifier.md``):
estimator, torque balance, motor drive, rotor imbalance; the time-response metrics and the
mean voltages, which move with the reference and the controller, are left to the report.
"""

from __future__ import annotations

from ..signals import COMMAND_SIGNALS, STATE_SIGNALS

__all__ = [
    "SIGNAL_SETS",
    "SET_SIGNALS",
    "SET_FEATURES",
    "COLUMNS",
    "LOCATIONS",
    "KINDS",
    "signal_set_of",
    "missing_signals",
    "usable_sets",
]

#: Signal sets, richest first: ``full`` (rotor encoders and IMU), ``motor`` (speeds and currents),
#: ``state`` (state and command only: a plain Quanser log).
SIGNAL_SETS = ("full", "motor", "state")
#: The signals each set needs.
SET_SIGNALS = {
    "state": tuple(STATE_SIGNALS) + tuple(COMMAND_SIGNALS),
    "motor": tuple(STATE_SIGNALS) + tuple(COMMAND_SIGNALS) + ("speed0", "speed1", "current0", "current1"),
    "full": tuple(STATE_SIGNALS)
    + tuple(COMMAND_SIGNALS)
    + ("speed0", "speed1", "current0", "current1", "angle0", "angle1", "accel_x", "accel_y", "accel_z"),
}
_STATE_FEATURES = [
    "gamma0_median",
    "gamma0_p90",
    "gamma1_median",
    "gamma1_p90",
    "detected0",
    "detected1",
    "voltage0_saturated",
    "voltage1_saturated",
] + [f"balance_v_{k}" for k in ("thrust0", "thrust1", "mass_offset", "fit_pitch", "fit_yaw")]
_MOTOR_FEATURES = (
    _STATE_FEATURES
    + [f"balance_w_{k}" for k in ("thrust0", "thrust1", "mass_offset", "fit_pitch", "fit_yaw")]
    + [f"motor{m}_{k}" for m in range(2) for k in ("drag", "km", "inertia")]
)
#: The feature columns each set's model reads.
SET_FEATURES = {
    "state": tuple(_STATE_FEATURES),
    "motor": tuple(_MOTOR_FEATURES),
    "full": tuple(_MOTOR_FEATURES + ["rotor0_imbalance", "rotor1_imbalance"]),
}
#: Every feature the classifier computes: each set's, and the imbalance's blade (the blade index).
COLUMNS = tuple(dict.fromkeys(SET_FEATURES["full"] + ("rotor0_imbalance_blade", "rotor1_imbalance_blade")))
#: Location classes.
LOCATIONS = ("none", "motor0", "motor1", "both")
#: Fault kinds.
KINDS = ("none", "propeller", "actuator", "sensor")


def signal_set_of(signals) -> str | None:
    """The richest of :data:`SIGNAL_SETS` whose signals are all in ``signals``; None if not even ``state``."""
    have = set(signals)
    return next((s for s in SIGNAL_SETS if set(SET_SIGNALS[s]) <= have), None)


def usable_sets(signals) -> list[str]:
    """Every set whose signals are all in ``signals``, richest first."""
    have = set(signals)
    return [s for s in SIGNAL_SETS if set(SET_SIGNALS[s]) <= have]


def missing_signals(signals) -> list[str]:
    """The signals of the richest set (``full``) that ``signals`` lacks, in schema order."""
    have = set(signals)
    return [s for s in SET_SIGNALS["full"] if s not in have]
