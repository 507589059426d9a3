"""Model-based fits of one stretch of log: the body's torque balance and each motor's drive.

Least-squares fits of the rig's own equations of motion (``docs/model.md`` §2-3), each giving
a number that a fault moves and the reference flown does not:

* :func:`torque_balance` -- ``J q'' = Dt (K_direct g_m + K_cross g_other) - D q' - C sign(q') (- Ksp sin q
  + tau_0 cos q on pitch)``: how much thrust each rotor makes per thrust-equivalent volt, against
  the rig's nominal gain (a loss of effectiveness or broken blades lower it), and the constant
  pitch torque ``tau_0``: broken blades remove mass at their rotor, ``Dt`` from the pivot, and
  tilt the balance (front loss nose up, rear loss nose down; the healthy body has none);
* :func:`motor_drive` -- ``km i = Jr Omega' + c Omega|Omega|`` and ``V = Rm i + km Omega``: the
  propeller's drag coefficient against the nominal (a shorter blade drags less, so the rotor
  spins faster at the same voltage; an actuator fault does not change it), and ``km``, ``Jr``.

``docs/features.md`` gives the formulas and what each feature measures.
"""

from __future__ import annotations

import numpy as np

from aero2sim.params import G, HardwareParams

from ._filters import zero_phase

__all__ = [
    "BALANCE_KEYS",
    "SATURATED",
    "LOWPASS",
    "tach_aligned",
    "rotor_speed_model",
    "thrust_from_speed",
    "BalanceSignals",
    "torque_balance",
    "motor_drive",
]

#: Share of the voltage limit from which a command counts as saturated (the electrical fits leave it out).
SATURATED = 0.98

#: What :func:`torque_balance` returns, in table order.
BALANCE_KEYS = ("thrust0", "thrust1", "mass_offset", "fit_pitch", "fit_yaw", "cross0", "cross1")
#: Zero-phase low-pass corner of the fits [Hz]: keeps the body's motion (< 1 Hz), drops the 1P
#: vibration (> 8 Hz), tachometer and current noise.
LOWPASS = 2.0
#: Least rotor speed [rad/s] and body rate [rad/s] a sample needs to enter the fits (no stiction, no
#: reversal of the rotor, where friction laws differ from the model's).
_MIN_SPEED, _MIN_RATE = 10.0, 0.02


def _lowpass(x: np.ndarray, fs: float) -> np.ndarray:
    return zero_phase(x, "lowpass", LOWPASS, fs, order=2)


def _lstsq(X: np.ndarray, y: np.ndarray, min_rows: int) -> tuple[np.ndarray, float]:
    """Coefficients and R^2 of ``y ~ X``; NaNs where fewer than ``min_rows`` rows or a rank-deficient X."""
    nan = np.full(X.shape[1], np.nan), float("nan")
    if X.shape[0] < max(min_rows, 2 * X.shape[1]):
        return nan
    scale = np.sqrt(np.mean(X * X, axis=0))
    if np.any(scale == 0) or not np.isfinite(scale).all():
        return nan
    Xs = X / scale
    A = Xs.T @ Xs
    ev = np.linalg.eigvalsh(A)
    if ev[0] < 1e-10 * ev[-1]:  # (nearly) rank-deficient: the stretch does not separate the terms
        return nan
    beta = np.linalg.solve(A, Xs.T @ y)
    resid = y - Xs @ beta
    ss = float(np.sum((y - y.mean()) ** 2))
    return beta / scale, (1.0 - float(resid @ resid) / ss) if ss > 0 else float("nan")


def _lag(x: np.ndarray, fs: float, tau: float) -> np.ndarray:
    """First-order lag of time constant ``tau`` [s] along axis 0, started at rest on the first sample."""
    from scipy.signal import lfilter

    x = np.asarray(x, float)
    a = 1.0 - np.exp(-1.0 / (fs * tau))
    return lfilter([a], [1.0, -(1.0 - a)], x, axis=0, zi=(1.0 - a) * x[:1])[0]


def tach_aligned(x: np.ndarray, fs: float, p: HardwareParams) -> np.ndarray:
    """``x`` through the software tachometer's own low-pass (``p.tach_cutoff``), so it lines up with a logged speed."""
    return _lag(x, fs, 1.0 / (2 * np.pi * p.tach_cutoff))


def rotor_speed_model(voltage: np.ndarray, fs: float, p: HardwareParams) -> np.ndarray:
    """Rotor speeds [rad/s] of commanded voltages (T, 2) through the rig's nominal motor.

    The settled speed of each voltage (:meth:`HardwareParams.steady_speed`) through a first-order lag
    at the motor's small-signal time constant; no current limit.
    """
    return _lag(p.steady_speed(np.asarray(voltage, float)), fs, p.motor_time_constant)


