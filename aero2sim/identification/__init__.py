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

from aero2sim.lazy import attach

#: public name -> module it lives in (imported on first use)
_PUBLIC = {
    "FITTABLE": "specs",
    "ParamSpec": "specs",
    "PARAM_SPECS": "specs",
    "PITCH_COUNT": "segments",
    "Segment": "segments",
    "RATE_WINDOWS": "segments",
    "derivatives_sg": "segments",
    "causal_rates": "segments",
    "select_rate_window": "segments",
    "guess_onset": "segments",
    "excitation": "excitation",
    "estimate_speed": "motor_speed",
    "WindowPrediction": "window_sim",
    "simulate_windows": "window_sim",
    "window_dahl_states": "window_sim",
    "EquationErrorResult": "equation_error",
    "equation_error": "equation_error",
    "SimulationErrorProblem": "simulation_error",
    "Calibrator": "calibrator",
    "StageFit": "calibrator",
    "CalibrationResult": "result",
    "fit_percent": "prediction",
    "HardwareModel": "prediction",
    "LinearModel": "prediction",
    "model_by_name": "prediction",
    "HORIZONS": "prediction",
    "kstep_predictions": "prediction",
    "score": "prediction",
    "Score": "prediction",
    "steady_pitch": "open_loop",
    "natural_frequency": "open_loop",
    "measured_natural_frequency": "open_loop",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
