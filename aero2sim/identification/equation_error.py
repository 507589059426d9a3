"""Equation error: linear least squares on the dynamics, sample by sample (the calibration's starting point).

The motor equations ``V = Rm i + km W`` and ``Jr W' = km i - c W|W|`` where speed
(and current) are logged; then each axis' acceleration (second derivative of the
angle by a Savitzky-Golay filter) regressed on the thrusts ``~ W|W|``
(:func:`aero2sim.motor.thrust`), the rate, the smoothed ``sat(rate)``
(:func:`aero2sim.friction.coulomb`) and, for the pitch, ``sin(pitch)``. Fast and
biased by the noise of the differentiated angles.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import lsq_linear

from ..friction import coulomb
from ..motor import thrust
from ..params import HardwareParams
from .motor_speed import estimate_speed
from .segments import Segment, derivatives_sg
from .specs import clip_param

__all__ = ["EquationErrorResult", "equation_error"]


@dataclass
class EquationErrorResult:
    """Outcome of :func:`equation_error`.

    Attributes
    ----------
    params : HardwareParams
        The prior with the fitted parameters replaced (clipped to their search bounds).
    estimates : dict
        Raw estimates per group (``"motor"``, ``"pitch"``, ``"yaw"``): name -> value in the
        parameter's unit, before clipping (the motor group after it).
    """

    params: HardwareParams
    estimates: dict = field(default_factory=dict)


def equation_error(
    segments: list[Segment], prior: HardwareParams, free: set[str], *, exc: dict, accel_window: float = 0.1
) -> EquationErrorResult:
    """Linear least-squares fit of the dynamics, sample by sample (stage 1 of the calibration).

    Parameters
    ----------
    segments : list of Segment
        Training data.
    prior : HardwareParams
        Value of everything not fitted, and the origin of the bounds.
    free : set of str
        Parameters to fit (names of :data:`~aero2sim.identification.specs.FITTABLE`).
    exc : dict
        :func:`~aero2sim.identification.excitation.excitation` of ``segments``: an
        axis that never moved is not regressed.
    accel_window : float
        Savitzky-Golay window of the angle derivatives [s].

    Returns
    -------
    EquationErrorResult
        Updated parameters (only those in ``free``; out-of-bound values are clipped
        to the search bounds) and the raw estimates.
    """
    p = prior
    info: dict = {}
    # --- motors ---
    rows_w = []
    for s in segments:
        for m in range(2):
            if not (s.has_speed(m) and np.abs(s.V[:, m]).max() > 0.5):
                continue
            W = derivatives_sg(s.speed[:, m], s.dt, 0.05, 2, 0)
            dW = derivatives_sg(s.speed[:, m], s.dt, 0.05, 2, 1)
            cur = s.current[:, m] if s.has_current(m) else None
            rows_w.append((s.V[:, m], W, dW, cur))
    if rows_w and "km" in free | {"Jr", "motor_drag"}:
        V = np.concatenate([r[0] for r in rows_w])
        W = np.concatenate([r[1] for r in rows_w])
        dW = np.concatenate([r[2] for r in rows_w])
        have_i = all(r[3] is not None for r in rows_w)
        km, Rm = p.km, p.Rm
        if have_i:
            i = np.concatenate([r[3] for r in rows_w])
            ok = np.abs(i) < 0.95 * p.i_max
            if "Rm" in free and "km" in free:
                sol = np.linalg.lstsq(np.c_[i[ok], W[ok]], V[ok], rcond=None)[0]
                Rm, km = float(sol[0]), float(sol[1])
            elif "km" in free:
                km = float(np.linalg.lstsq(W[ok, None], V[ok] - p.Rm * i[ok], rcond=None)[0][0])
            a = lsq_linear(np.c_[i, -W * np.abs(W)], dW, bounds=([1e-9, 0.0], [np.inf, np.inf])).x
            Jr = km / a[0]
            c = a[1] * Jr
        else:
            a = lsq_linear(np.c_[V, -W, -W * np.abs(W)], dW, bounds=([1e-9, 0, 0], [np.inf] * 3)).x
            if "km" in free and a[1] > 0:
                km = float(a[1] / a[0])
            Jr = km / (a[0] * Rm)
            c = a[2] * Jr
        upd = {"km": km, "Rm": Rm, "Jr": Jr, "motor_drag": c}
        p = p.replace(**{k: clip_param(k, v, prior) for k, v in upd.items() if k in free})
        info["motor"] = {k: float(getattr(p, k)) for k in upd}
    # --- body: per axis, acceleration on thrust, rate, sat(rate), sin(pitch) ---
    for j, axis in enumerate(("pitch", "yaw")):
        names = ("Kpp", "Kpy", "Dp", "coulomb_pitch", "Ksp") if j == 0 else ("Kyp", "Kyy", "Dy", "coulomb_yaw")
        if not (set(names) & free) or not exc[axis]:
            continue
        X, y = [], []
        for s in segments:
            om = s.speed_hint
            if om is None:
                V = np.concatenate([s.V_hist, s.V]) if s.V_hist.size else s.V
                om = estimate_speed(p, V, s.dt)[s.V_hist.shape[0] :]
            if s.speed is not None:
                om = np.where(np.isfinite(s.speed), s.speed, om)
            q = derivatives_sg(s.q[:, j], s.dt, accel_window, 3, 0)
            w = derivatives_sg(s.q[:, j], s.dt, accel_window, 3, 1)
            a = derivatives_sg(s.q[:, j], s.dt, accel_window, 3, 2)
            keep = np.ones(s.n, bool)
            if j == 0:  # not at the stop
                keep &= np.abs(q) < 0.98 * p.pitch_limit
            g = thrust(om, p.thrust_coefficient, p.reverse_thrust)
            cols = [g[:, 0], g[:, 1], -w, -coulomb(w, 1.0)]
            if j == 0:
                cols.append(-np.sin(q))
            X.append(np.c_[tuple(cols)][keep])
            y.append(a[keep])
        X, y = np.concatenate(X), np.concatenate(y)
        J = p.Jp if j == 0 else p.Jy
        scale = np.abs(X).max(0) + 1e-12
        lo = [-np.inf, -np.inf, 0.0, 0.0] + ([0.0] if j == 0 else [])
        hi = [np.inf] * len(lo)
        coef = lsq_linear(X / scale, y, bounds=(lo, hi)).x / scale
        Dt = p.Dt
        vals = {names[0]: coef[0] * J / Dt, names[1]: coef[1] * J / Dt, names[2]: coef[2] * J, names[3]: coef[3] * J}
        if j == 0:
            vals["Ksp"] = coef[4] * J
        upd = {k: clip_param(k, v, prior) for k, v in vals.items() if k in free}
        p = p.replace(**upd)
        info[axis] = {k: float(v) for k, v in vals.items()}
    return EquationErrorResult(p, info)
