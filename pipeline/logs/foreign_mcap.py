"""Reader for MCAP files written by other tools (ROS 2, Foxglove, custom loggers).

The project's own MCAP layout (``/aero2/*`` topics) is read by
:mod:`pipeline.logs.mcap_reader`; this reader takes any other MCAP, or any MCAP
when a mapping is given, and returns a validated :class:`~pipeline.run.Run`.

What it copes with
------------------
* chunked or unchunked files, uncompressed, lz4 or zstd chunks, with or without
  summary and index: the file is read in one forward pass
  (:class:`mcap.stream_reader.StreamReader`), so a missing or damaged summary
  costs nothing and a file cut short yields the messages before the cut (with a
  warning);
* messages out of time order: each topic is sorted by its time stamps;
* JSON messages (``message_encoding: json``) and ROS 2 CDR messages with a
  ``ros2msg`` schema (decoded by :class:`mcap_ros2.decoder.DecoderFactory`);
* field paths with dots (``linear_acceleration.x``), array indices (``data.0``)
  and name selection (``position@pitch``: the element of ``position`` at the index
  where the message's ``name`` list holds ``pitch``), read by :mod:`pipeline.logs.mcap_paths`;
* topics at different or irregular rates: put on one uniform grid by
  :func:`pipeline.logs.resample.merge_streams` (linear interpolation, gaps
  reported, method and original rates in ``meta.extra["resample"]``).

Memory: only mapped topics are decoded, and each mapped value is appended to a
typed ``array('d')`` (8 bytes per value), so a 10-minute, 500 Hz log of 20
signals holds about 50 MB of samples.

Without a mapping the reader uses the one preset whose ``detect.topics`` are all
present (``ros2-aero2``), else JSON fields whose names are canonical signal names
(``pitch``, ``voltage0``...; fields ``pitch``/``yaw`` on a topic whose name
contains ``reference`` become ``pitch_ref``/``yaw_ref``).
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import math
import os
from array import array
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import pandas as pd

from ..errors import InputError, LogFormatError, MissingSignalError, PipelineError
from ..run import Run, RunMeta
from ..signals import LOG_REQUIRED_SIGNALS, group, is_canonical
from ._hints import did_you_mean
from ._sniff import MCAP_MAGIC
from .mapping import Mapping, SignalSource, parse_mapping
from .mcap_paths import compile_path, field_names, getter, time_source
from .mcap_schema import METADATA_NAME
from .presets import detect_topics_preset
from .resample import merge_streams
from .validate import validate_run

__all__ = ["read_foreign_mcap"]

logger = logging.getLogger("pipeline")


# --------------------------------------------------------------------------- records
class _Cut(Exception):
    """The forward pass stopped early: ``cause`` is the underlying exception."""

    def __init__(self, cause: BaseException):
        super().__init__(str(cause))
        self.cause = cause


def _records(f: BinaryIO, size: int) -> Iterator[Any]:
    """Every record of the file in order (chunks broken up); damage raises :class:`_Cut`."""
    from mcap.stream_reader import StreamReader

    f.seek(0)
    reader = StreamReader(f, skip_magic=False, record_size_limit=max(size, 64))
    it = reader.records
    while True:
        try:
            rec = next(it)
        except StopIteration:
            return
        except Exception as e:  # EndOfFile, struct.error, zstd/lz4 errors, McapError, MemoryError...
            raise _Cut(e) from None
        yield rec


def _summary(f: BinaryIO, size: int):
    """The summary section, or None when there is none or it is unreadable."""
    from mcap.reader import SeekingReader

    try:
        f.seek(0)
        return SeekingReader(f, record_size_limit=max(size, 64)).get_summary()
    except Exception:  # noqa: BLE001 - a missing/damaged summary is expected here
        return None


@dataclass
class _Topic:
    """What to extract from one topic, and the samples extracted so far."""

    name: str
    signals: list[tuple[SignalSource, str]]
    time_ns: array = field(default_factory=lambda: array("q"))
    values: list[array] = field(default_factory=list)
    getters: list[Callable[[Any], Any]] | None = None
    decode: Callable[[bytes], Any] | None = None
    encoding: str = ""
    n_messages: int = 0
    n_bad: int = 0
    n_bad_time: int = 0
    time_error: str = ""
    fields_hint: list[str] = field(default_factory=list)
    missing: list[int] = field(default_factory=list)
    first_error: str = ""

    def __post_init__(self):
        self.values = [array("d") for _ in self.signals]
        self.missing = [0] * len(self.signals)


# --------------------------------------------------------------------------- entry point
def read_foreign_mcap(path: str | os.PathLike | BinaryIO, mapping: Any = None) -> Run:
    """Read an MCAP file from another tool into a validated :class:`~pipeline.run.Run`.

    Parameters
    ----------
    path : path or seekable binary file object
    mapping : optional
        ``fields`` mapping (``"/topic.field.path=signal[unit],..."``, a YAML file, a
        dict or a preset name such as ``ros2-aero2``). Time is the message
        ``log_time`` unless the mapping maps ``publish_time`` or a field path (e.g.
        ``header.stamp``) to ``time``. Default: auto-detection (module docstring).

    Returns
    -------
    Run
        Source ``"mcap"``, ``meta.extra["reader"] == "foreign"``; time [s] from the
        first grid point (its absolute log time is ``meta.extra["start_time_ns"]``);
        labels from an ``aero2.run`` metadata record when the file has one.

    Raises
    ------
    LogFormatError
        Empty or non-MCAP file; nothing readable; an unsupported message encoding.
    MissingSignalError, InputError
        Mapped topics or fields absent, required signals missing, implausible
        values (:func:`pipeline.logs.validate.validate_run`).
    """
    m = parse_mapping(mapping)
    if m is not None and m.layout != "fields":
        raise InputError(
            f"{m.label} maps rows by position (a MAT/CSV layout); for MCAP map fields: /topic.field=signal,..."
        )
    if hasattr(path, "read"):
        return _read(path, str(getattr(path, "name", "<stream>")), m)
    p = Path(path)
    with open(p, "rb") as f:
        return _read(f, str(p), m)


def _read(f: BinaryIO, name: str, m: Mapping | None) -> Run:
    try:
        f.seek(0, io.SEEK_END)
        size = f.tell()
        f.seek(0)
        head = f.read(8)
    except (OSError, ValueError) as e:
        raise InputError(f"{name}: needs a seekable binary file ({e})") from None
    if size == 0:
        raise LogFormatError(f"{name} is empty (0 bytes)")
    if head[:8] != MCAP_MAGIC:
        raise LogFormatError(f"{name} is not an MCAP file (no MCAP magic bytes)")
    warnings: list[str] = []
    notes: list[str] = []
    summary = _summary(f, size)
    if summary is None:
        notes.append("no readable summary section: read linearly")
    auto = m is None
    channels = None
    if m is None:
        try:
            channels = _channels(f, size, summary)
        except LogFormatError as e:
            raise LogFormatError(f"{name}: {e}") from None
        m = _detect(channels, name)
    known = (
        {c.topic for c in channels.values()}
        if channels
        else ({c.topic for c in summary.channels.values()} if summary is not None else None)
    )
    plan = {t: _Topic(t, sig) for t, sig in m.topics(known).items()}
    if known is not None:
        _check_topics(plan, known, m, name, warnings)
    if not plan:
        raise MissingSignalError(f"{name}: none of the mapped topics is in the file")
    time_src = m.time.source if m.time is not None else "log_time"
    time_scale = m.time.scale if m.time is not None else 1.0

    labels_rec, n_read, cut, seen = _scan(f, size, plan, time_src, time_scale)
    if cut is not None:
        if n_read == 0:
            raise LogFormatError(
                f"{name}: damaged or truncated MCAP file, no message could be read ({_why(cut.cause)})"
            )
        warnings.append(
            f"file damaged or cut short ({_why(cut.cause)}): read the {n_read} mapped messages before the damage"
        )
    if auto:
        logger.info("%s: no mapping given; using %s", name, m.label)
    for tp in plan.values():
        _topic_warnings(tp, name, warnings, time_src)
    streams, order_notes = _streams(plan, name, warnings, seen, m.name is not None)
    notes += order_notes
    t0 = min(int(ts[0]) for ts, _ in streams.values())
    merged = merge_streams({k: ((ts - t0) / 1e9, v) for k, (ts, v) in streams.items()})
    warnings += merged.warnings
    start_ns = t0 + int(round(float(merged.t[0]) * 1e9))
    t = merged.t - merged.t[0]
    extra = {
        "file": name,
        "reader": "foreign",
        "mapping": {**m.to_dict(), "auto_detected": auto},
        "resample": merged.info,
        "start_time_ns": start_ns,
        "topics": {k: {"messages": tp.n_messages, "encoding": tp.encoding} for k, tp in plan.items()},
    }
    if notes:
        extra["notes"] = notes
    meta, labels = RunMeta(sample_rate=merged.rate, source="mcap", extra=extra), None
    if labels_rec is not None:  # provenance and labels of a file that carries our record
        try:
            rec_meta, labels = Run.parse_metadata_record(labels_rec)
            meta = replace(rec_meta, sample_rate=merged.rate, extra={**rec_meta.extra, **extra})
        except (PipelineError, ValueError, TypeError, KeyError) as e:
            warnings.append(f"ignored a damaged {METADATA_NAME} metadata record ({_why(e)})")
    warnings = list(m.warnings) + warnings
    df = pd.DataFrame(merged.signals, index=pd.Index(t, name="time"), copy=False)  # validate_run copies once
    del plan, streams, merged
    run = Run(df, meta, warnings=warnings) if labels is None else Run(df, meta, labels, warnings)
    return validate_run(run)


def _why(e: BaseException) -> str:
    msg = str(e).splitlines()[0] if str(e) else ""
    return f"{type(e).__name__}: {msg}" if msg else type(e).__name__


# --------------------------------------------------------------------------- discovery
def _channels(f: BinaryIO, size: int, summary) -> dict[int, Any]:
    """Channel id -> :class:`_ChannelInfo`, from the summary or a scan (peeking at JSON field names)."""
    from mcap.records import Channel, Message, Schema

    chans: dict[int, Any] = {}
    if summary is not None and summary.channels:
        for cid, ch in summary.channels.items():
            chans[cid] = _ChannelInfo(ch, summary.schemas.get(ch.schema_id))
        if all(ci.fields is not None or ci.channel.message_encoding != "json" for ci in chans.values()):
            return chans
    schemas: dict[int, Any] = {}
    try:
        for rec in _records(f, size):
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel) and rec.id not in chans:
                chans[rec.id] = _ChannelInfo(rec, schemas.get(rec.schema_id))
            elif isinstance(rec, Message) and rec.channel_id in chans:
                ci = chans[rec.channel_id]
                if ci.fields is None and ci.channel.message_encoding == "json":
                    ci.peek(rec.data)
                    if all(c.fields is not None or c.channel.message_encoding != "json" for c in chans.values()):
                        break
    except _Cut as cut:
        if not chans:
            raise LogFormatError(
                f"damaged or truncated MCAP file: no channel could be read ({_why(cut.cause)})"
            ) from None
    return chans


class _ChannelInfo:
    """A channel, its schema and (for JSON) its top-level field names."""

    def __init__(self, channel, schema):
        self.channel, self.schema = channel, schema
        self.topic = channel.topic
        self.fields: list[str] | None = None
        if channel.message_encoding == "json" and schema is not None and schema.encoding == "jsonschema":
            try:
                props = json.loads(schema.data).get("properties")
                if isinstance(props, dict) and props:
                    self.fields = list(props)
            except (ValueError, AttributeError, UnicodeDecodeError):
                pass

    def peek(self, data: bytes) -> None:
        try:
            d = json.loads(data)
            self.fields = list(d) if isinstance(d, dict) else []
        except (ValueError, UnicodeDecodeError):
            self.fields = []

    def describe(self) -> str:
        schema = f" {self.schema.name}" if self.schema is not None and self.schema.name else ""
        return f"{self.topic} ({self.channel.message_encoding}{schema})"


def _detect(chans: dict[int, Any], name: str) -> Mapping:
    topics = {c.topic for c in chans.values()}
    preset = detect_topics_preset(topics)
    if preset is not None:
        return preset
    found: dict[str, list[str]] = {}
    reference = dict(group("reference").fields)  # pitch -> pitch_ref, yaw -> yaw_ref
    for ci in chans.values():
        for fld in ci.fields or ():
            canon = reference.get(fld, fld) if "reference" in ci.topic else fld
            if is_canonical(canon):
                found.setdefault(canon, []).append(f"{ci.topic}.{fld}")
    dup = {k: v for k, v in found.items() if len(v) > 1}
    if dup:
        k, v = next(iter(dup.items()))
        raise LogFormatError(
            f"{name}: {k} appears on several topics ({', '.join(v)}); say which with --map {v[0]}={k},..."
        )
    if found:
        return parse_mapping({"signals": {k: v[0] for k, v in found.items()}})
    listing = ", ".join(ci.describe() for ci in list(chans.values())[:12]) or "none"
    raise LogFormatError(
        f"{name}: no mapping given and no known layout found (topics: {listing}); give one, "
        "e.g. --map '/joint_states.position@pitch=pitch,...' or a YAML mapping "
        "(docs/log-format.md)"
    )


def _check_topics(plan: dict[str, _Topic], known: set[str], m: Mapping, name: str, warnings: list[str]) -> None:
    for topic in [t for t in plan if t not in known]:
        sig = [s.canonical for s, _ in plan[topic].signals]
        hint = did_you_mean(topic, sorted(known))
        if any(s in LOG_REQUIRED_SIGNALS for s in sig) or m.name is None:
            raise MissingSignalError(
                f"{name}: topic {topic!r} (for {', '.join(sig)}) is not in the file{hint}; "
                f"topics: {', '.join(sorted(known)[:20])}"
            )
        warnings.append(f"topic {topic} ({', '.join(sig)}) is not in the file; skipped")
        del plan[topic]


# --------------------------------------------------------------------------- the pass
def _scan(
    f: BinaryIO, size: int, plan: dict[str, _Topic], time_src: str, time_scale: float
) -> tuple[dict | None, int, _Cut | None, set[str]]:
    """One forward pass: decode the mapped topics' messages into ``plan``."""
    from mcap.records import Channel, Message, Metadata, Schema

    schemas: dict[int, Any] = {}
    by_channel: dict[int, _Topic | None] = {}
    channels: dict[int, Any] = {}
    labels: dict | None = None
    n = 0
    time_fn = time_source(time_src, time_scale)
    try:
        for rec in _records(f, size):
            if type(rec) is Message:
                tp = by_channel.get(rec.channel_id)
                if tp is None:
                    continue
                n += 1
                tp.n_messages += 1
                try:
                    msg = tp.decode(rec.data)
                except Exception as e:  # noqa: BLE001 - one bad message must not stop the read
                    tp.n_bad += 1
                    tp.first_error = tp.first_error or _why(e)
                    continue
                try:
                    tp.time_ns.append(time_fn(rec, msg))
                except Exception as e:  # noqa: BLE001
                    tp.n_bad_time += 1
                    tp.time_error = tp.time_error or _why(e)
                    continue
                for j, (get, out) in enumerate(zip(tp.getters, tp.values)):
                    try:
                        out.append(float(get(msg)))
                    except (KeyError, IndexError, AttributeError, TypeError, ValueError, OverflowError):
                        out.append(math.nan)
                        tp.missing[j] += 1
                        if not tp.fields_hint:
                            tp.fields_hint = field_names(msg)
            elif isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                if rec.id in channels:
                    continue
                channels[rec.id] = rec
                tp = plan.get(rec.topic)
                if tp is not None:
                    _prepare(tp, rec, schemas.get(rec.schema_id))
                by_channel[rec.id] = tp
            elif isinstance(rec, Metadata) and rec.name == METADATA_NAME:
                labels = dict(rec.metadata)
    except _Cut as cut:
        return labels, n, cut, {c.topic for c in channels.values()}
    return labels, n, None, {c.topic for c in channels.values()}


