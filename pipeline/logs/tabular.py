"""Runs as tables: CSV and Parquet in the canonical layout.

Layout (both formats): a ``time`` column [s], then one column per signal, named
and scaled as in :mod:`pipeline.signals` (SI units, radians).
Non-canonical columns are kept (with a warning on reading). Run metadata and
labels travel with the table:

* **Parquet** -- the schema's key-value metadata holds ``aero2.run``: the JSON
  object of :meth:`Run.metadata_record` (string values);
* **CSV** -- leading comment lines ``# aero2.<key>: <value>``, one per key of
  :meth:`Run.metadata_record`, before the header row. Other ``#`` lines at the top
  are ignored.

CSV numbers are written with :func:`repr` (shortest exact form), so a CSV round
trip is exact to the bit; NaN is an empty field, ±inf is ``inf``/``-inf``.

:func:`read_csv_table` and :func:`read_parquet_table` return the raw table and the
metadata record without checking columns; the column-mapping reader
(:mod:`pipeline.logs.mapping`) starts from them.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import json
import logging
import os

import numpy as np
import pandas as pd

from .._io import atomic_write
from ..errors import InputError, LogFormatError, MissingSignalError
from ..run import RUN_RECORD, Run
from ..signals import REQUIRED_SIGNALS, canonical_order, is_canonical
from ._sniff import check_path, finish_run

__all__ = [
    "METADATA_KEY",
    "write_csv",
    "read_csv",
    "read_csv_table",
    "write_parquet",
    "read_parquet",
    "read_parquet_table",
    "table_to_run",
]

log = logging.getLogger("pipeline")

#: Parquet key-value metadata key, and CSV comment-key prefix (``aero2.``).
METADATA_KEY = RUN_RECORD
_CSV_PREFIX = "aero2."
TIME = "time"


def _check_run(run: Run, what: str) -> None:
    if not isinstance(run, Run):
        raise InputError(f"run must be a pipeline.run.Run; got {type(run).__name__}")
    run.require(REQUIRED_SIGNALS, what)
    if not np.isfinite(run.t).all():
        raise InputError("the run's time index holds NaN or inf")


def _name_of(source) -> str:
    return str(source) if isinstance(source, (str, os.PathLike)) else getattr(source, "name", "<stream>")


@contextlib.contextmanager
def _output(path_or_stream, mode: str):
    if isinstance(path_or_stream, (str, os.PathLike)):
        with atomic_write(path_or_stream, mode) as f:
            yield f
    else:
        yield path_or_stream


# --------------------------------------------------------------------------- CSV
def _csv_text(col: np.ndarray) -> list[str]:
    text = list(map(float.__repr__, col.tolist()))
    for i in np.flatnonzero(np.isnan(col)).tolist():
        text[i] = ""
    return text


def write_csv(run: Run, path_or_stream) -> None:
    """Write ``run`` as CSV: metadata comment lines, header row, exact numbers.

    Parameters
    ----------
    run : Run
        Needs the state and command signals; every column is written.
    path_or_stream : str, path-like or text file object
        A path is written atomically.

    Raises
    ------
    MissingSignalError, InputError
        Missing state/command signals, non-finite times, non-numeric columns or a
        metadata value holding a line break.
    """
    _check_run(run, "writing a CSV log")
    lines = []
    for key, value in run.metadata_record().items():
        if "\n" in value or "\r" in value:
            raise InputError(f"metadata {key!r} holds a line break; cannot write it to a CSV comment")
        lines.append(f"# {_CSV_PREFIX}{key}: {value}\n")
    head = io.StringIO()
    csv.writer(head, lineterminator="\n").writerow([TIME] + [str(c) for c in run.data.columns])
    try:
        cols = [run.t] + [run.data[c].to_numpy(dtype=np.float64) for c in run.data.columns]
    except (TypeError, ValueError) as e:
        raise InputError(f"signals must be numeric to write CSV ({e})") from None
    body = "\n".join(map(",".join, zip(*map(_csv_text, cols))))
    with _output(path_or_stream, "w") as f:
        f.write("".join(lines))
        f.write(head.getvalue())
        f.write(body)
        f.write("\n")


def _read_text(source) -> str:
    """Whole text of a path or a text/binary stream (UTF-8, optional BOM)."""
    if isinstance(source, (str, os.PathLike)):
        p = check_path(source)
        with open(p, encoding="utf-8-sig", newline="") as f:
            return f.read()
    data = source.read()
    return data.decode("utf-8-sig") if isinstance(data, bytes) else data


def read_csv_table(path_or_stream) -> tuple[pd.DataFrame, dict[str, str] | None]:
    """Read a CSV file as it is: the raw table and its ``aero2.*`` comment metadata.

    Parameters
    ----------
    path_or_stream : str, path-like or file object

    Returns
    -------
    table : pandas.DataFrame
        Columns as in the file (default integer index).
    record : dict of str to str, or None
        The ``# aero2.<key>: <value>`` lines, keys without the prefix; None if none.

    Raises
    ------
    LogFormatError
        Not UTF-8 text, or not parseable as CSV.
    """
    name = _name_of(path_or_stream)
    record: dict[str, str] = {}
    try:
        text = _read_text(path_or_stream)
    except UnicodeDecodeError:
        raise LogFormatError(f"{name} is not UTF-8 text") from None
    start = 0
    while text.startswith("#", start):  # leading comment lines
        end = text.find("\n", start)
        end = len(text) if end < 0 else end + 1
        body = text[start + 1 : end].rstrip("\r\n")
        body = body[1:] if body.startswith(" ") else body
        key, sep, value = body.partition(": ")
        if sep and key.startswith(_CSV_PREFIX):
            record[key[len(_CSV_PREFIX) :]] = value
        start = end
    body = text[start:]
    cut = bool(body) and not body.endswith("\n") and body.count("\n") >= 2
    if cut:  # the file ends mid-line (cut short): drop the partial last row
        body = body[: body.rfind("\n") + 1]
    try:
        table = pd.read_csv(io.StringIO(body))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as e:
        raise LogFormatError(f"{name} is not a readable CSV table ({str(e).strip() or type(e).__name__})") from None
    if cut:
        table.attrs["warnings"] = [
            f"{name} ends in the middle of a line (cut short?): its last, partial row was dropped"
        ]
    return table, (record or None)


def read_csv(path_or_stream) -> Run:
    """Read a CSV log in the canonical layout (see the module docstring).

    Raises
    ------
    LogFormatError
        Unreadable CSV, no or bad ``time`` column, non-numeric columns.
    MissingSignalError
        A state or command column is absent (the message lists the unknown ones).
    """
    table, record = read_csv_table(path_or_stream)
    return table_to_run(table, record, name=_name_of(path_or_stream), source="csv")


# --------------------------------------------------------------------------- Parquet
def write_parquet(run: Run, path_or_stream) -> None:
    """Write ``run`` as Parquet: ``time`` column, signals, ``aero2.run`` schema metadata.

    Parameters
    ----------
    run : Run
        Needs the state and command signals; every column is written.
    path_or_stream : str, path-like or binary file object
        A path is written atomically.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    _check_run(run, "writing a Parquet log")
    names = [TIME] + [str(c) for c in run.data.columns]
    if all(dt == np.float64 for dt in run.data.dtypes):
        # the usual run: its columns go to Arrow without a copy, under the schema pandas' conversion gives
        # with the columns required (_float_schema), without converting the frame through pandas' layer.
        # One to_numpy of the frame (a view of its float block, each column contiguous) rather than a lookup
        # per column name (~0.1 ms each on pandas' Arrow-backed string index)
        values = run.data.to_numpy()
        columns = [pa.array(run.t)] + [pa.array(values[:, j]) for j in range(values.shape[1])]
        table = pa.Table.from_arrays(columns, schema=_float_schema(tuple(names)))
    else:
        frame = run.data.reset_index()
        frame.columns = names
        table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[METADATA_KEY.encode()] = json.dumps(run.metadata_record(), sort_keys=True).encode()
    table = table.replace_schema_metadata(meta)
    # float signals rarely repeat: dictionary pages only cost time (3x) and bytes
    if isinstance(path_or_stream, (str, os.PathLike)):  # built in memory, written in one call
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink, use_dictionary=False)
        with atomic_write(path_or_stream, "wb") as f:
            f.write(sink.getvalue())
    else:
        pq.write_table(table, path_or_stream, use_dictionary=False)


