"""``aero2 ingest FILE --out run.mcap``: convert any supported log into the project's format.

Reads FILE with :func:`pipeline.logs.read_run` (MCAP from any tool, MAT, CSV,
Parquet; format detected from the content; ``--map`` for foreign layouts), applies
``--labels`` and writes the Run atomically with :func:`pipeline.logs.write_run`
(format from the suffix of ``--out``; normally ``.mcap``). Warnings met on the way
go to stderr and into the output's run metadata (``meta.extra["ingest_warnings"]``).
"""

from __future__ import annotations

import argparse
import json
import logging
from dataclasses import fields
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..run import FaultLabels, Run
from ._common import add_map_argument

__all__ = ["register", "ingest", "parse_labels"]

log = logging.getLogger("pipeline")

_PAIRS = {"blades": int, "break_fraction": float, "gamma": float}
_LABEL_KEYS = tuple(f.name for f in fields(FaultLabels))


def register(sub) -> None:
    p = sub.add_parser(
        "ingest",
        help="convert a log (foreign MCAP, MAT, CSV, Parquet) into the project's MCAP format",
        description="Read FILE (format detected from its content), map foreign names and units with --map, "
                    "validate it, set --labels, and write it atomically to --out (.mcap; .csv and .parquet "
                    "also work). Mapping syntax and presets: docs/log-format.md, 'Foreign formats and "
                    "mappings'.",
    )
    p.add_argument("file", metavar="FILE", help="input log")
    p.add_argument("--out", required=True, metavar="OUT", help="output file, e.g. run.mcap")
    add_map_argument(p)
    p.add_argument("--labels", metavar="LABELS",
                   help="fault labels: JSON ('{\"blades\": [1, 0]}'), @file.json, or key=value pairs "
                        "('blades=1,0,gamma=0.3,0,onset=12'); keys: " + ", ".join(_LABEL_KEYS))
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=_main)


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
    bad = [k for k in given if k not in _LABEL_KEYS]
    if bad:
        raise InputError(f"--labels: unknown key {bad[0]!r} (keys: {', '.join(_LABEL_KEYS)})")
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
                raise InputError(f"--labels: {k} values must be {_PAIRS[k].__name__}s; got {','.join(vals)}") \
                    from None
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


def ingest(path, out, mapping: Any = None, labels: str | None = None) -> tuple[Run, Path]:
    """Read ``path``, set ``labels``, write ``out``; returns the Run and the written path.

    Raises
    ------
    PipelineError
        Any problem with the input, the mapping, the labels or the output name.
    """
    from ..logs import SUFFIXES, read_run, write_run

    src, dst = Path(path), Path(out)
    if dst.suffix.lower() not in SUFFIXES:  # say so before reading a long log
        raise InputError(f"--out {dst.name!r}: cannot tell the output format; use a suffix among "
                         f"{', '.join(SUFFIXES)}")
    if src.exists() and dst.exists() and src.resolve() == dst.resolve():
        raise InputError(f"--out {dst} is the input file; write to another file")

    run = read_run(src, mapping=mapping)
    if labels:
        run.labels = parse_labels(labels, run.labels)
    if run.warnings:  # kept in the output's metadata: formats have no other place for them
        run.meta.extra = {**run.meta.extra, "ingest_warnings": list(run.warnings)}
    return run, write_run(run, dst)


def _main(args: argparse.Namespace) -> int:
    run, written = ingest(args.file, args.out, args.mapping, args.labels)
    for w in run.warnings:
        log.warning("%s", w)
    summary = {
        "file": str(args.file), "out": str(written), "source": run.meta.source,
        "samples": int(len(run.data)), "sample_rate_hz": float(run.meta.sample_rate),
        "duration_s": float(run.duration), "signals": list(run.signals),
        "mapping": run.meta.extra.get("mapping", {}).get("origin") if isinstance(
            run.meta.extra.get("mapping"), dict) else None,
        "location": run.labels.location, "warnings": list(run.warnings),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        via = f" via {summary['mapping']}" if summary["mapping"] else ""
        print(f"wrote {written}: {summary['samples']} samples x {len(run.signals)} signals at "
              f"{run.meta.sample_rate:g} Hz ({run.duration:.6g} s) from {args.file} [{run.meta.source}{via}]; "
              f"{len(run.warnings)} warning(s)")
    return 0
