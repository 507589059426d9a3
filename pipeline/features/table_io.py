"""Feature tables on disk: Parquet (``.parquet``, ``.pq``) or CSV, chosen by the file's suffix."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .._io import atomic_write
from ..errors import InputError

__all__ = ["TABLE_SUFFIXES", "table_format", "write_table", "read_table"]

#: Suffix -> format of a feature table file.
TABLE_SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}


def table_format(path, what: str = "a feature table") -> str:
    """``"parquet"`` or ``"csv"`` for ``path``'s suffix; one-line :class:`InputError` otherwise."""
    path = Path(path)
    fmt = TABLE_SUFFIXES.get(path.suffix.lower())
    if fmt is None:
        raise InputError(f"{what} must end in .parquet, .pq or .csv; got {path.name!r}")
    return fmt


def write_table(df: pd.DataFrame, path, what: str = "a feature table") -> Path:
    """Write ``df`` (index kept, ``attrs`` kept in Parquet) atomically; the suffix picks the format."""
    path = Path(path)
    if table_format(path, what) == "parquet":
        with atomic_write(path) as f:
            df.to_parquet(f)
    else:
        with atomic_write(path, "w") as f:
            df.to_csv(f)
    return path


def read_table(path, what: str = "a feature table") -> pd.DataFrame:
    """A feature table from Parquet or CSV (first column the index = run name)."""
    path = Path(path)
    fmt = table_format(path, what)
    if not path.exists():
        raise InputError(f"no such file: {path}")
    try:
        return pd.read_parquet(path) if fmt == "parquet" else pd.read_csv(path, index_col=0)
    except (ValueError, OSError, TypeError, KeyError) as e:  # TypeError, KeyError: damaged pandas metadata in Parquet
        why = " ".join(str(e).split())[:120]  # one line: pandas' parser messages end with a newline
        raise InputError(f"{path}: not a readable feature table ({type(e).__name__}: {why})") from None
