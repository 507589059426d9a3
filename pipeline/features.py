"""Features of a logged run for fault diagnosis: one row of numbers per :class:`~pipeline.run.Run`.

Groups (``docs/features.md`` has every formula and why):

* **time response** per axis, from the reference steps (:mod:`pipeline.metrics`,
  the paper's Tables 2-5): rise time [s], overshoot [%], steady-state error [%],
  steady-state SD of the angle [rad] and of the axis' voltage [V]; RMS tracking error [rad];
* **commands**: mean, SD and saturated fraction of each voltage [V, -, -];
* **spectral**: frequency of the tracking error's spectral peak per axis [rad/s]
  (the closed-loop counterpart of the paper's Table 6 natural frequency);
* **motors**: mean rotor speed [rad/s] and current [A] where logged;
* **rotor-harmonic vibration** (order tracking, :mod:`pipeline.vibration`): amplitude of
  the accelerometer and gyro at orders 1 and 2 of each rotor [m/s^2, rad/s] — a broken
  blade unbalances its rotor at once per revolution (1P);
* **estimator**: the augmented-state Kalman estimate of each rotor's loss of
  effectiveness (:func:`pipeline.diagnosis.diagnose_run`): median and 90th percentile
  after the warm-up, and the detector's decision.

A feature whose signal a log lacks is NaN (a plain Quanser log has no motor or IMU
topics); :func:`feature_table` says what was missing. Labels (when the run carries
them) go in ``label_*`` columns beside the features.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable

import numpy as np
import pandas as pd
from scipy.signal import welch

from aero2sim.params import HardwareParams

from .errors import InputError
from .metrics import step_metrics, summarise_steps
from .run import Run
from .signals import REQUIRED_SIGNALS
from .vibration import order_amplitude

__all__ = ["FEATURE_VERSION", "LABEL_COLUMNS", "feature_names", "run_features", "feature_table",
           "feature_table_of_files", "label_columns"]

log = logging.getLogger("pipeline")

#: Bumped whenever a feature's definition changes (stored in the table's metadata).
FEATURE_VERSION = 2
#: Label columns of a feature table (from :class:`~pipeline.run.FaultLabels`).
LABEL_COLUMNS = ("label_location", "label_blades0", "label_blades1", "label_gamma0", "label_gamma1")

_AXES = (("pitch", "voltage0"), ("yaw", "voltage1"))
_STEP_KEYS = ("rise_time", "overshoot", "sse", "sd", "voltage_sd")
_ACCEL = ("accel_x", "accel_y", "accel_z")
_GYRO = ("gyro_x", "gyro_y", "gyro_z")
#: Band searched for the tracking error's spectral peak [Hz] (above drifts, below the rotors).
SPECTRAL_BAND = (0.05, 3.0)
#: An axis whose angle spans less than this [rad] (a few encoder counts) did not move: no spectral feature.
MIN_MOTION = 0.005


def feature_names() -> list[str]:
    """Every feature column, in table order."""
    names = []
    for ax, _ in _AXES:
        names += [f"{ax}_{k}" for k in _STEP_KEYS] + [f"{ax}_steps", f"{ax}_track_rms", f"{ax}_peak_freq"]
    names += ["pitch_free_omega_n", "pitch_free_zeta"]
    for m in range(2):
        names += [f"voltage{m}_mean", f"voltage{m}_sd", f"voltage{m}_saturated"]
    for m in range(2):
        names += [f"speed{m}_mean", f"current{m}_mean"]
    for m in range(2):
        names += [f"rotor{m}_1p_accel", f"rotor{m}_2p_accel", f"rotor{m}_1p_gyro"]
    for m in range(2):
        names += [f"gamma{m}_median", f"gamma{m}_p90", f"detected{m}"]
    return names


def _col(run: Run, name: str) -> np.ndarray | None:
    return run.data[name].to_numpy(dtype=float) if run.has(name) else None


def _peak_frequency(x: np.ndarray, fs: float, band=SPECTRAL_BAND) -> float:
    """Frequency [rad/s] of the largest Welch-PSD peak of ``x`` in ``band`` [Hz] (parabolic interpolation)."""
    x = np.asarray(x, float)
    if x.size < 64 or not np.isfinite(x).all() or np.ptp(x) == 0:
        return float("nan")
    nper = min(x.size, int(round(20.0 * fs)))  # 20 s segments: 0.05 Hz bins
    f, p = welch(x - x.mean(), fs=fs, nperseg=nper, detrend="linear")
    sel = np.flatnonzero((f >= band[0]) & (f <= band[1]))
    if sel.size < 3:
        return float("nan")
    k = sel[np.argmax(p[sel])]
    if 0 < k < f.size - 1 and p[k - 1] > 0 and p[k + 1] > 0 and p[k] > 0:
        a, b, c = np.log(p[k - 1]), np.log(p[k]), np.log(p[k + 1])
        den = a - 2 * b + c
        off = 0.5 * (a - c) / den if den != 0 else 0.0
        fk = f[k] + np.clip(off, -0.5, 0.5) * (f[1] - f[0])
    else:
        fk = f[k]
    return float(2 * np.pi * fk)


def _free_oscillation(y: np.ndarray, fs: float) -> tuple[float, float]:
    """``(omega_n [rad/s], zeta)`` of a free oscillation by the damped-sinusoid fit used in calibration.

    ``aero2sim.identification.measured_natural_frequency`` on the angle resampled to 100 Hz
    (the fit needs no more for oscillations below 2 Hz); NaN if no oscillation stands out.
    """
    from aero2sim.identification import measured_natural_frequency

    m = measured_natural_frequency(y, 1.0 / fs, max_rate=100.0)
    return float(m["omega_n"]), float(m["zeta"])


def run_features(run: Run, *, estimator: bool = True, model: str = "hardware", params: HardwareParams | None = None,
                 steady_window: float = 1.0, skip: float = 1.0, warnings: list | None = None) -> dict[str, float]:
    """Features of one run (see the module docstring); NaN where a signal is missing.

    Parameters
    ----------
    run : Run
        Needs the state and command signals; references, motor and IMU signals are used where present.
    estimator : bool
        Compute the estimator features (the augmented Kalman filter over the whole log).
    model, params
        Plant model of the estimator and, for ``hardware``, the rig's constants (a file from
        ``aero2 calibrate``); the estimate is taken against that model (no healthy baseline), so a
        run faulty from its first sample is seen.
    steady_window : float
        Steady-state window before each reference change [s].
    skip : float
        Start-up time left out of the tracking-error and spectral features [s].
    warnings : list, optional
        Receives the estimator's warnings (e.g. a sign convention that differs from aero2's).

    Returns
    -------
    dict
        ``{feature name: float}`` for every name of :func:`feature_names`.
    """
    run.require(REQUIRED_SIGNALS, "extracting features")
    fs = float(run.meta.sample_rate)
    if not np.isfinite(fs) or fs <= 0:
        raise InputError(f"the log's sample rate is not usable: {run.meta.sample_rate!r}")
    t = run.t
    out = dict.fromkeys(feature_names(), float("nan"))
    after = t - t[0] >= skip
    v_max = (params or HardwareParams()).v_max
    for m in range(2):
        v = _col(run, f"voltage{m}")
        out[f"voltage{m}_mean"] = float(np.mean(v))
        out[f"voltage{m}_sd"] = float(np.std(v))
        out[f"voltage{m}_saturated"] = float(np.mean(np.abs(v) >= 0.98 * v_max))
    refs = {ax: _col(run, f"{ax}_ref") for ax, _ in _AXES}
    for j, (ax, volt) in enumerate(_AXES):
        y = _col(run, ax)
        ref = refs[ax]
        if ref is not None:
            err = y - ref
        else:  # no reference logged: the deviation from the mean angle
            err = y - (np.mean(y[after]) if after.any() else np.mean(y))
        if ref is not None:
            other = refs[_AXES[1 - j][0]]
            recs = step_metrics(t, y, ref, other_ref=other, voltage=_col(run, volt), window=steady_window)
            summ = summarise_steps(recs)
            for k in _STEP_KEYS:
                out[f"{ax}_{k}"] = summ[k]
            out[f"{ax}_steps"] = float(summ["steps"])
            out[f"{ax}_track_rms"] = float(np.sqrt(np.mean(err[after] ** 2))) if after.any() else float("nan")
        if np.ptp(y) >= MIN_MOTION:  # an axis that never moved (locked) has no spectrum to speak of
            out[f"{ax}_peak_freq"] = _peak_frequency(err[after], fs)
        open_loop = ref is None or run.meta.controller == "off"
        if ax == "pitch" and open_loop and np.ptp(y) >= MIN_MOTION and after.sum() > 2 * fs:
            # open loop (no reference): natural frequency and damping of the free pitch oscillation
            out["pitch_free_omega_n"], out["pitch_free_zeta"] = _free_oscillation(y[after], fs)
    for m in range(2):
        for k in ("speed", "current"):
            x = _col(run, f"{k}{m}")
            if x is not None and np.isfinite(x).all():
                out[f"{k}{m}_mean"] = float(np.mean(np.abs(x[after]))) if after.any() else float("nan")
        ang = _col(run, f"angle{m}")
        if ang is None:
            continue
        for name, chans, order in ((f"rotor{m}_1p_accel", _ACCEL, 1.0), (f"rotor{m}_2p_accel", _ACCEL, 2.0),
                                   (f"rotor{m}_1p_gyro", _GYRO, 1.0)):
            amps = [order_amplitude(ang, _col(run, c), order=order, fs=fs) for c in chans if run.has(c)]
            if amps and np.isfinite(amps).all():
                out[name] = float(np.sqrt(np.sum(np.square(amps))))
    if estimator:
        from .diagnosis import diagnose_run

        diag, notes = diagnose_run(run, model=model, params=params, baseline="none")
        if warnings is not None:
            warnings.extend(notes["warnings"])
        keep = diag.t - diag.t[0] >= diag.warmup
        for m in range(2):
            if m in notes["undriven"]:
                continue
            g = diag.gamma_hat[0, keep, m] if keep.any() else diag.gamma_hat[0, :, m]
            out[f"gamma{m}_median"] = float(np.median(g))
            out[f"gamma{m}_p90"] = float(np.percentile(g, 90))
            out[f"detected{m}"] = float(bool(diag.detection.detected[0, m]))
    return out


def label_columns(run: Run) -> dict:
    """``label_*`` values of a run's fault labels."""
    lab = run.labels
    return {"label_location": lab.location, "label_blades0": int(lab.blades[0]), "label_blades1": int(lab.blades[1]),
            "label_gamma0": float(lab.gamma[0]), "label_gamma1": float(lab.gamma[1])}


