"""Loss-of-effectiveness estimation: the paper's augmented-state Kalman filter (eq. 12-18).

The plant of eq. 9-11, ``x' = A x + B (1 - Gamma) u``, discretised exactly at the
control rate (zero-order hold: ``Ad = e^{A dt}``, ``Bd = int_0^dt e^{A s} ds B``)::

    x_{k+1} = Ad x_k + Bd u_k + N_k gamma,      N_k = -Bd diag(u_k)
    y_k     = x_k + v_k                          (C = I, all four states measured)

with the fault vector ``gamma = [gamma0, gamma1]`` a random walk. Two
implementations of the same model, one interface (:class:`AugmentedKalmanFilter`):

``method="two-stage"`` (default)
    The separate-bias form of the augmented filter (Friedland's two-stage
    filter): a steady-state Kalman filter for ``x`` that ignores ``gamma``, the
    sensitivity ``U_k = d x_pred / d gamma`` (``U_{k+1} = F U_k + N_k``), and a
    weighted least-squares estimate of ``gamma`` from the first stage's
    innovations ``r_k = U_k gamma + e_k`` with exponential forgetting (memory
    ``gamma_memory``). Every part but a 2x2 solve is a linear time-invariant
    filter of the inputs, so :meth:`~AugmentedKalmanFilter.run` evaluates a
    whole log with :func:`scipy.signal.lfilter` on the modes of ``F`` (thousands
    of times faster than real time, :mod:`._offline`); :meth:`~AugmentedKalmanFilter.step`
    does the identical recursion one sample at a time, batched over runs (:mod:`._online`).
``method="augmented"``
    The 6-state filter exactly as eq. 12-18 print it (time-varying Riccati
    recursion on ``A^a_k = [[Ad, N_k], [0, I]]``), batched over runs with
    ``einsum`` (:mod:`.augmented`). Kept as the paper-faithful reference; slower.

Options beyond the paper (``docs/estimator.md`` compares them with numbers):
an actuator model (:class:`~.actuator.ActuatorModel`: saturation, the DC-motor ODE with
its current limit (:class:`aero2sim.motor.DCMotor`), thrust ``~ Omega|Omega|``, rotor
reaction torques) so the filter sees the thrust the hardware makes; known accelerations
of the ``sin(pitch)`` spring and Coulomb friction; angles-only measurement; an
additive acceleration disturbance per axis estimated jointly; a healthy-baseline
window that calibrates the model and estimates gamma relative to it; gating at
the mechanical pitch stop and (optionally) in saturation.
:meth:`AugmentedKalmanFilter.for_model` configures all of it for one plant model.
The filter's fixed algebra (discrete model, gains, terms) is :class:`~.design.FilterDesign`.

Array convention: runs x time x signals, SI units, radians (``aero2sim``).
Timing convention (as in :func:`aero2sim.simulation.simulate`): ``u[:, k]`` is the
voltage applied over ``[t_k, t_{k+1})``; ``y[:, k]`` is measured at ``t_k``.
"""

from __future__ import annotations

import numpy as np

from .._validation import check_option, check_range
from ..errors import ParameterError
from ..linear import LINEAR_MODELS, model_matrices
from ..params import CONTROL_RATE, PUBLISHED_A, PUBLISHED_B, HardwareParams
from ._checks import check_batch, check_matrix, check_pair, check_records, check_runs
from ._offline import run_two_stage
from ._online import OnlineState, step_two_stage
from .actuator import ActuatorModel
from .augmented import step_augmented
from .design import FilterDesign, measurement_noise
from .result import EstimatorResult

__all__ = ["METHODS", "MODELS", "SPRINGS", "CALIBRATIONS", "AugmentedKalmanFilter"]

_DEFAULT = HardwareParams()

METHODS = ("two-stage", "augmented")
#: plant models :meth:`AugmentedKalmanFilter.for_model` knows (as :data:`aero2sim.simulation.MODELS`)
MODELS = LINEAR_MODELS
SPRINGS = ("linear", "sin")
CALIBRATIONS = ("model", "gain")
ROTOR_STARTS = ("rest", "steady")
#: constructor defaults of :meth:`AugmentedKalmanFilter.for_model` on the hardware model (besides the
#: plant's own constants): a longer fault memory, measured in docs/estimator.md section 6
_HARDWARE_DEFAULTS: dict = {"gamma_memory": 3.0}
#: rate measurement SD standing for "not measured" (use_rates=False) [rad/s]
_IGNORED_RATE_SD = 1.0e3