def thrust_from_speed(speed: np.ndarray, p: HardwareParams) -> np.ndarray:
    """Thrust-equivalent voltage ``k_T Omega|Omega|`` [V] of rotor speeds [rad/s], shape kept."""
    w = np.asarray(speed, float)
    return p.thrust_coefficient * w * np.abs(w)


def _fit_pitch_yaw(q, w, g, dom, acc, keep0, fs: float, p: HardwareParams) -> dict:
    """The two torque-balance fits on the (filtered, sliced) arrays; see :func:`torque_balance`."""
    out = dict.fromkeys(BALANCE_KEYS, float("nan"))
    cross = (p.Kpy, p.Kyp)  # the other rotor's gain on this axis: motor1 on pitch, motor0 on yaw
    for j, direct in enumerate((p.Kpp, p.Kyy)):
        keep = keep0 & (np.abs(w[:, j]) > _MIN_RATE)
        cols = [g[:, j], g[:, 1 - j], dom[:, 1 - j], w[:, j], np.tanh(w[:, j] / _MIN_RATE)]
        if j == 0:
            cols += [np.sin(q[:, 0]), np.cos(q[:, 0])]
        beta, r2 = _lstsq(np.stack(cols, 1)[keep], acc[keep, j], int(2 * fs))
        J = p.Jp if j == 0 else p.Jy
        out[f"thrust{j}"] = float(beta[0] / (p.Dt * direct / J))
        out[f"cross{1 - j}"] = float(beta[1] / (p.Dt * cross[j] / J))
        out[("fit_pitch", "fit_yaw")[j]] = r2
        if j == 0:
            out["mass_offset"] = float(beta[-1] * p.Jp / (G * p.Dt) * 1e3)
    return out


def _drive(v, om, i, dom, keep0, fs: float, p: HardwareParams) -> dict:
    """The two motor fits on the (aligned, filtered, sliced) arrays; see :func:`motor_drive`."""
    keep = keep0 & (np.abs(om) > _MIN_SPEED) & (np.abs(i) < 0.9 * p.i_max)
    ke = keep & (np.abs(v) < SATURATED * p.v_max)
    elec, _ = _lstsq(np.stack([i, om], 1)[ke], v[ke], int(fs))
    mech, _ = _lstsq(np.stack([om * np.abs(om), dom, np.ones_like(om)], 1)[keep], i[keep], int(fs))
    km = elec[1]
    return {"drag": float(km * mech[0] / p.motor_drag), "km": float(km / p.km), "inertia": float(km * mech[1] / p.Jr)}


class BalanceSignals:
    """The filtered signals of a whole log, ready to fit any stretch of it (:meth:`torque_balance`, :meth:`drive`).

    Filtering the whole log once keeps a stretch's fit free of filter edges and costs one pass
    however many stretches are fitted.

    Parameters
    ----------
    q, w : ndarray (T, 2)
        Pitch and yaw angles [rad] and rates [rad/s].
    fs : float
        Sample rate [Hz].
    p : HardwareParams
        The rig's nominal constants.
    voltage : ndarray (T, 2)
        Commands [V].
    speed, current : ndarray (T, 2) or None
        Logged rotor speeds [rad/s] and currents [A] (None where not logged).
    """

    def __init__(self, q, w, fs: float, p: HardwareParams, voltage, speed=None, current=None):
        self.fs, self.p = float(fs), p
        self.q, self.w = _lowpass(q, fs), _lowpass(w, fs)
        self.acc = np.gradient(self.w, 1.0 / fs, axis=0)
        T = self.q.shape[0]
        self.core = np.zeros(T, bool)
        edge = max(1, int(0.5 * fs))  # the command model's and the tachometer's start
        self.core[edge:] = True
        self.core &= np.abs(self.q[:, 0]) < 0.95 * p.pitch_limit
        self.sources = {"v": rotor_speed_model(voltage, fs, p)}
        if speed is not None:
            self.sources["w"] = np.asarray(speed, float)
        self.rotor = {}
        for k, om in self.sources.items():
            omf = _lowpass(om, fs)
            self.rotor[k] = (_lowpass(thrust_from_speed(om, p), fs), omf, np.gradient(omf, 1.0 / fs, axis=0))
        self.motor = None
        if speed is not None and current is not None:
            v = _lowpass(tach_aligned(voltage, fs, p), fs)
            i = _lowpass(tach_aligned(current, fs, p), fs)
            self.motor = (v, self.rotor["w"][1], i, self.rotor["w"][2])

    def torque_balance(self, sl: slice, source: str) -> dict:
        """:func:`torque_balance` on the stretch ``sl`` with rotor speeds from ``source``
        (``"w"`` logged, ``"v"`` modelled from the command); all NaN where that source is absent."""
        if source not in self.rotor:
            return _fit_pitch_yaw(*([np.zeros((0, 2))] * 5), np.zeros(0, bool), self.fs, self.p)
        g, _, dom = self.rotor[source]
        return _fit_pitch_yaw(self.q[sl], self.w[sl], g[sl], dom[sl], self.acc[sl], self.core[sl], self.fs, self.p)

    def drive(self, sl: slice, m: int) -> dict:
        """:func:`motor_drive` of motor ``m`` on the stretch ``sl``; all NaN without speed and current."""
        if self.motor is None:
            return dict.fromkeys(("drag", "km", "inertia"), float("nan"))
        v, om, i, dom = (x[sl, m] for x in self.motor)
        return _drive(v, om, i, dom, self.core[sl], self.fs, self.p)


