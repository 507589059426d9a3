"""The calibration report: one self-contained HTML page (``templates/calibration.html.j2``).

Fit figures per model on the held-out data, the open-loop check, the parameters
(prior, calibrated, standard error, or why the prior was kept), each log's notes,
fit table and traces (inline PNG figures); or the fits of a validation. Rendered
with the shared toolkit (:mod:`pipeline.report.toolkit`); strings from the logs
are escaped.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .toolkit import figure_data_uri, render

if TYPE_CHECKING:
    from aero2sim.identification import Segment

    from ..calibration import Calibration

__all__ = ["LABELS", "COLORS", "render_calibration_report", "trace_figures"]

#: How each model of :data:`pipeline.calibration.MODELS` is named and drawn.
LABELS = {
    "paper": "paper (published A, B)",
    "table1": "Table 1 (A, B from Table 1)",
    "prior": "hardware plant, prior constants",
    "calibrated": "hardware plant, calibrated",
}
COLORS = {"paper": "#d62728", "table1": "#ff7f0e", "prior": "#9467bd", "calibrated": "#2ca02c"}


def render_calibration_report(cal: Calibration | None = None, *, validation: dict | None = None) -> str:
    """Self-contained HTML (inline PNG figures): fits per model, parameters, traces.

    ``cal``: a calibration (:attr:`pipeline.calibration.RigCalibrator.calibration_`);
    ``validation``: the result of :func:`pipeline.calibration.validate_params`. Either or both.
    """
    logs = []
    if cal is not None:
        for lg in cal.logs:
            test = cal.test_segments.get(lg.name)
            scores = cal.scores_per_log[lg.name] if test is not None else None
            logs.append(
                {
                    "name": lg.name,
                    "notes": lg.notes,
                    "scores": scores,
                    "figures": trace_figures(lg.name, test, scores) if test is not None else [],
                }
            )
    return render(
        "calibration.html.j2",
        cal=cal,
        logs=logs,
        labels=LABELS,
        params=_param_rows(cal) if cal is not None else [],
        open_loop=_open_loop_rows(cal.open_loop) if cal is not None else None,
        validation=validation,
        validation_rows=_validation_rows(validation) if validation else [],
    )


def _param_rows(cal: Calibration) -> list[dict]:
    """Rows of the parameter table: fitted, kept at the prior (with the reason), pitch offsets."""
    res = cal.result
    rows = []
    for n, v in res.fitted.items():
        rows.append(
            {
                "name": n,
                "prior": f"{v['prior']:.4g}",
                "value": f"{v['value']:.4g}",
                "stderr": f"{v['stderr']:.2g} ({100 * v.get('rel_stderr'):.1f} %)",
                "note": v.get("method", "fitted"),
            }
        )
    for n, why in res.kept_prior.items():
        val = f"{getattr(res.params, n):.4g}"
        rows.append({"name": n, "prior": val, "value": val, "stderr": "–", "note": f"kept the prior: {why}"})
    for g, o in res.offsets.items():
        se = o.get("stderr")
        rows.append(
            {
                "name": f"pitch offset [{g}]",
                "prior": "0",
                "value": f"{o['value']:.4f}",
                "stderr": "–" if se is None else f"{se:.2g}",
                "note": "sensor / centre-of-mass offset",
            }
        )
    return rows


def _open_loop_rows(ol: dict) -> list[dict] | None:
    """Rows of the open-loop table (steady pitch, natural frequency per log); None without open-loop logs."""
    if not ol:
        return None
    rows = []
    for name, d in ol.items():
        if not d:
            continue
        m, mo, fr = d["measured"], d["model"], d.get("model_free_run", {})
        e = d["error"]
        for q, lab, ek in (
            ("steady_pitch", "steady pitch [rad]", "steady_pitch_free_run"),
            ("omega_d", "natural frequency ω_d [rad/s]", "omega_d"),
        ):
            err = e.get(ek)
            rows.append(
                {
                    "log": name,
                    "quantity": lab,
                    "measured": m.get(q),
                    "model": mo.get(q),
                    "free_run": fr.get(q),
                    "error": "–" if err is None else f"{100 * err:+.1f} %",
                }
            )
    return rows


def _validation_rows(validation: dict) -> list[dict]:
    """Rows (horizon, model, pitch, yaw) of a validation's fits: the calibrated model, then the others."""
    rows = []
    for k in [k for k in validation if k.startswith("fit_")]:
        for m, d in [("calibrated", validation)] + list(validation.get("models", {}).items()):
            v = d.get(k, {})
            rows.append({"horizon": k[4:], "model": m, "pitch": v.get("pitch"), "yaw": v.get("yaw")})
    return rows


def trace_figures(name: str, seg: Segment, scores: dict) -> list[str]:
    """Free run and 1 s-ahead predictions of every model in ``scores`` over the held-out segment ``seg``,
    against the measured angles of each axis that moved: two PNG data URIs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = []
    t = seg.t
    axes = [j for j in range(2) if np.ptp(seg.q[:, j]) > 0.02]
    for kind in ("free_run", "1s"):
        fig, axs = plt.subplots(len(axes) or 1, 1, figsize=(9, 2.6 * max(len(axes), 1)), squeeze=False)
        for r, j in enumerate(axes or [0]):
            ax = axs[r, 0]
            ax.plot(t, seg.q[:, j], color="k", lw=1.2, label="measured")
            for k, sc in scores.items():
                if kind == "free_run":
                    if not sc.free_run:
                        continue
                    y = sc.free_run[0][:, j]
                    ax.plot(t[: y.size], y, color=COLORS[k], lw=0.9, label=LABELS[k])
                else:
                    y, tt = _one_second_trace(sc, seg, j)
                    if y is not None:
                        ax.plot(tt, y, color=COLORS[k], lw=0.9, label=LABELS[k])
            ax.set_ylabel(("pitch", "yaw")[j] + " [rad]")
            lo, hi = np.min(seg.q[:, j]), np.max(seg.q[:, j])
            pad = 0.5 * (hi - lo) + 0.02
            ax.set_ylim(lo - pad, hi + pad)
            ax.grid(alpha=0.3)
        axs[-1, 0].set_xlabel("time [s]")
        what = (
            "free run from the first held-out sample"
            if kind == "free_run"
            else "1 s-ahead predictions (each point predicted from the measured state 1 s earlier)"
        )
        axs[0, 0].set_title(f"{name}: {what}", fontsize=9)
        axs[0, 0].legend(fontsize=7, loc="best")
        figs.append(figure_data_uri(fig))
    return figs


def _one_second_trace(sc, seg, j):
    tr = sc.traces.get("1s")
    if not tr:
        return None, None
    idx, yhat = tr[0]
    return yhat[:, j], seg.t0 + idx * seg.dt