def _prepare(tp: _Topic, channel, schema) -> None:
    enc = channel.message_encoding
    tp.encoding = enc
    if enc == "json":
        tp.decode = json.loads
        obj = False
    elif enc == "cdr":
        from mcap_ros2.decoder import DecoderFactory

        if schema is None or schema.encoding != "ros2msg":
            raise LogFormatError(
                f"topic {tp.name}: CDR messages need a ros2msg schema "
                f"(have {getattr(schema, 'encoding', None) or 'none'}); ros2idl is not supported"
            )
        chatter = io.StringIO()  # the vendored rosidl parser prints its complaints
        try:
            with contextlib.redirect_stdout(chatter), contextlib.redirect_stderr(chatter):
                dec = DecoderFactory().decoder_for(enc, schema)
        except Exception as e:  # noqa: BLE001 - bad schema text
            said = chatter.getvalue().strip().splitlines()
            raise LogFormatError(
                f"topic {tp.name}: cannot parse ROS 2 schema {schema.name!r} ({said[0] if said else _why(e)})"
            ) from None
        if dec is None:
            raise LogFormatError(f"topic {tp.name}: no decoder for schema {schema.name!r}")
        tp.decode = dec
        obj = True
    else:
        raise LogFormatError(
            f"topic {tp.name}: message encoding {enc!r} is not supported (json, or cdr with a ros2msg schema)"
        )
    tp.getters = [getter(compile_path(path), obj) for _, path in tp.signals]
    for s, path in tp.signals:
        if not path:
            raise InputError(f"{s.source} (for {s.canonical}) names a topic but no field: /topic.field=signal")


