"""Calibrate the hardware plant from logged :class:`~pipeline.run.Run` objects.

The data side of ``aero2 calibrate`` (the model side is :mod:`aero2sim.identification`):

* :mod:`.prepare` -- :func:`prepare_run`: a Run in the plant's conventions
  (:class:`PreparedLog`);
* :mod:`.rig` -- :class:`RigCalibrator`: fit on the training part of every log,
  score every model (:mod:`.scoring`) on the held-out parts; its result is a
  :class:`Calibration` (:mod:`.result`);
* :mod:`.validate` -- :func:`validate_params` (score a parameter file on another
  log) and :func:`open_loop_check`;
* :mod:`.document` -- the YAML parameter file (``params:`` every
  :class:`~aero2sim.params.HardwareParams` field, flat, so ``aero2 simulate --params``
  loads it; ``calibration:`` the metadata).

The HTML report is :func:`pipeline.report.render_calibration_report`. Signals are
the Run's canonical columns (SI units, radians); see ``docs/log-format.md`` and
``docs/calibration.md``.
"""

from .document import FORMAT, calibration_document, read_calibration, write_calibration
from .errors import CalibrationError
from .prepare import PreparedLog, detect_signs, prepare_run, stop_plateau
from .result import Calibration
from .rig import RigCalibrator
from .scoring import MODELS
from .validate import open_loop_check, validate_params

__all__ = [
    "CalibrationError",
    "PreparedLog",
    "prepare_run",
    "detect_signs",
    "stop_plateau",
    "Calibration",
    "RigCalibrator",
    "MODELS",
    "open_loop_check",
    "validate_params",
    "FORMAT",
    "calibration_document",
    "write_calibration",
    "read_calibration",
]
