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


def _numpy_mv(A, v):
    """``_recursions.mv``'s numpy form (the sums in the order the compiled loop keeps)."""
    out = A[..., :, 0] * v[..., 0:1]
    for j in range(1, A.shape[-1]):
        out += A[..., :, j] * v[..., j : j + 1]
    return out


@pytest.mark.parametrize("shape", [(1, 3000, 4, 21), (2, 2500, 4, 2), (1, 5000, 2, 2)])
def test_compiled_matvec_is_the_numpy_sum_bit_for_bit(shape):
    from aero2sim.estimation._recursions import mv

    rng = np.random.default_rng(1)
    A, v = rng.standard_normal(shape), rng.standard_normal(shape[:2] + shape[3:])
    strided = np.moveaxis(np.moveaxis(A, 2, 0).copy(), 0, 2)  # the same values, not contiguous
    assert np.array_equal(mv(A, v), _numpy_mv(A, v))
    assert np.array_equal(mv(strided, v), _numpy_mv(A, v))


def test_axis_weights_without_a_pass_are_the_pass_ones():
    """auto_window's stick gate taken without the filter's pass: the pass's axis_weight, bit for bit."""
    from aero2sim.estimation._offline import axis_weights

    sim = simulate([Scenario(duration=8.0, seed=2, blades=(1, 0))])
    u, y = sim.signals[0][:, 6:8], sim.signals[0][:, :4]
    est = AugmentedKalmanFilter.for_model("hardware", None, dt=1 / sim.sample_rate, rotor_inertia=(2.0, 1.0))
    aw = axis_weights(est, u[None], y[None])[0]
    assert np.array_equal(aw, est.run(u, y).axis_weight)
    assert (aw == 0).any() and (aw == 1).any()  # the gate closed somewhere and opened elsewhere


def test_the_reference_is_the_same_on_threads_and_alone(monkeypatch):
    """The healthy reference's independent passes on 2 threads give what they give one after the other."""
    from aero2sim.estimation import reference

    sim = simulate([Scenario(duration=16.0, seed=4, variation=0.1)])
    u, y = sim.signals[0][:, 6:8], sim.signals[0][:, :4]
    dt = 1 / sim.sample_rate
    fits = {}
    for threads in (1, 2):
        monkeypatch.setattr(reference, "THREADS", threads)
        fits[threads] = reference.fit_reference(u, y, dt, reverse_grid=(1.0, 0.5))
    assert fits[1] == fits[2]
    assert fits[1].spread[0] is not None
