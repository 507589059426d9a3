"""Where the classifier errs on the shifted held-out set: errors by condition, and a learning curve.

Trains a model on the designed training table (or loads ``--model``), judges every held-out row
(whole logs and 10 s windows) with the ``full`` set's model, and prints the location accuracy and
the blade / gamma errors grouped by what the run was: fault class and kind, gamma size, profile
(abrupt / incipient / intermittent), fault activity in the stretch, whole log or window, controller,
reference, noise, gust, stiction, and the size of the rig's parameter mismatch on the faulty motor's
thrust gains. The conditions are re-drawn from the held-out design itself (:mod:`aero2sim.design`,
the same call as the ``heldout_set`` stage: no simulation), so the table needs nothing extra.

``--curve T1 T2 ...`` adds a learning curve: a model per training table (e.g. 200 / 400 / 800 runs
of the same design), each scored on the same held-out table.

Run (after ``dvc repro heldout_set train_set``)::

    python bench/classify_errors.py [--train data/classify/train.parquet]
        [--heldout data/classify/heldout.parquet] [--model M.skops] [--curve A.parquet B.parquet]

Nothing here is tuned on the held-out set: it is read to describe the errors only.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd
import yaml

from aero2sim.design import heldout_design
from aero2sim.faults import loe_profile
from aero2sim.scenarios import VARIED_FIELDS
from pipeline.classify.dataset import run_names
from pipeline.classify.model import run_groups
from pipeline.classify.training import read_feature_table, train_model

#: Thrust-gain factors of each motor's force on (pitch, yaw): motor0 -> Kpp, Kyp; motor1 -> Kyy, Kpy.
_GAINS = {0: ("Kpp", "Kyp"), 1: ("Kyy", "Kpy")}


def design_conditions(runs: int, seed: int, duration: float) -> pd.DataFrame:
    """What each held-out run was (index: its row name), drawn again from the held-out design."""
    design = heldout_design(runs, seed=seed, duration=duration)
    rows = {}
    for name, d in zip(run_names(design), design):
        sc = d.scenario
        f = {}
        if sc.variation > 0:  # the simulator's first draw of the run's generator (aero2sim.scenarios.vary_params)
            u = np.random.default_rng(sc.seed).uniform(-1.0, 1.0, size=len(VARIED_FIELDS))
            f = dict(zip(VARIED_FIELDS, 1.0 + sc.variation * u))
        faulty = [m for m in range(2) if sc.gamma[m] > 0 or sc.blades[m] > 0]
        # rig mismatch of the faulty motor's thrust gains (healthy: the larger of the two motors')
        mism = [np.mean([f.get(k, 1.0) for k in _GAINS[m]]) - 1.0 for m in (faulty or [0, 1])]
        rows[name] = {
            "fault_class": d.fault_class,
            "controller": d.controller,
            "reference": sc.reference,
            "profile": sc.profile if max(sc.gamma) > 0 else "-",
            "gamma_loe": max(sc.gamma),
            "blades": max(sc.blades),
            "break_fraction": sc.break_fraction if max(sc.blades) > 0 else np.nan,
            "onset": sc.onset if max(sc.gamma) > 0 else np.nan,
            "ramp": sc.ramp,
            "period": sc.period,
            "duty": sc.duty,
            "noise": sc.noise,
            "gust": sc.gust > 0,
            "stiction": "static_yaw" in (sc.rig or {}),
            "mismatch": float(mism[int(np.argmax(np.abs(mism)))]),
        }
    return pd.DataFrame.from_dict(rows, orient="index")


def activity(cond: pd.Series, t0: float, t1: float) -> float:
    """Mean activation of the run's loss of effectiveness over [t0, t1] s (1 for blades, 0 healthy)."""
    if cond["gamma_loe"] <= 0:
        return 1.0 if cond["blades"] > 0 else 0.0
    t = np.arange(t0, t1, 0.01)
    a = loe_profile(t, cond["onset"], cond["profile"], cond["ramp"], cond["period"], cond["duty"])
    return float(a.mean())


