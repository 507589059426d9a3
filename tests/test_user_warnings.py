"""No raw numpy RuntimeWarning reaches a user: each source found is fixed at its cause, and checked here."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from aero2sim.identification import measured_natural_frequency


@pytest.mark.slow
def test_damped_sinusoid_fit_of_a_drift_does_not_overflow():
    """A slow drift (no oscillation; like WEIGHT_11_74_4V's pitch settling over 56 s) sent the fit's
    trial steps to growing envelopes whose exp overflowed: three RuntimeWarnings before the fix."""
    t = np.arange(0.0, 56.0, 0.002)
    y = -1.8 * (1.0 - np.exp(-t / 5.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        out = measured_natural_frequency(y, 0.002)
    assert set(out) == {"omega_d", "omega_n", "zeta", "amplitude"}


def test_damped_sinusoid_fit_still_finds_the_oscillation():
    """The cap on the envelope's growth leaves a real fit alone: frequency and damping recovered."""
    t = np.arange(0.0, 40.0, 0.002)
    wd, s = 1.2, 0.05
    y = 0.3 + 0.2 * np.exp(-s * t) * np.cos(wd * t + 0.4) + np.random.default_rng(1).normal(0, 1e-3, t.size)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        out = measured_natural_frequency(y, 0.002)
    assert out["omega_d"] == pytest.approx(wd, rel=1e-3)
    assert out["zeta"] == pytest.approx(s / np.hypot(wd, s), rel=2e-2)
