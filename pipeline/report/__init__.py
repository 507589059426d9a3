"""HTML pages, one jinja toolkit for all of them (:mod:`.toolkit`: environment, filters, base template,
figures as data URIs).

* :mod:`.paper_tables` -- ``aero2 report``: the paper's Tables 2-6 beside ours
  (:func:`compare`, :func:`render_report`);
* :mod:`.calibration` -- ``aero2 calibrate --report``: the calibration report
  (:func:`render_calibration_report`).

Every page is one self-contained file (no external resources); templates are in
``templates/`` (package data).
"""

from .calibration import render_calibration_report
from .paper_tables import CONDITIONS, PAPER_TABLES, compare, render_report
from .toolkit import figure_data_uri

__all__ = ["CONDITIONS", "PAPER_TABLES", "compare", "render_report", "render_calibration_report", "figure_data_uri"]
