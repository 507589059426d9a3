"""Mappings from foreign log layouts to the canonical signals of a :class:`~pipeline.run.Run`.

A :class:`Mapping` says where each canonical signal (``docs/log-format.md``,
section *Foreign formats and mappings*) lives in a foreign file and in which unit it
was logged; readers use it to pick the data and convert it to SI units and radians.
There are two layouts:

``rows``
    Signals by position: the rows of a MAT matrix (one signal per row, as Quanser's
    Simulink models log them), the value columns of a "To Workspace" struct, or the
    columns of a CSV/Parquet table in order. String form::

        "DataPDControl:t,voltage0,pitch_ref,pitch,voltage1,yaw_ref,yaw"

    (MAT variable, a colon, one entry per row; ``t``/``time`` marks the time row,
    ``_`` skips a row; leave the variable out -- ``":t,voltage0,..."`` -- to take the
    file's only matrix).
``fields``
    Signals by name: ``source=canonical`` pairs, where the source is an MCAP
    ``/topic.field.sub`` path (``.0`` indexes an array, ``.position@pitch`` picks
    the element of ``position`` whose sibling ``name`` entry is ``pitch``, as in a
    ROS ``sensor_msgs/JointState``), a CSV/Parquet column or a MAT variable::

        "/imu.linear_acceleration.x=accel_x,/angles.pitch=pitch[deg]"

    An entry whose target is ``time`` names the time source (for MCAP:
    ``log_time`` (default), ``publish_time`` or a field path such as
    ``header.stamp`` read from every mapped topic).

A unit in brackets (``pitch[deg]``, ``pitch[counts:2880]``, ``speed0[rpm]``,
``time[ms]``) declares what the source holds; values are converted to SI on
reading (:mod:`pipeline.logs.units`). A mapping can also be a YAML file (same
information, ``{source: ..., unit: ...}`` per signal) or the name of a shipped preset
(:func:`pipeline.logs.presets.list_presets`): ``quanser-pd-2dof``,
``quanser-open-loop-11``, ``ros2-aero2``. Applying a mapping is the readers' job
(:mod:`pipeline.logs.mat`, :mod:`pipeline.logs.foreign_mcap`,
:mod:`pipeline.logs.table_mapping`).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..signals import CANONICAL_SIGNALS, is_canonical
from ._hints import did_you_mean
from .units import parse_unit

__all__ = [
    "TIME_NAMES",
    "SignalSource",
    "Mapping",
    "parse_mapping",
    "mapping_from_dict",
]

#: Names that mark the time row/column/field.
TIME_NAMES = ("time", "t")

_UNIT_RE = re.compile(r"^(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\])?\s*$")


@dataclass(frozen=True)
class SignalSource:
    """Where one canonical signal comes from.

    Attributes
    ----------
    canonical : str
        Canonical signal name, or ``"time"``.
    source : str
        Field path, column or variable name (``fields`` layout); display name of the
        row (``rows`` layout).
    unit : str or None
        Declared unit of the source (None: already SI / radians / seconds).
    scale : float
        Factor that converts the source to SI (from ``unit``).
    row : int or None
        Row (or column) position in the ``rows`` layout.
    """

    canonical: str
    source: str
    unit: str | None = None
    scale: float = 1.0
    row: int | None = None

    def convert(self, values: np.ndarray) -> np.ndarray:
        """``values`` in SI units, as float64 (a new array unless no conversion is needed)."""
        x = np.asarray(values, dtype=np.float64)
        return x if self.scale == 1.0 else x * self.scale


@dataclass(frozen=True)
class Mapping:
    """A parsed mapping (see the module docstring for the syntax).

    Attributes
    ----------
    layout : {"rows", "fields"}
    signals : tuple of SignalSource
        Non-time signals, in row order for the ``rows`` layout.
    time : SignalSource or None
        The time source; None means "find it" (MAT/CSV: a ``time``/``t`` column; MCAP:
        ``log_time``) or, with ``sample_rate``, uniform sampling from 0.
    variable : str or None
        ``rows`` layout in a MAT file: the variable holding the matrix (None: any).
    n_rows : int or None
        ``rows`` layout: number of rows the mapping describes (including skipped ones).
    name : str or None
        Preset name, when the mapping is a preset.
    description : str
    sample_rate : float or None
        [Hz]; only used when the source has no time.
    warnings : tuple of str
        Known problems of the layout; added to ``Run.warnings`` when applied.
    detect : dict
        Preset auto-detection rule (``{"rows": 7}`` or ``{"topics": [...]}``).
    origin : str
        Where the mapping came from (``"--map string"``, a file path, ``"preset ..."``).
    """

    layout: str
    signals: tuple[SignalSource, ...]
    time: SignalSource | None = None
    variable: str | None = None
    n_rows: int | None = None
    name: str | None = None
    description: str = ""
    sample_rate: float | None = None
    warnings: tuple[str, ...] = ()
    detect: dict = field(default_factory=dict)
    origin: str = ""

    @property
    def canonical(self) -> tuple[str, ...]:
        """Canonical names this mapping produces (time excluded)."""
        return tuple(s.canonical for s in self.signals)

    @property
    def label(self) -> str:
        """Short description for metadata and messages."""
        return f"preset {self.name}" if self.name else (self.origin or "mapping")

    def topics(self, known: Iterable[str] | None = None) -> dict[str, list[tuple[SignalSource, str]]]:
        """Split ``fields`` sources into MCAP topic -> [(signal, field path)].

        Parameters
        ----------
        known : iterable of str, optional
            Topics present in the file. A source resolves to the longest known topic
            it starts with (followed by ``.``); without ``known`` (or with no match)
            the topic ends at the first ``.`` after the last ``/``.
        """
        known = sorted(set(known or ()), key=len, reverse=True)
        out: dict[str, list[tuple[SignalSource, str]]] = {}
        for s in self.signals:
            topic, path = _split_topic(s.source, known)
            out.setdefault(topic, []).append((s, path))
        return out

    def to_dict(self) -> dict:
        """JSON-friendly summary (stored in ``RunMeta.extra["mapping"]``)."""
        d: dict[str, Any] = {"layout": self.layout, "origin": self.label}
        if self.variable:
            d["variable"] = self.variable
        d["signals"] = {s.canonical: s.source + (f"[{s.unit}]" if s.unit else "") for s in self.signals}
        if self.time is not None:
            d["time"] = self.time.source + (f"[{self.time.unit}]" if self.time.unit else "")
        return d


# --------------------------------------------------------------------------- parsing
def _split_top(text: str, sep: str) -> list[str]:
    """Split ``text`` on ``sep`` outside square brackets."""
    parts, depth, cur = [], 0, []
    for ch in text:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth = max(0, depth - 1)
        if ch == sep and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return parts


def _name_unit(token: str, what: str) -> tuple[str, str | None]:
    m = _UNIT_RE.match(token.strip())
    if m is None:
        raise InputError(f"cannot parse {what} {token!r}: expected name or name[unit]")
    return m.group("name").strip(), (m.group("unit").strip() if m.group("unit") is not None else None)


def _canonical(name: str, where: str) -> str:
    n = name.strip()
    if n.lower() in TIME_NAMES:
        return "time"
    if is_canonical(n):
        return n
    hint = did_you_mean(n, CANONICAL_SIGNALS + TIME_NAMES)
    raise InputError(
        f"{where}: {n!r} is not a canonical signal name{hint} (allowed: time/t, {', '.join(CANONICAL_SIGNALS)})"
    )


def _source(canonical: str, source: str, unit: str | None, row: int | None = None) -> SignalSource:
    return SignalSource(canonical, source, unit or None, parse_unit(unit, canonical), row)


def _check_unique(sources: Iterable[SignalSource], where: str) -> None:
    seen: set[str] = set()
    for s in sources:
        if s.canonical in seen:
            raise InputError(f"{where}: {s.canonical} is mapped twice")
        seen.add(s.canonical)


def _rows_mapping(entries: list, *, variable: str | None, origin: str, names: list | None = None, **kw) -> Mapping:
    """Build a ``rows`` mapping from entries (str ``name[unit]``, ``_``, None or dict)."""
    if not entries:
        raise InputError(f"{origin}: the row list is empty")
    signals, time = [], None
    for i, e in enumerate(entries):
        label = str(names[i]) if names and i < len(names) else f"row {i}"
        if e is None:
            continue
        if isinstance(e, dict):
            _check_keys(e, ("signal", "unit", "name"), f"{origin} row {i}")
            if e.get("signal") in (None, "_", ""):
                continue
            name, unit = str(e["signal"]), (None if e.get("unit") is None else str(e["unit"]))
            label = str(e.get("name", label))
        elif isinstance(e, str):
            name, unit = _name_unit(e, f"{origin} row {i}")
            if name in ("", "_", "-"):
                continue
        else:
            raise InputError(f"{origin} row {i}: expected a signal name, '_' or a mapping; got {e!r}")
        src = _source(_canonical(name, f"{origin} row {i}"), label, unit, row=i)
        if src.canonical == "time":
            if time is not None:
                raise InputError(f"{origin}: two time rows ({time.row} and {i})")
            time = src
        else:
            signals.append(src)
    _check_unique(signals, origin)
    if not signals:
        raise InputError(f"{origin}: maps no signals")
    return Mapping("rows", tuple(signals), time, variable=variable or None, n_rows=len(entries), origin=origin, **kw)


def _fields_from_string(spec: str) -> Mapping:
    signals, time = [], None
    for tok in _split_top(spec, ","):
        tok = tok.strip()
        if not tok:
            continue
        lhs, eq, rhs = tok.partition("=")
        if not eq or not lhs.strip() or not rhs.strip():
            raise InputError(f"--map entry {tok!r}: expected source=signal (e.g. /imu.linear_acceleration.x=accel_x)")
        src, u1 = _name_unit(lhs, "--map source")
        dst, u2 = _name_unit(rhs, "--map signal")
        if u1 and u2:
            raise InputError(f"--map entry {tok!r}: give the unit once, on the source or the signal")
        s = _source(_canonical(dst, f"--map entry {tok!r}"), src, u1 or u2)
        if s.canonical == "time":
            if time is not None:
                raise InputError("--map: time is mapped twice")
            time = s
        else:
            signals.append(s)
    _check_unique(signals, "--map")
    if not signals:
        raise InputError("--map maps no signals")
    return Mapping("fields", tuple(signals), time, origin="--map string")


def _check_keys(d: dict, allowed: Iterable[str], where: str) -> None:
    allowed = tuple(allowed)
    bad = [k for k in d if k not in allowed]
    if bad:
        hint = did_you_mean(str(bad[0]), allowed)
        raise InputError(f"{where}: unknown key {bad[0]!r}{hint} (allowed: {', '.join(allowed)})")


_TOP_KEYS = (
    "name",
    "description",
    "format",
    "layout",
    "variable",
    "rows",
    "row_names",
    "signals",
    "time",
    "sample_rate",
    "warnings",
    "notes",
    "detect",
)


def mapping_from_dict(d: dict, origin: str) -> Mapping:
    """A :class:`Mapping` from a dict with the YAML keys (``docs/log-format.md``); ``origin`` names it in messages.

    Raises
    ------
    InputError
        Unknown keys (with a "did you mean" hint), or values that do not parse.
    """
    if not isinstance(d, dict):
        raise InputError(f"{origin}: a mapping must be a YAML mapping (key: value); got {type(d).__name__}")
    _check_keys(d, _TOP_KEYS, origin)
    warnings = d.get("warnings") or []
    if isinstance(warnings, str):
        warnings = [warnings]
    kw = dict(
        name=d.get("name"),
        description=str(d.get("description") or "").strip(),
        warnings=tuple(str(w).strip() for w in warnings),
        detect=dict(d.get("detect") or {}),
    )
    if d.get("sample_rate") is not None:
        try:
            sr = float(d["sample_rate"])
        except (TypeError, ValueError):
            raise InputError(f"{origin}: sample_rate must be a number [Hz]; got {d['sample_rate']!r}") from None
        if not (math.isfinite(sr) and sr > 0):
            raise InputError(f"{origin}: sample_rate must be > 0 [Hz]; got {sr}")
        kw["sample_rate"] = sr
    has_rows, has_signals = d.get("rows") is not None, d.get("signals") is not None
    if has_rows == has_signals:
        raise InputError(f"{origin}: give either 'rows' (signals by position) or 'signals' (by name)")
    if has_rows:
        if not isinstance(d["rows"], list):
            raise InputError(f"{origin}: 'rows' must be a list")
        m = _rows_mapping(d["rows"], variable=d.get("variable"), origin=origin, names=d.get("row_names"), **kw)
        if d.get("time") is not None:
            raise InputError(f"{origin}: in a rows mapping mark the time row with 'time' in 'rows'")
        return m
    sig = d["signals"]
    if not isinstance(sig, dict):
        raise InputError(f"{origin}: 'signals' must map canonical names to sources")
    signals = [_field_entry(k, v, origin) for k, v in sig.items()]
    time = _field_entry("time", d["time"], origin) if d.get("time") is not None else None
    if any(s.canonical == "time" for s in signals):
        raise InputError(f"{origin}: give the time source under 'time', not in 'signals'")
    _check_unique(signals, origin)
    if not signals:
        raise InputError(f"{origin}: maps no signals")
    return Mapping("fields", tuple(signals), time, variable=d.get("variable"), origin=origin, **kw)


def _field_entry(key: Any, value: Any, origin: str) -> SignalSource:
    canonical = _canonical(str(key), f"{origin} signals")
    if isinstance(value, str):
        src, unit = _name_unit(value, f"{origin} {key}")
    elif isinstance(value, dict):
        _check_keys(value, ("source", "unit"), f"{origin} {key}")
        if not value.get("source"):
            raise InputError(f"{origin} {key}: 'source' is required")
        src, unit = str(value["source"]), (None if value.get("unit") is None else str(value["unit"]))
    else:
        raise InputError(f"{origin} {key}: expected 'source' or {{source: ..., unit: ...}}; got {value!r}")
    if not src:
        raise InputError(f"{origin} {key}: empty source")
    return _source(canonical, src, unit)


def _load_yaml(path: Path, origin: str) -> Mapping:
    import yaml

    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise InputError(f"cannot read mapping file {path}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise InputError(f"mapping file {path} is not UTF-8 text") from None
    try:
        d = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise InputError(f"mapping file {path} is not valid YAML: {str(e).splitlines()[0]}") from None
    return mapping_from_dict(d, origin)


# --------------------------------------------------------------------------- entry point
_PRESET_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def parse_mapping(spec: Any) -> Mapping | None:
    """Turn any mapping specification into a :class:`Mapping`.

    Parameters
    ----------
    spec : None, Mapping, dict, path or str
        None (no mapping); a :class:`Mapping`; a dict with the YAML keys; a path to a
        ``.yaml``/``.yml``/``.json`` file; a preset name; or a ``--map`` string in the
        ``rows`` (``VAR:t,pitch,...``) or ``fields`` (``src=signal,...``) form.

    Raises
    ------
    InputError
        Anything that does not parse, with the offending part named.
    """
    if spec is None or isinstance(spec, Mapping):
        return spec
    if isinstance(spec, dict):
        return mapping_from_dict(spec, "mapping")
    if isinstance(spec, os.PathLike):
        p = Path(spec)
        if not p.is_file():
            raise InputError(f"mapping file {p} not found")
        return _load_yaml(p, str(p))
    if not isinstance(spec, str):
        raise InputError(
            f"mapping must be a preset name, a --map string, a YAML path or a dict; got {type(spec).__name__}"
        )
    text = spec.strip()
    if not text:
        raise InputError("empty mapping")
    if text.lower().endswith((".yaml", ".yml", ".json")) and "=" not in text:
        p = Path(text)
        if not p.is_file():
            raise InputError(f"mapping file {p} not found")
        return _load_yaml(p, str(p))
    if "=" in text:
        return _fields_from_string(text)
    head = _split_top(text, ":")
    if len(head) > 1:  # VAR:rows
        var = head[0].strip()
        rest = ":".join(head[1:])
        if var in ("", "*"):
            var = None
        elif not re.match(r"^[A-Za-z_][A-Za-z0-9_.]*$", var):
            raise InputError(f"--map: {var!r} is not a MAT variable name (expected VAR:t,signal,...)")
        return _rows_mapping(_split_top(rest, ","), variable=var, origin="--map string")
    if "," in text:
        return _rows_mapping(_split_top(text, ","), variable=None, origin="--map string")
    if _PRESET_NAME.match(text):
        from .presets import load_preset  # presets are mappings: imported here, where a name is met

        return load_preset(text)
    raise InputError(f"cannot parse mapping {text!r}: expected a preset name, VAR:t,signal,... or src=signal,...")


# --------------------------------------------------------------------------- topics
def _split_topic(source: str, known: list[str]) -> tuple[str, str]:
    for topic in known:
        if source.startswith(topic + ".") or source == topic:
            return topic, source[len(topic) + 1 :]
    slash = source.rfind("/")
    dot = source.find(".", slash + 1)
    if dot < 0:
        return source, ""
    return source[:dot], source[dot + 1 :]
