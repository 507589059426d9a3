"""aero2sim: physics, control, faults, estimation and identification for the Quanser Aero 2 (2-DOF).

Array convention (used by every function here): runs x time x signals, SI units,
radians, seconds. State ``[pitch, yaw, pitch_rate, yaw_rate]``; input
``[voltage0, voltage1]`` (motor0 = front/main rotor = pitch, motor1 = back/tail
rotor = yaw). See ``docs/model.md`` and ``docs/api.md``.

Everything a user needs is importable from here (loaded on first use)::

    from aero2sim import Scenario, simulate, AugmentedKalmanFilter, diagnose
"""

from .errors import Aero2SimError, ParameterError
from .lazy import attach

__version__ = "0.1.0"

#: public name -> module it lives in
_PUBLIC = {
    # parameters and the model core
    "CONTROL_RATE": "params",
    "TABLE1": "params",
    "Table1": "params",
    "HardwareParams": "params",
    "paper_matrices": "params",
    "PUBLISHED_A": "params",
    "PUBLISHED_B": "params",
    "LQR_Q": "params",
    "LQR_R": "params",
    "G": "params",
    "DCMotor": "motor",
    "thrust": "motor",
    "steady_speed": "motor",
    "body_matrices": "linear",
    "table1_matrices": "linear",
    "model_matrices": "linear",
    "zoh": "linear",
    "stick_slip": "friction",
    "coulomb": "friction",
    # plants, sensors, control
    "PaperPlant": "plant",
    "HardwarePlant": "plant",
    "LQRController": "control",
    "PDController": "control",
    "make_controller": "control",
    "lqr_gain": "control",
    "CONTROLLER_KINDS": "control",
    # faults, labels, scenarios, simulation
    "FaultLabels": "labels",
    "SensorFault": "faults",
    "BladeBreakEffects": "faults",
    "blade_break_effects": "faults",
    "broken_blade_indices": "faults",
    "loe_profile": "faults",
    "Scenario": "scenarios",
    "paper_scenarios": "scenarios",
    "random_scenarios": "scenarios",
    "PAPER_CONDITIONS": "scenarios",
    "simulate": "simulation",
    "SimulationResult": "result",
    "MODELS": "simulation",
    # estimation, detection, accommodation
    "AugmentedKalmanFilter": "estimation",
    "ActuatorModel": "estimation",
    "EstimatorResult": "estimation",
    "FaultDetector": "estimation",
    "Detection": "estimation",
    "Diagnosis": "estimation",
    "diagnose": "estimation",
    "accommodate": "estimation",
    # identification
    "Calibrator": "identification",
    "CalibrationResult": "identification",
    "Segment": "identification",
    "HardwareModel": "identification",
    "score": "identification",
    "Score": "identification",
    "measured_natural_frequency": "identification",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = ["Aero2SimError", "ParameterError", *_PUBLIC]
