"""Arrays for the compiled loop, taken from the numpy reference objects (so both share each constant).

:func:`supported` says whether a batch's loop can run compiled; :func:`run_loop` packs the plant,
sensors, controller and in-loop sensor faults and runs :func:`aero2sim.kernel.loop.closed_loop`.
Numba is imported only when a loop is run (``aero2sim`` imports stay light).
"""

from __future__ import annotations

import numpy as np

from ..control import LQRController, PDController
from ..params import G
from ..plant import HardwarePlant
from ..sensors import EncoderTach

__all__ = ["supported", "hardware_table", "fault_tables", "run_compiled"]

_FAULT_CODES = {"bias": 0, "drift": 1, "stuck": 2, "outliers": 3}


def supported(controller, estimator) -> str | None:
    """Why a loop cannot run compiled (an online estimator, a controller of another class), or None."""
    if estimator is not None:
        return "an online estimator runs in the numpy loop"
    if type(controller) not in (LQRController, PDController):
        return f"controller {type(controller).__name__} is not one the kernel knows"
    return None


def _pair(a, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(a, float), (n, 2))


def hardware_table(plant: HardwarePlant) -> np.ndarray:
    """Per-run constants of ``plant`` (n, N_COLUMNS), columns as :mod:`aero2sim.kernel.loop` names them."""
    from . import loop as ph

    n = plant.n_runs
    m = plant.motor
    P = np.zeros((n, ph.N_COLUMNS))
    pairs = {
        ph.C_KM: m.km,
        ph.C_INV_RM: m.inv_Rm,
        ph.C_IMAX: m.i_max,
        ph.C_KTJ: m.kt_J,
        ph.C_KD: m.kd,
        ph.C_GCOEF: plant.g_coef,
        ph.C_KTD: plant.Kt_direct,
        ph.C_KTC: plant.Kt_cross,
        ph.C_REACT: plant.react,
        ph.C_J: plant.J,
        ph.C_D: plant.D,
        ph.C_COUL: plant.coulomb,
        ph.C_SIGMA: plant.sigma,
        ph.C_ADAHL: plant.a_dahl,
        ph.C_ZSS: plant.z_ss,
        ph.C_STATIC: plant.static,
        ph.C_UR: plant.Ur,
        ph.C_UI: plant.Ui,
        ph.C_HR: plant.Hr,
        ph.C_HI: plant.Hi,
    }
    for col, v in pairs.items():
        P[:, col : col + 2] = _pair(v, n)
    P[:, ph.C_REV : ph.C_REV + 2] = 1.0 if plant.reverse is None else _pair(plant.reverse, n)
    P[:, ph.C_KSP] = plant.Ksp
    P[:, ph.C_GRAV] = plant.grav_offset
    P[:, ph.C_PLIM] = plant.pitch_limit
    P[:, ph.C_HUB] = plant.hub_height
    P[:, ph.C_DT] = plant.Dt
    P[:, ph.C_STICK] = plant.stick_runs[:, 0]
    P[:, ph.C_DAHL] = np.any(plant.sigma > 0, axis=1)
    return P


def fault_tables(loop_faults, n: int, t: np.ndarray, dt: float, rngs) -> tuple:
    """In-loop sensor faults as arrays, ordered by run; outlier draws made here, in the reference's order.

    ``loop_faults`` holds ``(run, measured column, SensorFault)`` as :func:`aero2sim.simulation.simulate`
    builds them. An outlier fault draws one uniform number per sample from ``onset`` on (and a sign per
    hit) from the run's generator; the draws do not depend on the state, so they are made before the
    loop, sample by sample and fault by fault as the numpy loop makes them.
    """
    T = t.size
    order = sorted(range(len(loop_faults)), key=lambda f: loop_faults[f][0])  # stable: keeps a run's order
    faults = [loop_faults[f] for f in order]
    nf = len(faults)
    start = np.searchsorted(np.array([f[0] for f in faults], dtype=np.int64), np.arange(n + 1)).astype(np.int64)
    sig = np.array([f[1] for f in faults], dtype=np.int64)
    kind = np.array([_FAULT_CODES[f[2].kind] for f in faults], dtype=np.int64)
    val = np.array([f[2].value for f in faults], dtype=float)
    onset = np.array([f[2].onset for f in faults], dtype=float)
    k0 = np.array([int(np.ceil(f[2].onset / dt - 1e-9)) for f in faults], dtype=np.int64)
    spike = np.zeros((nf, T if (kind == 3).any() else 1))
    hit = np.zeros(spike.shape, dtype=np.bool_)
    for r in range(n):
        mine = [f for f in range(start[r], start[r + 1]) if kind[f] == 3]
        if not mine:
            continue
        rng = rngs[r]
        for k in range(T):
            for f in mine:
                sf = faults[f][2]
                if t[k] >= sf.onset and rng.random() < sf.rate * dt:
                    hit[f, k] = True
                    spike[f, k] = sf.value * rng.choice([-1.0, 1.0])
    return start, sig, kind, val, onset, k0, spike, hit


