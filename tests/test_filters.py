"""The compiled recursive filters are scipy.signal.lfilter bit for bit (aero2sim.kernel.filters)."""

import numpy as np
import pytest
from scipy.signal import lfilter as scipy_lfilter

from aero2sim.kernel.filters import lfilter

CASES = [
    ([1.0], [1.0, -0.97]),  # the forgetting sum and a real mode
    ([1.0], [1.0, -1.9, 0.95]),  # a complex pair in real arithmetic
    ([0.03], [1.0, -0.97]),  # the rotor lag
    ([1.0, 0.5], [1.0, -0.3, 0.2]),
    ([1.0], [2.0, -0.5]),  # normalised by a[0]
    ([2.0], [1.0]),  # no pole
]


@pytest.mark.parametrize("b, a", CASES)
@pytest.mark.parametrize("axis", [0, 1, -1])
def test_same_bits_as_scipy(b, a, axis):
    x = np.random.default_rng(0).standard_normal((3, 400, 4, 2))
    x[1, 7] = 0.0  # signed zeros and exact zeros pass through the same operations
    x[2, 9] = -0.0
    assert np.array_equal(lfilter(b, a, x, axis=axis), scipy_lfilter(b, a, x, axis=axis))


@pytest.mark.parametrize("b, a", CASES[:4])
@pytest.mark.parametrize("axis", [0, 1, 3])
def test_initial_and_final_delays(b, a, axis):
    rng = np.random.default_rng(1)
    x = rng.standard_normal((3, 300, 4, 2))
    shape = list(x.shape)
    shape[axis] = len(a) - 1
    zi = rng.standard_normal(shape)
    y, zf = lfilter(b, a, x, axis=axis, zi=zi)
    y_ref, zf_ref = scipy_lfilter(b, a, x, axis=axis, zi=zi)
    assert np.array_equal(y, y_ref) and np.array_equal(zf, zf_ref)
    # filtering in two halves with the delays carried over is filtering the whole
    half = x.shape[axis] // 2
    first, second = np.split(x, [half], axis=axis)
    y1, z1 = lfilter(b, a, first, axis=axis, zi=zi)
    y2, _ = lfilter(b, a, second, axis=axis, zi=z1)
    assert np.array_equal(np.concatenate([y1, y2], axis=axis), y_ref)


def test_one_dimensional_and_empty():
    x = np.random.default_rng(2).standard_normal(500)
    assert np.array_equal(lfilter([1.0], [1.0, -0.5], x), scipy_lfilter([1.0], [1.0, -0.5], x))
    assert lfilter([1.0], [1.0, -0.5], np.zeros((2, 0, 3)), axis=1).shape == (2, 0, 3)


def test_refuses_higher_orders():
    with pytest.raises(ValueError, match="two poles"):
        lfilter([1.0], [1.0, 0.1, 0.1, 0.1], np.ones(5))
    with pytest.raises(ValueError, match="zeros"):
        lfilter([1.0, 1.0, 1.0], [1.0, 0.5], np.ones(5))


@pytest.mark.parametrize("shape", [(500,), (800, 3), (301, 2, 2)])
@pytest.mark.parametrize("window, order, deriv", [(101, 3, 1), (101, 3, 2), (11, 2, 0), (51, 4, 3), (7, 2, 3)])
def test_savgol_same_bits_as_scipy(shape, window, order, deriv):
    from scipy.signal import savgol_filter as scipy_savgol

    from aero2sim.identification._savgol import savgol_filter

    x = np.random.default_rng(3).standard_normal(shape).cumsum(0)
    for dt in (0.002, 1.0):
        ours = savgol_filter(x, window, order, deriv=deriv, delta=dt)
        assert np.array_equal(ours, scipy_savgol(x, window, order, deriv=deriv, delta=dt, axis=0))


def test_savgol_refuses_even_or_long_windows():
    from aero2sim.identification._savgol import savgol_filter

    with pytest.raises(ValueError, match="odd"):
        savgol_filter(np.ones(50), 10, 2)
    with pytest.raises(ValueError, match="at most 50"):
        savgol_filter(np.ones(50), 51, 2)


def test_compiled_modal_filters_are_lfilter_bit_for_bit():
    """ModalForm.solve (the modes' filters compiled, in place) against solve_numpy (lfilter per mode) on a
    matrix with real modes and a complex pair, and on the hardware estimator's own first stage."""
    import numpy as np

    from aero2sim.estimation import AugmentedKalmanFilter
    from aero2sim.estimation._modal import ModalForm

    rng = np.random.default_rng(5)
    W = rng.standard_normal((4, 4))
    D = np.zeros((4, 4))
    D[:2, :2] = [[0.97, -0.02], [0.02, 0.97]]  # a complex pair 0.97 +- 0.02j
    D[2, 2], D[3, 3] = 0.9, -0.5  # two real modes
    F = W @ D @ np.linalg.inv(W)
    mu_f, W_f = np.linalg.eig(F)
    forms = [ModalForm.from_eig(mu_f, W_f, np.linalg.inv(W_f))]
    forms.append(AugmentedKalmanFilter.for_model("hardware", dt=0.002, baseline=(0.0, 5.0)).design_.modal)
    assert {kind for kind, _, _ in forms[0].blocks} == {"real", "pair"}
    for form in forms:
        for shape in [(2, 3000, 4, 5), (1, 1, 4, 2), (1, 4000, 4, 1)]:
            h = rng.standard_normal(shape)
            assert np.array_equal(form.solve(h), form.solve_numpy(h))
