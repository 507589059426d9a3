"""Sniffing: which format a file holds (by content), and what its time axis says.

Shared by the readers in :mod:`pipeline.logs`; nothing here opens a file for
writing. :func:`finish_run` is the common last step of the native readers.
"""

from __future__ import annotations

import codecs
import logging
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError, LogFormatError
from ..run import Run, RunMeta

log = logging.getLogger("pipeline")

__all__ = [
    "MCAP_MAGIC",
    "PARQUET_MAGIC",
    "HDF5_MAGIC",
    "FORMATS",
    "detect_format",
    "check_path",
    "estimate_sample_rate",
    "finish_run",
]

MCAP_MAGIC = b"\x89MCAP0\r\n"
PARQUET_MAGIC = b"PAR1"
HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
_MAT_TEXT = b"MATLAB"  # "MATLAB 5.0 MAT-file" (v5-v7) and "MATLAB 7.3 MAT-file" (HDF5)
_HEAD = 4096

#: Values :func:`detect_format` returns.
FORMATS = ("mcap", "parquet", "mat", "csv")


def check_path(path) -> Path:
    """Return ``path`` as a :class:`~pathlib.Path` if it names an existing file.

    Raises
    ------
    InputError
        ``"no such file: X"``, or X is a directory.
    """
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p} is a directory, not a log file")
    if not p.exists():
        raise InputError(f"no such file: {p}")
    return p


def detect_format(path) -> str:
    """Tell a log's format from its first bytes, whatever its suffix.

    Parameters
    ----------
    path : str or path-like
        An existing file.

    Returns
    -------
    str
        One of :data:`FORMATS`: ``"mcap"`` (MCAP magic ``\\x89MCAP0\\r\\n``),
        ``"parquet"`` (``PAR1``), ``"mat"`` (a ``MATLAB ...`` header, or the HDF5
        signature at byte 0 or 512 as in MAT 7.3, or -- MAT v4 has no signature --
        unrecognised binary content named ``*.mat``), ``"csv"`` (UTF-8 text
        without NUL bytes).

    Raises
    ------
    InputError
        No such file, or a directory.
    LogFormatError
        The file is empty or is none of the above.
    """
    p = check_path(path)
    with open(p, "rb") as f:
        head = f.read(_HEAD)
    if not head:
        raise LogFormatError(f"{p} is empty")
    if head.startswith(MCAP_MAGIC):
        return "mcap"
    if head.startswith(PARQUET_MAGIC):
        return "parquet"
    if head.startswith(_MAT_TEXT) or head.startswith(HDF5_MAGIC) or head[512:520] == HDF5_MAGIC:
        return "mat"
    if b"\x00" not in head:
        try:  # final=False: a multi-byte character cut at the 4 KiB boundary is fine
            codecs.getincrementaldecoder("utf-8")().decode(head, final=False)
            return "csv"
        except UnicodeDecodeError:
            pass
    if p.suffix.lower() == ".mat":  # MAT v4 has no signature
        return "mat"
    raise LogFormatError(
        f"{p} is not a recognised log format (expected MCAP, Parquet, MAT or CSV text); it starts with {head[:8]!r}"
    )


def estimate_sample_rate(t: np.ndarray) -> tuple[float, str | None]:
    """Sample rate from sample times, and a warning if the steps are uneven.

    Parameters
    ----------
    t : ndarray, shape (T,)
        Sample times [s], increasing.

    Returns
    -------
    rate : float
        ``1 / median(diff(t))`` [Hz]; NaN with fewer than two samples.
    warning : str or None
        Set when some step differs from the median by more than 1 %.
    """
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return float("nan"), "fewer than two samples: sample rate unknown"
    dt = np.diff(t)
    med = float(np.median(dt))
    if not med > 0:
        return float("nan"), "sample times do not increase: sample rate unknown"
    worst = float(np.max(np.abs(dt - med)))
    warn = None
    if worst > 0.01 * med:
        warn = f"time steps are not uniform: median {med:.6g} s, from {dt.min():.6g} to {dt.max():.6g} s"
    return 1.0 / med, warn


def finish_run(
    data: pd.DataFrame, record: dict[str, str] | None, warnings: list[str], *, name: str, source: str, what: str
) -> Run:
    """Build the :class:`Run` of a native log from its signals and ``aero2.run`` record.

    ``what`` names the metadata in messages. Without a record the run is unlabelled (labels None) and
    the sample rate is estimated from the time axis. Warnings saved at ingest time
    (``extra["ingest_warnings"]``) are listed again, after the reader's own.
    """
    if record is not None:
        try:
            meta, labels = Run.parse_metadata_record(record)
        except (ValueError, TypeError, KeyError, InputError) as e:
            raise LogFormatError(f"{name}: the {what} is malformed ({e})") from None
    else:
        meta, labels = RunMeta(sample_rate=float("nan"), source=source), None
        warnings.append(f"{name} has no {what}: unlabelled, sample rate estimated")
    if meta.source in ("", "unknown"):
        meta.source = source
    if not np.isfinite(meta.sample_rate):
        meta.sample_rate, why = estimate_sample_rate(data.index.to_numpy(dtype=float))
        if why:
            warnings.append(why)
    saved = meta.extra.get("ingest_warnings") if isinstance(meta.extra, dict) else None
    if isinstance(saved, list):
        warnings.extend(f"at ingest: {w}" for w in saved if isinstance(w, str))
    for w in warnings:
        log.info("%s", w)
    return Run(data, meta, labels, warnings)
