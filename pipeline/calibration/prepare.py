"""A log in the plant's conventions: :func:`prepare_run` turns a :class:`~pipeline.run.Run` into a
:class:`PreparedLog`.

Pitch/yaw signs detected (or given), rates re-derived from the angles, voltage
channels that contradict their motor's own speed replaced by 0, dead speed/current
channels dropped, constant-voltage logs marked (their switch-on time is fitted),
the pitch stop read off a plateau. Signals are the Run's canonical columns (SI
units, radians); see ``docs/log-format.md`` and ``docs/calibration.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aero2sim import identification as ident
from aero2sim.identification import PITCH_COUNT
from aero2sim.params import HardwareParams

from ..errors import InputError
from ..run import Run
from .errors import CalibrationError

__all__ = ["PreparedLog", "log_name", "prepare_run", "detect_signs", "stop_plateau"]


@dataclass
class PreparedLog:
    """One log in the plant's conventions.

    Attributes
    ----------
    name : str
        Short name (file stem), the key of its pitch offset.
    segment : aero2sim.identification.Segment
        The whole log (angles sign-corrected, rates derived, voltages as used).
    signs : (int, int)
        Multiply the log's pitch/yaw by these to get the plant's.
    constant_voltage : bool
        The voltages never change: the log shows a step whose switch-on time was
        not logged, so it is fitted.
    stop : float or None
        |pitch| of a plateau the pitch rests on under thrust (mechanical stop), log frame.
    notes : list of str
        What was changed or dropped, and why.
    source : dict
        File, sample rate, duration, mapping used.
    """

    name: str
    segment: ident.Segment
    signs: tuple[int, int]
    constant_voltage: bool = False
    stop: float | None = None
    notes: list = field(default_factory=list)
    source: dict = field(default_factory=dict)


def _finite_col(run: Run, name: str) -> np.ndarray | None:
    if name not in run.data.columns:
        return None
    a = run.data[name].to_numpy(dtype=float)
    return a if np.isfinite(a).all() else None


def log_name(run: Run, name: str | None = None) -> str:
    """The key of ``run`` in a calibration: ``name`` if given, else its file's stem, else ``"log"``."""
    file = (run.meta.extra or {}).get("file")
    return name or (Path(file).stem if file else "log")


