"""Training and evaluation tables: designed runs simulated and turned into feature rows, in memory.

:func:`simulate_table` simulates a design (:mod:`aero2sim.design`) in chunks, extracts the
windowed feature table of each chunk (:func:`pipeline.features.feature_table` with ``window``)
and joins them: no log is written (a 30 s log at 500 Hz is ~2 MB; the table row is ~1 kB),
memory stays bounded by the chunk, and the chunks run in ``workers`` forked processes. The
rows are identical for any number of workers (a run's simulation does not depend on its batch).
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from aero2sim.params import HardwareParams

from ..features.table import FEATURE_VERSION, feature_table
from ..simulation import simulate_design
from .schema import COLUMNS

__all__ = ["DEFAULT_WINDOW", "simulate_table", "run_names", "with_activity", "run_drive"]

#: Window of the training rows [s]: each run gives its whole log and its 10 s windows.
DEFAULT_WINDOW = 10.0


def run_names(design) -> list[str]:
    """Row names of a design's runs: ``run00042-propeller`` (index, then the fault class); the paper's
    conditions ``paper-<condition>`` (``paper-1-blade``)."""
    width = max(5, len(str(len(design))))
    return [
        d.scenario.name if d.scenario.name.startswith("paper-") else f"run{i:0{width}d}-{d.fault_class}"
        for i, d in enumerate(design)
    ]


def _chunk(job) -> pd.DataFrame:
    design, names, window, model, params, estimator = job
    runs = simulate_design(design, model=model, params=params)
    table = feature_table(runs, names, window=window, columns=COLUMNS, model=model, params=params, estimator=estimator)
    return with_activity(table, dict(zip(names, design)), run_drive(runs, names))


def run_drive(runs, names) -> dict:
    """Row name -> (sample times [s from the log's start], motor voltages (T, 2) [V]) of each simulated run: what
    :func:`with_activity` needs to tell a driven motor from an idle one."""
    return {n: (r.t - r.t[0], r.array(["voltage0", "voltage1"])) for n, r in zip(names, runs)}


def with_activity(table: pd.DataFrame, design: dict, drive: dict | None = None) -> pd.DataFrame:
    """``table`` with ``label_active`` (share of each row's stretch in which its run's fault acts,
    :meth:`~aero2sim.design.DesignedRun.activity`) and ``label_separable`` (whether the rig's variation leaves
    that fault separable, :meth:`~aero2sim.design.DesignedRun.separable`); ``design``: row name -> designed run;
    ``drive``: row name -> (sample times [s from the start], motor voltages (T, 2) [V]) of its simulated log, so
    that a loss of effectiveness on a motor held at 0 V does not count as acting."""
    idx = table.index
    runs = idx.get_level_values(0) if isinstance(idx, pd.MultiIndex) else idx
    whole = np.array([design[r].scenario.duration for r in runs], float)  # a table of whole logs has no spans
    t0 = table["t_start"].to_numpy(float) if "t_start" in table else np.zeros(len(table))
    t1 = table["t_stop"].to_numpy(float) if "t_stop" in table else whole
    spans = list(zip(runs, t0, t1))
    table = table.copy()
    drive = drive or {}
    active = [design[r].activity(a, b, *drive.get(r, (None, None))) for r, a, b in spans]
    table["label_active"] = active
    table["label_separable"] = [design[r].separable(a, b, act) for (r, a, b), act in zip(spans, active)]
    return table


def simulate_table(
    design,
    *,
    window: float | None = DEFAULT_WINDOW,
    model: str = "hardware",
    params: HardwareParams | None = None,
    estimator: bool = True,
    workers: int = 0,
    chunk: int = 40,
    progress: bool = False,
) -> pd.DataFrame:
    """The feature table of a design's runs, simulated in memory.

    Parameters
    ----------
    design : list of aero2sim.design.DesignedRun
    window : float or None
        Window of the rows [s] (the whole log and its windows per run); None: one row per run.
    model : str
        Plant model simulated (and of the estimator features).
    params : HardwareParams, optional
        The rig (a calibrated ``rig.yaml``): the base every run's variation applies to, and the
        nominal constants of the features.
    estimator : bool
        Compute the estimator features.
    workers : int
        Processes (0: one per core).
    chunk : int
        Runs simulated together.
    progress : bool
        A progress bar over the chunks.

    Returns
    -------
    pandas.DataFrame
        As :func:`pipeline.features.feature_table` (index ``(run, segment)`` with ``window``);
        ``attrs["feature_version"]`` and ``attrs["rows"]`` (``"windowed"`` or ``"runs"``).
    """
    design = list(design)
    names = run_names(design)
    jobs = [
        (design[a : a + chunk], names[a : a + chunk], window, model, params, estimator)
        for a in range(0, len(design), chunk)
    ]
    workers = workers or os.cpu_count() or 1
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(design), desc="simulating + features", unit="run", leave=False, disable=None)
    parts = []
    if workers <= 1 or len(jobs) < 2:
        it = map(_chunk, jobs)
        pool = None
    else:
        import multiprocessing as mp

        pool = mp.get_context("fork").Pool(min(workers, len(jobs)))
        it = pool.imap(_chunk, jobs)
    try:
        for job, part in zip(jobs, it):
            parts.append(part)
            if bar is not None:
                bar.update(len(job[0]))
    finally:
        if pool is not None:
            pool.close()
            pool.join()
        if bar is not None:
            bar.close()
    table = pd.concat(parts)
    attrs = {"feature_version": FEATURE_VERSION, "missing": {}, "warnings": {}}
    for p in parts:
        attrs["missing"].update(p.attrs.get("missing", {}))
        attrs["warnings"].update(p.attrs.get("warnings", {}))
    if window is not None:
        attrs["window"] = float(window)
    table.attrs = attrs
    return table
