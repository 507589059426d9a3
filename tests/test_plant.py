"""Physics of the two plants: discretisation, steady states, consistency with the paper's gains."""

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from aero2sim.faults import BladeBreakEffects, blade_break_effects
from aero2sim.linear import table1_matrices, zoh
from aero2sim.params import PUBLISHED_A, PUBLISHED_B, TABLE1, HardwareParams
from aero2sim.plant import HardwarePlant, PaperPlant


def test_zoh_matches_python_control():
    Ad, Bd = zoh(PUBLISHED_A, PUBLISHED_B, 0.002)
    sd = ct.c2d(ct.ss(PUBLISHED_A, PUBLISHED_B, np.eye(4), 0), 0.002, method="zoh")
    assert_allclose(Ad, sd.A, atol=1e-12)
    assert_allclose(Bd, sd.B, atol=1e-12)


def test_paper_plant_applies_loss_of_effectiveness_to_the_input():
    a, b = PaperPlant(1), PaperPlant(1)
    u = np.array([[5.0, -3.0]])
    a.step(u, np.array([[0.4, 0.4]]))
    b.step(0.6 * u, np.zeros((1, 2)))
    assert_allclose(a.x, b.x)


def test_table1_matrices_follow_eq1_eq2():
    A, B, _ = table1_matrices()
    t = TABLE1
    assert A[2, 0] == pytest.approx(-t.Ksp / t.Jp)
    assert B[3, 0] == pytest.approx(t.Kyp * t.Dt / t.Jy)  # Jy, not the Jp printed in eq. 2
    # FACTS.md: published vs derived
    assert A[2, 0] == pytest.approx(-0.321, abs=1e-3) and A[2, 2] == pytest.approx(-0.086, abs=1e-3)


def _settle(plant, V, steps=40000):
    g = np.zeros_like(V)
    for _ in range(steps):
        plant.step(V, g)
    return plant


def test_steady_speed_is_an_equilibrium_of_the_motor():
    p = HardwareParams()
    pl = HardwarePlant([p])
    V = np.array([[8.0, 5.0]])
    om = np.array([[p.steady_speed(8.0), p.steady_speed(5.0)]])
    _, dom = pl.derivatives(np.zeros((1, 2)), np.zeros((1, 2)), om, np.zeros((1, 2)), V, np.zeros((1, 2)))
    assert_allclose(dom, 0, atol=1e-9)


def test_thrust_matches_paper_gain_at_operating_voltage():
    """At v_op the hardware plant makes exactly the paper's torque Kpp Dt V (secant match)."""
    p = HardwareParams(residual_imbalance=0.0, coulomb_pitch=0.0, coulomb_yaw=0.0)
    pl = HardwarePlant([p])
    om = np.array([[p.omega_op, 0.0]])
    dw, _ = pl.derivatives(
        np.zeros((1, 2)), np.zeros((1, 2)), om, np.zeros((1, 2)), np.array([[p.v_op, 0.0]]), np.zeros((1, 2))
    )
    assert dw[0, 0] * p.Jp == pytest.approx(p.Kpp * p.Dt * p.v_op, rel=1e-9)
    assert dw[0, 1] * p.Jy == pytest.approx(p.Kyp * p.Dt * p.v_op, rel=1e-9)


@pytest.mark.slow
def test_open_loop_pitch_balances_gravity_stiffness():
    """Constant 8 V on motor0: Ksp sin(pitch) = Kpp Dt 8 (the paper's gains; the real rig shows ~0.57 rad)."""
    p = HardwareParams(residual_imbalance=0.0)
    pl = _settle(HardwarePlant([p], n_sub=1), np.array([[8.0, 0.0]]), steps=60000)
    expected = np.arcsin(p.Kpp * p.Dt * 8.0 / p.Ksp)
    assert pl.q[0, 0] == pytest.approx(expected, abs=0.03)  # Coulomb friction band
    assert pl.om[0, 0] == pytest.approx(p.steady_speed(8.0), rel=1e-6)


