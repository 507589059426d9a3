"""Model-based diagnosis of one :class:`~pipeline.run.Run`: the fault estimator and detector over a log.

Used by ``aero2 diagnose`` and by the feature extraction (:mod:`pipeline.features`).
Model uncertainty: a gain error of the model is indistinguishable from a fault, so on
the hardware model without a calibrated rig the estimate can be taken relative to a
healthy stretch at the start of the log (``baseline``); see ``docs/estimator.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .errors import InputError
from .signals import COMMAND_SIGNALS, STATE_SIGNALS

if TYPE_CHECKING:  # the estimator is imported when a log is diagnosed, not when the CLI starts
    from aero2sim.estimation import Diagnosis, FaultDetector

    from .run import Run

__all__ = ["diagnose_run", "RunDiagnosis", "undriven_motors", "DEFAULT_BASELINE"]

#: Default healthy window [s]: the first 10 s of the log, at most a third of it
DEFAULT_BASELINE = 10.0
#: A motor whose logged voltage exceeds this [V] while its logged speed and current stay below
#: the next two limits was not driven by that voltage (the log's voltage row is wrong)
_UNDRIVEN_V, _UNDRIVEN_SPEED, _UNDRIVEN_CURRENT = 1.0, 1.0, 0.05


@dataclass
class RunDiagnosis:
    """What :func:`diagnose_run` found in one log.

    Attributes
    ----------
    diagnosis : Diagnosis
        Estimates and decisions (a runs axis of length 1).
    model : str
        Plant model of the estimator.
    baseline : (float, float) or None
        Healthy window the estimate is relative to [s from the first sample]; None: the model.
    undriven : list of int
        Motors whose logged voltage did not reach them (:func:`undriven_motors`); their
        voltage was taken as 0 and their estimate means nothing.
    warnings : list of str
        What the user should know about the result.
    gamma_model : list of (float or None)
        Per motor, the median after the warm-up of the unclipped estimate against the model
        itself (no baseline window): whether the model fits the log at all (None: undriven).
    """

    diagnosis: Diagnosis
    model: str
    baseline: tuple[float, float] | None = None
    undriven: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    gamma_model: list = field(default_factory=list)


def undriven_motors(run: Run) -> list[int]:
    """Motors whose logged voltage is not what reached them: voltage on, no speed and no current."""
    out = []
    for m in range(2):
        if not run.has(f"voltage{m}", f"speed{m}", f"current{m}"):
            continue
        v, w, i = (np.abs(run.data[f"{k}{m}"].to_numpy(dtype=float)) for k in ("voltage", "speed", "current"))
        if np.nanmedian(v) > _UNDRIVEN_V and np.nanmax(w) < _UNDRIVEN_SPEED and np.nanmax(i) < _UNDRIVEN_CURRENT:
            out.append(m)
    return out


def diagnose_run(
    run: Run, *, model: str = "hardware", params=None, baseline="auto", detector: FaultDetector | None = None
) -> RunDiagnosis:
    """Estimator and detector over one :class:`Run`.

    Parameters
    ----------
    run : Run
        Needs ``pitch, yaw, pitch_rate, yaw_rate, voltage0, voltage1``.
    model : {"paper", "table1", "hardware"}
        Plant model of the estimator (:meth:`AugmentedKalmanFilter.for_model`).
    params : HardwareParams, optional
        Rig constants (``hardware``).
    baseline : "auto", "none" or (float, float)
        Healthy window [s from the first sample]; ``auto``: the first
        :data:`DEFAULT_BASELINE` s (at most a third of the log) for the
        ``hardware`` model without ``params`` (an uncalibrated rig), none otherwise.
    detector : FaultDetector, optional

    Returns
    -------
    RunDiagnosis
        The diagnosis, the window used, the undriven motors, the warnings and the
        estimate against the model (one pass of the estimator gives both).
    """
    from aero2sim.estimation import AugmentedKalmanFilter, FaultDetector, diagnose

    run.require(STATE_SIGNALS + COMMAND_SIGNALS, "diagnosing a log")
    t = run.t
    if t.size < 2:
        raise InputError(f"the log has {t.size} sample(s); diagnosing needs at least 2")
    arr = run.array(STATE_SIGNALS + COMMAND_SIGNALS)
    bad = ~np.isfinite(arr)
    if bad.any():
        cols = [c for c, b in zip(STATE_SIGNALS + COMMAND_SIGNALS, bad.any(0)) if b]
        raise InputError(
            f"signal(s) {', '.join(cols)} hold NaN or infinite values "
            f"({int(bad.sum())} in all); diagnose needs complete state and command signals"
        )
    rate = float(run.meta.sample_rate)
    if not np.isfinite(rate) or rate <= 0:
        raise InputError(f"the log's sample rate is not usable: {run.meta.sample_rate!r}")
    y, u = arr[:, :4], arr[:, 4:].copy()
    warnings: list[str] = []
    undriven = undriven_motors(run)
    for m in undriven:
        u[:, m] = 0.0
        warnings.append(
            f"voltage{m} reads {np.median(np.abs(run.data[f'voltage{m}'])):.3g} V but motor "
            f"{m} shows no speed and no current: it was not driven; its voltage is taken "
            f"as 0 and its gamma cannot be estimated"
        )
    if baseline == "auto":  # an uncalibrated rig needs a healthy reference; the linear models are exact
        baseline = (
            None if (params is not None or model != "hardware") else (0.0, min(DEFAULT_BASELINE, t.size / rate / 3.0))
        )
    elif baseline == "none":
        baseline = None
    if baseline is not None and baseline[1] <= baseline[0]:
        baseline = None
    window = None if baseline is None else (float(baseline[0]), float(baseline[1]))
    est = AugmentedKalmanFilter.for_model(
        model, params, dt=1.0 / rate, **({} if baseline is None else {"baseline": baseline})
    )
    det = detector or FaultDetector(dt=1.0 / rate)
    # one pass gives the estimate and, beside it, the one against the model itself (no baseline window):
    # whether the model fits the log at all
    diag = diagnose(u, y, t, estimator=est, detector=det, against_model=True)
    after = t - t[0] >= diag.warmup
    gamma_model = [None if m in undriven else float(np.median(diag.gamma_model[0, after, m])) for m in range(2)]
    for m, g in enumerate(gamma_model):
        if g is not None and g > 1.2:  # effectiveness below -0.2: the rotor pushes the other way
            warnings.append(
                f"against the model, motor {m} acts with the wrong sign (effectiveness {1 - g:+.2f}): the log's "
                f"sign convention for {('pitch', 'yaw')[m]} or voltage{m} differs from aero2's "
                f"(docs/model.md: positive voltage{m} {('raises the nose', 'turns yaw positive')[m]}); "
                f"the relative estimate is only as good as the baseline window"
            )
    return RunDiagnosis(diag, model, window, undriven, warnings, gamma_model)
