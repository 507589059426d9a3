"""Plants: the paper's linear model and a hardware-like nonlinear Aero 2, both batched.

Both step many runs at once over one control period with the applied voltages
held (zero-order hold). Formulas: ``docs/model.md``.

:class:`PaperPlant`
    ``x' = A x + B (1 - gamma) u`` with the published (or Table-1) matrices,
    discretised exactly (matrix exponential, ZOH).
:class:`HardwarePlant`
    State per run: pitch, yaw, their rates, rotor speeds ``Omega_i`` and rotor
    angles ``phi_i``. DC-motor electromechanics with propeller drag
    ``c Omega|Omega|``, thrust ``~ Omega|Omega|`` scaled to agree with the
    paper's gains at ``v_op``, rotor reaction torques, gravity ``Ksp sin(pitch)``,
    viscous and Coulomb friction, a mechanical pitch stop, blade-break mass and
    inertia changes, 1P imbalance forces and hub moments. Integrated with the
    explicit midpoint rule (RK2) at ``n_sub`` substeps per control period.
"""

from __future__ import annotations

import numpy as np

from .faults import BladeBreakEffects
from .friction import coulomb, dahl_advance, dahl_rate_constant, stick_slip
from .linear import zoh
from .motor import DCMotor, thrust, thrust_coefficient
from .params import CONTROL_RATE, PUBLISHED_A, PUBLISHED_B, G, HardwareParams

__all__ = ["PaperPlant", "HardwarePlant"]


class PaperPlant:
    """The linear model of eq. 3-4 (published matrices by default), batched.

    Parameters
    ----------
    n_runs : int
    A, B : array_like, or sequences of them (one per run) for varied parameters
    dt : float
        Control period [s].
    """

    n_states = 4

    def __init__(self, n_runs: int, A=PUBLISHED_A, B=PUBLISHED_B, dt: float = 1.0 / CONTROL_RATE):
        A = np.asarray(A, float)
        B = np.asarray(B, float)
        if A.ndim == 2:
            A = np.broadcast_to(A, (n_runs, 4, 4))
            B = np.broadcast_to(B, (n_runs, 4, 2))
        pairs = [zoh(A[i], B[i], dt) for i in range(n_runs)]
        self.AdT = np.stack([p[0].T for p in pairs])  # (runs, 4, 4)
        self.BdT = np.stack([p[1].T for p in pairs])  # (runs, 2, 4)
        self._same = bool(np.all(A == A[:1]) and np.all(B == B[:1]))
        if self._same:
            self.AdT, self.BdT = self.AdT[0], self.BdT[0]
        self.x = np.zeros((n_runs, 4))

    def set_state(self, x0) -> None:
        self.x = np.array(np.broadcast_to(x0, self.x.shape), dtype=float)

    def step(self, u: np.ndarray, gamma: np.ndarray, tau_d: np.ndarray | None = None) -> None:
        """Advance one period with input ``(1 - gamma) u`` held; ``tau_d`` is ignored."""
        ue = (1.0 - gamma) * u
        if self._same:  # einsum, not BLAS: a run's arithmetic must not depend on the batch size
            self.x = np.einsum("ri,ij->rj", self.x, self.AdT) + np.einsum("ri,ij->rj", ue, self.BdT)
        else:
            self.x = np.einsum("ri,rij->rj", self.x, self.AdT) + np.einsum("ri,rij->rj", ue, self.BdT)

    @property
    def states(self) -> np.ndarray:
        """True ``[pitch, yaw, pitch_rate, yaw_rate]``, shape (runs, 4)."""
        return self.x


def _stack(params: list[HardwareParams], name: str) -> np.ndarray:
    return np.array([getattr(p, name) for p in params], dtype=float)