def test_free_decay_frequency_is_sqrt_ksp_over_jp():
    p = HardwareParams(coulomb_pitch=0.0, coulomb_yaw=0.0, residual_imbalance=0.0)
    pl = HardwarePlant([p], n_sub=1)
    pl.set_state([0.05, 0, 0, 0])
    q = []
    for _ in range(15000):
        pl.step(np.zeros((1, 2)), np.zeros((1, 2)))
        q.append(pl.q[0, 0])
    q = np.array(q)
    crossings = np.flatnonzero((q[:-1] > 0) & (q[1:] <= 0))
    period = np.mean(np.diff(crossings)) * 0.002
    wd = 2 * np.pi / period
    wn, zeta = np.sqrt(p.Ksp / p.Jp), p.Dp / (2 * np.sqrt(p.Ksp * p.Jp))
    assert wd == pytest.approx(wn * np.sqrt(1 - zeta**2), rel=0.01)


@pytest.mark.slow
def test_substeps_converge():
    p = HardwareParams()
    brk = [(blade_break_effects([0], 0.6, p), BladeBreakEffects())]
    runs = []
    for n_sub in (1, 16):
        pl = HardwarePlant([p], brk, n_sub=n_sub)
        V = np.array([[10.0, 4.0]])
        for _ in range(2000):
            pl.step(V, np.zeros((1, 2)))
        runs.append(np.concatenate([pl.q, pl.w, pl.om], 1))
    assert_allclose(runs[0], runs[1], rtol=2e-3, atol=2e-4)


def test_mass_loss_lowers_inertia_and_tilts():
    p = HardwareParams()
    e = blade_break_effects(np.arange(8), 0.5, p)
    pl = HardwarePlant([p, p], [(BladeBreakEffects(), BladeBreakEffects()), (e, BladeBreakEffects())])
    assert pl.J[1, 0] < pl.J[0, 0]
    assert pl.grav_offset[1] > 0 and pl.grav_offset[0] == 0


def test_pitch_stop():
    p = HardwareParams()
    pl = _settle(HardwarePlant([p], n_sub=1), np.array([[24.0, 0.0]]), steps=5000)
    assert pl.q[0, 0] == pytest.approx(p.pitch_limit)
    assert pl.w[0, 0] == 0.0


def test_current_limit():
    p = HardwareParams()
    pl = HardwarePlant([p])
    z = np.zeros((1, 2))
    _, current, _ = pl.record_signals(z, z, np.array([[-300.0, 0.0]]), z, np.array([[24.0, 0.0]]), z)
    assert current[0, 0] == pytest.approx(p.i_max)


def _ring_down(p, x0, steps=20000):
    pl = HardwarePlant([p])
    pl.set_state([x0, 0, 0, 0])
    q = np.empty(steps)
    for k in range(steps):
        pl.step(np.zeros((1, 2)), np.zeros((1, 2)))
        q[k] = pl.q[0, 0]
    return q


def _frequency(q, dt=0.002):
    q = q - q[q.size // 2 :].mean()  # about the centre it settles to
    c = np.flatnonzero((q[:-1] > 0) & (q[1:] <= 0))
    return 2 * np.pi / (np.mean(np.diff(c)) * dt) if c.size > 2 else np.nan


@pytest.mark.slow
def test_dahl_presliding_raises_small_amplitude_frequency():
    """Pre-sliding friction acts as a spring for small motion: the free oscillation gets faster as it
    decays (as the real rig of shared/real does), while plain Coulomb friction keeps one frequency."""
    base = HardwareParams(residual_imbalance=0.0, coulomb_pitch=5e-5, Dp=0.0005)
    sig = base.replace(presliding_pitch=0.02)
    f_big = _frequency(_ring_down(sig, 0.2, 30000))
    f_small = _frequency(_ring_down(sig, 0.004, 15000))
    f_coulomb = _frequency(_ring_down(base, 0.2, 30000))
    wn = np.sqrt(base.Ksp / base.Jp)
    assert f_big == pytest.approx(wn, rel=0.05)  # sliding: the gravity spring alone
    assert f_small > 1.3 * f_big  # pre-sliding: gravity + friction spring
    assert f_small == pytest.approx(np.sqrt((base.Ksp + 0.02) / base.Jp), rel=0.1)
    assert f_coulomb == pytest.approx(wn, rel=0.1)


def test_dahl_friction_is_coulomb_when_sliding():
    p = HardwareParams(presliding_pitch=0.05, coulomb_pitch=1e-4)
    pl = HardwarePlant([p])
    pl.set_state([0, 0, 0.5, 0])
    for _ in range(50):
        pl.z = pl._dahl(pl.z, pl.w, 0.002)
    assert pl.z[0, 0] * p.presliding_pitch == pytest.approx(p.coulomb_pitch, rel=1e-6)
