"""pipeline: logs in and out, features, diagnosis, calibration, classifier, report and the ``aero2`` CLI.

Data flows one way: scenario or hardware log -> :class:`pipeline.run.Run` ->
features -> classifier -> report. See ``docs/architecture.md`` and ``docs/api.md``.

Everything a user needs is importable from here (loaded on first use)::

    from pipeline import read_run, write_run, diagnose_run, FeatureExtractor, RigCalibrator
"""

import logging

from aero2sim.lazy import attach

from .errors import InputError, LogFormatError, MissingSignalError, PipelineError

logger = logging.getLogger("pipeline")
logger.addHandler(logging.NullHandler())

#: public name -> module it lives in
_PUBLIC = {
    # the Run and the signal schema
    "Run": "run",
    "RunMeta": "run",
    "FaultLabels": "run",
    "runs_from_simulation": "run",
    "SIGNALS": "signals",
    "GROUPS": "signals",
    "signal": "signals",
    # logs in and out
    "read_run": "logs",
    "write_run": "logs",
    "collect_logs": "logs",
    "read_mcap": "logs",
    "write_mcap": "logs",
    "read_csv": "logs",
    "write_csv": "logs",
    "read_parquet": "logs",
    "write_parquet": "logs",
    "summarize": "logs",
    "LogSummary": "logs",
    "parse_mapping": "logs",
    "list_presets": "logs",
    # simulation to logs
    "simulate_logs": "simulation",
    "SimulatedLogs": "simulation",
    # diagnosis, features, calibration, report
    "diagnose_run": "diagnosis",
    "RunDiagnosis": "diagnosis",
    "FeatureExtractor": "features",
    "feature_table": "features",
    "run_features": "features",
    "feature_names": "features",
    "read_table": "features",
    "write_table": "features",
    "RigCalibrator": "calibration",
    "Calibration": "calibration",
    "validate_params": "calibration",
    "read_params": "rigfile",
    "read_rig_file": "rigfile",
    "write_rig_file": "rigfile",
    "render_report": "report",
    "render_calibration_report": "report",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = ["PipelineError", "InputError", "LogFormatError", "MissingSignalError", *_PUBLIC]
