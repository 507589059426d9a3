"""A scikit-learn transformer from runs to the feature matrix: :class:`FeatureExtractor`.

Built on :func:`~pipeline.features.table.feature_table`: ``transform`` gives the
feature columns of that table (the same numbers ``aero2 features`` writes), and the
labels stay apart (:meth:`FeatureExtractor.labels`,
:func:`~pipeline.features.table.label_table`), so that it drops into a
:class:`sklearn.pipeline.Pipeline`, ``GridSearchCV`` or ``cross_validate``::

    X = FeatureExtractor(estimator=False).fit_transform(runs)
    y = FeatureExtractor().labels(runs)["label_location"]
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, TransformerMixin

from aero2sim.linear import LINEAR_MODELS
from aero2sim.params import HardwareParams

from ..errors import InputError
from ..run import Run
from .table import feature_names, feature_table, label_table

__all__ = ["FeatureExtractor"]


class FeatureExtractor(TransformerMixin, BaseEstimator):
    """Features of :class:`~pipeline.run.Run` objects, one row per run (scikit-learn transformer).

    Stateless: ``fit`` checks the settings and the runs and learns nothing from them,
    so ``transform`` gives every run the same features whatever it was fitted on.

    Parameters
    ----------
    estimator : bool, default True
        Compute the estimator features (the augmented Kalman filter over the whole log;
        the slow part).
    model : {"hardware", "paper", "table1"}, default "hardware"
        Plant model of the estimator.
    params : HardwareParams, optional
        Rig constants for the ``hardware`` model (e.g. from ``aero2 calibrate``).
    steady_window : float, default 1.0
        Steady-state window before each reference change [s].
    skip : float, default 1.0
        Start-up time left out of the tracking-error and spectral features [s].

    Attributes
    ----------
    feature_names_out_ : ndarray of str, shape (n_features,)
        The feature columns, in order (:func:`~pipeline.features.table.feature_names`).
    n_features_out_ : int
        Their number.
    """

    def __init__(
        self,
        estimator: bool = True,
        model: str = "hardware",
        params: HardwareParams | None = None,
        steady_window: float = 1.0,
        skip: float = 1.0,
    ):
        self.estimator = estimator
        self.model = model
        self.params = params
        self.steady_window = steady_window
        self.skip = skip

    def fit(self, runs: Iterable[Run], y=None) -> FeatureExtractor:
        """Check the settings and that ``runs`` are Runs; returns ``self``.

        Parameters
        ----------
        runs : iterable of Run
        y : ignored
            Present for the scikit-learn API (labels come from :meth:`labels`).

        Raises
        ------
        InputError
            A setting out of range (naming it, the allowed values and the value received),
            or an item of ``runs`` that is not a Run.
        """
        self._settings()
        _check_runs(runs)
        self.feature_names_out_ = np.asarray(feature_names(), dtype=object)
        self.n_features_out_ = len(self.feature_names_out_)
        return self

    def transform(self, runs: Iterable[Run], names: Iterable[str] | None = None) -> pd.DataFrame:
        """The feature matrix of ``runs``.

        Parameters
        ----------
        runs : iterable of Run
        names : iterable of str, optional
            Row names, one per run (default ``run0, run1, ...``).

        Returns
        -------
        pandas.DataFrame, shape (n_runs, n_features)
            Index ``run``; the feature columns of
            :func:`~pipeline.features.table.feature_table`, NaN where a run lacks a
            signal; ``attrs`` as there (feature version, missing signal groups,
            estimator warnings).
        """
        kw = self._settings()
        runs = _check_runs(runs)
        table = feature_table(runs, names, **kw)
        X = table[feature_names()]
        X.attrs = dict(table.attrs)
        return X

    def labels(self, runs: Iterable[Run], names: Iterable[str] | None = None) -> pd.DataFrame:
        """The label columns of ``runs`` (:func:`~pipeline.features.table.label_table`): the targets ``y``."""
        return label_table(_check_runs(runs), names)

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        """The feature column names, in order (scikit-learn API)."""
        return np.asarray(feature_names(), dtype=object)

    def _settings(self) -> dict:
        """The settings as :func:`~pipeline.features.table.run_features` keywords, checked."""
        if not isinstance(self.estimator, (bool, np.bool_)):
            raise InputError(f"estimator must be True or False; got {self.estimator!r}")
        if self.model not in LINEAR_MODELS:
            raise InputError(f"model must be one of {', '.join(LINEAR_MODELS)}; got {self.model!r}")
        if self.params is not None and not isinstance(self.params, HardwareParams):
            raise InputError(f"params must be a HardwareParams or None; got {type(self.params).__name__}")
        for name in ("steady_window", "skip"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0) or (name == "steady_window" and v == 0):
                bound = "> 0" if name == "steady_window" else ">= 0"
                raise InputError(f"{name} must be a number {bound} [s]; got {v!r}")
        return {
            "estimator": bool(self.estimator),
            "model": self.model,
            "params": self.params,
            "steady_window": float(self.steady_window),
            "skip": float(self.skip),
        }


def _check_runs(runs) -> list[Run]:
    runs = list(runs)
    bad = next((i for i, r in enumerate(runs) if not isinstance(r, Run)), None)
    if bad is not None:
        raise InputError(f"runs must be pipeline.run.Run objects; item {bad} is a {type(runs[bad]).__name__}")
    return runs
