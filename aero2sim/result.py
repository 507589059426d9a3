"""Result object of a batched simulation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .labels import FaultLabels

__all__ = ["SimulationResult"]


@dataclass
class SimulationResult:
    """Signals of many runs on one time grid.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Sample times [s], uniform at ``sample_rate``.
    signals : ndarray, shape (runs, T, S)
        Logged signals in SI units/radians; column ``j`` is ``names[j]``.
        These are what a real rig would log: measured (quantised, noisy) states,
        references, commanded voltages and, for the hardware plant, motor and IMU
        channels.
    names : tuple of str, length S
        Canonical signal names (``docs/log-format.md``).
    sample_rate : float
        [Hz].
    meta : list of dict, length runs
        Per-run provenance: ``seed``, ``scenario``, ``controller``, ``model`` and
        anything else (parameter variation, noise level...).
    labels : list of FaultLabels, length runs
        Per-run fault labels (:class:`aero2sim.labels.FaultLabels`).
    truth : dict of str -> ndarray (runs, T, ...)
        Noise-free internal quantities (true states, true gamma(t), rotor speed),
        for tests and estimator scoring; never written to logs as measurements.
    """

    t: np.ndarray
    signals: np.ndarray
    names: tuple[str, ...]
    sample_rate: float
    meta: list[dict]
    labels: list[FaultLabels]
    truth: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_runs(self) -> int:
        return int(self.signals.shape[0])

    def signal(self, name: str) -> np.ndarray:
        """One signal for all runs, shape (runs, T)."""
        try:
            j = self.names.index(name)
        except ValueError:
            raise KeyError(f"no signal {name!r}; have {', '.join(self.names)}") from None
        return self.signals[:, :, j]
