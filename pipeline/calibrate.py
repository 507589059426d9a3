"""Calibrate the hardware plant from logged :class:`~pipeline.run.Run` objects.

The data side of ``aero2 calibrate`` (the model side is :mod:`aero2sim.identification`):

* :func:`prepare_run` -- a Run in the plant's conventions: pitch/yaw signs
  detected (or given), rates re-derived from the angles, voltage channels that
  contradict their motor's own speed replaced by 0, dead speed/current channels
  dropped, constant-voltage logs marked (their switch-on time is fitted), the
  pitch stop read off a plateau;
* :func:`calibrate_runs` -- split every log into a training part and a held-out
  part (the last ``holdout`` fraction), fit on the training parts only, score the
  paper model, the Table-1 model, the uncalibrated hardware plant and the
  calibrated one on the held-out parts; returns a :class:`Calibration`;
* :func:`validate_params` -- score a parameter file on another log;
* :func:`calibration_document` / :func:`write_calibration` -- the YAML file
  (``params:`` holds every :class:`~aero2sim.params.HardwareParams` field, flat, so
  ``aero2 simulate --params`` loads it; ``calibration:`` the metadata).

The HTML report is :func:`pipeline.report.render_calibration_report`.

Signals are the Run's canonical columns (SI units, radians); see
``docs/log-format.md`` and ``docs/calibration.md``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aero2sim import identification as ident
from aero2sim.params import HardwareParams

from ._io import json_safe
from .errors import InputError, PipelineError
from .rigfile import read_rig_file, write_rig_file
from .run import Run

__all__ = [
    "CalibrationError",
    "PreparedLog",
    "Calibration",
    "prepare_run",
    "calibrate_runs",
    "validate_params",
    "calibration_document",
    "write_calibration",
    "read_calibration",
    "MODELS",
    "FORMAT",
]

log = logging.getLogger("pipeline")

FORMAT = "aero2-calibration/1"
#: Models scored side by side: the paper's published A, B; Table 1's; the hardware
#: plant with its prior (manual + Table 1) constants; the calibrated hardware plant.
MODELS = ("paper", "table1", "prior", "calibrated")
_ENC = 2 * np.pi / 2880  # one pitch encoder count [rad]


class CalibrationError(PipelineError, ValueError):
    """The logs cannot be calibrated as asked (too short, nothing excited, bad options)."""


# --------------------------------------------------------------------------------------
# preparing a log
# --------------------------------------------------------------------------------------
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
        raise InputError(f"{name or 'log'}: not uniformly sampled (steps {d.min():.6g}..{d.max():.6g} s); "
                         "resample it first (aero2 ingest does)")
    file = (run.meta.extra or {}).get("file")
    name = name or (Path(file).stem if file else "log")
    notes: list[str] = []
    q = np.array(run.array(["pitch", "yaw"]), dtype=float)
    V = np.array(run.array(["voltage0", "voltage1"]), dtype=float)
    for j, s in enumerate(("pitch", "yaw", "voltage0", "voltage1")):
        arr = q[:, j] if j < 2 else V[:, j - 2]
        if not np.isfinite(arr).all():
            raise InputError(f"{name}: {s} holds {int((~np.isfinite(arr)).sum())} NaN/inf samples; "
                             "clean or re-ingest the log (aero2 ingest interpolates short gaps)")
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
                notes.append(f"speed{m}/current{m} read ~0 although voltage{m} is {np.median(V[:, m]):.3g} V and "
                             f"{('pitch', 'yaw')[axis_of[m]]} moved {np.ptp(q[:, axis_of[m]]):.2f} rad: "
                             "those channels were not logged; ignored")
                speed[:, m] = np.nan
                current[:, m] = np.nan
            else:
                notes.append(f"voltage{m} reads {np.median(V[:, m]):.3g} V but motor {m} never turned "
                             f"(|speed{m}| < 1 rad/s): the voltage row is not what reached the motor; "
                             f"voltage{m} taken as 0")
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
        notes.append("the voltages never change: the log is a step whose switch-on time was not logged; "
                     "it is fitted")
    stop = _stop_plateau(qs[:, 0], V[:, 0], dt)
    if stop is not None:
        notes.append(f"pitch rests on a plateau at {stop:+.4f} rad under thrust: taken as the mechanical stop")
    source = {"file": file, "samples": int(t.size), "sample_rate_hz": round(1.0 / dt, 6),
              "rate_window_s": rw,
              "duration_s": round(float(t[-1] - t[0]), 6),
              "mapping": (run.meta.extra or {}).get("mapping", {}).get("origin")
              if isinstance((run.meta.extra or {}).get("mapping"), dict) else None,
              "reader_warnings": list(run.warnings)}
    return PreparedLog(name, seg, sg, const, stop, notes, source)


def detect_signs(q: np.ndarray, V: np.ndarray, dt: float, speed=None) -> tuple[tuple[int, int], list[str]]:
    """Signs of pitch and yaw such that thrust of motor 0 raises the pitch and motor 1 turns the yaw positive.

    Regresses each axis' acceleration on the thrusts (``W|W|`` from the logged
    speed, else from the motor model), its rate and, for pitch, ``sin(pitch)``.
    Yaw without motor-1 drive uses the main rotor's reaction (``Kyp < 0``).
    """
    p0 = HardwareParams()
    om = ident.estimate_speed(p0, V, dt)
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
            notes.append(f"{ax} sign flipped (detected from {basis}): the log's positive {ax} is the plant's "
                         f"negative")
    return (out[0], out[1]), notes


def _stop_plateau(pitch: np.ndarray, V0: np.ndarray, dt: float) -> float | None:
    """Pitch of a mechanical stop, or None.

    A stop is where the pitch arrives at its extreme fast (>= 0.3 rad/s over the
    0.1 s before) and then stays on one encoder count for >= 0.5 s with the motor
    driven; the turning point of a slow oscillation also sits on one count for a
    while, but arrives slowly.
    """
    k = int(np.argmax(np.abs(pitch)))
    ext = pitch[k]
    if abs(ext) < 0.5:
        return None
    near = pitch[np.abs(pitch - ext) <= 3 * _ENC]
    level = float(np.median(near))  # encoder jitter of a count or two at the stop
    at = (np.abs(pitch - level) <= 1.5 * _ENC) & (np.abs(V0) > 0.5)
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


# --------------------------------------------------------------------------------------
# calibration
# --------------------------------------------------------------------------------------
@dataclass
class Calibration:
    """Everything ``aero2 calibrate`` knows after a fit.

    Attributes
    ----------
    result : aero2sim.identification.CalibrationResult
    logs : list of PreparedLog
    holdout : float
    splits : dict name -> (n_train, n_total)
    scores : dict model -> Score on all held-out parts (pooled)
    scores_per_log : dict name -> dict model -> Score
    open_loop : dict name -> measured vs model steady pitch and natural frequency
    settings : dict
    """

    result: ident.CalibrationResult
    logs: list
    holdout: float
    splits: dict
    scores: dict
    scores_per_log: dict
    open_loop: dict
    settings: dict
    test_segments: dict = field(default_factory=dict)

    @property
    def params(self) -> HardwareParams:
        return self.result.params


def _models(cal_params: HardwareParams, prior: HardwareParams, offset: float, onset, n_sub: int) -> dict:
    return {
        "paper": ident.model_by_name("paper"),
        "table1": ident.model_by_name("table1"),
        "prior": ident.HardwareModel(prior, 0.0, n_sub, "prior", onset=onset),
        "calibrated": ident.HardwareModel(cal_params, offset, n_sub, "calibrated", onset=onset),
    }


def calibrate_runs(runs: list[Run], names: list[str] | None = None, *, holdout: float = 0.5,
                   prior: HardwareParams | None = None, free=None, signs="auto", horizon: float = 1.0,
                   long_horizon: float | str | None = "auto", rate_window="auto", n_sub: int = 1, n_sub_score: int = 2,
                   n_boot: int = 0,
                   seed: int = 0, score_step: float = 0.05, fit_offsets: bool = True) -> Calibration:
    """Calibrate on the first ``1 - holdout`` of each log; score every model on the rest.

    Parameters
    ----------
    runs : list of Run
        Logs of one rig configuration (they share every plant parameter; each has
        its own pitch offset).
    names : list of str, optional
        One per run (default: file stems); must be unique.
    holdout : float
        Fraction at the end of each log kept out of the fit and used for the fit
        figures (0 <= holdout < 1; 0 reports no held-out figures).
    prior : HardwareParams, optional
        Starting point and value of everything not fitted.
    free : iterable of str, optional
        Parameters to consider (default: all of :data:`aero2sim.identification.FITTABLE`).
    signs : "auto" or (int, int)
        See :func:`prepare_run`.
    horizon : float
        Window of the simulation-error fit [s].
    long_horizon : float, "auto" or None
        Windows of the long-window stage on open-loop logs [s] ("auto": one period
        of the training data's oscillation; None: off); see
        :class:`aero2sim.identification.Calibrator`.
    rate_window : float or "auto"
        Window of the causal rate estimates [s] (see :func:`prepare_run`).
    n_sub, n_sub_score : int
        Plant substeps per sample in the fit and in scoring.
    n_boot : int
        Block-bootstrap replicates for the standard errors (0: Jacobian only).
    seed : int
    score_step : float
        Spacing of the start times of k-step predictions [s].
    fit_offsets : bool
        Fit a pitch offset per log.

    Returns
    -------
    Calibration
    """
    if not runs:
        raise CalibrationError("calibration needs at least one log")
    if not (isinstance(holdout, (int, float)) and 0.0 <= holdout < 1.0):
        raise CalibrationError(f"holdout must be a fraction in [0, 1); got {holdout!r}")
    names = list(names) if names is not None else [None] * len(runs)
    if len(names) != len(runs):
        raise CalibrationError(f"{len(names)} names for {len(runs)} logs")
    logs = [prepare_run(r, n, signs=signs, rate_window=rate_window) for r, n in zip(runs, names)]
    seen = set()
    for lg in logs:
        if lg.name in seen:
            raise CalibrationError(f"two logs are named {lg.name!r}; give them distinct names")
        seen.add(lg.name)
    dts = {round(lg.segment.dt, 9) for lg in logs}
    if len(dts) != 1:
        raise CalibrationError(f"the logs have different sample rates ({', '.join(f'{1 / d:g} Hz' for d in dts)}); "
                               "resample them to one rate")
    dt = logs[0].segment.dt
    prior = prior or HardwareParams()
    min_train = int(round((horizon + 0.5) / dt))
    train, test, splits = [], {}, {}
    for lg in logs:
        n = lg.segment.n
        k = int(round(n * (1.0 - holdout)))
        if holdout > 0 and n - k < int(round(1.5 / dt)):
            raise CalibrationError(f"{lg.name}: the held-out part ({(n - k) * dt:.2f} s) is shorter than 1.5 s; "
                                   "use a smaller --holdout or a longer log")
        if k < min_train:
            raise CalibrationError(f"{lg.name}: the training part ({k * dt:.2f} s) is shorter than "
                                   f"{horizon + 0.5:g} s; use a smaller --holdout or a longer log")
        train.append(lg.segment.slice(0, k))
        if holdout > 0:
            test[lg.name] = lg.segment.slice(k, n)
        splits[lg.name] = (k, n)
    stops = [abs(lg.stop) for lg in logs if lg.stop is not None]
    res = ident.Calibrator(prior, free=free, fit_offsets=fit_offsets,
                           onset_logs=[lg.name for lg in logs if lg.constant_voltage], horizon=horizon,
                           long_horizon=long_horizon, n_sub=n_sub, n_boot=n_boot, seed=seed).fit(train).result_
    if stops:
        lim = max(abs(lg.stop + res.offset(lg.name)) for lg in logs if lg.stop is not None)
        res.params = res.params.replace(pitch_limit=float(lim))
        res.fitted["pitch_limit"] = {"value": float(lim), "stderr": float(_ENC), "prior": prior.pitch_limit,
                                     "rel_stderr": float(_ENC / lim), "method": "pitch plateau under thrust"}
        res.kept_prior.pop("pitch_limit", None)
    else:
        res.kept_prior["pitch_limit"] = "the pitch never rested on a stop under thrust"
    scores, per_log, open_loop = {}, {}, {}
    if test:
        scores, per_log = _score_all(res, prior, logs, test, n_sub_score, score_step)
        for lg in logs:
            if lg.name in test and lg.stop is None:
                open_loop[lg.name] = open_loop_check(res.params, res.offset(lg.name), test[lg.name],
                                                     per_log[lg.name].get("calibrated"),
                                                     per_log[lg.name].get("paper"))
    settings = {"holdout": holdout, "horizon_s": horizon, "long_horizon_s": long_horizon,
                "rate_window_s": rate_window, "n_sub_fit": n_sub,
                "n_sub_score": n_sub_score, "score_step_s": score_step, "bootstrap": n_boot, "seed": seed,
                "signs": signs if signs == "auto" else list(signs)}
    return Calibration(res, logs, holdout, splits, scores, per_log, open_loop, settings, test)


def _score_all(res, prior, logs, test, n_sub, step):
    per_log = {}
    pooled = {}
    for lg in logs:
        if lg.name not in test:
            continue
        seg = test[lg.name]
        onset = res.onsets.get(lg.name)
        models = _models(res.params, prior, res.offset(lg.name), onset, n_sub)
        per_log[lg.name] = {k: ident.score(m, [seg], start_step=step) for k, m in models.items()}
    if len(per_log) == 1:
        pooled = dict(next(iter(per_log.values())))
    else:
        for k in MODELS:
            pooled[k] = _pool([per_log[n][k] for n in per_log], [test[n] for n in per_log], k)
    return pooled, per_log


def _pool(scores, segs, name) -> ident.Score:
    """Pooled fit over several logs: recomputed from the predictions is costly, so norms are combined."""
    fits = {}
    for hk in scores[0].fits:
        fits[hk] = {}
        for ax in ("pitch", "yaw"):
            vals = [s.fits[hk][ax] for s in scores if s.fits[hk][ax] is not None]
            fits[hk][ax] = round(float(np.mean(vals)), 3) if vals else None
    return ident.Score(model=name, fits=fits, horizons=scores[0].horizons, n_starts=sum(s.n_starts for s in scores))


def open_loop_check(params: HardwareParams, offset: float, seg: ident.Segment, cal_score=None,
                    paper_score=None) -> dict | None:
    """Steady pitch and natural frequency, measured on ``seg`` versus the model.

    Only for constant-voltage segments where the pitch does not sit on a stop.
    Measured: mean pitch over the segment; damped-sinusoid fit of its oscillation
    (:func:`~aero2sim.identification.measured_natural_frequency`). Model: the
    same estimator applied to the model's free run over the segment (from its
    first measured state, the Dahl friction state run along the measured angles
    before it): ``error.omega_d`` and ``error.steady_pitch_free_run`` compare
    those, like with like. For information, ``model`` also holds the plant's
    equilibrium (``error.steady_pitch``) and the frequency linearised there:
    sliding (``omega_n``, ``omega_d`` with the viscous damping: ``sqrt(Ksp cos / Jp)``)
    and, with a pre-sliding stiffness, for motion inside the pre-sliding zone
    (``omega_n_presliding``: ``sqrt((Ksp cos + sigma) / Jp)``). With Dahl friction
    the frequency depends on the amplitude, so only the free-run figure is
    comparable with the measured one.
    """
    V = seg.V
    if np.ptp(V[:, 0]) > 1e-9 or np.ptp(V[:, 1]) > 1e-9 or np.abs(V).max() < 0.5:
        return None
    y = seg.q[:, 0]
    if np.ptp(y) < 3 * _ENC:
        return None
    meas = ident.measured_natural_frequency(y, seg.dt)
    th_eq = ident.steady_pitch(params, V[0], offset)
    wn = ident.natural_frequency(params, V[0])
    zeta = params.Dp / (2 * params.Jp * wn) if wn > 0 else float("nan")
    wd = wn * math.sqrt(max(1 - zeta * zeta, 0.0))
    out = {
        "voltage": [float(V[0, 0]), float(V[0, 1])],
        "measured": {"steady_pitch": float(np.mean(y)), "omega_d": meas["omega_d"], "omega_n": meas["omega_n"],
                     "zeta": meas["zeta"], "amplitude": meas["amplitude"]},
        "model": {"steady_pitch": th_eq, "omega_n": wn, "omega_d": wd, "zeta": zeta,
                  "omega_n_presliding": float(math.sqrt(max(params.Ksp * math.cos(th_eq + offset), 0.0)
                                                        + params.presliding_pitch) / math.sqrt(params.Jp))},
    }
    if cal_score is not None and cal_score.free_run:
        fr = cal_score.free_run[0][:, 0]
        mm = ident.measured_natural_frequency(fr, seg.dt)
        out["model_free_run"] = {"steady_pitch": float(np.mean(fr)), "omega_d": mm["omega_d"],
                                 "omega_n": mm["omega_n"], "zeta": mm["zeta"]}
    if paper_score is not None and paper_score.free_run:
        fr = paper_score.free_run[0][:, 0]
        mm = ident.measured_natural_frequency(fr, seg.dt)
        out["paper_free_run"] = {"steady_pitch": float(np.mean(fr)), "omega_d": mm["omega_d"]}

    def rel(a, b):
        return float((a - b) / b) if b and np.isfinite(a) and np.isfinite(b) else None

    m = out["measured"]
    out["error"] = {
        "steady_pitch": rel(th_eq, m["steady_pitch"]),
        # like with like: the same estimator on the model's free run over the same span
        "omega_d": rel(out.get("model_free_run", {}).get("omega_d", float("nan")), m["omega_d"]),
        "omega_d_linearised": rel(wd, m["omega_d"]),
        "steady_pitch_free_run": rel(out.get("model_free_run", {}).get("steady_pitch", float("nan")),
                                     m["steady_pitch"]),
        "omega_d_free_run": rel(out.get("model_free_run", {}).get("omega_d", float("nan")), m["omega_d"]),
    }
    return out


# --------------------------------------------------------------------------------------
# validation of a parameter file on another log
# --------------------------------------------------------------------------------------
def validate_params(run: Run, params: HardwareParams, meta: dict | None = None, *, name: str | None = None,
                    signs=None, pitch_offset: float | None = None, score_step: float = 0.05,
                    n_sub: int = 2) -> dict:
    """Score ``params`` on ``run``: k-step-ahead fits and free run, next to the paper and Table-1 models.

    Parameters
    ----------
    run : Run
    params : HardwareParams
    meta : dict, optional
        The ``calibration:`` section of the parameter file: supplies the sign
        convention, the pitch offset and, if ``run`` was one of the calibration
        logs, restricts scoring to its held-out part (never the training part).
    signs : "auto" or (int, int), optional
        Default: the calibration's (if its logs agree), else ``"auto"``.
    pitch_offset : float, optional
        Default: the offset of the same log in ``meta``, else the median of its logs'.

    Returns
    -------
    dict
        ``fit_one_step``, ``fit_0.1s``, ``fit_0.5s``, ``fit_1s``, ``fit_free_run``
        (each ``{"pitch": %, "yaw": %}``, None where the signal never moved), the
        same for the other models under ``models``, plus what was scored.
    """
    meta = meta or {}
    srcs = meta.get("source_logs") or []
    rw = meta.get("settings", {}).get("rate_window_s", "auto")
    if signs is None:
        ss = {tuple(s.get("signs", (1, 1))) for s in srcs}
        signs = list(ss.pop()) if len(ss) == 1 else "auto"
    lg = prepare_run(run, name, signs=signs, rate_window=rw)
    seg = lg.segment
    notes = list(lg.notes)
    same = [s for s in srcs if s.get("name") == lg.name]
    part = "whole log"
    if same:
        k = int(same[0].get("train_samples", 0))
        if k >= seg.n - int(round(1.5 / seg.dt)):
            raise CalibrationError(f"{lg.name} was used for calibration and has no held-out part to score; "
                                   "validate on another log")
        seg = seg.slice(k, seg.n)
        part = f"held-out part only (t >= {seg.t0:.3f} s): this log was used for calibration"
        notes.append(part)
    if pitch_offset is None:
        offs = [s.get("pitch_offset", 0.0) or 0.0 for s in srcs]
        pitch_offset = float(same[0].get("pitch_offset") or 0.0) if same else (float(np.median(offs)) if offs else 0.0)
    onset = None
    if lg.constant_voltage:
        onset = float(same[0]["onset"]) if same and same[0].get("onset") is not None else \
            ident.guess_onset([lg.segment], lg.name)
        notes.append(f"constant-voltage log: switch-on taken at {onset:.3f} s")
    if seg.n < int(round(1.2 / seg.dt)):
        raise CalibrationError(f"{lg.name}: {seg.n * seg.dt:.2f} s of data to score; at least 1.2 s needed "
                               "(the 1 s-ahead prediction)")
    models = _models(params, HardwareParams(), pitch_offset, onset, n_sub)
    scores = {k: ident.score(m, [seg], start_step=score_step) for k, m in models.items() if k != "prior"}
    cal = scores["calibrated"]
    out = {"log": lg.name, "file": lg.source.get("file"), "scored": part, "samples": int(seg.n),
           "signs": list(lg.signs), "pitch_offset": pitch_offset}
    out.update(_fit_keys(cal))
    out["models"] = {k: _fit_keys(s) for k, s in scores.items() if k != "calibrated"}
    ol = None if lg.stop is not None else open_loop_check(params, pitch_offset, seg, cal, scores["paper"])
    if ol:
        out["open_loop"] = json_safe(ol)
    out["notes"] = notes
    return out


def _fit_keys(score: ident.Score) -> dict:
    return {f"fit_{k}": v for k, v in score.fits.items()}


# --------------------------------------------------------------------------------------
# the parameter file
# --------------------------------------------------------------------------------------
def calibration_document(cal: Calibration) -> dict:
    """The YAML document: ``params`` (every HardwareParams field, flat) and ``calibration`` (metadata)."""
    res = cal.result
    srcs = []
    for lg in cal.logs:
        k, n = cal.splits[lg.name]
        dt = lg.segment.dt
        off = res.offsets.get(lg.name, {})
        srcs.append({
            "name": lg.name, **{k2: v for k2, v in lg.source.items() if k2 != "reader_warnings"},
            "signs": list(lg.signs), "pitch_offset": off.get("value", 0.0), "pitch_offset_stderr": off.get("stderr"),
            "onset": res.onsets.get(lg.name), "stop": lg.stop,
            "train_samples": int(k), "train_s": [round(lg.segment.t0, 6), round(lg.segment.t0 + k * dt, 6)],
            "holdout_s": [round(lg.segment.t0 + k * dt, 6), round(lg.segment.t0 + n * dt, 6)] if k < n else None,
            "notes": list(lg.notes), "reader_warnings": lg.source.get("reader_warnings", []),
        })
    doc = {
        "format": FORMAT,
        "params": res.params.to_dict(),
        "calibration": {
            "method": "equation-error least squares, then simulation-error (windows of the fit horizon, initial "
                      "rates estimated per window, Dahl friction state run along the measured angles; pre-sliding "
                      "stiffness started from a grid and short fits; on open-loop logs the body parameters refit "
                      "over long windows at 100 Hz) with scipy.optimize.least_squares (trf, "
                      "bounds); standard errors "
                      "cluster-robust from the Jacobian" + (", block bootstrap" if cal.settings["bootstrap"] else ""),
            "source_logs": srcs,
            "fitted": res.fitted,
            "kept_prior": res.kept_prior,
            "sensor": {"pitch_offset_meaning": "pitch_plant = sign * pitch_logged + pitch_offset (the plant "
                                               "has no centre-of-mass angle; the offset stands for it)"},
            "fit_held_out": {k: _fit_keys(s) for k, s in cal.scores.items()},
            "fit_held_out_per_log": {n: {k: _fit_keys(s) for k, s in d.items()} for n, d in cal.scores_per_log.items()},
            "open_loop": cal.open_loop,
            "stage1": res.stage1,
            "settings": cal.settings,
            "diagnostics": {"cost": res.cost, "windows": res.n_windows, "nfev": res.nfev,
                            "elapsed_s": round(res.elapsed, 3), "stages": res.stages, "notes": res.notes},
        },
    }
    return json_safe(doc)


def write_calibration(cal: Calibration, path) -> Path:
    """Write the YAML parameter file atomically (:func:`pipeline.rigfile.write_rig_file`)."""
    doc = calibration_document(cal)
    return write_rig_file(cal.result.params, path, calibration=doc["calibration"], fmt=doc["format"])


read_calibration = read_rig_file
