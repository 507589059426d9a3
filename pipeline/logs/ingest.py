"""Convert any supported log into the project's format: read, set labels, write (``aero2 ingest``).

:func:`ingest` reads a file with :func:`~pipeline.logs.read_run` (MCAP from any tool,
MAT, CSV, Parquet; format detected from the content; a mapping for foreign
layouts), applies labels given as text (:func:`pipeline.labels.parse_labels`) and
writes the Run atomically with :func:`~pipeline.logs.write_run` (format from the
output's suffix; normally ``.mcap``). Warnings met on the way go into the output's
run metadata (``meta.extra["ingest_warnings"]``), since the formats have no other
place for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..labels import parse_labels
from ..run import Run
from .dispatch import SUFFIXES, read_run, write_run

__all__ = ["IngestResult", "ingest"]


@dataclass
class IngestResult:
    """What :func:`ingest` read and wrote.

    Attributes
    ----------
    run : Run
        The run as written (labels set, ``Run.warnings`` from reading it).
    source : str
        The input file, as given.
    written : pathlib.Path
        The output file.
    """

    run: Run
    source: str
    written: Path

    def summary(self) -> dict:
        """JSON-ready summary: ``file, out, source, samples, sample_rate_hz, duration_s, signals, mapping,
        location, warnings`` (``mapping`` is the origin of the mapping used, or None; ``location`` is
        ``"unlabelled"`` for a log without labels)."""
        run = self.run
        mapping = run.meta.extra.get("mapping")
        return {
            "file": self.source,
            "out": str(self.written),
            "source": run.meta.source,
            "samples": int(len(run.data)),
            "sample_rate_hz": float(run.meta.sample_rate),
            "duration_s": float(run.duration),
            "signals": list(run.signals),
            "mapping": mapping.get("origin") if isinstance(mapping, dict) else None,
            "location": run.location,
            "warnings": list(run.warnings),
        }


def ingest(path, out, mapping: Any = None, labels: str | None = None) -> IngestResult:
    """Read ``path``, set ``labels``, write ``out``.

    Parameters
    ----------
    path : str or path-like
        Input log, any supported format.
    out : str or path-like
        Output file; its suffix (:data:`~pipeline.logs.dispatch.SUFFIXES`) picks the format.
    mapping : optional
        Mapping for a foreign layout (:func:`pipeline.logs.mapping.parse_mapping`).
    labels : str, optional
        Fault labels as text (:func:`pipeline.labels.parse_labels`), on top of the file's own.

    Returns
    -------
    IngestResult

    Raises
    ------
    PipelineError
        Any problem with the input, the mapping, the labels or the output name (the
        output name is checked before the input is read).
    """
    src, dst = Path(path), Path(out)
    if dst.suffix.lower() not in SUFFIXES:  # say so before reading a long log
        raise InputError(f"--out {dst.name!r}: cannot tell the output format; use a suffix among {', '.join(SUFFIXES)}")
    if src.exists() and dst.exists() and src.resolve() == dst.resolve():
        raise InputError(f"--out {dst} is the input file; write to another file")

    run = read_run(src, mapping=mapping)
    if labels:
        run.labels = parse_labels(labels, run.labels)
    if run.warnings:  # kept in the output's metadata: formats have no other place for them
        run.meta.extra = {**run.meta.extra, "ingest_warnings": list(run.warnings)}
    return IngestResult(run, str(path), write_run(run, dst))
