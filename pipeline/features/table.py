"""The feature table: one row of numbers per :class:`~pipeline.run.Run`, labels kept apart.

Groups (``docs/features.md`` has every formula and why):

* **time response** per axis, from the reference steps (:mod:`pipeline.features.time_response`,
  the paper's Tables 2-5): rise time [s], overshoot [%], steady-state error [%],
  steady-state SD of the angle [rad] and of the axis' voltage [V]; RMS tracking error [rad];
* **commands**: mean, SD and saturated fraction of each voltage [V, -, -];
* **spectral** (:mod:`pipeline.features.spectral`): frequency of the tracking error's spectral
  peak per axis [rad/s] (the closed-loop counterpart of the paper's Table 6 natural frequency),
  and the free pitch oscillation of open-loop runs;
* **motors**: mean rotor speed [rad/s] and current [A] where logged;
* **rotor-harmonic vibration** (order tracking, :mod:`pipeline.features.vibration`): amplitude of
  the accelerometer and gyro at orders 1 and 2 of each rotor [m/s^2, rad/s] — a broken
  blade unbalances its rotor at once per revolution (1P);
* **estimator**: the augmented-state Kalman estimate of each rotor's loss of
  effectiveness (:func:`pipeline.diagnosis.diagnose_run`): median and 90th percentile
  after the warm-up, and the detector's decision.

A feature whose signal a log lacks is NaN (a plain Quanser log has no motor or IMU
topics); :func:`feature_table` says what was missing. Labels (when the run carries
them) go in ``label_*`` columns beside the features; :func:`label_table` gives them alone,
and :class:`~pipeline.features.extractor.FeatureExtractor` the features alone.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from aero2sim.params import HardwareParams

from ..errors import InputError
from ..logs import read_run
from ..run import Run
from ..signals import IMU_SIGNALS, REFERENCE_SIGNALS, REQUIRED_SIGNALS, WRAPPED_SIGNALS, signal
from .spectral import MIN_MOTION, free_oscillation, peak_frequency
from .time_response import STEP_METRICS as _STEP_KEYS
from .time_response import step_metrics, summarise_steps
from .vibration import order_amplitude

__all__ = [
    "FEATURE_VERSION",
    "LABEL_COLUMNS",
    "feature_names",
    "run_features",
    "label_columns",
    "label_table",
    "feature_table",
    "feature_table_of_files",
    "log_names",
]

log = logging.getLogger("pipeline")

#: Bumped whenever a feature's definition changes (stored in the table's metadata).
FEATURE_VERSION = 2
#: Label columns of a feature table (from :class:`~pipeline.run.FaultLabels`).
LABEL_COLUMNS = ("label_location", "label_blades0", "label_blades1", "label_gamma0", "label_gamma1")

_AXES = (("pitch", "voltage0"), ("yaw", "voltage1"))
_ACCEL = tuple(n for n in IMU_SIGNALS if signal(n).dimension == "accel")  # accel_x, accel_y, accel_z
_GYRO = tuple(n for n in IMU_SIGNALS if signal(n).dimension == "rate")  # gyro_x, gyro_y, gyro_z
#: Signal groups whose absence a table lists per run (``attrs["missing"]``): name -> the signals they need.
_GROUPS_NEEDED = (("reference", REFERENCE_SIGNALS), ("motor", WRAPPED_SIGNALS), ("imu", IMU_SIGNALS))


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


def run_features(
    run: Run,
    *,
    estimator: bool = True,
    model: str = "hardware",
    params: HardwareParams | None = None,
    steady_window: float = 1.0,
    skip: float = 1.0,
    warnings: list | None = None,
) -> dict[str, float]:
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
    out.update(_command_features(run, params))
    refs = {ax: _col(run, f"{ax}_ref") for ax, _ in _AXES}
    for j in range(len(_AXES)):
        out.update(_axis_features(run, j, refs, after, fs, steady_window))
    for m in range(2):
        out.update(_motor_features(run, m, after))
        out.update(_vibration_features(run, m, fs))
    if estimator:
        from ..diagnosis import diagnose_run

        rd = diagnose_run(run, model=model, params=params, baseline="none")
        diag = rd.diagnosis
        if warnings is not None:
            warnings.extend(rd.warnings)
        keep = diag.t - diag.t[0] >= diag.warmup
        for m in range(2):
            if m in rd.undriven:
                continue
            g = diag.gamma_hat[0, keep, m] if keep.any() else diag.gamma_hat[0, :, m]
            out[f"gamma{m}_median"] = float(np.median(g))
            out[f"gamma{m}_p90"] = float(np.percentile(g, 90))
            out[f"detected{m}"] = float(bool(diag.detection.detected[0, m]))
    return out


def _command_features(run: Run, params: HardwareParams | None) -> dict[str, float]:
    """Mean, SD [V] and saturated fraction of each motor voltage."""
    out = {}
    v_max = (params or HardwareParams()).v_max
    for m in range(2):
        v = _col(run, f"voltage{m}")
        out[f"voltage{m}_mean"] = float(np.mean(v))
        out[f"voltage{m}_sd"] = float(np.std(v))
        out[f"voltage{m}_saturated"] = float(np.mean(np.abs(v) >= 0.98 * v_max))
    return out


def _axis_features(
    run: Run, j: int, refs: dict, after: np.ndarray, fs: float, steady_window: float
) -> dict[str, float]:
    """Step metrics, RMS tracking error, spectral peak (and the free oscillation) of axis ``j``."""
    out = {}
    ax, volt = _AXES[j]
    t = run.t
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
        out[f"{ax}_peak_freq"] = peak_frequency(err[after], fs)
    open_loop = ref is None or run.meta.controller == "off"
    if ax == "pitch" and open_loop and np.ptp(y) >= MIN_MOTION and after.sum() > 2 * fs:
        # open loop (no reference): natural frequency and damping of the free pitch oscillation
        out["pitch_free_omega_n"], out["pitch_free_zeta"] = free_oscillation(y[after], fs)
    return out


def _motor_features(run: Run, m: int, after: np.ndarray) -> dict[str, float]:
    """Mean absolute rotor speed [rad/s] and current [A] of motor ``m`` after the start-up, where logged."""
    out = {}
    for k in ("speed", "current"):
        x = _col(run, f"{k}{m}")
        if x is not None and np.isfinite(x).all():
            out[f"{k}{m}_mean"] = float(np.mean(np.abs(x[after]))) if after.any() else float("nan")
    return out


def _vibration_features(run: Run, m: int, fs: float) -> dict[str, float]:
    """Order-1 and -2 amplitudes of the IMU against rotor ``m``'s angle (root sum of squares over the axes)."""
    out = {}
    ang = _col(run, f"angle{m}")
    if ang is None:
        return out
    for name, chans, order in (
        (f"rotor{m}_1p_accel", _ACCEL, 1.0),
        (f"rotor{m}_2p_accel", _ACCEL, 2.0),
        (f"rotor{m}_1p_gyro", _GYRO, 1.0),
    ):
        amps = [order_amplitude(ang, _col(run, c), order=order, fs=fs) for c in chans if run.has(c)]
        if amps and np.isfinite(amps).all():
            out[name] = float(np.sqrt(np.sum(np.square(amps))))
    return out


