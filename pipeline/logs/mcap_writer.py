"""Write a :class:`~pipeline.run.Run` as the project's own MCAP log (layout: :mod:`pipeline.logs.mcap_schema`).

The messages are encoded topic by topic (one ``%`` template per sample over ``repr`` texts) and the file is
built in whole chunks by :func:`pipeline.logs.mcap_chunks.write_records`, byte for byte what mcap's
``Writer`` makes of the same messages.
"""

from __future__ import annotations

import contextlib
import logging
import os

import numpy as np

from .._io import atomic_write
from ..errors import InputError
from ..run import Run
from ..signals import REQUIRED_SIGNALS
from .mcap_chunks import write_records
from .mcap_schema import METADATA_NAME, T_FIELD, TOPICS, WRITER_LIBRARY, topic_schema

__all__ = ["write_mcap"]

log = logging.getLogger("pipeline")

_COMPRESSION = ("zstd", "lz4", "none")
_MAX_T = 9.2e9  # [s]; log_time in ns must fit int64 (about 290 years)


def _number(x: float) -> str | None:
    """JSON text of one float: repr (exact), ±1e999 for ±inf, None for NaN."""
    if x != x:
        return None
    if x in (float("inf"), float("-inf")):
        return "1e999" if x > 0 else "-1e999"
    return float.__repr__(x)


def _encode_topic(keys: list[str], cols: list[np.ndarray], t_text: list[str]) -> list[bytes]:
    """One JSON object per sample; ``cols[0]`` is the time column, ``t_text`` its repr."""
    template = "{" + ",".join(f'"{k}":%s' for k in keys) + "}"
    texts = [t_text] + [list(map(float.__repr__, c.tolist())) for c in cols[1:]]
    out = "\n".join(map(template.__mod__, zip(*texts))).encode().split(b"\n")
    bad = ~np.isfinite(np.column_stack(cols[1:])).all(axis=1)
    for i in np.flatnonzero(bad).tolist():  # NaN left out, inf as 1e999
        parts = []
        for k, c in zip(keys, cols):
            s = _number(float(c[i]))
            if s is not None:
                parts.append(f'"{k}":{s}')
        out[i] = ("{" + ",".join(parts) + "}").encode()
    return out


def _check_times(t: np.ndarray) -> np.ndarray:
    if t.size == 0:
        raise InputError("the run has no samples; nothing to write")
    if not np.isfinite(t).all():
        raise InputError("the run's time index holds NaN or inf")
    if t[0] < 0 or t[-1] > _MAX_T:
        raise InputError(f"sample times must lie in [0, {_MAX_T:.3g}] s for MCAP log_time; got {t[0]!r} ... {t[-1]!r}")
    ns = np.rint(t * 1e9).astype(np.int64)
    step = np.diff(ns)
    if (step <= 0).any():
        i = int(np.flatnonzero(step <= 0)[0])
        raise InputError(
            f"sample times must increase by at least 1 ns; index {i + 1} (t={t[i + 1]!r} s) follows t={t[i]!r} s"
        )
    return ns


def write_mcap(run: Run, path_or_stream, *, chunk_size: int = 1 << 20, compression: str = "zstd") -> None:
    """Write ``run`` as a native MCAP log.

    Parameters
    ----------
    run : Run
        Must carry the state and command signals; other canonical signals are
        written on their topics when present. Non-canonical columns are not
        written (logged as a warning). Values are written as float64.
    path_or_stream : str, path-like or binary file object
        A path is written atomically (temporary file, then rename).
    chunk_size : int, optional
        Uncompressed chunk size [bytes]; smaller chunks lose less of a cut-short file.
    compression : {"zstd", "lz4", "none"}, optional

    Raises
    ------
    MissingSignalError
        The run lacks a state or command signal.
    InputError
        Bad times (empty, non-finite, negative, not increasing by >= 1 ns),
        non-numeric values, or a bad ``compression``.
    """
    if not isinstance(run, Run):
        raise InputError(f"run must be a pipeline.run.Run; got {type(run).__name__}")
    if compression not in _COMPRESSION:
        raise InputError(f"compression must be one of {', '.join(_COMPRESSION)}; got {compression!r}")
    run.require(REQUIRED_SIGNALS, "writing an MCAP log")
    t = run.t
    ns = _check_times(t)
    known = {c for s in TOPICS for c in s.names}
    dropped = [c for c in run.data.columns if c not in known]
    if dropped:
        log.warning("not written to MCAP (not canonical signals): %s", ", ".join(map(str, dropped)))

    channels = []  # (spec, fields, encoded messages)
    t_text = list(map(float.__repr__, t.tolist()))
    for spec in TOPICS:
        fields = [(f, c) for f, c in spec.fields if c in run.data.columns]
        if not fields:
            continue
        try:
            cols = [run.data[c].to_numpy(dtype=np.float64) for _, c in fields]
        except (TypeError, ValueError) as e:
            raise InputError(f"{spec.topic}: signals must be numeric ({e})") from None
        msgs = _encode_topic([T_FIELD] + [f for f, _ in fields], [t] + cols, t_text)
        channels.append((spec, fields, msgs))

    with contextlib.ExitStack() as stack:
        if isinstance(path_or_stream, (str, os.PathLike)):
            stream = stack.enter_context(atomic_write(path_or_stream, "wb"))
        else:
            stream = path_or_stream
        write_records(
            stream,
            library=WRITER_LIBRARY,
            metadata=(METADATA_NAME, run.metadata_record()),
            topics=[(spec.schema_name, topic_schema(spec, fields), spec.topic) for spec, fields, _ in channels],
            log_times=ns,
            payloads=[msgs for _, _, msgs in channels],
            chunk_size=int(chunk_size),
            compression=compression,
        )
