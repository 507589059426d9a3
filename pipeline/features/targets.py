"""The targets of a feature row: a run's fault labels as ``label_*`` columns, for the whole log or a stretch.

What a classifier learns to say (``docs/classifier.md``): the location (``none``, ``motor0``,
``motor1``, ``both``), the kind (``none``, ``propeller``, ``actuator``, ``sensor``), per motor the
broken-blade count, the effective loss of effectiveness ``gamma`` and, for a single broken
blade, its index counted from the rotor encoder's zero.

A stretch of a log (a window) carries the faults active in it: blade breaks are there from the
first sample; a loss of effectiveness only once its onset has passed (its gamma is the run's,
the blades' share of the loss stays before it); a sensor fault likewise.
"""

from __future__ import annotations

import numpy as np

from aero2sim.faults import broken_blade_indices
from aero2sim.labels import LOCATIONS

from ..run import Run

__all__ = ["LABEL_COLUMNS", "KINDS", "fault_kind", "blade_index", "label_columns"]

#: Label columns of a feature table.
LABEL_COLUMNS = (
    "label_location",
    "label_kind",
    "label_blades0",
    "label_blades1",
    "label_gamma0",
    "label_gamma1",
    "label_blade_index0",
    "label_blade_index1",
    "label_sensor",
)
#: Fault kinds, in priority order where a run has more than one (a broken blade is also a loss of thrust).
KINDS = ("none", "propeller", "actuator", "sensor")


def blade_index(run: Run, m: int) -> int:
    """Index of motor ``m``'s single broken blade counted from its encoder's zero; -1 if not exactly one or unknown.

    A simulated run breaks blade 0 of the simulator's count (both patterns start there), seen in
    the log as blade ``blade_zero`` (``meta.extra["blade_zero"]``,
    :func:`pipeline.simulation.turn_blades`); a log without that record that was simulated
    (``blade_effects`` in its metadata) has it at 0; another log's index is unknown unless its
    metadata says (``blade_index`` in ``meta.extra``, one per motor).
    """
    lab = run.labels
    if lab.blades[m] != 1:
        return -1
    extra = run.meta.extra or {}
    if "blade_index" in extra:
        return int(extra["blade_index"][m])
    pattern = lab.pattern if lab.pattern in ("spread", "adjacent") else "spread"
    b = int(broken_blade_indices(1, pattern)[0])
    if "blade_zero" in extra:
        return (b + int(extra["blade_zero"][m])) % 8
    return b if extra.get("blade_effects") else -1


def fault_kind(blades, gamma_loe, sensor: bool) -> str:
    """The kind of a fault from its parts: broken blades, a loss of effectiveness, a sensor fault."""
    if any(b > 0 for b in blades):
        return "propeller"
    if any(g > 0 for g in gamma_loe):
        return "actuator"
    return "sensor" if sensor else "none"


def _blade_gamma(run: Run) -> tuple[float, float]:
    """The share of the effective gamma that the broken blades make (the rest is a loss of effectiveness)."""
    lab = run.labels
    fx = (run.meta.extra or {}).get("blade_effects")
    if fx:
        return tuple(float(fx[m].get("gamma", 0.0)) for m in range(2))
    if lab.onset is None:  # no LOE: the whole effective gamma is the blades'
        return tuple(float(g) if b > 0 else 0.0 for g, b in zip(lab.gamma, lab.blades))
    return 0.0, 0.0


def _sensor_onset(sf: dict | None) -> float | None:
    if not sf:
        return None
    faults = sf.get("faults", [sf])
    return min(float(f.get("onset", 0.0)) for f in faults)


def label_columns(run: Run, t_stop: float = np.inf) -> dict:
    """``label_*`` values (:data:`LABEL_COLUMNS`) of ``run``, or of its stretch ending at ``t_stop``
    [s from the log's start] (faults whose onset comes later are not in it); missing (None, NaN) if the
    run is unlabelled -- a log without labels is not a healthy one."""
    lab = run.labels
    if lab is None:
        return {c: (None if c == "label_location" else float("nan")) for c in LABEL_COLUMNS}
    onset = lab.onset if lab.onset is not None else 0.0
    g_blade = _blade_gamma(run)
    loe_on = t_stop > onset
    g_loe = [0.0, 0.0]
    gamma = list(lab.gamma)
    for m in range(2):
        # gamma = 1 - (1 - g_loe)(1 - g_blade)
        g_loe[m] = 1.0 - (1.0 - lab.gamma[m]) / max(1.0 - g_blade[m], 1e-9)
        if not loe_on:
            gamma[m], g_loe[m] = g_blade[m], 0.0
    g_loe = [max(0.0, g) if g > 1e-9 else 0.0 for g in g_loe]
    s_on = _sensor_onset(lab.sensor_fault)
    sensor = s_on is not None and t_stop > s_on
    faulty = [lab.blades[m] > 0 or gamma[m] > 0 for m in range(2)]
    return {
        "label_location": LOCATIONS[int(faulty[0]) + 2 * int(faulty[1])],
        "label_kind": fault_kind(lab.blades, g_loe, sensor),
        "label_blades0": int(lab.blades[0]),
        "label_blades1": int(lab.blades[1]),
        "label_gamma0": float(gamma[0]),
        "label_gamma1": float(gamma[1]),
        "label_blade_index0": blade_index(run, 0),
        "label_blade_index1": blade_index(run, 1),
        "label_sensor": _sensor_name(lab.sensor_fault) if sensor else "",
    }


def _sensor_name(sf: dict) -> str:
    return ",".join(str(f.get("signal", "")) for f in sf.get("faults", [sf]))
