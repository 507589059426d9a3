"""The :class:`Run`: the one in-memory currency of the pipeline.

A Run is uniformly sampled signals -- a :class:`pandas.DataFrame` indexed by time
in seconds (index name ``"time"``), one column per canonical signal in SI units
and radians (the schema: :mod:`pipeline.signals`) -- plus typed metadata
(:class:`RunMeta`) and fault labels (:class:`FaultLabels`, or None for an unlabelled
run: a real rig's log says nothing about its propellers, and must not pass for a healthy
one). Everything in the pipeline produces or consumes Runs; file formats live at the
edges (:mod:`pipeline.logs`).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
import pandas as pd

from aero2sim.labels import FaultLabels

from .errors import InputError, MissingSignalError

# The signal names live in pipeline.signals; these two are still imported from here by pipeline.diagnosis.
from .signals import COMMAND_SIGNALS, STATE_SIGNALS  # noqa: F401

__all__ = [
    "RUN_RECORD",
    "UNLABELLED",
    "FaultLabels",
    "RunMeta",
    "Run",
    "runs_from_simulation",
]

#: Name of the run-metadata record (:meth:`Run.metadata_record`) in every native log format: the MCAP
#: metadata record, the Parquet key-value metadata key and the CSV comment keys' prefix.
RUN_RECORD = "aero2.run"
#: ``location`` of an unlabelled run in the ``aero2.run`` record and in summaries.
UNLABELLED = "unlabelled"


@dataclass
class RunMeta:
    """Metadata of a run.

    Attributes
    ----------
    sample_rate : float
        Uniform sample rate of ``Run.data`` [Hz].
    source : str
        Where the run came from (``"simulation"``, ``"mcap"``, ``"mat"``, ``"csv"``...).
    seed, scenario, controller, model : optional
        Simulation provenance (seed of the run's random draws, scenario name,
        controller name, plant model ``"paper"``/``"hardware"``/...).
    extra : dict
        Anything else (JSON-serialisable): parameter variations, resampling notes...
    """

    sample_rate: float
    source: str = "unknown"
    seed: int | None = None
    scenario: str | None = None
    controller: str | None = None
    model: str | None = None
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> RunMeta:
        known = {f.name for f in fields(cls)}
        kw = {k: v for k, v in d.items() if k in known}
        extra = dict(kw.pop("extra", {}) or {})
        extra.update({k: v for k, v in d.items() if k not in known})
        return cls(extra=extra, **kw)


@dataclass
class Run:
    """Uniformly sampled signals plus metadata and labels.

    Attributes
    ----------
    data : pandas.DataFrame
        Index: time [s] named ``"time"``; columns: canonical signal names.
    meta : RunMeta
    labels : FaultLabels or None
        What is wrong with each rotor (simulated runs, logs labelled at ingest); None: unlabelled
        (the default; a real log read without labels). Never healthy by default.
    warnings : list of str
        Recoverable problems met while reading or building the run.
    """

    data: pd.DataFrame
    meta: RunMeta
    labels: FaultLabels | None = None
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self):
        if not isinstance(self.data, pd.DataFrame):
            raise InputError(f"Run.data must be a pandas DataFrame; got {type(self.data).__name__}")
        self.data.index.name = "time"

    # ---- convenience -------------------------------------------------
    @property
    def labelled(self) -> bool:
        """Whether the run carries fault labels (False: nothing is known about its faults)."""
        return self.labels is not None

    @property
    def location(self) -> str:
        """The labels' fault location (``none``, ``motor0``, ``motor1``, ``both``) or :data:`UNLABELLED`."""
        return UNLABELLED if self.labels is None else self.labels.location

    @property
    def t(self) -> np.ndarray:
        """Sample times [s], shape (T,)."""
        return self.data.index.to_numpy(dtype=float)

    @property
    def duration(self) -> float:
        """Last minus first sample time [s]."""
        t = self.t
        return float(t[-1] - t[0]) if t.size else 0.0

    @property
    def signals(self) -> tuple[str, ...]:
        return tuple(self.data.columns)

    def has(self, *names: str) -> bool:
        return all(n in self.data.columns for n in names)

    def missing(self, names) -> list[str]:
        return [n for n in names if n not in self.data.columns]

    def require(self, names, what: str = "this operation") -> None:
        """Raise :class:`MissingSignalError` listing any of ``names`` not present."""
        miss = self.missing(names)
        if miss:
            raise MissingSignalError(f"{what} needs signal(s) {', '.join(miss)}, which the run lacks")

    def array(self, names) -> np.ndarray:
        """Signals as a float array of shape (T, len(names))."""
        self.require(names)
        return self.data.loc[:, list(names)].to_numpy(dtype=float)

    def metadata_record(self) -> dict[str, str]:
        """The ``aero2.run`` MCAP metadata record: string values, JSON where structured.

        An unlabelled run has ``labels`` ``""`` and ``location`` :data:`UNLABELLED`; readers before
        this distinction read that as healthy, as they did every unlabelled log (the record's keys
        and types are unchanged, so files stay readable both ways).
        """
        m = self.meta
        return {
            "format_version": "1",
            "sample_rate": repr(float(m.sample_rate)),
            "source": str(m.source),
            "seed": "" if m.seed is None else str(int(m.seed)),
            "scenario": m.scenario or "",
            "controller": m.controller or "",
            "model": m.model or "",
            "labels": "" if self.labels is None else json.dumps(self.labels.to_dict(), sort_keys=True),
            "location": self.location,
            "extra": json.dumps(m.extra, sort_keys=True, default=_json_default),
        }

    @staticmethod
    def parse_metadata_record(rec: dict[str, str]) -> tuple[RunMeta, FaultLabels | None]:
        """Inverse of :meth:`metadata_record` (tolerant of missing keys; no or empty ``labels``: None)."""

        def opt(k):
            v = rec.get(k, "")
            return v if v != "" else None

        seed = opt("seed")
        meta = RunMeta(
            sample_rate=float(rec.get("sample_rate", "nan")),
            source=rec.get("source", "unknown") or "unknown",
            seed=None if seed is None else int(seed),
            scenario=opt("scenario"),
            controller=opt("controller"),
            model=opt("model"),
            extra=json.loads(rec["extra"]) if rec.get("extra") else {},
        )
        raw = json.loads(rec["labels"]) if rec.get("labels") else None
        if raw is not None and not isinstance(raw, dict):
            raise InputError(f"labels must be a JSON object; got {type(raw).__name__}")
        labels = None if raw is None else FaultLabels.from_dict(raw)
        return meta, labels


def _json_default(o: Any):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def runs_from_simulation(result) -> list[Run]:
    """Split an :class:`aero2sim.simulation.SimulationResult` into one :class:`Run` per run."""
    runs = []
    index = pd.Index(np.asarray(result.t, dtype=float), name="time")
    for i in range(result.signals.shape[0]):
        df = pd.DataFrame(result.signals[i], index=index, columns=list(result.names))
        meta = dict(result.meta[i])
        rm = RunMeta(
            sample_rate=float(result.sample_rate),
            source="simulation",
            seed=meta.pop("seed", None),
            scenario=meta.pop("scenario", None),
            controller=meta.pop("controller", None),
            model=meta.pop("model", None),
            extra=meta,
        )
        runs.append(Run(df, rm, result.labels[i]))
    return runs
