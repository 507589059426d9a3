"""Features of stretches of one log: the whole log and its windows, with one pass of the slow parts.

:func:`segment_features` computes every feature of :func:`~pipeline.features.table.feature_names`
for any number of stretches ``[t0, t1)`` of a :class:`~pipeline.run.Run`: the estimator runs once
over the whole log and each stretch summarises its estimates; the model-based fits
(:class:`~pipeline.features.balance.BalanceSignals`) filter the whole log once and fit each
stretch; the rest is computed on the stretch itself. :func:`window_bounds` cuts a log into
windows. ``docs/features.md`` has every formula.
"""

from __future__ import annotations

import numpy as np

from aero2sim.params import G, HardwareParams

from ..errors import InputError
from ..run import Run
from ..signals import IMU_SIGNALS, REQUIRED_SIGNALS, signal
from ._filters import zero_phase
from .balance import SATURATED, BalanceSignals
from .change import largest_rise, weighted_rise
from .consistency import KINEMATIC_PAIRS, kinematic_residual, residual_features, step_either_way
from .spectral import MIN_MOTION, free_oscillation, peak_frequency
from .time_response import STEP_METRICS, step_metrics, summarise_steps
from .vibration import fit_coefficient, imbalance_blade, order_amplitude, rotor_imbalance, synchronous_regressors

__all__ = ["AXES", "BALANCE_SOURCES", "CONSISTENCY_NAMES", "window_bounds", "segment_features"]

#: Axes and the voltage that drives each: pitch with voltage0 (motor 0), yaw with voltage1 (motor 1).
AXES = (("pitch", "voltage0"), ("yaw", "voltage1"))
#: Rotor speeds of the torque balance: ``v`` modelled from the command, ``w`` logged.
BALANCE_SOURCES = ("v", "w")
_ACCEL = tuple(n for n in IMU_SIGNALS if signal(n).dimension == "accel")  # accel_x, accel_y, accel_z
_GYRO = tuple(n for n in IMU_SIGNALS if signal(n).dimension == "rate")  # gyro_x, gyro_y, gyro_z


def window_bounds(duration: float, window: float) -> list[tuple[float, float]]:
    """Back-to-back windows ``[k w, (k + 1) w)`` [s from the log's start] that fit in ``duration`` [s].

    A log shorter than one window has none; a tail shorter than a window is left out.
    """
    if not (np.isfinite(window) and window > 0):
        raise InputError(f"window must be a positive number of seconds; got {window!r}")
    n = int(np.floor(duration / window + 1e-9))
    return [(k * window, (k + 1) * window) for k in range(n)]


def _col(run: Run, name: str) -> np.ndarray | None:
    return run.data[name].to_numpy(dtype=float) if run.has(name) else None


def _command_features(v: dict, sl: slice, v_max: float) -> dict[str, float]:
    """Mean, SD [V] and saturated fraction of each motor voltage."""
    out = {}
    for m in range(2):
        x = v[m][sl]
        out[f"voltage{m}_mean"] = float(np.mean(x))
        out[f"voltage{m}_sd"] = float(np.std(x))
        out[f"voltage{m}_saturated"] = float(np.mean(np.abs(x) >= SATURATED * v_max))
    return out


