"""Bulk decoding of the project's own MCAP logs: whole chunks, no per-message Python objects.

A log written by :mod:`pipeline.logs.mcap_writer` (its header names :data:`WRITER_LIBRARY`) has a fixed
layout (:mod:`pipeline.logs.mcap_schema`): chunked records, a message index after every chunk, JSON
messages whose keys are their topic's schema properties in order, numbers only. :func:`read_bulk`
walks it record by record (``docs/log-format.md`` has the MCAP record layout):

1. each chunk is decompressed whole; its schema and channel records are parsed, and its message
   records are located from the message index that follows it (arrays of ``(log_time, offset)``),
   checked to tile the chunk exactly (opcode, lengths);
2. the JSON payloads of a whole chunk are turned into one flat JSON array of numbers with numpy
   masks (binary record headers, keys, braces out; ``}`` -> ``,``), after checking that every key
   sits where its schema puts it (length and first letter), and decoded by one ``orjson.loads``;
3. each topic's values are gathered from that array with one fancy index.

Anything else (another writer, unchunked or unindexed files, a message with a left-out (NaN) field,
damage, a non-seekable stream) returns None, and :mod:`pipeline.logs.mcap_reader` reads the file
with mcap's generic stream reader, which gives the same Run (``tests/test_mcap_bulk.py``).
"""

from __future__ import annotations

import json
import struct

import numpy as np

from .mcap_schema import T_FIELD, WRITER_LIBRARY

__all__ = ["BulkTopic", "BulkLog", "read_bulk"]

_MAGIC = b"\x89MCAP0\r\n"
_OP_HEADER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_INDEX = 0x01, 0x03, 0x04, 0x05, 0x06, 0x07
_OP_METADATA, _OP_DATA_END = 0x0C, 0x0F
_MSG_HEAD = 31  # opcode 1 + length 8 + channel 2 + sequence 4 + log_time 8 + publish_time 8
_U64 = struct.Struct("<Q")
_U32 = struct.Struct("<I")
_U16 = struct.Struct("<H")


class _NotBulk(Exception):
    """The file is not in the fixed layout; the generic reader takes it."""


class BulkTopic:
    """One topic of a bulk-read log: schema bytes, keys (``"t"`` first) and the decoded batches."""

    def __init__(self, topic: str, schema: bytes, keys: list[str]):
        self.topic, self.schema, self.keys = topic, schema, keys
        self.times: list[np.ndarray] = []  # log_time [ns] per chunk, int64
        self.values: list[np.ndarray] = []  # (n, len(keys)) per chunk, float64


class BulkLog:
    """What :func:`read_bulk` found: every channel's topic, the ``wanted`` topics decoded, the metadata."""

    def __init__(self):
        self.all_topics: set[str] = set()
        self.topics: dict[str, BulkTopic] = {}
        self.metadata: dict[str, dict[str, str]] = {}


def _string(b, p: int) -> tuple[str, int]:
    n = _U32.unpack_from(b, p)[0]
    p += 4
    if p + n > len(b):
        raise _NotBulk("string past the record")
    return bytes(b[p : p + n]).decode(), p + n


def _map(b, p: int) -> tuple[dict[str, str], int]:
    n = _U32.unpack_from(b, p)[0]
    p += 4
    end, out = p + n, {}
    while p < end:
        k, p = _string(b, p)
        v, p = _string(b, p)
        out[k] = v
    return out, end


def _decompress(kind: str, data: bytes, size: int) -> bytes:
    if kind == "":
        return data
    if kind == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if kind == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    raise _NotBulk(f"compression {kind!r}")


