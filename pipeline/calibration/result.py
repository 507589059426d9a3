"""What a rig calibration knows after its fit: :class:`Calibration`."""

from __future__ import annotations

from dataclasses import dataclass, field

from aero2sim import identification as ident
from aero2sim.params import HardwareParams

__all__ = ["Calibration"]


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
        The options of the fit (written to the parameter file).
    test_segments : dict name -> Segment
        The held-out part of each log.
    reference : aero2sim.estimation.HealthyReference or None
        The diagnosis' healthy reference measured on the held-out parts (the rig file's
        ``diagnosis`` section; :func:`pipeline.calibration.reference.calibration_reference`).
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
    reference: object = None

    @property
    def params(self) -> HardwareParams:
        """The calibrated parameters."""
        return self.result.params
