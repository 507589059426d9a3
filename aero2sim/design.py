"""Designed scenario sets for the classifier: a stratified training set and a shifted held-out set.

A classifier learns what its training set spans, so the design (``docs/classifier.md``,
*Training-set design*) is stratified over what the model must tell apart -- healthy;
1-8 broken blades per motor, spread or adjacent, at any encoder position; pure loss of
effectiveness (abrupt, incipient, intermittent); sensor faults; both motors -- and spread
over the conditions a user's logs come from: square (the paper's), random-step, sine and
no reference; LQI, LQR, LQR with feedforward and Quanser's PD; rigs with slower rotors
(``Jr`` 1-4x the default, as the real rigs of ``../shared/real`` show) and a yaw held by
stiction; parameter variation, sensor noise, residual imbalance, gusts.

:func:`train_design` and :func:`heldout_design` return :class:`DesignedRun` items (a
scenario plus the controller that flies it and the blade at each rotor encoder's zero);
:func:`pipeline.simulation.simulate_design` simulates them. The held-out set is shifted
beyond training on purpose: unseen seeds and trajectories, a wider parameter mismatch,
more noise, more often gusts, and only faults a user would want found (a quarter of a
blade's span or more, gamma >= 0.05).

Every draw comes from ``numpy.random.default_rng(seed)``: the same call gives the same set.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ._validation import check_range
from .errors import ParameterError
from .faults import LOE_PROFILES, PATTERNS, SensorFault, blade_break_effects, broken_blade_indices, loe_profile
from .params import HardwareParams
from .scenarios import PAPER_CONDITIONS, Scenario

__all__ = [
    "FAULT_CLASSES",
    "DesignSpec",
    "DesignedRun",
    "TRAIN_SPEC",
    "HELDOUT_SPEC",
    "design",
    "train_design",
    "heldout_design",
    "healthy_design",
    "paper_design",
    "separable_gamma",
    "BASELINE_SECONDS",
]

#: Fault classes of a design, in the order their shares are given (:attr:`DesignSpec.shares`).
FAULT_CLASSES = ("healthy", "propeller", "propeller_both", "actuator", "actuator_both", "sensor")

#: Sensor faults a design draws: signal -> (group, size range of a bias [signal unit]); drift is that
#: size per 10 s, outliers are spikes of 4x it, ``stuck`` holds the value at onset.
_SENSOR_SIZES = {
    "pitch": ("state", (0.01, 0.05)),
    "yaw": ("state", (0.02, 0.1)),
    "pitch_rate": ("state", (0.02, 0.1)),
    "yaw_rate": ("state", (0.02, 0.1)),
    "speed0": ("motor", (5.0, 20.0)),
    "speed1": ("motor", (5.0, 20.0)),
    "current0": ("motor", (0.02, 0.1)),
    "current1": ("motor", (0.02, 0.1)),
    "accel_x": ("imu", (0.2, 1.0)),
    "accel_y": ("imu", (0.2, 1.0)),
    "accel_z": ("imu", (0.2, 1.0)),
    "gyro_z": ("imu", (0.02, 0.1)),
}


@dataclass(frozen=True)
class DesignSpec:
    """The ranges a design draws from (uniform unless said otherwise).

    Attributes
    ----------
    shares : tuple of float
        Share of each of :data:`FAULT_CLASSES` (normalised); runs are dealt out in that
        proportion and shuffled, so every class is present in any set of >= 20 runs.
    controllers : dict
        Controller name -> share.
    references : dict
        Reference kind -> share (``square``, ``steps``, ``sine``, ``none``).
    pitch_amp_deg, yaw_amp_deg, pitch_half, yaw_half : (float, float)
        Reference amplitudes [deg] and half-periods / hold times [s].
    blade_fraction : (float, float)
        Share of each broken blade's span lost.
    gamma : (float, float)
        Loss of effectiveness of an actuator fault.
    onset_share : float
        Latest onset of an actuator or sensor fault, as a share of the duration.
    variation : float
        Relative spread of the plant parameters (0.1 -> +-10 %).
    noise : (float, float)
        Sensor noise multiplier.
    gust_share, gust : float, (float, float)
        Share of runs with a random disturbance torque, and its SD range [N m].
    jr_scale : (float, float)
        Rotor inertia multiplier, log-uniform (the real rigs' rotors are 3-4x slower).
    stiction_share, static_yaw : float, (float, float)
        Share of runs whose yaw is held by stiction, and the breakaway torque range [N m].
    imbalance_scale : (float, float)
        Residual (healthy) imbalance multiplier, log-uniform.
    """

    shares: tuple = (0.26, 0.26, 0.12, 0.16, 0.08, 0.12)
    controllers: dict = field(default_factory=lambda: {"lqi": 0.4, "pd": 0.3, "lqr": 0.15, "lqr_ff": 0.15})
    references: dict = field(default_factory=lambda: {"square": 0.35, "steps": 0.3, "sine": 0.2, "none": 0.15})
    pitch_amp_deg: tuple = (10.0, 25.0)
    yaw_amp_deg: tuple = (20.0, 60.0)
    pitch_half: tuple = (6.0, 14.0)
    yaw_half: tuple = (8.0, 16.0)
    blade_fraction: tuple = (0.2, 1.0)
    gamma: tuple = (0.04, 0.9)
    onset_share: float = 0.5
    variation: float = 0.1
    noise: tuple = (0.5, 2.0)
    gust_share: float = 0.35
    gust: tuple = (2e-4, 1.5e-3)
    jr_scale: tuple = (1.0, 4.0)
    stiction_share: float = 0.3
    static_yaw: tuple = (1e-3, 8e-3)
    imbalance_scale: tuple = (0.5, 2.0)

    def __post_init__(self):
        if len(self.shares) != len(FAULT_CLASSES) or min(self.shares) < 0 or sum(self.shares) <= 0:
            raise ParameterError(f"shares needs {len(FAULT_CLASSES)} non-negative numbers; got {self.shares}")
        check_range("variation", self.variation, 0.0, 0.9)
        check_range("blade_fraction", self.blade_fraction, 0.0, 1.0)
        check_range("gamma", self.gamma, 0.0, 1.0)


#: The training set's ranges.
TRAIN_SPEC = DesignSpec()
#: The held-out set: unseen seeds and trajectories, +-15 % mismatch, more noise and gusts, breaks of at
#: least a quarter span and gamma >= 0.05 (what the targets are stated on), >= a third healthy.
HELDOUT_SPEC = DesignSpec(
    shares=(0.36, 0.24, 0.1, 0.14, 0.06, 0.1),
    pitch_amp_deg=(8.0, 30.0),
    yaw_amp_deg=(15.0, 70.0),
    pitch_half=(5.0, 16.0),
    yaw_half=(6.0, 18.0),
    blade_fraction=(0.25, 1.0),
    gamma=(0.05, 0.9),
    variation=0.15,
    noise=(1.0, 3.0),
    gust_share=0.4,
    gust=(2e-4, 1.5e-3),
)


@dataclass(frozen=True)
class DesignedRun:
    """One run of a design: its scenario, the controller that flies it, the blade at each encoder zero.

    Attributes
    ----------
    scenario : Scenario
    controller : str
        A name of :data:`aero2sim.control.CONTROLLER_KINDS`.
    blade_zero : (int, int)
        Per rotor, the blade (0-7) that lies at the rotor encoder's zero angle. The simulator
        counts blades from the encoder zero; a real propeller sits at any angle on its shaft,
        so the broken blades' indices as a log sees them are ``(b + blade_zero) mod 8``
        (:func:`pipeline.simulation.simulate_design` turns the logged angle accordingly).
    fault_class : str
        One of :data:`FAULT_CLASSES`.
    """

    scenario: Scenario
    controller: str = "lqi"
    blade_zero: tuple = (0, 0)
    fault_class: str = "healthy"

    def activity(self, t0: float, t1: float, t=None, voltage=None) -> float:
        """Share of the stretch [t0, t1] s in which the run's fault acts: a loss of effectiveness's mean
        activation (:func:`~aero2sim.faults.loe_profile`), a sensor fault's share after its onset, 1 for broken
        blades (there from the start), 0 for a healthy run.

        With the simulated log's sample times ``t`` (T,) [s from its start] and motor ``voltage`` (T, 2) [V],
        a rotor fault counts only where a faulty motor is driven (``|u| >=`` :data:`DRIVEN_VOLTS`): a loss of
        effectiveness scales the thrust ``(1 - gamma) F(u)``, and broken blades change the thrust, drag and
        imbalance of a turning rotor; a motor held at 0 V (no reference, no gust: the balanced body needs no
        thrust) has no thrust to lose and its rotor stands still -- the log is the healthy one, bit for bit.
        """
        sc = self.scenario
        logged = (max(sc.gamma) > 0 or max(sc.blades) > 0) and t is not None and voltage is not None
        if logged:  # a rotor fault, judged on the log's own samples
            t = np.asarray(t, float)
            sel = (t >= t0) & (t < t1)
            if not sel.any():
                return 0.0
            t = t[sel]
        else:
            t = np.linspace(t0, t1, max(2, int((t1 - t0) * 50)))
        if max(sc.gamma) > 0:
            act, faulty = loe_profile(t, sc.onset, sc.profile, sc.ramp, sc.period, sc.duty), np.asarray(sc.gamma) > 0
        elif max(sc.blades) > 0:
            act, faulty = np.ones(t.size), np.asarray(sc.blades) > 0
        elif sc.sensor_faults:
            return float(np.mean(t >= min(f.onset for f in sc.sensor_faults)))
        else:
            return 0.0
        if logged:
            act = act * (np.abs(np.asarray(voltage, float)[sel][:, faulty]) >= DRIVEN_VOLTS).any(1)
        return float(np.mean(act))

    def separable(self, t0: float, t1: float, active: float | None = None) -> bool:
        """Whether the stretch's fault can be told from the rig's variation (``docs/classifier.md``, *Identifiability*).

        Healthy: always. Acting less than half the stretch: no. A loss of effectiveness: if the stretch holds
        :data:`BASELINE_SECONDS` before its onset (before and after on the same rig), or gamma reaches
        :func:`separable_gamma` of the run's variation. Blades on one motor: yes (the motor0/motor1 ratios
        of drag, inertia and imbalance cancel the variation). Blades on both: yes if a rotor's 1P imbalance
        exceeds the largest residual one, or both rotors' drag retention lies below the healthy range
        ``1 - v``. A sensor fault: yes. ``active``: the stretch's :meth:`activity` where already computed
        (from the log's voltages).
        """
        sc = self.scenario
        if self.fault_class == "healthy" or (max(sc.gamma) <= 0 and max(sc.blades) <= 0 and not sc.sensor_faults):
            return True
        if (self.activity(t0, t1) if active is None else active) < 0.5:
            return False
        v = sc.variation
        if max(sc.gamma) > 0 and max(sc.blades) == 0:
            return bool(sc.onset - t0 >= BASELINE_SECONDS or max(sc.gamma) >= separable_gamma(v))
        if min(sc.blades) == 0:
            return True
        if max(sc.blades) > 0:
            p = HardwareParams()
            fx = [blade_break_effects(broken_blade_indices(b, sc.pattern, 8), sc.break_fraction, p) for b in sc.blades]
            largest = 1.5 * (sc.rig or {}).get(
                "residual_imbalance", p.residual_imbalance
            )  # the simulator's x U(0.5, 1.5)
            if max(abs(f.imbalance) for f in fx) > largest:
                return True
            return bool(max(f.drag_retention for f in fx) * (1 + 0.9 * v) < 1 - 0.99 * v)
        return True


#: Smallest motor voltage [V] at which a loss of effectiveness acts on the log (:meth:`DesignedRun.activity`):
#: 1 % of the 24 V range, where the thrust is ~0.1 % of full (thrust ~ speed^2 ~ u^2 at low speed).
DRIVEN_VOLTS = 0.25
#: Healthy stretch [s] a row needs before a loss of effectiveness' onset for the before/after comparison on the
#: same rig (which cancels the rig's variation) to count as separable.
BASELINE_SECONDS = 2.0
#: No false alarm in 1/alpha healthy rigs while 1 - beta of the faulty ones are found (:func:`separable_gamma`).
_ALPHA, _BETA = 0.005, 0.05


def separable_gamma(variation: float, speed_logged: bool = True, draws: int = 100_000) -> float:
    """Smallest loss of effectiveness separable from the rig's variation when the fault is there all along.

    A rotor's thrust gain is judged against the nominal rig: ``(1 - gamma) f`` with ``f = K_direct / J``
    of a rig drawn as the simulator draws it (each factor ``1 + v U(-1, 1)``), times the squared speed
    factor of the nominal motor model (km, Rm, drag varied) where the speed is not logged. Separable
    where ``(1 - gamma) q_{1-beta}(f) < q_alpha(f)``: ``1 - q_alpha / q_{1-beta}`` (alpha 0.005, beta 0.05;
    ``docs/classifier.md``, *Identifiability*). A fixed seed: the same value on every call.
    """
    if variation <= 0:
        return 0.0
    rng = np.random.default_rng(12345)
    u = lambda: 1.0 + variation * rng.uniform(-1.0, 1.0, draws)  # noqa: E731
    f = u() / u()
    if not speed_logged:
        from .motor import steady_speed

        p = HardwareParams()
        f = f * (steady_speed(p.v_op, p.km * u(), p.Rm * u(), p.motor_drag * u()) / p.omega_op) ** 2
    return float(1.0 - np.quantile(f, _ALPHA) / np.quantile(f, 1.0 - _BETA))


def _pick(rng: np.random.Generator, shares: dict) -> str:
    names = list(shares)
    p = np.asarray([shares[k] for k in names], float)
    return names[int(rng.choice(len(names), p=p / p.sum()))]


def _deal(n: int, shares, rng: np.random.Generator) -> list[str]:
    """``n`` class names in proportion to ``shares`` (largest remainders), shuffled."""
    p = np.asarray(shares, float) / float(np.sum(shares))
    counts = np.floor(p * n).astype(int)
    for k in np.argsort(-(p * n - counts))[: n - counts.sum()]:
        counts[k] += 1
    out = [c for c, k in zip(FAULT_CLASSES, counts) for _ in range(k)]
    return [out[i] for i in rng.permutation(n)]


def _sensor_fault(rng: np.random.Generator, duration: float, onset_share: float) -> SensorFault:
    name = str(rng.choice(list(_SENSOR_SIZES)))
    lo, hi = _SENSOR_SIZES[name][1]
    kind = str(rng.choice(["bias", "drift", "stuck", "outliers"]))
    size = float(rng.uniform(lo, hi)) * float(rng.choice([-1.0, 1.0]))
    onset = float(rng.uniform(0.0, onset_share * duration))
    if kind == "drift":
        size /= 10.0
    elif kind == "outliers":
        size = 4.0 * abs(size)
    return SensorFault(name, kind, size, onset, rate=float(rng.uniform(1.0, 5.0)))


def _run(cls: str, spec: DesignSpec, rng: np.random.Generator, duration: float, seed: int) -> DesignedRun:
    """One run of fault class ``cls``; every draw in a fixed order."""
    u = lambda r: float(rng.uniform(*r))  # noqa: E731
    logu = lambda r: float(np.exp(rng.uniform(np.log(r[0]), np.log(r[1]))))  # noqa: E731
    controller = _pick(rng, spec.controllers)
    reference = _pick(rng, spec.references)
    kw = dict(
        duration=duration,
        reference=reference,
        pitch_amp=float(np.deg2rad(u(spec.pitch_amp_deg))),
        yaw_amp=float(np.deg2rad(u(spec.yaw_amp_deg))),
        pitch_half=u(spec.pitch_half),
        yaw_half=u(spec.yaw_half),
        variation=spec.variation,
        noise=u(spec.noise),
    )
    gust = u(spec.gust) if rng.random() < spec.gust_share else 0.0
    rig = {"Jr": 1.1e-5 * logu(spec.jr_scale), "residual_imbalance": 2.0e-6 * logu(spec.imbalance_scale)}
    if rng.random() < spec.stiction_share:
        rig["static_yaw"] = u(spec.static_yaw)
    blade_zero = (int(rng.integers(0, 8)), int(rng.integers(0, 8)))
    which = int(rng.integers(0, 2))  # the faulty motor of a single-motor fault
    both = cls.endswith("_both")
    faults: dict = {}
    if cls.startswith("propeller"):
        n = rng.integers(1, 9, size=2)
        if both and rng.random() < 0.3:  # the paper's conditions break the same count on both rotors
            n[1] = n[0]
        blades = (int(n[0]), int(n[1])) if both else ((int(n[0]), 0) if which == 0 else (0, int(n[0])))
        faults = dict(blades=blades, pattern=str(rng.choice(PATTERNS)), break_fraction=u(spec.blade_fraction))
    elif cls.startswith("actuator"):
        g = [u(spec.gamma), u(spec.gamma)]
        gamma = (g[0], g[1]) if both else ((g[0], 0.0) if which == 0 else (0.0, g[0]))
        profile = str(rng.choice(LOE_PROFILES, p=[0.5, 0.25, 0.25]))
        faults = dict(
            gamma=gamma,
            profile=profile,
            onset=u((0.0, spec.onset_share * duration)),
            ramp=u((2.0, 8.0)),
            period=u((2.0, 6.0)),
            duty=u((0.3, 0.7)),
        )
    elif cls == "sensor":
        faults = dict(sensor_faults=[_sensor_fault(rng, duration, spec.onset_share)])
    sc = Scenario(gust=gust, rig=rig, seed=seed, name=cls, **kw, **faults)
    return DesignedRun(sc, controller, blade_zero, cls)


def design(n: int, spec: DesignSpec, seed: int = 0, duration: float = 30.0) -> list[DesignedRun]:
    """``n`` runs drawn from ``spec`` (classes dealt in proportion to ``spec.shares``).

    Parameters
    ----------
    n : int
        Number of runs (>= 1).
    spec : DesignSpec
    seed : int
        Seed of the design; each run gets its own simulation seed from it.
    duration : float
        Run length [s].

    Returns
    -------
    list of DesignedRun
    """
    if int(n) < 1:
        raise ParameterError(f"a design needs at least 1 run; got {n}")
    check_range("duration", duration, 0.0, 1e6, inclusive=False)
    rng = np.random.default_rng(seed)
    classes = _deal(int(n), spec.shares, rng)
    seeds = rng.integers(0, 2**31 - 1, size=int(n))
    return [_run(c, spec, np.random.default_rng(int(s)), float(duration), int(s)) for c, s in zip(classes, seeds)]


def train_design(n: int, seed: int = 0, duration: float = 30.0, spec: DesignSpec = TRAIN_SPEC) -> list[DesignedRun]:
    """The training set: ``n`` runs of :data:`TRAIN_SPEC` (see :func:`design`)."""
    return design(n, spec, seed, duration)


def paper_design(duration: float = 60.0, seed: int = 0) -> list[DesignedRun]:
    """The paper's five propeller conditions (nominal rig, square wave, LQI) as designed runs."""
    return [
        DesignedRun(
            Scenario(duration=duration, blades=b, seed=seed + i, name=f"paper-{name}"),
            "lqi",
            (0, 0),
            "healthy" if name == "healthy" else "propeller" if b[1] == 0 else "propeller_both",
        )
        for i, (name, b) in enumerate(PAPER_CONDITIONS)
    ]


def heldout_design(
    n: int, seed: int = 1, duration: float = 30.0, spec: DesignSpec = HELDOUT_SPEC, paper: bool = True
) -> list[DesignedRun]:
    """The shifted held-out set: ``n`` runs of :data:`HELDOUT_SPEC`, then the paper's five conditions.

    Seeds of the held-out runs are drawn from ``seed`` by a generator of its own
    (``seed + 7919``), so a training set and a held-out set built with the same ``seed``
    never share a run.
    """
    runs = design(n, spec, seed + 7919, duration)
    return runs + (paper_design(60.0, seed) if paper else [])


#: Seed offset of :func:`healthy_design`'s runs (a prime apart from the held-out set's, so the two never share a run).
_HEALTHY_SEED = 104_729


def healthy_design(n: int, seed: int = 0, duration: float = 30.0, spec: DesignSpec = HELDOUT_SPEC) -> list[DesignedRun]:
    """``n`` healthy runs of the held-out conditions (``spec`` with every share on ``healthy``): the false-alarm check.

    The held-out set holds about a third healthy runs, too few to state a false-alarm rate of 1 in 200; this set
    gives the rate its own sample (``reports/metrics.json`` ``healthy``). Rigs, references, controllers, noise,
    gusts and stiction are drawn as in ``spec``; seeds from ``seed + 104729``, so it shares no run with
    :func:`train_design` or :func:`heldout_design` of the same ``seed``.
    """
    only = replace(spec, shares=tuple(1.0 if c == "healthy" else 0.0 for c in FAULT_CLASSES))
    return design(n, only, seed + _HEALTHY_SEED, duration)