class _Reader:
    def __init__(self, wanted: dict[str, list[str]]):
        self.wanted = wanted  # topic -> its fields, in canonical order (without "t")
        self.log = BulkLog()
        self.schemas: dict[int, tuple[str, bytes]] = {}  # id -> (encoding, data)
        self.channels: dict[int, tuple[str, list[str] | None]] = {}  # id -> (topic, keys if decoded)
        self.pending: tuple[bytes, int] | None = None  # decompressed chunk records, first message offset
        self.index: list[np.ndarray] = []  # (channel, log_time, offset) rows of the pending chunk

    # ---- records outside chunks, and the schema/channel records at a chunk's start ----
    def schema(self, b, p: int) -> None:
        sid = _U16.unpack_from(b, p)[0]
        _, p = _string(b, p + 2)
        enc, p = _string(b, p)
        n = _U32.unpack_from(b, p)[0]
        self.schemas[sid] = (enc, bytes(b[p + 4 : p + 4 + n]))

    def channel(self, b, p: int) -> None:
        cid, sid = _U16.unpack_from(b, p)[0], _U16.unpack_from(b, p + 2)[0]
        topic, p = _string(b, p + 4)
        enc, p = _string(b, p)
        self.log.all_topics.add(topic)
        keys = None
        if topic in self.wanted:
            if enc != "json" or cid in self.channels:
                raise _NotBulk("encoding")
            s_enc, data = self.schemas.get(sid, ("", b""))
            props = list(json.loads(data).get("properties", {})) if s_enc == "jsonschema" and data else []
            fields = [k for k in self.wanted[topic] if k in props]
            if props != [T_FIELD] + fields or topic in self.log.topics:
                raise _NotBulk("schema")  # another writer's keys, or a topic on two channels
            keys = props
            self.log.topics[topic] = BulkTopic(topic, data, keys)
        self.channels[cid] = (topic, keys)

    def chunk(self, b) -> None:
        self.finish_chunk()
        size = _U64.unpack_from(b, 16)[0]
        kind, p = _string(b, 28)
        n = _U64.unpack_from(b, p)[0]
        records = _decompress(kind, bytes(b[p + 8 : p + 8 + n]), size)
        if len(records) != size:
            raise _NotBulk("chunk size")
        q = 0
        while q < len(records) and records[q] != _OP_MESSAGE:  # schemas and channels come first
            op, ln = records[q], _U64.unpack_from(records, q + 1)[0]
            if op == _OP_SCHEMA:
                self.schema(records, q + 9)
            elif op == _OP_CHANNEL:
                self.channel(records, q + 9)
            q += 9 + ln
        if q > len(records):
            raise _NotBulk("chunk records")
        self.pending = (records, q)

    def message_index(self, b) -> None:
        if self.pending is None:
            raise _NotBulk("index without chunk")
        cid = _U16.unpack_from(b, 0)[0]
        n = _U32.unpack_from(b, 2)[0]
        rows = np.frombuffer(bytes(b[6 : 6 + n]), dtype="<u8").reshape(-1, 2)
        self.index.append(np.column_stack([np.full(len(rows), cid, dtype=np.uint64), rows]))

    # ---- a whole chunk's messages at once ----
    def finish_chunk(self) -> None:
        if self.pending is None:
            return
        records, first = self.pending
        self.pending = None
        idx = np.concatenate(self.index) if self.index else np.zeros((0, 3), np.uint64)
        self.index = []
        if idx.shape[0] == 0:
            if first != len(records):
                raise _NotBulk("messages without an index")
            return
        idx = idx[np.argsort(idx[:, 2], kind="stable")]
        chans, times, offs = idx[:, 0].astype(np.int64), idx[:, 1].astype(np.int64), idx[:, 2].astype(np.int64)
        buf = np.frombuffer(records, dtype=np.uint8)
        if offs[0] != first or offs[-1] + 9 > buf.size or (buf[offs] != _OP_MESSAGE).any():
            raise _NotBulk("index offsets")
        lens = buf[offs[:, None] + np.arange(1, 9)].copy().view("<u8")[:, 0].astype(np.int64)
        ends = offs + 9 + lens
        if (ends[:-1] != offs[1:]).any() or ends[-1] != buf.size or (lens < _MSG_HEAD - 9).any():
            raise _NotBulk("records do not tile the chunk")
        self.decode(buf, chans, times, offs + _MSG_HEAD, ends)

    def decode(self, buf, chans, times, starts, ends) -> None:
        """Decode every message of a chunk (payloads ``buf[starts:ends]``) and hand each wanted topic its rows."""
        ids = sorted(self.channels)
        if not set(np.unique(chans).tolist()) <= set(ids):
            raise _NotBulk("message on an unknown channel")
        # per channel: number of keys, their lengths and first letters (0 for channels not decoded)
        keys = [self.channels[c][1] or [] for c in ids]
        width = max(1, max(len(k) for k in keys))
        klen = np.zeros((len(ids), width), np.int64)
        kfirst = np.zeros((len(ids), width), np.uint8)
        for i, ks in enumerate(keys):
            klen[i, : len(ks)] = [len(k.encode()) for k in ks]
            kfirst[i, : len(ks)] = [k.encode()[0] for k in ks]
        row = np.searchsorted(ids, chans)
        nkeys = np.array([len(k) for k in keys], np.int64)[row]
        use = nkeys > 0  # messages of topics not wanted stay out of the text
        starts, ends, row, nkeys, chans, times = (a[use] for a in (starts, ends, row, nkeys, chans, times))
        if starts.size == 0:
            return
        total = int(nkeys.sum())
        q = np.flatnonzero(buf == 34)  # '"': in payloads, only around keys (values are numbers)
        # each payload holds two quotes per key: q[lo:hi] (both in file order; record headers between)
        lo, hi = np.searchsorted(q, starts), np.searchsorted(q, ends)
        if (hi - lo != 2 * nkeys).any():
            raise _NotBulk("keys")  # a left-out (NaN) field, a string value, an unknown key
        q = q[np.arange(2 * total) + np.repeat(lo - (np.cumsum(2 * nkeys) - 2 * nkeys), 2 * nkeys)]
        o, c = q[0::2], q[1::2]
        msg = np.repeat(np.arange(starts.size), nkeys)
        first = np.cumsum(nkeys) - nkeys
        slot = np.arange(total) - first[msg]
        if (
            (c - o - 1 != klen[row[msg], slot]).any()
            or (buf[o + 1] != kfirst[row[msg], slot]).any()
            or (buf[c + 1] != 58).any()  # ':'
        ):
            raise _NotBulk("keys out of place")
        # value j: from after its key's colon to the ',' before the next key, or to its message's '}'
        vs = c + 2
        last = slot == nkeys[msg] - 1
        ve = np.where(last, ends[msg] - 1, np.append(o[1:], 0) - 1)
        if (ve < vs).any():
            raise _NotBulk("empty value")
        bounds = np.empty(2 * total + 1, np.int64)
        bounds[0] = vs[0]
        bounds[1:-1:2] = ve + 1 - vs  # kept: the value and its separator
        bounds[2:-1:2] = vs[1:] - ve[:-1] - 1
        bounds[-1] = buf.size - ve[-1] - 1
        mask = np.repeat(np.tile(np.array([False, True]), total + 1)[: 2 * total + 1], bounds)
        text = buf[mask]
        text[text == 125] = 44  # '}' -> ','
        flat = b"[" + text[:-1].tobytes() + b"]"
        try:
            import orjson

            values = orjson.loads(flat)
        except (ImportError, ValueError):  # orjson refuses 1e999 (inf); the json module reads it
            values = json.loads(flat)
        try:
            values = np.fromiter(values, np.float64, len(values))  # numbers only: the common case, fastest
        except (TypeError, ValueError):
            try:
                values = np.array(values, dtype=np.float64)  # null -> NaN, as the generic reader
            except (TypeError, ValueError):
                raise _NotBulk("a value that is not a number") from None
        if values.shape != (total,):
            raise _NotBulk("value count")
        for cid, (topic, ks) in self.channels.items():
            if not ks:
                continue
            mine = np.flatnonzero(chans == cid)
            if mine.size:
                tp = self.log.topics[topic]
                tp.times.append(times[mine])
                tp.values.append(values[first[mine, None] + np.arange(len(ks))])


