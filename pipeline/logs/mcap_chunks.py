"""Write the native MCAP layout in bulk: whole chunks built as arrays, the same bytes as mcap's Writer.

:func:`write_records` writes what ``mcap.writer.Writer`` writes for the calls :mod:`pipeline.logs.mcap_writer`
used to make (``start``; ``add_metadata``; ``register_schema``/``register_channel`` per topic; one
``add_message`` per topic and sample, interleaved by sample; ``finish``), byte for byte
(``tests/test_mcap_bulk.py`` compares them): the message records of a chunk and their message-index
records are built with numpy and one ``bytes.join`` instead of a Python object per message; every
other record is mcap's own (:mod:`mcap.records`). Chunks close, as there, after the message that takes
their records past ``chunk_size`` bytes.
"""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Sequence
from typing import IO

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

__all__ = ["MAGIC", "write_records"]

#: The MCAP magic (file start and end).
MAGIC = b"\x89MCAP0\r\n"
_HEAD = np.dtype([("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"), ("lt", "<u8"), ("pt", "<u8")])


def _compress(kind: str, data: bytes) -> tuple[str, bytes]:
    if kind == "zstd":
        import zstandard

        return "zstd", zstandard.compress(data)
    if kind == "lz4":
        import lz4.frame

        return "lz4", lz4.frame.compress(data)
    return "", data


def _message_index(cid: int, times: np.ndarray, offsets: np.ndarray) -> bytes:
    """A MessageIndex record: ``(log_time, offset)`` pairs of one channel in one chunk."""
    pairs = np.empty((times.size, 2), "<u8")
    pairs[:, 0], pairs[:, 1] = times, offsets
    body = np.array([cid], "<u2").tobytes() + np.array([pairs.nbytes], "<u4").tobytes() + pairs.tobytes()
    return bytes([Opcode.MESSAGE_INDEX]) + np.array([len(body)], "<u8").tobytes() + body


