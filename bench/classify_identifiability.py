"""How small a fault the logged signals can tell from the rig's own parameter variation.

A design varies every rig: each of ``aero2sim.scenarios.VARIED_FIELDS`` is scaled by
``1 + v U(-1, 1)`` (v = 0.10 training, 0.15 held out). A loss of effectiveness gamma on motor m
scales that rotor's thrust by ``1 - gamma``; a rig whose thrust gain is a few per cent low looks the
same to any feature that compares the rotor with the *nominal* rig. This script draws rigs as the
simulator does and prints, per signal set, the smallest fault that stays separable from every
healthy rig but ``alpha`` of them (no false alarm in ``1/alpha`` healthy logs) while ``1 - beta`` of the
faulty rigs are found:

* gamma, static (the fault is there from the log's start): the direct-gain estimate of the torque
  balance is ``(1 - gamma) f`` with ``f = (K_direct/J)`` of the rig over nominal (``motor``/``full``:
  rotor speed logged) and times the squared speed factor of the nominal motor model
  ``(Omega(km, Rm, c) / Omega_nom)^2`` (``state``: speed modelled from the command). Separable where
  ``(1 - gamma) q_{1-beta}(f) < q_alpha(f)``, i.e. ``gamma_min = 1 - q_alpha(f) / q_{1-beta}(f)``;
* gamma, within-log (onset inside the log): before and after on the same rig, every factor cancels;
  bounded by estimation noise (measured: the healthy spread of the whole-log vs window estimates);
* blades: a single-motor break is seen in the ratio motor0/motor1 of the drag, inertia and
  imbalance -- ``km``, ``Rm``, ``Jr`` and the drag are one constant per rig, so the ratio cancels the
  variation; a break on both motors alike (the paper's 2+2) leaves only the absolute drag, against
  ``1 +- v``; the single-blade imbalance against the residual imbalance range.

It also prints the overlap of blade counts and break fractions in the drag (a count is identified
only jointly with its fraction). Run: ``python bench/classify_identifiability.py`` (a few seconds).
"""

from __future__ import annotations

import numpy as np

from aero2sim.design import HELDOUT_SPEC, TRAIN_SPEC
from aero2sim.faults import blade_break_effects, broken_blade_indices
from aero2sim.params import HardwareParams

ALPHA, BETA, N = 0.005, 0.05, 200_000


def gain_factors(v: float, rng: np.random.Generator, source: str) -> np.ndarray:
    """Apparent direct thrust gain over nominal of one motor on ``N`` healthy rigs (motor0: Kpp / Jp)."""
    u = lambda: 1.0 + v * rng.uniform(-1.0, 1.0, N)  # noqa: E731
    f = u() / u()  # K_direct / J
    if source == "state":  # speed from the nominal motor model: thrust ~ Omega^2, Omega(km, Rm, drag)
        p = HardwareParams()
        km, rm, c = p.km * u(), p.Rm * u(), p.motor_drag * u()
        from aero2sim.motor import steady_speed

        om = steady_speed(p.v_op, km, rm, c)
        f = f * (om / p.omega_op) ** 2
    return f


def gamma_min(v: float, source: str, seed: int = 0) -> float:
    f = gain_factors(v, np.random.default_rng(seed), source)
    return float(1.0 - np.quantile(f, ALPHA) / np.quantile(f, 1.0 - BETA))


def symmetric_break_min(v: float) -> dict:
    """Smallest break fraction per blade count (both motors alike, spread) whose drag is below every healthy rig's
    but ``alpha`` of them: healthy drag factor ``1 + v U(-1,1)``."""
    lo = 1.0 - v * (1.0 - 2 * ALPHA)  # alpha quantile of the uniform factor
    p = HardwareParams()
    out = {}
    for k in (1, 2, 4):
        fr = next(
            (
                f
                for f in np.linspace(0.05, 1.0, 96)
                if blade_break_effects(broken_blade_indices(k, "spread", 8), f, p).drag_retention
                * (1 + v * (1 - 2 * BETA))
                < lo
            ),
            None,
        )
        out[k] = None if fr is None else round(float(fr), 2)
    return out


def count_overlap() -> list[tuple[int, float, float]]:
    """Drag retention range of each blade count over break fractions 0.25-1 (spread)."""
    p = HardwareParams()
    rows = []
    for k in range(1, 9):
        d = [blade_break_effects(broken_blade_indices(k, "spread", 8), f, p).drag_retention for f in (0.25, 1.0)]
        rows.append((k, min(d), max(d)))
    return rows


def main() -> None:
    print(f"no false alarm in {1 / ALPHA:.0f} healthy rigs, {1 - BETA:.0%} of faults found ({N} rigs drawn)\n")
    print("smallest loss of effectiveness separable from rig variation, fault present from the log's start:")
    for name, spec in (("training", TRAIN_SPEC), ("held-out", HELDOUT_SPEC)):
        v = spec.variation
        g = {s: gamma_min(v, s) for s in ("motor", "state")}
        print(f"  {name} (+-{v:.0%}): motor/full sets (speed logged) {g['motor']:.3f}; state set {g['state']:.3f}")
    print("\nsmallest break fraction on both motors alike (spread; drag against 1 +- v):")
    for name, spec in (("training", TRAIN_SPEC), ("held-out", HELDOUT_SPEC)):
        print(f"  {name} (+-{spec.variation:.0%}): blades per motor -> fraction {symmetric_break_min(spec.variation)}")
    p = HardwareParams()
    one = blade_break_effects(broken_blade_indices(1, "spread", 8), 0.25, p)
    hi = p.residual_imbalance * HELDOUT_SPEC.imbalance_scale[1] * 1.5
    print(
        f"\nsingle blade at 0.25 span: imbalance {abs(one.imbalance):.2e} kg m vs the largest residual "
        f"{hi:.2e} (x{abs(one.imbalance) / hi:.1f}); 2 or 4 spread blades: {0:.0e} (no 1P imbalance)"
    )
    print("\ndrag retention per blade count over break fractions 0.25-1 (spread): a count's range overlaps its")
    print("neighbours' from 3 blades on, so the drag alone cannot count blades of an unknown fraction:")
    rows = count_overlap()
    for k, lo, hi in rows:
        over = [j for j, a, b in rows if j != k and a <= hi and b >= lo]
        print(f"  {k} blades: {lo:.3f} - {hi:.3f}   overlaps {over or '-'}")


if __name__ == "__main__":
    main()
