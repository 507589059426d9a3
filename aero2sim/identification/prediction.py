"""Models for k-step prediction and their fit on held-out data.

:class:`HardwareModel` (the hardware plant with a parameter set and a pitch
offset) and :class:`LinearModel` (the paper's or Table 1's A, B) predict the
angles from the measured state at many start times at once; :func:`score` pools
their fits ``100 (1 - ||y - yhat|| / ||y - mean(y)||)`` per horizon.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ParameterError
from ..linear import table1_matrices
from ..params import PUBLISHED_A, PUBLISHED_B, HardwareParams
from ..plant import HardwarePlant, PaperPlant
from .motor_speed import estimate_speed
from .segments import Segment, onset_voltage
from .window_sim import window_dahl_states

__all__ = [
    "fit_percent",
    "HardwareModel",
    "LinearModel",
    "model_by_name",
    "Score",
    "HORIZONS",
    "kstep_predictions",
    "score",
]


def fit_percent(y, yhat) -> float:
    """Fit ``100 (1 - ||y - yhat|| / ||y - mean(y)||)`` [%] (NaN if ``y`` is constant)."""
    y = np.asarray(y, float)
    yhat = np.asarray(yhat, float)
    den = np.linalg.norm(y - y.mean())
    if den <= 1e-12 * max(1.0, float(np.abs(y).max(initial=0.0))):
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / den))


class HardwareModel:
    """The hardware plant with given parameters and a pitch offset, for k-step prediction.

    Parameters
    ----------
    params : HardwareParams
        Plant constants (the residual rotor imbalance is set to 0: no vibration in a prediction).
    offset : float
        Pitch offset of the log [rad] (``q_plant = q + offset``).
    n_sub : int
        Plant substeps per sample.
    name : str, optional
        Label of the model in scores (default ``"calibrated"``).
    onset : float, optional
        Switch-on time of a constant-voltage log [s, log time].
    """

    name = "calibrated"

    def __init__(
        self,
        params: HardwareParams,
        offset: float = 0.0,
        n_sub: int = 2,
        name: str | None = None,
        onset: float | None = None,
    ):
        self.params = params.replace(residual_imbalance=0.0)
        self.offset = float(offset)
        self.n_sub = n_sub
        self.onset = onset
        if name:
            self.name = name

    def windows(self, seg: Segment, starts: np.ndarray, H: int) -> np.ndarray:
        """Predicted angles (W, H, 2) [rad] at ``starts + 1 .. starts + H`` (log frame).

        From the measured state at each start (rotor speed logged, else estimated from the
        voltages; Dahl state run along the measured angles up to the start), the logged
        voltages replayed.
        """
        om_hint = seg.speed_hint
        if om_hint is None:
            V = np.concatenate([seg.V_hist, seg.V]) if seg.V_hist.size else seg.V
            om_hint = estimate_speed(self.params, V, seg.dt, self.n_sub)[seg.V_hist.shape[0] :]
        s2 = replace(seg, speed_hint=om_hint)
        plant = HardwarePlant([self.params] * len(starts), dt=seg.dt, n_sub=self.n_sub)
        q0 = seg.q[starts].copy()
        q0[:, 0] += self.offset
        plant.set_state(np.concatenate([q0, seg.w[starts]], 1))
        om = om_hint[starts].copy()
        for m in range(2):
            if s2.has_speed(m):
                om[:, m] = seg.speed[starts, m]
        plant.om = om
        if plant.dahl:  # friction state run along the measured angles up to each start (causal)
            plant.z = window_dahl_states([self.params], seg, starts)[0]
        gam = np.zeros((len(starts), 2))
        V = seg.V
        if self.onset is not None:
            V = onset_voltage(V, np.array([self.onset]), seg)[0]
        out = np.empty((len(starts), H, 2))
        idx_max = seg.n - 1
        for k in range(H):
            plant.step(V[np.minimum(starts + k, idx_max)], gam)
            out[:, k] = plant.q
        out[..., 0] -= self.offset
        return out


class LinearModel:
    """A linear state-space model (the paper's or Table 1's), for k-step prediction.

    ``A`` (4, 4) and ``B`` (4, 2): continuous-time matrices of the state
    ``[pitch, yaw, pitch_rate, yaw_rate]`` and the voltages, discretised by
    :class:`~aero2sim.plant.PaperPlant` at the segment's sample period.
    """

    def __init__(self, A, B, name: str):
        self.A, self.B, self.name = np.asarray(A, float), np.asarray(B, float), name

    def windows(self, seg: Segment, starts: np.ndarray, H: int) -> np.ndarray:
        """Predicted angles (W, H, 2) [rad] at ``starts + 1 .. starts + H``."""
        plant = PaperPlant(len(starts), self.A, self.B, dt=seg.dt)
        plant.set_state(np.concatenate([seg.q[starts], seg.w[starts]], 1))
        gam = np.zeros((len(starts), 2))
        out = np.empty((len(starts), H, 2))
        idx_max = seg.n - 1
        for k in range(H):
            plant.step(seg.V[np.minimum(starts + k, idx_max)], gam)
            out[:, k] = plant.x[:, :2]
        return out


def model_by_name(name: str):
    """``"paper"`` (published A, B) or ``"table1"`` (A, B from Table 1) as a :class:`LinearModel`."""
    if name == "paper":
        return LinearModel(PUBLISHED_A, PUBLISHED_B, "paper")
    if name == "table1":
        A, B, _ = table1_matrices()
        return LinearModel(A, B, "table1")
    raise ParameterError(f"model must be 'paper' or 'table1'; got {name!r}")


# --------------------------------------------------------------------------------------
# scoring
# --------------------------------------------------------------------------------------
@dataclass
class Score:
    """Fit figures of one model on one set of segments (:func:`score`).

    Attributes
    ----------
    model : str
        The model's name.
    fits : dict
        ``fits[horizon_name][signal]`` in percent (None where the signal never moved);
        horizon names those of :data:`HORIZONS` and ``"free_run"``.
    horizons : dict
        Horizon name -> length [s].
    free_run : list of ndarray (T, 2)
        The trajectory of each segment simulated from its first sample [rad].
    n_starts : int
        Start times pooled.
    traces : dict
        Horizon name -> list per segment of (sample index (n,), prediction (n, 2)).
    """

    model: str
    fits: dict
    horizons: dict
    free_run: list = field(default_factory=list)
    n_starts: int = 0
    traces: dict = field(default_factory=dict)  # horizon -> list per segment of (sample index (n,), yhat (n, 2))

    def to_dict(self) -> dict:
        """Model, horizons, start count and ``fit_<horizon>`` entries (JSON-ready)."""
        return {
            "model": self.model,
            "horizons_s": self.horizons,
            "n_starts": self.n_starts,
            **{f"fit_{k}": v for k, v in self.fits.items()},
        }


#: Prediction horizons of :func:`score` [s] (None: one sample).
HORIZONS = {"one_step": None, "0.1s": 0.1, "0.5s": 0.5, "1s": 1.0}


def kstep_predictions(model, seg: Segment, H: int, start_step: int) -> tuple[np.ndarray, np.ndarray]:
    """Predictions ``(W, H, 2)`` [rad] from start times every ``start_step`` samples, and the starts (W,)."""
    starts = np.arange(0, seg.n - H, max(1, start_step))
    if starts.size == 0:
        return np.zeros((0, H, 2)), starts
    return model.windows(seg, starts, H), starts


def _moved(y: np.ndarray, tol: float = 0.02) -> bool:
    return bool(np.ptp(y) > tol)


def score(model, segments: list[Segment], *, start_step: float = 0.05, horizons=None, free_run: bool = True) -> Score:
    """k-step-ahead and free-run fit of ``model`` on ``segments``.

    For each horizon h (one sample, 0.1, 0.5, 1 s by default): from the measured
    state at start times every ``start_step`` seconds, simulate with the logged
    voltages and compare the angles at t + h; fit pooled over all start times
    (``fit = 100 (1 - ||y - yhat|| / ||y - mean(y)||)``). Free run: each segment
    simulated from its first sample to its end.
    """
    horizons = dict(HORIZONS if horizons is None else horizons)
    dt = segments[0].dt
    hs = {k: (1 if v is None else max(1, int(round(v / dt)))) for k, v in horizons.items()}
    Hmax = max(hs.values())
    ys = {k: [] for k in hs}
    yh = {k: [] for k in hs}
    traces = {k: [] for k in hs}
    n_starts = 0
    for seg in segments:
        P, starts = kstep_predictions(model, seg, Hmax, max(1, int(round(start_step / dt))))
        n_starts += starts.size
        for k, h in hs.items():
            if starts.size:
                ys[k].append(seg.q[starts + h])
                yh[k].append(P[:, h - 1])
                traces[k].append((starts + h, P[:, h - 1]))
    fits = {}
    for k in hs:
        if not ys[k]:
            fits[k] = {"pitch": None, "yaw": None}
            continue
        Y, Yh = np.concatenate(ys[k]), np.concatenate(yh[k])
        fits[k] = {
            ax: (_nan_none(fit_percent(Y[:, j], Yh[:, j])) if _moved(Y[:, j]) else None)
            for j, ax in enumerate(("pitch", "yaw"))
        }
    runs = []
    if free_run:
        Y, Yh = [], []
        for seg in segments:
            if seg.n < 2:
                continue
            P = model.windows(seg, np.array([0]), seg.n - 1)[0]
            runs.append(np.concatenate([seg.q[:1], P]))
            Y.append(seg.q)
            Yh.append(runs[-1])
        Y, Yh = np.concatenate(Y), np.concatenate(Yh)
        fits["free_run"] = {
            ax: (_nan_none(fit_percent(Y[:, j], Yh[:, j])) if _moved(Y[:, j]) else None)
            for j, ax in enumerate(("pitch", "yaw"))
        }
    return Score(
        model=getattr(model, "name", "model"),
        fits=fits,
        horizons={k: hs[k] * dt for k in hs},
        free_run=runs,
        n_starts=n_starts,
        traces=traces,
    )


def _nan_none(v: float):
    return None if not np.isfinite(v) else round(float(v), 3)
