"""Batched closed-loop simulation: plant + sensors + controller (+ estimator) for many runs.

:func:`simulate` steps every run of a batch together as arrays (runs x states), at
the control rate (500 Hz), the plant integrated at ``n_sub`` substeps per period.
Signals only logged (motor channels, IMU) are computed after the loop from the
recorded trajectory, vectorised over time and runs.

Order of one control period ``k`` (time ``t_k = k dt``)::

    y_k      = sensors(x_k)                      measured states
    g_hat_k  = estimator.step(u_{k-1}, y_k)      (optional)
    alarm_k  = detector.step(g_hat_k, weight_k)  (optional)
    u_k      = sat(accommodate(controller(r_k, y_k), g_hat_k))
    x_{k+1}  = plant(x_k, u_k held, gamma(t_k))

and the log at ``t_k`` holds ``y_k``, ``r_k`` and ``u_k`` (and ``gamma0``,
``gamma1`` = ``g_hat_k``, ``detected`` = either motor's alarm active).

Two engines run this loop: the numpy reference (batched over runs, below) and the compiled
kernel (:mod:`aero2sim.kernel`, numba, run by run, the logged channels computed in the same
pass). Without an online estimator the kernel runs (``engine="auto"``); with one, or with a
controller of another class, the numpy loop does. They give the same records bit for bit
(``tests/test_kernel.py``; ``docs/performance.md``).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from ._validation import check_option
from .control import LQRController, PDController, make_controller
from .errors import ParameterError
from .estimation.accommodation import ACCOMMODATION_SPACES
from .estimation.accommodation import accommodate as _accommodate
from .faults import blade_break_effects, broken_blade_indices, loe_profile
from .labels import FaultLabels
from .linear import scale_body, table1_matrices
from .params import CONTROL_RATE, PLANT_MODELS, PUBLISHED_A, PUBLISHED_B, HardwareParams
from .plant import HardwarePlant, PaperPlant
from .result import SimulationResult
from .scenarios import Scenario, reference_signal, vary_params
from .sensors import EncoderTach, MotorTach, imu_channels
from .workers import simulate_parallel

__all__ = ["MODELS", "ENGINES", "simulate", "signal_buffer", "STATE", "LOGGED_HARDWARE", "LOGGED_PAPER"]

log = logging.getLogger("aero2sim")

#: time block of the post-loop signal computation [samples]; fixed, since the
#: per-run noise streams are drawn block by block
_BLOCK = 256

MODELS = PLANT_MODELS
#: how the time loop runs: ``compiled`` (:mod:`aero2sim.kernel`, numba), ``numpy`` (the reference loop,
#: the kernel's oracle) or ``auto`` (compiled where it can: no online estimator, a controller it knows)
ENGINES = ("auto", "compiled", "numpy")
STATE = ("pitch", "yaw", "pitch_rate", "yaw_rate")
LOGGED_PAPER = STATE + ("pitch_ref", "yaw_ref", "voltage0", "voltage1")
LOGGED_HARDWARE = LOGGED_PAPER + (
    "speed0",
    "speed1",
    "current0",
    "current1",
    "angle0",
    "angle1",
    "accel_x",
    "accel_y",
    "accel_z",
    "gyro_x",
    "gyro_y",
    "gyro_z",
)


def _ou(rng: np.random.Generator, n: int, dt: float, sd: float, tau: float = 0.5) -> np.ndarray:
    """Ornstein-Uhlenbeck disturbance (n, 2) with stationary SD ``sd`` and time constant ``tau``."""
    from .kernel.filters import lfilter

    a = np.exp(-dt / tau)
    w = rng.standard_normal((n, 2)) * sd * np.sqrt(1 - a * a)
    return lfilter([1.0], [1.0, -a], w, axis=0)


def _labels(sc: Scenario, blade_gamma: tuple[float, float]) -> FaultLabels:
    g = tuple(float(1.0 - (1.0 - sc.gamma[i]) * (1.0 - blade_gamma[i])) for i in range(2))
    sf = [s.to_dict() for s in sc.sensor_faults]
    return FaultLabels(
        blades=sc.blades,
        break_fraction=tuple(sc.break_fraction if b > 0 else 0.0 for b in sc.blades),
        gamma=g,
        onset=float(sc.onset) if any(x > 0 for x in sc.gamma) else None,
        pattern=sc.pattern if any(sc.blades) else None,
        profile=sc.profile,
        sensor_fault=None if not sf else (sf[0] if len(sf) == 1 else {"faults": sf}),
    )


def simulate(
    scenarios: Scenario | Sequence[Scenario],
    *,
    model: str = "hardware",
    controller: str | LQRController | PDController = "lqi",
    params: HardwareParams | None = None,
    saturate: bool = True,
    estimator=None,
    detector=None,
    accommodate: bool = False,
    gamma_cap: float = 0.9,
    accommodation: str = "thrust",
    n_sub: int = 1,
    rate: float = CONTROL_RATE,
    progress: bool = False,
    workers: int = 1,
    engine: str = "auto",
    _signals_out: np.ndarray | None = None,
) -> SimulationResult:
    """Simulate a batch of runs in closed loop.

    Parameters
    ----------
    scenarios : Scenario or sequence of Scenario
        One per run; all must share ``duration``.
    model : {"hardware", "paper", "table1"}
        ``paper``: the published linear A, B; ``table1``: the linear model derived
        from Table 1; ``hardware``: :class:`aero2sim.plant.HardwarePlant`.
    controller : {"lqi", "lqr_ff", "lqr", "pd", "off"} or a controller object
        See :mod:`aero2sim.control`; by name, the LQR kinds designed on the published A, B,
        ``pd`` Quanser's PD lab controller. An object needs ``kind``, ``reset(n_runs)`` and
        ``step(r, y) -> u``.
        ``freedecay`` scenarios run open loop whatever this says.
    params : HardwareParams, optional
        Base hardware parameters (e.g. a calibrated rig); varied per run by
        ``Scenario.variation``.
    saturate : bool
        Saturate commands at ``+-v_max`` (24 V). The paper-model reproduction of
        the published step figures uses ``False``.
    estimator : object with ``reset(n_runs)`` and ``step(u_prev, y) -> gamma_hat``, optional
        Online fault estimator (e.g. :class:`aero2sim.estimation.AugmentedKalmanFilter`);
        its estimates are logged as ``gamma0``, ``gamma1``. It is fed the
        command actually applied (post-accommodation, post-saturation).
    detector : object with ``reset(n_runs)`` and ``step(gamma_hat, weight) -> active``, optional
        Online fault decision (e.g. :class:`aero2sim.estimation.FaultDetector`) on the
        estimates (weighted by the estimator's ``weight_``); needs ``estimator``.
        Logged as ``detected`` (1 while either motor's alarm is active).
    accommodate : bool
        Scale the command by ``1/(1 - gamma_hat)`` (paper eq. 19); needs ``estimator``.
    gamma_cap : float
        Largest ``gamma_hat`` accommodation will act on (keeps the command bounded).
    accommodation : {"thrust", "voltage"}
        ``thrust``: divide the settled thrust of the estimator's actuator model
        (:func:`aero2sim.estimation.accommodate`; eq. 19 exactly for a linear
        actuator); ``voltage``: divide the voltage, eq. 19 as printed.
    n_sub : int
        Plant integration substeps per control period (hardware model).
    rate : float
        Control and logging rate [Hz].
    progress : bool
        Show a tqdm progress bar.
    workers : int
        Processes to split the batch over (each steps its share of the runs as
        arrays, writing into shared memory). Plant, sensors and controller give
        identical bytes for any number of workers, since a run's arithmetic does
        not depend on its batch; an estimator's BLAS products may differ in the
        last bits (~1e-15).
    engine : {"auto", "compiled", "numpy"}
        :data:`ENGINES`. ``compiled`` runs the time loop in the numba kernel (:mod:`aero2sim.kernel`;
        compiled once per machine, then loaded from numba's on-disk cache) and refuses what it cannot
        run (an online estimator, a controller of another class); ``numpy`` runs the reference loop.
        Both give the same records: bit for bit (with Dahl friction within 1e-12, since numpy's and
        libm's ``exp`` may differ in the last bit; ``docs/performance.md``).

    Returns
    -------
    SimulationResult
        Signals (runs, T, S) with ``T = round(duration * rate)``, a view of a (runs, S, T) array
        (:func:`signal_buffer`: each signal of a run contiguous in time).
    """
    if isinstance(scenarios, Scenario):
        scenarios = [scenarios]
    scenarios = list(scenarios)
    if not scenarios:
        raise ParameterError("scenarios must hold at least one Scenario")
    check_option("model", model, MODELS)
    durations = {sc.duration for sc in scenarios}
    if len(durations) != 1:
        raise ParameterError(f"all scenarios of a batch must share one duration; got {sorted(durations)}")
    if accommodate and estimator is None:
        raise ParameterError("accommodate=True needs an estimator")
    if detector is not None and estimator is None:
        raise ParameterError("a detector needs an estimator (it decides on the estimates)")
    check_option("accommodation", accommodation, ACCOMMODATION_SPACES)
    check_option("engine", engine, ENGINES)
    n = len(scenarios)
    workers = int(workers)
    if workers < 1:
        raise ParameterError(f"workers must be at least 1; got {workers}")
    if workers > 1 and n > 1:
        return simulate_parallel(
            scenarios,
            min(workers, n),
            dict(
                model=model,
                controller=controller,
                params=params,
                saturate=saturate,
                estimator=estimator,
                detector=detector,
                accommodate=accommodate,
                gamma_cap=gamma_cap,
                accommodation=accommodation,
                n_sub=n_sub,
                rate=rate,
                engine=engine,
            ),
        )
    dt = 1.0 / rate
    T = int(round(scenarios[0].duration * rate))
    t = np.arange(T) * dt
    base = params or HardwareParams()
    v_max = base.v_max if saturate else None
    rngs = [np.random.default_rng(sc.seed) for sc in scenarios]

    # ---- per-run setup (all random draws in a fixed order per run) ----
    run_params, factors, breaks, ref = [], [], [], np.empty((n, T, 2))
    phase, enc_off, rotor0 = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    res = base.encoder_resolution
    x0 = np.zeros((n, 4))
    for i, (sc, rng) in enumerate(zip(scenarios, rngs)):
        p, f = vary_params(base.replace(**sc.rig) if sc.rig else base, sc.variation, rng)
        p = p.replace(residual_imbalance=p.residual_imbalance * rng.uniform(0.5, 1.5))
        phase[i] = rng.uniform(0, 2 * np.pi, 2)
        enc_off[i] = rng.uniform(0, 1, 2) * res
        rotor0[i] = rng.uniform(0, 2 * np.pi, 2)
        ref[i] = reference_signal(sc, t, rng)
        run_params.append(p)
        factors.append(f)
        breaks.append(
            tuple(
                blade_break_effects(broken_blade_indices(sc.blades[m], sc.pattern, p.n_blades), sc.break_fraction, p)
                for m in range(2)
            )
        )
        if sc.initial is not None:
            x0[i] = sc.initial
        elif sc.reference == "freedecay":
            x0[i, 0] = 0.35
    gust = None  # disturbance torques and LOE fault activation, run-major (runs, T, 2), computed once
    if any(sc.gust > 0 for sc in scenarios):
        gust = np.stack(
            [_ou(rng, T, dt, sc.gust) if sc.gust > 0 else np.zeros((T, 2)) for sc, rng in zip(scenarios, rngs)]
        )
    gam = np.zeros((n, T, 2))
    for i, sc in enumerate(scenarios):
        if any(g != 0.0 for g in sc.gamma):  # else gamma * activation is +0.0 throughout (gamma >= 0): as laid
            act = loe_profile(t, sc.onset, sc.profile, sc.ramp, sc.period, sc.duty)
            gam[i] = np.asarray(sc.gamma)[None, :] * act[:, None]

    # ---- plant, sensors, controller ----
    if model == "hardware":
        plant = HardwarePlant(run_params, breaks, phase, dt=dt, n_sub=n_sub)
        plant.set_rotor_angles(rotor0)
        sensors = EncoderTach(n, res, enc_off, fc=base.tach_cutoff, dt=dt)
    else:
        if model == "paper":
            A0, B0 = PUBLISHED_A, PUBLISHED_B
        else:
            A0, B0 = table1_matrices()[:2]
        AB = [scale_body(A0, B0, f) for f in factors]  # paper-type models: the rows the factors touch
        plant = PaperPlant(n, np.stack([a for a, _ in AB]), np.stack([b for _, b in AB]), dt=dt)
        sensors = EncoderTach(n, exact=True)
    plant.set_state(x0)
    open_loop = np.array([sc.reference == "freedecay" for sc in scenarios])
    ctrl = make_controller(controller, dt=dt, v_max=v_max) if isinstance(controller, str) else controller
    controller = ctrl.kind
    ctrl.reset(n)
    if estimator is not None:
        estimator.reset(n)
    if detector is not None:
        detector.reset(n)
    acc_actuator = getattr(estimator, "actuator", None) if accommodation == "thrust" else None

    # in-loop sensor faults (on the measured states); others are applied after the loop
    loop_faults = [
        (i, STATE.index(sf.signal), sf)
        for i, sc in enumerate(scenarios)
        for sf in sc.sensor_faults
        if sf.signal in STATE
    ]

    hw = model == "hardware"
    names = list(LOGGED_HARDWARE if hw else LOGGED_PAPER)
    names += ["gamma0", "gamma1"] if estimator is not None else []
    names += ["detected"] if detector is not None else []
    shape = (n, T, len(names))
    if _signals_out is not None and _signals_out.shape != shape:
        raise ParameterError(f"_signals_out must have shape {shape}; got {_signals_out.shape}")
    signals = signal_buffer(shape) if _signals_out is None else _signals_out
    if _use_kernel(engine, ctrl, estimator):
        from .kernel.pack import run_compiled

        truth = run_compiled(
            plant, sensors, ctrl, base, scenarios, rngs, x0, ref, gam, gust, open_loop, t, dt, loop_faults, signals
        )
    else:
        truth = _numpy_loop(
            plant, sensors, ctrl, estimator, detector, accommodate, gamma_cap, acc_actuator, v_max,
            base, scenarios, rngs, loop_faults, ref, gam, gust, open_loop, t, dt, progress, signals,
        )  # fmt: skip
    # sensor faults on logged-only signals
    for i, sc in enumerate(scenarios):
        for sf in sc.sensor_faults:
            if sf.signal not in STATE:
                if sf.signal not in names:
                    raise ParameterError(f"sensor fault on {sf.signal!r}, which model {model!r} does not log")
                j = names.index(sf.signal)
                signals[i, :, j] = sf.apply(signals[i, :, j], t, rngs[i])

    meta, labels = [], []
    for i, sc in enumerate(scenarios):
        meta.append(
            {
                "seed": int(sc.seed),
                "scenario": sc.name,
                "model": model,
                "controller": "off" if open_loop[i] else controller,
                "reference": sc.reference,
                **({"rig": dict(sc.rig)} if sc.rig else {}),
                "variation": factors[i],
                "noise": sc.noise,
                "gust": sc.gust,
                "accommodation": bool(accommodate),
                "n_sub": int(n_sub),
                "saturate": bool(saturate),
                **({"accommodation_space": accommodation} if accommodate else {}),
                "blade_effects": [b.to_dict() for b in breaks[i]] if hw else None,
            }
        )
        labels.append(_labels(sc, tuple(b.gamma for b in breaks[i]) if hw else (0.0, 0.0)))
        if not hw and any(sc.blades):
            log.warning("model %r has no blade-break physics; run %d's blades are labels only", model, i)
    return SimulationResult(
        t=t, signals=signals, names=tuple(names), sample_rate=float(rate), meta=meta, labels=labels, truth=truth
    )


def signal_buffer(shape, buffer=None) -> np.ndarray:
    """An empty signals array of ``shape`` (runs, T, S) laid out as (runs, S, T): each signal of a run is
    contiguous in time, so a run's table (one column per signal) is a copy of one block, and its
    columns are views (``buffer``: memory to lay it in, e.g. a shared mapping; default: new)."""
    n, T, S = shape
    flat = np.empty(n * S * T) if buffer is None else np.frombuffer(buffer, dtype=float, count=n * S * T)
    return flat.reshape(n, S, T).transpose(0, 2, 1)


def _numpy_loop(
    plant, sensors, ctrl, estimator, detector, accommodate, gamma_cap, acc_actuator, v_max,
    base, scenarios, rngs, loop_faults, ref, gam_rm, gust_rm, open_loop, t, dt, progress, signals,
):  # fmt: skip
    """The reference time loop (numpy, batched over runs) and the logged signals computed after it.

    Fills ``signals`` (runs, T, S) in place and returns the truth records; arguments as
    :func:`simulate` builds them (``gam_rm``, ``gust_rm`` run-major (runs, T, 2)).
    """
    # ---- records (time-major in the loop: contiguous writes) ----
    n, T = gam_rm.shape[:2]
    hw = isinstance(plant, HardwarePlant)
    gam = gam_rm.transpose(1, 0, 2)  # (T, runs, 2) views
    gust = None if gust_rm is None else gust_rm.transpose(1, 0, 2)
    Y = np.empty((T, n, 4))
    U = np.empty((T, n, 2))
    GH = np.empty((T, n, 2)) if estimator is not None else None
    DET = np.zeros((T, n, 1)) if detector is not None else None
    XR = np.empty((T, n, 10 if hw else 4))  # true state: q, w (, om, phi, Dahl z)
    ref_tm = np.ascontiguousarray(ref.transpose(1, 0, 2))  # (T, runs, 2)
    u_prev = np.zeros((n, 2))
    steps = range(T)
    if progress:
        from tqdm.auto import tqdm

        steps = tqdm(steps, total=T, unit="step", desc=f"simulating {n} run(s)", leave=False)
    zero_u = np.zeros((n, 2))
    any_open = bool(open_loop.any())
    for k in steps:
        if hw:
            xr = XR[k]
            xr[:, 0:2], xr[:, 2:4], xr[:, 4:6], xr[:, 6:8], xr[:, 8:10] = plant.q, plant.w, plant.om, plant.phi, plant.z
            y = sensors.measure(plant.q, plant.w)
        else:
            XR[k] = plant.x
            y = sensors.measure(plant.x[:, :2], plant.x[:, 2:])
        for i, j, sf in loop_faults:
            y[i, j] = sf.sample(y[i, j], t[k], dt, rngs[i], Y[:k, i, j])
        Y[k] = y
        u = ctrl.step(ref_tm[k], y)
        if estimator is not None:
            gh = estimator.step(u_prev, y)
            GH[k] = gh
            if detector is not None:
                DET[k, :, 0] = np.any(detector.step(gh, getattr(estimator, "weight_", None)), axis=1)
            if accommodate:
                u = _accommodate(u, gh, v_max, gamma_cap, acc_actuator)
        if any_open:
            u = np.where(open_loop[:, None], zero_u, u)
        U[k] = u
        u_prev = u
        plant.step(u, gam[k], None if gust is None else gust[k])

    # ---- logged signals: computed in time blocks (small temporaries), stored run-major ----
    # truth as run-major views of the time-major records (no copies)
    truth = {"gamma": gam_rm, "states": XR.transpose(1, 0, 2)[..., :4]}
    if hw:
        truth["speed"] = XR.transpose(1, 0, 2)[..., 4:6]
        noise = np.array([sc.noise for sc in scenarios])[:, None]
        menc = np.stack([rng.uniform(0, 2 * np.pi / base.motor_counts, 2) for rng in rngs])
        tach = MotorTach(n, base.motor_counts, menc, dt, base.tach_cutoff)
    for k0 in range(0, T, _BLOCK):
        b = slice(k0, min(T, k0 + _BLOCK))
        parts = [Y[b], ref_tm[b], U[b]]
        if hw:
            xr = XR[b]
            q, w, om, phi, z = xr[..., 0:2], xr[..., 2:4], xr[..., 4:6], xr[..., 6:8], xr[..., 8:10]
            dw, current, f1p = plant.record_signals(q, w, om, phi, U[b], gam[b], None if gust is None else gust[b], z)
            tb = q.shape[0]
            # per-run noise streams, (tb, runs, 8): current (2), accel (3), gyro (3)
            z = np.stack([rng.standard_normal((tb, 8), dtype=np.float32) for rng in rngs], 1)
            angle, speed = tach.step(phi)
            cur = current + z[..., 0:2] * (base.current_noise * noise)
            acc, gyro = imu_channels(
                q, w, dw, f1p, base, z[..., 2:5] * (base.accel_noise * noise), z[..., 5:8] * (base.gyro_noise * noise)
            )
            parts += [speed, cur, angle, acc, gyro]
        if GH is not None:
            parts.append(GH[b])
        if DET is not None:
            parts.append(DET[b])
        signals[:, b] = np.concatenate(parts, -1).transpose(1, 0, 2)
    return truth


def _use_kernel(engine: str, ctrl, estimator) -> bool:
    """Whether the time loop runs compiled; ``engine="compiled"`` raises where it cannot."""
    if engine == "numpy":
        return False
    from .kernel import available, unsupported

    why = unsupported(ctrl, estimator) or (None if available() else "numba is not installed")
    if why is None:
        return True
    if engine == "compiled":
        raise ParameterError(f"engine='compiled' cannot run this batch: {why}")
    log.debug("numpy loop: %s", why)
    return False