class HardwarePlant:
    """Hardware-like nonlinear Aero 2, batched over runs.

    Parameters
    ----------
    params : list of HardwareParams, length runs
        One parameter set per run (varied per run by the scenario).
    breaks : list of (BladeBreakEffects, BladeBreakEffects), length runs
        Blade-break effects per run and motor.
    imbalance_phase : ndarray (runs, 2)
        Phase [rad] of each rotor's residual (healthy) imbalance.
    dt : float
        Control period [s].
    n_sub : int
        Explicit-midpoint (RK2) substeps per control period (1 -> 500 Hz steps,
        each with two evaluations of the dynamics).
    """

    n_states = 8

    def __init__(
        self,
        params: list[HardwareParams],
        breaks=None,
        imbalance_phase=None,
        dt: float = 1.0 / CONTROL_RATE,
        n_sub: int = 1,
    ):
        n = len(params)
        breaks = breaks or [(BladeBreakEffects(), BladeBreakEffects())] * n
        ph = np.zeros((n, 2)) if imbalance_phase is None else np.asarray(imbalance_phase, float)
        S = lambda k: _stack(params, k)[:, None]  # noqa: E731  (runs, 1)
        bb = lambda k: np.array([[getattr(b, k) for b in pair] for pair in breaks])  # noqa: E731
        self.n_runs, self.dt, self.n_sub = n, float(dt), int(n_sub)
        self.h = self.dt / self.n_sub
        eta_t, eta_q = bb("thrust_retention"), bb("drag_retention")
        # motor (aero2sim.motor): the broken blades' drag share and removed inertia per run and motor
        self.motor = DCMotor(
            km=S("km"), Rm=S("Rm"), Jr=S("Jr") - bb("inertia_removed"), drag=S("motor_drag") * eta_q, i_max=S("i_max")
        )
        self.Jr = self.motor.Jr  # (runs, 2)
        self.v_max = S("v_max")
        w_op = np.array([p.omega_op for p in params])[:, None]
        # thrust-equivalent voltage g = k_T Omega|Omega| * eta_T * (1 - gamma) (* rho where Omega < 0)
        self.g_coef = thrust_coefficient(S("v_op"), w_op) * eta_t  # (runs, 2)
        rho = np.concatenate([S("reverse_thrust0"), S("reverse_thrust1")], 1)
        self.reverse = None if np.all(rho == 1.0) else rho
        Dt = S("Dt")
        # torque [pitch, yaw] = g * Kt_direct + g[::-1] * Kt_cross
        #   pitch = Dt (Kpp g0 + Kpy g1), yaw = Dt (Kyy g1 + Kyp g0)
        self.Kt_direct = Dt * np.concatenate([S("Kpp"), S("Kyy")], 1)
        self.Kt_cross = Dt * np.concatenate([S("Kpy"), S("Kyp")], 1)
        self.thrust_gain = np.concatenate([S("Kpp"), S("Kyy")], 1)  # N per thrust-equivalent volt
        # reaction torque of rotor acceleration: rotor1 about pitch, rotor0 about yaw,
        # with the sense of the steady (drag) reaction gains Kpy, Kyp (order: [pitch, yaw])
        self.react = np.concatenate([np.sign(S("Kpy")) * self.Jr[:, 1:], np.sign(S("Kyp")) * self.Jr[:, :1]], 1)
        dm = bb("mass_removed").sum(1, keepdims=True)
        self.J = np.concatenate([S("Jp"), S("Jy")], 1) - dm * Dt**2
        self.D = np.concatenate([S("Dp"), S("Dy")], 1)
        self.coulomb = np.concatenate([S("coulomb_pitch"), S("coulomb_yaw")], 1)
        # Dahl friction where a pre-sliding stiffness is given (aero2sim.friction)
        self.sigma = np.concatenate([S("presliding_pitch"), S("presliding_yaw")], 1)
        self.dahl = bool(np.any(self.sigma > 0))
        self.a_dahl, self.z_ss = dahl_rate_constant(self.sigma, self.coulomb)
        # stick-slip (Karnopp) where a breakaway torque is given; an axis with a pre-sliding stiffness
        # keeps Dahl friction (its breakaway torque is then not used)
        self.static = np.where(self.sigma > 0, 0.0, np.concatenate([S("static_pitch"), S("static_yaw")], 1))
        # per run: a run of a batch keeps its own friction law whatever the other runs have
        self.stick_runs = np.any(self.static > 0, axis=1, keepdims=True)  # (runs, 1)
        self.stick = bool(self.stick_runs.any())
        self._stick_all = bool(self.stick_runs.all())
        self._stuck = np.zeros((n, 2), bool)
        self.Ksp = S("Ksp")[:, 0]
        # front mass loss -> nose up: + dm0 g Dt cos(pitch); rear loss -> nose down
        dmm = bb("mass_removed")
        self.grav_offset = (dmm[:, 0] - dmm[:, 1]) * G * Dt[:, 0]
        self.pitch_limit = S("pitch_limit")[:, 0]
        U = bb("imbalance") + S("residual_imbalance") * np.exp(1j * ph)  # (runs, 2) complex [kg m]
        H = bb("hub_moment_arm") * self.thrust_gain  # hub moment per thrust-equivalent volt [N m/V]
        self.imbalance = U
        # rotating force X = U Omega^2 e^{i phi} and hub moment M = H g e^{i phi}, both (runs, 2)
        self.Ur, self.Ui = U.real.copy(), U.imag.copy()
        self.Hr, self.Hi = H.real.copy(), H.imag.copy()
        self.hub_height = S("hub_height")[:, 0]
        self.Dt = Dt[:, 0]
        self.q = np.zeros((n, 2))  # pitch, yaw
        self.w = np.zeros((n, 2))  # pitch_rate, yaw_rate
        self.om = np.zeros((n, 2))  # rotor speeds
        self.phi = np.zeros((n, 2))  # rotor angles (unwrapped)
        self.z = np.zeros((n, 2))  # Dahl friction state [rad] (zero without pre-sliding stiffness)

    def set_state(self, x0) -> None:
        x0 = np.broadcast_to(np.asarray(x0, float), (self.n_runs, 4))
        self.q = x0[:, :2].copy()
        self.w = x0[:, 2:].copy()

    def set_rotor_angles(self, phi0) -> None:
        self.phi = np.array(np.broadcast_to(phi0, (self.n_runs, 2)), dtype=float)

    # ---- physics ---------------------------------------------------------
    def derivatives(self, q, w, om, phi, V, gamma, tau_d=None):
        """Accelerations ``(dw, dom)``.

        Arrays have shape (runs, 2) or (T, runs, 2) (time-major, for whole records):
        ``q, w`` (pitch, yaw) angles [rad] and rates [rad/s], ``om, phi`` rotor
        speeds [rad/s] and angles [rad], ``V`` applied voltages [V], ``gamma`` LOE
        per rotor, ``tau_d`` disturbance torque (pitch, yaw) [N m] or None.
        """
        return self._accel(q, w, om, phi, V, self.g_coef * (1.0 - gamma), tau_d)

    def _accel(self, q, w, om, phi, V, geff, tau_d, forces: bool = False, z=None):
        """:meth:`derivatives` with the thrust coefficient ``g_coef (1 - gamma)`` precomputed.

        With ``forces`` also returns the motor current [A] and the rotating 1P
        imbalance force of each rotor as a complex number [N] (for the sensors).
        ``z`` is the Dahl friction state (used where a pre-sliding stiffness is set).
        """
        dom = self.motor.rate(om, V)
        g = thrust(om, geff, self.reverse)
        tau = g * self.Kt_direct + (g[..., ::-1] * self.Kt_cross + self.react * dom[..., ::-1])
        if self.stick and self._stick_all:  # stick-slip: friction from the whole applied torque, below
            tau -= self.D * w
        else:
            fric = coulomb(w, self.coulomb)
            if self.dahl and z is not None:
                fric = np.where(self.sigma > 0, self.sigma * z, fric)
            if self.stick:  # a batch mixing stick-slip runs and smoothed-Coulomb runs
                tau = np.where(self.stick_runs, tau - self.D * w, tau - (self.D * w + fric))
            else:
                tau -= self.D * w + fric
        pitch = q[..., 0]
        # 1P: rotor0 spins about body z (plane x-y), rotor1 about body y (plane z-x)
        c, s = np.cos(phi), np.sin(phi)
        u = om * om
        Fr = u * (self.Ur * c - self.Ui * s)  # Re X
        Fi = u * (self.Ur * s + self.Ui * c)  # Im X
        Mr = g * (self.Hr * c - self.Hi * s)
        Mi = g * (self.Hr * s + self.Hi * c)
        tau[..., 0] += (
            self.grav_offset * np.cos(pitch)
            - self.Ksp * np.sin(pitch)
            + self.hub_height * Fr[..., 0]
            + Mi[..., 0]
            - self.Dt * Fr[..., 1]
        )
        tau[..., 1] += self.Dt * Fi[..., 0] + Mr[..., 1]
        if tau_d is not None:
            tau += tau_d
        if self.stick:
            fric, self._stuck = stick_slip(w, tau, self.static, self.coulomb)
            if self.dahl and z is not None:  # a Dahl axis keeps Dahl friction and never sticks
                fric = np.where(self.sigma > 0, self.sigma * z, fric)
                self._stuck &= self.sigma <= 0
            if self._stick_all:
                tau -= fric
            else:
                tau = np.where(self.stick_runs, tau - fric, tau)
                self._stuck &= self.stick_runs
        if forces:
            return tau / self.J, dom, self.motor.current(om, V), Fr + 1j * Fi
        return tau / self.J, dom

    def record_signals(self, q, w, om, phi, V, gamma, tau_d=None, z=None):
        """Accelerations, motor currents and 1P forces along a recorded block (Tb, runs, 2).

        Returns ``(dw, current, imbalance_force)``; see :meth:`_accel`.
        """
        dw, _, i, f = self._accel(q, w, om, phi, V, self.g_coef * (1.0 - gamma), tau_d, forces=True, z=z)
        return dw, i, f

    def _dahl(self, z, w, dt):
        """Dahl state after ``dt`` at constant rate ``w``: exact, so stiff friction stays stable."""
        return dahl_advance(z, w, dt, self.a_dahl, self.z_ss)

    def step(self, V: np.ndarray, gamma: np.ndarray, tau_d: np.ndarray | None = None) -> None:
        """Advance one control period with ``V`` (runs, 2) held."""
        h = self.h
        q, w, om, phi, z = self.q, self.w, self.om, self.phi, self.z
        geff = self.g_coef * (1.0 - gamma)
        hh = 0.5 * h
        for _ in range(self.n_sub):
            # explicit midpoint (RK2): second order in h for every state, 1P phase included;
            # the stiff Dahl state is advanced exactly for the rate held at its midpoint value
            dw, dom = self._accel(q, w, om, phi, V, geff, tau_d, z=z)
            wm, omm = w + hh * dw, om + hh * dom
            zm = self._dahl(z, w, hh) if self.dahl else None
            dw, dom = self._accel(q + hh * w, wm, omm, phi + hh * om, V, geff, tau_d, z=zm)
            q = q + h * wm
            phi = phi + h * omm
            if self.dahl:
                z = self._dahl(z, wm, h)
            w = w + h * dw
            if self.stick:  # stuck at the midpoint: the axis stays at rest
                w = np.where(self._stuck, 0.0, w)
            om = om + h * dom
        # mechanical pitch stop: inelastic
        lim = self.pitch_limit
        hit = np.abs(q[:, 0]) > lim
        if hit.any():
            q[:, 0] = np.clip(q[:, 0], -lim, lim)
            w[hit, 0] = 0.0
        self.q, self.w, self.om, self.phi, self.z = q, w, om, phi, z

    @property
    def states(self) -> np.ndarray:
        """True ``[pitch, yaw, pitch_rate, yaw_rate]``, shape (runs, 4)."""
        return np.concatenate([self.q, self.w], 1)