@functools.lru_cache(maxsize=32)
def _float_schema(names: tuple[str, ...]):
    """The Arrow schema (with pandas' metadata) of a table of float64 columns ``names``, every column
    required (not nullable): a run's samples are numbers (NaN is a value, not a null), so its pages carry
    no definition levels, which cost a quarter of the writing time and nothing to a reader."""
    import pyarrow as pa

    inferred = pa.Schema.from_pandas(pd.DataFrame({n: np.empty(0) for n in names}), preserve_index=False)
    return pa.schema([f.with_nullable(False) for f in inferred], metadata=inferred.metadata)


def read_parquet_table(path_or_stream) -> tuple[pd.DataFrame, dict[str, str] | None]:
    """Read a Parquet file as it is: the raw table and its ``aero2.run`` metadata.

    Raises
    ------
    LogFormatError
        Not a readable Parquet file, or malformed ``aero2.run`` metadata.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    name = _name_of(path_or_stream)
    if isinstance(path_or_stream, (str, os.PathLike)):
        check_path(path_or_stream)
    try:
        table = pq.read_table(path_or_stream)
    except (pa.ArrowException, OSError, ValueError) as e:
        raise LogFormatError(f"{name} is not a readable Parquet file ({e})") from None
    record = None
    raw = (table.schema.metadata or {}).get(METADATA_KEY.encode())
    if raw is not None:
        try:
            record = json.loads(raw)
            if not isinstance(record, dict):
                raise ValueError("not a JSON object")
        except ValueError as e:
            raise LogFormatError(f"{name}: the {METADATA_KEY} metadata is malformed ({e})") from None
    frame = table.to_pandas()
    if frame.index.name == TIME and TIME not in frame.columns:
        frame = frame.reset_index()
    return frame, record


def read_parquet(path_or_stream) -> Run:
    """Read a Parquet log in the canonical layout (see the module docstring).

    Raises
    ------
    LogFormatError, MissingSignalError
        As :func:`read_csv`.
    """
    table, record = read_parquet_table(path_or_stream)
    return table_to_run(table, record, name=_name_of(path_or_stream), source="parquet")


# --------------------------------------------------------------------------- checks
def table_to_run(table: pd.DataFrame, record: dict[str, str] | None, *, name: str, source: str) -> Run:
    """Build a :class:`Run` from a table in the canonical layout.

    Parameters
    ----------
    table : pandas.DataFrame
        A ``time`` column [s] and canonical signal columns (extra columns are
        kept with a warning).
    record : dict or None
        :meth:`Run.metadata_record`-style metadata; None estimates the sample
        rate from ``time`` and leaves labels empty.
    name : str
        File name for messages.
    source : str
        ``RunMeta.source`` when the record has none (``"csv"``, ``"parquet"``).

    Raises
    ------
    LogFormatError
        No/non-numeric/non-finite/non-increasing ``time``, non-numeric signal columns.
    MissingSignalError
        State or command columns absent; the message lists the unknown columns.
    """
    cols = [str(c) for c in table.columns]
    table = table.set_axis(cols, axis=1)
    if TIME not in cols:
        raise LogFormatError(f"{name} has no '{TIME}' column [s]; columns found: {', '.join(cols) or 'none'}")
    signals = [c for c in cols if c != TIME]
    missing = [c for c in REQUIRED_SIGNALS if c not in signals]
    unknown = [c for c in signals if not is_canonical(c)]
    if missing:
        hint = (
            (
                f"; unknown column(s): {', '.join(unknown)} -- give a column mapping "
                "(docs/log-format.md, 'Foreign formats and mappings')"
            )
            if unknown
            else ""
        )
        raise MissingSignalError(f"{name} lacks required column(s) {', '.join(missing)}{hint}")
    bad = [c for c in cols if not (pd.api.types.is_numeric_dtype(table[c]) or pd.api.types.is_bool_dtype(table[c]))]
    if bad:
        raise LogFormatError(f"{name}: column(s) {', '.join(bad)} are not numeric")
    t = table[TIME].to_numpy(dtype=np.float64)
    if t.size == 0:
        raise LogFormatError(f"{name} holds no samples")
    if not np.isfinite(t).all():
        raise LogFormatError(f"{name}: the '{TIME}' column holds empty, NaN or inf values")
    step = np.diff(t)
    if (step <= 0).any():
        i = int(np.flatnonzero(step <= 0)[0]) + 1
        raise LogFormatError(f"{name}: '{TIME}' must increase; row {i} (t={t[i]!r}) follows t={t[i - 1]!r}")
    order = canonical_order(signals)
    data = pd.DataFrame({c: table[c].to_numpy(dtype=np.float64) for c in order}, index=pd.Index(t, name=TIME))
    warnings = list(table.attrs.get("warnings", []))
    if unknown:
        warnings.append(f"{name}: kept non-canonical column(s) as they are: {', '.join(unknown)}")
    return finish_run(data, record, warnings, name=name, source=source, what=f"{METADATA_KEY} metadata")
