"""Reader for MATLAB MAT files (v4/v5/v7 through :func:`scipy.io.loadmat`).

Quanser's Simulink/QUARC models log a matrix with one signal per row (the 2-DOF PD
example: 7 x N, rows t, Vp, pitch_ref, pitch, Vy, yaw_ref, yaw at 500 Hz), or a
"To Workspace" struct (``s.time``, ``s.signals.values`` N x k, or a list of
``signals``). A struct is read as the matrix ``[time; values']``, so one ``rows``
mapping serves both. Without a mapping the reader takes

1. the preset whose row count fits the file's only such matrix (7 rows:
   ``quanser-pd-2dof``; 11 rows: ``quanser-open-loop-11``), logged at info level;
2. else variables named like canonical signals (``pitch``, ``voltage0``...) with a
   ``t``/``time``/``tout`` vector;
3. else it stops with a :class:`~pipeline.errors.LogFormatError` listing the
   variables and a ``--map`` example.

MAT v7.3 files are HDF5 containers; h5py is not a dependency, so they are refused
with a message saying how to re-save them. Every failure is a
:class:`~pipeline.errors.PipelineError`.
"""

from __future__ import annotations

import io
import logging
import os
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import pandas as pd

from ..errors import InputError, LogFormatError, MissingSignalError, PipelineError
from ..run import Run, RunMeta
from ..signals import is_canonical
from ._hints import did_you_mean
from ._sniff import HDF5_MAGIC
from .mapping import Mapping, parse_mapping
from .mat_v5 import DamagedMatError, check_v5
from .presets import detect_rows_preset
from .validate import validate_run

__all__ = ["read_mat", "is_mat_v73"]

logger = logging.getLogger("pipeline")

_TIME_VARS = ("t", "time", "tout")


def is_mat_v73(head: bytes) -> bool:
    """True if ``head`` (the first >= 520 bytes of a file) is a MAT v7.3 / HDF5 file."""
    return head[:10] == b"MATLAB 7.3" or head[512:520] == HDF5_MAGIC or head[:8] == HDF5_MAGIC


def read_mat(path: str | os.PathLike | BinaryIO, mapping: Any = None) -> Run:
    """Read a MAT file into a validated :class:`~pipeline.run.Run`.

    Parameters
    ----------
    path : path or binary file object
    mapping : optional
        Anything :func:`pipeline.logs.mapping.parse_mapping` takes: a preset name,
        ``"VAR:t,voltage0,..."`` (rows), ``"var=signal,..."`` (variables or
        ``struct.field`` paths) or a YAML mapping. Default: auto-detection (module
        docstring).

    Returns
    -------
    Run
        Source ``"mat"``; ``meta.extra`` holds the file, variable and mapping used.

    Raises
    ------
    LogFormatError
        Empty, damaged, truncated or v7.3 file; no usable variable.
    MissingSignalError, InputError
        A mapped variable/row is missing or a required signal cannot be found
        (:func:`pipeline.logs.validate.validate_run`).
    """
    m = parse_mapping(mapping)
    name, raw = _read_bytes(path)
    if not raw:
        raise LogFormatError(f"{name} is empty (0 bytes)")
    if is_mat_v73(raw[:1024]):
        raise LogFormatError(
            f"{name} is a MATLAB v7.3 (HDF5) MAT file, which needs h5py (not installed); re-save it in MATLAB "
            "with save(file, '-v7') or export it as CSV"
        )
    wanted = _wanted_vars(m)
    variables = _loadmat(raw, name, wanted)
    if wanted is not None and not _has_needed(variables, m):  # reload all, for a helpful message
        variables = _loadmat(raw, name, None)
    if not variables:
        raise LogFormatError(f"{name} holds no MATLAB variables")
    notes: list[str] = []
    auto = m is None
    if m is None:
        m = _detect(variables, name)
    if m.layout == "rows":
        var, X = _pick_matrix(variables, m, name, notes)
        t, cols = _apply_rows(X, m, name)
    else:
        var = None
        t, cols = _apply_fields(variables, m, name)
    if auto:
        logger.info("%s: no mapping given; using %s%s", name, m.label, f" on variable {var}" if var else "")
    warnings = list(m.warnings) + notes
    extra = {"file": name, "mapping": {**m.to_dict(), "auto_detected": auto}}
    if var:
        extra["variable"] = var
    df = pd.DataFrame(cols, index=pd.Index(t, name="time"), copy=False)  # validate_run copies once
    return validate_run(Run(df, RunMeta(sample_rate=float("nan"), source="mat", extra=extra), warnings=warnings))


