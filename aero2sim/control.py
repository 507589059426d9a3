"""LQR control of the Aero 2 (paper section II-C), with feedforward and integral variants.

All controllers are designed on a continuous model (default: the paper's published
A, B) with python-control and run at the control rate with a zero-order hold on
their output, acting on *measured* states. Batched: every call handles many runs.

Controller kinds (``docs/model.md``, *Control*):

``"lqr"``
    ``U = K (r - x)`` exactly as in the paper (``r = [pitch_ref, yaw_ref, 0, 0]``).
    On the published model this leaves a 10.8 % pitch steady-state error, since
    the pitch axis has a spring (``A[2, 0] != 0``).
``"lqr_ff"``
    ``U = U_ss(r) + K (x_ss(r) - x)`` where ``(x_ss, U_ss)`` is the model's
    equilibrium at the reference: zero steady-state error on the design model
    only.
``"pd"``
    Quanser's 2-DOF PD lab controller: ``V = Kp (r - angle) - Kd d/dt(angle)`` per axis
    (pitch -> motor 0, yaw -> motor 1), the derivative of the measured encoder angle by
    a first-order filtered differentiator ``wc s/(s + wc)`` (bilinear), saturated at
    24 V; no integral action, so a friction-held axis keeps a steady error. Gains
    identified from Quanser's own healthy log (:class:`PDController`).
``"lqi"`` (default)
    ``lqr_ff`` plus integral action on the angle errors, the integral gains
    from an LQR on the plant augmented with the error integrals (``Q`` extended
    by :data:`LQI_WEIGHTS`), with conditional-integration anti-windup: the
    integrators hold whenever the output saturates in the direction the error
    would push it. Zero steady-state error on the real (mismatched, nonlinear)
    plant, like the real rig's Table 2.
"""

from __future__ import annotations

import numpy as np

from ._validation import check_option
from .errors import ParameterError
from .params import CONTROL_RATE, LQR_Q, LQR_R, PUBLISHED_A, PUBLISHED_B

__all__ = [
    "CONTROLLER_KINDS",
    "LQI_WEIGHTS",
    "QUANSER_PD",
    "lqr_gain",
    "equilibrium",
    "LQRController",
    "PDController",
    "make_controller",
]

CONTROLLER_KINDS = ("lqr", "lqr_ff", "lqi", "pd", "off")
#: weights on the integrals of the pitch and yaw angle errors in the LQI design
LQI_WEIGHTS = (100.0, 300.0)


def lqr_gain(A=PUBLISHED_A, B=PUBLISHED_B, Q=LQR_Q, R=LQR_R) -> np.ndarray:
    """Continuous LQR gain ``K = R^-1 B^T X`` (m x n), ``X`` the stabilising solution of the continuous ARE.

    Exactly what python-control's ``lqr(A, B, Q, R)`` computes without slycot (``scipy.linalg.
    solve_continuous_are``, then ``numpy.linalg.solve``; ``tests/test_control.py`` checks the two agree
    bit for bit), without importing python-control, which takes 1-3 s (it loads matplotlib and
    scipy.signal) and so dominated the start of every simulation.
    """
    A, B, Q, R = (np.array(m, ndmin=2, dtype=float) for m in (A, B, Q, R))
    key = tuple((m.shape, m.tobytes()) for m in (A, B, Q, R))
    K = _GAINS.get(key)
    if K is None:  # designed once per process and weights (the ARE solve is ~2 ms, ~40 ms on a busy machine)
        from scipy.linalg import solve_continuous_are

        X = solve_continuous_are(A, B, Q, R)
        K = _GAINS[key] = np.linalg.solve(R, B.T @ X)
    return K.copy()


#: gains designed so far in this process, by the bytes of (A, B, Q, R)
_GAINS: dict[tuple, np.ndarray] = {}


