"""Units a mapping may declare for a source, and their conversion to SI units and radians.

A unit in brackets (``pitch[deg]``, ``pitch[counts:2880]``, ``speed0[rpm]``,
``time[ms]``) says what a foreign log's source holds; :func:`parse_unit` gives the
factor that converts it to the canonical signal's SI unit (``docs/log-format.md``,
*Units*), after checking that the unit measures what the signal measures
(:attr:`pipeline.signals.Signal.dimension`).
"""

from __future__ import annotations

import math

from aero2sim.params import G

from ..errors import InputError
from ..signals import is_canonical, signal
from ._hints import did_you_mean

__all__ = ["UNITS", "dimension", "parse_unit"]

#: unit name -> (dimension, factor to SI). ``counts:N`` (N counts per revolution; per
#: second for rates) and ``scale:K`` (any dimension, multiply by K) are parsed apart.
UNITS: dict[str, tuple[str, float]] = {
    "rad": ("angle", 1.0),
    "mrad": ("angle", 1e-3),
    "deg": ("angle", math.pi / 180.0),
    "rev": ("angle", 2.0 * math.pi),
    "rad/s": ("rate", 1.0),
    "deg/s": ("rate", math.pi / 180.0),
    "rpm": ("rate", 2.0 * math.pi / 60.0),
    "rev/s": ("rate", 2.0 * math.pi),
    "rps": ("rate", 2.0 * math.pi),
    "V": ("voltage", 1.0),
    "mV": ("voltage", 1e-3),
    "A": ("current", 1.0),
    "mA": ("current", 1e-3),
    "m/s^2": ("accel", 1.0),
    "m/s2": ("accel", 1.0),
    "g": ("accel", G),
    "mg": ("accel", G * 1e-3),
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "us": ("time", 1e-6),
    "ns": ("time", 1e-9),
    "1": ("any", 1.0),
}
_UNITS_LOWER = {k.lower(): v for k, v in UNITS.items()}


def dimension(canonical: str) -> str:
    """Quantity measured by ``canonical`` (:attr:`pipeline.signals.Signal.dimension`; ``"time"`` for time)."""
    if canonical == "time":
        return "time"
    return signal(canonical).dimension if is_canonical(canonical) else "any"


def parse_unit(unit: str | None, canonical: str) -> float:
    """Factor converting ``unit`` to SI for signal ``canonical``.

    Parameters
    ----------
    unit : str or None
        A name from :data:`UNITS` (case-insensitive), ``counts:N`` (N encoder counts
        per revolution; counts/s for rates) or ``scale:K``. None or ``""``: 1.
    canonical : str
        Target signal (or ``"time"``), to check that the unit's dimension fits.

    Raises
    ------
    InputError
        Unknown unit, or a unit of another dimension (e.g. ``pitch[V]``).
    """
    if unit is None or unit.strip() == "":
        return 1.0
    u = unit.strip().lower().replace(" ", "").replace("²", "^2").replace("µ", "u")
    want = dimension(canonical)
    if u.startswith(("counts:", "cpr:")):
        n = _positive_number(u.split(":", 1)[1], unit, canonical)
        dim, factor = ("angle" if want != "rate" else "rate"), 2.0 * math.pi / n
    elif u.startswith("scale:"):
        return _number(u.split(":", 1)[1], unit, canonical)
    elif u in _UNITS_LOWER:
        dim, factor = _UNITS_LOWER[u]
    else:
        hint = did_you_mean(unit.strip(), list(UNITS) + ["counts:N", "scale:K"])
        raise InputError(f"unknown unit {unit!r} for {canonical}{hint} (known: {', '.join(UNITS)}, counts:N, scale:K)")
    if dim not in ("any", want) and want != "any":
        raise InputError(
            f"unit {unit!r} is a unit of {dim} but {canonical} is measured as {want} "
            f"(units for {want}: {', '.join(k for k, v in UNITS.items() if v[0] == want)})"
        )
    return factor


def _number(text: str, unit: str, canonical: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"unit {unit!r} for {canonical}: {text!r} is not a number") from None
    if not math.isfinite(v) or v == 0:
        raise InputError(f"unit {unit!r} for {canonical}: the factor must be finite and non-zero")
    return v


def _positive_number(text: str, unit: str, canonical: str) -> float:
    v = _number(text, unit, canonical)
    if v <= 0:
        raise InputError(f"unit {unit!r} for {canonical}: counts per revolution must be > 0")
    return v
