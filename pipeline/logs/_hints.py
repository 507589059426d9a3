""" "Did you mean" hints for error messages of the log readers and mappings."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["did_you_mean"]


def did_you_mean(word: str, options: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the option closest to ``word`` (case-insensitive), else ``""``."""
    opts = [str(o) for o in options]
    low = {o.lower(): o for o in opts}
    if word.lower() in low and low[word.lower()] != word:
        return f"; did you mean {low[word.lower()]!r}?"
    close = difflib.get_close_matches(word.lower(), list(low), n=1)
    return f"; did you mean {low[close[0]]!r}?" if close else ""
