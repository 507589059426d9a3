"""Scenarios: what one simulated run does (reference, faults, variation, seed).

A :class:`Scenario` is plain data; :func:`aero2sim.simulation.simulate` turns a list
of them into a batch. Every random draw of a run comes from
``numpy.random.default_rng(scenario.seed)``, so a run is the same whatever batch
it is simulated in.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ._validation import check_option, check_range
from .errors import ParameterError
from .faults import LOE_PROFILES, PATTERNS, SensorFault
from .params import HardwareParams

__all__ = [
    "REFERENCES",
    "SCENARIO_SETS",
    "Scenario",
    "reference_signal",
    "vary_params",
    "VARIED_FIELDS",
    "paper_scenarios",
    "PAPER_CONDITIONS",
    "random_scenarios",
]

REFERENCES = ("square", "steps", "sine", "none", "freedecay")
#: Named scenario sets of ``aero2 simulate --scenario`` (built by :func:`pipeline.simulation.scenarios`).
#: ``train`` and ``heldout`` are the classifier's designed sets (:mod:`aero2sim.design`).
SCENARIO_SETS = ("paper", "random", "fig7", "train", "heldout")

#: hardware parameters scaled by (1 + variation * U(-1, 1)) per run
VARIED_FIELDS = (
    "Jp",
    "Jy",
    "Dp",
    "Dy",
    "Ksp",
    "Kpp",
    "Kyy",
    "Kyp",
    "Kpy",
    "km",
    "Rm",
    "Jr",
    "motor_drag",
    "coulomb_pitch",
    "coulomb_yaw",
)


@dataclass
class Scenario:
    """One run: reference, faults, parameter variation and seed.

    Attributes
    ----------
    duration : float
        [s].
    reference : {"square", "steps", "sine", "none", "freedecay"}
        ``square``: pitch +-``pitch_amp`` switching every ``pitch_half`` s, yaw
        +-``yaw_amp`` every ``yaw_half`` s (the real rigs' test); ``steps``:
        random levels in +-amp held 3-10 s; ``sine``: amp sin(2 pi t / (2 half));
        ``none``: regulate at zero; ``freedecay``: open loop (controller off),
        released from ``initial`` (default pitch 0.35 rad).
    pitch_amp, yaw_amp : float
        [rad].
    pitch_half, yaw_half : float
        Half-periods / nominal hold times [s].
    gamma : (float, float)
        Loss of effectiveness per motor, 0..1.
    onset : float
        Fault onset [s] (applies to ``gamma``; blade breaks are present from 0).
    profile : {"abrupt", "incipient", "intermittent"}
    ramp, period, duty : float
        Shape of the ``incipient`` ramp [s] and ``intermittent`` on/off [s, share].
    blades : (int, int)
        Broken blades per motor, 0-8.
    pattern : {"spread", "adjacent"}
    break_fraction : float
        Share of each broken blade's span lost.
    sensor_faults : list of SensorFault
    variation : float
        Relative spread of the hardware parameters (0.1 -> +-10 %).
    noise : float
        Multiplier on the sensor noise levels.
    gust : float
        SD of a random disturbance torque on each axis [N m] (0 = none).
    initial : (4,) or None
        Initial ``[pitch, yaw, pitch_rate, yaw_rate]``.
    rig : dict
        Hardware parameters of this run's rig (:class:`~aero2sim.params.HardwareParams` field ->
        value), replacing those of the base parameters before ``variation`` is applied: e.g.
        ``{"Jr": 3.3e-5, "static_yaw": 0.008}`` for a rig with slower rotors and a sticky yaw.
    seed : int
    name : str
    """

    duration: float = 60.0
    reference: str = "square"
    pitch_amp: float = float(np.deg2rad(20.0))
    yaw_amp: float = float(np.deg2rad(45.0))
    pitch_half: float = 10.0
    yaw_half: float = 12.5
    gamma: tuple[float, float] = (0.0, 0.0)
    onset: float = 0.0
    profile: str = "abrupt"
    ramp: float = 5.0
    period: float = 4.0
    duty: float = 0.5
    blades: tuple[int, int] = (0, 0)
    pattern: str = "spread"
    break_fraction: float = 0.5
    sensor_faults: list = field(default_factory=list)
    variation: float = 0.0
    noise: float = 1.0
    gust: float = 0.0
    initial: tuple | None = None
    rig: dict = field(default_factory=dict)
    seed: int = 0
    name: str = "custom"

    def __post_init__(self):
        check_option("reference", self.reference, REFERENCES)
        check_option("profile", self.profile, LOE_PROFILES)
        check_option("pattern", self.pattern, PATTERNS)
        check_range("duration", self.duration, 0.0, 1e6, inclusive=False)
        self.gamma = tuple(float(g) for g in check_range("gamma", self.gamma, 0.0, 1.0).reshape(-1))
        if len(self.gamma) != 2:
            raise ParameterError(f"gamma needs one value per motor; got {self.gamma}")
        b = tuple(int(x) for x in np.asarray(self.blades).reshape(-1))
        if len(b) != 2 or not all(0 <= x <= 8 for x in b):
            raise ParameterError(f"blades must be two counts in 0-8; got {self.blades}")
        self.blades = b
        check_range("break_fraction", self.break_fraction, 0.0, 1.0)
        check_range("variation", self.variation, 0.0, 0.9)
        check_range("noise", self.noise, 0.0, 1e3)
        check_range("gust", self.gust, 0.0, 10.0)
        check_range("onset", self.onset, 0.0)
        self.sensor_faults = [s if isinstance(s, SensorFault) else SensorFault(**s) for s in self.sensor_faults]
        self.rig = dict(self.rig or {})
        known = set(HardwareParams.__dataclass_fields__)
        unknown = sorted(set(self.rig) - known)
        if unknown:
            raise ParameterError(f"rig names unknown hardware parameter(s) {unknown}")

    def replace(self, **kw) -> Scenario:
        return replace(self, **kw)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["sensor_faults"] = [s.to_dict() for s in self.sensor_faults]
        return d


def reference_signal(sc: Scenario, t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Pitch and yaw references (T, 2) [rad] of a scenario at times ``t``."""
    amp = np.array([sc.pitch_amp, sc.yaw_amp])
    half = np.array([sc.pitch_half, sc.yaw_half])
    tt = t[:, None]
    if sc.reference == "square":
        k = np.floor(tt / half)
        if np.isfinite(k).all() and np.abs(k).max(initial=0.0) < 2.0**52:
            # floor(t / half) is a whole number held exactly in int64: its last bit says what ``% 2 == 0``
            # says, without numpy's float remainder (several times the cost)
            return amp * np.where((k.astype(np.int64) & 1).astype(bool), -1.0, 1.0)
        return amp * np.where(k % 2 == 0, 1.0, -1.0)
    if sc.reference == "sine":
        return amp * np.sin(np.pi * tt / half)
    if sc.reference == "steps":
        out = np.zeros((t.size, 2))
        for j in range(2):
            t0 = 0.0
            while t0 < t[-1] + 1e-12:
                hold = rng.uniform(0.3, 1.0) * half[j]
                level = rng.uniform(-1.0, 1.0) * amp[j]
                # the samples t0 <= t < t0 + hold (t is increasing)
                out[np.searchsorted(t, t0) : np.searchsorted(t, t0 + hold), j] = level
                t0 += hold
        return out
    return np.zeros((t.size, 2))


