"""Compiled plant physics: one run's hardware-plant and linear-plant step, as scalar numba code.

The formulas are those of :class:`aero2sim.plant.HardwarePlant` and :class:`aero2sim.plant.PaperPlant`
(``docs/model.md``), written per axis in the same order of floating-point operations, so that a
step gives the same bits as the numpy reference (``docs/performance.md`` says where it cannot:
``exp`` of the Dahl state). The per-run constants arrive as one row of the table built by
:func:`aero2sim.kernel.pack.hardware_table`; its columns are the ``C_*`` indices below.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..friction import COULOMB_SPEED, STICK_SPEED

# columns of the per-run constant table (pairs are [pitch/motor0, yaw/motor1])
C_KM, C_INV_RM, C_IMAX, C_KTJ, C_KD = 0, 2, 4, 6, 8  # motor
C_GCOEF, C_KTD, C_KTC, C_REACT = 10, 12, 14, 16  # thrust and torques
C_J, C_D, C_COUL, C_SIGMA, C_ADAHL, C_ZSS, C_STATIC = 18, 20, 22, 24, 26, 28, 30  # body and friction
C_UR, C_UI, C_HR, C_HI = 32, 34, 36, 38  # 1P imbalance and hub moment
C_KSP, C_GRAV, C_PLIM, C_HUB, C_DT, C_STICK, C_DAHL = 40, 41, 42, 43, 44, 45, 46
N_COLUMNS = 47

_INV_COULOMB = 1.0 / COULOMB_SPEED


@njit(cache=True, error_model="numpy", inline="always")
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x  # 0.0 (or NaN), as numpy.sign


@njit(cache=True, error_model="numpy", inline="always")
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, error_model="numpy")
def motor_rate(P, m, om, v):
    """``Omega'`` [rad/s^2] of motor ``m`` (:meth:`aero2sim.motor.DCMotor.rate`)."""
    i = _clip((v - P[C_KM + m] * om) * P[C_INV_RM + m], -P[C_IMAX + m], P[C_IMAX + m])
    return P[C_KTJ + m] * i - P[C_KD + m] * (om * np.abs(om))


@njit(cache=True, error_model="numpy")
def accel(P, q0, q1, w0, w1, om0, om1, ph0, ph1, V0, V1, ge0, ge1, td0, td1, use_td, z0, z1, use_z):
    """Accelerations ``(dw0, dw1, dom0, dom1, stuck0, stuck1, Fr0, Fi0, Fr1, Fi1)`` of one run
    (:meth:`HardwarePlant._accel`): the last four are the rotating 1P forces of the rotors [N].

    ``geN`` is the thrust coefficient ``g_coef (1 - gamma)``, ``tdN`` the disturbance torque [N m] (added
    where ``use_td``),
    ``zN`` the Dahl state (used where ``use_z`` and the axis has a pre-sliding stiffness).
    """
    dom0 = motor_rate(P, 0, om0, V0)
    dom1 = motor_rate(P, 1, om1, V1)
    g0 = ge0 * (om0 * np.abs(om0))
    g1 = ge1 * (om1 * np.abs(om1))
    t0 = g0 * P[C_KTD] + (g1 * P[C_KTC] + P[C_REACT] * dom1)
    t1 = g1 * P[C_KTD + 1] + (g0 * P[C_KTC + 1] + P[C_REACT + 1] * dom0)
    stick = P[C_STICK] > 0.0
    dahl = use_z and P[C_DAHL] > 0.0
    if stick:
        t0 = t0 - P[C_D] * w0
        t1 = t1 - P[C_D + 1] * w1
    else:
        f0 = P[C_COUL] * _clip(w0 * _INV_COULOMB, -1.0, 1.0)
        f1 = P[C_COUL + 1] * _clip(w1 * _INV_COULOMB, -1.0, 1.0)
        if dahl:
            if P[C_SIGMA] > 0.0:
                f0 = P[C_SIGMA] * z0
            if P[C_SIGMA + 1] > 0.0:
                f1 = P[C_SIGMA + 1] * z1
        t0 = t0 - (P[C_D] * w0 + f0)
        t1 = t1 - (P[C_D + 1] * w1 + f1)
    c0, s0, c1, s1 = np.cos(ph0), np.sin(ph0), np.cos(ph1), np.sin(ph1)
    u0, u1 = om0 * om0, om1 * om1
    Fr0 = u0 * (P[C_UR] * c0 - P[C_UI] * s0)
    Fr1 = u1 * (P[C_UR + 1] * c1 - P[C_UI + 1] * s1)
    Fi0 = u0 * (P[C_UR] * s0 + P[C_UI] * c0)
    Mr1 = g1 * (P[C_HR + 1] * c1 - P[C_HI + 1] * s1)
    Mi0 = g0 * (P[C_HR] * s0 + P[C_HI] * c0)
    t0 = t0 + (P[C_GRAV] * np.cos(q0) - P[C_KSP] * np.sin(q0) + P[C_HUB] * Fr0 + Mi0 - P[C_DT] * Fr1)
    t1 = t1 + (P[C_DT] * Fi0 + Mr1)
    if use_td:
        t0 = t0 + td0
        t1 = t1 + td1
    st0 = st1 = False
    if stick:
        f0, st0 = _stick_slip(t0, w0, P[C_STATIC], P[C_COUL])
        f1, st1 = _stick_slip(t1, w1, P[C_STATIC + 1], P[C_COUL + 1])
        if dahl:  # a Dahl axis of a stick-slip run (the two are exclusive per axis)
            if P[C_SIGMA] > 0.0:
                f0 = P[C_SIGMA] * z0
            if P[C_SIGMA + 1] > 0.0:
                f1 = P[C_SIGMA + 1] * z1
        t0 = t0 - f0
        t1 = t1 - f1
    return t0 / P[C_J], t1 / P[C_J + 1], dom0, dom1, st0, st1, Fr0, Fi0, Fr1, u1 * (P[C_UR + 1] * s1 + P[C_UI + 1] * c1)


