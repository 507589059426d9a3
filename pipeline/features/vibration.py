"""Rotor-synchronous vibration analysis (order tracking).

A broken blade makes a force rotating with the rotor (1P, order 1). The rotor
speed of an Aero 2 wanders with the command, so in a plain spectrum the 1P line
is smeared over tens of hertz; resampled at uniform rotor angle (computed order
tracking), it stays one sharp line at order 1 whatever the speed does.
``docs/model.md`` (*Vibration*) gives the reasoning.
"""

from __future__ import annotations

import numpy as np

from aero2sim.params import HardwareParams

from ._filters import zero_phase

__all__ = [
    "ROTOR_PLANES",
    "plane_factors",
    "unwrap_rotor_angle",
    "order_spectrum",
    "order_amplitude",
    "synchronous_regressors",
    "fit_coefficient",
    "synchronous_coefficient",
    "rotor_imbalance",
    "imbalance_blade",
]


def unwrap_rotor_angle(angle: np.ndarray) -> np.ndarray:
    """Unwrap a rotor encoder angle in [0, 2 pi) (shape (T,)) to a continuous angle [rad]."""
    return np.unwrap(np.asarray(angle, dtype=float))


def order_spectrum(
    angle: np.ndarray,
    x: np.ndarray,
    fs: float | None = None,
    highpass: float = 2.0,
    samples_per_rev: int = 16,
    min_revs: int = 8,
):
    """Amplitude spectrum of ``x`` against rotor order.

    Parameters
    ----------
    angle : ndarray (T,)
        Rotor angle [rad], wrapped or unwrapped (``angle0``/``angle1``).
    x : ndarray (T,)
        Signal sampled at the same instants (e.g. ``accel_y``, ``gyro_z``).
    fs : float, optional
        Sample rate [Hz]; with ``highpass`` removes the slow body motion (gravity
        and manoeuvre terms, far larger than the vibration) before resampling,
        so it cannot leak into the orders.
    highpass : float
        Zero-phase Butterworth high-pass cutoff [Hz] (used when ``fs`` is given).
    samples_per_rev : int
        Angular resampling density; orders up to ``samples_per_rev / 2``.
    min_revs : int
        Fewest revolutions needed; fewer gives empty arrays.

    Returns
    -------
    orders : ndarray (K,)
        Orders (cycles per revolution).
    amplitude : ndarray (K,)
        Single-sided amplitude of ``x`` per order, in the unit of ``x``.

    Notes
    -----
    Only the stretches where the rotor turns one way are used (the one with the
    most revolutions), since order is undefined where the rotor reverses.
    """
    phi = unwrap_rotor_angle(angle)
    x = np.asarray(x, dtype=float)
    if fs is not None and highpass and x.size > 30:
        x = zero_phase(x, "highpass", highpass, fs)
    if phi.size < 4:
        return np.zeros(0), np.zeros(0)
    # use the direction in which the rotor turned furthest, monotone part only
    dphi = np.diff(phi)
    sign = 1.0 if dphi[dphi > 0].sum() >= -dphi[dphi < 0].sum() else -1.0
    keep = np.concatenate([[False], sign * dphi > 0])
    phi_m = np.cumsum(np.where(keep, sign * np.diff(phi, prepend=phi[0]), 0.0))
    xs = x[keep]
    ps = phi_m[keep]
    if ps.size < 4 or ps[-1] - ps[0] < 2 * np.pi * min_revs:
        return np.zeros(0), np.zeros(0)
    n_rev = int((ps[-1] - ps[0]) // (2 * np.pi))
    grid = ps[0] + np.arange(n_rev * samples_per_rev) * (2 * np.pi / samples_per_rev)
    xr = np.interp(grid, ps, xs)
    xr = xr - xr.mean()
    win = np.hanning(xr.size)
    spec = np.abs(np.fft.rfft(xr * win)) * 2.0 / win.sum()
    orders = np.fft.rfftfreq(xr.size, d=1.0 / samples_per_rev)
    return orders, spec


def order_amplitude(angle: np.ndarray, x: np.ndarray, order: float = 1.0, width: float = 0.05, **kw) -> float:
    """Largest amplitude of ``x`` within ``order +- width`` (see :func:`order_spectrum`); nan if too short."""
    o, a = order_spectrum(angle, x, **kw)
    band = np.abs(o - order) <= width
    return float(a[band].max()) if band.any() else float("nan")


#: IMU axes in the plane each rotor's 1P force turns in, and each axis' factor ``f`` in ``c_axis = f k U``
#: for the force alone (:func:`synchronous_coefficient`): rotor 0 turns in the body x-y plane
#: (``a_x + i a_y = k F_0``, so ``a_y = Re(-i k F_0)``), rotor 1 in the z-x plane (``a_z + i a_x = k F_1``)
#: (``docs/model.md`` §8). :func:`plane_factors` adds the body's rotation that the force's torque drives.
ROTOR_PLANES = ({"accel_x": 1.0, "accel_y": -1j}, {"accel_z": 1.0, "accel_x": -1j})


def plane_factors(m: int, p: HardwareParams) -> dict[str, complex]:
    """Each in-plane axis' factor ``f`` in ``c_axis = f (k / M) U`` for rotor ``m``: the force plus the body's rotation.

    The 1P force ``X = U Omega^2 e^{i phi}`` also twists the body about the pivot (rotor 0: pitch torque
    ``h_hub Re X0``, yaw torque ``Dt Im X0``; rotor 1: pitch torque ``-Dt Re X1``). At 1P (8-25 Hz, far above
    the body's own modes and the controller's bandwidth) the body answers as a bare inertia,
    ``alpha = tau / J``, and an IMU at ``r = imu_offset`` from the pivot reads ``alpha x r`` on top of
    ``k X / M``. Rotor 1's pitch torque puts ``Dt r_z / J_p Re X1`` on ``a_x`` -- the axis that should read
    ``Im X1`` -- which turned rotor 1's ``a_x`` estimate by ``atan(M Dt r_z / (k J_p))`` = 21 deg on the default
    rig (half a blade pitch). At level pitch, with ``kappa = M / k``::

        rotor 0:  f_x = 1 - kappa h_hub r_z / J_p + i kappa Dt r_y / J_y     f_y = -i (1 + kappa Dt r_x / J_y)
        rotor 1:  f_x = -i + kappa Dt r_z / J_p                                 f_z = 1 - kappa Dt r_x / J_p

    The hub moment of the thrust asymmetry and the pitch-angle terms (``sin(pitch)``) are left out
    (``docs/model.md`` §8 gives their size).
    """
    kappa = p.body_mass / p.structural_gain
    rx, ry, rz = (float(v) for v in p.imu_offset)
    if m == 0:  # the body's rotation on top of the force's factors (ROTOR_PLANES)
        turn = {
            "accel_x": complex(-kappa * p.hub_height * rz / p.Jp, kappa * p.Dt * ry / p.Jy),
            "accel_y": -1j * (kappa * p.Dt * rx / p.Jy),
        }
    else:
        turn = {"accel_z": complex(-kappa * p.Dt * rx / p.Jp), "accel_x": complex(kappa * p.Dt * rz / p.Jp)}
    return {k: f + turn[k] for k, f in ROTOR_PLANES[m].items()}


def synchronous_regressors(angle: np.ndarray, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Omega^2 cos phi, Omega^2 sin phi, |dphi|)`` of a rotor, each (T,): the regressors of
    :func:`synchronous_coefficient` and how far the rotor turned per sample [rad]."""
    phi = unwrap_rotor_angle(angle)
    w2 = np.asarray(speed, dtype=float) ** 2
    turned = np.abs(np.diff(phi, prepend=phi[:1]))
    return w2 * np.cos(phi), w2 * np.sin(phi), turned


def fit_coefficient(c: np.ndarray, s: np.ndarray, turned: np.ndarray, x: np.ndarray) -> complex:
    """The least-squares ``x ~ Re(a + ib)(c + i s)`` of :func:`synchronous_coefficient` on prepared arrays
    (``x`` already high-passed); NaN under 8 revolutions or with non-finite samples."""
    if c.size < 64 or turned.sum() < 16 * np.pi or not (np.isfinite(x).all() and np.isfinite(c).all()):
        return complex(np.nan, np.nan)
    cc, ss, cs = c @ c, s @ s, c @ s
    # x = a c - b s for the coefficient a + i b: the 2x2 normal equations
    det = cc * ss - cs * cs
    if not det > 1e-12 * cc * ss:
        return complex(np.nan, np.nan)
    cx, sx = c @ x, s @ x
    a = (ss * cx - cs * sx) / det
    b = (cs * cx - cc * sx) / det
    return complex(a, b)


def synchronous_coefficient(
    angle: np.ndarray, speed: np.ndarray, x: np.ndarray, fs: float, highpass: float = 2.0
) -> complex:
    """Complex 1P coefficient ``c`` of ``x`` against a rotor: the least-squares fit ``x ~ Re(c Omega^2 e^{i phi})``.

    A rotating imbalance ``U`` (complex, [kg m], rotor frame) makes the force ``U Omega^2 e^{i phi}``;
    an accelerometer axis in the rotor's plane reads its projection divided by the body's mass.
    Fitting against ``Omega^2 e^{i phi}`` (time-synchronous averaging weighted by the rotor's own
    speed) gives the imbalance whatever the speed did, so it does not depend on the reference flown.
    The rotor may turn either way (the force turns with it).

    Parameters
    ----------
    angle : ndarray (T,)
        Rotor encoder angle [rad], wrapped or unwrapped.
    speed : ndarray (T,)
        Rotor speed [rad/s] (the tachometer; only its square weighs the fit).
    x : ndarray (T,)
        IMU axis [m/s^2].
    fs : float
        Sample rate [Hz].
    highpass : float
        Zero-phase Butterworth high-pass [Hz] applied to ``x`` first (gravity, manoeuvres).

    Returns
    -------
    complex
        ``c`` [unit of x per (rad/s)^2]; NaN if the rotor turned fewer than 8 revolutions.
    """
    x = np.asarray(x, dtype=float)
    if x.size < 64 or not np.isfinite(x).all():
        return complex(np.nan, np.nan)
    c, s, turned = synchronous_regressors(angle, speed)
    return fit_coefficient(c, s, turned, zero_phase(x, "highpass", highpass, fs))


def rotor_imbalance(coefficients: dict, m: int, p: HardwareParams) -> complex:
    """Rotor ``m``'s imbalance ``U`` [kg m] from the in-plane axes' coefficients (:func:`synchronous_coefficient`).

    ``coefficients`` maps IMU axis name -> complex coefficient (NaN or absent where not logged); ``p``
    gives the body mass, structural gain, IMU position and inertias of :func:`plane_factors`. Each
    in-plane axis gives ``U`` on its own (``c_axis / f_axis * M / k``); the estimate is their mean.
    NaN if no in-plane axis was logged.
    """
    scale = p.body_mass / p.structural_gain
    factors = plane_factors(m, p)
    est = [coefficients[k] / f for k, f in factors.items() if np.isfinite(coefficients.get(k, np.nan))]
    return complex(np.mean(est) * scale) if est else complex(np.nan, np.nan)


def imbalance_blade(imbalance: complex, n_blades: int = 8) -> int:
    """The blade whose loss best explains ``imbalance`` (complex, rotor frame): removing mass from blade ``b``
    leaves the imbalance pointing at ``b``'s opposite, ``arg U = 2 pi b / n + pi``. -1 if NaN."""
    if not np.isfinite(imbalance):
        return -1
    return int(np.round((np.angle(imbalance) - np.pi) * n_blades / (2 * np.pi))) % n_blades
