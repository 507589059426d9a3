"""aero2sim: physics, control, faults and estimation for the Quanser Aero 2 (2-DOF).

Array convention (used by every function here): runs x time x signals, SI units,
radians, seconds. State ``[pitch, yaw, pitch_rate, yaw_rate]``; input
``[voltage0, voltage1]`` (motor0 = front/main rotor = pitch, motor1 = back/tail
rotor = yaw). See ``docs/model.md``.
"""

from .errors import Aero2SimError, ParameterError
from .linear import table1_matrices
from .params import CONTROL_RATE, TABLE1, HardwareParams, paper_matrices

__version__ = "0.1.0"
__all__ = [
    "Aero2SimError",
    "ParameterError",
    "CONTROL_RATE",
    "TABLE1",
    "HardwareParams",
    "paper_matrices",
    "table1_matrices",
]
