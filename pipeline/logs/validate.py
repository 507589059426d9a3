"""Validation of ingested runs: what is fixed with a warning, what is an error.

:func:`validate_run` is the last step of every foreign-format reader. It returns a
clean :class:`~pipeline.run.Run` (canonical columns in canonical order, float64,
strictly increasing uniform time) or raises a :class:`~pipeline.errors.PipelineError`
subclass whose message says what to change. The policy:

======================================  ==========================================
problem                                 outcome
======================================  ==========================================
no samples / fewer than 2               ``LogFormatError``
non-canonical columns                   dropped, warning
non-numeric column                      ``InputError``
pitch, yaw, voltage0 or voltage1        ``MissingSignalError`` (lists what the log
missing                                 has, points at ``--map``)
pitch_rate / yaw_rate missing           derived from the angle
                                        (:func:`~pipeline.logs.resample.derive_rate`),
                                        warning
non-finite time stamps                  rows dropped if <= 1 %, else ``InputError``
time going backwards                    stable sort if <= 1 % of steps, else
                                        ``InputError`` (usually a wrong time row)
duplicate time stamps                   first kept if the duplicates are identical
                                        rows or <= 1 %, else ``InputError``
NaN/inf in a required signal            linear interpolation if <= 1 %, else
                                        ``InputError``
NaN/inf in an optional signal           interpolated (<= 50 %) or the column dropped,
                                        warning
value beyond a physical limit           ``InputError`` naming the likely unit
(:data:`pipeline.signals.LIMITS`)       (e.g. ``[deg]``) to add to the mapping
non-uniform sampling                    linear resampling to the estimated rate,
                                        gaps reported, warning
wrapped rotor angle outside [0, 2 pi)   wrapped, warning
time starting below 0                   shifted to start at 0, warning
voltage with no motor response          warning (the command channel is suspect)
======================================  ==========================================

Sorting and de-duplicating are "safe" only when rare: a log whose time goes
backwards at many steps almost always has the wrong row or column mapped as time,
and fixing it silently would hide that.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

import numpy as np
import pandas as pd

from ..errors import InputError, LogFormatError, MissingSignalError
from ..run import Run
from ..signals import (
    CANONICAL_SIGNALS,
    DERIVED_SIGNALS,
    LIMITS,
    LOG_REQUIRED_SIGNALS,
    REQUIRED_SIGNALS,
    WRAPPED_SIGNALS,
    is_canonical,
    limited_by,
    signal,
)
from . import resample as rs

__all__ = ["MAX_BAD_FRACTION", "validate_run"]

logger = logging.getLogger("pipeline")

#: Share of bad samples (NaN/inf, backwards or duplicate stamps) fixed with a warning.
MAX_BAD_FRACTION = 0.01


def validate_run(run: Run, *, derive_rates: bool = True, max_bad_fraction: float = MAX_BAD_FRACTION) -> Run:
    """Check and clean an ingested run (see the module docstring for the policy).

    Parameters
    ----------
    run : Run
        Freshly read run: index time [s], canonical columns in SI units.
    derive_rates : bool
        Derive missing ``pitch_rate``/``yaw_rate`` from the angles (else they are
        required like the others).
    max_bad_fraction : float
        Share of bad samples repaired with a warning rather than refused.

    Returns
    -------
    Run
        A new Run: canonical columns in canonical order (float64), strictly
        increasing uniform time, ``meta.sample_rate`` from the time stamps, the
        input's warnings plus this step's.

    Raises
    ------
    LogFormatError, MissingSignalError, InputError
        See the module docstring.
    """
    if not isinstance(run, Run):
        raise InputError(f"validate_run needs a Run; got {type(run).__name__}")
    warnings = list(run.warnings)
    extra = dict(run.meta.extra)
    df = run.data
    if len(df) == 0:
        raise LogFormatError("the log holds no samples")

    unknown = [str(c) for c in df.columns if not is_canonical(c)]
    if unknown:
        warnings.append(
            f"ignored non-canonical column(s) {', '.join(unknown[:10])}"
            + (f" and {len(unknown) - 10} more" if len(unknown) > 10 else "")
        )
    names = [c for c in CANONICAL_SIGNALS if c in df.columns]
    _require(names, derive_rates)
    cols = {n: _as_float(df[n], n) for n in names}
    if isinstance(df.index, (pd.DatetimeIndex, pd.TimedeltaIndex)):
        extra["time_origin"] = str(df.index[0])
        t = np.asarray((df.index - df.index[0]) / pd.Timedelta(1, "s"), dtype=np.float64)
    else:
        t = _as_float(pd.Series(df.index), "time")

    t, cols = _clean_time(t, cols, max_bad_fraction, warnings)
    if t.size < 2:
        raise LogFormatError(f"the log holds {t.size} usable sample(s); at least 2 are needed")
    _check_limits(cols)
    _fix_nonfinite(t, cols, max_bad_fraction, warnings)
    _wrap_rotor_angles(cols, warnings)

    if not rs.is_uniform(t):
        merged = rs.merge_streams({"the log": (t, cols)})
        t, cols = merged.t, merged.signals
        warnings += merged.warnings
        extra["resample"] = merged.info
    rate = rs.estimate_rate(t)
    if (
        math.isfinite(run.meta.sample_rate)
        and run.meta.sample_rate > 0
        and abs(run.meta.sample_rate - rate) > 0.01 * rate
    ):
        warnings.append(
            f"declared sample rate {run.meta.sample_rate:g} Hz differs from the time stamps' "
            f"{rate:g} Hz; using {rate:g} Hz"
        )
    if t[0] < 0:
        warnings.append(f"time starts at {t[0]:.6g} s; shifted to start at 0")
        extra["time_offset_s"] = float(t[0])
        t = t - t[0]

    if derive_rates:
        derived = extra.get("derived_signals", {})
        for name in DERIVED_SIGNALS:
            angle = signal(name).derived_from
            if name not in cols:
                cols[name] = rs.derive_rate(t, cols[angle])
                n = rs.rate_window(t.size, rate)
                how = (
                    f"Savitzky-Golay differentiator (order 2, {n}-sample = {(n - 1) / rate:.3g} s window)"
                    if n >= 5
                    else "central difference (numpy.gradient; too few samples for a filter)"
                )
                derived[name] = f"d({angle})/dt by {how}"
                warnings.append(f"{name} was not logged: derived from {angle} by a {how}")
        if derived:
            extra["derived_signals"] = derived
    _check_motor_response(cols, warnings)

    order = [c for c in CANONICAL_SIGNALS if c in cols]
    # the arrays are this function's own copies: wrap them, do not copy again (memory: one copy per ingest)
    data = pd.DataFrame({c: cols[c] for c in order}, index=pd.Index(t, name="time"), copy=False)
    meta = replace(run.meta, sample_rate=rate, extra=extra)
    for w in warnings[len(run.warnings) :]:
        logger.debug("validate: %s", w)
    return Run(data, meta, run.labels, warnings)


# --------------------------------------------------------------------------- steps
def _require(names: list[str], derive_rates: bool) -> None:
    need = LOG_REQUIRED_SIGNALS if derive_rates else LOG_REQUIRED_SIGNALS + DERIVED_SIGNALS
    miss = [n for n in need if n not in names]
    if miss:
        have = ", ".join(names) if names else "no canonical signals"
        raise MissingSignalError(
            f"the log lacks required signal(s) {', '.join(miss)} (state pitch, yaw and command voltage0, "
            f"voltage1 are required); it has {have}. Map them with --map (docs/log-format.md)"
        )


def _as_float(s: pd.Series, name: str) -> np.ndarray:
    try:
        return s.to_numpy(dtype=np.float64, na_value=np.nan, copy=True)  # owned: repaired in place
    except (TypeError, ValueError):
        try:
            conv = pd.to_numeric(s, errors="coerce")
            bad = s[conv.isna() & s.notna()]
        except (TypeError, ValueError):
            bad = s
        example = bad.iloc[0] if len(bad) else s.iloc[0]
        raise InputError(f"{name} is not numeric (e.g. {example!r}; {s.dtype})") from None


def _clean_time(
    t: np.ndarray, cols: dict[str, np.ndarray], frac: float, warnings: list[str]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    n = t.size
    bad = ~np.isfinite(t)
    if bad.any():
        nb = int(bad.sum())
        if nb > frac * n:
            raise InputError(f"time is NaN/inf at {nb} of {n} samples; is the time row/column right?")
        keep = ~bad
        t, cols = t[keep], {k: v[keep] for k, v in cols.items()}
        warnings.append(f"dropped {nb} sample(s) with NaN/inf time stamps")
    if t.size < 2:
        return t, cols
    dt = np.diff(t)
    back = int((dt < 0).sum())
    if back:
        if back > frac * t.size:
            raise InputError(
                f"time goes backwards at {back} of {t.size - 1} steps; is the time row/column right? "
                "(check the mapping: the time row is marked t/time)"
            )
        order = np.argsort(t, kind="stable")
        t, cols = t[order], {k: v[order] for k, v in cols.items()}
        warnings.append(f"time stamps out of order at {back} step(s): sorted by time")
        dt = np.diff(t)
    dup = np.flatnonzero(dt == 0) + 1
    if dup.size:
        same = all(np.array_equal(v[dup], v[dup - 1], equal_nan=True) for v in cols.values())
        if not same and dup.size > frac * t.size:
            raise InputError(
                f"time repeats at {dup.size} of {t.size} samples with different values; is the time "
                "resolution too coarse (ms stamps at 500 Hz?) or the time row/column wrong?"
            )
        keep = np.ones(t.size, dtype=bool)
        keep[dup] = False
        t, cols = t[keep], {k: v[keep] for k, v in cols.items()}
        what = "identical duplicate rows" if same else "samples with duplicate time stamps (first kept)"
        warnings.append(f"dropped {dup.size} {what}")
    return t, cols


def _check_limits(cols: dict[str, np.ndarray]) -> None:
    for lim in LIMITS:
        limit, unit, hints = lim.max_abs, lim.unit, lim.hints
        for n in limited_by(lim):
            if n not in cols:
                continue
            x = cols[n]
            x = x[np.isfinite(x)]
            if x.size == 0:
                continue
            peak = float(np.max(np.abs(x)))
            if peak <= limit:
                continue
            hint = next((h for h, top in hints if peak <= top), None)
            fix = (
                f"{_unit_word(hint)}? add [{hint}] to the mapping (e.g. {n}[{hint}])"
                if hint
                else "check the mapping's rows/columns and units"
            )
            raise InputError(f"{n} reaches {_signed_peak(cols[n]):.4g}, beyond the plausible +-{limit:g} {unit}: {fix}")


def _signed_peak(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(x[np.argmax(np.abs(x))])


def _unit_word(hint: str) -> str:
    return {
        "deg": "degrees",
        "deg/s": "degrees per second",
        "rpm": "revolutions per minute",
        "mV": "millivolts",
        "mA": "milliamperes",
        "mg": "milli-g",
    }.get(hint, "encoder counts" if hint.startswith("counts") else hint)


def _fix_nonfinite(t: np.ndarray, cols: dict[str, np.ndarray], frac: float, warnings: list[str]) -> None:
    for n in list(cols):
        x = cols[n]
        ok = np.isfinite(x)
        nb = int(x.size - ok.sum())
        if nb == 0:
            continue
        required = n in REQUIRED_SIGNALS
        if required and nb > frac * x.size:
            raise InputError(
                f"{n} is NaN/inf at {nb} of {x.size} samples ({100 * nb / x.size:.1f} %, more "
                f"than the {100 * frac:g} % that can be interpolated)"
            )
        if not required and (ok.sum() < 2 or nb > 0.5 * x.size):
            del cols[n]
            warnings.append(f"dropped {n}: NaN/inf at {nb} of {x.size} samples")
            continue
        if ok.sum() < 2:
            raise InputError(f"{n} has fewer than 2 finite samples")
        x[~ok] = np.interp(t[~ok], t[ok], x[ok])
        warnings.append(f"{n}: {nb} NaN/inf sample(s) linearly interpolated")


def _wrap_rotor_angles(cols: dict[str, np.ndarray], warnings: list[str]) -> None:
    for n in WRAPPED_SIGNALS:
        if n in cols:
            x = cols[n]
            if np.any(x < 0) or np.any(x >= 2 * math.pi):
                cols[n] = np.mod(x, 2 * math.pi)
                warnings.append(f"{n} outside [0, 2 pi): wrapped")


def _check_motor_response(cols: dict[str, np.ndarray], warnings: list[str]) -> None:
    """Warn when a motor's voltage is well away from 0 but its speed/current never moves."""
    for i in (0, 1):
        v = cols.get(f"voltage{i}")
        speed, current = cols.get(f"speed{i}"), cols.get(f"current{i}")
        if v is None or (speed is None and current is None):
            continue
        vmed = float(np.median(np.abs(v)))
        if vmed < 2.0:
            continue
        still_speed = speed is None or float(np.max(np.abs(speed))) < 1.0
        still_current = current is None or float(np.ptp(current)) < 0.02
        if still_speed and still_current:
            parts = []
            if speed is not None:
                parts.append(f"speed{i} stays below 1 rad/s")
            if current is not None:
                parts.append(f"current{i} varies by {float(np.ptp(current)):.3g} A")
            warnings.append(
                f"voltage{i} is {vmed:.3g} V (median) but {' and '.join(parts)}: motor {i} does "
                f"not respond, so voltage{i} is probably not what reached the amplifier"
            )