# --------------------------------------------------------------------------- loading
def _read_bytes(path: Any) -> tuple[str, bytes]:
    if hasattr(path, "read"):
        data = path.read()
        if not isinstance(data, bytes):
            raise InputError("read_mat needs a binary file object (open(..., 'rb'))")
        return str(getattr(path, "name", "<stream>")), data
    p = Path(path)
    return str(p), p.read_bytes()


def _wanted_vars(m: Mapping | None) -> list[str] | None:
    if m is None:
        return None
    if m.layout == "rows":
        return [m.variable] if m.variable else None
    names = {s.source.split(".")[0] for s in m.signals}
    if m.time is not None:
        names.add(m.time.source.split(".")[0])
    else:
        names.update(_TIME_VARS)
    return sorted(names)


def _has_needed(variables: dict[str, Any], m: Mapping) -> bool:
    if m.layout == "rows":
        return m.variable in variables
    heads = {s.source.split(".")[0] for s in m.signals}
    if m.time is not None:
        heads.add(m.time.source.split(".")[0])
    return heads <= set(variables)


def _loadmat(raw: bytes, name: str, variable_names: list[str] | None) -> dict[str, Any]:
    import scipy.io

    if raw[:6] == b"MATLAB":
        try:
            raw = check_v5(raw)
        except DamagedMatError as e:
            raise LogFormatError(f"{name} is a damaged or truncated MAT file ({e})") from None
    try:
        d = scipy.io.loadmat(io.BytesIO(raw), simplify_cells=True, variable_names=variable_names)
    except PipelineError:
        raise
    except MemoryError:
        raise LogFormatError(f"{name}: damaged MAT file (a variable claims more memory than exists)") from None
    except Exception as e:  # scipy raises many types on damaged input
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise LogFormatError(f"{name} is not a readable MAT file (damaged or truncated?): {msg}") from None
    return {k: v for k, v in d.items() if not k.startswith("__")}


# --------------------------------------------------------------------------- matrices
def _numeric(v: Any) -> np.ndarray | None:
    if isinstance(v, np.ndarray) and v.dtype.kind in "biuf" and v.size:
        return v.astype(np.float64, copy=False)
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return np.array([float(v)])
    return None


def _struct_matrix(v: Any) -> np.ndarray | None:
    """``[time; values']`` of a To Workspace struct (time row first), or None."""
    if not isinstance(v, dict) or "signals" not in v:
        return None
    sig = v["signals"]
    parts = sig if isinstance(sig, (list, np.ndarray)) else [sig]
    cols = []
    for p in parts:
        if not isinstance(p, dict) or "values" not in p:
            return None
        x = _numeric(p["values"])
        if x is None or x.ndim > 2:
            return None
        cols.append(x.reshape(x.shape[0], -1) if x.ndim == 2 else x[:, None])
    if not cols or len({c.shape[0] for c in cols}) != 1:
        return None
    values = np.hstack(cols)
    time = _numeric(v.get("time"))
    if time is not None and time.ndim == 1 and time.size == values.shape[0]:
        return np.vstack([time[None, :], values.T])
    return values.T


def _matrices(variables: dict[str, Any]) -> dict[str, np.ndarray]:
    out = {}
    for k, v in variables.items():
        x = _numeric(v)
        if x is not None and x.ndim == 2 and min(x.shape) > 1:
            out[k] = x
            continue
        s = _struct_matrix(v)
        if s is not None:
            out[k] = s
    return out


def _describe(variables: dict[str, Any]) -> str:
    parts = []
    for k, v in list(variables.items())[:12]:
        if isinstance(v, np.ndarray):
            parts.append(f"{k} ({'x'.join(map(str, v.shape))} {v.dtype})")
        elif isinstance(v, dict):
            parts.append(f"{k} (struct: {', '.join(list(v)[:6])})")
        else:
            parts.append(f"{k} ({type(v).__name__})")
    return ", ".join(parts) + (" ..." if len(variables) > 12 else "")


def _orient(X: np.ndarray, n_rows: int) -> tuple[np.ndarray, bool] | None:
    if X.shape[0] == n_rows:
        return X, False
    if X.shape[1] == n_rows:
        return X.T, True
    return None


def _detect(variables: dict[str, Any], name: str) -> Mapping:
    mats = _matrices(variables)
    hits = []
    for k, X in mats.items():
        for n_sig, n_t in (X.shape, X.shape[::-1]):
            if n_t > n_sig:
                p = detect_rows_preset(n_sig)
                if p is not None:
                    hits.append((k, p))
    if len(hits) == 1:
        return hits[0][1]
    if len(hits) > 1:
        raise LogFormatError(
            f"{name}: several variables fit a preset ({', '.join(f'{k}: {p.name}' for k, p in hits)}); "
            f"say which with --map VAR:t,... or a YAML mapping with 'variable'"
        )
    vec = {k: _numeric(v) for k, v in variables.items() if is_canonical(k)}
    vec = {k: v for k, v in vec.items() if v is not None and v.squeeze().ndim == 1}
    tvar = next((k for k in _TIME_VARS if k in variables and _numeric(variables[k]) is not None), None)
    if vec and tvar:
        return parse_mapping({"signals": {k: k for k in vec}, "time": tvar})
    raise LogFormatError(
        f"{name}: cannot tell which variable holds which signal (variables: {_describe(variables)}); give a "
        "mapping, e.g. --map 'data:t,voltage0,pitch_ref,pitch,voltage1,yaw_ref,yaw' or --map quanser-pd-2dof"
    )