def _axis_features(run: Run, j: int, sl: slice, after: np.ndarray, fs: float, steady_window: float) -> dict:
    """Step metrics, RMS tracking error, spectral peak (and the free oscillation) of axis ``j`` on ``sl``."""
    out = {}
    ax, volt = AXES[j]
    t = run.t[sl]
    y = _col(run, ax)[sl]
    ref = _col(run, f"{ax}_ref")
    ref = None if ref is None else ref[sl]
    if ref is not None:
        err = y - ref
    else:  # no reference logged: the deviation from the mean angle
        err = y - (np.mean(y[after]) if after.any() else np.mean(y))
    if ref is not None:
        other = _col(run, f"{AXES[1 - j][0]}_ref")
        recs = step_metrics(
            t, y, ref, other_ref=None if other is None else other[sl], voltage=_col(run, volt)[sl], window=steady_window
        )
        summ = summarise_steps(recs)
        for k in STEP_METRICS:
            out[f"{ax}_{k}"] = summ[k]
        out[f"{ax}_steps"] = float(summ["steps"])
        out[f"{ax}_track_rms"] = float(np.sqrt(np.mean(err[after] ** 2))) if after.any() else float("nan")
    if np.ptp(y) >= MIN_MOTION:  # an axis that never moved (locked) has no spectrum to speak of
        out[f"{ax}_peak_freq"] = peak_frequency(err[after], fs)
    open_loop = ref is None or run.meta.controller == "off"
    if ax == "pitch" and open_loop and np.ptp(y) >= MIN_MOTION and after.sum() > 2 * fs:
        # open loop (no reference): natural frequency and damping of the free pitch oscillation
        out["pitch_free_omega_n"], out["pitch_free_zeta"] = free_oscillation(y[after], fs)
    return out


def _motor_features(run: Run, m: int, sl: slice, after: np.ndarray) -> dict[str, float]:
    """Mean absolute rotor speed [rad/s] and current [A] of motor ``m`` after the start-up, where logged."""
    out = {}
    for k in ("speed", "current"):
        x = _col(run, f"{k}{m}")
        if x is not None and np.isfinite(x).all():
            out[f"{k}{m}_mean"] = float(np.mean(np.abs(x[sl][after]))) if after.any() else float("nan")
    return out


class _Vibration:
    """The whole log's IMU, high-passed once, and each rotor's synchronous regressors."""

    HIGHPASS = 2.0  # [Hz], as order_spectrum's default

    def __init__(self, run: Run, fs: float, orders: bool = True):
        self.fs, self.orders = fs, orders
        self.imu = {c: zero_phase(_col(run, c), "highpass", self.HIGHPASS, fs) for c in _ACCEL + _GYRO if run.has(c)}
        self.angle, self.reg = {}, {}
        for m in range(2):
            ang = _col(run, f"angle{m}")
            if ang is None:
                continue
            speed = _col(run, f"speed{m}")
            if speed is None:  # no tachometer: the encoder's own rate
                speed = np.gradient(np.unwrap(ang), 1.0 / fs)
            self.angle[m] = ang
            self.reg[m] = synchronous_regressors(ang, speed)

    def features(self, m: int, sl: slice, p: HardwareParams) -> dict[str, float]:
        """Order-1/2 amplitudes of the IMU against rotor ``m`` and its imbalance (magnitude, blade), where logged."""
        out = {}
        if m not in self.angle:
            return out
        ang = self.angle[m][sl]
        orders = (
            (f"rotor{m}_1p_accel", _ACCEL, 1.0),
            (f"rotor{m}_2p_accel", _ACCEL, 2.0),
            (f"rotor{m}_1p_gyro", _GYRO, 1.0),
        )
        for name, chans, order in orders if self.orders else ():
            amps = [order_amplitude(ang, self.imu[c][sl], order=order) for c in chans if c in self.imu]
            if amps and np.isfinite(amps).all():
                out[name] = float(np.sqrt(np.sum(np.square(amps))))
        c, s, turned = (r[sl] for r in self.reg[m])
        coef = {a: fit_coefficient(c, s, turned, self.imu[a][sl]) for a in _ACCEL if a in self.imu}
        U = rotor_imbalance(coef, m, p)
        if np.isfinite(U):
            out[f"rotor{m}_imbalance"] = float(abs(U))
            out[f"rotor{m}_imbalance_blade"] = float(imbalance_blade(U, p.n_blades))
        return out


