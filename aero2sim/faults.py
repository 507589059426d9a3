"""Faults: actuator loss of effectiveness, propeller blade breaks, sensor faults.

Formulas and the reasons for them are in ``docs/model.md`` (section *Faults*).

* Loss of effectiveness (paper eq. 4.11): the force and reaction torque of rotor
  ``i`` are scaled by ``1 - gamma_i(t)``; :func:`loe_profile` gives the time shape.
* Blade breaks: :func:`blade_break_effects` maps which blades are broken and how
  much of each span is lost to thrust and drag retention, removed mass, rotor
  inertia change, a 1P imbalance (``m e``) and a 1P thrust-asymmetry hub moment,
  and the effective ``gamma`` a loss-of-effectiveness model would see.
* Sensor faults (bias, drift, stuck, outliers): :class:`SensorFault`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ._validation import check_option, check_range
from .errors import ParameterError
from .params import MOTOR_ARMATURE_INERTIA, HardwareParams

__all__ = [
    "LOE_PROFILES",
    "PATTERNS",
    "SENSOR_FAULT_KINDS",
    "loe_profile",
    "broken_blade_indices",
    "BladeBreakEffects",
    "blade_break_effects",
    "SensorFault",
]

LOE_PROFILES = ("abrupt", "incipient", "intermittent")
PATTERNS = ("spread", "adjacent")
SENSOR_FAULT_KINDS = ("bias", "drift", "stuck", "outliers")


def loe_profile(t, onset, profile: str = "abrupt", ramp: float = 5.0, period: float = 4.0, duty: float = 0.5):
    """Fault activation in [0, 1] at times ``t`` [s].

    Parameters
    ----------
    t : array_like
        Times [s]; broadcast against ``onset``.
    onset : array_like
        Fault start [s].
    profile : {"abrupt", "incipient", "intermittent"}
        Step at onset; linear ramp over ``ramp`` seconds; on/off square wave of
        ``period`` seconds with ``duty`` share on, starting on at onset.
    """
    check_option("profile", profile, LOE_PROFILES)
    t = np.asarray(t, dtype=float)
    dt = t - np.asarray(onset, dtype=float)
    if profile == "abrupt":
        return (dt >= 0).astype(float)
    if profile == "incipient":
        return np.clip(dt / max(ramp, 1e-12), 0.0, 1.0)
    return ((dt >= 0) & (np.mod(np.maximum(dt, 0.0), period) < duty * period)).astype(float)


def broken_blade_indices(n: int, pattern: str = "spread", n_blades: int = 8) -> np.ndarray:
    """Indices of ``n`` broken blades out of ``n_blades``.

    ``"spread"``: as evenly round the rotor as the count allows
    (``round(k n_blades / n)``), so 2, 4 and 8 of 8 are symmetric sets;
    ``"adjacent"``: blades ``0 .. n-1`` side by side.
    """
    check_option("pattern", pattern, PATTERNS)
    if not 0 <= n <= n_blades:
        raise ParameterError(f"broken blade count must be 0-{n_blades}; got {n}")
    if n == 0:
        return np.zeros(0, dtype=int)
    if pattern == "adjacent":
        return np.arange(n)
    return np.unique(np.round(np.arange(n) * n_blades / n).astype(int) % n_blades)


@dataclass(frozen=True)
class BladeBreakEffects:
    """What broken blades do to one rotor (all relative to the healthy rotor).

    Attributes
    ----------
    thrust_retention : float
        Thrust at equal rotor speed, share of healthy (``eta_T``).
    drag_retention : float
        Aerodynamic drag torque at equal speed, share of healthy (``eta_Q``).
    mass_removed : float
        [kg].
    inertia_removed : float
        Rotor inertia lost about its spin axis [kg m^2].
    imbalance : complex
        ``m e`` as a complex number in the rotor frame [kg m]: magnitude and
        phase of the mass imbalance (0 for symmetric sets).
    hub_moment_arm : complex
        Rotating thrust-asymmetry hub moment per newton of rotor thrust [m].
    gamma : float
        Effective loss of effectiveness at ``v_op``:
        ``1 - eta_T (Omega'/Omega)^2`` with ``Omega'`` the (faster) steady speed of the
        lighter, lower-drag rotor at the same voltage.
    """

    thrust_retention: float = 1.0
    drag_retention: float = 1.0
    mass_removed: float = 0.0
    inertia_removed: float = 0.0
    imbalance: complex = 0j
    hub_moment_arm: complex = 0j
    gamma: float = 0.0

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in ("imbalance", "hub_moment_arm"):
            d[k] = [float(np.real(d[k])), float(np.imag(d[k]))]
        return d


def blade_break_effects(blades, fraction=0.5, p: HardwareParams | None = None) -> BladeBreakEffects:
    """Physics of broken blades on one rotor.

    Parameters
    ----------
    blades : sequence of int
        Indices of broken blades (0 .. n_blades-1), e.g. from
        :func:`broken_blade_indices`.
    fraction : float or sequence of float
        Share of each broken blade's span (root ``hub_radius`` to tip
        ``rotor_radius``) lost from the tip, in [0, 1].
    p : HardwareParams

    Notes
    -----
    Blade element theory with uniform induced flow: a blade element at radius
    ``r`` makes thrust ``dT ~ r^2 dr`` and drag torque ``dQ ~ r^3 dr``. A blade cut
    from tip radius ``R`` to ``R' = R - f (R - r_h)`` keeps
    ``(R'^3 - r_h^3)/(R^3 - r_h^3)`` of its thrust and
    ``(R'^4 - r_h^4)/(R^4 - r_h^4)`` of its drag. Blade mass is uniform along the
    span; the removed piece (mass ``f m_b``) sits at its centroid radius.
    Blade ``b`` points at angle ``2 pi b / n_blades``; imbalance and hub moment
    are vector sums over blades, so symmetric sets cancel them.
    """
    p = p or HardwareParams()
    idx = np.asarray(blades, dtype=int).ravel()
    if idx.size and (idx.min() < 0 or idx.max() >= p.n_blades or np.unique(idx).size != idx.size):
        raise ParameterError(f"blade indices must be distinct in 0..{p.n_blades - 1}; got {idx.tolist()}")
    f = check_range("break fraction", np.broadcast_to(np.asarray(fraction, dtype=float), idx.shape), 0.0, 1.0)
    if idx.size == 0 or not np.any(f > 0):
        return BladeBreakEffects()
    R, rh, nb = p.rotor_radius, p.hub_radius, p.n_blades
    r_cut = R - f * (R - rh)
    rho_t = (r_cut**3 - rh**3) / (R**3 - rh**3)
    rho_q = (r_cut**4 - rh**4) / (R**4 - rh**4)
    eta_t = 1.0 - np.sum(1.0 - rho_t) / nb
    eta_q = 1.0 - np.sum(1.0 - rho_q) / nb
    dm = f * p.blade_mass
    r_c = 0.5 * (r_cut + R)  # centroid of the removed piece
    # mean r^2 of a uniform rod segment [r_cut, R]
    r2 = (R**3 - r_cut**3) / (3.0 * np.maximum(R - r_cut, 1e-12))
    # the blades' inertia cannot exceed the propeller's share of Jr (Jr minus the motor's armature): with
    # the priors (1 g blades: 1.3e-5 kg m^2 for eight, Jr - Jm = 7e-6) the removed inertia is scaled by
    # that share, so Jr stays above the armature's and the motor stays a first-order lag (docs/model.md 3)
    blades_inertia = nb * p.blade_mass * (R**3 - rh**3) / (3.0 * (R - rh))
    share = min(1.0, max(p.Jr - MOTOR_ARMATURE_INERTIA, 0.0) / blades_inertia) if blades_inertia > 0 else 0.0
    phase = np.exp(2j * np.pi * idx / nb)
    imbalance = complex(-np.sum(dm * r_c * phase))
    # thrust centre of a blade at 3/4 of its span; healthy share 1/nb of thrust each
    r_t = rh + 0.75 * (R - rh)
    hub = complex(-np.sum((1.0 - rho_t) / nb * r_t * phase))
    w0 = p.omega_op
    w1 = float(p.steady_speed(p.v_op, drag_scale=eta_q))
    gamma = 1.0 - eta_t * (w1 / w0) ** 2
    return BladeBreakEffects(
        thrust_retention=float(eta_t),
        drag_retention=float(eta_q),
        mass_removed=float(np.sum(dm)),
        inertia_removed=float(share * np.sum(dm * r2)),
        imbalance=imbalance,
        hub_moment_arm=hub,
        gamma=float(np.clip(gamma, 0.0, 1.0)),
    )


@dataclass(frozen=True)
class SensorFault:
    """A fault on one logged signal (paper's taxonomy, after Qi et al.).

    Attributes
    ----------
    signal : str
        Canonical signal name (``pitch``, ``yaw_rate``, ``accel_z``...).
    kind : {"bias", "drift", "stuck", "outliers"}
        ``bias``: adds ``value``; ``drift``: adds ``value * (t - onset)``
        (``value`` per second); ``stuck``: holds the value at onset;
        ``outliers``: adds spikes of size ``value`` (random sign) at a rate of
        ``rate`` per second.
    value : float
        In the signal's SI unit (per second for drift).
    onset : float
        [s].
    rate : float
        Outliers per second (``outliers`` only).
    """

    signal: str
    kind: str
    value: float = 0.0
    onset: float = 0.0
    rate: float = 5.0

    def __post_init__(self):
        check_option("sensor fault kind", self.kind, SENSOR_FAULT_KINDS)

    def _shift(self, t):
        """Additive error of ``bias`` / ``drift`` at times ``t >= onset`` [signal unit]."""
        return self.value if self.kind == "bias" else self.value * (t - self.onset)

    def apply(self, x: np.ndarray, t: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Return faulty copy of ``x`` (shape (T,)) sampled at ``t`` (shape (T,)), after the loop."""
        x = np.array(x, dtype=float, copy=True)
        on = t >= self.onset
        if not np.any(on):
            return x
        if self.kind in ("bias", "drift"):
            x[on] += self._shift(t[on])
        elif self.kind == "stuck":
            x[on] = x[int(np.argmax(on))]
        else:
            rng = rng or np.random.default_rng(0)
            dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
            hit = on & (rng.random(t.size) < self.rate * dt)
            x[hit] += self.value * rng.choice([-1.0, 1.0], size=int(hit.sum()))
        return x

    def sample(self, value: float, tk: float, dt: float, rng: np.random.Generator, history: np.ndarray) -> float:
        """Faulty value of one measurement at time ``tk`` inside the closed loop (what the controller sees).

        ``history`` holds the (faulty) values of the samples before ``tk``; outliers draw one random
        number per sample (where :meth:`apply` draws a whole record at once).
        """
        if tk < self.onset:
            return value
        if self.kind in ("bias", "drift"):
            return value + self._shift(tk)
        if self.kind == "stuck":
            k0 = int(np.ceil(self.onset / dt - 1e-9))
            return history[k0] if k0 < len(history) else value
        if rng.random() < self.rate * dt:
            return value + self.value * rng.choice([-1.0, 1.0])
        return value

    def to_dict(self) -> dict:
        return asdict(self)
