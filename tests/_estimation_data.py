"""Simulated runs and small helpers shared by the estimation tests (test_estimator, test_detection).

The closed-loop runs are cached (``functools.cache``): the modules that use them share
one simulation per session. Columns are read by name (:meth:`SimulationResult.signal`).
"""

from __future__ import annotations

import functools

import numpy as np

from aero2sim.estimation import AugmentedKalmanFilter, FaultDetector
from aero2sim.params import HardwareParams
from aero2sim.scenarios import Scenario
from aero2sim.simulation import STATE, simulate

DT = 1.0 / 500.0
ONSET = 10.0

#: gamma cases of the hardware mismatch test: each motor alone and both, four sizes, plus healthy runs
MISMATCH_GAMMAS = np.array(
    [np.array(w) * g for g in (0.1, 0.3, 0.5, 0.7) for w in ((1, 0), (0, 1), (1, 1))] + [(0.0, 0.0)] * 3
)


def voltages(res) -> np.ndarray:
    """Applied voltages ``[voltage0, voltage1]`` of a SimulationResult, (runs, T, 2) [V]."""
    return np.stack([res.signal("voltage0"), res.signal("voltage1")], -1)


def logs(res, runs=slice(None)):
    """(u, y) of a SimulationResult: applied voltages (runs, T, 2), measured states (runs, T, 4)."""
    u = voltages(res)[runs]
    y = np.stack([res.signal(k) for k in STATE], -1)[runs]
    return u, y


def logged_gamma(res) -> np.ndarray:
    """The estimates the estimator produced online in the loop, (runs, T, 2)."""
    return np.stack([res.signal("gamma0"), res.signal("gamma1")], -1)


@functools.cache
def fig7_run():
    """Paper Fig. 7: Gamma = [0.7, 0.7] abrupt at 10 s, square wave, paper model, 60 s, estimator online."""
    sc = Scenario(duration=60.0, gamma=(0.7, 0.7), onset=ONSET, name="fig7")
    return simulate(
        sc,
        model="paper",
        controller="lqr_ff",
        estimator=AugmentedKalmanFilter.for_model("paper"),
        detector=FaultDetector(),
    )


@functools.cache
def mismatch_runs():
    """Hardware plant, +-10 % parameter variation, faults MISMATCH_GAMMAS abrupt at 10 s, square wave, 40 s.

    The estimator has the *nominal* hardware constants (HardwareParams()) and the first
    10 s (healthy) as its baseline window; it and the detector run online in the loop.
    """
    scs = [
        Scenario(duration=40.0, seed=i, variation=0.1, gamma=tuple(g), onset=ONSET, name="mismatch")
        for i, g in enumerate(MISMATCH_GAMMAS)
    ]
    # a stiction-free plant: the stuck-axis gate would only discard the information of its regulated
    # holds (docs/estimator.md §14 measures that cost); real logs are always diagnosed with it
    est = AugmentedKalmanFilter.for_model("hardware", baseline=(0.0, ONSET), stick_gate=False)
    return simulate(scs, model="hardware", estimator=est, detector=FaultDetector(ignore_before=ONSET))


def true_params(res, i: int) -> HardwareParams:
    """The varied hardware constants run ``i`` of a simulation had."""
    base = HardwareParams()
    return base.replace(**{k: getattr(base, k) * v for k, v in res.meta[i]["variation"].items()})