def torque_balance(q: np.ndarray, w: np.ndarray, speed: np.ndarray, fs: float, p: HardwareParams) -> dict:
    """Thrust effectiveness of each rotor and the constant pitch torque, fitted to a stretch of log.

    Parameters
    ----------
    q, w : ndarray (T, 2)
        Pitch and yaw angles [rad] and rates [rad/s].
    speed : ndarray (T, 2)
        Rotor speeds [rad/s]: logged, or modelled from the command (:func:`rotor_speed_model`).
    fs : float
        Sample rate [Hz].
    p : HardwareParams
        The rig's nominal constants (the ratios are against them).

    Returns
    -------
    dict
        ``thrust0``, ``thrust1``: fitted direct gain (rotor 0 on pitch, rotor 1 on yaw) over the nominal
        ``Dt Kpp / Jp``, ``Dt Kyy / Jy`` (1 healthy, ``1 - gamma`` with a loss); ``mass_offset`` [g]: the
        constant nose-up pitch torque over ``g Dt`` (the mass missing at the front rotor minus that at
        the back); ``fit_pitch``, ``fit_yaw``: R^2 of the two fits; ``cross0``, ``cross1``: the same rotor's
        fitted gain on the *other* axis (rotor 0 on yaw ``Dt Kyp / Jy``, rotor 1 on pitch ``Dt Kpy / Jp``)
        over nominal -- a loss of effectiveness lowers both of a rotor's gains alike, a rig's variation
        each on its own (``docs/classifier.md``, *Identifiability*). NaN where the stretch does not
        excite the fit.

    Notes
    -----
    Pitch: ``q'' = a g_0 + b g_1 + c Omega_1' + d q' + e tanh(q'/0.02) + f sin q + h cos q``; yaw the
    same without the gravity terms, rotor roles swapped. ``g = k_T Omega|Omega|``; ``Omega'`` is the
    other rotor's reaction torque ``Jr Omega'``. Signals are low-passed at :data:`LOWPASS` (zero
    phase) first; samples with ``|q'| < 0.02 rad/s`` (an axis at rest, where stiction holds it) are
    left out.
    """
    voltage = np.zeros_like(np.asarray(speed, float))
    return BalanceSignals(q, w, fs, p, voltage, speed=speed).torque_balance(slice(None), "w")


def motor_drive(voltage: np.ndarray, speed: np.ndarray, current: np.ndarray, fs: float, p: HardwareParams) -> dict:
    """Drag, torque constant and rotor inertia of one motor, fitted to a stretch of log.

    Parameters
    ----------
    voltage, speed, current : ndarray (T,)
        Command [V], rotor speed [rad/s], armature current [A] of one motor.
    fs : float
        Sample rate [Hz].
    p : HardwareParams
        Nominal constants (the ratios are against them).

    Returns
    -------
    dict
        ``drag``, ``km``, ``inertia``: fitted over nominal (``motor_drag``, ``km``, ``Jr``); NaN where
        the stretch does not excite the fit (a rotor that barely turned).

    Notes
    -----
    Electrical: ``V = Rm i + km Omega`` (inductance neglected, samples off the voltage and current
    limits) gives ``km``; mechanical: ``i = (Jr/km) Omega' + (c/km) Omega|Omega| + i_0`` gives
    ``c = km (c/km)`` and ``Jr``. ``i_0`` takes up bearing friction and a current-sense offset. The
    command and the current pass the tachometer's own low-pass first, so all three line up in time.
    """
    two = lambda x: np.stack([np.asarray(x, float)] * 2, 1)  # noqa: E731
    T = np.asarray(speed).shape[0]
    sig = BalanceSignals(np.zeros((T, 2)), np.zeros((T, 2)), fs, p, two(voltage), two(speed), two(current))
    return sig.drive(slice(None), 0)
