"""The classifier beside two generic baselines on one split, in one run (issue 12, item 7; not a test).

Run: ``python bench/classify_baselines.py [--runs 400] [--heldout 100] [--duration 30] [--seed 0]``
(``pip install -e ".[bench]"`` for the peers). The split is the DVC ``train_set`` / ``heldout_set``
one: ``aero2sim.design.train_design(runs, seed, duration)`` for training and
``heldout_design(heldout, seed, duration)`` (shifted: unseen seeds, +-15 % parameter mismatch,
more noise, plus the paper's five 60 s conditions) held out, simulated once by
:func:`pipeline.simulation.simulate_design` (the simulator and
:func:`pipeline.run.runs_from_simulation`, the blades counted from each run's encoder zero). Every
method sees exactly these runs and is scored on the same whole-log labels (location none / motor0 /
motor1 / both):

* **ours** -- the windowed feature table exactly as :mod:`pipeline.classify.dataset` builds it
  (:func:`pipeline.features.feature_table` with the classifier's columns and 10 s windows, the
  estimator on), then the project's public :func:`pipeline.classify.train_model` and
  :func:`pipeline.classify.evaluate` (``unknown`` counts as wrong, as in ``reports/metrics.json``);
* **tsfresh** + a random forest: ``MinimalFCParameters`` on the whole raw log at 500 Hz, and
  ``EfficientFCParameters`` on a crop (default: the log's last 5 s, every 5th sample, i.e. as logged
  at 100 Hz; Nyquist 50 Hz keeps the rotors' 1P line at ~20 Hz) -- on the whole 500 Hz log it costs
  ~1.5 s of CPU per channel and run (~23 s per run), hours for this split; its full-resolution cost
  is timed on ``--timing-runs`` runs and printed apart;
* **MiniRocket** (sktime's ``MiniRocketMultivariate``, 10,000 kernels) + ``RidgeClassifierCV`` on
  the raw signals, each channel z-scored by the training runs' mean and SD (a multivariate kernel
  sums channels; unscaled, the rotor speeds [rad/s] would drown the currents [A]), subsampled to
  ``--rocket-rate`` Hz.

Baselines read the ``full`` signal set's 15 channels (``pipeline.classify.schema.SET_SIGNALS``)
as logged (the rotor angles wrapped to [0, 2 pi)), each log cropped to its first ``duration``
seconds (the paper's held-out runs are 60 s; MiniRocket needs one length). ``--state`` adds the
``state`` set (state and command only) for every method.

Times are CPU seconds of this process per run (``time.process_time``, every thread pool held to
one thread), not wall time: the machine is shared. Feature extraction only -- simulation and model
fitting are not counted; MiniRocket's numba compilation and its ``fit`` are excluded (a warm-up
precedes the timing). The ratio column is the method's feature time over ours, measured in this run.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from aero2sim.design import heldout_design, train_design
from pipeline.classify import DEFAULT_WINDOW, evaluate, train_model
from pipeline.classify.dataset import run_drive, run_names, with_activity
from pipeline.classify.schema import COLUMNS, LOCATIONS, SET_SIGNALS
from pipeline.features import feature_table
from pipeline.features.targets import label_columns
from pipeline.simulation import simulate_design

__all__ = [
    "Split",
    "Result",
    "prepare",
    "our_table",
    "check_labels",
    "panel",
    "long_frame",
    "tsfresh_features",
    "minirocket",
    "main",
]


@dataclass
class Split:
    """The simulated runs of one split and their whole-log location labels.

    Attributes
    ----------
    train, held : list of pipeline.run.Run
    train_names, held_names : list of str
        Row names (:func:`pipeline.classify.dataset.run_names`), as in the DVC tables.
    train_design, held_design : list of aero2sim.design.DesignedRun
        The designs the runs were simulated from (the rows' activity labels come from them).
    y_train, y_held : numpy.ndarray of str, shape (n_runs,)
        Whole-log location (``label_columns(run)["label_location"]``).
    duration : float
        Common length every baseline crops the logs to [s].
    """

    train: list
    held: list
    train_names: list
    held_names: list
    y_train: np.ndarray
    y_held: np.ndarray
    duration: float
    train_design: list
    held_design: list


@dataclass
class Result:
    """One method's held-out scores and feature time."""

    method: str
    macro_f1: float
    accuracy: float
    cpu_per_run: float
    wall_per_run: float
    note: str = ""


def _location(runs) -> np.ndarray:
    return np.array([label_columns(r)["label_location"] for r in runs])


def prepare(runs: int, heldout: int, duration: float, seed: int = 0, workers: int = 2, paper: bool = True) -> Split:
    """Simulate the DVC split's designs (``train_design`` / ``heldout_design``) into runs."""
    d_train = train_design(runs, seed=seed, duration=duration)
    d_held = heldout_design(heldout, seed=seed, duration=duration, paper=paper)
    train = simulate_design(d_train, workers=workers)
    held = simulate_design(d_held, workers=workers)
    names = run_names(d_train), run_names(d_held)
    return Split(train, held, *names, _location(train), _location(held), duration, d_train, d_held)


def our_table(runs, names, design) -> pd.DataFrame:
    """The classifier's windowed feature table of ``runs`` (simulated from ``design``), as
    :func:`pipeline.classify.dataset.simulate_table` builds it from the same runs (one process)."""
    table = feature_table(runs, names, window=DEFAULT_WINDOW, columns=COLUMNS, model="hardware", estimator=True)
    attrs = dict(table.attrs, window=float(DEFAULT_WINDOW))
    table = with_activity(table, dict(zip(names, design)), run_drive(runs, names))
    table.attrs = attrs
    return table


def check_labels(table: pd.DataFrame, names, y) -> None:
    """Raise AssertionError unless the table's whole-log labels are ``y`` run by run."""
    whole = table.xs("all", level="segment")["label_location"].astype(str)
    got = whole.reindex(list(names)).to_numpy()
    bad = [n for n, a, b in zip(names, got, y) if a != b]
    if bad:
        raise AssertionError(f"labels differ between the feature table and the runs: {bad[:5]}")


def panel(runs, signals, duration: float, rate: float | None = None, last: float | None = None) -> np.ndarray:
    """The raw signals of ``runs`` as one array, shape (n_runs, n_signals, n_samples).

    Each log is cropped to its first ``duration`` s; with ``last``, to the last ``last`` s of that;
    with ``rate`` [Hz], every k-th sample is kept (k = sample rate / rate, no filter: what a logger at
    ``rate`` would record).
    """
    out = []
    for r in runs:
        fs = float(r.meta.sample_rate)
        n = int(round(duration * fs))
        a = r.data[list(signals)].to_numpy(dtype=float)[:n]
        if len(a) < n:
            raise ValueError(f"a run is {len(a) / fs:.1f} s long, shorter than {duration:g} s")
        if last is not None:
            a = a[n - int(round(last * fs)) :]
        step = max(1, int(round(fs / rate))) if rate else 1
        out.append(a[::step].T)
    return np.stack(out)


def long_frame(x: np.ndarray, signals) -> pd.DataFrame:
    """tsfresh's wide-by-signal long format of a panel: columns ``id``, ``time`` and one per signal."""
    n, _, t = x.shape
    df = pd.DataFrame(x.transpose(0, 2, 1).reshape(n * t, -1), columns=list(signals))
    df.insert(0, "time", np.tile(np.arange(t), n))
    df.insert(0, "id", np.repeat(np.arange(n), t))
    return df


def _scores(y, p) -> tuple[float, float]:
    from sklearn.metrics import f1_score

    return float(f1_score(y, p, labels=list(LOCATIONS), average="macro", zero_division=0)), float(np.mean(y == p))


def _timed(fn):
    c, w = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c, time.perf_counter() - w


def run_ours(split: Split, sets) -> tuple[dict, float, float]:
    """Our table and model: per set (macro-F1, accuracy, unknown count), and feature CPU and wall s per run."""
    n = len(split.train) + len(split.held)
    tr, c1, w1 = _timed(lambda: our_table(split.train, split.train_names, split.train_design))
    he, c2, w2 = _timed(lambda: our_table(split.held, split.held_names, split.held_design))
    check_labels(tr, split.train_names, split.y_train)
    check_labels(he, split.held_names, split.y_held)
    # every signal set, as `aero2 train` and dvc do: the fault threshold is taken over all of them
    model = train_model(tr, fingerprint=False, info={"trained_on": "bench/classify_baselines.py"})
    ev = evaluate(model, he, sets=list(sets), ranking=False)
    out = {s: (ev.sets[s].location_macro_f1, ev.sets[s].location_accuracy, ev.sets[s].unknown) for s in sets}
    return out, (c1 + c2) / n, (w1 + w2) / n


def _forest(seed: int):
    from sklearn.ensemble import RandomForestClassifier

    return RandomForestClassifier(n_estimators=300, class_weight="balanced", n_jobs=1, random_state=seed)


def tsfresh_features(x: np.ndarray, signals, fc) -> pd.DataFrame:
    """tsfresh features of a panel (one row per run; inf set to NaN, which the forest routes)."""
    import warnings

    from tsfresh import extract_features

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f = extract_features(
            long_frame(x, signals),
            column_id="id",
            column_sort="time",
            default_fc_parameters=fc,
            n_jobs=0,
            disable_progressbar=True,
        )
    return f.replace([np.inf, -np.inf], np.nan).sort_index()


def run_tsfresh(split: Split, signals, fc, *, rate=None, last=None, seed=0) -> tuple[float, float, float, float, int]:
    """(macro-F1, accuracy, CPU s/run, wall s/run, features) of tsfresh ``fc`` + a random forest."""
    xa = panel(split.train, signals, split.duration, rate, last)
    xb = panel(split.held, signals, split.duration, rate, last)
    fa, c1, w1 = _timed(lambda: tsfresh_features(xa, signals, fc))
    fb, c2, w2 = _timed(lambda: tsfresh_features(xb, signals, fc))
    fb = fb.reindex(columns=fa.columns)
    clf = _forest(seed).fit(fa.to_numpy(), split.y_train)
    f1, acc = _scores(split.y_held, clf.predict(fb.to_numpy()))
    n = len(xa) + len(xb)
    return f1, acc, (c1 + c2) / n, (w1 + w2) / n, fa.shape[1]


def minirocket(seed: int):
    """sktime's ``MiniRocketMultivariate`` with 10,000 kernels."""
    from sktime.transformations.panel.rocket import MiniRocketMultivariate

    return MiniRocketMultivariate(num_kernels=10_000, random_state=seed)


def run_minirocket(split: Split, signals, rate, seed=0) -> tuple[float, float, float, float, int]:
    """(macro-F1, accuracy, CPU s/run, wall s/run, features) of MiniRocket + RidgeClassifierCV."""
    from sklearn.linear_model import RidgeClassifierCV
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    xa = panel(split.train, signals, split.duration, rate)
    xb = panel(split.held, signals, split.duration, rate)
    mu = xa.mean(axis=(0, 2), keepdims=True)
    sd = xa.std(axis=(0, 2), keepdims=True)
    sd[sd == 0] = 1.0
    xa, xb = (xa - mu) / sd, (xb - mu) / sd
    minirocket(seed).fit(xa[:2, :, : min(xa.shape[2], 200)])  # numba compilation, outside the timing
    rocket = minirocket(seed).fit(xa)
    za, c1, w1 = _timed(lambda: np.asarray(rocket.transform(xa)))
    zb, c2, w2 = _timed(lambda: np.asarray(rocket.transform(xb)))
    clf = make_pipeline(StandardScaler(), RidgeClassifierCV(alphas=np.logspace(-3, 3, 10))).fit(za, split.y_train)
    f1, acc = _scores(split.y_held, clf.predict(zb))
    n = len(xa) + len(xb)
    return f1, acc, (c1 + c2) / n, (w1 + w2) / n, za.shape[1]


def paired_timing(split: Split, signals, *, k: int, rounds: int, crop: float, crop_rate: float, rocket_rate: float):
    """Feature CPU s/run of every method on the first ``k`` held-out runs, timed back to back ``rounds`` times
    (the fastest round of each): on a shared machine a method timed minutes after another meets other load.

    Returns ``{method: seconds per run}`` for the methods whose peer is installed.
    """
    import importlib.util

    runs, names = split.held[:k], split.held_names[:k]
    jobs = {"ours": lambda: our_table(runs, names, split.held_design[:k])}
    if importlib.util.find_spec("tsfresh") is not None:
        from tsfresh.feature_extraction import EfficientFCParameters, MinimalFCParameters

        xm, xe = panel(runs, signals, split.duration), panel(runs, signals, split.duration, crop_rate, crop)
        jobs["tsfresh minimal"] = lambda: tsfresh_features(xm, signals, MinimalFCParameters())
        jobs["tsfresh efficient (crop)"] = lambda: tsfresh_features(xe, signals, EfficientFCParameters())
    if importlib.util.find_spec("sktime") is not None:
        x = panel(runs, signals, split.duration, rocket_rate)
        x = (x - x.mean(axis=(0, 2), keepdims=True)) / (x.std(axis=(0, 2), keepdims=True) + 1e-12)
        rocket = minirocket(0).fit(x)
        jobs["MiniRocket"] = lambda: rocket.transform(x)
    best = {m: np.inf for m in jobs}
    for _ in range(rounds):
        for m, fn in jobs.items():
            best[m] = min(best[m], _timed(fn)[1] / len(runs))
    return best


def _have(module: str, what: str) -> bool:
    import importlib.util

    if importlib.util.find_spec(module) is None:
        print(f"{module} is not installed (pip install -e '.[bench]'): {what} skipped")
        return False
    return True


def _table(results: list[Result], ours_cpu: float) -> str:
    def num(v: float) -> str:
        return "–" if np.isnan(v) else f"{v:.3f}"

    lines = [
        "| method | location macro-F1 | accuracy | feature CPU s/run | wall s/run | CPU time / ours | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r.method} | {num(r.macro_f1)} | {num(r.accuracy)} | {r.cpu_per_run:.4f} | {r.wall_per_run:.4f} | "
            f"{r.cpu_per_run / ours_cpu:.2f} | {r.note} |"
        )
    return "\n".join(lines)


def _print_paired(split: Split, a) -> None:
    sig = SET_SIGNALS["full"]
    k = min(a.paired or 10, len(split.held))
    best = paired_timing(split, sig, k=k, rounds=3, crop=a.crop, crop_rate=a.crop_rate, rocket_rate=a.rocket_rate)
    print(f"\nback-to-back feature CPU s/run (full set, {k} held-out runs, fastest of 3 rounds):")
    for m, t in best.items():
        print(f"  {m:26s} {t:8.4f} s/run  {t / best['ours']:7.2f} x ours")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=400, help="designed training runs (default 400, as dvc)")
    ap.add_argument("--heldout", type=int, default=100, help="shifted held-out runs (default 100; + the paper's 5)")
    ap.add_argument("--duration", type=float, default=30.0, help="seconds per run (default 30)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2, help="processes simulating the runs (not timed)")
    ap.add_argument("--crop", type=float, default=5.0, help="tsfresh efficient: the log's last CROP s (default 5)")
    ap.add_argument("--crop-rate", type=float, default=100.0, help="tsfresh efficient: sample rate [Hz] (default 100)")
    ap.add_argument("--rocket-rate", type=float, default=500.0, help="MiniRocket: sample rate [Hz] (default 500)")
    ap.add_argument("--timing-runs", type=int, default=1, help="runs tsfresh efficient is timed on at 500 Hz")
    ap.add_argument("--state", action="store_true", help="also every method on the state set")
    ap.add_argument("--paired", type=int, default=10, help="held-out runs of the back-to-back timing (0: none)")
    ap.add_argument("--paired-only", action="store_true", help="only the back-to-back timing (no scores)")
    a = ap.parse_args(argv)
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    t0 = time.perf_counter()
    split = prepare(a.runs, a.heldout, a.duration, a.seed, a.workers)
    print(
        f"split: {len(split.train)} training runs (train_design), {len(split.held)} held out (heldout_design, "
        f"seed {a.seed}), {a.duration:g} s; simulated in {time.perf_counter() - t0:.0f} s wall"
    )
    for name, y in (("training", split.y_train), ("held-out", split.y_held)):
        print(f"{name} classes:", ", ".join(f"{c} {int(np.sum(y == c))}" for c in LOCATIONS))
    sets = ["full"] + (["state"] if a.state else [])
    if a.paired_only:
        _print_paired(split, a)
        return 0
    ours, ours_cpu, ours_wall = run_ours(split, sets)
    print("labels: the feature table's whole-log labels equal the runs' (checked run by run)")
    for s in sets:
        sig = SET_SIGNALS[s]
        results = [Result(f"ours ({s})", ours[s][0], ours[s][1], ours_cpu, ours_wall, f"{ours[s][2]} unknown")]
        if _have("tsfresh", "tsfresh"):
            from tsfresh.feature_extraction import EfficientFCParameters, MinimalFCParameters

            f1, acc, c, w, k = run_tsfresh(split, sig, MinimalFCParameters(), seed=a.seed)
            results.append(Result(f"tsfresh minimal + RF ({s}, whole log 500 Hz)", f1, acc, c, w, f"{k} features"))
            f1, acc, c, w, k = run_tsfresh(
                split, sig, EfficientFCParameters(), rate=a.crop_rate, last=a.crop, seed=a.seed
            )
            what = f"last {a.crop:g} s at {a.crop_rate:g} Hz"
            results.append(Result(f"tsfresh efficient + RF ({s}, {what})", f1, acc, c, w, f"{k} features"))
            if a.timing_runs > 0:
                x = panel(split.held[: a.timing_runs], sig, a.duration)
                _, c, w = _timed(lambda x=x, sig=sig: tsfresh_features(x, sig, EfficientFCParameters()))
                n = len(x)
                results.append(
                    Result(
                        f"tsfresh efficient ({s}, whole log 500 Hz; timing only)",
                        np.nan,
                        np.nan,
                        c / n,
                        w / n,
                        f"{n} run(s), not scored",
                    )
                )
        if _have("sktime", "MiniRocket"):
            f1, acc, c, w, k = run_minirocket(split, sig, a.rocket_rate, seed=a.seed)
            results.append(Result(f"MiniRocket + ridge ({s}, {a.rocket_rate:g} Hz)", f1, acc, c, w, f"{k} features"))
        print()
        print(_table(results, ours_cpu))
    if a.paired > 0:
        _print_paired(split, a)
    print(f"\ntotal {time.perf_counter() - t0:.0f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
