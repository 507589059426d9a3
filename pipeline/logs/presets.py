"""The shipped mapping presets: YAML files in ``pipeline/presets/``, loaded by name or detected by layout.

A preset is a :class:`~pipeline.logs.mapping.Mapping` with a name and, optionally,
a ``detect`` rule that lets a reader pick it without being told: ``{rows: N}`` (a
MAT matrix of N signal rows) or ``{topics: [...]}`` (an MCAP file holding all of
these topics). ``docs/log-format.md`` (*Presets*) lists them.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from importlib import resources
from typing import Any

from ..errors import InputError
from ._hints import did_you_mean
from .mapping import Mapping, mapping_from_dict

__all__ = ["load_preset", "list_presets", "detect_rows_preset", "detect_topics_preset"]

_PRESET_DIR = "presets"
_PRESET_CACHE: dict[str, Mapping] = {}


def _preset_files() -> dict[str, Any]:
    root = resources.files("pipeline").joinpath(_PRESET_DIR)
    try:
        items = list(root.iterdir())
    except (FileNotFoundError, NotADirectoryError):  # pragma: no cover - broken install
        return {}
    return {p.name[:-5]: p for p in items if p.name.endswith(".yaml")}


def load_preset(name: str) -> Mapping:
    """The shipped preset ``name`` (see :func:`list_presets`).

    Raises
    ------
    InputError
        Unknown name (with a "did you mean" hint).
    """
    if name in _PRESET_CACHE:
        return _PRESET_CACHE[name]
    files = _preset_files()
    if name not in files:
        hint = did_you_mean(name, list(files))
        raise InputError(f"unknown mapping preset {name!r}{hint} (presets: {', '.join(sorted(files))})")
    import yaml

    d = yaml.safe_load(files[name].read_text(encoding="utf-8"))
    m = mapping_from_dict(d, f"preset {name}")
    m = replace(m, name=name, origin=f"preset {name}")
    _PRESET_CACHE[name] = m
    return m


def list_presets() -> dict[str, Mapping]:
    """All shipped presets, by name."""
    return {n: load_preset(n) for n in sorted(_preset_files())}


def detect_rows_preset(n_rows: int) -> Mapping | None:
    """The one preset whose ``detect: {rows: n}`` rule matches a matrix of ``n_rows`` signals."""
    hits = [m for m in list_presets().values() if m.detect.get("rows") == n_rows]
    return hits[0] if len(hits) == 1 else None


def detect_topics_preset(topics: Iterable[str]) -> Mapping | None:
    """The one preset whose ``detect: {topics: [...]}`` topics are all in ``topics``."""
    have = set(topics)
    hits = [m for m in list_presets().values() if m.detect.get("topics") and set(m.detect["topics"]) <= have]
    return hits[0] if len(hits) == 1 else None