def read_bulk(f, wanted: dict[str, list[str]]) -> BulkLog | None:
    """Bulk-read a native log from ``f`` (positioned after the magic), or None (and ``f`` rewound).

    Parameters
    ----------
    f : seekable binary file object
    wanted : dict
        Topic -> its message fields in canonical order (without ``"t"``): the topics to decode.
    """
    if not (hasattr(f, "seekable") and f.seekable()):
        return None
    start = f.tell()
    rd = _Reader(wanted)
    try:
        size = f.seek(0, 2)
        f.seek(start)
        head = f.read(9)
        if len(head) < 9 or head[0] != _OP_HEADER or _U64.unpack_from(head, 1)[0] > size:
            raise _NotBulk("header")
        body = f.read(_U64.unpack_from(head, 1)[0])
        _, p = _string(body, 0)
        library, _ = _string(body, p)
        if library != WRITER_LIBRARY:
            raise _NotBulk("another writer")
        while True:
            head = f.read(9)
            if len(head) < 9:
                raise _NotBulk("ends early")
            op, n = head[0], _U64.unpack_from(head, 1)[0]
            if n > size:
                raise _NotBulk("a record longer than the file")
            body = f.read(n)
            if len(body) < n:
                raise _NotBulk("ends early")
            if op == _OP_INDEX:
                rd.message_index(body)
                continue
            rd.finish_chunk()
            if op == _OP_CHUNK:
                rd.chunk(body)
            elif op == _OP_METADATA:
                name, p = _string(body, 0)
                rd.log.metadata.setdefault(name, _map(body, p)[0])
            elif op == _OP_SCHEMA:
                rd.schema(body, 0)
            elif op == _OP_CHANNEL:
                rd.channel(body, 0)
            elif op == _OP_MESSAGE:
                raise _NotBulk("message outside a chunk")
            elif op == _OP_DATA_END:  # the summary is not needed, but a file cut short is the generic reader's
                f.seek(size - 37)
                end = f.read(37)
                if end[:1] != b"\x02" or end[-8:] != _MAGIC:  # Footer record (opcode 2, 29 bytes), magic
                    raise _NotBulk("no footer")
                return rd.log
    except Exception:  # noqa: BLE001 -- any damage (a codec's own error class included): the generic reader says what
        pass
    f.seek(start)
    return None
