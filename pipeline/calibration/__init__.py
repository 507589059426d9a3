"""Calibrate the hardware plant from logged :class:`~pipeline.run.Run` objects.

The data side of ``aero2 calibrate`` (the model side is :mod:`aero2sim.identification`):

* :mod:`.prepare` -- :func:`prepare_run`: a Run in the plant's conventions
  (:class:`PreparedLog`);
* :mod:`.rig` -- :class:`RigCalibrator`: fit on the training part of every log,
  score every model (:mod:`.scoring`) on the held-out parts; its result is a
  :class:`Calibration` (:mod:`.result`);
* :mod:`.validate` -- :func:`scoring_segment` (what a parameter file is scored on),
  :func:`validate_params` (score a parameter file on another log) and :func:`open_loop_check`;
* :mod:`.document` -- the YAML parameter file (``params:`` every
  :class:`~aero2sim.params.HardwareParams` field, flat, so ``aero2 simulate --params``
  loads it; ``calibration:`` the metadata).

The HTML report is :func:`pipeline.report.render_calibration_report`. Signals are
the Run's canonical columns (SI units, radians); see ``docs/log-format.md`` and
``docs/calibration.md``.
"""

from aero2sim.lazy import attach

#: public name -> module it lives in (imported on first use)
_PUBLIC = {
    "CalibrationError": "errors",
    "PreparedLog": "prepare",
    "prepare_run": "prepare",
    "log_name": "prepare",
    "detect_signs": "prepare",
    "stop_plateau": "prepare",
    "Calibration": "result",
    "RigCalibrator": "rig",
    "MODELS": "scoring",
    "open_loop_check": "validate",
    "scoring_segment": "validate",
    "ScoringSegment": "validate",
    "validate_params": "validate",
    "FORMAT": "document",
    "calibration_document": "document",
    "write_calibration": "document",
    "read_calibration": "document",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
