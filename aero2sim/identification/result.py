"""The outcome of a calibration: :class:`CalibrationResult`."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..params import HardwareParams

__all__ = ["CalibrationResult"]


@dataclass
class CalibrationResult:
    """Outcome of :meth:`Calibrator.fit <aero2sim.identification.Calibrator.fit>`.

    Attributes
    ----------
    params : HardwareParams
        Calibrated parameters (fitted ones changed, all others the prior's).
    prior : HardwareParams
        The prior the fit started from.
    fitted : dict
        Name -> ``{"value", "stderr", "prior", "rel_stderr"}`` (units of the parameter; the
        relative error a fraction), plus ``"method"`` where the long-window stage gave the
        value and ``"bootstrap_stderr"`` where a bootstrap ran.
    kept_prior : dict
        Name -> why it keeps the prior (not requested, not excited, undetermined).
    offsets : dict
        Log -> ``{"value", "stderr"}``: pitch offset of each log [rad] (``q_plant = q + offset``;
        ``stderr`` None where no offset was fitted).
    onsets : dict
        Log -> fitted switch-on time [s, log time] of logs whose voltage was constant from the first sample.
    stage1 : dict
        Equation-error estimates (the starting point), by group (``"motor"``, ``"pitch"``, ``"yaw"``).
    cost : float
        Half the sum of the squared (normalised) residuals of the short-window fit at its solution
        (NaN if nothing was fitted).
    n_windows : int
        Windows over all simulation-error stages.
    nfev : int
        Function evaluations over all simulation-error stages.
    elapsed : float
        Wall time of the fit [s].
    bootstrap : dict or None
        ``{"replicates": n}`` where a block bootstrap ran.
    notes : list of str
        What the fit decided and why (start points, reverted offsets, stages run or skipped).
    stages : list of dict
        The simulation-error stages run: horizon, sample period, windows, evaluations, fitted names
        (and, for the long-window stage, the training fit at its horizon before and after).
    """

    params: HardwareParams
    prior: HardwareParams
    fitted: dict
    kept_prior: dict
    offsets: dict
    onsets: dict = field(default_factory=dict)
    stage1: dict = field(default_factory=dict)
    cost: float = float("nan")
    n_windows: int = 0
    nfev: int = 0
    elapsed: float = 0.0
    bootstrap: dict | None = None
    notes: list = field(default_factory=list)
    stages: list = field(default_factory=list)

    @property
    def stderr(self) -> dict[str, float]:
        """Standard error of each fitted parameter (in its unit)."""
        return {k: v["stderr"] for k, v in self.fitted.items()}

    def offset(self, log_name: str) -> float:
        """Pitch offset [rad] of log ``log_name`` (0 if none was fitted)."""
        return float(self.offsets.get(log_name, {}).get("value", 0.0))