def _pick_matrix(variables: dict[str, Any], m: Mapping, name: str, notes: list[str]) -> tuple[str, np.ndarray]:
    assert m.n_rows is not None
    if m.variable is not None:
        if m.variable not in variables:
            hint = did_you_mean(m.variable, list(variables))
            raise InputError(f"{name} has no variable {m.variable!r}{hint} (variables: {_describe(variables)})")
        v = variables[m.variable]
        X = _numeric(v)
        if X is None or X.ndim != 2:
            X = _struct_matrix(v)
        if X is None:
            raise InputError(
                f"{name}: variable {m.variable} is not a numeric matrix or To Workspace struct "
                f"({_describe({m.variable: v})})"
            )
        cands = {m.variable: X}
    else:
        cands = _matrices(variables)
    fits = {k: o for k, X in cands.items() if (o := _orient(X, m.n_rows)) is not None}
    if not fits:
        raise InputError(
            f"{name}: {m.label} describes {m.n_rows} rows but no variable has {m.n_rows} rows "
            f"or columns (variables: {_describe(variables)})"
        )
    if len(fits) > 1:
        raise InputError(f"{name}: several variables have {m.n_rows} rows ({', '.join(fits)}); name one: --map VAR:...")
    var, (X, transposed) = next(iter(fits.items()))
    if transposed:
        notes.append(f"variable {var} is {X.shape[1]}x{X.shape[0]} (one signal per column): transposed")
    return var, X


def _apply_rows(X: np.ndarray, m: Mapping, name: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    cols = {s.canonical: s.convert(X[s.row]) for s in m.signals}
    n = X.shape[1]
    if m.time is not None:
        t = m.time.convert(X[m.time.row])
    elif m.sample_rate:
        t = np.arange(n, dtype=np.float64) / m.sample_rate
    else:
        raise MissingSignalError(f"{name}: {m.label} marks no time row (t/time) and gives no sample_rate")
    return t, cols


def _lookup(variables: dict[str, Any], path: str, name: str, what: str) -> np.ndarray:
    head, *rest = path.split(".")
    if head not in variables:
        hint = did_you_mean(head, list(variables))
        raise InputError(f"{name} has no variable {head!r} (for {what}){hint}; variables: {_describe(variables)}")
    v = variables[head]
    for i, part in enumerate(rest):
        if isinstance(v, dict) and part in v:
            v = v[part]
        elif (
            isinstance(v, (list, np.ndarray))
            and part.isdigit()
            and int(part) < len(v)
            and (isinstance(v, list) or v.dtype == object)
        ):
            v = v[int(part)]
        else:
            raise InputError(f"{name}: {'.'.join([head, *rest[:i]])} has no field {part!r} (for {what})")
    x = _numeric(v)
    if x is None or x.squeeze().ndim > 1:
        raise InputError(f"{name}: {path} (for {what}) is not a numeric vector")
    return x.reshape(-1)


def _apply_fields(variables: dict[str, Any], m: Mapping, name: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    cols = {s.canonical: s.convert(_lookup(variables, s.source, name, s.canonical)) for s in m.signals}
    lengths = {k: v.size for k, v in cols.items()}
    if len(set(lengths.values())) != 1:
        raise InputError(
            f"{name}: mapped variables differ in length ({', '.join(f'{k}: {n}' for k, n in lengths.items())})"
        )
    n = next(iter(lengths.values()))
    if m.time is not None:
        t = m.time.convert(_lookup(variables, m.time.source, name, "time"))
    else:
        tvar = next((k for k in _TIME_VARS if k in variables), None)
        if tvar is not None:
            t = _lookup(variables, tvar, name, "time")
        elif m.sample_rate:
            t = np.arange(n, dtype=np.float64) / m.sample_rate
        else:
            raise MissingSignalError(
                f"{name}: no time vector (t, time or tout); map one (e.g. 'clock=time') "
                "or give sample_rate in a YAML mapping"
            )
    if t.size != n:
        raise InputError(f"{name}: the time vector has {t.size} samples but the signals have {n}")
    return t, cols
