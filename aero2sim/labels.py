"""Fault labels of a run: what is wrong with each rotor, typed once for the simulator and the pipeline.

:func:`aero2sim.simulation.simulate` labels every run it makes with a :class:`FaultLabels`;
the pipeline stores them in logs (the ``aero2.run`` MCAP metadata record, the label
columns of a feature table) and reads them back into the same type.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from .errors import ParameterError

__all__ = ["LOCATIONS", "FaultLabels"]

#: Fault locations, in the order of ``int(motor0 faulty) + 2 * int(motor1 faulty)``.
LOCATIONS = ("none", "motor0", "motor1", "both")


def _pair(name: str, value, typ=float) -> tuple:
    try:
        v = tuple(typ(x) for x in value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} needs one number per motor (2); got {value!r}") from None
    if len(v) != 2:
        raise ParameterError(f"{name} needs one value per motor (2); got {value!r}")
    return v


@dataclass
class FaultLabels:
    """Ground-truth (or user-declared) fault labels of a run.

    Attributes
    ----------
    blades : (int, int)
        Broken-blade count per motor, 0-8.
    break_fraction : (float, float)
        Share of each broken blade's span lost, 0-1.
    gamma : (float, float)
        Effective loss of effectiveness per motor (0 healthy ... 1 dead): the LOE fault
        combined with the thrust the broken blades lose, ``1 - (1 - gamma_LOE)(1 - gamma_blades)``.
    onset : float or None
        Fault start time [s]; None for a healthy run or a fault present from t=0.
    pattern : str or None
        Blade-break pattern (``"spread"``, ``"adjacent"`` or an explicit list).
    profile : str
        Time profile of the LOE fault: ``"abrupt"``, ``"incipient"``, ``"intermittent"``.
    sensor_fault : dict or None
        Optional sensor fault, e.g. ``{"signal": "pitch", "kind": "bias", "value": 0.02}``.
    """

    blades: tuple[int, int] = (0, 0)
    break_fraction: tuple[float, float] = (0.0, 0.0)
    gamma: tuple[float, float] = (0.0, 0.0)
    onset: float | None = None
    pattern: str | None = None
    profile: str = "abrupt"
    sensor_fault: dict | None = None

    def __post_init__(self):
        self.blades = _pair("blades", self.blades, int)
        self.break_fraction = _pair("break_fraction", self.break_fraction)
        self.gamma = _pair("gamma", self.gamma)
        if any(not 0 <= b <= 8 for b in self.blades):
            raise ParameterError(f"blades must be 0-8 per motor; got {self.blades}")
        if any(not 0.0 <= g <= 1.0 for g in self.gamma):
            raise ParameterError(f"gamma must lie in [0, 1] per motor; got {self.gamma}")
        if self.onset is not None:
            self.onset = float(self.onset)

    @property
    def faulty(self) -> tuple[bool, bool]:
        """Per motor: is anything wrong (broken blades or gamma > 0)?"""
        return tuple(bool(self.blades[i] > 0 or self.gamma[i] > 0) for i in range(2))

    @property
    def location(self) -> str:
        """``"none"``, ``"motor0"``, ``"motor1"`` or ``"both"``."""
        f0, f1 = self.faulty
        return LOCATIONS[int(f0) + 2 * int(f1)]

    def to_dict(self) -> dict:
        d = asdict(self)
        d["blades"], d["break_fraction"], d["gamma"] = map(list, (self.blades, self.break_fraction, self.gamma))
        return d

    @classmethod
    def from_dict(cls, d: dict | None) -> FaultLabels:
        """Inverse of :meth:`to_dict` (unknown keys are ignored; None or {} -> healthy)."""
        if not d:
            return cls()
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in known})