class AugmentedKalmanFilter:
    """Batched estimator of the loss of effectiveness of both rotors (paper eq. 12-18).

    Parameters
    ----------
    A : array_like (4, 4), optional
        Continuous state matrix of the model (default: the paper's published A);
        :func:`aero2sim.linear.model_matrices` gives those of the other plant models.
    B : array_like (4, 2), optional
        Continuous input matrix (default: the published B).
    dt : float
        Control period [s] (default 1/500).
    method : {"two-stage", "augmented"}
        Implementation (module docstring). Same model; ``"two-stage"`` is fast
        and has every option; ``"augmented"`` is eq. 12-18 literally (no
        ``baseline`` model calibration).
    accel_noise : float
        Process noise: SD of an unmodelled pitch/yaw acceleration held over each
        sample [rad/s^2], ``Q_x = accel_noise^2 Dd Dd^T``. Default 0.03 (about
        6 % of the acceleration 24 V on motor 0 makes): the first stage then
        trusts the model over ~0.2 s, long enough to integrate the fault's
        effect well above the encoder resolution, short enough to follow an
        abrupt fault within ~0.3 s (``docs/estimator.md`` has the trade-off).
    angle_noise : float or (float, float)
        Measurement SD of the angles [rad]. Default 1.5e-3, 2.4x (pitch) and
        3.4x (yaw) the white quantisation value of :func:`measurement_noise`:
        quantisation error is not white at the slow speeds of a hold, and in
        closed loop it reaches the input through the feedback, which biases the
        fault estimate at reference steps; the inflated value keeps healthy
        runs below 0.1 (``docs/estimator.md``).
    rate_noise : float or (float, float), optional
        Measurement SD of the rates [rad/s]; default from the encoder
        resolution and tachometer cutoff (:func:`measurement_noise`): 0.020 /
        0.014 rad/s for pitch / yaw at 5 Hz.
    counts : (int, int)
        Pitch / yaw encoder counts per revolution (for the default rate noise).
    tach_cutoff : float, optional
        Software-tachometer cutoff [Hz] (for the default rate noise); default
        the plant's, :attr:`HardwareParams.tach_cutoff` (5 Hz).
    use_rates : bool
        Use the measured rates (default). False: angles only (the rates get an
        SD of 1e3 rad/s): a software tachometer's rate is a lagged, filtered
        difference of the encoder angle, so it brings no information the angle
        does not, only a lag the model does not have (``for_model("hardware")``).
    spring : {"linear", "sin"}
        Pitch spring ``A[2,0] pitch`` (the paper's) or ``A[2,0] sin(pitch)``
        (gravity on the centre-of-mass offset; the hardware plant's), the
        difference fed as a known acceleration at the measured pitch.
    coulomb : float or (float, float)
        Coulomb friction as accelerations [rad/s^2] (``C/J`` per axis), fed as
        the known ``-coulomb sat(rate/coulomb_speed)`` at the measured rates.
        Default 0 (none).
    breakaway : float or (float, float)
        Static friction of a held axis as accelerations [rad/s^2] (``max(C_s, C)/J`` per axis).
        While the stick gate finds an axis held, friction up to this level cancels the model's
        acceleration on it (Karnopp's stick phase) in the first stage, and the parameters'
        sensitivities do not grow on it: a rig known to stick (a calibrated rig file) explains its
        holds instead of drifting through them. Default 0 (none); ``for_model("hardware")`` takes
        it from ``params``.
    coulomb_speed : float
        Rate over which the friction reaches its full value [rad/s] (default
        0.02, :func:`aero2sim.friction.coulomb`). Wider than the plant's
        :data:`aero2sim.friction.COULOMB_SPEED` (0.01) on purpose: the filter
        evaluates the friction at a *measured* rate, quantised by the encoder
        and lagged by the tachometer, so a sharper sign switch would follow the
        measurement noise around zero rate.
    gamma_memory : float
        ``"two-stage"``: time constant of the exponential forgetting of the fault
        estimate [s] (forgetting factor ``1 - dt/gamma_memory``), equivalent to
        the random walk of gamma. Default 1.5 s: fast enough to detect an abrupt
        0.7 fault in < 0.5 s (Fig. 7); ``for_model("hardware")`` uses 3 s, quieter
        under +-10 % model error.
    gamma_noise : float
        ``"augmented"``: SD of the random-walk increment of gamma per sqrt(s)
        (``Q_gamma = gamma_noise^2 dt``, scaled by excitation). Default 0.02.
    gamma_prior_std : float
        Prior SD of gamma around 0 at reset; also the bound on the estimate's SD
        when a motor is not excited (the covariance bound). Default 1.
    disturbance : bool
        Also estimate an additive acceleration per axis in the slow stage
        (memory ``disturbance_memory``; within the ``baseline`` window if given).
    disturbance_memory : float
        Memory of the slow stage without a baseline window [s] (default 20 s,
        spanning sign changes of the inputs so ``d`` and ``gamma u`` separate).
    actuator : ActuatorModel, optional
        Default: the paper's (``g = clip(V, +-24)``). ``ActuatorModel.hardware()``
        for the hardware plant or a real rig.
    baseline : (float, float), optional
        Window ``(t0, t1)`` [s after reset] assumed healthy. The slow stage fits
        the model there (``calibrate``) and each motor's effectiveness
        ``c = 1 - gamma``; from then on the calibration is frozen and gamma is
        estimated *relative to the calibrated healthy rig*: it scales each
        rotor's calibrated effect (``c_i`` times its column of ``B`` plus the
        corrections driven by its thrust). A gain error of the model is
        otherwise indistinguishable from a fault.
    calibrate : {"model", "gain"}
        What the baseline window fits: ``"gain"`` only ``c``; ``"model"`` also
        the cross-coupling gains, stiffness, both dampings, an offset per axis,
        the rotor reaction gains (:data:`EXTRA_TERMS`) and, with a DC-motor
        actuator, each motor's ``km`` and ``Jr`` (:data:`MOTOR_TERMS`). Needs
        excitation (a reference step) in the window; unexcited terms stay at
        their prior (zero correction).
    pitch_stop : float or None
        Gate the fault update while ``|pitch| >= pitch_stop`` [rad] (the rig's
        mechanical stop is at 1.72 rad); default 1.62. None disables.
    gate_saturation : bool
        Also gate while either command is within 2 % of ``actuator.v_max``.
    holdoff : float
        Keep the gate closed this long after its cause ends [s] (default 0.3).
    calibration_prior : float
        Prior SD of each calibrated A/B correction relative to its nominal
        entry (default 0.1: the model is believed to within ~10 %).
    offset_prior : float
        Prior SD of the calibrated offsets ``d`` [rad/s^2] (default 0.003,
        about 2 % of the acceleration 8 V makes on pitch): offsets are nearly
        collinear with ``gamma u`` and the stiffness at steady state, so they
        are only allowed where the data insist.
    stick_gate : bool
        Drop the measurement rows of an axis that is stuck -- its angle spans no more than
        ``stick_counts`` encoder counts over the last ``stick_window`` seconds while the nominal
        model predicts an acceleration of at least ``stick_load`` on it -- from the fault update
        (slow and fast stage), and for ``holdoff`` after it moves again. A real
        rig's yaw (and pitch) is held by stiction against a torque of several volts of
        thrust while the model, which has no static friction, predicts motion: without the
        gate that torque reads as lost effectiveness (Quanser's healthy PD log flagged both
        motors). A held axis carries no information on the thrust acting on it; the other
        axis' rows still do (``docs/estimator.md`` §7). ``for_model("hardware")`` turns it on.
    stick_window : float
        [s] (default 0.2).
    stick_counts : float
        Span of a held axis in encoder counts (default 2.5: quantisation flicker of one count
        plus a margin).
    stick_load : float
        Mean acceleration over the window [rad/s^2] the nominal model must predict on a held axis
        for the gate to close (default 0: every held axis). Measured (``docs/estimator.md`` §7):
        a held axis under a small predicted acceleration still biases the estimate over a long
        hold -- 0.05 rad/s^2 left a false alarm in 24 simulated stiction runs, 0 left none -- while
        on a rig without stiction the gate costs accuracy for a fault that starts during a hold.
    rig_terms : bool
        With ``calibrate="model"``, also calibrate in the baseline window what real rigs show
        beyond the plant model: a Coulomb friction per axis (terms ``c_pitch``, ``c_yaw``:
        ``-c sat(rate/coulomb_speed)`` at the filtered rate, prior SD ``friction_prior``
        [rad/s^2]). ``for_model("hardware")`` turns it on. (A propeller's reverse thrust is a
        rig parameter, ``HardwareParams.reverse_thrust0/1``, fitted by ``aero2 calibrate``.)
    friction_prior : float
        Default 0.3 rad/s^2 (7 mN m on the yaw axis, the friction of the real PD rig's yaw).
    rotor_start : {"rest", "steady"}
        Rotor speeds at the first sample: at rest (a log that starts with the experiment), or the
        settled speeds of the first command (a log cut from a running experiment). The error of a
        wrong start decays with the rotor's time constant (0.04-0.2 s).
    excitation_knee : float
        Forgetting follows excitation [V]: a sample forgets old information on
        motor ``i`` in proportion to the information it brings, relative to a
        steady sample at ``excitation_knee`` volts (at most 1). An unexcited
        motor therefore neither forgets nor learns: its estimate and its
        uncertainty hold (the random walk of gamma is scaled by excitation).
        Default 0.3 V (the back rotor holds the yaw at about 1.2 V).

    Attributes
    ----------
    design_ : FilterDesign
        The fixed algebra built from the settings (:class:`~.design.FilterDesign`).
    Ad_, Bd_, Dd_ : ndarray
        Discrete model (:func:`~.design.discretise`).
    Kx_ : ndarray (4, 4)
        Steady-state first-stage Kalman gain.
    F_ : ndarray (4, 4)
        First-stage error dynamics ``Ad (I - Kx)``.
    Q_, R_ : ndarray (4, 4)
        Process and measurement covariances.
    extra_names_ : tuple of str
        Names of the slow stage's extra parameters.

    Notes
    -----
    The fault of motor ``i`` is observable only while ``u_i != 0``; otherwise its
    information does not grow, the estimate holds, and its reported SD grows up
    to ``gamma_prior_std``. :meth:`for_model` builds the filter for a plant
    model. See ``docs/estimator.md``.
    """

    def __init__(
        self,
        A=None,
        B=None,
        dt: float = 1.0 / CONTROL_RATE,
        *,
        method: str = "two-stage",
        accel_noise: float = 0.03,
        angle_noise=1.5e-3,
        rate_noise=None,
        counts=(_DEFAULT.pitch_counts, _DEFAULT.yaw_counts),
        tach_cutoff: float | None = None,
        use_rates: bool = True,
        spring: str = "linear",
        coulomb=(0.0, 0.0),
        breakaway=(0.0, 0.0),
        coulomb_speed: float = 0.02,  # > friction.COULOMB_SPEED: at a measured, quantised rate
        gamma_memory: float = 1.5,
        gamma_noise: float = 0.02,
        gamma_prior_std: float = 1.0,
        disturbance: bool = False,
        disturbance_memory: float = 20.0,
        actuator: ActuatorModel | None = None,
        baseline=None,
        calibrate: str = "model",
        pitch_stop: float | None = 1.62,
        gate_saturation: bool = False,
        holdoff: float = 0.3,
        excitation_knee: float = 0.3,
        calibration_prior: float = 0.1,
        offset_prior: float = 0.003,
        stick_gate: bool = False,
        stick_window: float = 0.2,
        stick_counts: float = 2.5,
        stick_load: float = 0.0,
        rig_terms: bool = False,
        friction_prior: float = 0.3,
        rotor_start: str = "rest",
    ):
        self.method = check_option("method", method, METHODS)
        A = PUBLISHED_A if A is None else A
        B = PUBLISHED_B if B is None else B
        self.A = check_matrix("A", A, (4, 4))
        self.B = check_matrix("B", B, (4, 2))
        self.dt = float(check_range("dt", dt, 0.0, 1.0, inclusive=False))
        self.accel_noise = float(check_range("accel_noise", accel_noise, 0.0, np.inf, inclusive=False))
        self.gamma_memory = float(check_range("gamma_memory", gamma_memory, 2 * self.dt, np.inf))
        self.gamma_noise = float(check_range("gamma_noise", gamma_noise, 0.0, np.inf))
        self.gamma_prior_std = float(check_range("gamma_prior_std", gamma_prior_std, 0.0, np.inf, inclusive=False))
        self.disturbance = bool(disturbance)
        self.disturbance_memory = float(check_range("disturbance_memory", disturbance_memory, self.dt, np.inf))
        if actuator is not None and not isinstance(actuator, ActuatorModel):
            raise ParameterError(f"actuator must be an ActuatorModel or None; got {type(actuator).__name__}")
        self.actuator = actuator or ActuatorModel()
        if baseline is not None:
            b = check_range("baseline", baseline, 0.0, np.inf)
            if b.shape != (2,) or not b[1] > b[0]:
                raise ParameterError(f"baseline must be a window (t0, t1) with t1 > t0 >= 0; got {baseline!r}")
            baseline = (float(b[0]), float(b[1]))
        self.baseline = baseline
        self.calibrate = check_option("calibrate", calibrate, CALIBRATIONS)
        self.pitch_stop = (
            None if pitch_stop is None else float(check_range("pitch_stop", pitch_stop, 0.0, np.inf, inclusive=False))
        )
        self.gate_saturation = bool(gate_saturation)
        self.holdoff = float(check_range("holdoff", holdoff, 0.0, np.inf))
        self.excitation_knee = float(check_range("excitation_knee", excitation_knee, 0.0, np.inf, inclusive=False))
        self.calibration_prior = float(
            check_range("calibration_prior", calibration_prior, 0.0, np.inf, inclusive=False)
        )
        self.offset_prior = float(check_range("offset_prior", offset_prior, 0.0, np.inf, inclusive=False))
        self.stick_gate = bool(stick_gate)
        self.stick_window = float(check_range("stick_window", stick_window, 0.0, 10.0, inclusive=False))
        self.stick_counts = float(check_range("stick_counts", stick_counts, 0.0, 1e3))
        self.stick_load = float(check_range("stick_load", stick_load, 0.0, np.inf))
        self.rig_terms = bool(rig_terms)
        self.friction_prior = float(check_range("friction_prior", friction_prior, 0.0, np.inf, inclusive=False))
        self.rotor_start = check_option("rotor_start", rotor_start, ROTOR_STARTS)
        self.counts = tuple(int(c) for c in check_range("counts", counts, 1.0, np.inf).reshape(2))
        if self.method == "augmented" and baseline is not None and calibrate == "model":
            raise ParameterError(
                "method='augmented' supports only calibrate='gain' with a baseline window; "
                "use method='two-stage' for calibrate='model'"
            )
        self.tach_cutoff = float(
            check_range(
                "tach_cutoff",
                HardwareParams().tach_cutoff if tach_cutoff is None else tach_cutoff,
                0.0,
                np.inf,
                inclusive=False,
            )
        )
        self.use_rates = bool(use_rates)
        self.spring = check_option("spring", spring, SPRINGS)
        self.coulomb = check_pair("coulomb", coulomb, positive=False)
        self.breakaway = check_pair("breakaway", breakaway, positive=False)
        self.coulomb_speed = float(check_range("coulomb_speed", coulomb_speed, 0.0, np.inf, inclusive=False))
        a_sd, r_sd = measurement_noise(counts, self.tach_cutoff, self.dt)
        self.angle_noise = check_pair("angle_noise", a_sd if angle_noise is None else angle_noise)  # None: white value
        if not self.use_rates:
            if rate_noise is not None:
                raise ParameterError("rate_noise has no effect with use_rates=False; give one of them")
            r_sd = np.full(2, _IGNORED_RATE_SD)
        self.rate_noise = check_pair("rate_noise", r_sd if rate_noise is None else rate_noise)
        self.design_ = FilterDesign.build(self)
        self._st: OnlineState | None = None

    @classmethod
    def for_model(
        cls, model: str = "paper", params: HardwareParams | None = None, *, rotor_inertia=(1.0, 1.0), **overrides
    ) -> AugmentedKalmanFilter:
        """The estimator configured for one plant model (what ``aero2 simulate`` / ``diagnose`` use).

        Parameters
        ----------
        model : {"paper", "table1", "hardware"}
            ``paper`` / ``table1``: the linear model (:func:`~aero2sim.linear.model_matrices`),
            actuator ``g = clip(V)``, measured rates used (the simulator's
            paper-type plants measure the exact states). ``hardware``: the
            linearised body of ``params`` with the known nonlinearities of the
            hardware plant and of a real rig (``docs/estimator.md`` §5):
            DC-motor rotor speeds with the current limit, thrust
            ``~ Omega|Omega|``, rotor reaction torques
            (:meth:`ActuatorModel.hardware`), the ``sin(pitch)`` spring, and
            the angles only (``use_rates=False``: a software tachometer's rate
            is a lagged function of the encoder angle, no extra information).
        params : HardwareParams, optional
            Rig constants (e.g. from ``aero2 calibrate``); ``hardware`` only.
        rotor_inertia : (float, float)
            Scale of each motor's ``Jr`` in the actuator model (``hardware`` only;
            :meth:`ActuatorModel.hardware`).
        **overrides
            Any constructor argument (e.g. ``baseline=(0, 10)``).

        Returns
        -------
        AugmentedKalmanFilter
        """
        check_option("model", model, MODELS)
        if params is not None and not isinstance(params, HardwareParams):
            raise ParameterError(f"params must be a HardwareParams or None; got {type(params).__name__}")
        A, B = model_matrices(model, params)
        kw: dict = {"A": A, "B": B}
        p = params or HardwareParams()
        if model == "hardware":
            kw.update(
                actuator=ActuatorModel.hardware(p, rotor_inertia),
                use_rates=False,
                spring="sin",
                coulomb=(p.coulomb_pitch / p.Jp, p.coulomb_yaw / p.Jy),
                breakaway=(max(p.static_pitch, p.coulomb_pitch) / p.Jp, max(p.static_yaw, p.coulomb_yaw) / p.Jy),
                counts=(p.pitch_counts, p.yaw_counts),
                tach_cutoff=p.tach_cutoff,
                stick_gate=True,
                rig_terms=True,
                **_HARDWARE_DEFAULTS,
            )
        else:
            kw.update(actuator=ActuatorModel(v_max=p.v_max))
        kw.update(overrides)
        return cls(**kw)

    # ------------------------------------------------------------------ design (FilterDesign)
    @property
    def Ad_(self) -> np.ndarray:
        """Discrete state matrix (4, 4) (:func:`~.design.discretise`)."""
        return self.design_.Ad

    @property
    def Bd_(self) -> np.ndarray:
        """Discrete voltage input matrix (4, 2)."""
        return self.design_.Bd

    @property
    def Dd_(self) -> np.ndarray:
        """Discrete pitch/yaw acceleration input matrix (4, 2)."""
        return self.design_.Dd

    @property
    def Kx_(self) -> np.ndarray:
        """Steady-state first-stage Kalman gain (4, 4)."""
        return self.design_.Kx

    @property
    def F_(self) -> np.ndarray:
        """First-stage error dynamics ``Ad (I - Kx)`` (4, 4)."""
        return self.design_.F

    @property
    def Q_(self) -> np.ndarray:
        """Process covariance (4, 4)."""
        return self.design_.Q

    @property
    def R_(self) -> np.ndarray:
        """Measurement covariance (4, 4)."""
        return self.design_.R

    @property
    def extra_names_(self) -> tuple:
        """Names of the slow stage's extra parameters."""
        return self.design_.terms.names

    def initial_rotor_speed(self, u0: np.ndarray) -> np.ndarray | None:
        """Rotor speeds (runs, 2) [rad/s] at the first sample, from the first command ``u0`` (runs, 2)
        (``rotor_start``); None for rotors at rest (or no motor model)."""
        if self.rotor_start == "rest" or self.actuator.motor is None:
            return None
        return self.actuator.motor.steady_speed(np.clip(u0, -self.actuator.v_max, self.actuator.v_max))

    # ------------------------------------------------------------------ online
    def reset(self, n_runs: int) -> None:
        """Start a new batch of ``n_runs`` runs (the next :meth:`step` initialises from ``y``)."""
        self._st = OnlineState(n=check_runs(n_runs))

    def step(self, u_prev, y) -> np.ndarray:
        """One sample: predict with ``u_prev``, correct with ``y``.

        Parameters
        ----------
        u_prev : array_like (runs, 2)
            Voltages applied over the last period [V] (post-accommodation,
            post-saturation; ignored on the first call after :meth:`reset`).
        y : array_like (runs, 4)
            Measured ``[pitch, yaw, pitch_rate, yaw_rate]`` [rad, rad/s].

        Returns
        -------
        gamma_hat : ndarray (runs, 2)
            Current estimates in [0, 1]. Also set by the call: ``gamma_raw_``,
            ``gamma_std_``, ``state_hat_``, ``innovation_``, ``weight_``,
            ``extras_`` (runs, len(extra_names_)) and ``baseline_`` (runs, 2).
        """
        st = self._st
        if st is None:
            raise ParameterError("call reset(n_runs) before step()")
        u_prev = check_batch("u_prev", u_prev, st.n, 2)
        y = check_batch("y", y, st.n, 4)
        s = (step_two_stage if self.method == "two-stage" else step_augmented)(self, st, u_prev, y)
        self.gamma_raw_, self.gamma_std_, self.state_hat_ = s.gamma_raw, s.gamma_std, s.state_hat
        self.innovation_, self.weight_, self.extras_, self.baseline_ = s.innovation, s.weight, s.extras, s.baseline
        self.axis_weight_ = s.axis_weight
        st.y_prev = y
        st.k += 1
        return s.gamma_hat

    # ------------------------------------------------------------------ offline
    def run(self, u, y, *, chunk: int = 1, against_model: bool = False) -> EstimatorResult:
        """Estimate over whole logs (the same recursion as :meth:`step`).

        Parameters
        ----------
        u : array_like (runs, T, 2) or (T, 2)
            Applied voltages [V]; ``u[:, k]`` held over ``[t_k, t_{k+1})``.
        y : array_like (runs, T, 4) or (T, 4)
            Measured ``[pitch, yaw, pitch_rate, yaw_rate]`` [rad, rad/s].
        chunk : int
            Runs processed together (``"two-stage"`` only). The work is
            vectorised over time; one run at a time (default) keeps the arrays
            in cache and is fastest.
        against_model : bool
            Also return :attr:`EstimatorResult.gamma_model`: the estimate of this
            filter without its slow stage (no baseline window, no disturbance),
            i.e. against the model itself, from the same pass (``"two-stage"``
            only; equal to ``gamma_raw`` for a filter without a slow stage).

        Returns
        -------
        EstimatorResult
            With a leading runs axis, dropped again for (T, .) inputs.
        """
        u, y, single = check_records(u, y)
        chunk = max(int(chunk), 1)
        if self.method == "augmented":
            if against_model:
                raise ParameterError("against_model needs method='two-stage'")
            parts = [self._run_by_steps(u, y)]
        else:
            p = self.design_.terms.p
            chunk = max(1, min(chunk, int(4e7 // (u.shape[1] * p**2 * 4))))  # bound the (runs, T, p, p) arrays
            parts = [
                run_two_stage(self, u[i : i + chunk], y[i : i + chunk], against_model)
                for i in range(0, u.shape[0], chunk)
            ]
        fields_ = (
            "gamma_hat",
            "gamma_raw",
            "gamma_std",
            "state_hat",
            "innovation",
            "weight",
            "extras",
            "baseline",
            "gamma_model",
            "axis_weight",
        )
        cat = {f: None if parts[0][f] is None else np.concatenate([q[f] for q in parts], 0) for f in fields_}
        if single:
            cat = {f: None if v is None else v[0] for f, v in cat.items()}
        return EstimatorResult(**cat, extra_names=self.extra_names_, dt=self.dt)

    def _run_by_steps(self, u, y) -> dict:
        n, T = u.shape[:2]
        saved = self._st
        self.reset(n)
        e = len(self.extra_names_) if self.method == "two-stage" else self.design_.terms.p - 2
        out = {
            k: np.empty((n, T) + s)
            for k, s in (
                ("gamma_hat", (2,)),
                ("gamma_raw", (2,)),
                ("gamma_std", (2,)),
                ("state_hat", (4,)),
                ("innovation", (4,)),
                ("weight", ()),
                ("extras", (e,)),
            )
        }
        u_prev = np.zeros((n, 2))
        try:
            for k in range(T):
                out["gamma_hat"][:, k] = self.step(u_prev, y[:, k])
                out["gamma_raw"][:, k], out["gamma_std"][:, k] = self.gamma_raw_, self.gamma_std_
                out["state_hat"][:, k], out["innovation"][:, k] = self.state_hat_, self.innovation_
                out["weight"][:, k], out["extras"][:, k] = self.weight_, self.extras_
                u_prev = u[:, k]
        finally:
            self._st = saved
        out["baseline"] = self.baseline_
        out["gamma_model"] = None
        out["axis_weight"] = None
        return out

    def __repr__(self) -> str:
        return (
            f"AugmentedKalmanFilter(method={self.method!r}, dt={self.dt}, accel_noise={self.accel_noise}, "
            f"gamma_memory={self.gamma_memory}, disturbance={self.disturbance}, baseline={self.baseline}, "
            f"calibrate={self.calibrate!r})"
        )
