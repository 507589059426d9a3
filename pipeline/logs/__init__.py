"""Logs in and out: every reader returns a :class:`~pipeline.run.Run`.

:func:`read_run` picks the reader by the file's *content* (never its suffix):

=========  =========================================  =====================================
format     recognised by                              reader
=========  =========================================  =====================================
MCAP       magic ``\\x89MCAP0\\r\\n``                    :func:`read_mcap` (``/aero2/*`` topics),
                                                      else ``foreign_mcap.read_foreign_mcap``
Parquet    magic ``PAR1``                             :func:`read_parquet`
MAT        ``MATLAB ...`` header or HDF5 signature    ``mat.read_mat``
CSV        any other UTF-8 text                       :func:`read_csv`
=========  =========================================  =====================================

:func:`write_run` picks the writer by suffix (``.mcap``, ``.csv``, ``.parquet``/``.pq``)
and writes atomically (temporary file, then rename).

Hooks for the foreign-format readers (modules of this package, imported lazily;
while one is missing, :func:`read_run` raises :class:`~pipeline.errors.LogFormatError`
saying the format is "not supported yet"):

* ``pipeline.logs.mat.read_mat(path, mapping=None) -> Run`` -- MAT files;
* ``pipeline.logs.foreign_mcap.read_foreign_mcap(path, mapping=None) -> Run`` --
  MCAP files without ``/aero2/*`` topics, and every MCAP file when a mapping is given;
* ``pipeline.logs.mapping.apply_mapping_table(table, mapping)`` -- CSV/Parquet when a
  mapping is given. ``table`` is the raw :class:`pandas.DataFrame` from
  :func:`~pipeline.logs.tabular.read_csv_table` / ``read_parquet_table`` (file columns,
  integer index). It returns a DataFrame indexed by time [s] with canonical SI
  columns (``attrs["aero2_warnings"]``, ``attrs["aero2_mapping"]`` optional), which
  becomes a Run (labels from the file's ``aero2`` metadata if any) passed through
  ``pipeline.logs.validate.validate_run``; or it returns a finished :class:`Run`.

The native readers (:func:`read_mcap`, :func:`read_csv`, :func:`read_parquet` without
a mapping) do *not* resample or drop anything: they return exactly what was written.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pandas as pd

from ..errors import InputError, LogFormatError, MissingSignalError
from ..run import FaultLabels, Run, RunMeta
from ._sniff import FORMATS, check_path, detect_format
from .mcap_native import TOPICS, NotNativeMcapError, read_mcap, write_mcap
from .tabular import (read_csv, read_csv_table, read_parquet, read_parquet_table, table_to_run,
                      write_csv, write_parquet)

__all__ = [
    "read_run",
    "write_run",
    "detect_format",
    "FORMATS",
    "SUFFIXES",
    "read_mcap",
    "write_mcap",
    "read_csv",
    "write_csv",
    "read_parquet",
    "write_parquet",
    "read_csv_table",
    "read_parquet_table",
    "table_to_run",
    "TOPICS",
    "NotNativeMcapError",
]

#: Output suffix -> writer used by :func:`write_run`.
SUFFIXES = {".mcap": write_mcap, ".csv": write_csv, ".parquet": write_parquet, ".pq": write_parquet}


_BINARY_SUFFIXES = {".mcap": "an MCAP file", ".parquet": "a Parquet file", ".pq": "a Parquet file",
                    ".mat": "a MAT file"}


def _hook(module: str, func: str, unsupported: str):
    """The function ``pipeline.logs.<module>.<func>``, or LogFormatError(unsupported)."""
    full = f"{__name__}.{module}"
    try:
        mod = importlib.import_module(full)
    except ModuleNotFoundError as e:
        if e.name == full:
            raise LogFormatError(unsupported) from None
        raise LogFormatError(f"{unsupported.split(';')[0]}: needs the missing package {e.name!r}") from None
    fn = getattr(mod, func, None)
    if fn is None:
        raise LogFormatError(unsupported)
    return fn


def read_run(path, mapping=None) -> Run:
    """Read any supported log into a :class:`Run`, choosing the reader by content.

    Parameters
    ----------
    path : str or path-like
        The log file; its suffix is ignored.
    mapping : optional
        Column/topic mapping for logs not in the canonical layout (see
        :mod:`pipeline.logs.mapping`); with a mapping, MCAP files go to the foreign
        MCAP reader and CSV/Parquet tables through ``apply_mapping_table``.

    Returns
    -------
    Run

    Raises
    ------
    InputError
        ``no such file: X``, or X is a directory.
    LogFormatError
        Unrecognised, empty or damaged file; format not supported yet.
    MissingSignalError
        The log lacks state or command signals.
    """
    p = check_path(path)
    fmt = detect_format(p)
    if fmt == "mcap":
        if mapping is not None:
            return _hook("foreign_mcap", "read_foreign_mcap",
                         f"{p}: mapping MCAP topics is not supported yet")(p, mapping=mapping)
        try:
            return read_mcap(p)
        except NotNativeMcapError as e:
            reader = _hook("foreign_mcap", "read_foreign_mcap", f"{e}; foreign MCAP logs are not supported yet")
            return reader(p, mapping=None)
    if fmt == "mat":
        return _hook("mat", "read_mat", f"{p} is a MAT file; MAT logs are not supported yet")(p, mapping=mapping)
    if mapping is None:
        if fmt == "parquet":
            return read_parquet(p)
        try:
            return read_csv(p)
        except (LogFormatError, MissingSignalError) as e:
            if p.suffix.lower() in _BINARY_SUFFIXES:  # say why a ".mcap" is read as CSV
                raise type(e)(f"{p} is not {_BINARY_SUFFIXES[p.suffix.lower()]} (wrong magic bytes); "
                              f"read as CSV text, it fails: {e}") from None
            raise
    table, record = read_csv_table(p) if fmt == "csv" else read_parquet_table(p)
    apply = _hook("mapping", "apply_mapping_table", f"{p}: column mappings are not supported yet")
    out = apply(table, mapping)
    if isinstance(out, Run):
        return out
    return _mapped_run(out, record, p, fmt)


def _mapped_run(frame: pd.DataFrame, record, p: Path, fmt: str) -> Run:
    """Run from ``apply_mapping_table``'s frame (time index, canonical SI columns), validated."""
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"apply_mapping_table returned {type(frame).__name__}; expected a DataFrame")
    warnings = list(frame.attrs.get("aero2_warnings", []))
    mapping_info = frame.attrs.get("aero2_mapping")
    frame = frame.copy()
    frame.attrs = {}
    if frame.index.name != "time" and "time" in frame.columns:
        frame = frame.set_index("time")
    if record is not None:
        meta, labels = Run.parse_metadata_record(record)
    else:
        meta, labels = RunMeta(sample_rate=float("nan"), source=fmt), FaultLabels()
    if meta.source in ("", "unknown"):
        meta.source = fmt
    meta.extra = {**meta.extra, "file": str(p), **({"mapping": mapping_info} if mapping_info else {})}
    validate = _hook("validate", "validate_run", f"{p}: validating mapped logs is not supported yet")
    return validate(Run(frame, meta, labels, warnings))


def write_run(run: Run, path) -> Path:
    """Write ``run`` in the format its suffix names, atomically.

    Parameters
    ----------
    run : Run
    path : str or path-like
        Ends in ``.mcap``, ``.csv``, ``.parquet`` or ``.pq``.

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    InputError
        Unknown suffix (or the writer's own checks).
    """
    p = Path(path)
    writer = SUFFIXES.get(p.suffix.lower())
    if writer is None:
        raise InputError(f"cannot tell the output format from {p.name!r}; "
                         f"use a suffix among {', '.join(SUFFIXES)}")
    if p.is_dir():
        raise InputError(f"{p} is a directory")
    writer(run, p)
    return p
