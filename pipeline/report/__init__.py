"""HTML pages, one jinja toolkit for all of them (:mod:`.toolkit`: environment, filters, base template,
figures as data URIs).

* :mod:`.paper_tables` -- ``aero2 report``: the paper's Tables 2-6 beside ours
  (:func:`compare`, :func:`render_report`);
* :mod:`.calibration` -- ``aero2 calibrate --report``: the calibration report
  (:func:`render_calibration_report`).

Every page is one self-contained file (no external resources); templates are in
``templates/`` (package data).
"""

from aero2sim.lazy import attach

#: public name -> module it lives in (imported on first use)
_PUBLIC = {
    "CONDITIONS": "paper_tables",
    "PAPER_TABLES": "paper_tables",
    "compare": "paper_tables",
    "render_report": "paper_tables",
    "render_calibration_report": "calibration",
    "figure_data_uri": "toolkit",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