def prepare_run(run: Run, name: str | None = None, *, signs="auto", rate_window="auto") -> PreparedLog:
    """Turn a Run into a :class:`PreparedLog` (plant conventions).

    Parameters
    ----------
    run : Run
        Needs ``pitch``, ``yaw``, ``voltage0``, ``voltage1``; uses ``speed0/1``,
        ``current0/1`` where present.
    name : str, optional
        Key of this log (default: the file stem from the metadata, else ``"log"``).
    signs : "auto" or (int, int)
        Sign of pitch and yaw relative to the plant's convention (positive
        ``voltage0`` raises the pitch; positive ``voltage1`` turns the yaw
        positive). ``"auto"`` detects them from the data (:func:`detect_signs`).
    rate_window : float or "auto"
        Window of the causal rate estimate (:func:`aero2sim.identification.causal_rates`)
        [s]; ``"auto"`` picks it per axis (:func:`~aero2sim.identification.select_rate_window`).

    Raises
    ------
    MissingSignalError, InputError
    """
    run.require(("pitch", "yaw", "voltage0", "voltage1"), "calibration")
    t = run.t
    if t.size < 10:
        raise CalibrationError(f"{name or 'log'}: only {t.size} samples; calibration needs seconds of data")
    d = np.diff(t)
    dt = float(np.median(d))
    if not dt > 0 or np.abs(d - dt).max() > 0.01 * dt + 1e-9:
        raise InputError(
            f"{name or 'log'}: not uniformly sampled (steps {d.min():.6g}..{d.max():.6g} s); "
            "resample it first (aero2 ingest does)"
        )
    file = (run.meta.extra or {}).get("file")
    name = log_name(run, name)
    notes: list[str] = []
    q = np.array(run.array(["pitch", "yaw"]), dtype=float)
    V = np.array(run.array(["voltage0", "voltage1"]), dtype=float)
    for j, s in enumerate(("pitch", "yaw", "voltage0", "voltage1")):
        arr = q[:, j] if j < 2 else V[:, j - 2]
        if not np.isfinite(arr).all():
            raise InputError(
                f"{name}: {s} holds {int((~np.isfinite(arr)).sum())} NaN/inf samples; "
                "clean or re-ingest the log (aero2 ingest interpolates short gaps)"
            )
    speed = np.full_like(V, np.nan)
    current = np.full_like(V, np.nan)
    for m in range(2):
        sp, cu = _finite_col(run, f"speed{m}"), _finite_col(run, f"current{m}")
        if sp is not None:
            speed[:, m] = sp
        if cu is not None:
            current[:, m] = cu
    # --- channels that contradict each other ---
    axis_of = {0: 0, 1: 1}  # motor -> the axis it mainly drives
    for m in range(2):
        driven = np.mean(np.abs(V[:, m]) > 1.0) > 0.1
        if not driven or not np.isfinite(speed[:, m]).all():
            continue
        if np.abs(speed[:, m]).max() < 1.0:
            moved = np.ptp(q[:, axis_of[m]]) > 0.05
            if moved:
                notes.append(
                    f"speed{m}/current{m} read ~0 although voltage{m} is {np.median(V[:, m]):.3g} V and "
                    f"{('pitch', 'yaw')[axis_of[m]]} moved {np.ptp(q[:, axis_of[m]]):.2f} rad: "
                    "those channels were not logged; ignored"
                )
                speed[:, m] = np.nan
                current[:, m] = np.nan
            else:
                notes.append(
                    f"voltage{m} reads {np.median(V[:, m]):.3g} V but motor {m} never turned "
                    f"(|speed{m}| < 1 rad/s): the voltage row is not what reached the motor; "
                    f"voltage{m} taken as 0"
                )
                V[:, m] = 0.0
    for m in range(2):  # keep speed/current only where they carry information
        if np.isfinite(speed[:, m]).all() and np.abs(V[:, m]).max() < 0.5 and np.abs(speed[:, m]).max() < 1.0:
            speed[:, m] = 0.0
    spd = speed if np.isfinite(speed).any() else None
    cur = current if np.isfinite(current).any() else None
    # --- signs ---
    if signs == "auto":
        sg, why = detect_signs(q, V, dt, spd)
        notes.extend(why)
    else:
        try:
            sg = tuple(int(s) for s in signs)
        except (TypeError, ValueError):
            raise InputError(f"signs must be 'auto' or two of +1/-1; got {signs!r}") from None
        if len(sg) != 2 or any(s not in (1, -1) for s in sg):
            raise InputError(f"signs must be 'auto' or two of +1/-1; got {signs!r}")
    qs = q * np.array(sg, float)
    rw = []
    for j in range(2):
        rw.append(ident.select_rate_window(qs[:, j], dt) if rate_window == "auto" else float(rate_window))
    w = np.stack([ident.causal_rates(qs[:, j], dt, rw[j]) for j in range(2)], 1)
    seg = ident.Segment(qs, w, V, dt, name, spd, cur, t0=float(t[0]))
    const = bool(np.ptp(V[:, 0]) < 1e-9 and np.ptp(V[:, 1]) < 1e-9 and np.abs(V).max() > 0.5)
    if const:
        notes.append("the voltages never change: the log is a step whose switch-on time was not logged; it is fitted")
    stop = stop_plateau(qs[:, 0], V[:, 0], dt)
    if stop is not None:
        notes.append(f"pitch rests on a plateau at {stop:+.4f} rad under thrust: taken as the mechanical stop")
    source = {
        "file": file,
        "samples": int(t.size),
        "sample_rate_hz": round(1.0 / dt, 6),
        "rate_window_s": rw,
        "duration_s": round(float(t[-1] - t[0]), 6),
        "mapping": (run.meta.extra or {}).get("mapping", {}).get("origin")
        if isinstance((run.meta.extra or {}).get("mapping"), dict)
        else None,
        "reader_warnings": list(run.warnings),
    }
    return PreparedLog(name, seg, sg, const, stop, notes, source)


