"""HTML pages, one jinja toolkit for all of them (:mod:`.toolkit`: environment, filters, base template,
figures as data URIs).

* :mod:`.index` -- ``aero2 report``: the report beside the paper (:func:`build_report`), built from
  :mod:`.paper_tables` (the paper's Tables 2-6 beside ours, :func:`compare`), :mod:`.findings` (the
  paper's claims checked, :func:`check_findings`), :mod:`.figures` (Figs. 6 and 7, vibration orders),
  :mod:`.real_logs` (real logs, :func:`real_logs`), :mod:`.classifier` (:func:`read_metrics`),
  :mod:`.detection` (the detection table, :func:`read_detection`) and :mod:`.rig` (a rig file,
  :func:`rig_section`);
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
    "build_report": "index",
    "ReportPage": "index",
    "check_findings": "findings",
    "real_logs": "real_logs",
    "read_metrics": "classifier",
    "read_detection": "detection",
    "rig_section": "rig",
    "render_calibration_report": "calibration",
    "figure_data_uri": "toolkit",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
