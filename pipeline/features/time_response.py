"""Time-response metrics of reference steps (paper Tables 2-5).

A logged run holds many reference steps; :func:`reference_steps` cuts it into
segments, one per step of one axis, and :func:`step_metrics` measures each with
python-control's ``step_info`` after offsetting the segment so it starts at 0
and normalising by the step size (``step_info`` does not subtract the initial
value, see ``docs/metrics.md``).

Definitions (per segment of one axis, step size ``d = r_after - r_before``):

* rise time: 10 %-90 % of ``d`` (``step_info``) [s];
* overshoot: ``(max - r_after)/|d| * 100`` in the step's direction, >= 0 [%];
* steady-state error: ``|mean(y - r_after)| / |d| * 100`` over the last
  ``window`` seconds before the next reference change of *either* axis [%];
* steady-state SD of the angle and of a voltage over the same window.

A segment counts as *settled* only if it lasts ``min_settle`` seconds with no
reference change of either axis; unsettled segments get NaN steady-state values.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

__all__ = ["MIN_STEP", "STEP_METRICS", "StepSegment", "reference_steps", "step_metrics", "summarise_steps"]

#: A reference change larger than this [rad] is a step.
MIN_STEP = 1e-3
#: Per-step metrics that :func:`summarise_steps` averages.
STEP_METRICS = ("rise_time", "overshoot", "sse", "sd", "voltage_sd")


@dataclass(frozen=True)
class StepSegment:
    """One reference step of one axis: sample indices ``[start, stop)`` and levels [rad]."""

    start: int
    stop: int
    before: float
    after: float

    @property
    def size(self) -> float:
        return self.after - self.before


def _changes(ref: np.ndarray, min_step: float = MIN_STEP) -> np.ndarray:
    """Indices of the samples where ``ref`` (T,) changes by more than ``min_step``."""
    return np.flatnonzero(np.abs(np.diff(ref)) > min_step) + 1


def reference_steps(ref: np.ndarray, min_step: float = MIN_STEP) -> list[StepSegment]:
    """Steps of a piecewise-constant reference (T,): one segment per change larger than ``min_step``."""
    ref = np.asarray(ref, dtype=float)
    idx = _changes(ref, min_step)
    bounds = list(idx) + [ref.size]
    return [StepSegment(int(a), int(b), float(ref[a - 1]), float(ref[a])) for a, b in zip(bounds[:-1], bounds[1:])]


def step_metrics(t, y, ref, other_ref=None, voltage=None, window: float = 1.0, min_settle: float = 5.0):
    """Metrics of every step of ``ref`` in the response ``y``.

    Parameters
    ----------
    t : ndarray (T,)
        Time [s].
    y, ref : ndarray (T,)
        Measured angle and its reference [rad].
    other_ref : ndarray (T,), optional
        The other axis' reference; its changes end this axis' steady windows.
    voltage : ndarray (T,), optional
        A command voltage whose steady-state SD is reported [V].
    window : float
        Steady-state window before the next reference change [s].
    min_settle : float
        Shortest quiet time (no change of either reference) before the window
        for the segment to count as settled [s].

    Returns
    -------
    list of dict
        Per step: ``t0, size, rise_time, overshoot, sse, sd, voltage_sd, settled``.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    changes = _changes(ref)
    if other_ref is not None:
        changes = np.union1d(changes, _changes(other_ref))
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    out = []
    for seg in reference_steps(ref):
        sl = slice(seg.start, seg.stop)
        d = seg.size
        s = (y[sl] - seg.before) / d
        ts = t[sl] - t[seg.start]
        try:
            if s.size < 2:  # a step in the last sample: no response to measure (step_info needs two)
                raise ValueError
            info = ct.step_info(s, ts, yfinal=1.0)
        except (IndexError, ValueError):  # the response never reached 90 % of the step (an axis that did not follow)
            info = {"RiseTime": np.nan, "Overshoot": np.nan}
        # end of the quiet stretch: next change of either reference after the start
        nxt = changes[changes > seg.start]
        end = int(nxt[0]) if nxt.size else y.size
        end = min(end, seg.stop)
        prev = changes[changes <= seg.start]
        quiet_from = int(prev[-1]) if prev.size else 0
        n_win = int(round(window / dt))
        settled = (end - n_win - max(seg.start, quiet_from)) * dt >= min_settle - window
        rec = {
            "t0": float(t[seg.start]),
            "size": float(d),
            "rise_time": float(info["RiseTime"]),
            "overshoot": float(info["Overshoot"]),
            "sse": np.nan,
            "sd": np.nan,
            "voltage_sd": np.nan,
            "settled": bool(settled),
        }
        if settled and n_win > 1:
            w = slice(end - n_win, end)
            rec["sse"] = float(abs(np.mean(y[w] - seg.after)) / abs(d) * 100.0)
            rec["sd"] = float(np.std(y[w]))
            if voltage is not None:
                rec["voltage_sd"] = float(np.std(np.asarray(voltage, float)[w]))
        out.append(rec)
    return out


def summarise_steps(records: list[dict]) -> dict:
    """Mean of each metric over steps (NaNs ignored), plus counts."""
    res = {}
    for k in STEP_METRICS:
        v = np.array([r[k] for r in records], float)
        v = v[np.isfinite(v)]
        res[k] = float(v.mean()) if v.size else float("nan")
    res["steps"] = len(records)
    res["settled_steps"] = int(sum(r["settled"] for r in records))
    return res
