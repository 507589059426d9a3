"""Identification of the hardware plant's physical parameters from logged data.

Arrays in, result objects out (no files, no pandas): :mod:`pipeline.calibration`
turns logs into :class:`Segment` objects and back. Method (``docs/calibration.md``):

1. **Equation error** (:func:`equation_error`): linear least squares on the
   dynamics, sample by sample -- the motor equations ``V = Rm i + km W`` and
   ``Jr W' = km i - c W|W|`` where speed (and current) are logged, then the pitch
   and yaw accelerations (second derivative of the angle by a Savitzky-Golay
   filter) regressed on thrust ``~ W|W|``, rates, ``sat(rate)`` and ``sin(pitch)``.
   Fast, biased by noise; it gives the starting point.
2. **Simulation error** (:class:`Calibrator`): many windows of the log (``horizon``
   long, by default 1 s) are simulated at once with
   :class:`~aero2sim.plant.HardwarePlant` -- one plant run per (candidate
   parameter set, window) -- from the measured state at the window start with the
   logged voltages, and ``scipy.optimize.least_squares`` (trust-region
   reflective, bounds) minimises the normalised angle (and speed) errors. The
   Jacobian is computed by forward differences with every perturbed parameter
   set simulated in the same batch.
3. **Uncertainty**: standard errors from the Jacobian with a cluster-robust
   (sandwich) covariance, windows grouped in blocks, so serially correlated
   residuals do not shrink them; optionally a block bootstrap.
4. **Identifiability**: parameters the data cannot excite (yaw never moved,
   motor 1 never driven, no speed sensor for ``km``/``Rm`` ...) are not fitted and
   keep the prior, with the reason; fitted ones whose relative standard error
   exceeds ``max_rel_se`` are reverted to the prior and the rest refitted.

Conventions: angles in the plant frame (``pitch`` positive nose-up for positive
``voltage0``), radians, volts, rad/s; arrays time-major ``(T, 2)`` with columns
(pitch, yaw) or (motor0, motor1). Measurement model per log: ``q_plant = q + offset``
with a fitted pitch offset (encoder zero versus the pitch at which the centre of
mass hangs below the pivot; the plant has no centre-of-mass angle parameter).

Modules: :mod:`.specs` (how each parameter is searched), :mod:`.segments` (the
data and rates), :mod:`.excitation`, :mod:`.motor_speed`, :mod:`.window_sim`
(batched window simulation), :mod:`.equation_error`, :mod:`.simulation_error`,
:mod:`.dahl_start`, :mod:`.long_window`, :mod:`.uncertainty`, :mod:`.calibrator`,
:mod:`.result`, :mod:`.prediction` (models and scores), :mod:`.open_loop`.
"""

from .calibrator import Calibrator, StageFit
from .equation_error import EquationErrorResult, equation_error
from .excitation import excitation
from .motor_speed import estimate_speed
from .open_loop import measured_natural_frequency, natural_frequency, steady_pitch
from .prediction import (
    HORIZONS,
    HardwareModel,
    LinearModel,
    Score,
    fit_percent,
    kstep_predictions,
    model_by_name,
    score,
)
from .result import CalibrationResult
from .segments import PITCH_COUNT, RATE_WINDOWS, Segment, causal_rates, derivatives_sg, guess_onset, select_rate_window
from .simulation_error import SimulationErrorProblem
from .specs import FITTABLE, PARAM_SPECS, ParamSpec
from .window_sim import WindowPrediction, simulate_windows, window_dahl_states

__all__ = [
    "FITTABLE",
    "ParamSpec",
    "PARAM_SPECS",
    "PITCH_COUNT",
    "Segment",
    "RATE_WINDOWS",
    "derivatives_sg",
    "causal_rates",
    "select_rate_window",
    "guess_onset",
    "excitation",
    "estimate_speed",
    "WindowPrediction",
    "simulate_windows",
    "window_dahl_states",
    "EquationErrorResult",
    "equation_error",
    "SimulationErrorProblem",
    "Calibrator",
    "StageFit",
    "CalibrationResult",
    "fit_percent",
    "HardwareModel",
    "LinearModel",
    "model_by_name",
    "HORIZONS",
    "kstep_predictions",
    "score",
    "Score",
    "steady_pitch",
    "natural_frequency",
    "measured_natural_frequency",
]
