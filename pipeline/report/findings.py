"""The paper's findings, checked one by one against our numbers.

Each :class:`Finding` is one sentence of the paper (its Results and Discussion) turned into a
test on a column of the compared tables (:func:`pipeline.report.paper_tables.compare`), the
feature table, or the Fig. 7 logs. The same test runs on the paper's published values and on
ours, so the report shows both whether the paper's own table supports the sentence and whether
we reproduce it. Verdicts are computed, never written in: ``reproduced``, ``not reproduced``, or
``not checked`` (the data is missing, and the reason says which). Why a result is what it is
points to the docs (``docs/model.md`` §9, ``docs/report.md``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .paper_tables import CONDITIONS

__all__ = ["Finding", "FINDINGS", "check_findings", "fig7_errors"]

FAULTY = CONDITIONS[1:]
#: Yaw rise times within this relative distance of the healthy one count as "almost the same".
SAME_WITHIN = 0.15
#: Smallest relative rise of omega_n from healthy to 4 blades that counts as "rises with damage" (the paper: +21 %).
MIN_RISE = 0.05
#: A 1P line this many times the healthy rotor's counts as "found".
ONE_P_FACTOR = 3.0
#: Fig. 7: accommodation "recovers" the tracking if it lowers the RMS tracking error by this share on both axes.
MIN_GAIN = 0.10
#: A voltage at or above this [V] counts as saturated (the amplifier's limit, 24 V, less rounding).
SATURATED = 23.99
#: Fig. 7: the estimates are compared from this long after the onset (the filter's transient) [s].
FIG7_SETTLE = 5.0


@dataclass(frozen=True)
class Finding:
    """One claim of the paper, the column it is tested on, and the test.

    ``column``: (table key, column index) of :func:`compare`'s tables, or ``("features", name)`` for a
    feature of the closed-loop table, or ``("fig7", None)`` for the Fig. 7 logs. ``test(values) ->
    (holds, detail)`` takes ``{condition: value or None}`` (for ``fig7``, :func:`fig7_errors`' dict);
    holds is None when the values do not decide it.
    """

    claim: str
    source: str
    column: tuple
    test: Callable
    why_holds: str
    why_not: str
    doc: str = "docs/model.md#9-known-disagreements-with-the-paper"


def _argmax_is(target: str):
    def test(v):
        known = {k: x for k, x in v.items() if x is not None}
        if target not in known or len(known) < 2:
            return None, "not enough values"
        top = max(known, key=known.get)
        return top == target, f"largest: {top} ({known[top]:.3g})"

    return test


def _all_above_healthy(v):
    h = v.get("healthy")
    faulty = [v.get(c) for c in FAULTY]
    if h is None or any(x is None for x in faulty):
        return None, "not enough values"
    below = [c for c, x in zip(FAULTY, faulty) if x <= h]
    detail = "every faulty condition above healthy" if not below else f"not above healthy: {', '.join(below)}"
    return not below, detail


def _all_near_healthy(v):
    h = v.get("healthy")
    faulty = [v.get(c) for c in FAULTY]
    if h is None or h == 0 or any(x is None for x in faulty):
        return None, "not enough values"
    dev = max(abs(x / h - 1.0) for x in faulty)
    return dev <= SAME_WITHIN, f"largest change from healthy {100 * dev:.0f} % (limit {100 * SAME_WITHIN:.0f} %)"


def _rises_with_damage(v):
    seq = [v.get(c) for c in CONDITIONS if v.get(c) is not None]
    if v.get("healthy") is None or v.get("4-blade") is None:
        return None, "not enough values"
    rise = v["4-blade"] / v["healthy"] - 1.0
    mono = all(b >= a for a, b in zip(seq, seq[1:]))
    detail = f"healthy → 4 blades {100 * rise:+.1f} %, {'monotone' if mono else 'not monotone'}"
    return mono and rise >= MIN_RISE, detail


def _one_p_finds_asymmetric(v):
    h = v.get("healthy")
    if h is None or any(v.get(c) is None for c in FAULTY) or h <= 0:
        return None, "no 1P vibration features (no rotor angle or IMU logged)"
    ratio = {c: v[c] / h for c in FAULTY}
    ok = ratio["1-blade"] >= ONE_P_FACTOR and ratio["2-blade"] >= ONE_P_FACTOR
    ok = ok and ratio["4-blade"] < ONE_P_FACTOR and ratio["8-blade"] < ONE_P_FACTOR
    return ok, "rotor0 1P / healthy: " + ", ".join(f"{c} {r:.1f}×" for c, r in ratio.items())


def _fig7_missing(e) -> str | None:
    """Why the Fig. 7 numbers ``e`` (:func:`fig7_errors`) cannot be judged, or None if they can."""
    if e is None:
        return "no Fig. 7 logs (--fig7)"
    if "gamma_error0" not in e:
        return f"the Fig. 7 runs end before {FIG7_SETTLE:g} s after the onset"
    return None


def _motor1_worse(e):
    if (why := _fig7_missing(e)) is not None:
        return None, why
    return e["gamma_error1"] > e["gamma_error0"], (
        f"mean |γ̂ − γ| after {FIG7_SETTLE:g} s: motor0 {e['gamma_error0']:.2g}, motor1 {e['gamma_error1']:.2g}"
    )


def _accommodation_helps(e):
    if (why := _fig7_missing(e)) is not None:
        return None, why
    ok = all(e[f"rms_on_{ax}"] <= (1.0 - MIN_GAIN) * e[f"rms_off_{ax}"] for ax in ("pitch", "yaw"))
    rms = ", ".join(
        f"{ax} {np.rad2deg(e[f'rms_off_{ax}']):.2f}° → {np.rad2deg(e[f'rms_on_{ax}']):.2f}°" for ax in ("pitch", "yaw")
    )
    sat = f"time at ±24 V {100 * e['saturated_off']:.0f} % → {100 * e['saturated_on']:.0f} %"
    return ok, f"after the onset, without → with accommodation: tracking RMS {rms}; {sat}"


_TIME = "docs/model.md#where-the-default-loop-differs-from-the-real-rig"
FINDINGS = (
    Finding("One broken blade gives the largest steady-state SD of the pitch angle", "Table 4", ("table4", 0),
            _argmax_is("1-blade"), "the 1-blade rotor's 1P force shakes the pitch axis most",
            "our angle SDs sit at the encoder's quantisation (0.125° per count); the 1P motion (~0.001°) is below it"),
    Finding("One broken blade gives the largest SD of motor0's voltage", "Table 4", ("table4", 1),
            _argmax_is("1-blade"), "the controller answers the 1P shaking",
            "the 1P force is at the rotor frequency (~20 Hz), far above the loop's bandwidth; the voltage SD "
            "follows the tachometer noise and the thrust lost, not the imbalance"),
    Finding("One broken blade gives the largest steady-state SD of the yaw angle", "Table 5", ("table5", 0),
            _argmax_is("1-blade"), "the unbalanced front rotor also excites the yaw axis",
            "yaw SDs are near quantisation too; thrust loss on both rotors (8 blades) moves yaw more than one break"),
    Finding("One broken blade gives the largest SD of motor1's voltage", "Table 5", ("table5", 1),
            _argmax_is("1-blade"), "the coupling moves motor1's command too",
            "motor1 answers the yaw loop; the 1P line of rotor 0 is filtered out by the loop's bandwidth"),
    Finding("Eight broken blades give the slowest pitch rise", "Table 2", ("table2", 1), _argmax_is("8-blade"),
            "the most thrust lost leaves the least headroom below the ±24 V limit",
            "the rise times differ by a few ms, within the step-to-step spread", _TIME),
    Finding("Eight broken blades give the largest yaw overshoot", "Table 3", ("table3", 2), _argmax_is("8-blade"),
            "thrust lost on both rotors weakens the yaw loop most",
            "our LQI yaw loop keeps its overshoot (~10 %) whatever the damage: the integral state re-trims the thrust",
            _TIME),
    Finding("The pitch response slows with every fault (rise time above healthy)", "Table 2", ("table2", 1),
            _all_above_healthy, "thrust lost makes the saturated ±20° steps slower",
            "the differences are a few ms, within the step-to-step spread", _TIME),
    Finding(f"The yaw rise time stays almost the same (within {100 * SAME_WITHIN:.0f} % of healthy)", "Table 3",
            ("table3", 1), _all_near_healthy, "yaw is driven mostly by the torque difference, which the loop restores",
            "the thrust lost on both rotors slows the yaw steps beyond the limit", _TIME),
    Finding("Faults increase the steady-state error of the pitch", "Table 2", ("table2", 0), _all_above_healthy,
            "the thrust lost leaves a larger residual before the integral action catches up",
            "the integral action of our LQI removes the steady error whatever the fault", _TIME),
    Finding("Faults increase the steady-state error of the yaw", "Table 3", ("table3", 0), _all_above_healthy,
            "as for the pitch", "the integral action of our LQI removes the steady error whatever the fault", _TIME),
    Finding("The yaw overshoot increases with every fault", "Table 3", ("table3", 2), _all_above_healthy,
            "weaker rotors, the same gains", "our LQI's overshoot is set by the saturated step, not by the damage",
            _TIME),
    Finding(f"The open-loop natural frequency rises with damage (monotone, ≥ {100 * MIN_RISE:.0f} % to 4 blades)",
            "Table 6", ("table6", 0), _rises_with_damage,
            "the blade mass removed lowers the pitch inertia",
            "removing blade mass lowers Jp by < 0.5 %: far too little for the paper's +21 %"),
    Finding("Vibration would find the fault: the 1P line marks an asymmetric break, not a symmetric one "
            "(Discussion; the paper measured no vibration spectrum)", "Conclusion", ("features", "rotor0_1p_accel"),
            _one_p_finds_asymmetric, "one blade (or one per rotor) unbalances the rotor; evenly spaced sets cancel the "
            "1P force", "the 1P line of the asymmetric breaks does not stand out of the healthy rotor's (noise, "
            "too few revolutions)", "docs/model.md#8-vibration-analysis-pipelinefeaturesvibrationpy"),
    Finding("The motor1 (back rotor) estimate is worse than motor0's", "Fig. 7", ("fig7", None), _motor1_worse,
            "the yaw coupling of the front rotor's thrust disturbs the back rotor's estimate",
            "on our paper-model run both estimates converge equally; the coupling spikes at reference steps are "
            "brief", "docs/estimator.md#10-accommodation-eq-19"),
    Finding(f"With the estimated fault fed back, the tracking recovers (RMS error ≥ {100 * MIN_GAIN:.0f} % lower on "
            "both axes)", "Fig. 7", ("fig7", None), _accommodation_helps, "eq. 19 restores the effective input",
            "the steps drive both runs into the ±24 V limit (the time shares in 'ours'), where eq. 19 can add no "
            "thrust; between the steps the feedforward LQR makes up most of the loss on its own",
            "docs/estimator.md#10-accommodation-eq-19"),
)  # fmt: skip


def fig7_errors(off, on, gamma, onset: float) -> dict:
    """Numbers Fig. 7's findings are tested on: per motor the mean ``|gamma_hat - gamma|`` with accommodation,
    per axis the RMS tracking error [rad] without / with accommodation, and the share of samples with a voltage at
    the limit (``saturated_off``, ``saturated_on``), all from ``onset + FIG7_SETTLE`` on.

    ``off``, ``on``: the Fig. 7 runs (:class:`~pipeline.run.Run`) without and with accommodation.
    """
    keep = on.t >= onset + FIG7_SETTLE
    if not keep.any():  # runs that end before the estimate settled: nothing to judge
        return {}
    out = {}
    for m in range(2):
        out[f"gamma_error{m}"] = float(np.mean(np.abs(on.data[f"gamma{m}"].to_numpy()[keep] - gamma[m])))
    for ax in ("pitch", "yaw"):
        for tag, run in (("off", off), ("on", on)):
            k = run.t >= onset + FIG7_SETTLE
            e = run.data[ax].to_numpy()[k] - run.data[f"{ax}_ref"].to_numpy()[k]
            out[f"rms_{tag}_{ax}"] = float(np.sqrt(np.mean(e**2)))
    for tag, run in (("off", off), ("on", on)):
        v = np.abs(run.array(["voltage0", "voltage1"])[run.t >= onset + FIG7_SETTLE])
        out[f"saturated_{tag}"] = float(np.mean(v >= SATURATED))
    return out


def _values(tables: dict, key: str, col: int, which: str) -> dict:
    return {r["condition"]: r["cells"][col][which] for r in tables[key]["rows"]}


def check_findings(tables: dict, features=None, fig7: dict | None = None) -> list[dict]:
    """Every :data:`FINDINGS` tested on the paper's values and ours.

    Parameters
    ----------
    tables : dict
        :func:`pipeline.report.paper_tables.compare`'s result.
    features : pandas.DataFrame, optional
        The closed-loop feature table (for findings on features beyond the paper's tables).
    fig7 : dict, optional
        :func:`fig7_errors` of the Fig. 7 logs.

    Returns
    -------
    list of dict
        Per finding: ``claim, source, paper`` (bool or None: does the paper's own table support it),
        ``paper_detail, ours`` (bool or None), ``ours_detail, verdict`` (``reproduced``, ``not reproduced``,
        ``not checked``), ``why``, ``doc``.
    """
    out = []
    for f in FINDINGS:
        kind, col = f.column
        if kind == "fig7":
            paper, paper_detail = None, "shown in Fig. 7 (no numbers published)"
            ours, ours_detail = f.test(fig7)
        elif kind == "features":
            paper, paper_detail = None, "not measured in the paper"
            vals = None
            if features is not None and col in features.columns:
                col_v = features[col].astype(float)
                vals = {c: (float(col_v[c]) if np.isfinite(col_v[c]) else None) for c in CONDITIONS}
            ours, ours_detail = f.test(vals) if vals is not None else (None, f"no {col} column")
        else:
            paper, paper_detail = f.test(_values(tables, kind, col, "paper"))
            ours, ours_detail = f.test(_values(tables, kind, col, "ours"))
        verdict = "not checked" if ours is None else ("reproduced" if ours else "not reproduced")
        why = ours_detail if ours is None else (f.why_holds if ours else f.why_not)
        out.append(
            {
                "claim": f.claim,
                "source": f.source,
                "paper": paper,
                "paper_detail": paper_detail,
                "ours": ours,
                "ours_detail": ours_detail,
                "verdict": verdict,
                "why": why,
                "doc": f.doc,
            }
        )
    return out
