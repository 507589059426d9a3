"""A rig file in the report (``aero2 report --params rig.yaml [--calibration-log LOG]``): what it holds, drawn.

What :func:`pipeline.rigfile.read_rig_file` gives back of a file ``aero2 calibrate`` wrote (or of a
plain parameter file): every hardware parameter beside its default (:class:`~aero2sim.params.HardwareParams`),
the fitted ones with their standard errors, the ones that kept the prior and why; the held-out fit
figures the file records per model and horizon (a figure); the healthy reference of its ``diagnosis``
section; the logs it was calibrated on. With the calibration log (``--calibration-log``, or the file
the rig file names if it is still there) the measured response beside the calibrated model's and the
defaults' (free run and 1 s-ahead predictions over the log's held-out part, the same scoring as
``aero2 calibrate --validate``; :func:`pipeline.report.calibration.trace_figures`). The calibration
itself is not changed or re-run: the file is shown as it is.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from .figures import pyplot

__all__ = ["RigSection", "rig_section", "fit_figure", "response_figures"]

#: horizons of the recorded fit figures, in the order drawn
HORIZONS = ("one_step", "0.1s", "0.5s", "1s", "free_run")


@dataclass
class RigSection:
    """What the report shows of one rig file.

    Attributes
    ----------
    name : str
        File name.
    fmt : str
        What wrote it: ``aero2 calibrate`` (it has a ``calibration`` section) or a plain parameter file.
    rows : list of dict
        ``{"name", "default", "value", "change", "stderr", "note"}`` per parameter that is fitted,
        kept at the prior or differs from the default (strings, formatted).
    same : int
        Parameters equal to the default and not mentioned by the calibration.
    fits : dict
        Model -> ``fit_<horizon>`` -> ``{"pitch": %, "yaw": %}`` as recorded (held-out).
    sources : list of dict
        The calibration logs (name, file, train / held-out span, notes).
    reference : dict or None
        The ``diagnosis`` section: healthy ``spread``, ``allowance`` and ``rotor_inertia`` scale, each
        "motor0 / motor1" to two decimals.
    log : str or None
        The calibration log drawn, or why none is.
    figures : list of str
        Data URIs: the recorded fits, then measured vs model (free run, 1 s ahead).
    """

    name: str
    fmt: str
    rows: list = field(default_factory=list)
    same: int = 0
    fits: dict = field(default_factory=dict)
    sources: list = field(default_factory=list)
    reference: dict | None = None
    log: str | None = None
    figures: list = field(default_factory=list)


def _g(v) -> str:
    return "–" if v is None else f"{v:.4g}"


def _rows(params, meta: dict) -> tuple[list, int]:
    from aero2sim.params import HardwareParams

    default = HardwareParams()
    fitted, kept = meta.get("fitted") or {}, meta.get("kept_prior") or {}
    rows, same = [], 0
    for f in dataclasses.fields(HardwareParams):
        v, d = getattr(params, f.name), getattr(default, f.name)
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        moved = not math.isclose(float(v), float(d), rel_tol=1e-9, abs_tol=1e-15)
        if f.name not in fitted and f.name not in kept and not moved:
            same += 1
            continue
        change = "–" if not moved else (f"{100 * (v - d) / d:+.1f} %" if d else "new")
        if f.name in fitted:
            fi = fitted[f.name]
            se, rel = _number(fi.get("stderr")), _number(fi.get("rel_stderr"))
            stderr = "–" if se is None else f"{se:.2g}" + ("" if rel is None else f" ({100 * rel:.0f} %)")
            note = str(fi.get("method", "fitted"))
        elif f.name in kept:
            stderr, note = "–", f"kept the prior: {kept[f.name]}"  # escaped by the template
        else:
            stderr, note = "–", "set in the file"
        rows.append(
            {"name": f.name, "default": _g(d), "value": _g(v), "change": change, "stderr": stderr, "note": note}
        )
    return rows, same


def _number(v):
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{v!r} is not a number")
    return float(v)


def _fits(meta: dict) -> dict:
    """``fit_held_out`` of the calibration section as ``model -> fit_<h> -> {"pitch", "yaw"}`` of numbers or None."""
    fits = meta.get("fit_held_out") or {}
    return {
        str(m): {str(k): {ax: _number(v.get(ax)) for ax in ("pitch", "yaw")} for k, v in fk.items()}
        for m, fk in fits.items()
    }


def fit_figure(fits: dict):
    """The recorded held-out fits: one panel per axis, bars per model and horizon [%]."""
    plt = pyplot()
    models = list(fits)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.2), sharey=True)
    x = np.arange(len(HORIZONS))
    w = 0.8 / max(len(models), 1)
    colors = {"paper": "#d62728", "table1": "#ff7f0e", "prior": "#9467bd", "calibrated": "#2ca02c"}
    for a, axis in zip(axes, ("pitch", "yaw")):
        for i, m in enumerate(models):
            vals = [(fits[m].get(f"fit_{h}") or {}).get(axis) for h in HORIZONS]
            vals = [np.nan if v is None else max(float(v), -20.0) for v in vals]
            a.bar(x + (i - (len(models) - 1) / 2) * w, vals, w, label=m, color=colors.get(m))
        a.set_xticks(x, [h.replace("_", " ") for h in HORIZONS], fontsize=8)
        a.set_title(f"{axis}: held-out fit per horizon", fontsize=9)
        a.axhline(90, color="0.5", ls=":", lw=1)
        a.set_ylim(-20, 100)
        a.grid(alpha=0.3, axis="y")
    axes[0].set_ylabel("fit [%] (100 = exact; clipped at -20)")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def response_figures(params, meta: dict, log_path) -> tuple[list[str], str]:
    """Measured vs model (calibrated parameters, defaults) on the calibration log's held-out part.

    The log is read, prepared and cut as ``aero2 calibrate --validate`` does
    (:func:`pipeline.calibration.validate.scoring_segment`: the file's sign convention, pitch offset,
    switch-on time and rate window; only the part after its training samples if the file was
    calibrated on it), except that a calibration log with no held-out part is drawn whole, and said
    so. Two data URIs (:func:`pipeline.report.calibration.trace_figures`) and which part of the log
    they show.

    Raises
    ------
    CalibrationError
        Less than 1.2 s of the log to draw (:func:`rig_section` then says so instead of drawing).
    """
    from aero2sim import identification as ident
    from aero2sim.params import HardwareParams

    from ..calibration.scoring import models_for
    from ..calibration.validate import scoring_segment
    from ..logs import read_run
    from .calibration import trace_figures

    name = Path(log_path).stem
    sc = scoring_segment(read_run(log_path), meta, name=name, whole_if_no_holdout=True)
    seg = sc.segment
    models = models_for(params, HardwareParams(), sc.pitch_offset, sc.onset, 2)
    scores = {k: ident.score(models[k], [seg], start_step=0.05) for k in ("prior", "calibrated")}
    if sc.held_out:
        part = f"its held-out part, {seg.t0:.1f} s on (the fit did not see it)"
    elif sc.trained_on:
        part = "the whole log (the file was calibrated on it and it has no held-out part: the fit saw it)"
    else:
        part = "the whole log (it was not one the file was calibrated on)"
    return trace_figures(name, seg, scores), part


def rig_section(path, log=None, *, dpi: int = 80) -> RigSection:
    """The rig file ``path`` as the report shows it; ``log``: its calibration log (default: the file it names).

    Raises
    ------
    InputError
        The file is not a rig file (:func:`pipeline.rigfile.read_rig_file`); ``log`` cannot be read.
    """
    from ..calibration.errors import CalibrationError
    from ..rigfile import read_reference, read_rig_file
    from .toolkit import figure_data_uri

    params, meta = read_rig_file(path)
    ref = read_reference(path)
    try:  # the calibration section is a user's file: a damaged entry is one line, not a traceback
        rows, same = _rows(params, meta)
        fits = _fits(meta)
        keys = ("name", "file", "duration_s", "train_s", "holdout_s", "signs", "pitch_offset", "notes")
        sources = [{k: s.get(k) for k in keys} for s in meta.get("source_logs") or []]
    except (AttributeError, TypeError, ValueError, KeyError) as e:
        raise InputError(f"--params {path}: its calibration section is not readable ({e})") from None
    sec = RigSection(Path(path).name, "written by aero2 calibrate" if meta else "a plain parameter file", rows, same)
    sec.fits, sec.sources = fits, sources
    if ref is not None:
        two = lambda v: " / ".join("–" if x is None else f"{x:.2f}" for x in v)  # noqa: E731
        sec.reference = {
            "spread": two(ref.spread),
            "allowance": two(ref.allowance),
            "rotor_inertia": two(ref.rotor_inertia),
        }
    if sec.fits:
        sec.figures.append(figure_data_uri(fit_figure(sec.fits), dpi=dpi))
    if log is None:
        named = [s.get("file") for s in sec.sources if s.get("file")]
        there = [p for p in named if Path(p).is_file()]
        if there:
            log = there[0]
        else:
            sec.log = "no calibration log given (--calibration-log LOG)" + (
                f"; the file names {named[0]}, which is not there" if named else ""
            )
    if log is not None:
        try:
            figs, part = response_figures(params, meta, log)
        except CalibrationError as e:  # too short to draw: the rest of the section still stands
            sec.log = f"{log}: not drawn ({e})"
            return sec
        sec.figures += figs
        sec.log = (
            f"{log}, {part}: free run from its first sample and 1 s-ahead predictions, calibrated and default constants"
        )
    return sec