def _topic_warnings(tp: _Topic, name: str, warnings: list[str], time_src: str) -> None:
    if tp.n_bad_time:
        if tp.n_bad_time == tp.n_messages - tp.n_bad:
            raise LogFormatError(
                f"{name}: time source {time_src!r} is not usable in the messages on {tp.name} "
                f"({tp.time_error}); map log_time (the default) or publish_time to time, or a "
                "field every mapped topic has"
            )
        warnings.append(
            f"{tp.n_bad_time} of {tp.n_messages} messages on {tp.name} have no usable {time_src!r} "
            f"time and were skipped ({tp.time_error})"
        )
    if tp.n_bad:
        if tp.n_bad == tp.n_messages:
            raise LogFormatError(f"{name}: no message on {tp.name} could be decoded ({tp.first_error})")
        warnings.append(
            f"{tp.n_bad} of {tp.n_messages} messages on {tp.name} could not be decoded and were "
            f"skipped ({tp.first_error})"
        )
    good = len(tp.time_ns)
    for (s, path), miss in zip(tp.signals, tp.missing):
        if good and miss == good:
            have = f" (message fields: {', '.join(tp.fields_hint[:20])})" if tp.fields_hint else ""
            raise MissingSignalError(
                f"{name}: field {path!r} (for {s.canonical}) is in none of the {good} messages on {tp.name}{have}"
            )
        if miss:
            warnings.append(
                f"{s.canonical}: field {path!r} missing or not numeric in {miss} of {good} messages on {tp.name}"
            )


