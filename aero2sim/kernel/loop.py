"""The compiled closed loop: sensors, in-loop sensor faults, controller and plant, run by run.

:func:`closed_loop` is the time loop of :func:`aero2sim.simulation.simulate` (its module docstring
has the order of one control period) for one batch without an online estimator, compiled with
numba (``cache=True``: compiled once per machine, loaded from the on-disk cache afterwards). Each run
is stepped alone, so its arithmetic cannot depend on the batch. Inputs are the arrays
:mod:`aero2sim.kernel.pack` builds from the numpy reference objects, so both share every constant.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .physics import hardware_step, linear_step

#: controller codes of :func:`closed_loop`
CTRL_OFF, CTRL_LQR, CTRL_LQI, CTRL_PD = 0, 1, 2, 3
#: in-loop sensor-fault codes (:class:`aero2sim.faults.SensorFault` kinds)
FAULT_BIAS, FAULT_DRIFT, FAULT_STUCK, FAULT_OUTLIERS = 0, 1, 2, 3


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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
    """``numpy.mod`` of floats (the sign of the divisor)."""
    m = np.fmod(a, b)
    if m != 0.0:
        if (b < 0.0) != (m < 0.0):
            m += b
    else:
        m = np.copysign(0.0, b)
    return m


@njit(cache=True, error_model="numpy", inline="always")
def _adc(x, step, full):
    """A 16-bit converter over ``+-full`` (:func:`aero2sim.sensors.imu_channels`)."""
    return min(max(np.rint(x / step) * step, -full), full - step)


@njit(cache=True, error_model="numpy")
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
    th, dth, ddth, dps, ddps = x[0], x[2], rec[0], x[3], rec[1]
    s, c = np.sin(th), np.cos(th)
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
    n = x0.shape[0]
    T = t.shape[0]
    x = np.zeros(10)
    y = np.zeros(4)
    u = np.zeros(2)
    xi = np.zeros(2)
    pds = np.zeros((2, 2))
    prev = np.zeros(2)
    rate = np.zeros(2)
    rec = np.zeros(6)
    mstate = np.zeros((2, 2))
    xs = np.zeros(10)
    for r in range(n):
        x[:] = 0.0
        x[0:4] = x0[r]
        if hardware:
            x[6:8] = rotor0[r]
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
                xs[:] = x
                hardware_step(Pr, x, u[0], u[1], g0, g1, td0, td1, use_gust, h, n_sub, rec)
                _logged(sig, r, k, xs, u, rec, Pr, imu, noise_r, scale_r, mres, moff_r, mstate, mb0, ma1, dt)
            else:
                linear_step(x, Ar, Br, u[0], u[1], gam[r, k, 0], gam[r, k, 1])
