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

from ._sniff import FORMATS, detect_format
from .dispatch import LOG_SUFFIXES, SUFFIXES, collect_logs, read_run, write_run
from .mapping import Mapping, parse_mapping
from .mcap_reader import NotNativeMcapError, read_mcap
from .mcap_schema import TOPICS
from .mcap_writer import write_mcap
from .presets import list_presets, load_preset
from .summary import LogSummary, summarize
from .tabular import read_csv, read_csv_table, read_parquet, read_parquet_table, table_to_run, write_csv, write_parquet
from .validate import validate_run

__all__ = [
    "read_run",
    "write_run",
    "collect_logs",
    "detect_format",
    "FORMATS",
    "SUFFIXES",
    "LOG_SUFFIXES",
    "read_mcap",
    "write_mcap",
    "read_csv",
    "write_csv",
    "read_parquet",
    "write_parquet",
    "read_csv_table",
    "read_parquet_table",
    "table_to_run",
    "validate_run",
    "Mapping",
    "parse_mapping",
    "load_preset",
    "list_presets",
    "LogSummary",
    "summarize",
    "TOPICS",
    "NotNativeMcapError",
]