def label_columns(run: Run) -> dict:
    """``label_*`` values of a run's fault labels (:data:`LABEL_COLUMNS`)."""
    lab = run.labels
    return {
        "label_location": lab.location,
        "label_blades0": int(lab.blades[0]),
        "label_blades1": int(lab.blades[1]),
        "label_gamma0": float(lab.gamma[0]),
        "label_gamma1": float(lab.gamma[1]),
    }


def label_table(runs: Iterable[Run], names: Iterable[str] | None = None) -> pd.DataFrame:
    """The label columns alone: one row per run (index ``run``, as in :func:`feature_table`), :data:`LABEL_COLUMNS`.

    The targets ``y`` of a classifier trained on :func:`feature_table`'s features.
    """
    runs = list(runs)
    names = _unique_names(names, len(runs))
    return pd.DataFrame(
        [label_columns(r) for r in runs], index=pd.Index(names, name="run"), columns=list(LABEL_COLUMNS)
    )


def _unique_names(names: Iterable[str] | None, n: int) -> list[str]:
    """``names`` as a list (default ``run0, run1, ...`` for ``n`` runs); InputError if one repeats."""
    names = [f"run{i}" for i in range(n)] if names is None else list(names)
    if len(set(names)) != len(names):
        raise InputError("run names must be unique")
    return names


def _row(run: Run, kw: dict) -> tuple[dict, list, list]:
    """Features and labels of one run, the signal groups it lacks, the estimator's warnings."""
    notes: list = []
    row = run_features(run, warnings=notes, **kw)
    row.update(label_columns(run))
    gone = [g for g, sig in _GROUPS_NEEDED if not run.has(*sig)]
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


def feature_table(
    runs: Iterable[Run], names: Iterable[str] | None = None, *, progress: bool = False, **kw
) -> pd.DataFrame:
    """Feature table: one row per run (index ``run``), feature columns then ``label_*`` columns.

    ``names``: one per run (default ``run0, run1, ...``; with names, ``runs`` may be an iterator, consumed
    one run at a time); ``kw`` go to :func:`run_features`.
    The table's ``attrs`` hold the feature version and, per run, the signal groups that were missing
    and the estimator's warnings.
    """
    runs = list(runs) if names is None else runs  # with names, runs may be a generator (read one at a time)
    names = _unique_names(names, len(runs) if names is None else 0)
    it = _progress(iter(runs), len(names), progress)
    return _assemble(names, (_row(run, kw) for run in it))


def _file_row(job):
    path, mapping, kw = job
    return _row(read_run(path, mapping), kw)


def feature_table_of_files(
    paths, names, *, mapping=None, workers: int = 1, progress: bool = False, dask: str | None = None, **kw
) -> pd.DataFrame:
    """:func:`feature_table` of log files, each read and processed by one of ``workers`` processes.

    Rows keep the order of ``paths``; an unreadable log raises its error as in one process.
    ``dask``: ``local`` or a Dask scheduler address (:mod:`pipeline.cluster`): one task per log on the
    cluster's workers instead (they must see ``paths``); the same table either way.
    """
    paths, names = list(paths), list(names)
    if len(paths) != len(names):
        raise InputError(f"{len(names)} names for {len(paths)} logs")
    _unique_names(names, 0)
    jobs = [(p, mapping, kw) for p in paths]
    if dask is not None:
        from ..cluster import dask_map

        return _assemble(names, dask_map(_file_row, jobs, dask, progress=progress))
    if workers <= 1 or len(paths) < 2:
        return _assemble(names, _progress(map(_file_row, jobs), len(jobs), progress))
    import multiprocessing as mp

    with mp.get_context("fork").Pool(min(workers, len(paths))) as pool:
        return _assemble(names, _progress(pool.imap(_file_row, jobs), len(jobs), progress))


def log_names(paths) -> list[str]:
    """Row names of the logs ``paths``: their file stems, or the whole paths where two stems coincide."""
    paths = [Path(p) for p in paths]
    names = [p.stem for p in paths]
    if len(set(names)) != len(names):
        names = [str(p) for p in paths]
    return names
