"""The healthy reference of a diagnosis: what healthy data say about a rig, before any fault is judged.

A fault estimate is only as good as the model it is taken against. On a real rig the
nominal model is off -- rotors three to four times slower than the default, friction
that holds an axis against several volts of thrust, a propeller weaker in reverse --
and a model error of the kind looks like lost effectiveness. :func:`fit_reference`
learns from a healthy stretch of data (a window at the start of the log, or a
calibration log) what the decision needs (``docs/estimator.md`` §7):

* **the rotors' lag** (:func:`fit_rotor_inertia`): each motor's ``Jr`` scale on a grid,
  by the innovation cost of the plain filter over the window (the one nonlinear
  parameter the linear calibration of the slow stage cannot absorb);
* **each propeller's reverse thrust** (:func:`select_reverse_thrust`): where a motor's
  healthy estimate wanders more than :data:`REVERSE_TRIGGER` under a symmetric propeller,
  the reverse/forward thrust ratio on :data:`REVERSE_GRID` that makes it wander least
  (model selection by the same cross-validation; a fault scales both directions, so it
  cannot hide in this ratio);
* **the healthy window** (:func:`auto_window`): from a third of the log, extended (up to
  half of it) until both rotors have worked on a moving axis for long enough;
* **the rig's healthy variability** (:func:`cross_validated_spread`): the model calibrated
  on the first half of the window, its effectiveness estimated on the second half: how
  far a healthy rig's estimate wanders under this model. It sets the detection allowance
  (an adaptive threshold, as in robust residual evaluation) and, when it is too large to
  judge a fault of useful size, makes the verdict "unreliable".

Array convention: (T, 2) voltages [V], (T, 4) measured states [rad, rad/s], one log.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np

from ..params import HardwareParams
from ._offline import axis_weights
from .kalman import AugmentedKalmanFilter

__all__ = [
    "ROTOR_GRID",
    "ALLOWANCE",
    "UNRELIABLE_SPREAD",
    "HealthyReference",
    "fit_rotor_inertia",
    "select_reverse_thrust",
    "auto_window",
    "cross_validated_spread",
    "allowance_from_spread",
    "fit_reference",
]

#: Scales of each motor's ``Jr`` tried (1 = the plant default; real rigs measured 3-4).
ROTOR_GRID = (1.0, 2.0, 3.0, 4.0, 6.0)
#: Reverse/forward thrust ratios tried per propeller (1 = symmetric; the real PD rig's motor 1
#: calibrates to 0.52, ``docs/model.md`` section 2.1).
REVERSE_GRID = (1.0, 0.75, 0.5)
#: Healthy spread under a symmetric propeller above which the reverse thrust is selected [-].
REVERSE_TRIGGER = 0.25
#: Detection allowance without knowledge of the rig [-]: healthy simulated rigs within +-10 % stay below
#: 0.1; the allowance leaves room for the mismatch of a real rig (FaultDetector's CUSUM level).
ALLOWANCE = 0.25
#: Margin added to the cross-validated spread for the allowance [-].
SPREAD_MARGIN = 0.1
#: Factor on the cross-validated spread for the allowance [-]: the spread is the largest excursion over
#: half a window (10-15 s), the allowance must hold over the rest of the log (2-4x longer), and the
#: largest excursion grows with the time watched (200 simulated sticky rigs: 1.0 left 2 false alarms).
SPREAD_FACTOR = 1.5
#: Allowance of a driven motor that hardly worked on a moving axis in the healthy window [-]: its
#: calibration is the prior, so its estimate carries the nominal model's mismatch (up to ~0.4 on
#: healthy +-10 % rigs, ``docs/estimator.md`` §5).
UNINFORMED_ALLOWANCE = 0.5
#: A motor whose healthy estimate wanders more than this cannot be judged: verdict "unreliable".
UNRELIABLE_SPREAD = 0.5
#: An estimate whose own SD is below this is informed (the cross-validation judges only those) [-].
INFORMED_SD = 0.05
#: Informative time a calibration half needs for its fold to count [s].
MIN_CALIBRATION = 2.0
#: Time a rotor must have worked on its moving axis inside the healthy window [s].
MIN_MOVING = 4.0
#: Threads the reference's independent filter passes run on (the grid's scales of one coordinate, the two
#: folds, the reverse-thrust trials); 1: one after the other. Environment ``AERO2_THREADS`` (a whole number;
#: anything else: the default, up to 2).
THREADS = (
    max(1, int(os.environ["AERO2_THREADS"]))
    if os.environ.get("AERO2_THREADS", "").strip().isdigit()
    else min(2, os.cpu_count() or 1)
)


@dataclass
class HealthyReference:
    """What a healthy stretch of data says about the rig (:func:`fit_reference`).

    Attributes
    ----------
    rotor_inertia : (float, float)
        Scale of each motor's ``Jr`` in the estimator's actuator model.
    window : (float, float) or None
        Healthy window the estimate is relative to [s from the first sample]; None: the
        model itself (a calibrated rig file).
    spread : (float or None, float or None)
        Cross-validated healthy variability of each motor's effectiveness estimate [-]
        (None: not measured).
    allowance : (float, float)
        Detection allowance per motor [-] (the level a healthy rig's estimate may reach).
    informed : (bool, bool)
        Each motor worked on a moving axis inside the window long enough to be judged.
    source : str
        ``"log"`` (this log's own window), ``"rig file"`` or ``"default"``.
    reverse_thrust : (float, float)
        Scale of each propeller's reverse/forward thrust ratio in the estimator's model.
    signs : (int, int)
        Signs that turn a log's pitch and yaw into the plant's (a rig file's logs).
    pitch_offset : float
        Plant pitch minus logged pitch [rad] (the rig's centre-of-mass angle).
    notes : list of str
        What the user should know about the reference.
    """

    rotor_inertia: tuple = (1.0, 1.0)
    window: tuple | None = None
    spread: tuple = (None, None)
    allowance: tuple = (ALLOWANCE, ALLOWANCE)
    informed: tuple = (True, True)
    source: str = "default"
    notes: list = field(default_factory=list)
    signs: tuple = (1, 1)
    pitch_offset: float = 0.0
    reverse_thrust: tuple = (1.0, 1.0)

    def rig(self, params: HardwareParams | None) -> HardwareParams | None:
        """``params`` (None: the defaults) with the reference's reverse-thrust scales applied; unchanged
        (None stays None) where they are 1."""
        if tuple(self.reverse_thrust) == (1.0, 1.0):
            return params
        return scaled_reverse(params, self.reverse_thrust)

    def to_dict(self) -> dict:
        """JSON-ready form (the ``reference`` of ``aero2 diagnose --json`` and of a rig file)."""
        return {
            "rotor_inertia": [float(s) for s in self.rotor_inertia],
            "window": None if self.window is None else [float(w) for w in self.window],
            "spread": [None if s is None else float(s) for s in self.spread],
            "allowance": [float(a) for a in self.allowance],
            "informed": [bool(i) for i in self.informed],
            "source": self.source,
            "signs": [int(s) for s in self.signs],
            "pitch_offset": float(self.pitch_offset),
            "reverse_thrust": [float(r) for r in self.reverse_thrust],
        }

    @classmethod
    def from_dict(cls, d: dict) -> HealthyReference:
        """Inverse of :meth:`to_dict` (a rig file's ``diagnosis`` section)."""
        return cls(
            rotor_inertia=tuple(float(s) for s in d.get("rotor_inertia", (1.0, 1.0))),
            window=None if d.get("window") is None else tuple(float(w) for w in d["window"]),
            spread=tuple(None if s is None else float(s) for s in d.get("spread", (None, None))),
            allowance=tuple(min(1.0, max(0.0, float(a))) for a in d.get("allowance", (ALLOWANCE, ALLOWANCE))),
            informed=tuple(bool(i) for i in d.get("informed", (True, True))),
            source=str(d.get("source", "rig file")),
            signs=tuple(int(s) for s in d.get("signs", (1, 1))),
            pitch_offset=float(d.get("pitch_offset", 0.0)),
            reverse_thrust=tuple(float(r) for r in d.get("reverse_thrust", (1.0, 1.0))),
        )


def scaled_reverse(params: HardwareParams | None, scale) -> HardwareParams:
    """``params`` (None: the defaults) with each propeller's reverse/forward thrust ratio times ``scale``."""
    p = params or HardwareParams()
    return dataclasses.replace(
        p, reverse_thrust0=p.reverse_thrust0 * float(scale[0]), reverse_thrust1=p.reverse_thrust1 * float(scale[1])
    )


def _map(fn, items) -> list:
    """``[fn(x) for x in items]``, on :data:`THREADS` threads when there are several items (the filter's
    passes spend their time in numpy and in compiled loops that release the GIL). Each call computes the
    same numbers as alone, so the results do not depend on the threads."""
    items = list(items)
    if THREADS <= 1 or len(items) <= 1:
        return [fn(x) for x in items]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=min(THREADS, len(items))) as pool:
        return list(pool.map(fn, items))


def _plain(params, dt, rotor_inertia, **kw) -> AugmentedKalmanFilter:
    return AugmentedKalmanFilter.for_model("hardware", params, dt=dt, rotor_inertia=rotor_inertia, **kw)


def _cost(res) -> np.ndarray:
    """Mean squared angle innovation per axis (2,) over the samples that inform the fault update."""
    w = res.axis_weight * res.weight[:, None]
    inn = res.innovation[:, :2] * w
    return (inn**2).sum(0) / np.maximum(w.sum(0), 1.0)


def fit_rotor_inertia(u, y, params: HardwareParams | None, dt: float, grid=ROTOR_GRID) -> tuple[float, float]:
    """Each motor's ``Jr`` scale on ``grid`` that best explains ``(u, y)`` (a healthy stretch).

    Coordinate search on the plain filter's innovation cost (both axes: a rotor's lag shows on
    its own axis through its thrust and on the other through its reaction torque): motor 0 with
    motor 1 at 1, then motor 1, then motor 0 again.
    """
    best = [1.0, 1.0]
    seen: dict[tuple, float] = {}  # each pair of scales costed once (the passes share their crossing points)
    for m in (0, 1, 0):
        keys = []
        for s in grid:
            scale = list(best)
            scale[m] = s
            keys.append(tuple(scale))
        new = [k for k in dict.fromkeys(keys) if k not in seen]  # one coordinate's passes are independent
        seen.update(zip(new, _map(lambda key: float(_cost(_plain(params, dt, key).run(u, y)).sum()), new)))
        best[m] = float(grid[int(np.argmin([seen[k] for k in keys]))])
    return tuple(best)


def auto_window(u, y, params, dt: float, rotor_inertia, min_moving: float = MIN_MOVING) -> tuple:
    """``((0, t1), informed)``: the healthy window of a log and whether each motor was seen in it.

    ``t1`` is the first time from a third of the log on at which each driven motor has worked
    ``min_moving`` seconds on a moving (not stuck) axis -- motor 0 on pitch, motor 1 on yaw --
    at most half the log.
    """
    T = u.shape[0]
    # the plain filter's stick gate (EstimatorResult.axis_weight), without the filter's pass
    aw = axis_weights(_plain(params, dt, rotor_inertia), u[None], y[None])[0]
    driven = np.abs(u) > 0.5
    moving = (aw > 0) & driven  # motor m on axis m
    seen = np.cumsum(moving, axis=0) * dt  # (T, 2) seconds
    lo, hi = T // 3, T // 2
    need = np.array([driven[:, m].any() for m in range(2)])
    ok = np.all((seen >= min_moving) | ~need[None, :], axis=1)
    k = lo + int(np.argmax(ok[lo:hi])) if ok[lo:hi].any() else hi
    informed = tuple(bool(seen[k - 1, m] >= min_moving or not need[m]) for m in range(2))
    return (0.0, float(k * dt)), informed


def _relative(res, judge) -> np.ndarray:
    """Unclipped estimate (n, 2) relative to the window's effectiveness ``c`` (of either sign) at ``judge``."""
    c = res.baseline
    c = np.where(np.abs(c) < 0.05, np.where(c < 0, -0.05, 0.05), c)
    return 1.0 - (1.0 - res.gamma_raw[judge]) / c


def cross_validated_spread(u, y, params, dt: float, window, rotor_inertia) -> tuple:
    """How far the healthy estimate wanders under this model: calibrated on one half of ``window``,
    the effectiveness estimated on the other half (after the filter's one-second warm-up), both ways
    round; per motor the smaller of the two folds' largest ``|gamma|`` (both signs: an estimate that
    wanders up is as likely to wander down; the smaller fold: each calibrates on half the data the
    diagnosis will have, so both overstate it). Only informed samples count (the estimate's own SD
    below :data:`INFORMED_SD`); None for a motor never informed in either fold."""
    t0, t1 = window
    k0, k1 = int(round(t0 / dt)), int(round(t1 / dt))
    km = (k0 + k1) // 2

    def fold(parts) -> list:
        fit_part, judge_part = parts
        # run each fold in time order from its calibration half: the second fold on the window reversed
        # in order of halves (judge part after the calibration part), so the filter calibrates first
        idx = np.r_[np.arange(*fit_part), np.arange(*judge_part)]
        n_fit = fit_part[1] - fit_part[0]
        est = _plain(params, dt, rotor_inertia, baseline=(0.0, n_fit * dt))
        res = est.run(u[idx], y[idx])
        t = np.arange(idx.size) * dt
        if res.weight[:n_fit].sum() * dt < MIN_CALIBRATION:  # the half calibrated nothing: no fold
            return [np.nan, np.nan]
        judge = (t >= n_fit * dt + 1.0) & (res.weight > 0)
        rel = np.abs(_relative(res, judge)) if judge.any() else np.zeros((0, 2))
        # only where the estimate is informed (its own SD below INFORMED_SD; elsewhere it is the prior) and
        # the calibration half saw the motor act (effectiveness |c| >= 0.2; else it calibrated nothing)
        ok = (res.gamma_std[judge] < INFORMED_SD) & (np.abs(res.baseline) >= 0.2)
        return [float(rel[ok[:, m], m].max()) if ok[:, m].any() else np.nan for m in range(2)]

    folds = np.array(_map(fold, [((k0, km), (km, k1)), ((km, k1), (k0, km))]))  # the two folds are independent
    return tuple(None if np.all(np.isnan(folds[:, m])) else float(np.nanmin(folds[:, m])) for m in range(2))


def select_reverse_thrust(u, y, params, dt: float, window, rotor_inertia, spread, grid=REVERSE_GRID):
    """``(scales, spread)``: per motor whose ``spread`` (under ``params``' propellers) exceeds
    :data:`REVERSE_TRIGGER`, the reverse-thrust scale on ``grid`` with the smallest cross-validated
    spread (:func:`cross_validated_spread`), motor 0 then motor 1; the others keep 1."""
    scales, best = [1.0, 1.0], list(spread)
    for m in range(2):
        if best[m] is None or best[m] <= REVERSE_TRIGGER:
            continue
        # a motor's trials differ in its own scale only (the other motor's is fixed meanwhile): independent
        trials = []
        for r in grid:
            if r == 1.0:
                continue
            trial = list(scales)
            trial[m] = r
            trials.append(trial)
        spreads = _map(
            lambda trial: cross_validated_spread(u, y, scaled_reverse(params, trial), dt, window, rotor_inertia),
            trials,
        )
        for trial, sp in zip(trials, spreads):  # the choice in the order of the grid, as one by one
            if sp[m] is not None and sp[m] < best[m]:
                scales, best = trial, list(sp)
    return tuple(scales), tuple(best)


def allowance_from_spread(spread) -> tuple[float, float]:
    """Per motor the detection allowance [-] for a measured healthy spread (None: not measured):
    ``min(1, max(ALLOWANCE, SPREAD_FACTOR * spread + SPREAD_MARGIN))``, :data:`ALLOWANCE` unmeasured."""
    return tuple(
        ALLOWANCE if s is None else min(1.0, max(ALLOWANCE, SPREAD_FACTOR * s + SPREAD_MARGIN)) for s in spread
    )


def fit_reference(
    u, y, dt: float, params: HardwareParams | None = None, window=None, grid=ROTOR_GRID, reverse_grid=REVERSE_GRID
) -> HealthyReference:
    """The healthy reference of one log (u (T, 2) [V], y (T, 4)) on the hardware model.

    ``window``: the healthy stretch [s] (default :func:`auto_window`). Returns the rotor scales,
    the window, the cross-validated spread and the allowance per motor: :data:`ALLOWANCE` for a
    window the user gives (vouched healthy and representative), else :data:`SPREAD_FACTOR` times
    the spread plus :data:`SPREAD_MARGIN` (at least :data:`ALLOWANCE`) -- a window taken on trust
    gets the threshold its own healthy variability asks for; a motor not informed in the window
    at least :data:`UNINFORMED_ALLOWANCE`. ``reverse_grid``: the reverse-thrust scales
    :func:`select_reverse_thrust` tries (``(1.0,)``: symmetric propellers only).
    """
    u, y = np.asarray(u, float), np.asarray(y, float)
    notes = []
    T = u.shape[0]
    probe = slice(0, max(2, T // 2)) if window is None else slice(0, max(2, int(round(window[1] / dt))))
    rotor = fit_rotor_inertia(u[probe], y[probe], params, dt, grid)
    given = window is not None
    if window is None:
        window, informed = auto_window(u, y, params, dt, rotor)
    else:
        informed = (True, True)
    spread = cross_validated_spread(u, y, params, dt, window, rotor)
    reverse, spread = select_reverse_thrust(u, y, params, dt, window, rotor, spread, reverse_grid)
    for m in range(2):
        if reverse[m] != 1.0:
            notes.append(
                f"motor{m}'s propeller is modelled with {reverse[m]:g}x the reverse thrust: the healthy window "
                f"says so (calibrate the rig to fit it: aero2 calibrate)"
            )
    if given:  # the user vouches for the window: the allowance of a healthy rig, the spread for the verdict
        allowance = (ALLOWANCE, ALLOWANCE)
    else:  # a window taken on trust: the allowance follows the healthy variability it shows
        allowance = allowance_from_spread(spread)
    allowance = tuple(a if informed[m] else max(a, UNINFORMED_ALLOWANCE) for m, a in enumerate(allowance))
    for m in range(2):
        if not informed[m]:
            notes.append(
                f"motor{m} hardly worked on a moving axis in the healthy window: its estimate is weak and only "
                f"a loss above {allowance[m]:.2f} is declared"
            )
    return HealthyReference(rotor, window, spread, allowance, informed, "log", notes, reverse_thrust=reverse)
