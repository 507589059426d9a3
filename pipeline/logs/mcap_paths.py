"""Field paths into decoded MCAP messages, and the time source of each message.

A foreign MCAP mapping names a signal's source as ``/topic.field.path``
(:mod:`pipeline.logs.mapping`); the path after the topic is compiled once into
steps and read from every message, whether it is a JSON object (dict keys) or a
ROS 2 message decoded from CDR (attributes):

* ``a.b`` walks nested fields; ``data.0`` indexes an array;
* ``position@pitch`` takes the element of ``position`` at the index where the
  message's ``name`` list holds ``pitch`` (a ROS ``sensor_msgs/JointState``).

A message's time [ns] is its ``log_time`` or ``publish_time``, or a field path
(ROS ``{sec, nanosec}`` stamps, or seconds as a number).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..errors import InputError

__all__ = ["compile_path", "getter", "stamp_ns", "time_source", "field_names"]


def compile_path(path: str) -> list[tuple[str, Any]]:
    steps: list[tuple[str, Any]] = []
    for part in path.split(".") if path else []:
        if part == "":
            raise InputError(f"empty component in field path {path!r}")
        if "@" in part:
            arr, _, key = part.partition("@")
            steps.append(("sel", (arr, key)))
        elif part.lstrip("-").isdigit():
            steps.append(("idx", int(part)))
        else:
            steps.append(("key", part))
    return steps


def getter(steps: list[tuple[str, Any]], obj_style: bool) -> Callable[[Any], Any]:
    """Function message -> value following ``steps`` (dict keys for JSON, attributes for CDR)."""
    if not obj_style and len(steps) == 1 and steps[0][0] == "key":
        k = steps[0][1]
        return lambda m: m[k]

    def get(m: Any) -> Any:
        for kind, arg in steps:
            if kind == "key":
                m = getattr(m, arg) if obj_style else m[arg]
            elif kind == "idx":
                m = m[arg]
            else:
                arr, key = arg
                names = m.name if obj_style else m["name"]
                m = (getattr(m, arr) if obj_style else m[arr])[list(names).index(key)]
        return m

    return get


def stamp_ns(v: Any) -> int:
    """A ROS-style time ({sec, nanosec|nsec} dict or object) or seconds as a number -> ns."""
    if isinstance(v, dict):
        return int(v["sec"]) * 1_000_000_000 + int(v.get("nanosec", v.get("nsec", 0)))
    if hasattr(v, "sec"):
        return int(v.sec) * 1_000_000_000 + int(getattr(v, "nanosec", getattr(v, "nsec", 0)))
    return int(round(float(v) * 1e9))


def time_source(src: str, scale: float) -> Callable[[Any, Any], int]:
    if src == "log_time":
        return lambda rec, msg: rec.log_time
    if src == "publish_time":
        return lambda rec, msg: rec.publish_time
    steps = compile_path(src)
    json_get, obj_get = getter(steps, False), getter(steps, True)

    def field_time(rec: Any, msg: Any) -> int:
        v = json_get(msg) if isinstance(msg, dict) else obj_get(msg)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return int(round(float(v) * scale * 1e9))
        return stamp_ns(v)

    return field_time


def field_names(msg: Any) -> list[str]:
    if isinstance(msg, dict):
        return [str(k) for k in msg]
    slots = getattr(msg, "__slots__", None)
    if slots:
        return [str(k) for k in slots]
    return [k for k in dir(msg) if not k.startswith("_")][:20]
