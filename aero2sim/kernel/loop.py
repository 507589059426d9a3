"""The compiled closed loop (numba): plant physics, sensors, in-loop sensor faults, controllers, logged channels.

:func:`closed_loop` is the time loop of :func:`aero2sim.simulation.simulate` (its module docstring has the
order of one control period) for a batch without an online estimator. Each run is stepped alone, so its
arithmetic cannot depend on the batch. The formulas are those of the numpy reference objects
(:class:`aero2sim.plant.HardwarePlant`, :class:`~aero2sim.plant.PaperPlant`,
:class:`aero2sim.sensors.EncoderTach`, :class:`~aero2sim.sensors.MotorTach`,
:func:`~aero2sim.sensors.imu_channels`, :class:`aero2sim.control.LQRController`,
:class:`~aero2sim.control.PDController`, :meth:`aero2sim.faults.SensorFault.sample`), written per axis in
the same order of floating-point operations, so a run gives the same bits as the numpy loop
(``docs/performance.md``). The constants arrive as the arrays :mod:`aero2sim.kernel.pack` takes from
those objects: one row of per-run hardware constants, columns ``C_*`` below.

Compiled with ``cache=True``: once per machine, then loaded from numba's on-disk cache. Every compiled
function lives in this one file on purpose: numba checks a cached function against its own file only, so
a callee in another file could change without the caller's cache noticing.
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
C_REV = 47  # reverse/forward thrust ratio per rotor (1: symmetric)
N_COLUMNS = 49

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


@njit(cache=True, error_model="numpy", inline="always")
def motor_rate(P, m, om, v):
    """``Omega'`` [rad/s^2] of motor ``m`` (:meth:`aero2sim.motor.DCMotor.rate`)."""
    i = _clip((v - P[C_KM + m] * om) * P[C_INV_RM + m], -P[C_IMAX + m], P[C_IMAX + m])
    return P[C_KTJ + m] * i - P[C_KD + m] * (om * np.abs(om))


@njit(cache=True, error_model="numpy", inline="always")
def accel(P, q0, q1, w0, w1, om0, om1, ph0, ph1, V0, V1, ge0, ge1, td0, td1, use_td, z0, z1, use_z):
    """Accelerations ``(dw0, dw1, dom0, dom1, stuck0, stuck1, Fr0, Fi0, Fr1, Fi1, sin q0, cos q0)`` of one run
    (:meth:`HardwarePlant._accel`): ``Fr0 .. Fi1`` are the rotating 1P forces of the rotors [N]; the pitch's
    sine and cosine are handed back for the IMU of the same state (:func:`_logged`), which needs the same two
    numbers.

    ``geN`` is the thrust coefficient ``g_coef (1 - gamma)``, ``tdN`` the disturbance torque [N m] (added
    where ``use_td``),
    ``zN`` the Dahl state (used where ``use_z`` and the axis has a pre-sliding stiffness).
    """
    dom0 = motor_rate(P, 0, om0, V0)
    dom1 = motor_rate(P, 1, om1, V1)
    g0 = ge0 * (om0 * np.abs(om0))  # aero2sim.motor.thrust
    g1 = ge1 * (om1 * np.abs(om1))
    if om0 < 0.0:
        g0 = g0 * P[C_REV]
    if om1 < 0.0:
        g1 = g1 * P[C_REV + 1]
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
    cq, sq = np.cos(q0), np.sin(q0)
    t0 = t0 + (P[C_GRAV] * cq - P[C_KSP] * sq + P[C_HUB] * Fr0 + Mi0 - P[C_DT] * Fr1)
    t1 = t1 + (P[C_DT] * Fi0 + Mr1)
    if use_td:
        t0 = t0 + td0
        t1 = t1 + td1
    st0 = st1 = False
    if stick:
        f0, st0 = _stick_slip(t0, w0, P[C_STATIC], P[C_COUL])
        f1, st1 = _stick_slip(t1, w1, P[C_STATIC + 1], P[C_COUL + 1])
        if dahl:  # a Dahl axis of a stick-slip run keeps Dahl friction and never sticks (its breakaway is 0)
            if P[C_SIGMA] > 0.0:
                f0 = P[C_SIGMA] * z0
                st0 = False
            if P[C_SIGMA + 1] > 0.0:
                f1 = P[C_SIGMA + 1] * z1
                st1 = False
        t0 = t0 - f0
        t1 = t1 - f1
    Fi1 = u1 * (P[C_UR + 1] * s1 + P[C_UI + 1] * c1)
    return t0 / P[C_J], t1 / P[C_J + 1], dom0, dom1, st0, st1, Fr0, Fi0, Fr1, Fi1, sq, cq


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


