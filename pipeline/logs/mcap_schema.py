"""The project's own MCAP layout: topics, JSON Schemas and the run-metadata record.

Layout (``docs/log-format.md`` has the full description):

* one channel per signal group (:data:`TOPICS`): ``/aero2/state``,
  ``/aero2/reference``, ``/aero2/command`` (required: state and command) and the
  optional ``/aero2/motor``, ``/aero2/imu``, ``/aero2/diagnosis``; a topic is
  written only when the run has at least one of its columns, and its schema lists
  only the columns present;
* JSON message encoding, one message per sample, a JSON Schema (draft 2020-12)
  per topic with a unit in every field's description, so Foxglove plots it;
* every message carries ``"t"``, the sample time [s] as an exact float64;
  ``log_time = publish_time = round(t * 1e9)`` ns, ``sequence`` = sample index;
* floats are written with :func:`repr` (shortest exact form), so values round-trip
  bit for bit; NaN is written by *leaving the field out* of that message (the
  schema stays ``"type": "number"``) and ±inf as ``±1e999`` (a valid JSON number
  that every parser reads as infinity); ``null`` is also read as NaN;
* messages in time order, chunked (1 MiB) and zstd-compressed; the metadata
  record ``aero2.run`` (:meth:`Run.metadata_record`) is written *before* the
  first chunk so that a truncated file still carries it.

:mod:`pipeline.logs.mcap_writer` writes this layout, :mod:`pipeline.logs.mcap_reader`
reads it back exactly. The topics and their fields are the signal groups of
:mod:`pipeline.signals`.
"""

from __future__ import annotations

import json

from ..errors import InputError
from ..run import RUN_RECORD
from ..signals import GROUPS, SignalGroup, signal

__all__ = ["TOPICS", "METADATA_NAME", "T_FIELD", "WRITER_LIBRARY", "topic_by_name", "resolve_topics", "topic_schema"]

#: Name of the MCAP metadata record holding :meth:`Run.metadata_record`.
METADATA_NAME = RUN_RECORD
#: The native topics, in canonical column order: one per signal group of :mod:`pipeline.signals`.
TOPICS: tuple[SignalGroup, ...] = GROUPS
#: Message field holding the sample time [s].
T_FIELD = "t"
#: The ``library`` of the MCAP header. It names the module that wrote the layout first, and stays as it
#: is so that files are written byte for byte as before.
WRITER_LIBRARY = "aero2-fdd pipeline.logs.mcap_native"

_BY_TOPIC = {s.topic: s for s in TOPICS}
_BY_GROUP = {s.name: s for s in TOPICS}


def topic_by_name(topic: str) -> SignalGroup | None:
    """The native topic ``topic`` (``"/aero2/imu"``), or None if it is not one."""
    return _BY_TOPIC.get(topic)


def resolve_topics(topics) -> list[SignalGroup]:
    """Native topics named by ``topics`` (topic or group names; None: all), in canonical order.

    Raises
    ------
    InputError
        An unknown name.
    """
    if topics is None:
        return list(TOPICS)
    if isinstance(topics, str):
        topics = [topics]
    out = []
    for name in topics:
        spec = _BY_TOPIC.get(name) or _BY_GROUP.get(name)
        if spec is None:
            raise InputError(
                f"unknown topic {name!r}; choose from {', '.join(s.topic for s in TOPICS)} (or their group names)"
            )
        if spec not in out:
            out.append(spec)
    return sorted(out, key=TOPICS.index)


def topic_schema(spec: SignalGroup, fields: list[tuple[str, str]]) -> bytes:
    """JSON Schema (compact JSON bytes) of topic ``spec`` carrying ``fields`` ((message field, column) pairs)."""
    props = {T_FIELD: {"type": "number", "description": "sample time [s] (exact float64; log_time = round(t*1e9) ns)"}}
    for key, col in fields:
        sig = signal(col)
        props[key] = {"type": "number", "description": f"{sig.description} [{sig.unit}]"}
    doc = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": spec.schema_name,
        "description": spec.description + ". A field left out of a message is NaN.",
        "type": "object",
        "properties": props,
        "required": [T_FIELD],
    }
    return json.dumps(doc, indent=None, separators=(",", ":")).encode()
