"""Calibrate the hardware plant from logged runs: :class:`RigCalibrator`.

Every log is split into a training part and a held-out part (the last ``holdout``
fraction); the plant is fitted on the training parts only
(:class:`aero2sim.identification.Calibrator`), and the paper model, the Table-1
model, the uncalibrated hardware plant and the calibrated one are scored on the
held-out parts.
"""

from __future__ import annotations

from aero2sim import identification as ident
from aero2sim.identification import PITCH_COUNT
from aero2sim.params import HardwareParams

from ..run import Run
from .document import calibration_document
from .errors import CalibrationError
from .prepare import PreparedLog, prepare_run
from .reference import calibration_reference
from .result import Calibration
from .scoring import score_models
from .validate import open_loop_check, validate_params

__all__ = ["RigCalibrator"]


class RigCalibrator:
    """Calibrate on the first ``1 - holdout`` of each log; score every model on the rest.

    Settings only here (scikit-learn style); :meth:`fit` does the work.

    Parameters
    ----------
    holdout : float
        Fraction at the end of each log kept out of the fit and used for the fit
        figures (0 <= holdout < 1; 0 reports no held-out figures).
    prior : HardwareParams, optional
        Starting point and value of everything not fitted.
    free : iterable of str, optional
        Parameters to consider (default: all of :data:`aero2sim.identification.FITTABLE`).
    signs : "auto" or (int, int)
        See :func:`~pipeline.calibration.prepare.prepare_run`.
    horizon : float
        Window of the simulation-error fit [s].
    long_horizon : float, "auto" or None
        Windows of the long-window stage on open-loop logs [s] ("auto": one period
        of the training data's oscillation; None: off); see
        :class:`aero2sim.identification.Calibrator`.
    rate_window : float or "auto"
        Window of the causal rate estimates [s] (see :func:`~pipeline.calibration.prepare.prepare_run`).
    n_sub, n_sub_score : int
        Plant substeps per sample in the fit and in scoring.
    n_boot : int
        Block-bootstrap replicates for the standard errors (0: Jacobian only).
    seed : int
        Seed of the bootstrap.
    score_step : float
        Spacing of the start times of k-step predictions [s].
    fit_offsets : bool
        Fit a pitch offset per log.

    Attributes
    ----------
    calibration_ : Calibration
        Everything the fit knows: result, prepared logs, splits, held-out scores.
    calibrator_ : aero2sim.identification.Calibrator
        The fitted plant calibrator (training parts only).
    params_ : HardwareParams
        The calibrated parameters.
    """

    def __init__(
        self,
        *,
        holdout: float = 0.5,
        prior: HardwareParams | None = None,
        free=None,
        signs="auto",
        horizon: float = 1.0,
        long_horizon: float | str | None = "auto",
        rate_window="auto",
        n_sub: int = 1,
        n_sub_score: int = 2,
        n_boot: int = 0,
        seed: int = 0,
        score_step: float = 0.05,
        fit_offsets: bool = True,
    ):
        self.holdout = holdout
        self.prior = prior
        self.free = free
        self.signs = signs
        self.horizon = horizon
        self.long_horizon = long_horizon
        self.rate_window = rate_window
        self.n_sub = n_sub
        self.n_sub_score = n_sub_score
        self.n_boot = n_boot
        self.seed = seed
        self.score_step = score_step
        self.fit_offsets = fit_offsets

    @property
    def params_(self) -> HardwareParams:
        """The calibrated parameters (with the pitch stop, where one was seen)."""
        return self.calibration_.params

    def fit(self, runs: list[Run], names: list[str] | None = None) -> RigCalibrator:
        """Calibrate on ``runs``: logs of one rig configuration (they share every plant parameter; each has
        its own pitch offset). ``names``: one per run (default: file stems); must be unique.

        Sets :attr:`calibration_` and returns ``self``.

        Raises
        ------
        CalibrationError
            No log, a bad ``holdout``, names that are not one per run or not unique, mixed sample rates,
            a training or held-out part too short.
        """
        holdout = self.holdout
        if not runs:
            raise CalibrationError("calibration needs at least one log")
        if not (isinstance(holdout, (int, float)) and 0.0 <= holdout < 1.0):
            raise CalibrationError(f"holdout must be a fraction in [0, 1); got {holdout!r}")
        logs = self._prepare(runs, names)
        train, test, splits = self._split(logs)
        prior = self.prior or HardwareParams()
        self.calibrator_ = ident.Calibrator(
            prior,
            free=self.free,
            fit_offsets=self.fit_offsets,
            onset_logs=[lg.name for lg in logs if lg.constant_voltage],
            horizon=self.horizon,
            long_horizon=self.long_horizon,
            n_sub=self.n_sub,
            n_boot=self.n_boot,
            seed=self.seed,
        ).fit(train)
        res = self.calibrator_.result_
        self._pitch_stop(res, logs, prior)
        scores, per_log, open_loop = {}, {}, {}
        if test:
            scores, per_log = score_models(res, prior, logs, test, self.n_sub_score, self.score_step)
            for lg in logs:
                if lg.name in test and lg.stop is None:
                    open_loop[lg.name] = open_loop_check(
                        res.params,
                        res.offset(lg.name),
                        test[lg.name],
                        per_log[lg.name].get("calibrated"),
                        per_log[lg.name].get("paper"),
                    )
        settings = {
            "holdout": holdout,
            "horizon_s": self.horizon,
            "long_horizon_s": self.long_horizon,
            "rate_window_s": self.rate_window,
            "n_sub_fit": self.n_sub,
            "n_sub_score": self.n_sub_score,
            "score_step_s": self.score_step,
            "bootstrap": self.n_boot,
            "seed": self.seed,
            "signs": self.signs if self.signs == "auto" else list(self.signs),
        }
        self.calibration_ = Calibration(res, logs, holdout, splits, scores, per_log, open_loop, settings, test)
        self.calibration_.reference = calibration_reference(self.calibration_)
        return self

    def score(self, run: Run, name: str | None = None, *, score_step: float | None = None) -> dict:
        """Fit figures of the calibrated parameters on ``run`` (only its held-out part if it was a training
        log), next to the paper's and Table 1's models: :func:`~pipeline.calibration.validate.validate_params`
        with this calibration's metadata, as ``aero2 calibrate --validate`` does with its file.

        ``score_step`` [s]: spacing of the prediction start times (default: this calibrator's).
        """
        meta = calibration_document(self.calibration_)["calibration"]
        step = self.score_step if score_step is None else score_step
        return validate_params(run, self.params_, meta, name=name, score_step=step, n_sub=self.n_sub_score)

    # ---------------------------------------------------------------------------------- stages
    def _prepare(self, runs: list[Run], names: list[str] | None) -> list[PreparedLog]:
        """Every run in the plant's conventions, names unique, one sample rate."""
        names = list(names) if names is not None else [None] * len(runs)
        if len(names) != len(runs):
            raise CalibrationError(f"{len(names)} names for {len(runs)} logs")
        logs = [prepare_run(r, n, signs=self.signs, rate_window=self.rate_window) for r, n in zip(runs, names)]
        seen = set()
        for lg in logs:
            if lg.name in seen:
                raise CalibrationError(f"two logs are named {lg.name!r}; give them distinct names")
            seen.add(lg.name)
        dts = {round(lg.segment.dt, 9) for lg in logs}
        if len(dts) != 1:
            raise CalibrationError(
                f"the logs have different sample rates ({', '.join(f'{1 / d:g} Hz' for d in dts)}); "
                "resample them to one rate"
            )
        return logs

    def _split(self, logs: list[PreparedLog]) -> tuple[list, dict, dict]:
        """Training segments, held-out segments (by log) and ``(n_train, n_total)`` per log."""
        holdout = self.holdout
        dt = logs[0].segment.dt
        min_train = int(round((self.horizon + 0.5) / dt))
        train, test, splits = [], {}, {}
        for lg in logs:
            n = lg.segment.n
            k = int(round(n * (1.0 - holdout)))
            if holdout > 0 and n - k < int(round(1.5 / dt)):
                raise CalibrationError(
                    f"{lg.name}: the held-out part ({(n - k) * dt:.2f} s) is shorter than 1.5 s; "
                    "use a smaller --holdout or a longer log"
                )
            if k < min_train:
                raise CalibrationError(
                    f"{lg.name}: the training part ({k * dt:.2f} s) is shorter than "
                    f"{self.horizon + 0.5:g} s; use a smaller --holdout or a longer log"
                )
            train.append(lg.segment.slice(0, k))
            if holdout > 0:
                test[lg.name] = lg.segment.slice(k, n)
            splits[lg.name] = (k, n)
        return train, test, splits

    @staticmethod
    def _pitch_stop(res: ident.CalibrationResult, logs: list[PreparedLog], prior: HardwareParams) -> None:
        """The pitch limit from the stop plateaus seen (plant frame: plus each log's offset), else the prior's."""
        stops = [abs(lg.stop) for lg in logs if lg.stop is not None]
        if stops:
            lim = max(abs(lg.stop + res.offset(lg.name)) for lg in logs if lg.stop is not None)
            res.params = res.params.replace(pitch_limit=float(lim))
            res.fitted["pitch_limit"] = {
                "value": float(lim),
                "stderr": float(PITCH_COUNT),
                "prior": prior.pitch_limit,
                "rel_stderr": float(PITCH_COUNT / lim),
                "method": "pitch plateau under thrust",
            }
            res.kept_prior.pop("pitch_limit", None)
        else:
            res.kept_prior["pitch_limit"] = "the pitch never rested on a stop under thrust"