def _balance_features(sig: BalanceSignals, sl: slice) -> dict[str, float]:
    """Torque balance per speed source and motor drive per motor (:mod:`pipeline.features.balance`)."""
    out = {}
    for src in BALANCE_SOURCES:
        for k, v in sig.torque_balance(sl, src).items():
            out[f"balance_{src}_{k}"] = v
    for m in range(2):
        for k, v in sig.drive(sl, m).items():
            out[f"motor{m}_{k}"] = v
    return out


#: Range of the rotor-inertia scale the estimator takes from a log's motor fit (:func:`logged_rotor_inertia`).
ROTOR_INERTIA_RANGE = (0.5, 8.0)


def logged_rotor_inertia(sig: BalanceSignals | None) -> tuple[float, float]:
    """Each motor's ``Jr`` over nominal, fitted to the whole log's speed and current (the motor drive fit,
    :func:`~pipeline.features.balance.motor_drive`), clipped to :data:`ROTOR_INERTIA_RANGE`; 1 where the log has
    no speed or current, or the fit is undetermined (a rotor that barely turned).

    Why: against the nominal model the estimator takes a rotor 2-4x slower than the default for lost thrust
    while it accelerates (docs/features.md, *Estimator*); with the speed logged its lag is known."""
    if sig is None:
        return (1.0, 1.0)
    lo, hi = ROTOR_INERTIA_RANGE
    out = []
    for m in range(2):
        s = sig.drive(slice(None), m)["inertia"]
        out.append(float(np.clip(s, lo, hi)) if np.isfinite(s) and s > 0 else 1.0)
    return (out[0], out[1])


def _estimator(run: Run, model: str, params, warnings: list | None, rotor_inertia=(1.0, 1.0)):
    from aero2sim.estimation import HealthyReference

    from ..diagnosis import diagnose_run

    ref = HealthyReference(rotor_inertia=tuple(rotor_inertia)) if model == "hardware" else None
    rd = diagnose_run(run, model=model, params=params, baseline="none", reference=ref)
    if warnings is not None:
        warnings.extend(rd.warnings)
    diag = rd.diagnosis
    det = diag.detection
    # when each motor was first detected [s from the log's start] (inf: never)
    first = np.where(det.detected[0], np.nan_to_num(det.detection_time[0] - diag.t[0], nan=0.0), np.inf)
    return diag.gamma_hat[0], first, diag.t - diag.t[0] >= diag.warmup, diag.warmup, rd.undriven, diag.gamma_std[0]


def _settled(t: np.ndarray, after: np.ndarray, warmup: float, what: str, notes: list | None) -> np.ndarray:
    """The samples of a stretch past the warm-up: ``after``, or, where the stretch ends inside the warm-up,
    its second half (a shorter warm-up: half the stretch, so its statistics still leave the start out).

    ``t`` [s from the log's start] and ``after`` (bool) are the stretch's; ``warmup`` [s] and ``what``
    (e.g. ``"the start-up"``) name the warm-up in the note that ``notes`` receives when it is shortened.
    """
    if after.any() or t.size == 0:
        return after
    half = t[0] + 0.5 * (t[-1] - t[0])
    if notes is not None:
        notes.append(
            f"the stretch {t[0]:.2f}-{t[-1]:.2f} s ends inside {what} ({warmup:g} s) its statistics leave out: "
            f"taken over its second half instead (from {half:.2f} s), part of the start-up included"
        )
    return t >= half


#: Names of the sensor-consistency features (:mod:`pipeline.features.consistency`), in table order.
CONSISTENCY_NAMES = (
    [f"{k}_{s}" for k in KINEMATIC_PAIRS for s in ("step", "drift", "peak")]
    + [f"motor{m}_elec_step" for m in range(2)]
    + [f"{a}_step" for a in ("accel_x", "accel_y", "accel_z")]
)
_CONSISTENCY = frozenset(CONSISTENCY_NAMES)
_MIN_SPEED = 5.0  # [rad/s]: below it a rotor's electrical fit is left out (the brushes' dead band)