def vary_params(base: HardwareParams, variation: float, rng: np.random.Generator) -> tuple[HardwareParams, dict]:
    """Scale :data:`VARIED_FIELDS` by ``1 + variation * U(-1, 1)``; return params and the factors."""
    if variation <= 0:
        return base, {}
    f = 1.0 + variation * rng.uniform(-1.0, 1.0, size=len(VARIED_FIELDS))
    factors = dict(zip(VARIED_FIELDS, map(float, f)))
    return base.replace(**{k: getattr(base, k) * v for k, v in factors.items()}), factors


#: The paper's five propeller conditions: (name, blades per motor). The 1-blade
#: break is on motor0; 2, 4 and 8 breaks are split half per motor (paper Fig. 6).
PAPER_CONDITIONS = (
    ("healthy", (0, 0)),
    ("1-blade", (1, 0)),
    ("2-blade", (1, 1)),
    ("4-blade", (2, 2)),
    ("8-blade", (4, 4)),
)


def paper_scenarios(duration: float = 60.0, seed: int = 0, **kw) -> list[Scenario]:
    """The paper's five conditions as scenarios (square-wave reference by default)."""
    return [
        Scenario(duration=duration, blades=b, seed=seed + i, name=n, **kw) for i, (n, b) in enumerate(PAPER_CONDITIONS)
    ]


def random_scenarios(n: int, seed: int = 0, duration: float = 60.0, **kw) -> list[Scenario]:
    """``n`` runs with random faults for training sets: healthy, LOE or blade breaks.

    A third healthy, a third LOE on one or both motors (gamma in 0.05-0.8), a third
    blade breaks (1-8 per motor, random pattern and fraction 0.2-1); references
    square or random steps; +-10 % parameter variation; noise 0.5-2x.
    """
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        kind = i % 3
        g, b = (0.0, 0.0), (0, 0)
        which = rng.integers(0, 3)  # motor0, motor1, both
        if kind == 1:
            gv = rng.uniform(0.05, 0.8, 2)
            g = (gv[0] if which != 1 else 0.0, gv[1] if which != 0 else 0.0)
        elif kind == 2:
            bv = rng.integers(1, 9, 2)
            b = (int(bv[0]) if which != 1 else 0, int(bv[1]) if which != 0 else 0)
        out.append(
            Scenario(
                duration=duration,
                reference=str(rng.choice(["square", "steps"])),
                gamma=g,
                blades=b,
                onset=float(rng.uniform(0.0, duration / 3)) if kind == 1 else 0.0,
                pattern=str(rng.choice(PATTERNS)),
                break_fraction=float(rng.uniform(0.2, 1.0)),
                variation=0.1,
                noise=float(rng.uniform(0.5, 2.0)),
                seed=int(rng.integers(0, 2**31 - 1)),
                name=("healthy", "loe", "blades")[kind],
                **kw,
            )
        )
    return out