def _streams(
    plan: dict[str, _Topic], name: str, warnings: list[str], seen: set[str], preset: bool
) -> tuple[dict[str, tuple[np.ndarray, dict[str, np.ndarray]]], list[str]]:
    out, notes = {}, []
    for tp in plan.values():
        ts = np.frombuffer(tp.time_ns, dtype=np.int64) if len(tp.time_ns) else np.empty(0, np.int64)
        if not tp.encoding:  # no channel with this topic in the file
            sig = ", ".join(s.canonical for s, _ in tp.signals)
            hint = did_you_mean(tp.name, sorted(seen))
            if any(s.canonical in LOG_REQUIRED_SIGNALS for s, _ in tp.signals) or not preset:
                raise MissingSignalError(
                    f"{name}: topic {tp.name!r} (for {sig}) is not in the file{hint}; "
                    f"topics: {', '.join(sorted(seen)[:20]) or 'none'}"
                )
            warnings.append(f"topic {tp.name} ({sig}) is not in the file; skipped")
            continue
        if ts.size < 2:
            sig = ", ".join(s.canonical for s, _ in tp.signals)
            if any(s.canonical in LOG_REQUIRED_SIGNALS for s, _ in tp.signals):
                raise LogFormatError(
                    f"{name}: topic {tp.name} has {ts.size} readable message(s); at least 2 are needed (for {sig})"
                )
            warnings.append(f"topic {tp.name} has {ts.size} readable message(s); dropped ({sig})")
            continue
        vals = {s.canonical: s.convert(np.frombuffer(v, dtype=np.float64)) for (s, _), v in zip(tp.signals, tp.values)}
        d = np.diff(ts)
        if np.any(d < 0):
            order = np.argsort(ts, kind="stable")
            ts = ts[order]
            vals = {k: v[order] for k, v in vals.items()}
            notes.append(f"{tp.name}: messages out of time order; sorted")
            d = np.diff(ts)
        if np.any(d == 0):
            keep = np.concatenate([[True], d != 0])
            warnings.append(
                f"{tp.name}: {int((~keep).sum())} message(s) with a repeated time stamp dropped (first kept)"
            )
            ts = ts[keep]
            vals = {k: v[keep] for k, v in vals.items()}
        if ts.size < 2:
            raise LogFormatError(f"{name}: topic {tp.name} has fewer than 2 distinct time stamps")
        out[tp.name] = (ts, vals)
    if not out:
        raise LogFormatError(f"{name}: no mapped topic has readable messages")
    return out, notes
