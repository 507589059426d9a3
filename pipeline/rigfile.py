"""Rig parameter files (``rig.yaml``): the hardware-plant constants of one Aero 2, read and written here only.

A file holds ``params`` -- every :class:`aero2sim.params.HardwareParams` field, flat --
and, when ``aero2 calibrate`` wrote it, ``calibration`` (how the values were
obtained). A plain mapping of parameter names is accepted too. Every command's
``--params`` goes through :func:`read_params`.
"""

from __future__ import annotations

from pathlib import Path

from aero2sim.params import HardwareParams

from ._io import atomic_write, json_safe
from .errors import InputError

__all__ = ["read_params", "read_rig_file", "read_reference", "write_rig_file"]

_HEADER = "# aero2 calibrate: hardware-plant parameters (params) and how they were obtained (calibration)\n"


def _load(path) -> dict:
    import yaml

    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except yaml.YAMLError as e:
        raise InputError(f"{path}: not valid YAML ({e.__class__.__name__})") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a YAML text file") from None
    return doc


def read_rig_file(path) -> tuple[HardwareParams, dict]:
    """Parameters and the ``calibration`` metadata (empty for a plain parameter file) of a rig file."""
    doc = _load(path)
    meta = doc.get("calibration", {}) if isinstance(doc, dict) else {}
    if isinstance(doc, dict) and isinstance(doc.get("params"), dict):
        doc = doc["params"]
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a mapping of hardware parameters")
    try:
        params = HardwareParams.from_dict(doc)
    except (TypeError, ValueError) as e:
        raise InputError(f"{path}: {e}") from None
    return params, meta if isinstance(meta, dict) else {}


def read_reference(path):
    """The rig's healthy reference (``diagnosis`` section, :class:`aero2sim.estimation.HealthyReference`)
    of a rig file, or None where the file has none (a plain parameter file)."""
    from aero2sim.estimation import HealthyReference

    doc = _load(path)
    section = doc.get("diagnosis") if isinstance(doc, dict) else None
    if not isinstance(section, dict):
        return None
    try:
        return HealthyReference.from_dict(section)
    except (TypeError, ValueError) as e:
        raise InputError(f"{path}: its diagnosis section is not readable ({e})") from None


def read_params(path) -> HardwareParams | None:
    """Hardware parameters of a rig file (``{params: {...}}`` or a flat mapping); None for ``path=None``."""
    return None if path is None else read_rig_file(path)[0]


def write_rig_file(
    params: HardwareParams, path, calibration: dict | None = None, fmt: str | None = None, diagnosis: dict | None = None
) -> Path:
    """Write a rig file atomically: ``format`` (if given), ``params``, ``diagnosis`` (the healthy reference,
    if given) and ``calibration`` (if given)."""
    import yaml

    doc = {
        **({"format": fmt} if fmt else {}),
        "params": params.to_dict(),
        **({"diagnosis": diagnosis} if diagnosis is not None else {}),
        **({"calibration": calibration} if calibration is not None else {}),
    }
    text = yaml.safe_dump(json_safe(doc), sort_keys=False, default_flow_style=None, width=100)
    p = Path(path)
    with atomic_write(p, "w") as f:
        f.write(_HEADER)
        f.write(text)
    return p
