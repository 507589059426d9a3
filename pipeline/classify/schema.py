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

import numpy as np
import pandas as pd

from ..signals import COMMAND_SIGNALS, STATE_SIGNALS

__all__ = [
    "SIGNAL_SETS",
    "SET_SIGNALS",
    "SET_FEATURES",
    "DERIVED",
    "COLUMNS",
    "feature_matrix",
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
    "gamma0_rise",
    "gamma1_rise",
    "gamma0_rise_z",
    "gamma1_rise_z",
    "detected0",
    "detected1",
    "voltage0_saturated",
    "voltage1_saturated",
] + [f"balance_v_{k}" for k in ("thrust0", "thrust1", "mass_offset", "fit_pitch", "fit_yaw", "cross0", "cross1")]
# sensor consistency (pipeline.features.consistency): what each set's signals can check against each other
_STATE_FEATURES += [f"{ax}_kin_{s}" for ax in ("pitch", "yaw") for s in ("step", "drift", "peak")]
_FULL_ONLY = [f"{k}_kin_{s}" for k in ("rotor0", "rotor1", "gyro_z") for s in ("step", "drift", "peak")]
_FULL_ONLY += [f"{a}_step" for a in ("accel_x", "accel_y", "accel_z")]
_MOTOR_FEATURES = (
    _STATE_FEATURES
    + [f"motor{m}_elec_step" for m in range(2)]
    + [f"balance_w_{k}" for k in ("thrust0", "thrust1", "mass_offset", "fit_pitch", "fit_yaw", "cross0", "cross1")]
    + [f"motor{m}_{k}" for m in range(2) for k in ("drag", "km", "inertia")]
)


def _log_ratio(a: str, b: str):
    """``log(a / b)`` of two positive feature columns (NaN where either is not positive)."""

    def f(t: pd.DataFrame) -> np.ndarray:
        x, y = t[a].to_numpy(dtype=float), t[b].to_numpy(dtype=float)
        ok = (x > 0) & (y > 0)
        return np.log(np.where(ok, x, 1.0) / np.where(ok, y, 1.0)) + np.where(ok, 0.0, np.nan)

    return f


def _rotor_gain(src: str, m: int):
    """``(log thrust_m + log cross_m) / 2`` of balance source ``src``: rotor ``m``'s two fitted gains (on pitch and
    on yaw) over nominal, averaged in log -- a loss of effectiveness moves both alike, the rig's variation
    each on its own (NaN where either is not positive)."""

    def f(t: pd.DataFrame) -> np.ndarray:
        a = t[f"balance_{src}_thrust{m}"].to_numpy(dtype=float)
        b = t[f"balance_{src}_cross{m}"].to_numpy(dtype=float)
        ok = (a > 0) & (b > 0)
        return 0.5 * np.log(np.where(ok, a * b, 1.0)) + np.where(ok, 0.0, np.nan)

    return f


def _difference(f, g):
    return lambda t: f(t) - g(t)


#: Features computed from the table's columns when a model reads them (not stored in a feature table):
#: the two motors compared, which cancels what the rig's variation does to both alike -- ``km``, ``Rm``,
#: ``Jr`` and the propeller drag are one constant per rig (``aero2sim.scenarios.VARIED_FIELDS``), so a
#: healthy rig's drag, inertia and km ratios are 1 whatever its variation (``docs/classifier.md``,
#: *Identifiability*) -- and the mean drag of both rotors, the one sign of a break shared alike by both
#: (the paper's 2+2 blades: symmetric, no imbalance, ratios 1).
DERIVED = {
    "gamma_median_diff": lambda t: (t["gamma0_median"] - t["gamma1_median"]).to_numpy(dtype=float),
    "gamma_rise_diff": lambda t: (t["gamma0_rise"] - t["gamma1_rise"]).to_numpy(dtype=float),
    "thrust_v_ratio": _log_ratio("balance_v_thrust0", "balance_v_thrust1"),
    "thrust_w_ratio": _log_ratio("balance_w_thrust0", "balance_w_thrust1"),
    "drag_ratio": _log_ratio("motor0_drag", "motor1_drag"),
    "drag_mean": lambda t: (0.5 * (t["motor0_drag"] + t["motor1_drag"])).to_numpy(dtype=float),
    "inertia_ratio": _log_ratio("motor0_inertia", "motor1_inertia"),
    "km_ratio": _log_ratio("motor0_km", "motor1_km"),
    "imbalance_ratio": _log_ratio("rotor0_imbalance", "rotor1_imbalance"),
    **{f"gain_{src}{m}": _rotor_gain(src, m) for src in ("v", "w") for m in range(2)},
    **{f"gain_{src}_ratio": _difference(_rotor_gain(src, 0), _rotor_gain(src, 1)) for src in ("v", "w")},
}
_STATE_DERIVED = ["gamma_median_diff", "gamma_rise_diff", "thrust_v_ratio", "gain_v0", "gain_v1", "gain_v_ratio"]
_MOTOR_DERIVED = _STATE_DERIVED + ["thrust_w_ratio", "gain_w0", "gain_w1", "gain_w_ratio"]
_MOTOR_DERIVED += ["drag_ratio", "drag_mean", "inertia_ratio", "km_ratio"]
#: The feature columns each set's model reads (stored columns, then :data:`DERIVED` ones).
SET_FEATURES = {
    "state": tuple(_STATE_FEATURES + _STATE_DERIVED),
    "motor": tuple(_MOTOR_FEATURES + _MOTOR_DERIVED),
    "full": tuple(
        _MOTOR_FEATURES + ["rotor0_imbalance", "rotor1_imbalance"] + _FULL_ONLY + _MOTOR_DERIVED + ["imbalance_ratio"]
    ),
}
#: Every feature column the classifier needs computed: each set's stored ones, and the imbalance's blade
#: (the blade index).
COLUMNS = tuple(
    dict.fromkeys(
        [c for c in SET_FEATURES["full"] if c not in DERIVED] + ["rotor0_imbalance_blade", "rotor1_imbalance_blade"]
    )
)


#: Largest magnitude a model input keeps (:func:`feature_matrix`).
LARGEST = 1e12


def feature_matrix(table: pd.DataFrame, features) -> np.ndarray:
    """The model input of ``table``'s rows, shape (rows, len(features)): stored columns as they are,
    :data:`DERIVED` ones computed from them; NaN where a value is not finite or beyond :data:`LARGEST`
    (a fit of a rotor that barely turned: no evidence, and the trees compute in float32)."""

    def column(f: str) -> np.ndarray:
        with np.errstate(all="ignore"):
            x = np.asarray(DERIVED[f](table) if f in DERIVED else table[f].to_numpy(dtype=float), dtype=float)
            return np.where(np.isfinite(x) & (np.abs(x) < LARGEST), x, np.nan)

    cols = [column(f) for f in features]
    return np.stack(cols, 1) if cols else np.zeros((len(table), 0))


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