def judged(model, table: pd.DataFrame, cond: pd.DataFrame, signal_set: str = "full") -> pd.DataFrame:
    """Every row of ``table`` with its verdict, its labels and its run's conditions."""
    verdicts = model.predict_frame(table, signal_set)
    runs = run_groups(table)
    seg = table.index.get_level_values(1) if isinstance(table.index, pd.MultiIndex) else np.full(len(table), "all")
    df = pd.DataFrame(
        {
            "run": runs,
            "segment": np.where(np.asarray(seg) == "all", "whole", "window"),
            "true": table["label_location"].astype(str).to_numpy(),
            "pred": [v.location for v in verdicts],
            "p_fault": [1.0 - v.probabilities["location"]["none"] for v in verdicts],
            "true_b0": table["label_blades0"].to_numpy(int),
            "true_b1": table["label_blades1"].to_numpy(int),
            "pred_b0": [v.severity["motor0"].blades if v.severity else -1 for v in verdicts],
            "pred_b1": [v.severity["motor1"].blades if v.severity else -1 for v in verdicts],
            "true_g0": table["label_gamma0"].to_numpy(float),
            "true_g1": table["label_gamma1"].to_numpy(float),
            "pred_g0": [v.severity["motor0"].gamma if v.severity else np.nan for v in verdicts],
            "pred_g1": [v.severity["motor1"].gamma if v.severity else np.nan for v in verdicts],
        },
    )
    df = df.join(cond, on="run")
    df = df.reset_index(drop=True)
    df["paper"] = df["run"].str.startswith("paper-")
    df["active"] = [
        activity(cond.loc[r], t0, t1) if r in cond.index else 1.0
        for r, t0, t1 in zip(df["run"], table["t_start"], table["t_stop"])
    ]
    df["separable"] = table["label_separable"].to_numpy(bool) if "label_separable" in table else True
    df["ok"] = df["true"] == df["pred"]
    df["blades_ok"] = (df["true_b0"] == df["pred_b0"]) & (df["true_b1"] == df["pred_b1"])
    df["gamma_err"] = (np.abs(df["pred_g0"] - df["true_g0"]) + np.abs(df["pred_g1"] - df["true_g1"])) / 2
    return df


def _bins(df: pd.DataFrame) -> pd.DataFrame:
    df = df.copy()
    g = df["gamma_loe"].where(df["gamma_loe"] > 0)
    df["gamma_bin"] = pd.cut(g, [0, 0.1, 0.2, 0.4, 0.6, 1.0]).astype(str).replace("nan", "-")
    df["blades_bin"] = df["blades"].map(lambda b: "-" if b == 0 else "1" if b == 1 else "2-3" if b < 4 else "4-8")
    df["fraction_bin"] = pd.cut(df["break_fraction"], [0, 0.5, 0.75, 1.0]).astype(str).replace("nan", "-")
    df["active_bin"] = pd.cut(df["active"], [-0.01, 0.0, 0.25, 0.5, 0.99, 1.0]).astype(str)
    df["noise_bin"] = pd.cut(df["noise"], [0, 1.5, 2.25, 3.0]).astype(str)
    df["mismatch_bin"] = pd.cut(df["mismatch"], [-0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2]).astype(str)
    return df


_GROUPS = (
    "fault_class",
    "true",
    "gamma_bin",
    "profile",
    "active_bin",
    "blades_bin",
    "fraction_bin",
    "controller",
    "reference",
    "noise_bin",
    "gust",
    "stiction",
    "mismatch_bin",
)


