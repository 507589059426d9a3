"""Batched window simulation: the hardware plant run from the measured state over many windows at once.

One :class:`~aero2sim.plant.HardwarePlant` steps every (candidate parameter set,
window) pair of a segment together; the simulation-error fit, its Jacobian and
the long-window gate all go through :func:`simulate_windows`. The Dahl friction
state at a window start is run along the measured angles
(:func:`window_dahl_states`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..friction import dahl_states
from ..params import HardwareParams
from ..plant import HardwarePlant
from .motor_speed import motor_step
from .segments import Segment, onset_voltage
from .specs import DAHL_PAIRS

__all__ = ["WindowPrediction", "simulate_windows", "window_dahl_states"]


class WindowPrediction(NamedTuple):
    """What :func:`simulate_windows` predicts, each (C, W, K, 2): candidates x windows x samples x axis/motor."""

    q: np.ndarray  #: pitch, yaw [rad] (log frame: the offset removed)
    speed: np.ndarray  #: rotor speeds [rad/s]
    current: np.ndarray  #: motor currents [A]


def simulate_windows(
    cands: list[HardwareParams],
    offsets: np.ndarray,
    seg: Segment,
    starts: np.ndarray,
    H: int,
    stride: int,
    n_sub: int,
    burn_in: int,
    onset: np.ndarray | None = None,
    dw0: np.ndarray | None = None,
    z0: np.ndarray | None = None,
) -> WindowPrediction:
    """Simulate ``len(cands) x len(starts)`` windows at once, one plant run per (candidate, window).

    Each window starts from the measured state at ``starts`` (the pitch plus the
    candidate's offset), with the logged rotor speed where there is one, else the
    speed reached by a motor-only run over the ``burn_in`` samples of voltages
    before the start (:func:`~aero2sim.identification.motor_speed.motor_step`),
    and replays the logged voltages for ``H`` samples.

    Parameters
    ----------
    cands : list of HardwareParams
        The C candidate parameter sets.
    offsets : ndarray (C,)
        Pitch offset of each candidate [rad] (``q_plant = q + offset``).
    seg : Segment
    starts : ndarray (W,) of int
        Window start samples.
    H, stride : int
        Window length [samples]; every ``stride``-th sample is returned.
    n_sub, burn_in : int
        Plant substeps per sample; motor-only samples before each start.
    onset : ndarray (C,), optional
        Switch-on time of the voltages per candidate [s] (:func:`onset_voltage`).
    dw0 : ndarray (C, W, 2), optional
        Corrections added to the measured initial rates [rad/s].
    z0 : ndarray (C, W, 2), optional
        Dahl friction state at each window start (default: run along the measured
        angles, :func:`window_dahl_states`).

    Returns
    -------
    WindowPrediction
        Angles (plant frame minus offset) [rad], rotor speeds [rad/s] and currents
        [A] at ``starts + stride*k`` (k = 1..H//stride), each (C, W, K, 2).
    """
    C, W = len(cands), len(starts)
    K = H // stride
    plist = [p for p in cands for _ in range(W)]
    plant = HardwarePlant(plist, dt=seg.dt, n_sub=n_sub)
    off = np.repeat(np.asarray(offsets, float), W)  # (C*W,)
    st = np.tile(starts, C)
    q0 = seg.q[st].copy()
    q0[:, 0] += off
    w0 = seg.w[st] if dw0 is None else seg.w[st] + np.asarray(dw0).reshape(C * W, 2)
    plant.set_state(np.concatenate([q0, w0], 1))
    Vfull = seg.V
    Vdrive = np.tile(Vfull[None], (C, 1, 1)) if onset is None else onset_voltage(Vfull, onset, seg)
    # initial rotor speeds: measured where logged, else motor-only burn-in over the past voltages
    om = np.zeros((C * W, 2))
    need = [m for m in range(2) if not seg.has_speed(m)]
    if need:
        hist = np.concatenate([np.tile(seg.V_hist[None], (C, 1, 1)), Vdrive], 1) if seg.V_hist.size else Vdrive
        h0 = seg.V_hist.shape[0]
        ci = np.repeat(np.arange(C), W)
        b = int(burn_in)
        idx0 = h0 + st - b
        first = hist[ci, np.maximum(idx0, 0)]
        om_b = plant.motor.steady_speed(first)
        for k in range(b):
            idx = idx0 + k
            Vk = hist[ci, np.clip(idx, 0, None)]
            om_b = np.where((idx >= 0)[:, None], motor_step(plant, om_b, Vk), om_b)
        om[:, need] = om_b[:, need]
    for m in range(2):
        if seg.has_speed(m):
            om[:, m] = seg.speed[st, m]
    plant.om = om
    if plant.dahl:
        if z0 is None:
            z0 = window_dahl_states(cands, seg, starts)
        plant.z = np.asarray(z0, float).reshape(C * W, 2).copy()
    ci = np.repeat(np.arange(C), W)
    gam = np.zeros((C * W, 2))
    Qp = np.empty((K, C * W, 2))
    Op = np.empty((K, C * W, 2))
    Ip = np.empty((K, C * W, 2))
    for k in range(H):
        plant.step(Vdrive[ci, st + k], gam)
        if (k + 1) % stride == 0:
            j = (k + 1) // stride - 1
            Qp[j] = plant.q
            Op[j] = plant.om
            Ip[j] = plant.motor.current(plant.om, Vdrive[ci, st + k + 1])
    Qp[..., 0] -= off
    Qp = Qp.transpose(1, 0, 2).reshape(C, W, K, 2)
    Op = Op.transpose(1, 0, 2).reshape(C, W, K, 2)
    Ip = Ip.transpose(1, 0, 2).reshape(C, W, K, 2)
    return WindowPrediction(Qp, Op, Ip)


def window_dahl_states(cands: list[HardwareParams], seg: Segment, starts: np.ndarray, cache=None) -> np.ndarray:
    """Dahl state (C, W, 2) [rad] of every candidate at every window start, from the measured angles.

    The state is run along the log's measured path up to each start
    (:func:`aero2sim.friction.dahl_states`, history included); 0 for an axis
    without pre-sliding stiffness. Parameter sets sharing (sigma, C) of an axis
    share one pass along the path; ``cache`` (a dict) keeps passes between calls
    (key: segment, axis, sigma, C).
    """
    h0 = seg.q_hist.shape[0]
    at = np.asarray(starts, int) + h0
    out = np.zeros((len(cands), len(at), 2))
    for j, (sn, cn) in enumerate(DAHL_PAIRS):
        keys = [(float(getattr(p, sn)), float(getattr(p, cn))) for p in cands]
        todo = sorted({k for k in keys if k[0] > 0})
        if not todo:
            continue
        got = {}
        miss = []
        for k in todo:
            ck = (id(seg), j, k, at.tobytes()) if cache is not None else None
            if ck is not None and ck in cache:
                got[k] = cache[ck]
            else:
                miss.append(k)
        if miss:
            Z = dahl_states(seg.path(j), [k[0] for k in miss], [k[1] for k in miss], at)
            for k, zrow in zip(miss, Z):
                got[k] = zrow
                if cache is not None:
                    cache[(id(seg), j, k, at.tobytes())] = zrow
        for c, k in enumerate(keys):
            if k[0] > 0:
                out[c, :, j] = got[k]
    return out