def detect_signs(q: np.ndarray, V: np.ndarray, dt: float, speed=None) -> tuple[tuple[int, int], list[str]]:
    """Signs of pitch and yaw such that thrust of motor 0 raises the pitch and motor 1 turns the yaw positive.

    Regresses each axis' acceleration on the thrusts (``W|W|`` from the logged
    speed, else from the motor model), its rate and, for pitch, ``sin(pitch)``.
    Yaw without motor-1 drive uses the main rotor's reaction (``Kyp < 0``).
    """
    from aero2sim.estimation import ActuatorModel

    p0 = HardwareParams()
    om = ActuatorModel.hardware(p0).rotor_speeds(np.asarray(V, float)[None], dt)[0][0, :-1]
    if speed is not None:
        om = np.where(np.isfinite(speed), speed, om)
    g = om * np.abs(om)
    notes = []
    out = [1, 1]
    for j, ax in enumerate(("pitch", "yaw")):
        if np.ptp(q[:, j]) < 0.02:
            continue
        a = ident.derivatives_sg(q[:, j], dt, 0.2, 3, 2)
        w = ident.derivatives_sg(q[:, j], dt, 0.2, 3, 1)
        cols = [g[:, 0], g[:, 1], w, np.ones_like(w)] + ([np.sin(q[:, j])] if j == 0 else [])
        X = np.c_[tuple(cols)]
        scale = np.abs(X).max(0) + 1e-12
        coef = np.linalg.lstsq(X / scale, a, rcond=None)[0] / scale
        drive = 0 if j == 0 else 1
        if np.abs(V[:, drive]).max() > 0.5:
            s = 1 if coef[drive] >= 0 else -1
            basis = f"motor {drive} thrust"
        elif j == 1 and np.abs(V[:, 0]).max() > 0.5:
            s = 1 if coef[0] <= 0 else -1  # reaction torque of the main rotor turns yaw negative
            basis = "the main rotor's reaction torque (Kyp < 0)"
        else:
            continue
        out[j] = s
        if s < 0:
            notes.append(f"{ax} sign flipped (detected from {basis}): the log's positive {ax} is the plant's negative")
    return (out[0], out[1]), notes


def stop_plateau(pitch: np.ndarray, V0: np.ndarray, dt: float) -> float | None:
    """Pitch [rad] of a mechanical stop in ``pitch`` (T,) with motor-0 voltage ``V0`` (T,) [V], or None.

    A stop is where the pitch arrives at its extreme fast (>= 0.3 rad/s over the
    0.1 s before) and then stays on one encoder count for >= 0.5 s with the motor
    driven; the turning point of a slow oscillation also sits on one count for a
    while, but arrives slowly.
    """
    k = int(np.argmax(np.abs(pitch)))
    ext = pitch[k]
    if abs(ext) < 0.5:
        return None
    near = pitch[np.abs(pitch - ext) <= 3 * PITCH_COUNT]
    level = float(np.median(near))  # encoder jitter of a count or two at the stop
    at = (np.abs(pitch - level) <= 1.5 * PITCH_COUNT) & (np.abs(V0) > 0.5)
    m = int(round(0.1 / dt))
    i = 0
    n = at.size
    while i < n:
        if not at[i]:
            i += 1
            continue
        j = i
        while j < n and at[j]:
            j += 1
        if (j - i) * dt >= 0.5 and i >= m and abs(pitch[i] - pitch[i - m]) / (m * dt) >= 0.3:
            return level
        i = j
    return None
