"""Blade-break physics, LOE profiles and sensor faults."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from aero2sim.errors import ParameterError
from aero2sim.faults import SensorFault, blade_break_effects, broken_blade_indices, loe_profile
from aero2sim.params import HardwareParams


@pytest.mark.parametrize("n,expected", [(1, [0]), (2, [0, 4]), (4, [0, 2, 4, 6]), (3, [0, 3, 5]), (8, list(range(8)))])
def test_spread_pattern(n, expected):
    assert broken_blade_indices(n, "spread").tolist() == expected


def test_adjacent_pattern():
    assert broken_blade_indices(3, "adjacent").tolist() == [0, 1, 2]


@pytest.mark.parametrize("n", [2, 4, 8])
def test_symmetric_sets_cancel_1p(n):
    e = blade_break_effects(broken_blade_indices(n, "spread"), 0.5)
    assert abs(e.imbalance) < 1e-15
    assert abs(e.hub_moment_arm) < 1e-15
    assert e.gamma > 0


@pytest.mark.parametrize("blades", [[0], [0, 1], [0, 1, 2]])
def test_asymmetric_sets_make_1p(blades):
    e = blade_break_effects(blades, 0.5)
    assert abs(e.imbalance) > 1e-6
    assert abs(e.hub_moment_arm) > 1e-4


def test_imbalance_formula_one_blade():
    p = HardwareParams()
    f = 0.4
    e = blade_break_effects([0], f, p)
    r_cut = p.rotor_radius - f * (p.rotor_radius - p.hub_radius)
    assert abs(e.imbalance) == pytest.approx(f * p.blade_mass * 0.5 * (r_cut + p.rotor_radius))
    assert e.mass_removed == pytest.approx(f * p.blade_mass)


def test_thrust_retention_cube_law():
    p = HardwareParams(hub_radius=0.0)
    e = blade_break_effects(np.arange(8), 0.5, p)
    assert e.thrust_retention == pytest.approx(0.5**3)
    assert e.drag_retention == pytest.approx(0.5**4)


def test_all_blades_gone_is_total_loss():
    e = blade_break_effects(np.arange(8), 1.0)
    assert e.thrust_retention == pytest.approx(0.0, abs=1e-12)
    assert e.gamma == pytest.approx(1.0)


def test_gamma_grows_with_damage_and_speed_rise_compensates():
    g = [blade_break_effects(broken_blade_indices(n), 0.5).gamma for n in (1, 2, 4, 8)]
    assert np.all(np.diff(g) > 0)
    e = blade_break_effects(broken_blade_indices(4), 0.5)
    # the lighter rotor spins faster, so thrust loss at equal voltage is less than at equal speed
    assert e.gamma < 1 - e.thrust_retention


def test_no_break_is_healthy():
    e = blade_break_effects([], 0.5)
    assert e.gamma == 0 and e.imbalance == 0


def test_bad_blade_indices():
    with pytest.raises(ParameterError, match="distinct"):
        blade_break_effects([0, 0], 0.5)
    with pytest.raises(ParameterError, match="0-8"):
        broken_blade_indices(9)


def test_loe_profiles():
    t = np.arange(0, 20, 0.5)
    assert_allclose(loe_profile(t, 5.0, "abrupt"), (t >= 5).astype(float))
    ramp = loe_profile(t, 5.0, "incipient", ramp=4.0)
    assert ramp[t == 7.0][0] == pytest.approx(0.5) and ramp[-1] == 1.0 and ramp[t == 4.5][0] == 0
    inter = loe_profile(t, 5.0, "intermittent", period=4.0, duty=0.5)
    assert inter[t == 5.0][0] == 1 and inter[t == 7.5][0] == 0 and inter[t == 9.0][0] == 1
    with pytest.raises(ParameterError, match="profile"):
        loe_profile(t, 0, "sudden")


def test_sensor_faults():
    t = np.arange(0, 10, 0.01)
    x = np.sin(t)
    assert_allclose(SensorFault("pitch", "bias", 0.1, 5).apply(x, t)[t >= 5], x[t >= 5] + 0.1)
    d = SensorFault("pitch", "drift", 0.1, 5).apply(x, t)
    assert d[-1] - x[-1] == pytest.approx(0.1 * (t[-1] - 5))
    s = SensorFault("pitch", "stuck", 0, 5).apply(x, t)
    assert np.all(s[t >= 5] == s[np.argmax(t >= 5)])
    o = SensorFault("pitch", "outliers", 1.0, 0, rate=10).apply(x, t, np.random.default_rng(1))
    n_out = np.sum(np.abs(o - x) > 0.5)
    assert 50 < n_out < 150  # about rate * duration = 100
    with pytest.raises(ParameterError):
        SensorFault("pitch", "glitch")


@pytest.mark.parametrize("pattern", ["spread", "adjacent"])
def test_all_blades_broken_keeps_the_rotor_inertia_positive_and_the_run_finite(pattern):
    """Eight blades cut at 98 %: the blades' inertia is bounded by the propeller's share of Jr
    (unscaled, the priors gave Jr <= 0 and NaN within 0.1 s)."""
    from dataclasses import replace as dc_replace

    from aero2sim.params import MOTOR_ARMATURE_INERTIA
    from aero2sim.scenarios import Scenario
    from aero2sim.simulation import simulate

    p = HardwareParams()
    e = blade_break_effects(range(8), 0.98, p)
    assert p.Jr - e.inertia_removed >= MOTOR_ARMATURE_INERTIA * (1 - 1e-9)
    sc = [
        Scenario(duration=2.0, blades=(8, 7), break_fraction=0.98, pattern=pattern, seed=1),
        Scenario(duration=2.0, blades=(0, 8), break_fraction=1.0, pattern=pattern, seed=2),
    ]
    res = simulate([dc_replace(s, reference="square") for s in sc])
    assert np.isfinite(np.asarray(res.signals)).all()
