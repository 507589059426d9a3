"""The ``aero2`` command line: one subcommand per module in :mod:`pipeline.commands`.

Each subcommand module (:data:`SUBCOMMANDS`) defines ``register(subparsers)``, which adds its parser and
sets ``func`` to a function ``(args) -> int``. Errors raised on purpose
(:class:`pipeline.PipelineError`, :class:`aero2sim.Aero2SimError`), OS errors on
user files and argument errors all become one line on stderr and exit code 2 (no usage
block: ``--help`` has it); a traceback means a bug. A value that starts with a minus and a
digit (``--gamma -0.1,0``, ``--signs -1,1``) is a value, never an option.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import logging
import os
import re
import sys

from aero2sim.errors import Aero2SimError

from .commands import calibrate, detection_table, diagnose, features, info, ingest, predict, report, simulate, train
from .errors import PipelineError
from .progress import PROGRESS_LOGGER

__all__ = ["main", "build_parser", "ArgumentParser", "SUBCOMMANDS"]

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
    "detection-table": detection_table,
}


class ArgumentParser(argparse.ArgumentParser):
    """:class:`argparse.ArgumentParser` that reports a usage error in one line and reads negative values.

    * :meth:`error` prints ``PROG: error: MESSAGE (see 'PROG --help')`` and exits 2, without the
      usage block (which for ``aero2 simulate`` is 16 lines that bury the message).
    * Any argument that starts with ``-`` then a digit or ``.digit`` (``-0.1,0``, ``-1e-3``, ``-.5``) is a
      value, as from Python 3.13 on: argparse before it took ``-0.1,0`` for an unknown option
      ("expected one argument"). No ``aero2`` option looks like a number, so nothing is lost.

    Subparsers made by :meth:`add_subparsers` are of the same class.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="aero2",
        description="Fault detection, diagnosis and accommodation for the Quanser Aero 2.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("-q", "--quiet", action="store_true", help="errors only (no progress lines)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in SUBCOMMANDS.values():
        module.register(sub)
    parser.commands = dict(sub.choices)  # name -> its parser (for errors in the subcommand's name)
    return parser


class _StderrHandler(logging.StreamHandler):
    """A stream handler on whatever ``sys.stderr`` is when a record is emitted (so a test's capture sees it)."""

    def __init__(self, fmt: str):
        super().__init__()
        self.setFormatter(logging.Formatter(fmt))

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ assigns it; the property always answers sys.stderr
        pass


def _configure_logging(verbose: int, quiet: bool, command: str) -> None:
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    for name in ("pipeline", "aero2sim"):
        log = logging.getLogger(name)
        log.setLevel(level)
        if not any(isinstance(h, _StderrHandler) for h in log.handlers):
            log.addHandler(_StderrHandler("aero2: %(levelname)s: %(message)s"))
    progress = logging.getLogger(PROGRESS_LOGGER)
    progress.setLevel(logging.ERROR if quiet else logging.INFO)
    progress.propagate = False  # its own one-line format, not "aero2: INFO: ..."
    for h in list(progress.handlers):
        if isinstance(h, _StderrHandler):
            progress.removeHandler(h)
    progress.addHandler(_StderrHandler(f"aero2 {command}: %(message)s"))


def _one_line(message: str) -> str:
    """``message`` on one line (a library's text may carry newlines: a parser's context, a trailing one)."""
    return " ".join(message.split())


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 bad input)."""
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:  # say which command did not take them: "aero2 simulate: error: ..."
            parser.commands.get(args.command, parser).error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as e:  # argparse: --help (0) or usage error (2)
        return int(e.code or 0)
    if args.command is None:
        print(f"aero2: error: give a command: {', '.join(SUBCOMMANDS)} (see 'aero2 --help')", file=sys.stderr)
        return 2
    _configure_logging(args.verbose, args.quiet, args.command)
    try:
        code = int(args.func(args) or 0)
        if argv is None:  # a process of its own: the interpreter's exit need not walk the heap (~0.3 s CPU)
            gc.freeze()
        return code
    except (PipelineError, Aero2SimError) as e:
        print(f"aero2 {args.command}: error: {_one_line(str(e))}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed early (``aero2 info LOG | head``): stop quietly, as Unix tools do
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE
    except OSError as e:
        where = f": {e.filename}" if getattr(e, "filename", None) else ""
        print(f"aero2 {args.command}: error: {_one_line(str(e.strerror or e))}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("aero2: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
