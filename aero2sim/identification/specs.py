"""How each fittable parameter is searched: transforms, bounds, standard errors.

The simulation-error fit (:mod:`.simulation_error`) works on search variables, one
per parameter, chosen so the cost is well scaled: ``log(p / prior)`` for positive
gains and inertias, ``(p - prior) / scale`` for signed or possibly-zero torques,
``log(p / scale)`` for the Dahl pre-sliding stiffness whose prior 0 means "off".
Units are the parameters' own (:class:`~aero2sim.params.HardwareParams`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import HardwareParams

__all__ = [
    "ParamSpec",
    "PARAM_SPECS",
    "FITTABLE",
    "BODY",
    "DAHL_PAIRS",
    "OFFSET_SPEC",
    "ZSS_SPEC",
    "ONSET_SPEC",
    "RATE_SPEC",
    "to_search",
    "from_search",
    "search_bounds",
    "stderr_value",
    "rel_stderr",
    "clip_param",
]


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
    # breakaway torque of stick-slip friction [N m]: prior 0 = off (no static friction)
    "static_pitch": ParamSpec("lin", 0.0, 0.05, 1e-3, needs=("pitch",)),
    "static_yaw": ParamSpec("lin", 0.0, 0.05, 1e-3, needs=("yaw",)),
    # Dahl pre-sliding stiffness [N m/rad]: prior 0 = off (smoothed Coulomb friction); searched on a
    # log scale in [1e-4, 0.2] (at 0.2 the pre-sliding zone C/sigma is below an encoder count: Coulomb)
    "presliding_pitch": ParamSpec("logabs", 1e-4, 0.2, 0.01, needs=("pitch",)),
    "presliding_yaw": ParamSpec("logabs", 1e-4, 0.2, 0.01, needs=("yaw",)),
    "km": ParamSpec("log", 0.2, 5.0, needs=("speed",)),
    "Rm": ParamSpec("log", 0.2, 5.0, needs=("current",)),
    "Jr": ParamSpec("log", 0.05, 50.0, needs=("motor",)),
    "motor_drag": ParamSpec("log", 0.05, 50.0, needs=("motor",)),
    # reverse / forward thrust of each propeller: seen only where the motor runs both ways
    "reverse_thrust0": ParamSpec("log", 0.3, 2.0, needs=("pitch", "m0rev")),
    "reverse_thrust1": ParamSpec("log", 0.3, 2.0, needs=("yaw", "m1rev")),
}
#: Parameters :class:`~aero2sim.identification.Calibrator` may fit (all others keep the prior).
FITTABLE = tuple(PARAM_SPECS)
#: Parameters of the body (pitch and yaw dynamics), refit by the long-window stage.
BODY = (
    "Kpp",
    "Kyy",
    "Kpy",
    "Kyp",
    "Ksp",
    "Dp",
    "Dy",
    "coulomb_pitch",
    "coulomb_yaw",
    "presliding_pitch",
    "presliding_yaw",
)
#: Dahl pre-sliding stiffness and Coulomb friction of each axis (pitch, yaw)
DAHL_PAIRS = (("presliding_pitch", "coulomb_pitch"), ("presliding_yaw", "coulomb_yaw"))
#: Search spec of the per-log pitch offset [rad].
OFFSET_SPEC = ParamSpec("lin", -1.2, 1.2, 0.1)
#: Search spec of the Dahl pre-sliding zone ``z_ss = C / sigma`` [rad]: while an axis' pre-sliding
#: stiffness is fitted, its Coulomb torque is searched as ``sigma * z_ss``. Up to 0.05 rad (3 degrees,
#: 23 encoder counts): a pre-sliding zone is a micro-slip range of the bearings and cables; a longer
#: one is not pre-sliding but a hysteretic spring (see docs/calibration.md).
ZSS_SPEC = ParamSpec("logabs", 1e-5, 0.05, 0.01)
#: Search spec of a fitted switch-on time [s] (unbounded).
ONSET_SPEC = ParamSpec("lin", -1e9, 1e9, 0.05)
#: Search spec of a window's initial-rate correction, in units of 0.01 rad/s.
RATE_SPEC = ParamSpec("lin", -3.0, 3.0, 0.01)


def to_search(spec: ParamSpec, value: float, prior: float) -> float:
    """Search variable of ``value`` (``prior``: the parameter's prior, the origin of ``"log"``/``"lin"``)."""
    if spec.transform == "log":
        return float(np.log(value / prior))
    if spec.transform == "logabs":
        return float(np.log(max(value, spec.lo) / spec.scale))
    return float((value - prior) / spec.scale)


def from_search(spec: ParamSpec, x: float, prior: float) -> float:
    """Physical value of the search variable ``x`` (inverse of :func:`to_search`)."""
    if spec.transform == "log":
        return float(prior * np.exp(x))
    if spec.transform == "logabs":
        return float(spec.scale * np.exp(x))
    return float(prior + spec.scale * x)


def search_bounds(spec: ParamSpec, prior: float) -> tuple[float, float]:
    """``(lo, hi)`` of the search variable."""
    if spec.transform == "log":
        return float(np.log(spec.lo)), float(np.log(spec.hi))
    if spec.transform == "logabs":
        return float(np.log(spec.lo / spec.scale)), float(np.log(spec.hi / spec.scale))
    return (spec.lo - prior) / spec.scale, (spec.hi - prior) / spec.scale


def stderr_value(spec: ParamSpec, value: float, se_x: float) -> float:
    """Standard error of the physical value from the standard error ``se_x`` of its search variable."""
    return float(abs(value) * se_x) if spec.transform in ("log", "logabs") else float(spec.scale * se_x)


def rel_stderr(spec: ParamSpec, value: float, se: float) -> float:
    """Standard error relative to the value (log scales) or to max(|value|, search scale) (linear ones,
    which may sit at 0)."""
    den = abs(value) if spec.transform in ("log", "logabs") else max(abs(value), spec.scale)
    return float(se / max(den, 1e-300))


def clip_param(name: str, value: float, prior: HardwareParams) -> float:
    """``value`` of parameter ``name`` clipped to its search bounds (the prior's value if not finite, or not
    positive on a log scale)."""
    spec = PARAM_SPECS[name]
    p0 = getattr(prior, name)
    if spec.transform == "log":
        if not np.isfinite(value) or value <= 0:
            return p0
        return float(np.clip(value, p0 * spec.lo, p0 * spec.hi))
    if spec.transform == "logabs":
        return float(np.clip(value, spec.lo, spec.hi)) if np.isfinite(value) else p0
    return float(np.clip(value, spec.lo, spec.hi)) if np.isfinite(value) else p0
