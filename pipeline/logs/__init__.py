"""Logs in and out: every reader returns a :class:`~pipeline.run.Run`.

:func:`read_run` picks the reader by the file's *content* (never its suffix) and
:func:`write_run` the writer by suffix (``.mcap``, ``.csv``, ``.parquet``/``.pq``),
writing atomically (:mod:`pipeline.logs.dispatch`). Modules:

* :mod:`~pipeline.logs.mcap_schema`, :mod:`~pipeline.logs.mcap_writer`,
  :mod:`~pipeline.logs.mcap_reader` -- the project's own MCAP layout;
* :mod:`~pipeline.logs.tabular` -- CSV and Parquet in the canonical layout;
* :mod:`~pipeline.logs.foreign_mcap` (with :mod:`~pipeline.logs.mcap_paths`),
  :mod:`~pipeline.logs.mat` (with :mod:`~pipeline.logs.mat_v5`),
  :mod:`~pipeline.logs.table_mapping` -- foreign layouts, through a mapping;
* :mod:`~pipeline.logs.mapping`, :mod:`~pipeline.logs.units`,
  :mod:`~pipeline.logs.presets` -- mappings, units and the shipped presets;
* :mod:`~pipeline.logs.validate`, :mod:`~pipeline.logs.resample` -- cleaning a
  foreign log into a uniform Run;
* :mod:`~pipeline.logs.summary` -- what a log holds (``aero2 info``);
* :mod:`~pipeline.logs.ingest` -- read, label and write a log in the project's format (``aero2 ingest``).

``docs/log-format.md`` describes the formats.
"""

from aero2sim.lazy import attach

#: public name -> module it lives in (imported on first use)
_PUBLIC = {
    "read_run": "dispatch",
    "write_run": "dispatch",
    "collect_logs": "dispatch",
    "detect_format": "_sniff",
    "FORMATS": "_sniff",
    "SUFFIXES": "dispatch",
    "LOG_SUFFIXES": "dispatch",
    "read_mcap": "mcap_reader",
    "write_mcap": "mcap_writer",
    "read_csv": "tabular",
    "write_csv": "tabular",
    "read_parquet": "tabular",
    "write_parquet": "tabular",
    "read_csv_table": "tabular",
    "read_parquet_table": "tabular",
    "table_to_run": "tabular",
    "validate_run": "validate",
    "Mapping": "mapping",
    "parse_mapping": "mapping",
    "load_preset": "presets",
    "list_presets": "presets",
    "LogSummary": "summary",
    "summarize": "summary",
    "TOPICS": "mcap_schema",
    "NotNativeMcapError": "mcap_reader",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
