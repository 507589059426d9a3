"""pipeline: logs in and out, features, classifier, report and the ``aero2`` CLI.

Data flows one way: scenario or hardware log -> :class:`pipeline.run.Run` ->
features -> classifier -> report. See ``docs/`` and ``../shared/DESIGN.md``.
"""

import logging

from .errors import InputError, LogFormatError, MissingSignalError, PipelineError
from .run import FaultLabels, Run, RunMeta

logger = logging.getLogger("pipeline")
logger.addHandler(logging.NullHandler())

__all__ = [
    "FaultLabels",
    "Run",
    "RunMeta",
    "PipelineError",
    "InputError",
    "LogFormatError",
    "MissingSignalError",
]
