"""One jinja toolkit for every HTML page of aero2: the environment, the shared filters, figures as data URIs.

Every page extends ``templates/base.html.j2`` (skeleton and stylesheet) and is
one self-contained file: no external stylesheet, script or image (figures are
embedded as PNG data URIs, :func:`figure_data_uri`). Autoescaping is on, so a
string that comes from a log (a file name, a note) cannot inject markup.
"""

from __future__ import annotations

import base64
import io
import math
from functools import cache
from pathlib import Path

__all__ = ["TEMPLATES", "environment", "render", "number", "fixed", "fmt", "figure_data_uri"]

#: Folder of the page templates (shipped as package data).
TEMPLATES = Path(__file__).resolve().parent / "templates"


def number(value, digits: int = 3) -> str:
    """``value`` to ``digits`` significant digits; an em dash for None (filter ``num``)."""
    return "—" if value is None else f"{value:.{digits}g}"


def fixed(value, digits: int = 4) -> str:
    """``value`` with ``digits`` decimals; an en dash for None, NaN or inf (filter ``fixed``)."""
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def fmt(value, spec: str) -> str:
    """``format(value, spec)``, as an f-string would write it (filter ``fmt``)."""
    return format(value, spec)


@cache
def environment():
    """The jinja2 environment of every page: templates from :data:`TEMPLATES`, autoescape, the filters
    ``num`` (:func:`number`), ``fixed`` (:func:`fixed`) and ``fmt`` (:func:`fmt`)."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True)
    env.filters.update(num=number, fixed=fixed, fmt=fmt)
    return env


def render(template: str, **context) -> str:
    """Render the page ``template`` (a file name in :data:`TEMPLATES`) with ``context``."""
    return environment().get_template(template).render(**context)


def figure_data_uri(fig, dpi: int = 90) -> str:
    """A matplotlib figure as a ``data:image/png;base64,...`` URI (tight bounding box); the figure is closed."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")