@njit(cache=True, error_model="numpy", inline="always")
def hardware_step(P, x, V0, V1, gam0, gam1, td0, td1, use_td, h, n_sub, rec):
    """Advance one run's state ``x`` = [q0, q1, w0, w1, om0, om1, phi0, phi1, z0, z1] in place by one
    control period with the voltages held (:meth:`HardwarePlant.step`: explicit midpoint, ``n_sub``
    substeps of ``h`` seconds, exact Dahl advance, stick-slip hold, inelastic pitch stop). ``rec`` (8,)
    receives the accelerations and 1P forces at the state before the step (``dw0, dw1, Fr0, Fi0, Fr1,
    Fi1``), what :meth:`HardwarePlant.record_signals` computes, and that state's ``sin q0, cos q0``."""
    q0, q1, w0, w1, om0, om1, ph0, ph1, z0, z1 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9]
    ge0 = P[C_GCOEF] * (1.0 - gam0)
    ge1 = P[C_GCOEF + 1] * (1.0 - gam1)
    hh = 0.5 * h
    dahl = P[C_DAHL] > 0.0
    for sub in range(n_sub):
        dw0, dw1, dom0, dom1, st0, st1, Fr0, Fi0, Fr1, Fi1, sq, cq = accel(
            P, q0, q1, w0, w1, om0, om1, ph0, ph1, V0, V1, ge0, ge1, td0, td1, use_td, z0, z1, True
        )
        if sub == 0:  # the state's own accelerations, forces and pitch sine/cosine, for the logged signals
            rec[0], rec[1], rec[2], rec[3], rec[4], rec[5], rec[6], rec[7] = dw0, dw1, Fr0, Fi0, Fr1, Fi1, sq, cq
        wm0, wm1 = w0 + hh * dw0, w1 + hh * dw1
        omm0, omm1 = om0 + hh * dom0, om1 + hh * dom1
        zm0, zm1 = z0, z1
        if dahl:
            zm0 = dahl_advance(z0, w0, hh, P[C_ADAHL], P[C_ZSS])
            zm1 = dahl_advance(z1, w1, hh, P[C_ADAHL + 1], P[C_ZSS + 1])
        dw0, dw1, dom0, dom1, st0, st1, _, _, _, _, _, _ = accel(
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


@njit(cache=True, error_model="numpy", inline="always")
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


#: controller codes of :func:`closed_loop`
CTRL_OFF, CTRL_LQR, CTRL_LQI, CTRL_PD = 0, 1, 2, 3
#: in-loop sensor-fault codes (:class:`aero2sim.faults.SensorFault` kinds)
FAULT_BIAS, FAULT_DRIFT, FAULT_STUCK, FAULT_OUTLIERS = 0, 1, 2, 3


@njit(cache=True, error_model="numpy", inline="always")
def _lqr(G, xi, dt, lqi, sat, vmax, r0, r1, y, u):
    """:meth:`aero2sim.control.LQRController.step` for one run: ``u`` (2,) written, ``xi`` (2,) updated."""
    e0 = r0 - y[0]
    e1 = r1 - y[1]
    z = (e0, e1, -y[2], -y[3], r0, r1, -xi[0], -xi[1])
    for j in range(2):
        a = 0.0
        for i in range(8):
            a = a + z[i] * G[i, j]
        u[j] = a
    uf0, uf1 = u[0], u[1]
    if sat:
        u[0] = min(max(uf0, -vmax), vmax)
        u[1] = min(max(uf1, -vmax), vmax)
    if lqi:
        d0 = -e0 * dt
        d1 = -e1 * dt
        if not sat:
            xi[0] += d0
            xi[1] += d1
        else:  # conditional integration (anti-windup), as the reference
            du0 = (0.0 + d0 * G[6, 0]) + d1 * G[7, 0]
            du1 = (0.0 + d0 * G[6, 1]) + d1 * G[7, 1]
            push = ((u[0] != uf0) and (du0 * uf0 < 0.0)) or ((u[1] != uf1) and (du1 * uf1 < 0.0))
            if push:
                xi[0] += 0.0
                xi[1] += 0.0
            else:
                xi[0] += d0
                xi[1] += d1


@njit(cache=True, error_model="numpy", inline="always")
def _pd(pd, state, first, sat, vmax, r0, r1, y, u):
    """:meth:`aero2sim.control.PDController.step` for one run; ``pd`` rows kp, kd, b, a; ``state``
    rows prev, d."""
    for m in range(2):
        x = y[m]
        prev = x if first else state[0, m]
        d = pd[2, m] * (x - prev) - pd[3, m] * state[1, m]
        state[1, m] = d
        state[0, m] = x
        v = pd[0, m] * ((r0 if m == 0 else r1) - x) - pd[1, m] * d
        u[m] = min(max(v, -vmax), vmax) if sat else v


@njit(cache=True, error_model="numpy", inline="always")
def _mod(a, b):
    """``numpy.mod`` of floats (the sign of the divisor; ``b`` nonzero). Numba's float ``%`` is Python's:
    ``fmod`` (LLVM's ``frem``, exact), then the same sign fix and signed zero as numpy's ``npy_divmod``, without
    the helper call ``np.fmod`` costs."""
    return a % b


@njit(cache=True, error_model="numpy", inline="always")
def _adc(x, step, full):
    """A 16-bit converter over ``+-full`` (:func:`aero2sim.sensors.imu_channels`)."""
    return min(max(np.rint(x / step) * step, -full), full - step)


@njit(cache=True, error_model="numpy", inline="always")
def _logged(sig, r, k, x, u, rec, P, imu, noise, scale, mres, moff, mstate, mb0, ma1, dt):
    """Motor channels and IMU of sample ``k`` (columns 8-19 of the hardware layout), as the numpy
    post-loop computes them (:class:`aero2sim.sensors.MotorTach`, :func:`aero2sim.sensors.imu_channels`)."""
    for m in range(2):
        qm = mres * np.floor((x[6 + m] + moff[m]) / mres)
        raw = 0.0 if k == 0 else (qm - mstate[0, m]) / dt
        y = mstate[1, m] + mb0 * raw
        mstate[1, m] = raw * 0.0 - y * ma1
        mstate[0, m] = qm
        sig[r, k, 8 + m] = y
        sig[r, k, 12 + m] = _mod(qm, 2.0 * np.pi)
        i = min(max((u[m] - P[0 + m] * x[4 + m]) * P[2 + m], -P[4 + m]), P[4 + m])
        sig[r, k, 10 + m] = i + np.float64(noise[k, m]) * scale[0]
    dth, ddth, dps, ddps = x[2], rec[0], x[3], rec[1]
    s, c = rec[6], rec[7]  # sin, cos of the pitch x[0], computed by the plant's first evaluation
    wx, wy, wz = dps * s, -dth, dps * c
    ax, ay, az = ddps * s + dps * dth * c, -ddth, ddps * c - dps * dth * s
    rx, ry, rz = imu[0], imu[1], imu[2]
    wr = wx * rx + wy * ry + wz * rz
    ww = wx * wx + wy * wy + wz * wz
    a0 = ay * rz - az * ry + wx * wr - rx * ww + imu[8] * s
    a1 = az * rx - ax * rz + wy * wr - ry * ww
    a2 = ax * ry - ay * rx + wz * wr - rz * ww + imu[8] * c
    kk = imu[3]
    a0 += kk * (rec[2] + rec[5])
    a1 += kk * rec[3]
    a2 += kk * rec[4]
    a0 += np.float64(noise[k, 2]) * scale[1]
    a1 += np.float64(noise[k, 3]) * scale[1]
    a2 += np.float64(noise[k, 4]) * scale[1]
    g0 = wx + np.float64(noise[k, 5]) * scale[2]
    g1 = wy + np.float64(noise[k, 6]) * scale[2]
    g2 = wz + np.float64(noise[k, 7]) * scale[2]
    ares, arange, gres, grange = imu[4], imu[5], imu[6], imu[7]
    sig[r, k, 14], sig[r, k, 15], sig[r, k, 16] = _adc(a0, ares, arange), _adc(a1, ares, arange), _adc(a2, ares, arange)
    sig[r, k, 17], sig[r, k, 18], sig[r, k, 19] = _adc(g0, gres, grange), _adc(g1, gres, grange), _adc(g2, gres, grange)


@njit(cache=True, error_model="numpy")
def closed_loop(
    hardware, P, AdT, BdT, h, n_sub,
    x0, rotor0, ref, gam, gust, use_gust, open_loop,
    exact, res, enc_off, tach_a, dt, t,
    ctrl, G, pd, c_dt, sat, vmax,
    f_start, f_sig, f_kind, f_val, f_onset, f_k0, f_spike, f_hit,
    imu, noise, scale, mres, moff, mb0, ma1,
    sig, states, speed,
):  # fmt: skip
    """Run every run of a batch through the closed loop, writing its logged signals and truth in place.

    Parameters (``n`` runs, ``T`` samples)
    ----------
    hardware : bool
        Hardware plant (``P``, ``h``, ``n_sub``) or linear plant (``AdT`` (n, 4, 4), ``BdT`` (n, 2, 4)).
    P : ndarray (n, N_COLUMNS)
        Per-run hardware constants (:func:`aero2sim.kernel.pack.hardware_table`).
    x0 : (n, 4); rotor0 : (n, 2)
        Initial states and rotor angles [rad].
    ref, gam, gust : ndarray (n, T, 2)
        References [rad], loss of effectiveness, disturbance torques [N m] (read where ``use_gust``).
    open_loop : bool (n,)
        Runs whose command is zero (free decay).
    exact, res, enc_off, tach_a, dt, t
        Sensors: true states if ``exact``, else encoders of resolution ``res`` (2,) [rad] with
        offsets (n, 2) and tachometers of low-pass coefficient ``tach_a``; period [s]; times (T,) [s].
    ctrl, G, pd, c_dt, sat, vmax
        Controller code (``CTRL_*``), LQR gain rows (8, 2), PD table (4, 2), period [s], saturation.
    f_* : in-loop sensor faults, ordered by run (``f_start`` (n + 1,) offsets): measured column,
        kind (``FAULT_*``), value, onset [s], first stuck sample, outlier spikes and hits (nf, T).
    imu, noise, scale, mres, moff, mb0, ma1
        Hardware only: IMU constants (9,), per-run noise draws (n, T, 8) float32 and their scales
        (n, 3), motor-encoder resolution [rad], offsets (n, 2) and tachometer filter ``b0, a1``.
    sig : ndarray (n, T, S)
        Logged signals (:data:`aero2sim.simulation.LOGGED_HARDWARE` or ``LOGGED_PAPER`` order).
    states (n, T, 4), speed (n, T, 2 or 0)
        True states and rotor speeds.
    """
    _batch(
        hardware, P, AdT, BdT, h, n_sub,
        x0, rotor0, ref, gam, gust, use_gust, open_loop,
        exact, res, enc_off, tach_a, dt, t,
        ctrl, G, pd, c_dt, sat, vmax,
        f_start, f_sig, f_kind, f_val, f_onset, f_k0, f_spike, f_hit,
        imu, noise, scale, mres, moff, mb0, ma1,
        sig, states, speed,
        np.zeros(10), np.zeros(4), np.zeros(2), np.zeros(2), np.zeros((2, 2)), np.zeros(2), np.zeros(2),
        np.zeros(8), np.zeros((2, 2)), np.zeros(10),
    )  # fmt: skip


# Without numba's reference counting (``_nrt=False``): the work arrays come from closed_loop, and the views
# the loop takes need no counts. With it, every array a compiled helper is handed costs two atomic
# operations per call, ~15% of the loop's time.
@njit(cache=True, error_model="numpy", _nrt=False)
def _batch(
    hardware, P, AdT, BdT, h, n_sub,
    x0, rotor0, ref, gam, gust, use_gust, open_loop,
    exact, res, enc_off, tach_a, dt, t,
    ctrl, G, pd, c_dt, sat, vmax,
    f_start, f_sig, f_kind, f_val, f_onset, f_k0, f_spike, f_hit,
    imu, noise, scale, mres, moff, mb0, ma1,
    sig, states, speed,
    x, y, u, xi, pds, prev, rate, rec, mstate, xs,
):  # fmt: skip
    """The loop of :func:`closed_loop`, given its work arrays (state (10,), measurement (4,), command (2,),
    LQI integrator (2,), PD state (2, 2), encoder angles and rates (2,) each, recorded accelerations, forces and
    pitch sine/cosine (8,),
    motor-tachometer state (2, 2), state before the step (10,))."""
    n = x0.shape[0]
    T = t.shape[0]
    for r in range(n):
        x[:] = 0.0
        for i in range(4):
            x[i] = x0[r, i]
        if hardware:
            x[6], x[7] = rotor0[r, 0], rotor0[r, 1]
        xi[:] = 0.0
        pds[:, :] = 0.0
        rate[:] = 0.0
        mstate[:, :] = 0.0
        Pr, Ar, Br = P[r], AdT[r], BdT[r]
        noise_r, scale_r, moff_r = noise[r], scale[r], moff[r]
        for k in range(T):
            q0, q1, w0, w1 = x[0], x[1], x[2], x[3]
            states[r, k, 0], states[r, k, 1], states[r, k, 2], states[r, k, 3] = q0, q1, w0, w1
            # ---- sensors (aero2sim.sensors.EncoderTach.measure) ----
            if exact:
                y[0], y[1], y[2], y[3] = q0, q1, w0, w1
            else:
                a0 = res[0] * np.floor((q0 + enc_off[r, 0]) / res[0])
                a1 = res[1] * np.floor((q1 + enc_off[r, 1]) / res[1])
                if k == 0:
                    prev[0], prev[1] = a0, a1
                rate[0] += tach_a * ((a0 - prev[0]) / dt - rate[0])
                rate[1] += tach_a * ((a1 - prev[1]) / dt - rate[1])
                prev[0], prev[1] = a0, a1
                y[0], y[1], y[2], y[3] = a0, a1, rate[0], rate[1]
            # ---- in-loop sensor faults (aero2sim.faults.SensorFault.sample) ----
            for f in range(f_start[r], f_start[r + 1]):
                tk = t[k]
                if tk < f_onset[f]:
                    continue
                j = f_sig[f]
                kind = f_kind[f]
                if kind == 0:
                    y[j] = y[j] + f_val[f]
                elif kind == 1:
                    y[j] = y[j] + f_val[f] * (tk - f_onset[f])
                elif kind == 2:
                    if f_k0[f] < k:
                        y[j] = sig[r, f_k0[f], j]
                elif f_hit[f, k]:
                    y[j] = y[j] + f_spike[f, k]
            sig[r, k, 0], sig[r, k, 1], sig[r, k, 2], sig[r, k, 3] = y[0], y[1], y[2], y[3]
            sig[r, k, 4], sig[r, k, 5] = ref[r, k, 0], ref[r, k, 1]
            # ---- controller ----
            if ctrl == 0:
                u[0] = u[1] = 0.0
            elif ctrl == 3:
                _pd(pd, pds, k == 0, sat, vmax, ref[r, k, 0], ref[r, k, 1], y, u)
            else:
                _lqr(G, xi, c_dt, ctrl == 2, sat, vmax, ref[r, k, 0], ref[r, k, 1], y, u)
            if open_loop[r]:
                u[0] = u[1] = 0.0
            sig[r, k, 6], sig[r, k, 7] = u[0], u[1]
            # ---- plant (and the signals logged from the hardware plant's state) ----
            if hardware:
                speed[r, k, 0], speed[r, k, 1] = x[4], x[5]
                td0 = gust[r, k, 0] if use_gust else 0.0
                td1 = gust[r, k, 1] if use_gust else 0.0
                g0, g1 = gam[r, k, 0], gam[r, k, 1]
                for i in range(10):
                    xs[i] = x[i]
                hardware_step(Pr, x, u[0], u[1], g0, g1, td0, td1, use_gust, h, n_sub, rec)
                _logged(sig, r, k, xs, u, rec, Pr, imu, noise_r, scale_r, mres, moff_r, mstate, mb0, ma1, dt)
            else:
                linear_step(x, Ar, Br, u[0], u[1], gam[r, k, 0], gam[r, k, 1])
