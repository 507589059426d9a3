"""The broken blade's index from the 1P imbalance, and the blade count the drag and imbalance imply."""

from __future__ import annotations

import numpy as np
import pytest

from aero2sim.design import DesignedRun
from aero2sim.faults import blade_break_effects, broken_blade_indices
from aero2sim.params import HardwareParams
from aero2sim.scenarios import Scenario
from pipeline.features._filters import zero_phase
from pipeline.features.blade_count import implied_blades
from pipeline.features.targets import blade_index
from pipeline.features.vibration import (
    ROTOR_PLANES,
    fit_coefficient,
    imbalance_blade,
    plane_factors,
    rotor_imbalance,
    synchronous_regressors,
)
from pipeline.simulation import simulate_design

P = HardwareParams()


@pytest.fixture(scope="module")
def single_breaks():
    """One blade at 0.6 span on each rotor in turn, blade 3 / 6 at the encoder zero, no residual imbalance."""
    design = [
        DesignedRun(
            Scenario(duration=12.0, blades=b, break_fraction=0.6, seed=5 + i, rig={"residual_imbalance": 0.0}),
            "lqi",
            (3, 6),
            "propeller",
        )
        for i, b in enumerate([(1, 0), (0, 1)])
    ]
    return simulate_design(design)


def _coefficients(run, m):
    fs = float(run.meta.sample_rate)
    c, s, turned = synchronous_regressors(run.data[f"angle{m}"].to_numpy(float), run.data[f"speed{m}"].to_numpy(float))
    return {
        a: fit_coefficient(c, s, turned, zero_phase(run.data[a].to_numpy(float), "highpass", 2.0, fs))
        for a in ("accel_x", "accel_y", "accel_z")
    }


@pytest.mark.parametrize("m", [0, 1])
def test_imbalance_points_opposite_the_broken_blade_on_both_rotors(single_breaks, m):
    run = single_breaks[m]
    b = blade_index(run, m)
    assert b == (0 + (3, 6)[m]) % 8
    coef = _coefficients(run, m)
    U = rotor_imbalance(coef, m, P)
    err = np.rad2deg(np.angle(U * np.exp(-1j * (2 * np.pi * b / 8 + np.pi))))
    assert abs(err) < 3.0
    assert imbalance_blade(U) == b
    # the size is the break's (no residual imbalance here) within a few per cent
    want = abs(blade_break_effects([0], 0.6, P).imbalance)
    assert abs(U) == pytest.approx(want, rel=0.06)


def test_the_body_rotation_term_is_what_turned_rotor1s_estimate(single_breaks):
    """Without the pitch rotation that rotor 1's force drives, its accel_x estimate is ~21 deg off (half a blade)."""
    run, m = single_breaks[1], 1
    b = blade_index(run, m)
    coef = _coefficients(run, m)
    turn = np.exp(-1j * (2 * np.pi * b / 8 + np.pi))
    bare = np.rad2deg(np.angle(coef["accel_x"] / ROTOR_PLANES[1]["accel_x"] * turn))
    full = np.rad2deg(np.angle(coef["accel_x"] / plane_factors(1, P)["accel_x"] * turn))
    kappa = P.body_mass / P.structural_gain
    assert bare == pytest.approx(np.rad2deg(np.arctan(kappa * P.Dt * P.imu_offset[2] / P.Jp)), abs=3.0)
    assert abs(full) < 3.0


def test_plane_factors_reduce_to_the_bare_force_with_the_imu_at_the_pivot():
    p = P.replace(imu_offset=(0.0, 0.0, 0.0))
    for m in (0, 1):
        for k, f in ROTOR_PLANES[m].items():
            assert plane_factors(m, p)[k] == pytest.approx(f)


def _observed(blades, pattern, fraction, c=1.0):
    """Drag over nominal and |U| of a rotor with ``blades`` broken (no residual, rig drag factor ``c``)."""
    e = blade_break_effects(broken_blade_indices(blades, pattern), fraction, P)
    return c * e.drag_retention, abs(e.imbalance)


@pytest.mark.parametrize(
    "case",
    [
        ((1, "adjacent", 0.9), (0, "spread", 0.0)),  # one blade nearly gone...
        ((2, "adjacent", 0.8), (0, "spread", 0.0)),  # ... two: almost twice the drag and the imbalance
        ((0, "spread", 0.0), (2, "spread", 0.8)),  # symmetric: no imbalance, drag alone
        ((3, "adjacent", 0.3), (2, "adjacent", 0.5)),
        ((0, "spread", 0.0), (0, "spread", 0.0)),
    ],
)
def test_implied_blades_recovers_the_count_of_noiseless_breaks(case):
    obs = [_observed(*r, c=1.05) for r in case]
    drag = np.array([[o[0] for o in obs]])
    imb = np.array([[o[1] for o in obs]])
    assert implied_blades(drag, imb)[0].tolist() == [float(r[0]) for r in case]


def test_implied_blades_is_nan_without_a_drag_and_uses_the_drag_alone_without_the_imu():
    out = implied_blades(np.array([[np.nan, 1.0], [_observed(2, "spread", 0.8)[0], 1.0]]), np.full((2, 2), np.nan))
    assert np.isnan(out[0]).all()
    assert out[1].tolist() == [2.0, 0.0]
