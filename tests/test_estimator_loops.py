"""The compiled slow-stage window (aero2sim.kernel.estimator_loops) against the numpy formula it replaced,
and the diagnosis it feeds against the same diagnosis with the numpy formula: within 1e-9 relative."""

import numpy as np
import pytest

from aero2sim.estimation import AugmentedKalmanFilter
from aero2sim.kernel.estimator_loops import windowed_least_squares
from aero2sim.scenarios import Scenario
from aero2sim.simulation import simulate


def _numpy_window(SU, Ur, rr, w, win, last, prior):
    """The slow stage's window as run_two_stage computed it before it was compiled."""
    n, T, _, p = SU.shape
    SUt = np.swapaxes(SU, -1, -2)
    wv = w[..., None]
    Mw = np.matmul(SUt[:, :last], Ur[:, :last]) * (wv[:, :last, :, None] * win[None, :last, None, None])
    bw = np.matmul(SUt[:, :last], rr[:, :last, :, None])[..., 0] * (wv[:, :last] * win[None, :last, None])
    Ls = prior + np.cumsum(Mw, axis=1)
    th = np.empty((n, T, p))
    th[:, :last] = np.linalg.solve(Ls, np.cumsum(bw, axis=1)[..., None])[..., 0]
    th[:, last:] = th[:, last - 1 : last]
    return th


@pytest.mark.parametrize("last", [1, 250, 400])
def test_window_equals_numpy_formula(last):
    rng = np.random.default_rng(0)
    n, T, m, p = 2, 400, 4, 7
    SU, Ur = rng.standard_normal((n, T, m, p)), rng.standard_normal((n, T, m, p))
    rr = rng.standard_normal((n, T, m))
    w = (rng.random((n, T)) > 0.3).astype(float)  # gated samples add nothing
    win = np.arange(T) < 300
    A = rng.standard_normal((p, p))
    prior = A @ A.T + p * np.eye(p)
    th = np.empty((n, T, p))
    windowed_least_squares(SU, Ur, rr, w, win, last, prior, th)
    np.testing.assert_allclose(th, _numpy_window(SU, Ur, rr, w, win, last, prior), rtol=1e-11, atol=1e-13)


def test_estimate_with_a_baseline_window_is_unchanged(monkeypatch):
    """A hardware-model estimate with a baseline window (the slow stage in the window) over a faulty run: every
    output within 1e-9 of the same pass with the numpy window."""
    sim = simulate([Scenario(duration=12.0, seed=3, blades=(1, 0), onset=6.0)])
    u, y = sim.signals[0][:, 6:8], sim.signals[0][:, :4]
    est = AugmentedKalmanFilter.for_model("hardware", None, dt=1 / sim.sample_rate, baseline=(0.0, 5.0))
    fast = est.run(u, y)

    calls = []

    def numpy_window(SU, Ur, rr, w, win, last, prior, th):
        calls.append(last)
        th[:] = _numpy_window(SU, Ur, rr, w, win, last, prior)

    monkeypatch.setattr("aero2sim.kernel.estimator_loops.windowed_least_squares", numpy_window)
    slow = est.run(u, y)
    assert calls  # the numpy formula ran
    for name in ("gamma_raw", "gamma_std", "state_hat", "innovation", "extras", "baseline"):
        a, b = getattr(fast, name), getattr(slow, name)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.abs(b).max(), err_msg=name)
