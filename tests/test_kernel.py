"""The compiled loop (aero2sim.kernel) against its oracle, the numpy reference loop: bit for bit.

Every scenario kind runs through both engines and the logged signals and truth records must be
identical (``numpy.array_equal``); a run must give the same bytes alone, in a batch and over
workers. Short runs: the loop is the same at every step, and a 3 s run crosses the square
references' first switch, the faults' onsets and the pitch stop where a scenario has them.
"""

from __future__ import annotations

import numpy as np
import pytest

from aero2sim.control import LQRController, PDController
from aero2sim.errors import ParameterError
from aero2sim.faults import SensorFault
from aero2sim.params import HardwareParams
from aero2sim.plant import HardwarePlant
from aero2sim.scenarios import Scenario, random_scenarios
from aero2sim.simulation import simulate


def _same(a, b, tol: float = 0.0) -> None:
    """Records equal bit for bit (``tol = 0``) or within ``tol`` (absolute, SI units)."""
    assert a.names == b.names
    assert a.signals.shape == b.signals.shape
    close = np.abs(a.signals - b.signals) <= tol if tol else a.signals == b.signals
    bad = ~(close | (np.isnan(a.signals) & np.isnan(b.signals)))
    if bad.any():
        r, k, j = np.argwhere(bad)[0]
        pytest.fail(
            f"{bad.sum()} values differ; first: run {r}, sample {k}, {a.names[j]}: "
            f"{a.signals[r, k, j]!r} (compiled) vs {b.signals[r, k, j]!r} (numpy)"
        )
    assert set(a.truth) == set(b.truth)
    for key in b.truth:
        if tol:
            np.testing.assert_allclose(a.truth[key], b.truth[key], rtol=0, atol=tol, err_msg=key)
        else:
            assert np.array_equal(a.truth[key], b.truth[key]), key
    assert a.meta == b.meta and a.labels == b.labels


def _both(scenarios, tol: float = 0.0, **kw):
    a = simulate(scenarios, engine="compiled", **kw)
    b = simulate(scenarios, engine="numpy", **kw)
    _same(a, b, tol)
    return a


SC = dict(duration=3.0, pitch_half=1.0, yaw_half=1.5)

CASES = {
    "square+blades+variation": [Scenario(**SC, seed=1, blades=(1, 0), variation=0.1)],
    "steps+loe-abrupt": [Scenario(**SC, seed=2, reference="steps", gamma=(0.5, 0.2), onset=1.0)],
    "sine+loe-incipient": [Scenario(**SC, seed=3, reference="sine", gamma=(0.4, 0.0), profile="incipient", ramp=1)],
    "none+loe-intermittent": [
        Scenario(**SC, seed=4, reference="none", gamma=(0.3, 0.6), profile="intermittent", period=0.8, onset=0.5)
    ],
    "freedecay": [Scenario(**SC, seed=5, reference="freedecay")],
    "blades-adjacent-8": [Scenario(**SC, seed=6, blades=(8, 3), pattern="adjacent", break_fraction=0.9)],
    "gust": [Scenario(**SC, seed=7, gust=0.003)],
    "stick-slip": [Scenario(**SC, seed=8, rig={"static_yaw": 0.008, "static_pitch": 0.002})],
    "dahl": [Scenario(**SC, seed=9, rig={"presliding_pitch": 0.5, "presliding_yaw": 0.3})],
    "dahl-pitch+stick-yaw": [Scenario(**SC, seed=10, rig={"presliding_pitch": 0.5, "static_yaw": 0.008})],
    "dahl+stick-same-axis": [Scenario(**SC, seed=18, rig={"presliding_yaw": 0.3, "static_yaw": 0.008})],
    "reverse-thrust": [Scenario(**SC, seed=19, rig={"reverse_thrust0": 0.6, "reverse_thrust1": 0.45})],
    "pitch-stop": [Scenario(**SC, seed=11, reference="none", initial=(1.7, 0, 3.0, 0))],
    "sensor-faults-in-loop": [
        Scenario(
            **SC,
            seed=12,
            sensor_faults=[
                SensorFault("pitch", "outliers", 0.05, 0.5, rate=40.0),
                SensorFault("pitch", "bias", 0.02, 1.0),
                SensorFault("yaw", "stuck", onset=1.2),
                SensorFault("pitch_rate", "drift", 0.1, 0.7),
                SensorFault("yaw_rate", "outliers", 0.3, 0.0, rate=25.0),
            ],
        )
    ],
    "sensor-faults-logged": [
        Scenario(**SC, seed=13, sensor_faults=[SensorFault("accel_z", "bias", 0.5), SensorFault("speed0", "stuck")])
    ],
    "mixed-batch": [
        Scenario(**SC, seed=14),
        Scenario(**SC, seed=15, rig={"static_yaw": 0.008}, gust=0.002),
        Scenario(**SC, seed=16, rig={"presliding_yaw": 0.4}, reference="freedecay"),
        Scenario(**SC, seed=17, noise=0.0, blades=(0, 2), sensor_faults=[SensorFault("yaw", "outliers", 0.1)]),
    ],
}