def _row(run: Run, kw: dict) -> tuple[dict, list, list]:
    """Features and labels of one run, the signal groups it lacks, the estimator's warnings."""
    notes: list = []
    row = run_features(run, warnings=notes, **kw)
    row.update(label_columns(run))
    gone = [g for g, sig in (("reference", ("pitch_ref", "yaw_ref")), ("motor", ("angle0", "angle1")),
                             ("imu", _ACCEL + _GYRO)) if not run.has(*sig)]
    return row, gone, notes


def _assemble(names: list, results: Iterable) -> pd.DataFrame:
    rows, missing, warned = [], {}, {}
    for name, (row, gone, notes) in zip(names, results, strict=True):
        rows.append(row)
        if gone:
            missing[name] = gone
        if notes:
            warned[name] = notes
    cols = feature_names() + list(LABEL_COLUMNS)
    df = pd.DataFrame(rows, index=pd.Index(names, name="run"), columns=cols)
    df.attrs = {"feature_version": FEATURE_VERSION, "missing": missing, "warnings": warned}
    return df


def _progress(it, total: int, on: bool):
    if not on:
        return it
    from tqdm import tqdm

    return tqdm(it, desc="features", unit="run", leave=False, total=total, disable=None)


def feature_table(runs: Iterable[Run], names: Iterable[str] | None = None, *, progress: bool = False,
                  **kw) -> pd.DataFrame:
    """Feature table: one row per run (index ``run``), feature columns then ``label_*`` columns.

    ``names``: one per run (default ``run0, run1, ...``; with names, ``runs`` may be an iterator, consumed
    one run at a time); ``kw`` go to :func:`run_features`.
    The table's ``attrs`` hold the feature version and, per run, the signal groups that were missing
    and the estimator's warnings.
    """
    runs = list(runs) if names is None else runs  # with names, runs may be a generator (read one at a time)
    names = [f"run{i}" for i in range(len(runs))] if names is None else list(names)
    if len(set(names)) != len(names):
        raise InputError("run names must be unique")
    it = _progress(iter(runs), len(names), progress)
    return _assemble(names, (_row(run, kw) for run in it))


def _file_row(job):
    path, mapping, kw = job
    from .logs import read_run

    return _row(read_run(path, mapping), kw)


def feature_table_of_files(paths, names, *, mapping=None, workers: int = 1, progress: bool = False,
                           **kw) -> pd.DataFrame:
    """:func:`feature_table` of log files, each read and processed by one of ``workers`` processes.

    Rows keep the order of ``paths``; an unreadable log raises its error as in one process.
    """
    paths, names = list(paths), list(names)
    if len(paths) != len(names):
        raise InputError(f"{len(names)} names for {len(paths)} logs")
    if len(set(names)) != len(names):
        raise InputError("run names must be unique")
    jobs = [(p, mapping, kw) for p in paths]
    if workers <= 1 or len(paths) < 2:
        return _assemble(names, _progress(map(_file_row, jobs), len(jobs), progress))
    import multiprocessing as mp

    with mp.get_context("fork").Pool(min(workers, len(paths))) as pool:
        return _assemble(names, _progress(pool.imap(_file_row, jobs), len(jobs), progress))
