"""Lazy public names for a package ``__init__`` (PEP 562): a name's module is imported on first use.

A user writes ``from aero2sim import simulate``; the CLI's ``--help`` imports neither
scipy nor python-control because nothing asked for them.
"""

from __future__ import annotations

import importlib

__all__ = ["attach"]


def attach(package: str, names: dict[str, str]):
    """``(__getattr__, __dir__)`` for ``package`` that load ``names`` (public name -> submodule) lazily."""

    def __getattr__(name: str):
        try:
            module = names[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        globals_ = importlib.import_module(package).__dict__
        globals_[name] = value  # cache: the next access is a plain attribute
        return value

    def __dir__():
        return sorted(set(names) | set(importlib.import_module(package).__dict__))

    return __getattr__, __dir__
