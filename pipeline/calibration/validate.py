"""Checks of a parameter set on a log: :func:`scoring_segment` (what is scored), :func:`validate_params`
(held-out fit figures next to the paper's and Table 1's models) and :func:`open_loop_check` (steady pitch
and natural frequency, measured vs model)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aero2sim import identification as ident
from aero2sim.identification import PITCH_COUNT
from aero2sim.params import HardwareParams

from .._io import json_safe
from ..progress import progress
from ..run import Run
from .errors import CalibrationError
from .prepare import PreparedLog, log_name, prepare_run
from .scoring import fit_keys, models_for

__all__ = ["ScoringSegment", "open_loop_check", "scoring_segment", "validate_params"]


def open_loop_check(
    params: HardwareParams, offset: float, seg: ident.Segment, cal_score=None, paper_score=None
) -> dict | None:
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
    if np.ptp(y) < 3 * PITCH_COUNT:
        return None
    meas = ident.measured_natural_frequency(y, seg.dt)
    th_eq = ident.steady_pitch(params, V[0], offset)
    wn = ident.natural_frequency(params, V[0])
    zeta = params.Dp / (2 * params.Jp * wn) if wn > 0 else float("nan")
    wd = wn * math.sqrt(max(1 - zeta * zeta, 0.0))
    out = {
        "voltage": [float(V[0, 0]), float(V[0, 1])],
        "measured": {
            "steady_pitch": float(np.mean(y)),
            "omega_d": meas["omega_d"],
            "omega_n": meas["omega_n"],
            "zeta": meas["zeta"],
            "amplitude": meas["amplitude"],
        },
        "model": {
            "steady_pitch": th_eq,
            "omega_n": wn,
            "omega_d": wd,
            "zeta": zeta,
            "omega_n_presliding": float(
                math.sqrt(max(params.Ksp * math.cos(th_eq + offset), 0.0) + params.presliding_pitch)
                / math.sqrt(params.Jp)
            ),
        },
    }
    if cal_score is not None and cal_score.free_run:
        fr = cal_score.free_run[0][:, 0]
        mm = ident.measured_natural_frequency(fr, seg.dt)
        out["model_free_run"] = {
            "steady_pitch": float(np.mean(fr)),
            "omega_d": mm["omega_d"],
            "omega_n": mm["omega_n"],
            "zeta": mm["zeta"],
        }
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
        "steady_pitch_free_run": rel(
            out.get("model_free_run", {}).get("steady_pitch", float("nan")), m["steady_pitch"]
        ),
        "omega_d_free_run": rel(out.get("model_free_run", {}).get("omega_d", float("nan")), m["omega_d"]),
    }
    return out


@dataclass
class ScoringSegment:
    """The part of a log that a parameter set is scored on, and the log's settings from the calibration.

    Attributes
    ----------
    log : PreparedLog
        The whole log in the plant's conventions (:func:`~pipeline.calibration.prepare.prepare_run`).
    segment : aero2sim.identification.Segment
        What is scored: the held-out part if the calibration was fitted on this log, else the whole log.
    held_out : bool
        ``segment`` is the held-out part of a calibration log (the fit did not see it).
    trained_on : bool
        The calibration was fitted on this log (``meta["source_logs"]`` names it).
    pitch_offset : float
        Pitch offset [rad] of the calibrated model on this log.
    onset : float or None
        Switch-on time [s, log time] of a constant-voltage log, else None.
    part : str
        What ``segment`` is, in words (for notes and reports).
    notes : list of str
        What was changed while preparing the log, and what was scored.
    """

    log: PreparedLog
    segment: ident.Segment
    held_out: bool
    trained_on: bool
    pitch_offset: float
    onset: float | None
    part: str
    notes: list = field(default_factory=list)


def scoring_segment(
    run: Run,
    meta: dict | None = None,
    *,
    name: str | None = None,
    signs=None,
    pitch_offset: float | None = None,
    whole_if_no_holdout: bool = False,
) -> ScoringSegment:
    """Prepare ``run`` and pick what a parameter set is scored on, with the settings ``meta`` recorded.

    One selection for ``aero2 calibrate --validate`` (:func:`validate_params`) and the report's rig
    section (:func:`pipeline.report.rig.response_figures`); the rules are in ``docs/calibration.md``
    ("Validating a parameter file").

    Parameters
    ----------
    run : Run
    meta : dict, optional
        The ``calibration:`` section of the parameter file (``source_logs``, ``settings``).
    name : str, optional
        Key of this log (default: its file stem); a calibration log is recognised by it.
    signs : "auto" or (int, int), optional
        Default: this log's recorded signs if the calibration was fitted on it, else the
        calibration's if its logs agree, else ``"auto"``.
    pitch_offset : float, optional
        Default [rad]: this log's recorded offset, else the median of the calibration logs', else 0.
    whole_if_no_holdout : bool
        A calibration log whose held-out part is shorter than 1.5 s: score the whole log (and say it
        was trained on) instead of raising.

    Raises
    ------
    CalibrationError
        A calibration log with no held-out part (unless ``whole_if_no_holdout``); less than 1.2 s
        to score (the 1 s-ahead prediction needs it).
    """
    meta = meta or {}
    srcs = meta.get("source_logs") or []
    rw = meta.get("settings", {}).get("rate_window_s", "auto")
    name = log_name(run, name)
    same = next((s for s in srcs if s.get("name") == name), None)
    if signs is None:
        if same is not None and same.get("signs") is not None:
            signs = list(same["signs"])
        else:
            ss = {tuple(s.get("signs", (1, 1))) for s in srcs}
            signs = list(ss.pop()) if len(ss) == 1 else "auto"
    lg = prepare_run(run, name, signs=signs, rate_window=rw)
    seg = lg.segment
    notes = list(lg.notes)
    held_out = False
    if same is not None:
        k = int(same.get("train_samples", 0))
        if k < seg.n - int(round(1.5 / seg.dt)):
            seg, held_out = seg.slice(k, seg.n), True
            part = f"held-out part only (t >= {seg.t0:.3f} s): this log was used for calibration"
        elif whole_if_no_holdout:
            part = "the whole log: it was used for calibration and has no held-out part, so the fit saw it"
        else:
            raise CalibrationError(
                f"{lg.name} was used for calibration and has no held-out part to score; validate on another log"
            )
        notes.append(part)
    else:
        part = "whole log"
    if pitch_offset is None:
        offs = [s.get("pitch_offset", 0.0) or 0.0 for s in srcs]
        if same is not None:
            pitch_offset = float(same.get("pitch_offset") or 0.0)
        else:
            pitch_offset = float(np.median(offs)) if offs else 0.0
    onset = None
    if lg.constant_voltage:
        recorded = same.get("onset") if same is not None else None
        onset = float(recorded) if recorded is not None else ident.guess_onset([lg.segment], lg.name)
        notes.append(f"constant-voltage log: switch-on taken at {onset:.3f} s")
    if seg.n < int(round(1.2 / seg.dt)):
        raise CalibrationError(
            f"{lg.name}: {seg.n * seg.dt:.2f} s of data to score; at least 1.2 s needed (the 1 s-ahead prediction)"
        )
    return ScoringSegment(lg, seg, held_out, same is not None, float(pitch_offset), onset, part, notes)


def validate_params(
    run: Run,
    params: HardwareParams,
    meta: dict | None = None,
    *,
    name: str | None = None,
    signs=None,
    pitch_offset: float | None = None,
    score_step: float = 0.05,
    n_sub: int = 2,
) -> dict:
    """Score ``params`` on ``run``: k-step-ahead fits and free run, next to the paper and Table-1 models.

    Parameters
    ----------
    run : Run
    params : HardwareParams
    meta : dict, optional
        The ``calibration:`` section of the parameter file: supplies the sign
        convention, the pitch offset and, if ``run`` was one of the calibration
        logs, restricts scoring to its held-out part (never the training part).
    signs, pitch_offset, name :
        As :func:`scoring_segment`, which picks what is scored.

    Returns
    -------
    dict
        ``fit_one_step``, ``fit_0.1s``, ``fit_0.5s``, ``fit_1s``, ``fit_free_run``
        (each ``{"pitch": %, "yaw": %}``, None where the signal never moved), the
        same for the other models under ``models``, plus what was scored.
    """
    sc = scoring_segment(run, meta, name=name, signs=signs, pitch_offset=pitch_offset)
    lg, seg = sc.log, sc.segment
    models = models_for(params, HardwareParams(), sc.pitch_offset, sc.onset, n_sub)
    progress.info(
        "scoring the parameters, the paper's and Table 1's models on %.1f s of %s ...", seg.n * seg.dt, lg.name
    )
    scores = {k: ident.score(m, [seg], start_step=score_step) for k, m in models.items() if k != "prior"}
    cal = scores["calibrated"]
    out = {
        "log": lg.name,
        "file": lg.source.get("file"),
        "scored": sc.part,
        "samples": int(seg.n),
        "signs": list(lg.signs),
        "pitch_offset": sc.pitch_offset,
    }
    out.update(fit_keys(cal))
    out["models"] = {k: fit_keys(s) for k, s in scores.items() if k != "calibrated"}
    ol = None if lg.stop is not None else open_loop_check(params, sc.pitch_offset, seg, cal, scores["paper"])
    if ol:
        out["open_loop"] = json_safe(ol)
    out["notes"] = sc.notes
    return out
