"""Simulated runs written as logs (``aero2 simulate``): scenario sets, the online estimator, Fig. 7.

:func:`simulate_logs` builds the scenarios (:func:`scenarios`: one custom run or a
named set, :data:`SCENARIO_SETS`), simulates them with :func:`aero2sim.simulation.simulate`
(optionally with the fault estimator and detector online, :func:`online_diagnosis`),
splits the result into :class:`~pipeline.run.Run` objects and writes one log per run
(:func:`pipeline.logs.write_run`). The ``fig7`` set simulates the paper's Fig. 7 run
without and with accommodation and draws the figure (:func:`fig7_figure`).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aero2sim.design import DesignedRun, healthy_design, heldout_design, train_design
from aero2sim.params import HardwareParams
from aero2sim.scenarios import SCENARIO_SETS, Scenario, paper_scenarios, random_scenarios
from aero2sim.simulation import simulate

from .cluster import check_address
from .errors import InputError
from .logs import write_run
from .run import Run, runs_from_simulation

__all__ = [
    "SCENARIO_SETS",
    "FIG7_GAMMA",
    "FIG7_ONSET",
    "LOG_SUFFIXES",
    "SimulatedLogs",
    "DESIGN_SETS",
    "check_output",
    "scenarios",
    "design_runs",
    "simulate_design",
    "turn_blades",
    "online_diagnosis",
    "simulate_logs",
    "run_estimates",
    "run_item",
    "task_size",
    "fig7_figure",
]

#: Named scenario sets: the paper's five propeller conditions, random training runs, the paper's Fig. 7.
#: the paper's Fig. 7: Gamma = [0.7, 0.7] abrupt at 10 s, square-wave reference, paper model
FIG7_GAMMA, FIG7_ONSET = (0.7, 0.7), 10.0
#: The designed sets (:mod:`aero2sim.design`): name -> builder ``(runs, seed, duration) -> list[DesignedRun]``.
DESIGN_SETS = {"train": train_design, "heldout": heldout_design, "healthy": healthy_design}
_VOLTAGES = ("voltage0", "voltage1")
#: Runs per local task when the compiled loop runs them (:func:`task_size`).
COMPILED_TASK = 4
#: Suffixes of the one log of a single simulated run.
LOG_SUFFIXES = (".mcap", ".csv", ".parquet")


@dataclass
class SimulatedLogs:
    """What :func:`simulate_logs` simulated and wrote.

    Attributes
    ----------
    written : list of pathlib.Path
        The files written: one log per run, then ``fig7.png`` for the ``fig7`` set.
    items : list of dict
        Per log written, its summary (:func:`run_item`), in the order of the logs.
    runs : list of Run
        The simulated runs, in the order of their logs, when they were simulated in this process
        (``workers=1``, or one task); empty when worker processes or a Dask cluster's workers simulated
        them: each of those writes its runs' logs and sends back only their summaries.
    model, controller : str
        Plant model and controller simulated.
    duration : float
        Run length [s].
    sample_rate : float
        [Hz]
    figure : pathlib.Path or None
        The Fig. 7 figure (``fig7`` set only).
    """

    written: list[Path]
    items: list[dict]
    runs: list[Run]
    model: str
    controller: str
    duration: float
    sample_rate: float
    figure: Path | None = None

    def summary(self) -> dict:
        """JSON-ready summary: ``written``, per run ``file, scenario, seed, location, gamma, blades,
        max_abs_voltage`` (and ``gamma_hat``, ``detection_time`` when estimated), ``model, controller,
        duration, sample_rate``."""
        return {
            "written": [str(p) for p in self.written],
            "runs": self.items,
            "model": self.model,
            "controller": self.controller,
            "duration": self.duration,
            "sample_rate": self.sample_rate,
        }


def run_item(path, run: Run) -> dict:
    """Summary of one written log: ``file, scenario, seed, location, gamma, blades, max_abs_voltage``
    (and ``gamma_hat``, ``detection_time`` when estimated)."""
    return {
        "file": str(path),
        "scenario": run.meta.scenario,
        "seed": run.meta.seed,
        "location": run.labels.location,
        "gamma": list(run.labels.gamma),
        "blades": list(run.labels.blades),
        "max_abs_voltage": float(np.maximum(*(np.abs(run.data[c].to_numpy(dtype=float)).max() for c in _VOLTAGES))),
        **run_estimates(run),
    }


def check_output(out, scenario_set: str | None) -> Path:
    """``out`` as a Path: a log file (``.mcap``, ``.csv``, ``.parquet``) for one run, a directory for a set.

    Raises
    ------
    InputError
        A single run's ``out`` without a log suffix, or a set's ``out`` with one.
    """
    out = Path(out)
    if scenario_set is None and out.suffix.lower() not in LOG_SUFFIXES:
        raise InputError(f"--out must end in {', '.join(LOG_SUFFIXES)}; got {out.name!r}")
    if scenario_set is not None and out.suffix.lower() in LOG_SUFFIXES:
        raise InputError(f"--scenario writes one log per run: --out must be a directory, got {out.name!r}")
    return out


def scenarios(
    scenario_set: str | None = None,
    *,
    runs: int = 20,
    seed: int = 0,
    duration: float = 60.0,
    reference: str = "square",
    variation: float = 0.0,
    noise: float = 1.0,
    gust: float = 0.0,
    gamma=(0.0, 0.0),
    onset: float = 0.0,
    profile: str = "abrupt",
    blades=(0, 0),
    pattern: str = "spread",
    break_fraction: float = 0.5,
    sensor_faults=(),
) -> list[Scenario]:
    """The scenarios of one custom run (``scenario_set=None``) or of a named set (:data:`SCENARIO_SETS`).

    Parameters
    ----------
    scenario_set : {None, "paper", "random", "fig7"}
        None: one run from the fault arguments (``gamma`` ... ``sensor_faults``); ``paper``: the five
        propeller conditions (``pattern``, ``break_fraction`` apply); ``random``: ``runs`` random
        faulty/healthy runs (``reference``, ``variation``, ``noise`` do not apply); ``fig7``: Gamma =
        :data:`FIG7_GAMMA` at :data:`FIG7_ONSET`.
    runs : int
        Number of runs of the ``random`` set.
    seed, duration, reference, variation, noise, gust
        As :class:`aero2sim.scenarios.Scenario` ([s], relative spread, noise multiplier, disturbance SD [N m]).
    gamma, onset, profile, blades, pattern, break_fraction, sensor_faults
        The custom run's faults (:class:`aero2sim.scenarios.Scenario`).

    Raises
    ------
    InputError
        ``runs`` < 1 for the ``random`` set; invalid scenario values raise the simulator's errors.
    """
    common = dict(duration=duration, reference=reference, variation=variation, noise=noise, gust=gust)
    if scenario_set == "fig7":
        return [Scenario(gamma=FIG7_GAMMA, onset=FIG7_ONSET, seed=seed, name="fig7", **common)]
    if scenario_set == "paper":
        return paper_scenarios(seed=seed, pattern=pattern, break_fraction=break_fraction, **common)
    if scenario_set == "random":
        if runs < 1:
            raise InputError(f"--runs must be at least 1; got {runs}")
        common.pop("reference")
        common.pop("variation")
        common.pop("noise")
        return random_scenarios(runs, seed=seed, **common)
    return [
        Scenario(
            gamma=gamma,
            onset=onset,
            profile=profile,
            blades=blades,
            pattern=pattern,
            break_fraction=break_fraction,
            sensor_faults=list(sensor_faults),
            seed=seed,
            name="custom",
            **common,
        )
    ]


def design_runs(scenario_set: str, runs: int, seed: int = 0, duration: float = 30.0) -> list[DesignedRun]:
    """The runs of a designed set (:data:`DESIGN_SETS`): ``train`` or ``heldout`` (plus the paper's five).

    Raises
    ------
    InputError
        An unknown set, or ``runs`` < 1.
    """
    if scenario_set not in DESIGN_SETS:
        raise InputError(f"designed sets are {', '.join(DESIGN_SETS)}; got {scenario_set!r}")
    if runs < 1:
        raise InputError(f"--runs must be at least 1; got {runs}")
    return DESIGN_SETS[scenario_set](runs, seed=seed, duration=duration)


def turn_blades(run: Run, blade_zero) -> Run:
    """Count the run's blades from ``blade_zero`` (per rotor): the logged rotor angles turn by ``-2 pi k / n``.

    The simulator puts blade 0 at the rotor encoder's zero. On a real rotor the propeller sits at
    any angle on its shaft; with blade ``k`` at the encoder's zero, the encoder reads ``phi - 2 pi k/n``
    where the simulator reads ``phi``, and a break of the simulator's blade ``b`` is, as the log sees
    it, a break of blade ``(b + k) mod n``. A whole number of blade pitches is a whole number of
    encoder counts (2048/8), so the turned angle stays on the encoder's grid. Sets
    ``meta.extra["blade_zero"]``; returns the run (changed in place).
    """
    n_blades = HardwareParams().n_blades
    k = [int(v) % n_blades for v in blade_zero]
    for m in range(2):
        name = f"angle{m}"
        if k[m] and run.has(name):
            run.data[name] = np.mod(run.data[name].to_numpy(dtype=float) - 2 * np.pi * k[m] / n_blades, 2 * np.pi)
    run.meta.extra["blade_zero"] = k
    return run


def simulate_design(
    design,
    *,
    model: str = "hardware",
    params: HardwareParams | None = None,
    controller: str | None = None,
    workers: int = 1,
    progress: bool = False,
) -> list[Run]:
    """Simulate designed runs (:class:`aero2sim.design.DesignedRun`) as :class:`Run` objects, in design order.

    Runs are batched by controller and duration (one batch per pair); each run's blades are counted
    from its ``blade_zero`` (:func:`turn_blades`) and ``meta.extra["fault_class"]`` says which class
    of the design it was drawn as. ``controller`` flies every run with that controller instead of the
    design's; ``params`` is the base rig (each run's ``rig`` and variation apply on top).
    """
    design = list(design)
    groups: dict = {}
    for i, d in enumerate(design):
        groups.setdefault((controller or d.controller, d.scenario.duration), []).append(i)
    out: list = [None] * len(design)
    for (ctrl, _), idx in groups.items():
        res = simulate(
            [design[i].scenario for i in idx],
            model=model,
            controller=ctrl,
            params=params,
            workers=max(1, min(int(workers), len(idx))),
            progress=progress,
        )
        for i, run in zip(idx, runs_from_simulation(res)):
            run.meta.extra["fault_class"] = design[i].fault_class
            out[i] = turn_blades(run, design[i].blade_zero)
    return out


def online_diagnosis(model: str, params: HardwareParams | None, baseline=None, *, sticky: bool | None = None) -> dict:
    """Estimator (for the plant model) and online detector, as keywords of :func:`aero2sim.simulation.simulate`.

    ``baseline`` : (float, float), optional -- healthy window [s] the estimator calibrates its model in;
    the detector decides nothing before it ends (nor before 0.5 s).
    ``sticky`` : bool, optional -- the simulated rig has stiction (hardware model): the estimator gates
    held axes (``stick_gate``). Default: from ``params``. A simulated rig is known, so on one that cannot
    stick the gate would only discard information (a regulated hold of a smooth rig is informative;
    ``docs/estimator.md`` §14); logs of real rigs are always diagnosed with it (:func:`diagnose_run`).
    """
    from aero2sim.estimation import AugmentedKalmanFilter, FaultDetector

    kw = {} if baseline is None else {"baseline": baseline}
    if model == "hardware":
        p = params or HardwareParams()
        kw["stick_gate"] = p.sticks if sticky is None else bool(sticky)
    estimator = AugmentedKalmanFilter.for_model(model, params, **kw)
    # no decision while the estimator calibrates its model in the baseline window
    detector = FaultDetector(ignore_before=max(0.5, baseline[1] if baseline else 0.0))
    return {"estimator": estimator, "detector": detector}


def simulate_logs(
    out,
    scenario_set: str | None = None,
    *,
    duration: float = 60.0,
    fmt: str = "mcap",
    model: str | None = None,
    controller: str | None = None,
    params: HardwareParams | None = None,
    saturate: bool = True,
    accommodate: bool = False,
    estimate: bool = False,
    baseline=None,
    workers: int = 0,
    progress: bool | None = None,
    dask: str | None = None,
    chunk: int = 32,
    **scenario_kw,
) -> SimulatedLogs:
    """Simulate one run (``out`` a log file) or a named scenario set (``out`` a directory) and write the logs.

    Parameters
    ----------
    out : str or path-like
        See :func:`check_output`.
    scenario_set : {None, "paper", "random", "fig7"}
        See :func:`scenarios`; ``scenario_kw`` go there.
    duration : float
        Run length [s].
    fmt : {"mcap", "parquet", "csv"}
        Format of a set's logs (a single run's follows the suffix of ``out``).
    model, controller : str, optional
        Default ``hardware`` and ``lqi``; ``paper`` and ``lqr_ff`` for the ``fig7`` set.
    params : HardwareParams, optional
        Rig constants of the hardware plant.
    saturate : bool
        Saturate commands at ``+-v_max``.
    accommodate, estimate : bool
        Close the loop with the estimator and accommodation; run the estimator and detector online
        (both are on for ``fig7``, which simulates without and with accommodation).
    baseline : (float, float), optional
        See :func:`online_diagnosis`.
    workers : int
        Processes for a batch; 0: up to the CPU count, at most 4. The batch is cut into tasks of a few
        runs (:func:`task_size`); each worker process simulates a task and writes its logs, so only the
        summaries come back to this process.
    progress : bool, optional
        Progress bar (tasks done); default: for a batch when stderr is a terminal.
    dask : str, optional
        ``local`` or a Dask scheduler address (:func:`pipeline.cluster.check_address`): the runs are
        simulated in tasks of ``chunk`` runs on the cluster's workers, each writing its runs' logs
        (``out`` must be on a file system the workers share); None (default): local processes. The
        logs are the same bytes either way (a run's arithmetic does not depend on its batch).
    chunk : int
        Runs per Dask task (each steps its runs together as arrays; 32 runs of 60 s hold ~0.3 GB), and
        the most runs of a local task (:func:`task_size`).

    Returns
    -------
    SimulatedLogs
    """
    out = check_output(out, scenario_set)
    if scenario_set in DESIGN_SETS:
        return _simulate_designed_logs(
            out, scenario_set, duration, fmt, model, controller, params, workers, bool(progress), scenario_kw
        )
    fig7 = scenario_set == "fig7"
    model = model or ("paper" if fig7 else "hardware")
    controller = controller or ("lqr_ff" if fig7 else "lqi")
    scs = scenarios(scenario_set, duration=duration, **scenario_kw)
    dask = check_address(dask)
    p = params or HardwareParams()
    sticky = any(p.replace(**sc.rig).sticks for sc in scs)
    workers = workers if workers else min(len(scs), os.cpu_count() or 1, 4)
    if progress is None:
        progress = len(scs) > 1 and sys.stderr.isatty()
    common = dict(model=model, controller=controller, params=params, saturate=saturate)
    # the same estimator for every chunk: whether the set's rigs can stick decides its gate (online_diagnosis)
    online = dict(baseline=baseline, estimate=estimate or accommodate or fig7, sticky=sticky)
    if fig7:  # the same run without and with accommodation, the estimator and detector online in both
        jobs = [([sc], acc) for acc in (False, True) for sc in scs]
        scs = [sc.replace(name=f"fig7-{tag}") for tag in ("no-accommodation", "accommodation") for sc in scs]
    else:
        jobs = [(scs, accommodate)]
    if scenario_set is None:
        paths = [out]
    else:
        out.mkdir(parents=True, exist_ok=True)
        width = len(str(len(scs)))
        stems = [
            sc.name if scenario_set in ("paper", "fig7") else f"run{i:0{width}d}-{sc.name}" for i, sc in enumerate(scs)
        ]
        paths = [out / f"{stem}.{fmt}" for stem in stems]
    if dask is not None:  # each task simulates a chunk of runs and writes their logs; only summaries come back
        from .cluster import dask_map

        tasks, start = [], 0
        for job_scs, acc in jobs:
            for k in range(0, len(job_scs), chunk):
                part = job_scs[k : k + chunk]
                tasks.append((part, paths[start + k : start + k + len(part)], dict(common, accommodate=acc, **online)))
            start += len(job_scs)
        items = [it for part in dask_map(_simulate_and_write, tasks, dask, progress=progress) for it in part]
        runs, rate = [], float(items[0]["sample_rate"]) if items else 0.0
        for it in items:
            it.pop("sample_rate")
    else:  # tasks of a few runs; each simulates its runs and writes their logs (in worker processes if > 1)
        tasks, start = [], 0
        for job_scs, acc in jobs:
            size = task_size(len(job_scs), workers, chunk, compiled=not online["estimate"])
            for k in range(0, len(job_scs), size):
                part = job_scs[k : k + size]
                tasks.append((part, paths[start + k : start + k + len(part)], dict(common, accommodate=acc, **online)))
            start += len(job_scs)
        items, runs = _run_tasks(tasks, workers, progress, fmt)
        rate = float(items[0].pop("sample_rate")) if items else 0.0
        for it in items[1:]:
            it.pop("sample_rate")
    written = [Path(it["file"]) for it in items]
    figure = None
    if fig7:
        from .logs import read_run

        off, on = runs if runs else [read_run(p) for p in paths]
        figure = fig7_figure(off, on, out / "fig7.png")
        written.append(figure)
    return SimulatedLogs(written, items, runs, model, controller, duration, rate, figure)


def _simulate_batch(scs: list, kw: dict, *, workers: int = 1, progress: bool = False):
    """:func:`aero2sim.simulation.simulate` of ``scs`` with ``kw`` (plant, controller, online estimation)."""
    kw = dict(kw)
    baseline, estimate, sticky = kw.pop("baseline"), kw.pop("estimate"), kw.pop("sticky")
    diag = online_diagnosis(kw["model"], kw["params"], baseline, sticky=sticky) if estimate else {}
    return simulate(scs, **diag, **kw, workers=workers, progress=progress)


def _simulate_and_write(task, keep: bool = False):
    """One task: simulate a chunk of runs in one process and write each run's log.

    Returns the :func:`run_item` of each log (with its ``sample_rate``); with ``keep``, ``(items, runs)``.
    """
    scs, paths, kw = task
    res = _simulate_batch(scs, kw)
    items, runs = [], runs_from_simulation(res)
    for r, p in zip(runs, paths):
        Path(p).parent.mkdir(parents=True, exist_ok=True)
        items.append({**run_item(write_run(r, p), r), "sample_rate": res.sample_rate})
    return (items, runs) if keep else items


def task_size(n_runs: int, workers: int, chunk: int, *, compiled: bool) -> int:
    """Runs per task of a batch of ``n_runs`` simulated locally.

    The compiled loop steps each run alone, so a task of :data:`COMPILED_TASK` runs costs no speed and keeps
    the memory of a task small (~6 MB a 60 s run) and the workers evenly loaded. The numpy loop (an online
    estimator) is faster on larger batches: one contiguous share per worker, at most ``chunk`` runs.
    """
    if compiled:
        return max(1, min(COMPILED_TASK, chunk))
    return max(1, min(chunk, -(-n_runs // max(1, workers))))


def _run_tasks(tasks: list, workers: int, progress: bool, fmt: str) -> tuple[list[dict], list[Run]]:
    """Items of every task's logs, in order, and the runs when simulated in this process (else ``[]``)."""
    if workers > 1 and len(tasks) > 1:
        from aero2sim.workers import process_map

        # loaded once here rather than in every forked worker: the writer's library, the compiled loop
        if fmt == "parquet":
            import pyarrow.parquet  # noqa: F401
        if not tasks[0][2]["estimate"]:
            from aero2sim.kernel import load

            load()
        bar = "simulating" if progress else None
        parts = process_map(_simulate_and_write, [(t,) for t in tasks], workers, progress=bar)
        return [it for part in parts for it in part], []
    if progress:
        from tqdm.auto import tqdm

        tasks = tqdm(tasks, desc="simulating", unit="task", leave=False)
    items, runs = [], []
    for t in tasks:
        its, rs = _simulate_and_write(t, keep=True)
        items += its
        runs += rs
    return items, runs


def _simulate_designed_logs(out, scenario_set, duration, fmt, model, controller, params, workers, progress, kw):
    """:func:`simulate_logs` for a designed set: one log per run, named ``run<i>-<class>``."""
    design = design_runs(scenario_set, kw.get("runs", 20), kw.get("seed", 0), duration)
    model = model or "hardware"
    workers = workers if workers else min(len(design), os.cpu_count() or 1, 4)
    runs = simulate_design(
        design, model=model, params=params, controller=controller, workers=workers, progress=progress
    )
    out.mkdir(parents=True, exist_ok=True)
    width = len(str(len(runs)))
    paths = [out / f"run{i:0{width}d}-{d.scenario.name}.{fmt}" for i, d in enumerate(design)]
    items = [run_item(write_run(r, p), r) for r, p in zip(runs, paths)]
    written = [Path(it["file"]) for it in items]
    ctrl = controller or "mixed"
    return SimulatedLogs(written, items, runs, model, ctrl, duration, runs[0].meta.sample_rate, None)


def run_estimates(run: Run) -> dict:
    """Final estimates (``gamma_hat``) and first detection time [s] of a run that logged them (else ``{}``)."""
    if not run.has("gamma0", "gamma1"):
        return {}
    g = run.array(["gamma0", "gamma1"])
    out = {"gamma_hat": [float(g[-1, 0]), float(g[-1, 1])]}
    if run.has("detected"):
        d = run.data["detected"].to_numpy(dtype=float) > 0.5
        out["detection_time"] = float(run.t[np.argmax(d)]) if d.any() else None
    return out


def fig7_figure(off: Run, on: Run, path) -> Path:
    """The paper's Fig. 7 (:func:`pipeline.report.figures.fig7_figure`) written as a PNG file at ``path``."""
    from .report.figures import fig7_figure as draw

    fig = draw(off, on, FIG7_GAMMA, FIG7_ONSET)
    path = Path(path)
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