def write_records(
    stream: IO[bytes],
    *,
    library: str,
    metadata: tuple[str, dict[str, str]],
    topics: Sequence[tuple[str, bytes, str]],
    log_times: np.ndarray,
    payloads: Sequence[list[bytes]],
    chunk_size: int,
    compression: str,
) -> None:
    """Write a whole native log to ``stream``.

    Parameters
    ----------
    stream : binary file object with ``tell``
    library : str
        The header's ``library``.
    metadata : (str, dict)
        The one metadata record (name, string map), written before the first chunk.
    topics : sequence of (schema name, JSON Schema bytes, topic)
        One JSON-Schema schema and JSON channel each; ids 1, 2, ... in this order.
    log_times : ndarray (n,) int64
        ``log_time = publish_time`` [ns] of each sample; ``sequence`` is the sample index (mod 2**32).
    payloads : sequence of list of bytes
        Per topic, the ``n`` JSON messages.
    chunk_size : int
        Uncompressed bytes after which a chunk closes.
    compression : {"zstd", "lz4", "none"}
    """
    m, n = len(topics), int(log_times.size)
    rb = RecordBuilder()
    stream.write(MAGIC)
    Header(profile="", library=library).write(rb)
    stream.write(rb.end())
    offset = stream.tell()
    Metadata(name=metadata[0], metadata=metadata[1]).write(rb)
    meta_index = MetadataIndex(offset=offset, length=rb.count, name=metadata[0])
    stream.write(rb.end())
    schemas = [
        Schema(id=i + 1, data=data, encoding="jsonschema", name=name) for i, (name, data, _) in enumerate(topics)
    ]
    channels = [
        Channel(id=i + 1, topic=topic, message_encoding="json", metadata={}, schema_id=i + 1)
        for i, (_, _, topic) in enumerate(topics)
    ]
    for s, c in zip(schemas, channels):
        s.write(rb)
        c.write(rb)
    prefix = rb.end()

    # every message record, in file order (sample by sample, topic by topic)
    flat = list(itertools.chain.from_iterable(zip(*payloads)))
    sizes = np.fromiter(map(len, flat), np.int64, count=n * m)
    head = np.empty(n * m, _HEAD)
    head["op"] = Opcode.MESSAGE
    head["len"] = sizes + 22
    head["ch"] = np.tile(np.arange(1, m + 1), n)
    seq = np.arange(n, dtype=np.int64) & 0xFFFFFFFF
    head["seq"] = np.repeat(seq, m)
    head["lt"] = head["pt"] = np.repeat(log_times, m)
    hb = head.tobytes()
    body = b"".join(itertools.chain.from_iterable(zip((hb[i : i + 31] for i in range(0, len(hb), 31)), flat)))
    ends = np.cumsum(sizes + 31)
    chans, times = head["ch"].astype(np.int64), np.repeat(log_times, m)

    chunk_indexes, start, base = [], 0, len(prefix)
    while start < n * m:
        before = ends[start - 1] if start else 0
        # the chunk closes after the first message that takes it past chunk_size
        stop = int(np.searchsorted(ends, before + chunk_size - base, side="right")) + 1
        stop = min(stop, n * m)
        records = (prefix if start == 0 else b"") + body[before : ends[stop - 1]]
        kind, data = _compress(compression, records)
        ct = times[start:stop]
        chunk = Chunk(
            compression=kind,
            data=data,
            message_start_time=int(ct.min()),
            message_end_time=int(ct.max()),
            uncompressed_crc=zlib.crc32(records),
            uncompressed_size=len(records),
        )
        chunk_start = stream.tell()
        chunk.write(rb)
        chunk_length = rb.count
        stream.write(rb.end())
        index_start = stream.tell()
        rel = (ends[start:stop] - (sizes[start:stop] + 31)) - before + (base if start == 0 else 0)
        cc = chans[start:stop]
        ids, first = np.unique(cc, return_index=True)
        offsets, blocks, at = {}, [], 0
        for cid in ids[np.argsort(first)].tolist():  # channels in the order they first appear
            mine = cc == cid
            offsets[cid] = index_start + at
            blocks.append(_message_index(cid, ct[mine], rel[mine]))
            at += len(blocks[-1])
        stream.write(b"".join(blocks))
        chunk_indexes.append(
            ChunkIndex(
                message_start_time=chunk.message_start_time,
                message_end_time=chunk.message_end_time,
                chunk_start_offset=chunk_start,
                chunk_length=chunk_length,
                message_index_offsets=offsets,
                message_index_length=at,
                compression=kind,
                compressed_size=len(data),
                uncompressed_size=len(records),
            )
        )
        start, base = stop, 0
    DataEnd(data_section_crc=0).write(rb)
    stream.write(rb.end())
    _summary(stream, schemas, channels, chunk_indexes, meta_index, log_times, n)


def _summary(stream, schemas, channels, chunk_indexes, meta_index, log_times, n: int) -> None:
    """The summary section, footer and closing magic, as ``mcap.writer.Writer.finish`` writes them."""
    start = stream.tell()
    sb = RecordBuilder()
    stats = Statistics(
        message_count=n * len(channels),
        schema_count=len(schemas),
        channel_count=len(channels),
        attachment_count=0,
        metadata_count=1,
        chunk_count=len(chunk_indexes),
        message_start_time=int(log_times.min()),
        message_end_time=int(log_times.max()),
        channel_message_counts={c.id: n for c in channels},
    )
    groups = [
        (Opcode.SCHEMA, schemas),
        (Opcode.CHANNEL, channels),
        (Opcode.STATISTICS, [stats]),
        (Opcode.CHUNK_INDEX, chunk_indexes),
        (Opcode.ATTACHMENT_INDEX, []),
        (Opcode.METADATA_INDEX, [meta_index]),
    ]
    offsets = []
    for opcode, records in groups:
        g0 = sb.count
        for r in records:
            r.write(sb)
        offsets.append(SummaryOffset(group_opcode=opcode, group_start=start + g0, group_length=sb.count - g0))
    offset_start = start + sb.count
    for o in offsets:
        o.write(sb)
    data = sb.end()
    crc = zlib.crc32(data)
    footer_head = bytes([Opcode.FOOTER]) + np.array([20, start, offset_start], "<u8").tobytes()
    crc = zlib.crc32(footer_head, crc)
    stream.write(data)
    Footer(summary_start=start, summary_offset_start=offset_start, summary_crc=crc).write(sb)
    stream.write(sb.end())
    stream.write(MAGIC)
