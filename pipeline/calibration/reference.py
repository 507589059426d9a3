"""The healthy reference a calibration hands to the diagnosis: the ``diagnosis`` section of a rig file.

After the plant is fitted, the fault estimator runs with the calibrated parameters on
each log's held-out part -- healthy data the fit never saw -- and the largest estimate
there sets each motor's detection allowance (``aero2sim.estimation.reference``: an
adaptive threshold learned from the rig's own healthy data). The logs' sign
conventions and pitch offset go with it, so ``aero2 diagnose --params`` reads a new log
of the rig in the plant's frame.
"""

from __future__ import annotations

import numpy as np

from aero2sim.estimation import AugmentedKalmanFilter, HealthyReference
from aero2sim.estimation.reference import INFORMED_SD, allowance_from_spread

from .result import Calibration

__all__ = ["calibration_reference"]


def calibration_reference(cal: Calibration) -> HealthyReference | None:
    """The reference of a calibration (None without held-out data to measure it on)."""
    params = cal.result.params
    spread = [0.0, 0.0]
    seen = [False, False]
    for lg in cal.logs:
        seg = cal.test_segments.get(lg.name)
        if seg is None or seg.n < int(3.0 / seg.dt):
            continue
        q = seg.q.copy()
        q[:, 0] += cal.result.offset(lg.name)  # the plant's pitch
        y = np.concatenate([q, seg.w], 1)
        est = AugmentedKalmanFilter.for_model("hardware", params, dt=seg.dt)
        res = est.run(seg.V, y)
        judge = (np.arange(seg.n) * seg.dt >= 1.0) & (res.weight > 0)
        for m in range(2):
            ok = judge & (res.gamma_std[:, m] < INFORMED_SD) & (np.abs(seg.V[:, m]) > 0.5)
            if ok.any():
                spread[m] = max(spread[m], float(np.abs(res.gamma_raw[ok, m]).max()))
                seen[m] = True
    if not any(seen):
        return None
    lg = cal.logs[0]
    return HealthyReference(
        rotor_inertia=(1.0, 1.0),  # the calibration fitted Jr itself
        window=None,
        spread=tuple(s if k else None for s, k in zip(spread, seen)),
        allowance=allowance_from_spread([s if k else None for s, k in zip(spread, seen)]),
        informed=tuple(seen),
        source="rig file",
        signs=tuple(int(s) for s in lg.signs),
        pitch_offset=float(cal.result.offset(lg.name)),
    )
