"""Model files: a :class:`~pipeline.classify.model.DiagnosisModel` saved with skops, never pickle.

A file holds a plain document -- format name and version, the feature schema (feature version
and names the model was built for), what it was trained on, and per signal set the scikit-learn
estimators -- written by :func:`skops.io.dump`. :func:`load_model` refuses, with one line:
a file that is not a skops archive (a pickle is not opened), one that holds any type outside
scikit-learn, numpy and scipy, and one built for another feature schema. The default model
ships inside the package (:data:`DEFAULT_MODEL`).
"""

from __future__ import annotations

import copy
import functools
import zipfile
from importlib import resources
from pathlib import Path

from .._io import atomic_write
from ..errors import InputError
from ..features.table import FEATURE_VERSION, feature_names
from .heads import SetModel
from .model import DiagnosisModel

__all__ = [
    "MODEL_FORMAT",
    "MODEL_FORMAT_VERSION",
    "DEFAULT_MODEL",
    "model_document",
    "default_model_path",
    "save_model",
    "load_model",
]

#: The ``format`` of an aero2 model document, and its version.
MODEL_FORMAT, MODEL_FORMAT_VERSION = "aero2-diagnosis-model", 2
#: File name of the model shipped in the package (``pipeline/classify/models/``).
DEFAULT_MODEL = "default.skops"
#: Module prefixes of the types a model file may hold.
_ALLOWED = ("sklearn.", "numpy.", "scipy.", "builtins.")


def default_model_path() -> Path:
    """The shipped model's path (``pipeline/classify/models/default.skops``)."""
    return Path(str(resources.files("pipeline.classify") / "models" / DEFAULT_MODEL))


def model_document(model: DiagnosisModel) -> dict:
    return {
        "format": MODEL_FORMAT,
        "format_version": MODEL_FORMAT_VERSION,
        "feature_version": FEATURE_VERSION,
        "feature_names": feature_names(),
        "info": dict(model.info),
        "fault_threshold": float(model.threshold_),
        "sets": {name: m.to_state() for name, m in model.models_.items()},
    }


def save_model(model: DiagnosisModel, path) -> Path:
    """Write ``model`` to ``path`` (``.skops``) atomically."""
    import skops.io as sio

    path = Path(path)
    if path.suffix.lower() != ".skops":
        raise InputError(f"a model file must end in .skops; got {path.name!r}")
    data = sio.dumps(model_document(model), compression=zipfile.ZIP_DEFLATED, compresslevel=9)
    with atomic_write(path) as f:
        f.write(data)
    return path


def load_model(path=None) -> DiagnosisModel:
    """Read a model file (default: the shipped model).

    A file read before in this process, unchanged since (same size and modification time), is not
    read again: loading and checking a model costs ~1.5 s of CPU, and a caller that predicts log
    after log (a notebook, a test) would pay it each time. Every call returns a model of its own
    (a deep copy of the remembered one, ~0.1 s for the shipped 5 MB model): changing it (its
    ``info``, threshold, a head's estimators, refitting it) changes nothing another caller gets.

    Raises
    ------
    InputError
        No such file; not a skops archive (e.g. a pickle: never unpickled); a type outside
        scikit-learn, numpy and scipy; another format; a model built for another feature schema.
    """
    path = default_model_path() if path is None else Path(path)
    if not path.is_file():
        raise InputError(f"no such model file: {path}")
    st = path.stat()
    return copy.deepcopy(_load_checked(path, st.st_size, st.st_mtime_ns))


@functools.lru_cache(maxsize=4)
def _load_checked(path: Path, size: int, mtime_ns: int) -> DiagnosisModel:
    """:func:`load_model` of an existing file, remembered by path, size and modification time.

    The object remembered is shared by every later call with the same key: never hand it out, copy it.
    """
    import skops.io as sio

    if not zipfile.is_zipfile(path):
        raise InputError(
            f"{path}: not a skops model file (aero2 reads models with skops only and never unpickles a file)"
        )
    try:
        untrusted = sio.get_untrusted_types(file=path)
    except Exception as e:  # a damaged archive: skops raises assorted errors
        raise InputError(f"{path}: not a readable skops model file ({type(e).__name__})") from None
    bad = [t for t in untrusted if not t.startswith(_ALLOWED)]
    if bad:
        raise InputError(f"{path}: refused: the file holds types outside scikit-learn and numpy ({', '.join(bad[:3])})")
    try:
        doc = sio.load(path, trusted=untrusted)
    except Exception as e:
        raise InputError(f"{path}: not a readable skops model file ({type(e).__name__}: {str(e)[:100]})") from None
    if not isinstance(doc, dict) or doc.get("format") != MODEL_FORMAT:
        raise InputError(f"{path}: a skops file, but not an aero2 diagnosis model")
    if doc.get("format_version") != MODEL_FORMAT_VERSION:
        raise InputError(
            f"{path}: model format version {doc.get('format_version')}; this aero2 reads {MODEL_FORMAT_VERSION}"
        )
    if doc.get("feature_version") != FEATURE_VERSION or list(doc.get("feature_names", [])) != feature_names():
        raise InputError(
            f"{path}: the model was built for feature version {doc.get('feature_version')}, this aero2 computes "
            f"version {FEATURE_VERSION}: retrain it (aero2 train ...)"
        )
    model = DiagnosisModel(sets=tuple(doc["sets"]), fault_threshold=float(doc["fault_threshold"]), info=doc["info"])
    try:
        model.models_ = {name: SetModel.from_state(state) for name, state in doc["sets"].items()}
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise InputError(f"{path}: a damaged or foreign aero2 model ({type(e).__name__}: {str(e)[:80]})") from None
    model.threshold_ = float(doc["fault_threshold"])
    model.info["file"] = str(path)
    return model
