"""What the calibration data excite, and the weight of each logged signal in the fit.

A parameter is fitted only where the data excite what it acts on
(:attr:`~aero2sim.identification.specs.ParamSpec.needs`); else it keeps the prior,
with the reason from :data:`EXCITATION_REASONS`.
"""

from __future__ import annotations

import numpy as np

from .segments import Segment
from .specs import FITTABLE, PARAM_SPECS

__all__ = ["excitation", "EXCITATION_REASONS", "unexcited", "signal_weights"]


def excitation(segments: list[Segment], angle_min: float = 0.02, volt_min: float = 0.5) -> dict[str, bool]:
    """Which parts of the model the data excite.

    ``pitch``/``yaw``: the angle spans more than ``angle_min`` rad; ``m0``/``m1``:
    the motor's voltage exceeds ``volt_min`` V somewhere; ``m0rev``/``m1rev``: in both
    directions, each on at least 5 % of the samples; ``speed``/``current``: a
    driven motor has that channel logged; ``motor``: some motor is driven.
    """
    out = {}
    for j, name in enumerate(("pitch", "yaw")):
        out[name] = any(np.ptp(s.q[:, j]) > angle_min for s in segments)
    for m in range(2):
        out[f"m{m}"] = any(np.abs(s.V[:, m]).max() > volt_min for s in segments)
        # both directions, each on at least 5 % of the samples (a reverse thrust is seen)
        out[f"m{m}rev"] = out[f"m{m}"] and all(
            any(np.mean(sgn * s.V[:, m] > volt_min) > 0.05 for s in segments) for sgn in (1.0, -1.0)
        )
    driven = [m for m in range(2) if out[f"m{m}"]]
    out["speed"] = any(s.has_speed(m) and np.ptp(s.speed[:, m]) > 5.0 for s in segments for m in driven)
    out["current"] = out["speed"] and any(
        s.has_current(m) and np.ptp(s.current[:, m]) > 0.02 for s in segments for m in driven
    )
    out["motor"] = bool(driven)
    return out


#: Why a parameter keeps the prior when the excitation it needs (:attr:`ParamSpec.needs`) is missing.
EXCITATION_REASONS = {
    "pitch": "the pitch never moved in the calibration data",
    "yaw": "the yaw never moved in the calibration data (axis locked or not excited)",
    "m0": "motor 0 was never driven",
    "m1": "motor 1 was never driven (or its voltage was unreliable and replaced by 0)",
    "m0rev": "motor 0 did not run both ways (its reverse thrust is not seen)",
    "m1rev": "motor 1 did not run both ways (its reverse thrust is not seen)",
    "speed": "no usable rotor-speed channel (the speed scale is not observable from angles)",
    "current": "no usable motor-current channel (Rm is not observable without current)",
    "motor": "no motor was driven",
}


def unexcited(free: set[str], exc: dict) -> dict[str, str]:
    """Parameters that keep the prior before any fit, with the reason: not in ``free`` ("not requested"),
    or the data do not excite what they act on (``exc``: :func:`excitation`). In alphabetical order."""
    kept = {}
    for name in sorted(set(FITTABLE)):
        if name not in free:
            kept[name] = "not requested"
            continue
        missing = [n for n in PARAM_SPECS[name].needs if not exc[n]]
        if missing:
            kept[name] = "; ".join(EXCITATION_REASONS[m] for m in missing)
    return kept


def signal_weights(segments: list[Segment], exc: dict, speed: bool = True) -> list[list[float]]:
    """Residual weight (1/scale) of pitch, yaw, speeds and currents per segment; 0 for signals that never moved.

    One list of six weights per segment: pitch, yaw [1/rad], speed0, speed1 [s/rad], current0,
    current1 [1/A]; ``exc`` is :func:`excitation` of the training data; ``speed=False`` leaves the
    motor signals out.
    """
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
