"""Fault labels given as text: the ``--labels`` syntax of ``aero2 ingest``.

The labels themselves are :class:`aero2sim.labels.FaultLabels`; :func:`parse_labels`
reads a JSON object, ``@file.json`` or ``key=value`` pairs (``blades=1,0,gamma=0.3,0,onset=12``)
on top of the labels a log already carries.
"""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path
from typing import Any

from aero2sim.labels import FaultLabels

from .errors import InputError

__all__ = ["LABEL_KEYS", "parse_labels"]

#: Keys ``--labels`` accepts: the fields of :class:`~aero2sim.labels.FaultLabels`.
LABEL_KEYS = tuple(f.name for f in fields(FaultLabels))
_PAIRS = {"blades": int, "break_fraction": float, "gamma": float}


def parse_labels(text: str, base: FaultLabels | None = None) -> FaultLabels:
    """Fault labels from ``--labels`` text, on top of ``base``.

    Parameters
    ----------
    text : str
        A JSON object, ``@path`` to a JSON file, or ``key=value`` pairs separated by
        commas; the pair fields (``blades``, ``break_fraction``, ``gamma``) take two
        comma-separated values (motor 0, motor 1): ``blades=1,0,onset=12``.
    base : FaultLabels, optional
        Labels the file already carries; keys not given keep their value.

    Raises
    ------
    InputError
        Unparseable text, unknown key, wrong value.
    """
    text = text.strip()
    if text.startswith("@"):
        p = Path(text[1:])
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise InputError(f"--labels: cannot read {p}: {getattr(e, 'strerror', None) or e}") from None
        given = _json_labels(text, str(p))
    elif text.startswith("{"):
        given = _json_labels(text, "--labels")
    else:
        given = _pairs_labels(text)
    bad = [k for k in given if k not in LABEL_KEYS]
    if bad:
        raise InputError(f"--labels: unknown key {bad[0]!r} (keys: {', '.join(LABEL_KEYS)})")
    d = (base or FaultLabels()).to_dict()
    d.update(given)
    try:
        return FaultLabels(**d)
    except InputError as e:
        raise InputError(f"--labels: {e}") from None
    except (TypeError, ValueError) as e:
        raise InputError(f"--labels: bad value ({e})") from None


def _json_labels(text: str, where: str) -> dict:
    try:
        d = json.loads(text)
    except ValueError as e:
        raise InputError(f"{where}: not valid JSON ({e})") from None
    if not isinstance(d, dict):
        raise InputError(f"{where}: labels must be a JSON object")
    return d


def _pairs_labels(text: str) -> dict[str, Any]:
    raw: dict[str, list[str]] = {}
    key = None
    for tok in (t.strip() for t in text.split(",")):
        if "=" in tok:
            key, _, val = tok.partition("=")
            key = key.strip()
            if key in raw:
                raise InputError(f"--labels: {key} given twice")
            raw[key] = [val.strip()]
        elif key is not None and tok:
            raw[key].append(tok)
        elif tok:
            raise InputError(f"--labels: expected key=value, got {tok!r}")
    out: dict[str, Any] = {}
    for k, vals in raw.items():
        if k in _PAIRS:
            if len(vals) != 2:
                raise InputError(f"--labels: {k} needs two values (motor 0, motor 1), e.g. {k}=1,0")
            try:
                out[k] = [_PAIRS[k](v) for v in vals]
            except ValueError:
                raise InputError(f"--labels: {k} values must be {_PAIRS[k].__name__}s; got {','.join(vals)}") from None
        elif len(vals) != 1:
            raise InputError(f"--labels: {k} takes one value; got {','.join(vals)}")
        elif k == "onset":
            v = vals[0]
            try:
                out[k] = None if v.lower() in ("", "none", "null") else float(v)
            except ValueError:
                raise InputError(f"--labels: onset must be seconds or none; got {v!r}") from None
        elif k == "sensor_fault":
            out[k] = _json_labels(vals[0], "--labels sensor_fault")
        else:
            out[k] = None if vals[0].lower() in ("none", "null") else vals[0]
    return out
