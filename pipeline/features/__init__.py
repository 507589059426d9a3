"""Features of logged runs for fault diagnosis: one row of numbers per :class:`~pipeline.run.Run`.

* :mod:`~pipeline.features.time_response` -- step metrics of the reference steps (paper Tables 2-5);
* :mod:`~pipeline.features.spectral` -- the tracking error's spectral peak, the free pitch oscillation;
* :mod:`~pipeline.features.vibration` -- rotor-synchronous vibration (order tracking);
* :mod:`~pipeline.features.table` -- the feature table (``aero2 features``), labels apart;
* :mod:`~pipeline.features.extractor` -- :class:`FeatureExtractor`, a scikit-learn transformer;
* :mod:`~pipeline.features.table_io` -- feature tables on disk (Parquet or CSV).

``docs/features.md`` has every feature's formula and why.
"""

from aero2sim.lazy import attach

#: public name -> module it lives in (imported on first use)
_PUBLIC = {
    "FeatureExtractor": "extractor",
    "FEATURE_VERSION": "table",
    "LABEL_COLUMNS": "table",
    "feature_names": "table",
    "run_features": "table",
    "feature_table": "table",
    "feature_table_of_files": "table",
    "label_columns": "table",
    "label_table": "table",
    "log_names": "table",
    "peak_frequency": "spectral",
    "free_oscillation": "spectral",
    "SPECTRAL_BAND": "spectral",
    "StepSegment": "time_response",
    "reference_steps": "time_response",
    "step_metrics": "time_response",
    "summarise_steps": "time_response",
    "order_spectrum": "vibration",
    "order_amplitude": "vibration",
    "unwrap_rotor_angle": "vibration",
    "TABLE_SUFFIXES": "table_io",
    "table_format": "table_io",
    "read_table": "table_io",
    "write_table": "table_io",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
