"""Progress lines of long work (``aero2 calibrate``): one logger, shown on stderr by the CLI unless ``-q``.

Library code writes ``progress.info("fitting ...")``; it never prints. The ``aero2`` CLI gives
this logger its own handler (``aero2 COMMAND: message`` on stderr, level INFO; ERROR with
``-q``), so progress shows by default while the package's other INFO lines stay behind ``-v``.
Used as a library, nothing shows unless the caller configures logging.
"""

from __future__ import annotations

import logging

__all__ = ["PROGRESS_LOGGER", "progress"]

#: Name of the progress logger (a child of ``pipeline``).
PROGRESS_LOGGER = "pipeline.progress"
progress = logging.getLogger(PROGRESS_LOGGER)
