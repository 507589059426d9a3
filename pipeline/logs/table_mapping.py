"""CSV and Parquet tables in a foreign layout: a mapping applied to their columns, then validated.

:func:`read_mapped_table` is the reader :func:`pipeline.logs.read_run` uses for a
CSV or Parquet file with a mapping: it reads the table as it is
(:func:`~pipeline.logs.tabular.read_csv_table`, ``read_parquet_table``), applies
the mapping (:func:`apply_mapping_table`: columns by name or by position, units to
SI, time from a column or the mapping's sample rate) and validates the result
(:func:`~pipeline.logs.validate.validate_run`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import InputError, MissingSignalError
from ..run import Run, RunMeta
from ._hints import did_you_mean
from .mapping import parse_mapping
from .tabular import read_csv_table, read_parquet_table
from .validate import validate_run

__all__ = ["apply_mapping_table", "read_mapped_table"]


def read_mapped_table(path: Path, fmt: str, mapping: Any) -> Run:
    """Read the CSV (``fmt == "csv"``) or Parquet table ``path`` through ``mapping``; a validated Run.

    Labels and provenance come from the file's ``aero2.run`` metadata when it has
    them; ``meta.extra`` records the file and the mapping.

    Raises
    ------
    LogFormatError, MissingSignalError, InputError
        Unreadable table, mapped columns absent, or what validation refuses.
    """
    p = Path(path)
    table, record = read_csv_table(p) if fmt == "csv" else read_parquet_table(p)
    frame = apply_mapping_table(table, mapping)
    warnings = list(frame.attrs.get("aero2_warnings", []))
    mapping_info = frame.attrs.get("aero2_mapping")
    frame = frame.copy()
    frame.attrs = {}
    if record is not None:
        meta, labels = Run.parse_metadata_record(record)
    else:
        meta, labels = RunMeta(sample_rate=float("nan"), source=fmt), None
    if meta.source in ("", "unknown"):
        meta.source = fmt
    meta.extra = {**meta.extra, "file": str(p), **({"mapping": mapping_info} if mapping_info else {})}
    return validate_run(Run(frame, meta, labels, warnings))


def _time_column(df: pd.DataFrame) -> str | None:
    lower = {str(c).lower(): c for c in df.columns}
    for n in ("time", "t", "timestamp", "time_s", "t_s"):
        if n in lower:
            return lower[n]
    return None


def apply_mapping_table(df: pd.DataFrame, mapping: Any) -> pd.DataFrame:
    """Apply a mapping to a table read from CSV or Parquet.

    Parameters
    ----------
    df : pandas.DataFrame
        The table as read: foreign column names, time in a column (or as the index):
        numbers (scaled by the time unit) or date-times (seconds from the first).
    mapping : Mapping or anything :func:`parse_mapping` takes
        ``fields`` layout: ``column=signal`` pairs; ``rows`` layout: columns by
        position (a preset such as ``quanser-pd-2dof`` on a 7-column table).

    Returns
    -------
    pandas.DataFrame
        Index: time [s] named ``"time"`` (float64); columns: canonical names in SI
        units (float64). ``attrs["aero2_warnings"]`` lists the mapping's warnings and
        ``attrs["aero2_mapping"]`` describes the mapping; the result is not yet
        validated (call :func:`pipeline.logs.validate.validate_run` on the Run).

    Raises
    ------
    InputError
        A mapped column is absent, the column count does not fit a ``rows``
        mapping, or a column is not numeric.
    MissingSignalError
        No time column and no ``sample_rate`` in the mapping.
    """
    m = parse_mapping(mapping)
    if m is None:
        raise InputError("apply_mapping_table needs a mapping")
    if not isinstance(df, pd.DataFrame):
        raise InputError(f"df must be a pandas DataFrame; got {type(df).__name__}")
    cols: dict[str, np.ndarray] = {}
    t: np.ndarray | None = None
    if m.layout == "rows":
        if not isinstance(df.index, pd.RangeIndex) and m.n_rows == df.shape[1] + 1:
            df = df.reset_index()
        if m.n_rows != df.shape[1]:
            raise InputError(
                f"{m.label} describes {m.n_rows} columns but the table has {df.shape[1]} "
                f"({', '.join(map(str, df.columns[:12]))})"
            )
        for s in m.signals:
            cols[s.canonical] = s.convert(_numeric(df.iloc[:, s.row], df.columns[s.row]))
        if m.time is not None:
            t = m.time.convert(_time_seconds(df.iloc[:, m.time.row], df.columns[m.time.row]))
    else:
        present = {str(c): c for c in df.columns}
        for s in m.signals:
            if s.source not in present:
                hint = did_you_mean(s.source, list(present))
                raise InputError(
                    f"column {s.source!r} (for {s.canonical}) is not in the table{hint}; "
                    f"columns: {', '.join(list(present)[:20])}"
                )
            cols[s.canonical] = s.convert(_numeric(df[present[s.source]], s.source))
        if m.time is not None:
            if m.time.source not in present:
                if str(df.index.name) == m.time.source:
                    t = m.time.convert(_time_seconds(df.index.to_series(), m.time.source))
                else:
                    raise InputError(
                        f"time column {m.time.source!r} is not in the table; columns: {', '.join(list(present)[:20])}"
                    )
            else:
                t = m.time.convert(_time_seconds(df[present[m.time.source]], m.time.source))
    if t is None:
        tc = _time_column(df)
        if tc is not None:
            t = _time_seconds(df[tc], tc)
        elif df.index.name is not None and str(df.index.name).lower() in ("time", "t", "timestamp"):
            t = _time_seconds(df.index.to_series(), df.index.name)
        elif m.sample_rate:
            t = np.arange(len(df), dtype=np.float64) / m.sample_rate
        else:
            raise MissingSignalError(
                f"{m.label}: the table has no time column (time/t/timestamp); map one "
                "(e.g. 'stamp[ms]=time') or give sample_rate in a YAML mapping"
            )
    out = pd.DataFrame(cols, index=pd.Index(np.asarray(t, dtype=np.float64), name="time"))
    out.attrs["aero2_warnings"] = list(m.warnings)
    out.attrs["aero2_mapping"] = m.to_dict()
    return out


def _time_seconds(col: pd.Series, name: Any) -> np.ndarray:
    """Time column as float seconds: numbers as they are; datetimes/durations from the first one."""
    if pd.api.types.is_datetime64_any_dtype(col) or pd.api.types.is_timedelta64_dtype(col):
        return ((col - col.iloc[0]) / pd.Timedelta(1, "s")).to_numpy(dtype=np.float64)
    try:
        return _numeric(col, name)
    except InputError:
        try:
            stamps = pd.to_datetime(col, errors="raise", format="mixed")
        except (ValueError, TypeError):
            raise InputError(f"time column {name!r} is neither numbers nor date-times (e.g. {col.iloc[0]!r})") from None
        return ((stamps - stamps.iloc[0]) / pd.Timedelta(1, "s")).to_numpy(dtype=np.float64)


def _numeric(col: pd.Series, name: Any) -> np.ndarray:
    try:
        return pd.to_numeric(col, errors="raise").to_numpy(dtype=np.float64)
    except (ValueError, TypeError):
        bad = next((v for v in col if not _is_number(v)), None)
        raise InputError(f"column {name!r} is not numeric (e.g. {bad!r})") from None


def _is_number(v: Any) -> bool:
    try:
        float(v)
        return True
    except (TypeError, ValueError):
        return False