class _Consistency:
    """The whole log's redundant pairs, prepared once (angles unwrapped, gyro over cos pitch)."""

    def __init__(self, run: Run, fs: float, p: HardwareParams):
        self.fs, self.p, self.pairs = fs, p, {}
        res = p.encoder_resolution
        rotor = 2 * np.pi / p.motor_counts
        #: each pair's angle resolution [rad]: the yaw encoder also for the gyro's pair
        self.quantum = {
            "pitch_kin": res[0],
            "yaw_kin": res[1],
            "gyro_z_kin": res[1],
            "rotor0_kin": rotor,
            "rotor1_kin": rotor,
        }
        cos_pitch = np.cos(_col(run, "pitch"))
        for k, (rate, ang) in KINEMATIC_PAIRS.items():
            if not run.has(rate, ang):
                continue
            r, a = _col(run, rate), _col(run, ang)
            if ang.startswith("angle"):
                a = np.unwrap(a)
            if rate == "gyro_z":
                r = r / np.where(np.abs(cos_pitch) > 0.2, cos_pitch, np.nan)
            if np.isfinite(r).all() and np.isfinite(a).all():
                self.pairs[k] = (r, a)
        self.elec = {}
        for m in range(2):
            if run.has(f"current{m}", f"speed{m}"):
                v = np.clip(_col(run, f"voltage{m}"), -p.v_max, p.v_max)
                self.elec[m] = (v, _col(run, f"current{m}"), _col(run, f"speed{m}"))
        self.accel = {}
        if run.has("accel_x", "accel_y", "accel_z"):
            th = _col(run, "pitch")
            grav = {"accel_x": G * np.sin(th), "accel_y": 0.0, "accel_z": G * np.cos(th)}
            self.accel = {a: _col(run, a) - grav[a] for a in grav}

    def features(self, sl: slice) -> dict[str, float]:
        out = {}
        for k, (r, a) in self.pairs.items():
            e = kinematic_residual(r[sl], a[sl], self.fs)
            out.update(residual_features(k, e, self.fs, quantum=self.quantum[k]))
        for m, (v, i, om) in self.elec.items():
            v, i, om = v[sl], i[sl], om[sl]
            keep = (np.abs(v) < SATURATED * self.p.v_max) & (np.abs(om) > _MIN_SPEED)
            if keep.sum() > 4 * self.fs:
                X = np.stack([i[keep], om[keep], np.ones(int(keep.sum()))], 1)
                beta = np.linalg.lstsq(X, v[keep], rcond=None)[0]
                out[f"motor{m}_elec_step"] = step_either_way(v[keep] - X @ beta, self.fs)
        for a, x in self.accel.items():
            out[f"{a}_step"] = step_either_way(x[sl], self.fs)
        return out


def _groups_wanted(names) -> set[str]:
    """Which groups of (costly) features ``names`` ask for: axis, orders, imbalance, balance, estimator,
    consistency."""
    out = set()
    for n in names:
        if n in _CONSISTENCY:
            out.add("consistency")
        elif n.startswith(("pitch_", "yaw_")):
            out.add("axis")
        elif n.startswith("rotor") and ("_1p_" in n or "_2p_" in n):
            out.add("orders")
        elif n.startswith("rotor") and "imbalance" in n:
            out.add("imbalance")
        elif n.startswith("balance_") or (n.startswith("motor") and n.split("_")[-1] in ("drag", "km", "inertia")):
            out.add("balance")
        elif n.startswith(("gamma", "detected")):
            out.add("estimator")
    return out


