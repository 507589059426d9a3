"""One entry point per direction: :func:`read_run` picks the reader by content, :func:`write_run` the writer by suffix.

=========  =========================================  ==============================================
format     recognised by                              reader
=========  =========================================  ==============================================
MCAP       magic ``\\x89MCAP0\\r\\n``                    :func:`~pipeline.logs.mcap_reader.read_mcap`
                                                      (``/aero2/*`` topics), else
                                                      :func:`~pipeline.logs.foreign_mcap.read_foreign_mcap`
Parquet    magic ``PAR1``                             :func:`~pipeline.logs.tabular.read_parquet`
MAT        ``MATLAB ...`` header or HDF5 signature    :func:`~pipeline.logs.mat.read_mat`
CSV        any other UTF-8 text                       :func:`~pipeline.logs.tabular.read_csv`
=========  =========================================  ==============================================

With a mapping, MCAP files go to the foreign MCAP reader and CSV/Parquet tables
through :func:`~pipeline.logs.table_mapping.read_mapped_table`. Every reader
returns the same :class:`~pipeline.run.Run`. The native readers (MCAP, CSV,
Parquet without a mapping) do *not* resample or drop anything: they return
exactly what was written; the foreign ones end in
:func:`~pipeline.logs.validate.validate_run`.
"""

from __future__ import annotations

import importlib
from pathlib import Path

from ..errors import InputError, LogFormatError, MissingSignalError
from ..run import Run
from ._sniff import check_path, detect_format

# Each reader and writer is imported when a log needs it: reading a native MCAP log loads neither the
# foreign-format readers nor the mapping machinery nor the writers.

__all__ = ["SUFFIXES", "LOG_SUFFIXES", "read_run", "write_run", "collect_logs"]

#: Output suffix -> ``(module of pipeline.logs, function)`` of the writer :func:`write_run` uses.
SUFFIXES = {
    ".mcap": ("mcap_writer", "write_mcap"),
    ".csv": ("tabular", "write_csv"),
    ".parquet": ("tabular", "write_parquet"),
    ".pq": ("tabular", "write_parquet"),
}
#: Log suffixes :func:`collect_logs` picks up from a directory.
LOG_SUFFIXES = (".mcap", ".parquet", ".pq", ".csv", ".mat")

_BINARY_SUFFIXES = {
    ".mcap": "an MCAP file",
    ".parquet": "a Parquet file",
    ".pq": "a Parquet file",
    ".mat": "a MAT file",
}


def read_run(path, mapping=None) -> Run:
    """Read any supported log into a :class:`Run`, choosing the reader by content.

    Parameters
    ----------
    path : str or path-like
        The log file; its suffix is ignored.
    mapping : optional
        Column/topic mapping for logs not in the canonical layout (see
        :mod:`pipeline.logs.mapping`); with a mapping, MCAP files go to the foreign
        MCAP reader and CSV/Parquet tables through the mapping.

    Returns
    -------
    Run

    Raises
    ------
    InputError
        ``no such file: X``, or X is a directory.
    LogFormatError
        Unrecognised, empty or damaged file.
    MissingSignalError
        The log lacks state or command signals.
    """
    p = check_path(path)
    fmt = detect_format(p)
    if fmt == "mcap":
        if mapping is None:
            from .mcap_reader import NotNativeMcapError, read_mcap

            try:
                return read_mcap(p)
            except NotNativeMcapError:
                pass
        from .foreign_mcap import read_foreign_mcap

        return read_foreign_mcap(p, mapping=mapping)
    if fmt == "mat":
        from .mat import read_mat

        return read_mat(p, mapping=mapping)
    if mapping is not None:
        from .table_mapping import read_mapped_table

        return read_mapped_table(p, fmt, mapping)
    from .tabular import read_csv, read_parquet

    if fmt == "parquet":
        return read_parquet(p)
    try:
        return read_csv(p)
    except (LogFormatError, MissingSignalError) as e:
        if p.suffix.lower() in _BINARY_SUFFIXES:  # say why a ".mcap" is read as CSV
            raise type(e)(
                f"{p} is not {_BINARY_SUFFIXES[p.suffix.lower()]} (wrong magic bytes); read as CSV text, it fails: {e}"
            ) from None
        raise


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
    where = SUFFIXES.get(p.suffix.lower())
    if where is None:
        raise InputError(f"cannot tell the output format from {p.name!r}; use a suffix among {', '.join(SUFFIXES)}")
    if p.is_dir():
        raise InputError(f"{p} is a directory")
    module, name = where
    getattr(importlib.import_module(f"{__package__}.{module}"), name)(run, p)
    return p


def collect_logs(items) -> list[Path]:
    """Files named, and the logs (by suffix, :data:`LOG_SUFFIXES`) inside directories named, in order.

    Raises
    ------
    InputError
        A path that does not exist, or a directory without logs.
    """
    out = []
    for it in items:
        p = Path(it)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.is_file() and q.suffix.lower() in LOG_SUFFIXES)
            if not found:
                raise InputError(f"{p}: no logs ({', '.join(LOG_SUFFIXES)}) in this directory")
            out += found
        elif p.exists():
            out.append(p)
        else:
            raise InputError(f"no such file or directory: {p}")
    return out