@njit(cache=True, error_model="numpy", inline="always")
def _stick_slip(tau, w, static, sliding):
    """``(friction, stuck)`` of Karnopp's law at applied torque ``tau`` (:func:`aero2sim.friction.stick_slip`)."""
    rest = np.abs(w) < STICK_SPEED
    if rest and np.abs(tau) <= max(static, sliding):
        return tau, True
    return sliding * (_sign(tau) if rest else _sign(w)), False


@njit(cache=True, error_model="numpy", inline="always")
def dahl_advance(z, w, dt, a, zss):
    """Dahl state after ``dt`` at rate ``w`` (:func:`aero2sim.friction.dahl_advance`)."""
    zs = _sign(w) * zss
    return zs + (z - zs) * np.exp(-a * np.abs(w) * dt)


@njit(cache=True, error_model="numpy")
def hardware_step(P, x, V0, V1, gam0, gam1, td0, td1, use_td, h, n_sub, rec):
    """Advance one run's state ``x`` = [q0, q1, w0, w1, om0, om1, phi0, phi1, z0, z1] in place by one
    control period with the voltages held (:meth:`HardwarePlant.step`: explicit midpoint, ``n_sub``
    substeps of ``h`` seconds, exact Dahl advance, stick-slip hold, inelastic pitch stop). ``rec`` (6,)
    receives the accelerations and 1P forces at the state before the step (``dw0, dw1, Fr0, Fi0, Fr1,
    Fi1``), what :meth:`HardwarePlant.record_signals` computes."""
    q0, q1, w0, w1, om0, om1, ph0, ph1, z0, z1 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9]
    ge0 = P[C_GCOEF] * (1.0 - gam0)
    ge1 = P[C_GCOEF + 1] * (1.0 - gam1)
    hh = 0.5 * h
    dahl = P[C_DAHL] > 0.0
    for sub in range(n_sub):
        dw0, dw1, dom0, dom1, st0, st1, Fr0, Fi0, Fr1, Fi1 = accel(
            P, q0, q1, w0, w1, om0, om1, ph0, ph1, V0, V1, ge0, ge1, td0, td1, use_td, z0, z1, True
        )
        if sub == 0:  # the state's own accelerations and forces, for the logged signals
            rec[0], rec[1], rec[2], rec[3], rec[4], rec[5] = dw0, dw1, Fr0, Fi0, Fr1, Fi1
        wm0, wm1 = w0 + hh * dw0, w1 + hh * dw1
        omm0, omm1 = om0 + hh * dom0, om1 + hh * dom1
        zm0, zm1 = z0, z1
        if dahl:
            zm0 = dahl_advance(z0, w0, hh, P[C_ADAHL], P[C_ZSS])
            zm1 = dahl_advance(z1, w1, hh, P[C_ADAHL + 1], P[C_ZSS + 1])
        dw0, dw1, dom0, dom1, st0, st1, _, _, _, _ = accel(
            P, q0 + hh * w0, q1 + hh * w1, wm0, wm1, omm0, omm1, ph0 + hh * om0, ph1 + hh * om1,
            V0, V1, ge0, ge1, td0, td1, use_td, zm0, zm1, dahl,
        )  # fmt: skip
        q0, q1 = q0 + h * wm0, q1 + h * wm1
        ph0, ph1 = ph0 + h * omm0, ph1 + h * omm1
        if dahl:
            z0 = dahl_advance(z0, wm0, h, P[C_ADAHL], P[C_ZSS])
            z1 = dahl_advance(z1, wm1, h, P[C_ADAHL + 1], P[C_ZSS + 1])
        w0, w1 = w0 + h * dw0, w1 + h * dw1
        if st0:
            w0 = 0.0
        if st1:
            w1 = 0.0
        om0, om1 = om0 + h * dom0, om1 + h * dom1
    lim = P[C_PLIM]
    if np.abs(q0) > lim:
        q0 = _clip(q0, -lim, lim)
        w0 = 0.0
    x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9] = q0, q1, w0, w1, om0, om1, ph0, ph1, z0, z1


@njit(cache=True, error_model="numpy")
def linear_step(x, AdT, BdT, u0, u1, gam0, gam1):
    """One run's ``x <- x Ad^T + ((1 - gamma) u) Bd^T`` in place (:meth:`PaperPlant.step`), summed in
    einsum's order."""
    e0 = (1.0 - gam0) * u0
    e1 = (1.0 - gam1) * u1
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
    for j in range(4):
        a = 0.0
        a = a + x0 * AdT[0, j]
        a = a + x1 * AdT[1, j]
        a = a + x2 * AdT[2, j]
        a = a + x3 * AdT[3, j]
        b = 0.0
        b = b + e0 * BdT[0, j]
        b = b + e1 * BdT[1, j]
        x[j] = a + b
