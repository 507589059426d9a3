"""Exceptions of :mod:`pipeline`: one base class; the CLI maps it to exit code 2."""

__all__ = ["PipelineError", "LogFormatError", "MissingSignalError", "InputError"]


class PipelineError(Exception):
    """Base class of every error raised on purpose by :mod:`pipeline`."""


class InputError(PipelineError, ValueError):
    """A user-supplied argument or file has a wrong value."""


class LogFormatError(PipelineError, ValueError):
    """A log file is not in a supported format, or is damaged."""


class MissingSignalError(PipelineError, KeyError):
    """A log lacks a signal that the requested operation needs."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""