#: cases with Dahl friction: its exact advance calls exp, and numpy's (SIMD) exp and the libm exp the kernel
#: calls may differ in the last bit (measured: 4.6 % of arguments in [-10, 0]); that reaches the Dahl state
#: only, ~1e-16 of it, so these are held to 1e-12 (they come out identical today)
DAHL = {"dahl", "dahl-pitch+stick-yaw", "dahl+stick-same-axis", "mixed-batch"}


@pytest.mark.parametrize("case", list(CASES))
def test_kernel_equals_reference_hardware(case):
    _both(CASES[case], tol=1e-12 if case in DAHL else 0.0)


@pytest.mark.parametrize("controller", ["lqi", "lqr", "lqr_ff", "pd", "off"])
@pytest.mark.parametrize("model", ["hardware", "paper", "table1"])
def test_kernel_equals_reference_every_controller_and_plant(controller, model):
    scs = [Scenario(**SC, seed=20, variation=0.1, blades=(1, 0)), Scenario(**SC, seed=21, reference="freedecay")]
    _both(scs, model=model, controller=controller)


@pytest.mark.parametrize("kw", [{"n_sub": 3}, {"saturate": False}, {"rate": 250.0}])
def test_kernel_equals_reference_options(kw):
    _both([Scenario(**SC, seed=30, blades=(2, 1), gamma=(0.2, 0.0), onset=1.0)], **kw)


def test_kernel_controller_objects_and_calibrated_params():
    p = HardwareParams(Jr=2.2e-5, coulomb_yaw=2e-4, tach_cutoff=8.0)
    _both([Scenario(**SC, seed=31)], params=p, controller=LQRController("lqi", v_max=12.0))
    _both([Scenario(**SC, seed=32)], controller=PDController(kp=(80.0, 30.0), kd=(60.0, 20.0), v_max=None))


def test_random_set_and_a_run_alone_in_a_batch_and_over_workers():
    scs = random_scenarios(6, seed=3, duration=2.0)
    whole = _both(scs)
    alone = simulate(scs[4:5], engine="compiled")
    assert np.array_equal(alone.signals[0], whole.signals[4])
    split = simulate(scs, engine="compiled", workers=2)
    assert np.array_equal(split.signals, whole.signals)
    for key in whole.truth:
        assert np.array_equal(split.truth[key], whole.truth[key]), key


def test_reverse_thrust_is_exercised():
    """The reverse-thrust case drives both rotors backwards, and the ratio changes the run (so the case above
    compares the kernel's reversed thrust, not a symmetric one)."""
    sc = CASES["reverse-thrust"][0]
    rev = simulate([sc], engine="compiled")
    assert (rev.truth["speed"][0] < -1.0).any(axis=0).all()
    sym = simulate([sc.replace(rig={})], engine="compiled")
    assert not np.array_equal(rev.signals, sym.signals)


def test_stick_slip_is_per_run_in_a_mixed_batch():
    """A run keeps its own friction law whatever the other runs of its batch have (numpy and compiled)."""
    plain, sticky = Scenario(**SC, seed=40), Scenario(**SC, seed=41, rig={"static_yaw": 0.008})
    for engine in ("numpy", "compiled"):
        alone = simulate([plain], engine=engine)
        mixed = simulate([plain, sticky], engine=engine)
        assert np.array_equal(alone.signals[0], mixed.signals[0]), engine


def test_stick_slip_mixed_plant_matches_single_plants():
    p0, p1 = HardwareParams(), HardwareParams(static_yaw=0.008)
    V, gam = np.array([[6.0, 3.0]]), np.zeros((1, 2))
    both, singles = HardwarePlant([p0, p1]), [HardwarePlant([p0]), HardwarePlant([p1])]
    for _ in range(200):
        both.step(np.repeat(V, 2, 0), np.zeros((2, 2)))
        for s in singles:
            s.step(V, gam)
    assert np.array_equal(both.states, np.concatenate([s.states for s in singles]))


def test_engine_choice_and_refusals():
    sc = [Scenario(duration=0.2, seed=0)]

    class Custom(LQRController):  # a subclass may change step(): the kernel does not guess
        pass

    with pytest.raises(ParameterError, match="engine"):
        simulate(sc, engine="fast")
    with pytest.raises(ParameterError, match="cannot run this batch.*Custom"):
        simulate(sc, engine="compiled", controller=Custom("lqi"))
    # auto falls back to the numpy loop where the kernel cannot run, with the same result as numpy
    a = simulate(sc, controller=Custom("lqi"))
    b = simulate(sc, engine="numpy", controller=LQRController("lqi"))
    assert np.array_equal(a.signals, b.signals)
