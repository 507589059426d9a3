"""Read the project's own MCAP log back into a :class:`~pipeline.run.Run`, exactly.

A log this project wrote is decoded in bulk, chunk by chunk (:mod:`pipeline.logs.mcap_bulk`:
no Python object per message). Every other file -- another writer's, damaged, cut short,
unindexed -- is streamed with mcap's sequential ``StreamReader`` (one chunk in memory at a
time; records longer than the file are refused), keeping the messages of the topics asked
for and decoding them in batches of 16 384 with one :func:`json.loads` over
``b"[" + b",".join(datas) + b"]"`` each, so memory grows with the samples read, not with the
messages. Both give the same Run. A cut-short or damaged file gives the readable prefix
with a warning when state and command samples survive, else
:class:`~pipeline.errors.LogFormatError`.

The layout: :mod:`pipeline.logs.mcap_schema`.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from operator import itemgetter
from typing import IO

import numpy as np
import pandas as pd
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from ..errors import InputError, LogFormatError, MissingSignalError
from ..run import Run
from ..signals import SignalGroup, canonical_order
from ._sniff import MCAP_MAGIC, check_path, finish_run
from .mcap_bulk import BulkLog, read_bulk
from .mcap_schema import METADATA_NAME, T_FIELD, resolve_topics, topic_by_name

try:  # optional codecs of the mcap package; only their error classes are needed
    import zstandard as _zstd
except ImportError:  # pragma: no cover
    _zstd = None

__all__ = ["NotNativeMcapError", "read_mcap"]

# Everything a damaged or cut-short file can make the mcap reader (or our decoding) raise.
_DAMAGE: tuple[type[BaseException], ...] = (
    McapError,
    struct.error,
    EOFError,
    ValueError,
    KeyError,
    IndexError,
    OverflowError,
    RuntimeError,  # lz4.frame
    OSError,  # a damaged summary offset makes the reader seek before the start
    MemoryError,  # a damaged length beyond the record size limit
) + ((_zstd.ZstdError,) if _zstd is not None else ())


class NotNativeMcapError(LogFormatError):
    """A valid MCAP file without any ``/aero2/*`` topic (a foreign log)."""

    def __init__(self, name: str, topics: Iterable[str]):
        self.topics = sorted(set(topics))
        shown = ", ".join(self.topics[:8]) + (" ..." if len(self.topics) > 8 else "")
        super().__init__(f"{name} is an MCAP file without /aero2/* topics (it has: {shown or 'none'})")


@dataclass
class _Topic:
    """Messages of one topic, decoded in batches as they are read (bounded memory)."""

    spec: SignalGroup
    schema: bytes | None
    encoding: str
    datas: list = field(default_factory=list)  # undecoded message bytes of the current batch
    times: list = field(default_factory=list)  # their log_time [ns]
    parts: list = field(default_factory=list)  # decoded batches: (log_time int64 (n,), values (n, k))
    keys: list | None = None  # JSON keys read, in order ("t" first when present)
    notes: list = field(default_factory=list)  # warnings met while decoding
    error: str | None = None  # first decoding error; the topic is unusable
    count: int = 0  # messages decoded so far

    @property
    def n(self) -> int:
        return self.count + len(self.datas)

    def add(self, data: bytes, log_time: int) -> None:
        self.datas.append(data)
        self.times.append(log_time)
        if len(self.datas) >= _BATCH:
            self.flush()

    def flush(self) -> None:
        """Decode the buffered messages into one array batch."""
        if not self.datas:
            return
        datas, times = self.datas, self.times
        self.datas, self.times = [], []
        if self.error is not None:
            return
        try:
            self._decode_batch(datas, times)
        except _BadMessage as e:
            self.error = str(e)

    def _decode_batch(self, datas: list, times: list) -> None:
        topic = self.spec.topic
        if self.encoding != "json":
            raise _BadMessage(f"{topic} uses message encoding {self.encoding!r}; native aero2 logs use JSON")
        try:
            objs = json.loads(b"[" + b",".join(datas) + b"]")
        except ValueError as e:
            raise _BadMessage(f"a message on {topic} is not valid JSON ({e})") from None
        if self.keys is None:
            fields = _fields_of(self, objs)
            known = dict(self.spec.fields)
            unknown = [k for k in fields if k not in known and k != T_FIELD]
            if unknown:
                self.notes.append(f"{topic}: ignored unknown field(s) {', '.join(unknown)}")
            self.keys = ([T_FIELD] if T_FIELD in fields else []) + [k for k, _ in self.spec.fields if k in fields]
        getkeys = self.keys
        try:
            if len(getkeys) == 1:
                rows = [(d[getkeys[0]],) for d in objs]
            else:
                rows = list(map(itemgetter(*getkeys), objs))
        except (KeyError, TypeError):  # left-out fields are NaN
            try:
                rows = [[d.get(k) for k in getkeys] for d in objs]
            except AttributeError:
                raise _BadMessage(f"a message on {topic} is not a JSON object") from None
        try:
            arr = np.array(rows, dtype=np.float64).reshape(len(objs), len(getkeys))
        except (TypeError, ValueError):
            raise _BadMessage(f"{topic} holds a non-numeric value") from None
        self.parts.append((np.array(times, dtype=np.int64), arr))
        self.count += len(objs)


class _BadMessage(Exception):
    """A message that cannot be decoded (raised as LogFormatError once reading is done)."""


#: messages decoded per batch: bounds the undecoded bytes held at once
_BATCH = 16384


@dataclass
class _Raw:
    topics: dict[str, _Topic]
    all_topics: set[str]
    record: dict[str, str] | None
    damage: str | None  # why the file could not be read to its end


def _size_limit(f: IO[bytes]) -> int | None:
    """No record can be longer than the file: a damaged length must not allocate terabytes."""
    if not f.seekable():
        return None
    here = f.tell()
    size = f.seek(0, io.SEEK_END)
    f.seek(here)
    return max(size, 1)


def _collect_stream(f: IO[bytes], wanted: list[SignalGroup]) -> _Raw:
    """Read sequentially (no index needed); stop at the first damage and say why."""
    want = {s.topic for s in wanted}
    raw = _Raw({}, set(), None, None)
    schemas: dict[int, bytes] = {}
    sinks: dict[int, Callable] = {}
    try:
        for rec in StreamReader(f, skip_magic=True, record_size_limit=_size_limit(f)).records:
            if isinstance(rec, Message):
                sink = sinks.get(rec.channel_id)
                if sink is not None:
                    sink(rec.data, rec.log_time)
            elif isinstance(rec, Channel):
                raw.all_topics.add(rec.topic)
                if rec.topic in want and rec.id not in sinks:
                    tp = raw.topics.get(rec.topic)
                    if tp is None:
                        tp = raw.topics[rec.topic] = _Topic(
                            topic_by_name(rec.topic), schemas.get(rec.schema_id), rec.message_encoding
                        )
                    sinks[rec.id] = tp.add
            elif isinstance(rec, Schema):
                schemas[rec.id] = rec.data
            elif isinstance(rec, Metadata) and rec.name == METADATA_NAME and raw.record is None:
                raw.record = dict(rec.metadata)
    except _DAMAGE as e:
        raw.damage = _why(e)
    return raw


def _why(e: BaseException) -> str:
    if isinstance(e, (EndOfFile, EOFError, struct.error)):
        return "it ends early"
    return f"{type(e).__name__}: {e}" if str(e) else type(e).__name__


def _collect(f: IO[bytes], wanted: list[SignalGroup], name: str) -> _Raw:
    """Check the magic, then read the file sequentially.

    A sequential read is used even when the file has an index: the native writer puts
    every topic in the same chunks, so the index saves no decompression, and mcap's
    indexed iteration in file order queues every message of the file before yielding
    the first (a 10-minute log then needs ~1 GB); the stream reader holds one chunk.
    """
    head = f.read(len(MCAP_MAGIC))
    if not head:
        raise LogFormatError(f"{name} is empty")
    if head != MCAP_MAGIC:
        raise LogFormatError(f"{name} is not an MCAP file (it starts with {head!r})")
    bulk = read_bulk(f, {s.topic: [k for k, _ in s.fields] for s in wanted})
    if bulk is not None:
        return _from_bulk(bulk, wanted)
    return _collect_stream(f, wanted)


def _from_bulk(bulk: BulkLog, wanted: list[SignalGroup]) -> _Raw:
    """The topics of a bulk-read log (:mod:`pipeline.logs.mcap_bulk`) as the stream reader collects them."""
    raw = _Raw({}, bulk.all_topics, bulk.metadata.get(METADATA_NAME), None)
    for spec in wanted:
        bt = bulk.topics.get(spec.topic)
        if bt is not None:
            tp = raw.topics[spec.topic] = _Topic(spec, bt.schema, "json", keys=list(bt.keys))
            tp.parts = list(zip(bt.times, bt.values))
            tp.count = sum(len(t) for t in bt.times)
    return raw


def _fields_of(tp: _Topic, objs: list) -> list[str]:
    """Message fields of a topic: from its JSON Schema, else from the messages."""
    if tp.schema:
        try:
            props = json.loads(tp.schema).get("properties")
            if isinstance(props, dict) and props:
                return list(props)
        except (ValueError, AttributeError):
            pass
    seen: dict[str, None] = {}
    for d in objs:
        if isinstance(d, dict):
            seen.update(dict.fromkeys(d))
    return list(seen)


def _decode(tp: _Topic, name: str, warnings: list[str]):
    """Return (log_time int64 (n,), t float (n,), values float (n, k), columns)."""
    tp.flush()
    if tp.error is not None:
        raise LogFormatError(f"{name}: {tp.error}")
    warnings.extend(tp.notes)
    topic = tp.spec.topic
    known = dict(tp.spec.fields)
    has_t = bool(tp.keys) and tp.keys[0] == T_FIELD
    keys = tp.keys[1:] if has_t else list(tp.keys or [])
    lt = np.concatenate([p[0] for p in tp.parts])
    arr = np.concatenate([p[1] for p in tp.parts])
    tp.parts = []
    if has_t:
        t, vals = arr[:, 0].copy(), arr[:, 1:]
        miss = np.isnan(t)
        t[miss] = lt[miss] * 1e-9
    else:
        t, vals = lt * 1e-9, arr
    if lt.size > 1 and (np.diff(lt) <= 0).any():
        order = np.argsort(lt, kind="stable")
        lt, t, vals = lt[order], t[order], vals[order]
        last = np.append(lt[1:] != lt[:-1], True)
        if not last.all():
            warnings.append(f"{topic}: {int((~last).sum())} duplicate timestamp(s); kept the last")
            lt, t, vals = lt[last], t[last], vals[last]
    return lt, t, vals, [known[k] for k in keys]


def _align(decoded: dict, warnings: list[str], trim: bool):
    """Join the topics on log_time; returns (t, {column: values})."""
    items = list(decoded.items())
    if trim:  # cut-short file: end where the shortest topic ends
        end = min(lt[-1] for _, (lt, *_rest) in items)
        trimmed = []
        for topic, (lt, t, vals, cols) in items:
            keep = lt <= end
            trimmed.append((topic, (lt[keep], t[keep], vals[keep], cols)))
        items = trimmed
    lt0 = items[0][1][0]
    same = all(lt.shape == lt0.shape and np.array_equal(lt, lt0) for _, (lt, *_r) in items)
    columns: dict[str, np.ndarray] = {}
    if same:
        t_all = items[0][1][1]
        for _, (_, _, vals, cols) in items:
            columns.update(zip(cols, vals.T))
        return t_all, columns
    union = np.unique(np.concatenate([lt for _, (lt, *_r) in items]))
    t_all = np.full(union.size, np.nan)
    for topic, (lt, t, vals, cols) in items:
        pos = np.searchsorted(union, lt)
        fill = np.isnan(t_all[pos])
        t_all[pos[fill]] = t[fill]
        if lt.size < union.size:
            warnings.append(f"{topic} has {lt.size} of {union.size} samples; the others are NaN")
        full = np.full((union.size, vals.shape[1]), np.nan)
        full[pos] = vals
        columns.update(zip(cols, full.T))
    return t_all, columns


def _open(source):
    if isinstance(source, (str, os.PathLike)):
        p = check_path(source)
        return open(p, "rb"), str(p)
    if not hasattr(source, "read"):
        raise InputError(f"expected a path or a binary file object; got {type(source).__name__}")
    return contextlib.nullcontext(source), getattr(source, "name", "<stream>")


def read_mcap(path_or_stream, topics=None) -> Run:
    """Read a native MCAP log into a :class:`Run`.

    Parameters
    ----------
    path_or_stream : str, path-like or binary file object
        Seekable streams are read through the summary index; others sequentially.
    topics : iterable of str, optional
        Topics (``"/aero2/imu"``) or group names (``"imu"``) to read; default all.
        Only these topics' messages are decoded.

    Returns
    -------
    Run
        Columns in canonical order, float64, indexed by the exact sample times [s].
        Samples of different topics are joined on ``log_time``; a topic with fewer
        samples is filled with NaN and a warning is added to ``Run.warnings``.

    Raises
    ------
    LogFormatError
        Not MCAP, empty, damaged with nothing usable, non-JSON messages.
        :class:`NotNativeMcapError` (a subclass) for MCAP without ``/aero2/*`` topics.
    MissingSignalError
        ``/aero2/state`` or ``/aero2/command`` (when asked for) is absent.
    InputError
        No such file, or an unknown topic name.
    """
    wanted = resolve_topics(topics)
    opened, name = _open(path_or_stream)
    with opened as f:
        raw = _collect(f, wanted, name)
    return _build(raw, wanted, explicit=topics is not None, name=name)


def _build(raw: _Raw, wanted: list[SignalGroup], explicit: bool, name: str) -> Run:
    warnings: list[str] = []
    if raw.all_topics and not any(t.startswith("/aero2/") for t in raw.all_topics):
        raise NotNativeMcapError(name, raw.all_topics)
    have = {t for t, tp in raw.topics.items() if tp.n}
    hard = [s.topic for s in wanted if s.required and s.topic not in have]
    if hard and raw.damage:
        raise LogFormatError(
            f"{name} is truncated or damaged ({raw.damage}); no complete {', '.join(hard)} samples could be read"
        )
    if hard or not have:
        miss = hard or [s.topic for s in wanted]
        raise MissingSignalError(
            f"{name} lacks required topic(s) {', '.join(miss)} (it has: {', '.join(sorted(raw.all_topics)) or 'none'})"
        )
    if explicit:  # an optional topic asked for by name and absent is worth a word
        warnings.extend(f"{name} has no {s.topic} samples" for s in wanted if s.topic not in have)
    decoded = {}
    for spec in wanted:
        if spec.topic in have:
            decoded[spec.topic] = _decode(raw.topics[spec.topic], name, warnings)
    t, columns = _align(decoded, warnings, trim=raw.damage is not None)
    if raw.damage:
        warnings.insert(
            0,
            f"{name} is truncated or damaged ({raw.damage}); read the readable prefix: "
            f"{t.size} samples, {t[-1] - t[0]:.6g} s",
        )
    index = pd.Index(t, name="time")
    data = pd.DataFrame({c: columns[c] for c in canonical_order(columns)}, index=index)

    return finish_run(data, raw.record, warnings, name=name, source="mcap", what=f"{METADATA_NAME} metadata record")
