"""Friction of the pitch and yaw bearings: smoothed Coulomb, stick-slip and Dahl pre-sliding, written once.

``docs/model.md`` section 1.3 has the physics and why each form was chosen.

Coulomb (sliding) friction opposes the motion with a constant torque ``C``; it is
smoothed over :data:`COULOMB_SPEED` so the dynamics stay Lipschitz for an explicit
integrator::

    F = C sat(w / COULOMB_SPEED)

Stick-slip (Karnopp's model) adds static friction: an axis at rest stays at rest
while the torque on it is below a breakaway torque ``F_s`` (a real Aero 2's yaw holds a
reference error of 0.1-0.2 rad under PD control, a torque of 5-8 V of tail thrust), and
slides with ``C sign(w)`` once it moves (:func:`stick_slip`).

Dahl's model adds the pre-sliding regime: for small motion the bearing acts as a
spring of stiffness ``sigma``, and the force saturates at ``C`` once it slides::

    F = sigma z,    z' = w - (sigma / C) |w| z

It is rate-independent (``dz/dq`` depends on the path of the angle only), and over a
stretch of constant rate ``w`` it has the exact solution used here (stable however
stiff ``sigma`` is)::

    z(t + dt) = s z_ss + (z - s z_ss) exp(-(sigma/C) |w| dt),   s = sign(w), z_ss = C / sigma
"""

from __future__ import annotations

import numpy as np

__all__ = ["COULOMB_SPEED", "STICK_SPEED", "coulomb", "stick_slip", "dahl_rate_constant", "dahl_advance", "dahl_states"]

#: Rate over which the plant's Coulomb friction reaches its full value [rad/s] (two pitch-encoder
#: counts per 0.1 s): below the rates a tracking rig moves at, above the integrator's resolution.
COULOMB_SPEED = 0.01


def coulomb(rate, torque, speed: float = COULOMB_SPEED) -> np.ndarray:
    """Smoothed Coulomb friction ``torque sat(rate / speed)`` [N m, or rad/s^2 if ``torque`` is C/J]."""
    return torque * np.minimum(np.maximum(rate * (1.0 / speed), -1.0), 1.0)


#: Rate below which an axis counts as at rest for stick-slip friction [rad/s]: far below an encoder count
#: per second (2.2e-3 rad/s on pitch), above the change of rate Coulomb friction makes in one 2 ms step.
STICK_SPEED = 1e-3


def stick_slip(rate, applied, static, sliding, speed: float = STICK_SPEED) -> tuple[np.ndarray, np.ndarray]:
    """Karnopp stick-slip friction: ``(friction, stuck)`` [N m, bool] of axes at ``rate`` [rad/s].

    An axis at rest (``|rate| < speed``) stays stuck while the ``applied`` torque (every other torque
    on it, viscous damping included) is within the breakaway torque ``static``: friction then cancels
    it exactly. Otherwise it slides with Coulomb friction ``sliding`` against the motion (or against
    the applied torque at breakaway). ``static`` below ``sliding`` acts as ``sliding``.
    The integrator sets the rate of a stuck axis to zero.
    """
    rest = np.abs(rate) < speed
    stuck = rest & (np.abs(applied) <= np.maximum(static, sliding))
    direction = np.where(rest, np.sign(applied), np.sign(rate))
    return np.where(stuck, applied, sliding * direction), stuck


def dahl_rate_constant(sigma, torque) -> tuple[np.ndarray, np.ndarray]:
    """``(a, z_ss)`` of Dahl friction: ``a = sigma / C`` [1/rad] and the sliding state ``z_ss = 1/a``
    [rad]; both 0 where ``sigma <= 0`` (no pre-sliding stiffness: plain Coulomb friction)."""
    sigma = np.asarray(sigma, float)
    on = sigma > 0
    a = np.where(on, sigma / np.maximum(np.asarray(torque, float), 1e-12), 0.0)
    return a, np.where(on, 1.0 / np.maximum(a, 1e-300), 0.0)


def dahl_advance(z, rate, dt, a, z_ss) -> np.ndarray:
    """Dahl state after ``dt`` [s] at a constant ``rate`` [rad/s] (exact; module docstring)."""
    zs = np.sign(rate) * z_ss
    return zs + (z - zs) * np.exp(-a * np.abs(rate) * dt)


def dahl_states(q: np.ndarray, sigma, torque, at) -> np.ndarray:
    """Dahl friction state ``z`` [rad] at samples ``at`` of a measured angle path ``q`` (T,).

    Dahl friction is rate-independent, so the state at a sample follows from the
    angles up to it (causally), starting at ``z = 0`` on the first sample. Along a
    monotone stretch of displacement ``d`` :func:`dahl_advance` with ``rate = d``,
    ``dt = 1`` is exact, so only the reversals of the path and the requested samples
    are visited.

    Parameters
    ----------
    q : ndarray (T,)
        Angle path [rad].
    sigma, torque : array_like (P,)
        Pre-sliding stiffness [N m/rad] and Coulomb torque [N m] of ``P`` parameter
        sets (entries with ``sigma <= 0`` give ``z = 0``).
    at : array_like of int (W,)
        Sample indices (state after the path ``q[0..at]``).

    Returns
    -------
    ndarray (P, W)
    """
    q = np.asarray(q, float)
    at = np.asarray(at, int)
    sig = np.atleast_1d(np.asarray(sigma, float))
    a, zss = dahl_rate_constant(sig, np.atleast_1d(np.asarray(torque, float)))
    if at.size == 0 or not (sig > 0).any():
        return np.zeros((sig.size, at.size))
    dq = np.diff(q)
    nz = np.flatnonzero(dq)
    sg = np.sign(dq[nz])
    ext = nz[np.flatnonzero(sg[1:] != sg[:-1])] + 1  # last sample before each reversal
    K = np.unique(np.concatenate([[0], ext, at, [q.size - 1]]))
    K = K[(K >= 0) & (K < q.size)]
    d = np.diff(q[K])
    zK = np.zeros((K.size, sig.size))
    z = np.zeros(sig.size)
    for i in range(d.size):
        if d[i] != 0.0:
            z = dahl_advance(z, d[i], 1.0, a, zss)
        zK[i + 1] = z
    return zK[np.searchsorted(K, at)].T
