"""The calibration's parameter file (YAML): :func:`calibration_document`, :func:`write_calibration`.

``params:`` holds every :class:`~aero2sim.params.HardwareParams` field, flat, so
``aero2 simulate --params`` loads it; ``calibration:`` the metadata (source logs,
fitted values and standard errors, what kept the prior and why, held-out fits).
Files are written by :func:`pipeline.rigfile.write_rig_file` and read by
:func:`pipeline.rigfile.read_rig_file`.
"""

from __future__ import annotations

from pathlib import Path

from .._io import json_safe
from ..rigfile import read_rig_file, write_rig_file
from .result import Calibration
from .scoring import fit_keys

__all__ = ["FORMAT", "calibration_document", "write_calibration", "read_calibration"]

#: ``format:`` of the file.
FORMAT = "aero2-calibration/1"


def calibration_document(cal: Calibration) -> dict:
    """The YAML document: ``params`` (every HardwareParams field, flat) and ``calibration`` (metadata)."""
    res = cal.result
    srcs = []
    for lg in cal.logs:
        k, n = cal.splits[lg.name]
        dt = lg.segment.dt
        off = res.offsets.get(lg.name, {})
        srcs.append(
            {
                "name": lg.name,
                **{k2: v for k2, v in lg.source.items() if k2 != "reader_warnings"},
                "signs": list(lg.signs),
                "pitch_offset": off.get("value", 0.0),
                "pitch_offset_stderr": off.get("stderr"),
                "onset": res.onsets.get(lg.name),
                "stop": lg.stop,
                "train_samples": int(k),
                "train_s": [round(lg.segment.t0, 6), round(lg.segment.t0 + k * dt, 6)],
                "holdout_s": [round(lg.segment.t0 + k * dt, 6), round(lg.segment.t0 + n * dt, 6)] if k < n else None,
                "notes": list(lg.notes),
                "reader_warnings": lg.source.get("reader_warnings", []),
            }
        )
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
            "sensor": {
                "pitch_offset_meaning": "pitch_plant = sign * pitch_logged + pitch_offset (the plant "
                "has no centre-of-mass angle; the offset stands for it)"
            },
            "fit_held_out": {k: fit_keys(s) for k, s in cal.scores.items()},
            "fit_held_out_per_log": {n: {k: fit_keys(s) for k, s in d.items()} for n, d in cal.scores_per_log.items()},
            "open_loop": cal.open_loop,
            "stage1": res.stage1,
            "settings": cal.settings,
            "diagnostics": {
                "cost": res.cost,
                "windows": res.n_windows,
                "nfev": res.nfev,
                "elapsed_s": round(res.elapsed, 3),
                "stages": res.stages,
                "notes": res.notes,
            },
        },
    }
    return json_safe(doc)


def write_calibration(cal: Calibration, path) -> Path:
    """Write the YAML parameter file atomically (:func:`pipeline.rigfile.write_rig_file`)."""
    doc = calibration_document(cal)
    ref = getattr(cal, "reference", None)
    return write_rig_file(
        cal.result.params,
        path,
        calibration=doc["calibration"],
        fmt=doc["format"],
        diagnosis=None if ref is None else ref.to_dict(),
    )


#: Parameters and the ``calibration:`` metadata of a parameter file (:func:`pipeline.rigfile.read_rig_file`).
read_calibration = read_rig_file