def error_tables(df: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Per condition: rows, location accuracy, blades exact, gamma MAE -- whole logs and windows apart."""
    df = _bins(df[~df["paper"]])
    out = {}
    for g in _GROUPS:
        t = df.groupby([g, "segment"], observed=True).agg(
            n=("ok", "size"), location=("ok", "mean"), blades=("blades_ok", "mean"), gamma_mae=("gamma_err", "mean")
        )
        out[g] = t.unstack("segment").swaplevel(0, 1, axis=1).sort_index(axis=1)
    return out


def confusion(df: pd.DataFrame, segment: str = "whole") -> pd.DataFrame:
    d = df[(df["segment"] == segment) & ~df["paper"]]
    return pd.crosstab(d["true"], d["pred"])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", default="data/classify/train.parquet")
    ap.add_argument("--heldout", default="data/classify/heldout.parquet")
    ap.add_argument("--model", help="a trained model file (default: train one on --train)")
    ap.add_argument("--params", default="params.yaml", help="the held-out design's runs/seed/duration (train:)")
    ap.add_argument("--curve", nargs="*", default=[], help="training tables of a learning curve")
    ap.add_argument("--wrong", type=int, default=25, help="list this many wrong whole-log runs")
    a = ap.parse_args(argv)
    p = yaml.safe_load(open(a.params))["train"]
    cond = design_conditions(int(p["heldout"]), int(p["seed"]), float(p["duration"]))
    held = read_feature_table(a.heldout)
    if a.model:
        from pipeline.classify.modelfile import load_model

        model = load_model(a.model)
    else:
        model = train_model(read_feature_table(a.train), fingerprint=False)
    df = judged(model, held, cond)
    pd.set_option("display.width", 200, "display.max_columns", 20, "display.max_rows", 200)
    w = df[df["segment"] == "whole"]
    print(f"held-out whole logs: location {w['ok'].mean():.3f} ({(~w['ok']).sum()} wrong of {len(w)});")
    print(f"windows: location {df[df['segment'] == 'window']['ok'].mean():.3f}")
    sep = df[df["separable"]]
    for seg in ("whole", "window"):
        d = sep[sep["segment"] == seg]
        print(f"separable {seg} rows: location {d['ok'].mean():.3f} ({(~d['ok']).sum()} wrong of {len(d)})")
    print()
    print("location confusion, whole logs (rows true):\n", confusion(df), "\n")
    print("location confusion, windows:\n", confusion(df, "window"), "\n")
    for g, t in error_tables(df).items():
        print(f"-- by {g}\n{t.round(3)}\n")
    cols = ["true", "pred", "p_fault", "fault_class", "profile", "gamma_loe", "blades", "break_fraction"]
    cols += ["active", "controller", "reference", "mismatch", "pred_g0", "pred_g1"]
    print("wrong whole-log runs:\n", w[~w["ok"]][cols].head(a.wrong).round(3), "\n")
    print("paper conditions:\n", df[df["paper"] & (df["segment"] == "whole")][["true", "pred", "p_fault"]])
    for path in a.curve:
        t0 = time.process_time()
        tab = read_feature_table(path)
        m = train_model(tab, fingerprint=False)
        d = judged(m, held, cond)
        wh = d[(d["segment"] == "whole") & ~d["paper"]]
        hl = wh[wh["true"] == "none"]
        ws = wh[wh["separable"]]
        print(
            f"curve {path}: {np.unique(run_groups(tab)).size} runs -> whole-log location "
            f"{wh['ok'].mean():.3f} (separable {ws['ok'].mean():.3f}), "
            f"windows {d[d['segment'] == 'window']['ok'].mean():.3f}, blades exact "
            f"{wh['blades_ok'].mean():.3f}, gamma MAE {wh['gamma_err'].mean():.3f}, healthy called faulty "
            f"{int((hl['pred'].isin(['motor0', 'motor1', 'both'])).sum())}/{len(hl)}, "
            f"paper {int(d[d['paper'] & (d['segment'] == 'whole')]['ok'].sum())}/5 "
            f"({time.process_time() - t0:.0f} s CPU)"
        )


if __name__ == "__main__":
    main()