def segment_features(
    run: Run,
    bounds=None,
    *,
    names: list[str],
    estimator: bool = True,
    model: str = "hardware",
    params: HardwareParams | None = None,
    steady_window: float = 1.0,
    skip: float = 1.0,
    warnings: list | None = None,
) -> list[dict[str, float]]:
    """Features of stretches of ``run``, one dict per stretch (NaN where a signal is missing).

    Parameters
    ----------
    run : Run
        Needs the state and command signals; references, motor and IMU signals are used where present.
    bounds : list of (float, float), optional
        Stretches ``[t0, t1)`` in seconds from the log's first sample; default the whole log.
    names : list of str
        The features to compute (of :func:`~pipeline.features.table.feature_names`): the keys of every
        dict. Groups none of whose names are asked for are not computed.
    estimator, model, params, steady_window, skip, warnings
        As :func:`~pipeline.features.table.run_features`. ``skip`` [s] leaves the log's first seconds out
        of every stretch's statistics (a stretch that starts later has nothing to skip), and the
        estimator's warm-up is left out of its ``gamma`` statistics; a stretch that ends inside either
        (a log shorter than it) is summarised over its second half instead, and ``warnings`` says so.

    Returns
    -------
    list of dict
    """
    run.require(REQUIRED_SIGNALS, "extracting features")
    fs = float(run.meta.sample_rate)
    if not np.isfinite(fs) or fs <= 0:
        raise InputError(f"the log's sample rate is not usable: {run.meta.sample_rate!r}")
    t = run.t - run.t[0]
    bounds = [(0.0, np.inf)] if bounds is None else list(bounds)
    p = params or HardwareParams()
    after_all = t >= skip
    volts = [_col(run, f"voltage{m}") for m in range(2)]
    logged = lambda names_: run.array(names_) if run.has(*names_) else None  # noqa: E731
    want = _groups_wanted(names)
    motors_logged = run.has("speed0", "speed1", "current0", "current1")
    # the model-based fits' filtered signals: for the torque balance and motor drive, and for the estimator's
    # rotor lag where the speeds and currents are logged
    sig = None
    if "balance" in want or (estimator and "estimator" in want and motors_logged):
        sig = BalanceSignals(
            run.array(["pitch", "yaw"]),
            run.array(["pitch_rate", "yaw_rate"]),
            fs,
            p,
            np.stack(volts, 1),
            speed=logged(["speed0", "speed1"]),
            current=logged(["current0", "current1"]),
        )
    vib = _Vibration(run, fs, orders="orders" in want) if want & {"orders", "imbalance"} else None
    cons = _Consistency(run, fs, p) if "consistency" in want else None
    est = None
    if estimator and "estimator" in want:
        est = _estimator(run, model, params, warnings, logged_rotor_inertia(sig))
    rows = []
    for t0, t1 in bounds:
        i0, i1 = np.searchsorted(t, [t0, t1 - 1e-9])
        sl = slice(int(i0), int(max(i1, i0 + 1)))
        after = _settled(t[sl], after_all[sl], skip, "the start-up", warnings)
        out = dict.fromkeys(names, float("nan"))
        out.update(_command_features(volts, sl, p.v_max))
        if "axis" in want:
            for j in range(len(AXES)):
                out.update(_axis_features(run, j, sl, after, fs, steady_window))
        for m in range(2):
            out.update(_motor_features(run, m, sl, after))
            if vib is not None:
                out.update(vib.features(m, sl, p))
        if "balance" in want:
            out.update(_balance_features(sig, sl))
        if cons is not None:
            out.update(cons.features(sl))
        if est is not None:
            gamma_hat, det_time, warm, warmup, undriven, gamma_std = est
            keep = _settled(t[sl], warm[sl], warmup, "the estimator's warm-up", warnings)
            for m in range(2):
                if m in undriven:
                    continue
                g = gamma_hat[sl, m][keep]
                out[f"gamma{m}_median"] = float(np.median(g))
                out[f"gamma{m}_p90"] = float(np.percentile(g, 90))
                out[f"gamma{m}_rise"] = largest_rise(g, fs)
                out[f"gamma{m}_rise_z"] = weighted_rise(g, gamma_std[sl, m][keep], fs)
                # the detector's decision by the end of the stretch
                out[f"detected{m}"] = float(bool(det_time[m] <= t[sl][-1]))
        rows.append({k: out[k] for k in names})
    return rows
