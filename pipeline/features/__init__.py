"""Features of logged runs for fault diagnosis: one row of numbers per :class:`~pipeline.run.Run`.

* :mod:`~pipeline.features.time_response` -- step metrics of the reference steps (paper Tables 2-5);
* :mod:`~pipeline.features.spectral` -- the tracking error's spectral peak, the free pitch oscillation;
* :mod:`~pipeline.features.vibration` -- rotor-synchronous vibration (order tracking);
* :mod:`~pipeline.features.table` -- the feature table (``aero2 features``), labels apart;
* :mod:`~pipeline.features.extractor` -- :class:`FeatureExtractor`, a scikit-learn transformer;
* :mod:`~pipeline.features.table_io` -- feature tables on disk (Parquet or CSV).

``docs/features.md`` has every feature's formula and why.
"""

from .extractor import FeatureExtractor
from .spectral import SPECTRAL_BAND, free_oscillation, peak_frequency
from .table import (
    FEATURE_VERSION,
    LABEL_COLUMNS,
    feature_names,
    feature_table,
    feature_table_of_files,
    label_columns,
    label_table,
    log_names,
    run_features,
)
from .table_io import TABLE_SUFFIXES, read_table, table_format, write_table
from .time_response import StepSegment, reference_steps, step_metrics, summarise_steps
from .vibration import order_amplitude, order_spectrum, unwrap_rotor_angle

__all__ = [
    "FeatureExtractor",
    "FEATURE_VERSION",
    "LABEL_COLUMNS",
    "feature_names",
    "run_features",
    "feature_table",
    "feature_table_of_files",
    "label_columns",
    "label_table",
    "log_names",
    "peak_frequency",
    "free_oscillation",
    "SPECTRAL_BAND",
    "StepSegment",
    "reference_steps",
    "step_metrics",
    "summarise_steps",
    "order_spectrum",
    "order_amplitude",
    "unwrap_rotor_angle",
    "TABLE_SUFFIXES",
    "table_format",
    "read_table",
    "write_table",
]
