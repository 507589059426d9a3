"""Model-based diagnosis of one :class:`~pipeline.run.Run`: the fault estimator and detector over a log.

Used by ``aero2 diagnose`` and by the feature extraction (:mod:`pipeline.features`).
A gain error of the model is indistinguishable from a fault, so the estimate is taken
against a **healthy reference** (:mod:`aero2sim.estimation.reference`): a calibrated rig
file (``--params``, its ``diagnosis`` section), or else a healthy window at the start of
the log, with the rotors' lag fitted and the rig's healthy variability measured there.
The verdict (``docs/estimator.md`` §8):

* ``fault`` -- a driven motor's estimate exceeded its allowance (the healthy variability
  of this rig, at least :data:`~aero2sim.estimation.reference.ALLOWANCE`) long enough;
* ``unreliable`` -- the model does not explain the log well enough to judge a fault of a
  useful size (healthy variability above
  :data:`~aero2sim.estimation.reference.UNRELIABLE_SPREAD`, or a calibrated model that
  pushes a rotor the wrong way): calibrate the rig first;
* ``healthy`` -- otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .errors import InputError
from .signals import COMMAND_SIGNALS, STATE_SIGNALS

if TYPE_CHECKING:  # the estimator is imported when a log is diagnosed, not when the CLI starts
    from aero2sim.estimation import Diagnosis, FaultDetector, HealthyReference

    from .run import Run

__all__ = ["diagnose_run", "RunDiagnosis", "undriven_motors", "VERDICTS"]

VERDICTS = ("healthy", "fault", "unreliable")
#: A motor whose logged voltage exceeds this [V] while its logged speed and current stay below
#: the next two limits was not driven by that voltage (the log's voltage row is wrong)
_UNDRIVEN_V, _UNDRIVEN_SPEED, _UNDRIVEN_CURRENT = 1.0, 1.0, 0.05
#: Effectiveness against the model below -0.2 (gamma > 1.2): the rotor pushes the other way
_WRONG_SIGN = 1.2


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
    verdict : {"healthy", "fault", "unreliable"}
    reason : str
        Why, in one sentence.
    reference : HealthyReference or None
        The healthy reference the estimate and the allowances came from (hardware model).
    """

    diagnosis: Diagnosis
    model: str
    baseline: tuple[float, float] | None = None
    undriven: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    gamma_model: list = field(default_factory=list)
    verdict: str = "healthy"
    reason: str = ""
    reference: HealthyReference | None = None

    @property
    def faulty(self) -> bool:
        """The verdict is ``fault``."""
        return self.verdict == "fault"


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
    run: Run,
    *,
    model: str = "hardware",
    params=None,
    baseline="auto",
    detector: FaultDetector | None = None,
    reference: HealthyReference | None = None,
) -> RunDiagnosis:
    """Estimator and detector over one :class:`Run`, against a healthy reference; a verdict.

    Parameters
    ----------
    run : Run
        Needs ``pitch, yaw, pitch_rate, yaw_rate, voltage0, voltage1``.
    model : {"paper", "table1", "hardware"}
        Plant model of the estimator (:meth:`AugmentedKalmanFilter.for_model`).
    params : HardwareParams, optional
        Rig constants (``hardware``), e.g. from ``aero2 calibrate``.
    baseline : "auto", "none" or (float, float)
        Healthy window [s from the first sample] the estimate is relative to. ``auto``: on the
        hardware model without ``params`` (an uncalibrated rig), the window of
        :func:`~aero2sim.estimation.fit_reference` (a third to a half of the log, until both
        rotors have worked); none otherwise. ``none``: against the model itself.
    detector : FaultDetector, optional
        Default: the CUSUM detector with each motor's allowance from the reference.
    reference : HealthyReference, optional
        A rig file's reference (``--params``: the ``diagnosis`` section ``aero2 calibrate``
        writes); default: fitted on this log's healthy window where there is one.

    Returns
    -------
    RunDiagnosis
        The diagnosis, the verdict and its reason, the window used, the undriven motors, the
        warnings and the estimate against the model (from the same pass of the estimator).
    """
    from aero2sim.estimation import AugmentedKalmanFilter, FaultDetector, HealthyReference, diagnose, fit_reference
    from aero2sim.estimation.reference import UNRELIABLE_SPREAD

    y, u, t, rate = _signals(run)
    dt = 1.0 / rate
    warnings: list[str] = []
    undriven = undriven_motors(run)
    for m in undriven:
        u[:, m] = 0.0
        warnings.append(
            f"voltage{m} reads {np.median(np.abs(run.data[f'voltage{m}'])):.3g} V but motor "
            f"{m} shows no speed and no current: it was not driven; its voltage is taken "
            f"as 0 and its gamma cannot be estimated"
        )
    if model == "hardware" and reference is not None and reference.source == "rig file":
        # a calibrated rig: its logs' conventions and pitch offset, as the calibration found them
        for j, s in enumerate(reference.signs):
            y[:, j] *= s
            y[:, 2 + j] *= s
        y[:, 0] += reference.pitch_offset
    elif model == "hardware" and params is None:  # an unknown rig: its sign conventions are read from the log
        from .calibration.prepare import detect_signs

        signs, notes = detect_signs(y[:, :2], u, dt)
        for j, s in enumerate(signs):
            if s < 0:
                y[:, j] *= -1.0
                y[:, 2 + j] *= -1.0
        warnings.extend(f"{n} (diagnosed in aero2's convention)" for n in notes)
    duration = t.size * dt
    if baseline not in ("auto", "none"):
        b = (float(baseline[0]), float(baseline[1]))
        if not b[1] > b[0] >= 0.0:
            raise InputError(f"the healthy window must be T0,T1 with 0 <= T0 < T1; got {b[0]:g},{b[1]:g}")
        if b[1] > duration:
            raise InputError(
                f"the healthy window {b[0]:g}-{b[1]:g} s ends after the log ({duration:.3g} s); give a window inside it"
            )
        if b[1] - b[0] < 2.0:
            raise InputError(f"the healthy window {b[0]:g}-{b[1]:g} s is shorter than 2 s; the model needs more")
        baseline = b
    hardware = model == "hardware"
    if reference is None and hardware and baseline != "none" and (params is None or baseline != "auto"):
        reference = fit_reference(u, y, dt, params, window=None if baseline == "auto" else baseline)
    elif reference is None:
        reference = HealthyReference() if hardware else None
    window = None if reference is None else reference.window
    if baseline == "none":
        window = None
    kw = {} if window is None else {"baseline": window}
    if hardware:
        kw["rotor_inertia"] = reference.rotor_inertia
        params = reference.rig(params)
    est = AugmentedKalmanFilter.for_model(model, params, dt=dt, **kw)
    if detector is None:
        detector = FaultDetector(dt=dt, **({} if reference is None else {"nu": reference.allowance}))
    # one pass gives the estimate and, beside it, the one against the model itself (no baseline window):
    # whether the model fits the log at all
    diag = diagnose(u, y, t, estimator=est, detector=detector, against_model=True)
    after = diag.settled
    gamma_model = [None if m in undriven else float(np.median(diag.gamma_model[0, after, m])) for m in range(2)]
    driven = [m for m in range(2) if m not in undriven and np.abs(u[:, m]).max() > 0.5]
    wrong = [m for m in driven if gamma_model[m] is not None and gamma_model[m] > _WRONG_SIGN]
    for m in wrong:
        warnings.append(
            f"against the model, motor {m} acts with the wrong sign (effectiveness {1 - gamma_model[m]:+.2f}): the "
            f"log's sign convention for {('pitch', 'yaw')[m]} or voltage{m} differs from aero2's "
            f"(docs/model.md: positive voltage{m} {('raises the nose', 'turns yaw positive')[m]}); "
            + ("the estimate is relative to this log's healthy window" if window is not None else "calibrate first")
        )
    if reference is not None:
        warnings.extend(reference.notes)
    verdict, reason = _verdict(diag, reference, driven, wrong if window is None else [], UNRELIABLE_SPREAD)
    return RunDiagnosis(diag, model, window, undriven, warnings, gamma_model, verdict, reason, reference)


