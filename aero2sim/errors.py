"""Exceptions of :mod:`aero2sim`: one base class, subclasses that also inherit the builtin."""

__all__ = ["Aero2SimError", "ParameterError"]


class Aero2SimError(Exception):
    """Base class of every error raised on purpose by :mod:`aero2sim`."""


class ParameterError(Aero2SimError, ValueError):
    """An argument has a wrong value, shape or type."""