def equilibrium(A=PUBLISHED_A, B=PUBLISHED_B) -> np.ndarray:
    """Matrix ``M`` (2 x 2) with ``U_ss = M @ [pitch_ref, yaw_ref]``.

    Solves ``0 = A x_ss + B U_ss`` for ``x_ss = [r_p, r_y, 0, 0]``: only the rate
    rows constrain ``U``, ``B[2:] U = -A[2:, :2] r``.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    try:
        return -np.linalg.solve(B[2:], A[2:, :2])
    except np.linalg.LinAlgError:
        raise ParameterError("B[2:, :] is singular: no equilibrium input for a reference") from None


class LQRController:
    """Batched discrete LQR / LQR+feedforward / LQI controller with saturation.

    Parameters
    ----------
    kind : {"lqr", "lqr_ff", "lqi", "off"}
        See the module docstring. ``"off"`` outputs zero volts (open loop).
    A, B : array_like
        Design model (default: the paper's published matrices).
    Q, R : array_like
        LQR weights (default: the paper's).
    dt : float
        Control period [s] (default 1/500).
    v_max : float or None
        Output saturation [V] (default 24, the amplifier's maximum); None = none.
    lqi_weights : (float, float)
        Extra ``Q`` entries for the pitch and yaw error integrals (``lqi`` only).

    Attributes
    ----------
    K_ : ndarray (2, 4)
        State-feedback gain (the paper's ``K`` for ``lqr``/``lqr_ff``; the
        proportional part of the LQI gain for ``lqi``).
    Ki_ : ndarray (2, 2)
        Integral gain (zeros unless ``lqi``).
    M_ : ndarray (2, 2)
        Feedforward ``U_ss = M_ r`` (zeros for ``lqr``).
    """

    def __init__(
        self,
        kind="lqi",
        A=PUBLISHED_A,
        B=PUBLISHED_B,
        Q=LQR_Q,
        R=LQR_R,
        dt=1.0 / CONTROL_RATE,
        v_max: float | None = 24.0,
        lqi_weights=LQI_WEIGHTS,
    ):
        self.kind = check_option("controller", kind, CONTROLLER_KINDS)
        self.dt = float(dt)
        self.v_max = None if v_max is None else float(v_max)
        A = np.asarray(A, float)
        B = np.asarray(B, float)
        self.Ki_ = np.zeros((2, 2))
        self.M_ = np.zeros((2, 2))
        if kind == "lqi":
            Aa = np.zeros((6, 6))
            Aa[:4, :4] = A
            Aa[4, 0] = Aa[5, 1] = 1.0  # d/dt xi = angle - ref
            Ba = np.vstack([B, np.zeros((2, 2))])
            Qa = np.zeros((6, 6))
            Qa[:4, :4] = Q
            Qa[4, 4], Qa[5, 5] = lqi_weights
            Ka = lqr_gain(Aa, Ba, Qa, R)
            self.K_, self.Ki_ = Ka[:, :4], Ka[:, 4:]
        elif kind == "off":
            self.K_ = np.zeros((2, 4))
        else:
            self.K_ = lqr_gain(A, B, Q, R)
        if kind in ("lqr_ff", "lqi"):
            self.M_ = equilibrium(A, B)
        self._xi = np.zeros((1, 2))
        # columns of [K_p | K_d | M | Ki] as rows: _G[j] is the gain on input j, shape (8, 2)
        self._G = np.concatenate([self.K_[:, :2], self.K_[:, 2:], self.M_, self.Ki_], 1).T.copy()

    @property
    def input_gains(self) -> np.ndarray:
        """Gains (8, 2) on ``[r - angles, -rates, r, -xi]``: ``u_j = sum_i z_i G[i, j]`` (read-only view)."""
        g = self._G.view()
        g.flags.writeable = False
        return g

    def reset(self, n_runs: int) -> None:
        """Clear the integrators for ``n_runs`` runs."""
        self._xi = np.zeros((n_runs, 2))

    def step(self, r: np.ndarray, y: np.ndarray) -> np.ndarray:
        """One control period.

        Parameters
        ----------
        r : ndarray (runs, 2)
            Pitch and yaw references [rad].
        y : ndarray (runs, 4)
            Measured ``[pitch, yaw, pitch_rate, yaw_rate]``.

        Returns
        -------
        u : ndarray (runs, 2)
            Commanded voltages [V], saturated to ``+-v_max``.
        """
        if self.kind == "off":
            return np.zeros((y.shape[0], 2))
        e = r - y[:, :2]
        # u = K (x_ss - x) + M r - Ki xi, written as broadcast products (not BLAS), so a
        # run's arithmetic does not depend on the batch size
        z = np.concatenate([e, -y[:, 2:], r, -self._xi], 1)
        u = np.einsum("ri,ij->rj", z, self._G)
        if self.v_max is None:
            us = u
        else:
            us = np.minimum(np.maximum(u, -self.v_max), self.v_max)
        if self.kind == "lqi":
            dxi = -e * self.dt  # xi' = angle - ref
            if self.v_max is None:
                self._xi += dxi
            else:
                # conditional integration: hold both integrators of a run whose output is
                # saturated and would be pushed further into saturation by the update
                du = np.einsum("ri,ij->rj", dxi, self._G[6:])  # change of u = -Ki dxi, negated
                pushing = (us != u) & ((du * u) < 0)
                self._xi += np.where(pushing[:, :1] | pushing[:, 1:], 0.0, dxi)
        return us


#: Quanser's 2-DOF PD lab controller (``5_research/aero2/simulink/2dof_heli_PD``), identified from its
#: healthy log ``DataPDControlRef.mat`` by least squares on the unsaturated samples (``docs/model.md``
#: section 4): ``Kp`` [V/rad], ``Kd`` [V s/rad] and the derivative filter ``wc`` [rad/s] per axis
#: (pitch, yaw); residual RMS 2.0 V (pitch, the encoder-count spikes) and 0.72 V (yaw).
QUANSER_PD = {"kp": (112.1, 35.8), "kd": (96.5, 38.1), "wc": (36.6, 41.5)}


class PDController:
    """Batched decoupled PD on the measured angles, saturated (Quanser's 2-DOF PD lab controller).

    ``V_i = kp_i (r_i - angle_i) - kd_i D_i(angle_i)``, pitch -> motor 0, yaw -> motor 1, with
    ``D`` the bilinear discretisation of ``wc s/(s + wc)`` acting on the encoder angle (the
    logged rates are not used: the lab controller differentiates the encoder itself).

    Parameters
    ----------
    kp, kd, wc : (float, float)
        Proportional [V/rad] and derivative [V s/rad] gains and derivative-filter corner
        [rad/s] of (pitch, yaw); default :data:`QUANSER_PD`.
    dt : float
        Control period [s].
    v_max : float or None
        Output saturation [V]; None = none.
    """

    kind = "pd"

    def __init__(
        self,
        kp=QUANSER_PD["kp"],
        kd=QUANSER_PD["kd"],
        wc=QUANSER_PD["wc"],
        dt: float = 1.0 / CONTROL_RATE,
        v_max: float | None = 24.0,
    ):
        self.kp, self.kd, self.wc = (np.asarray(v, float).reshape(2) for v in (kp, kd, wc))
        if np.any(self.wc <= 0) or np.any(self.kp < 0) or np.any(self.kd < 0):
            raise ParameterError("PD gains must be >= 0 and the filter corners > 0")
        self.dt = float(dt)
        self.v_max = None if v_max is None else float(v_max)
        # bilinear: d_k = b (x_k - x_{k-1}) - a d_{k-1}, b = 2 wc/(2 + wc dt), a = (wc dt - 2)/(wc dt + 2)
        self._b = 2.0 * self.wc / (2.0 + self.wc * self.dt)
        self._a = (self.wc * self.dt - 2.0) / (self.wc * self.dt + 2.0)
        self._prev = None
        self._d = np.zeros((1, 2))

    @property
    def derivative_filter(self) -> tuple[np.ndarray, np.ndarray]:
        """``(b, a)`` (2,) of the filtered differentiator ``d_k = b (x_k - x_{k-1}) - a d_{k-1}``."""
        return self._b.copy(), self._a.copy()

    def reset(self, n_runs: int) -> None:
        """Clear the derivative filters for ``n_runs`` runs."""
        self._prev = None
        self._d = np.zeros((n_runs, 2))

    def step(self, r: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Commanded voltages (runs, 2) [V] from references ``r`` (runs, 2) and measurements ``y`` (runs, 4)."""
        x = y[:, :2]
        prev = x if self._prev is None else self._prev
        self._d = self._b * (x - prev) - self._a * self._d
        self._prev = x.copy()
        u = self.kp * (r - x) - self.kd * self._d
        return u if self.v_max is None else np.minimum(np.maximum(u, -self.v_max), self.v_max)


def make_controller(kind: str = "lqi", dt: float = 1.0 / CONTROL_RATE, v_max: float | None = 24.0):
    """The controller named ``kind`` (:data:`CONTROLLER_KINDS`) at period ``dt`` with saturation ``v_max``."""
    check_option("controller", kind, CONTROLLER_KINDS)
    if kind == "pd":
        return PDController(dt=dt, v_max=v_max)
    return LQRController(kind, dt=dt, v_max=v_max)
