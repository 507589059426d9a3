"""The calibration's error: :class:`CalibrationError`."""

from __future__ import annotations

from ..errors import PipelineError

__all__ = ["CalibrationError"]


class CalibrationError(PipelineError, ValueError):
    """The logs cannot be calibrated as asked (too short, nothing excited, bad options)."""
