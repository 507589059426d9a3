"""File output helpers: atomic writes (a temporary file beside the target, then rename) and
JSON/YAML-safe values."""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["atomic_write", "check_writable", "json_safe"]


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb"):
    """Open a temporary file next to ``path``; rename it onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is untouched, so a
    failed command never leaves a half-written output. A directory that cannot be made
    or written raises :class:`OSError` naming ``path`` (never the hidden temporary file),
    or :class:`~pipeline.errors.InputError` when a file stands where a directory should be.
    """
    path = Path(path)
    parent = path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):  # a file where a directory of the path should be
        blocker = next((q for q in (parent, *parent.parents) if q.exists() and not q.is_dir()), parent)
        raise InputError(f"cannot write {path}: {blocker} is a file, not a directory") from None
    except OSError as e:
        raise _naming(e, path) from None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    except OSError as e:
        raise _naming(e, path) from None
    try:
        # mkstemp makes the file owner-only; give it the usual umask-based mode
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, mode) as f:
            yield f
        try:
            os.replace(tmp, path)
        except OSError as e:
            raise _naming(e, path) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def check_writable(path, what: str = "--out") -> Path:
    """Refuse, before any work, an output ``path`` that :func:`atomic_write` could not write.

    Probes the nearest existing directory of ``path`` with a temporary file (removed at once), so
    a long command does not fail at its end on a directory it cannot write. Creates nothing else.

    Raises
    ------
    InputError
        ``path`` is a directory, or a file stands where one of its directories should be.
    OSError
        The directory cannot be written (naming ``path``).
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{what} {path} is a directory; give a file name")
    d = path.parent
    while not d.exists() and d != d.parent:
        d = d.parent
    if not d.is_dir():
        raise InputError(f"cannot write {path}: {d} is a file, not a directory")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=d)
    except OSError as e:
        raise _naming(e, path) from None
    os.close(fd)
    os.unlink(tmp)
    return path


def _naming(e: OSError, path: Path) -> OSError:
    """The same OS error (same errno, so the same subclass), naming the target ``path``."""
    return OSError(e.errno, e.strerror or str(e), str(path))


def json_safe(o):
    """JSON/YAML-safe copy: numpy scalars to Python, NaN/inf to None, tuples to lists."""
    if isinstance(o, dict):
        return {str(k): json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [json_safe(v) for v in o]
    if isinstance(o, np.ndarray):
        return [json_safe(v) for v in o.tolist()]
    if isinstance(o, (np.bool_, bool)):
        return bool(o)
    if isinstance(o, (np.integer, int)):
        return int(o)
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    return o
