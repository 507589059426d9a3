"""Training inputs and the training call: feature tables from logs (labels from metadata or a CSV), a model.

* :func:`read_label_csv` -- a user's labels for their own logs: one row per log;
* :func:`table_from_logs` -- the windowed feature table of labelled logs (any format
  :func:`pipeline.logs.read_run` reads);
* :func:`train_model` -- a :class:`~pipeline.classify.model.DiagnosisModel` fitted to a table.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from aero2sim.labels import FaultLabels

from ..errors import InputError
from ..features.table import feature_table_of_files, log_names
from .dataset import DEFAULT_WINDOW
from .heads import TreeSettings
from .model import DiagnosisModel
from .schema import COLUMNS, SIGNAL_SETS

__all__ = ["LABEL_CSV_COLUMNS", "read_label_csv", "read_feature_table", "table_from_logs", "train_model"]

#: Columns of a labels CSV: ``log`` (file name or stem) is required, the rest default to healthy.
LABEL_CSV_COLUMNS = ("log", "blades0", "blades1", "gamma0", "gamma1", "blade_index0", "blade_index1")


def read_label_csv(path) -> dict[str, dict]:
    """Labels per log from a CSV file (:data:`LABEL_CSV_COLUMNS`).

    Returns ``{log: {"labels": FaultLabels, "blade_index": [int, int]}}``.

    ``gamma`` is the effective loss of effectiveness (0 healthy ... 1 dead); a log with broken blades
    and no gamma gets 0 (unknown severity), and a blade index of -1 means unknown.

    Raises
    ------
    InputError
        Unreadable file, no ``log`` column, an unknown column, a bad value, a log listed twice.
    """
    path = Path(path)
    try:
        df = pd.read_csv(path, dtype={"log": str})
    except (OSError, ValueError) as e:
        raise InputError(f"--labels: cannot read {path}: {e}") from None
    unknown = [c for c in df.columns if c not in LABEL_CSV_COLUMNS]
    if "log" not in df.columns or unknown:
        raise InputError(
            f"--labels: {path.name} needs a 'log' column and only {', '.join(LABEL_CSV_COLUMNS)}"
            + (f" (unknown: {', '.join(unknown)})" if unknown else "")
        )
    if df["log"].duplicated().any():
        raise InputError(f"--labels: log {df['log'][df['log'].duplicated()].iloc[0]!r} is listed twice")
    out = {}
    for _, r in df.iterrows():
        get = lambda k, d=0, r=r: d if k not in r or pd.isna(r[k]) else r[k]  # noqa: E731
        try:
            lab = FaultLabels(
                blades=(int(get("blades0")), int(get("blades1"))),
                gamma=(float(get("gamma0", 0.0)), float(get("gamma1", 0.0))),
            )
            index = [int(get("blade_index0", -1)), int(get("blade_index1", -1))]
        except (ValueError, TypeError, Exception) as e:
            raise InputError(f"--labels: log {r['log']!r}: {e}") from None
        out[str(r["log"])] = {"labels": lab, "blade_index": index}
    return out


def table_from_logs(
    paths,
    *,
    labels: dict | None = None,
    params=None,
    mapping=None,
    workers: int = 1,
    window: float = DEFAULT_WINDOW,
    progress: bool = False,
) -> pd.DataFrame:
    """The windowed classifier feature table of labelled logs.

    Parameters
    ----------
    paths : list of path-like
    labels : dict, optional
        From :func:`read_label_csv`; a log is found by its file name or its stem. Without it, each
        log's own metadata (``aero2.run``) labels it.
    params : HardwareParams, optional
        The rig's constants.
    mapping, workers, window, progress
        As :func:`pipeline.features.feature_table_of_files`.
    """
    paths = [Path(p) for p in paths]
    if labels is not None:
        missing = [p.name for p in paths if p.name not in labels and p.stem not in labels]
        if missing:
            raise InputError(f"--labels has no row for {', '.join(missing[:3])}")
        from ..logs import read_run

        runs = []
        for p in paths:
            run = read_run(p, mapping)
            entry = labels.get(p.name) or labels[p.stem]
            run.labels = entry["labels"]
            run.meta.extra["blade_index"] = entry["blade_index"]
            runs.append(run)
        from ..features.table import feature_table

        return feature_table(runs, log_names(paths), window=window, columns=COLUMNS, params=params, progress=progress)
    return feature_table_of_files(
        paths,
        log_names(paths),
        mapping=mapping,
        workers=workers,
        progress=progress,
        window=window,
        columns=COLUMNS,
        params=params,
    )


def train_model(
    table: pd.DataFrame,
    *,
    sets=SIGNAL_SETS,
    settings: TreeSettings | None = None,
    fault_threshold="auto",
    info: dict | None = None,
    fingerprint: bool = True,
) -> DiagnosisModel:
    """A :class:`DiagnosisModel` fitted to a labelled (windowed) feature table; ``info`` is recorded in it,
    with (``fingerprint``) the feature rows of :func:`~pipeline.classify.fingerprint.feature_fingerprint`
    (a few seconds: two short runs simulated)."""
    import datetime

    window = table.attrs.get("window") or DEFAULT_WINDOW
    meta = {
        "window": float(window),
        "created": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        **(info or {}),
    }
    if fingerprint:
        from .fingerprint import feature_fingerprint

        meta["fingerprint"] = feature_fingerprint()
    return DiagnosisModel(sets=tuple(sets), settings=settings, fault_threshold=fault_threshold, info=meta).fit(table)


def read_feature_table(path) -> pd.DataFrame | None:
    """The feature table in ``path`` (Parquet or CSV) if it is one (it has the classifier's feature and label
    columns), else None (e.g. a Parquet *log*). A windowed table's ``(run, segment)`` index is restored."""
    from ..features import read_table

    path = Path(path)
    if not path.is_file():
        raise InputError(f"no such file: {path}")
    need = {"gamma0_median", "balance_v_mass_offset", "label_location"}
    if path.suffix.lower() in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        try:
            names = set(pq.read_schema(path).names)
        except Exception:  # not Parquet at all: let the log readers say what it is
            return None
        if not need <= names:
            return None
        return read_table(path)
    head = pd.read_csv(path, nrows=0).columns
    if not need <= set(head):
        return None
    df = pd.read_csv(path)
    return df.set_index(["run", "segment"] if "segment" in df.columns else "run")
