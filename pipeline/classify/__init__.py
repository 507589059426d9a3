"""The classifier: which motor, what kind of fault, how many blades, how severe -- from a log.

* :mod:`~pipeline.classify.schema` -- signal sets and the features each set's model reads;
* :mod:`~pipeline.classify.dataset` -- designed runs simulated into a training table (:func:`simulate_table`);
* :mod:`~pipeline.classify.heads`, :mod:`~pipeline.classify.novelty` -- one set's estimators, the novelty check;
* :mod:`~pipeline.classify.model` -- :class:`DiagnosisModel`, :class:`Verdict`;
* :mod:`~pipeline.classify.training` -- tables from labelled logs, :func:`train_model`;
* :mod:`~pipeline.classify.fingerprint` -- which feature code a model was built with;
* :mod:`~pipeline.classify.modelfile` -- skops model files (:func:`save_model`, :func:`load_model`);
* :mod:`~pipeline.classify.predict` -- :func:`predict_logs` -> :class:`LogPrediction`;
* :mod:`~pipeline.classify.evaluate` -- held-out :func:`evaluate` -> :class:`Evaluation`, figures.

``docs/classifier.md`` has the design, the physics of each feature it reads and the measured scores.
"""

from aero2sim.lazy import attach

#: public name -> module it lives in (imported on first use)
_PUBLIC = {
    "SIGNAL_SETS": "schema",
    "SET_FEATURES": "schema",
    "signal_set_of": "schema",
    "missing_signals": "schema",
    "simulate_table": "dataset",
    "DEFAULT_WINDOW": "dataset",
    "DiagnosisModel": "model",
    "Verdict": "model",
    "MotorSeverity": "model",
    "TreeSettings": "heads",
    "NoveltyCheck": "novelty",
    "train_model": "training",
    "table_from_logs": "training",
    "read_label_csv": "training",
    "read_feature_table": "training",
    "save_model": "modelfile",
    "load_model": "modelfile",
    "default_model_path": "modelfile",
    "predict_logs": "predict",
    "predict_runs": "predict",
    "LogPrediction": "predict",
    "feature_fingerprint": "fingerprint",
    "fingerprint_matches": "fingerprint",
    "evaluate": "evaluate",
    "Evaluation": "evaluate",
    "evaluation_figures": "evaluate",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
