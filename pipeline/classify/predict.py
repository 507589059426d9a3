"""Diagnose logs with a trained model: :func:`predict_runs` / :func:`predict_logs` -> :class:`LogPrediction`.

Each log is read (:func:`pipeline.logs.read_run`), judged by the model of the richest signal set
it carries (:func:`~pipeline.classify.schema.signal_set_of`; ``missing_signals`` lists what the
full set would have had), once as a whole and once per window of the model's training window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aero2sim.design import DRIVEN_VOLTS

from ..errors import InputError
from ..features.table import feature_table, log_names
from ..run import Run
from .dataset import DEFAULT_WINDOW
from .model import DiagnosisModel, Verdict
from .schema import COLUMNS, missing_signals, signal_set_of

__all__ = ["LogPrediction", "predict_runs", "predict_logs", "verdict_word", "not_driven", "IDLE_SHARE"]


def verdict_word(v: Verdict) -> str:
    """``healthy``, ``fault`` or ``unreliable`` (the log is unlike anything the model was trained on)."""
    if v.location == "unknown":
        return "unreliable"
    return "healthy" if v.location == "none" and v.kind == "none" else "fault"


@dataclass
class LogPrediction:
    """What the model says about one log.

    Attributes
    ----------
    name : str
        The log (file name or run name).
    verdict : Verdict
        The whole log's answer.
    windows : list of (float, float, Verdict)
        ``(t_start, t_stop, verdict)`` per window [s from the log's start].
    missing_signals : list of str
        Signals of the full set the log lacks.
    model : dict
        Which model judged it and what it was trained on.
    warnings : list of str
        What reading the log and estimating found worth saying.
    diagnosis : dict
        The model-based diagnosis' ``verdict`` and ``reason`` (``aero2 diagnose``) on the same log.
    not_driven : list of int
        Motors the log never drove (:func:`not_driven`): a loss of their effectiveness cannot show in it.
    """

    name: str
    verdict: Verdict
    windows: list
    missing_signals: list
    model: dict
    warnings: list = field(default_factory=list)
    diagnosis: dict = field(default_factory=dict)
    not_driven: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The ``aero2 predict --json`` object of this log."""
        v = self.verdict.to_dict()
        return {
            "log": self.name,
            "verdict": verdict_word(self.verdict),
            "location": v["location"],
            "kind": v["kind"],
            "severity": v["severity"],
            "probabilities": v["probabilities"],
            "signal_set": v["signal_set"],
            "novelty": v["novelty"] or None,
            "guess": v["guess"],
            "missing_signals": list(self.missing_signals),
            "windows": [
                {
                    "t_start": a,
                    "t_stop": b,
                    "location": w.location,
                    "kind": w.kind,
                    "severity": w.to_dict()["severity"],
                    "p_fault": 1.0 - w.probabilities["location"]["none"],
                }
                for a, b, w in self.windows
            ],
            "model": self.model,
            "diagnosis": dict(self.diagnosis),
            "not_driven": [f"motor{m}" for m in self.not_driven],
            "warnings": list(self.warnings),
        }

    def summary(self) -> str:
        """One short paragraph a student understands."""
        v = self.verdict
        p = v.probabilities["location"]
        sig = {
            "full": "all signals (rotor encoders and IMU included)",
            "motor": "state, command, motor speeds and currents (no rotor angles or IMU)",
            "state": "state and command only (no motor or IMU signals)",
        }
        seen = f"Judged from {sig.get(v.signal_set, v.signal_set)}."
        if v.location == "unknown" and v.novelty.startswith("uncertain"):
            where = v.guess["location"] if v.guess else "a motor"
            return (
                f"{self.name}: possible fault ({where}), not named -- the model finds a fault likely, but healthy "
                f"training logs reached such odds too ({v.novelty.split(': ', 1)[-1]}). Check the rig, or log it "
                f"longer with steps of both axes. {seen}"
            )
        if v.location == "unknown" and v.novelty == NOMINAL_ONLY:
            where = v.guess["location"] if v.guess else "a motor"
            return (
                f"{self.name}: not named -- against the nominal Aero 2 model the model would say {where}, but the "
                f"estimator, against this log's own healthy stretch, finds the rotors healthy; with state and command "
                f"alone a rig that differs from the nominal looks the same. Calibrate the rig (aero2 calibrate) and "
                f"predict with --params. {seen}"
            )
        if v.location == "unknown":
            guess = f" (the closest answer would be: {v.guess['location']})" if v.guess else ""
            return (
                f"{self.name}: unreliable -- this log is unlike anything the model was trained on, so it gives "
                f"no label{guess}. Why: {v.novelty}. Calibrate the rig (aero2 calibrate) and predict with "
                f"--params, or train on logs of this rig. {seen}"
            )
        if v.location == "none":
            what = "a sensor fault" if v.kind == "sensor" else "no fault"
            p_fault = 1 - p["none"]
            threshold = self.model.get("fault_threshold")
            doubt = (
                f", below the {threshold:.0%} the model needs to name one: treat it as a doubt, not a clean bill"
                if threshold and p_fault >= 0.5
                else ""
            )
            text = (
                f"{self.name}: {what} found; both rotors look healthy "
                f"(probability of a rotor fault {p_fault:.0%}{doubt})."
            )
        else:
            parts = []
            for m in range(2):
                s = v.severity[f"motor{m}"]
                where = ("front rotor (motor0, pitch)", "back rotor (motor1, yaw)")[m]
                if s.blades or s.gamma > 0:
                    if v.kind == "propeller":
                        b = f"{s.blades} broken blade{'s' if s.blades != 1 else ''}"
                        if s.blade_index is not None:
                            b += f" (blade {s.blade_index} from the encoder's zero)"
                        parts.append(f"the {where} has {b}, losing about {s.gamma:.0%} of its thrust")
                    else:
                        parts.append(f"the {where} has lost about {s.gamma:.0%} of its effectiveness (actuator)")
            text = (
                f"{self.name}: fault -- " + "; ".join(parts) + f". Probability of this location: {p[v.location]:.0%}."
            )
        if self.not_driven and v.location in ("none", "motor0", "motor1"):
            idle = " and ".join(f"motor{m}" for m in self.not_driven)
            text += (
                f" {idle} {'was' if len(self.not_driven) == 1 else 'were'} not driven (under "
                f"{DRIVEN_VOLTS:g} V almost all the log): a loss of effectiveness there cannot show -- fly a "
                f"reference that works both rotors to judge {'it' if len(self.not_driven) == 1 else 'them'}."
            )
        faulty_windows = sum(1 for _, _, w in self.windows if w.location not in ("none", "unknown"))
        if self.windows:
            text += f" {faulty_windows} of {len(self.windows)} windows of the log show a rotor fault."
        if self.missing_signals:
            text += f" Missing signals: {', '.join(self.missing_signals)}."
        return f"{text} {seen}"


#: Share of a log's samples under :data:`DRIVEN_VOLTS` that makes a motor "not driven".
IDLE_SHARE = 0.95


def not_driven(run: Run) -> list[int]:
    """Motors whose logged voltage stays under :data:`~aero2sim.design.DRIVEN_VOLTS` (0.25 V) on at least
    :data:`IDLE_SHARE` of the samples: the thrust is
    ``(1 - gamma) F(u)``, so a motor held at (about) 0 V -- no reference and no gust, the balanced body needs no
    thrust -- shows no loss of effectiveness whatever its gamma."""
    out = []
    for m in range(2):
        if run.has(f"voltage{m}"):
            u = np.abs(run.data[f"voltage{m}"].to_numpy(dtype=float))
            if u.size and np.mean(u < DRIVEN_VOLTS) >= IDLE_SHARE:
                out.append(m)
    return out


def predict_runs(runs, names, model: DiagnosisModel, *, params=None, estimator_model: str = "hardware"):
    """:class:`LogPrediction` per :class:`Run` (``names``: one per run)."""
    out = []
    window = float(model.info.get("window", DEFAULT_WINDOW))
    for run, name in zip(runs, names, strict=True):
        if not isinstance(run, Run):
            raise InputError(f"runs must be Run objects; got {type(run).__name__}")
        sset = signal_set_of(run.signals)
        if sset is None:
            raise InputError(f"{name}: the log lacks the state and command signals the classifier needs")
        usable = [s for s in model.models_ if s == sset] or [s for s in _poorer(sset) if s in model.models_]
        if not usable:
            raise InputError(
                f"{name}: the model has no signal set this log can use (it has {', '.join(model.models_)})"
            )
        table = feature_table([run], [str(name)], window=window, columns=COLUMNS, model=estimator_model, params=params)
        verdicts = model.predict_frame(table, usable[0])
        diagnosis = _estimator_verdict(run, estimator_model, params)
        if diagnosis["verdict"] == "unreliable" and verdicts[0].location != "unknown":
            verdicts[0] = _unknown(verdicts[0], f"the fault estimator cannot judge this log: {diagnosis['reason']}")
        elif usable[0] == "state" and params is None and diagnosis["verdict"] == "healthy":
            verdicts = [
                _unknown(v, NOMINAL_ONLY) if v.location in ("motor0", "motor1", "both") else v for v in verdicts
            ]
        rows = table.reset_index()
        windows = [(float(rows["t_start"][k]), float(rows["t_stop"][k]), verdicts[k]) for k in range(1, len(rows))]
        keys = ("file", "trained_on", "runs", "feature_version", "created", "fault_threshold")
        info = {k: model.info.get(k) for k in keys}
        warnings = list(run.warnings) + list(table.attrs.get("warnings", {}).get(str(name), []))
        pred = LogPrediction(str(name), verdicts[0], windows, missing_signals(run.signals), info, warnings)
        pred.diagnosis = diagnosis
        pred.not_driven = not_driven(run)
        out.append(pred)
    return out


#: Why a ``state``-set fault call on an uncalibrated rig that the estimator finds healthy is not named.
NOMINAL_ONLY = (
    "the fault is seen only against the nominal Aero 2 model, not against this log's own healthy stretch "
    "(the estimator finds it healthy); with state and command alone an uncalibrated rig can differ from the "
    "nominal by as much (docs/classifier.md, Identifiability) -- calibrate the rig (aero2 calibrate) and predict "
    "with --params"
)


def _unknown(v: Verdict, why: str) -> Verdict:
    """``v`` answered ``unknown`` for reason ``why``, its own answer kept as the guess."""
    return Verdict(
        "unknown", "unknown", None, v.probabilities, v.signal_set, why, {"location": v.location, "kind": v.kind}
    )


def _estimator_verdict(run: Run, model: str, params) -> dict:
    """The model-based diagnosis' verdict on the whole log (:func:`pipeline.diagnosis.diagnose_run`, against
    its healthy reference): ``{"verdict", "reason"}``. Its ``unreliable`` -- the plant model does not explain
    this rig well enough -- makes the classifier's answer ``unknown``: its estimator features rest on the
    same model."""
    from ..diagnosis import diagnose_run

    rd = diagnose_run(run, model=model, params=params)
    return {"verdict": rd.verdict, "reason": rd.reason}


def _poorer(sset: str) -> list[str]:
    from .schema import SIGNAL_SETS

    return list(SIGNAL_SETS[SIGNAL_SETS.index(sset) + 1 :])


def predict_logs(paths, model: DiagnosisModel, *, params=None, mapping=None) -> list[LogPrediction]:
    """Read each log (``paths``) and :func:`predict_runs` it; an unreadable log raises before any result."""
    from ..logs import read_run

    paths = list(paths)
    runs = [read_run(p, mapping) for p in paths]
    return predict_runs(runs, log_names(paths), model, params=params)