def _controller(ctrl) -> tuple:
    """``(code, G (8, 2), pd (4, 2), dt, saturate, v_max)`` of a reference controller."""
    from .loop import CTRL_LQI, CTRL_LQR, CTRL_OFF, CTRL_PD

    vmax = ctrl.v_max
    sat = vmax is not None
    G = np.zeros((8, 2))
    pd = np.zeros((4, 2))
    if isinstance(ctrl, PDController):
        code = CTRL_PD
        pd[:] = np.stack([ctrl.kp, ctrl.kd, *ctrl.derivative_filter])
    else:
        code = {"off": CTRL_OFF, "lqi": CTRL_LQI}.get(ctrl.kind, CTRL_LQR)
        G[:] = ctrl.input_gains
    return code, G, pd, float(ctrl.dt), sat, float(vmax) if sat else np.inf


def run_compiled(
    plant, sensors: EncoderTach, ctrl, base, scenarios, rngs, x0, ref, gam, gust, open_loop, t, dt, loop_faults, signals
) -> dict:
    """Run the compiled loop over the batch: fill ``signals`` (runs, T, S) in place, return the truth records.

    Arguments are the objects and arrays :func:`aero2sim.simulation.simulate` builds (``ref``, ``gam``,
    ``gust`` run-major (runs, T, 2)); the plant, sensor and controller objects are read, not stepped.
    Each run's generator draws what the numpy loop draws after the setup, in the same order: in-loop
    outliers, then the motor-encoder offsets, then the noise of the logged channels.
    """
    from ..sensors import lowpass_coefficient
    from .loop import closed_loop

    n, T = gam.shape[:2]
    hw = isinstance(plant, HardwarePlant)
    faults = fault_tables(loop_faults, n, t, dt, rngs)
    states = np.empty((n, T, 4))
    truth = {"gamma": gam, "states": states}
    imu, scale, moff = np.zeros(9), np.zeros((n, 3)), np.zeros((n, 2))
    mres = mb0 = ma1 = 0.0
    if hw:
        P = hardware_table(plant)
        AdT, BdT = np.zeros((n, 4, 4)), np.zeros((n, 2, 4))
        h, n_sub = plant.h, plant.n_sub
        speed = truth["speed"] = np.empty((n, T, 2))
        moff = np.stack([rng.uniform(0, 2 * np.pi / base.motor_counts, 2) for rng in rngs])
        noise = np.empty((n, T, 8), dtype=np.float32)
        for r, rng in enumerate(rngs):
            rng.standard_normal(dtype=np.float32, out=noise[r])  # drawn in place: the same numbers, no stack
        level = np.array([sc.noise for sc in scenarios])
        scale = np.stack([base.current_noise * level, base.accel_noise * level, base.gyro_noise * level], 1)
        imu[0:3] = [float(v) for v in base.imu_offset]
        imu[3] = base.structural_gain / base.body_mass
        imu[4:8] = base.accel_range / 32768.0, base.accel_range, base.gyro_range / 32768.0, base.gyro_range
        imu[8] = G
        mres = 2 * np.pi / base.motor_counts
        mb0 = lowpass_coefficient(base.tach_cutoff, dt)
        ma1 = -(1.0 - mb0)
        rotor0 = plant.phi
    else:
        P = np.zeros((n, 1))
        AdT = np.ascontiguousarray(np.broadcast_to(plant.AdT, (n, 4, 4)))
        BdT = np.ascontiguousarray(np.broadcast_to(plant.BdT, (n, 2, 4)))
        h, n_sub = dt, 1
        speed = np.zeros((n, 0, 2))
        noise = np.zeros((n, 0, 8), dtype=np.float32)
        rotor0 = np.zeros((n, 2))
    use_gust = gust is not None
    gust = gust if use_gust else np.zeros((n, 0, 2))
    code, G_rows, pd, c_dt, sat, vmax = _controller(ctrl)
    off = np.ascontiguousarray(np.broadcast_to(sensors.off, (n, 2)), dtype=float)
    closed_loop(
        hw, P, AdT, BdT, float(h), int(n_sub),
        np.ascontiguousarray(x0, float), np.ascontiguousarray(rotor0, float), ref, gam, gust, use_gust,
        np.asarray(open_loop, np.bool_),
        bool(sensors.exact), np.asarray(sensors.res, float), off, float(sensors.a), float(dt), t,
        code, G_rows, pd, c_dt, sat, vmax,
        *faults,
        imu, noise, scale, float(mres), moff, float(mb0), float(ma1),
        signals, states, speed,
    )  # fmt: skip
    return truth
