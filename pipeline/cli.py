"""The ``aero2`` command line: one subcommand per module in :mod:`pipeline.commands`.

Each subcommand module (:data:`SUBCOMMANDS`) defines ``register(subparsers)``, which adds its parser and
sets ``func`` to a function ``(args) -> int``. Errors raised on purpose
(:class:`pipeline.PipelineError`, :class:`aero2sim.Aero2SimError`) and OS errors on
user files become one line on stderr and exit code 2; a traceback means a bug.
"""

from __future__ import annotations

import argparse
import logging
import sys

from aero2sim.errors import Aero2SimError

from .commands import calibrate, diagnose, features, info, ingest, predict, report, simulate, train
from .errors import PipelineError

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

#: subcommand name -> its module under pipeline.commands, in ``--help`` order
SUBCOMMANDS = {
    "simulate": simulate,
    "info": info,
    "ingest": ingest,
    "calibrate": calibrate,
    "diagnose": diagnose,
    "features": features,
    "train": train,
    "predict": predict,
    "report": report,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="aero2",
        description="Fault detection, diagnosis and accommodation for the Quanser Aero 2.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("-q", "--quiet", action="store_true", help="errors only")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in SUBCOMMANDS.values():
        module.register(sub)
    return parser


def _configure_logging(verbose: int, quiet: bool) -> None:
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    for name in ("pipeline", "aero2sim"):
        log = logging.getLogger(name)
        log.setLevel(level)
        if not any(
            isinstance(h, logging.StreamHandler) and not isinstance(h, logging.NullHandler) for h in log.handlers
        ):
            h = logging.StreamHandler(sys.stderr)
            h.setFormatter(logging.Formatter("aero2: %(levelname)s: %(message)s"))
            log.addHandler(h)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: --help (0) or usage error (2)
        return int(e.code or 0)
    _configure_logging(args.verbose, args.quiet)
    try:
        return int(args.func(args) or 0)
    except (PipelineError, Aero2SimError) as e:
        print(f"aero2 {args.command}: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        where = f": {e.filename}" if getattr(e, "filename", None) else ""
        print(f"aero2 {args.command}: error: {e.strerror or e}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("aero2: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
