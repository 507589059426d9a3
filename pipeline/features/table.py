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
* **sensor consistency** (:mod:`pipeline.features.consistency`): each rate against its angle, each
  motor's electrical equation, the accelerometer against gravity -- steps, drift and jumps of the
  residuals, the signature of a sensor fault;
* **estimator**: the augmented-state Kalman estimate of each rotor's loss of
  effectiveness (:func:`pipeline.diagnosis.diagnose_run`, each rotor's lag from the logged speed and
  current where they are logged): median, 90th percentile and largest rise
  (:func:`pipeline.features.change.largest_rise`; and in units of the estimator's own SD,
  :func:`~pipeline.features.change.weighted_rise`) after the warm-up, and the detector's decision.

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
from ..signals import IMU_SIGNALS, REFERENCE_SIGNALS, WRAPPED_SIGNALS
from .balance import BALANCE_KEYS
from .segments import AXES, BALANCE_SOURCES, CONSISTENCY_NAMES, segment_features, window_bounds
from .targets import LABEL_COLUMNS, label_columns
from .time_response import STEP_METRICS as _STEP_KEYS

__all__ = [
    "FEATURE_VERSION",
    "LABEL_COLUMNS",
    "SEGMENT_COLUMNS",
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
FEATURE_VERSION = 7
#: Columns of a windowed table that say which stretch a row is [s from the log's start].
SEGMENT_COLUMNS = ("t_start", "t_stop")
#: Signal groups whose absence a table lists per run (``attrs["missing"]``): name -> the signals they need.
_GROUPS_NEEDED = (("reference", REFERENCE_SIGNALS), ("motor", WRAPPED_SIGNALS), ("imu", IMU_SIGNALS))


def feature_names() -> list[str]:
    """Every feature column, in table order."""
    names = []
    for ax, _ in AXES:
        names += [f"{ax}_{k}" for k in _STEP_KEYS] + [f"{ax}_steps", f"{ax}_track_rms", f"{ax}_peak_freq"]
    names += ["pitch_free_omega_n", "pitch_free_zeta"]
    for m in range(2):
        names += [f"voltage{m}_mean", f"voltage{m}_sd", f"voltage{m}_saturated"]
    for m in range(2):
        names += [f"speed{m}_mean", f"current{m}_mean"]
    for m in range(2):
        names += [f"rotor{m}_1p_accel", f"rotor{m}_2p_accel", f"rotor{m}_1p_gyro"]
    for m in range(2):
        names += [f"gamma{m}_median", f"gamma{m}_p90", f"detected{m}", f"gamma{m}_rise", f"gamma{m}_rise_z"]
    for m in range(2):
        names += [f"rotor{m}_imbalance", f"rotor{m}_imbalance_blade"]
    for src in BALANCE_SOURCES:
        names += [f"balance_{src}_{k}" for k in BALANCE_KEYS]
    for m in range(2):
        names += [f"motor{m}_{k}" for k in ("drag", "km", "inertia")]
    return names + list(CONSISTENCY_NAMES)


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
        run faulty from its first sample is seen. ``params`` are also the nominal constants the
        model-based fits (torque balance, motor drive) are taken against.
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
    kw = dict(estimator=estimator, model=model, params=params, steady_window=steady_window, skip=skip)
    return segment_features(run, None, names=feature_names(), warnings=warnings, **kw)[0]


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


def _row(run: Run, kw: dict) -> tuple[list, list, list]:
    """Feature and label rows of one run (one per stretch: the whole log, then its windows with
    ``window``), the signal groups it lacks, the estimator's warnings."""
    notes: list = []
    kw = dict(kw)
    window = kw.pop("window", None)
    bounds = [(0.0, np.inf)] + (
        [] if window is None else window_bounds(run.duration + 1.0 / run.meta.sample_rate, window)
    )
    names = kw.pop("columns", None) or feature_names()
    rows = segment_features(run, bounds, names=list(names), warnings=notes, **kw)
    stops = [min(b, run.duration) for _, b in bounds]
    for row, (a, _), stop in zip(rows, bounds, stops):
        row.update(label_columns(run, stop))
        row["t_start"], row["t_stop"] = float(a), float(stop)
    gone = [g for g, sig in _GROUPS_NEEDED if not run.has(*sig)]
    return rows, gone, notes


def _assemble(names: list, results: Iterable, windowed: float | None = None, columns=None) -> pd.DataFrame:
    rows, index, missing, warned = [], [], {}, {}
    for name, (run_rows, gone, notes) in zip(names, results, strict=True):
        for k, row in enumerate(run_rows if windowed else run_rows[:1]):
            rows.append(row)
            index.append((name, "all" if k == 0 else f"w{k - 1}"))
        if gone:
            missing[name] = gone
        if notes:
            warned[name] = notes
    cols = list(columns or feature_names()) + list(LABEL_COLUMNS) + (list(SEGMENT_COLUMNS) if windowed else [])
    if windowed:
        idx = (
            pd.MultiIndex.from_tuples(index, names=["run", "segment"])
            if index
            else pd.MultiIndex.from_tuples([], names=["run", "segment"])
        )
    else:
        idx = pd.Index([n for n, _ in index], name="run")
    df = pd.DataFrame(rows, index=idx, columns=cols)
    df.attrs = {"feature_version": FEATURE_VERSION, "missing": missing, "warnings": warned}
    if windowed:
        df.attrs["window"] = float(windowed)
    return df


def _progress(it, total: int, on: bool):
    if not on:
        return it
    from tqdm import tqdm

    return tqdm(it, desc="features", unit="run", leave=False, total=total, disable=None)


def feature_table(
    runs: Iterable[Run],
    names: Iterable[str] | None = None,
    *,
    window: float | None = None,
    columns=None,
    progress: bool = False,
    **kw,
) -> pd.DataFrame:
    """Feature table: one row per run (index ``run``), feature columns then ``label_*`` columns.

    ``names``: one per run (default ``run0, run1, ...``; with names, ``runs`` may be an iterator, consumed
    one run at a time); ``kw`` go to :func:`run_features`. With ``window`` [s], one row per stretch
    instead: the whole log (segment ``all``) then back-to-back windows (``w0``, ``w1``, ...;
    :func:`~pipeline.features.segments.window_bounds`), index ``(run, segment)``, each with its own
    labels (the faults active in it) and its ``t_start``, ``t_stop`` [s]. ``columns``: only these
    features (in this order; default all of :func:`feature_names`), the others are not computed.
    The table's ``attrs`` hold the feature version and, per run, the signal groups that were missing
    and the estimator's warnings.
    """
    runs = list(runs) if names is None else runs  # with names, runs may be a generator (read one at a time)
    names = _unique_names(names, len(runs) if names is None else 0)
    it = _progress(iter(runs), len(names), progress)
    rows = (_row(run, {**kw, "window": window, "columns": columns}) for run in it)
    return _assemble(names, rows, window, columns)


def _file_row(job):
    path, mapping, kw = job
    return _row(read_run(path, mapping), kw)


def feature_table_of_files(
    paths,
    names,
    *,
    mapping=None,
    workers: int = 1,
    progress: bool = False,
    window: float | None = None,
    columns=None,
    dask: str | None = None,
    **kw,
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
    jobs = [(p, mapping, {**kw, "window": window, "columns": columns}) for p in paths]
    windowed = window
    if dask is not None:
        from ..cluster import dask_map

        return _assemble(names, dask_map(_file_row, jobs, dask, progress=progress), windowed, columns)
    if workers <= 1 or len(paths) < 2:
        return _assemble(names, _progress(map(_file_row, jobs), len(jobs), progress), windowed, columns)
    import multiprocessing as mp

    with mp.get_context("fork").Pool(min(workers, len(paths))) as pool:
        return _assemble(names, _progress(pool.imap(_file_row, jobs), len(jobs), progress), windowed, columns)


def log_names(paths) -> list[str]:
    """Row names of the logs ``paths``: their file stems, or the whole paths where two stems coincide."""
    paths = [Path(p) for p in paths]
    names = [p.stem for p in paths]
    if len(set(names)) != len(names):
        names = [str(p) for p in paths]
    return names
