"""The linear 2-DOF body: constants -> continuous ``(A, B)``, and the zero-order-hold discretisation.

One structure for every linear model of ``aero2sim`` (paper eq. 1-3, with ``Jy``
where eq. 2 prints ``Jp``)::

    Jp pitch'' = -Ksp pitch - Dp pitch' + Dt (Kpp V0 + Kpy V1)
    Jy yaw''   =            - Dy yaw'   + Dt (Kyp V0 + Kyy V1)

so ``A[2,0] = -Ksp/Jp``, ``A[2,2] = -Dp/Jp``, ``A[3,3] = -Dy/Jy``,
``B[2] = Dt [Kpp, Kpy]/Jp``, ``B[3] = Dt [Kyp, Kyy]/Jy``. The paper's *published*
A, B (``params.PUBLISHED_A``/``PUBLISHED_B``) do not all follow from its Table 1
(``docs/model.md`` section 1); models built from constants use :func:`body_matrices`.
State ``[pitch, yaw, pitch_rate, yaw_rate]``, input ``[V0, V1]`` (``aero2sim``).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ._validation import check_option
from .params import PLANT_MODELS, PUBLISHED_A, PUBLISHED_B, TABLE1, HardwareParams, Table1

__all__ = ["LINEAR_MODELS", "ACCEL_INPUT", "body_matrices", "table1_matrices", "model_matrices", "scale_body", "zoh"]

#: plant models with a linear part (the hardware plant's is its small-angle linearisation)
LINEAR_MODELS = PLANT_MODELS

#: input matrix of pitch and yaw accelerations [rad/s^2] acting on the rate rows
ACCEL_INPUT = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])


def body_matrices(c) -> tuple[np.ndarray, np.ndarray]:
    """Continuous ``(A, B)`` from body constants (any object with the fields of ``params.Table1``).

    ``B`` is per volt of the paper's linear model; for the hardware plant it is per
    *thrust-equivalent* volt (``aero2sim.motor.thrust``).
    """
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0] = -c.Ksp / c.Jp
    A[2, 2] = -c.Dp / c.Jp
    A[3, 3] = -c.Dy / c.Jy
    B = np.zeros((4, 2))
    B[2] = [c.Kpp * c.Dt / c.Jp, c.Kpy * c.Dt / c.Jp]
    B[3] = [c.Kyp * c.Dt / c.Jy, c.Kyy * c.Dt / c.Jy]
    return A, B


def table1_matrices(t: Table1 = TABLE1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of the model derived from the paper's Table 1 (:func:`body_matrices`, ``C = I``)."""
    A, B = body_matrices(t)
    return A, B, np.eye(4)


def model_matrices(model: str = "paper", params=None) -> tuple[np.ndarray, np.ndarray]:
    """Continuous ``(A, B)`` of the linear part of a plant model.

    Parameters
    ----------
    model : {"paper", "table1", "hardware"}
        ``paper``: the published matrices of eq. 3; ``table1``: :func:`body_matrices`
        of Table 1; ``hardware``: :func:`body_matrices` of ``params`` (the hardware
        plant's small-angle linearisation, ``B`` per thrust-equivalent volt).
    params : HardwareParams, optional
        ``hardware`` only (default: ``HardwareParams()``).

    Returns
    -------
    A : ndarray (4, 4) [1/s, 1/s^2]
    B : ndarray (4, 2) [rad/s^2 per V]
    """
    check_option("model", model, LINEAR_MODELS)
    if model == "paper":
        return PUBLISHED_A.copy(), PUBLISHED_B.copy()
    return body_matrices(TABLE1 if model == "table1" else (params or HardwareParams()))


def scale_body(A0: np.ndarray, B0: np.ndarray, factors: dict) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` with the body constants scaled by relative ``factors`` (``{"Jp": 1.05, ...}``).

    For a model given by its matrices (the published ones): each entry changes as the
    constants of :func:`body_matrices` it is made of (``A[2,0] ~ Ksp/Jp``, ``B[3] ~ [Kyp, Kyy]/Jy``, ...).
    """
    A, B = A0.copy(), B0.copy()
    if not factors:
        return A, B
    f = factors
    A[2, 0] = A0[2, 0] * f["Ksp"] / f["Jp"]
    A[2, 2] = A0[2, 2] * f["Dp"] / f["Jp"]
    A[3, 3] = A0[3, 3] * f["Dy"] / f["Jy"]
    B[2] = B0[2] * np.array([f["Kpp"], f["Kpy"]]) / f["Jp"]
    B[3] = B0[3] * np.array([f["Kyp"], f["Kyy"]]) / f["Jy"]
    return A, B


def zoh(A, B, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation ``(Ad, Bd)`` by the block matrix exponential.

    ``Ad = e^{A dt}``, ``Bd = int_0^dt e^{A s} ds B`` (checked against
    ``control.c2d(..., "zoh")`` in the tests). ``B`` may hold several inputs side
    by side (voltages and :data:`ACCEL_INPUT`): their columns are discretised together.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * dt)
    return E[:n, :n], E[:n, n:]