def _signals(run: Run):
    """``(y (T, 4), u (T, 2) copy, t (T,), rate)`` of a run, checked."""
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
    return arr[:, :4].copy(), arr[:, 4:].copy(), t, rate


def _verdict(diag, reference, driven: list, wrong: list, unreliable_spread: float) -> tuple[str, str]:
    """``(verdict, reason)`` from the decision, the reference and the motors that were driven."""
    if wrong:
        names = ", ".join(f"motor{m}" for m in wrong)
        return "unreliable", (
            f"the model pushes {names} the wrong way on this log: its sign conventions or rig differ "
            f"from the model's; calibrate first (aero2 calibrate) or check the mapping"
        )
    if reference is not None:
        loose = [m for m in driven if reference.spread[m] is not None and reference.spread[m] > unreliable_spread]
        if loose:
            spread = ", ".join(f"motor{m} +-{reference.spread[m]:.2f}" for m in loose)
            where = (
                f"calibrated on half of the healthy window, its estimate wanders {spread} on the other half"
                if reference.source == "log"
                else f"on the calibration's own held-out healthy data its estimate wandered {spread}"
            )
            advice = (
                "calibrate first (aero2 calibrate) on a healthy log of this rig"
                if reference.source == "log"
                else "recalibrate on longer or more varied healthy logs of this rig"
            )
            return "unreliable", (
                f"the model does not explain this rig well enough to judge: {where} (above "
                f"{unreliable_spread:g}); {advice}"
            )
    det = diag.detection
    hit = [m for m in driven if det.detected[0, m]]
    if hit:
        when = ", ".join(f"motor{m} at {det.detection_time[0, m]:.2f} s" for m in hit)
        return "fault", f"loss of effectiveness beyond this rig's healthy variability: {when}"
    allow = "" if reference is None else " (allowance " + ", ".join(f"{a:.2f}" for a in reference.allowance) + ")"
    return "healthy", f"no driven motor's estimate left its healthy range{allow}"
