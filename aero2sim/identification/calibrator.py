"""The calibration: :class:`Calibrator`, one method per stage.

1. **Equation error** (:meth:`Calibrator._equation_error_stage`): the starting point
   (:func:`~aero2sim.identification.equation_error.equation_error`).
2. **Short windows** (:meth:`Calibrator._short_window_stage`): simulation error over
   windows of ``horizon`` seconds, every parameter the data excite, the pitch offsets,
   the switch-on times and each window's initial rates
   (:class:`~aero2sim.identification.simulation_error.SimulationErrorProblem`). It
   starts from the equation-error estimates where they predict better than the prior,
   and each pre-sliding stiffness from a grid search (:meth:`Calibrator._dahl_start_stage`).
3. **Long windows** (:meth:`Calibrator._long_window_stage`): on open-loop logs, the
   body's slow dynamics refit over windows of one oscillation period at 100 Hz
   (:mod:`~aero2sim.identification.long_window`).
4. **Pruning** (:meth:`Calibrator._pruning_stage`, after every fit): what the data do
   not determine reverts to the prior and the rest is refit
   (:func:`~aero2sim.identification.uncertainty.undetermined`).

Standard errors come from the Jacobian with a cluster-robust covariance
(:mod:`~aero2sim.identification.uncertainty`), optionally a block bootstrap.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..params import HardwareParams
from .dahl_start import dahl_start
from .equation_error import EquationErrorResult, equation_error
from .excitation import excitation, signal_weights, unexcited
from .long_window import (
    LONG_GATE,
    LONG_MAX_CHANGES,
    LONG_RATE_WINDOW,
    oscillation_period,
    voltage_change_fraction,
    window_fit,
)
from .prediction import HardwareModel, Score, score
from .result import CalibrationResult
from .segments import Segment, guess_onset
from .simulation_error import SimulationErrorProblem, robust_weighted
from .specs import BODY, FITTABLE, OFFSET_SPEC, PARAM_SPECS, rel_stderr
from .uncertainty import Undetermined, block_bootstrap, covariance, undetermined

__all__ = ["Calibrator", "StageFit"]

#: Rounds of "revert what is undetermined, refit" after a stage's first fit.
_PRUNING_ROUNDS = 4


@dataclass
class StageFit:
    """A simulation-error fit as it ended (the last, pruned problem).

    Attributes
    ----------
    problem : SimulationErrorProblem
    x : ndarray (n,)
        Its solution (search variables).
    jac : ndarray (m, n)
        Robust (IRLS-weighted) Jacobian at ``x``; (0, 0) when nothing was fitted.
    cov : ndarray (n, n)
        Covariance of the search variables; zeros when nothing was fitted.
    nfev : int
        Function evaluations of ``least_squares``.
    """

    problem: SimulationErrorProblem
    x: np.ndarray
    jac: np.ndarray
    cov: np.ndarray
    nfev: int = 0


@dataclass
class _Fit:
    """What one :meth:`Calibrator.fit` knows while it runs (the stages read and extend it)."""

    segments: list
    dt: float
    prior: HardwareParams  # the user's prior (with the pitch limit set)
    sim_prior: HardwareParams  # the prior as simulated: no residual rotor imbalance
    exc: dict
    names: list  # parameters to fit
    kept: dict  # name -> why it keeps the prior
    H: int  # short-window length [samples]
    step: int  # short-window spacing [samples]
    weights: list = field(default_factory=list)
    logs: list = field(default_factory=list)  # logs with a fitted pitch offset
    onset_logs: list = field(default_factory=list)  # logs with a fitted switch-on time
    notes: list = field(default_factory=list)
    stages: list = field(default_factory=list)
    owner: dict = field(default_factory=dict)  # fitted name -> the StageFit that gives its value and error
    params: HardwareParams | None = None
    offsets: dict = field(default_factory=dict)
    onsets: dict = field(default_factory=dict)
    nfev: int = 0
    long_horizon: float | str | None = None  # the long-window horizon as resolved ("auto" -> seconds)


class Calibrator:
    """Fit the hardware plant to logged segments (equation error, then simulation error).

    Settings only here; :meth:`fit` runs the stages (module docstring).

    Parameters
    ----------
    prior : HardwareParams, optional
        Starting point and value of every parameter not fitted (default: the
        manual's and Table 1's values).
    free : iterable of str, optional
        Parameters to consider (default :data:`~aero2sim.identification.specs.FITTABLE`);
        those the data do not excite are dropped with a reason in ``kept_prior``.
    fit_offsets : bool
        Fit a pitch offset per log (needs pitch excitation).
    onset_logs : iterable of str
        Logs whose voltage is constant from the first sample: their switch-on
        time is fitted.
    horizon : float
        Window length of the simulation-error fit [s].
    window_step : float, optional
        Spacing of window starts [s] (default ``horizon``: windows tile the data).
    stride : int
        Compare every ``stride``-th sample of a window.
    n_sub : int
        Plant substeps per sample in the fit (the plant's explicit midpoint rule
        at the 2 ms sample period is accurate enough: fits with 1 and 2 substeps
        agree within a tenth of a standard error on the synthetic PD case).
    burn_in : float
        Motor-only run before each window when the speed is not logged [s].
    block : float
        Length of the window blocks treated as independent for the standard errors [s].
    max_rel_se : float
        Fitted parameters with a larger relative standard error keep the prior.
    max_offset_se : float
        Pitch offsets with a larger standard error [rad] are fixed at 0 (checked first).
    max_nfev : int
        Iteration cap of ``least_squares``.
    n_boot : int
        Block-bootstrap replicates (0: none).
    seed : int
        Seed of the bootstrap.
    use_speed : bool
        Include logged rotor speeds in the simulation error.
    fit_rates : bool
        Estimate each window's initial pitch/yaw rate with the parameters
        (differentiated encoder angles are noisy; their errors would bias damping
        and friction).
    pitch_limit : float, optional
        Measured pitch stop (plant frame) to set; else the prior's.
    long_horizon : float, "auto" or None
        Windows of the long-window stage [s] ("auto": one period of the training
        data's oscillation; None: no such stage). It runs on open-loop logs only.
    long_dt : float
        Sample period of the long-window stage [s] (voltages averaged over it).
    tr_solver : {"lsmr", "exact"}
        Trust-region subproblem solver of ``least_squares``.
    loss, f_scale
        Robust loss of ``least_squares`` on the normalised residuals (each signal
        divided by its standard deviation over the segment): windows the model
        cannot follow (e.g. stiction at a start from rest) are down-weighted
        instead of bending every parameter.

    Attributes
    ----------
    result_ : CalibrationResult
        Everything the fit found (set by :meth:`fit`).
    params_ : HardwareParams
        The calibrated parameters (``result_.params``).
    """

    def __init__(
        self,
        prior: HardwareParams | None = None,
        *,
        free=None,
        fit_offsets: bool = True,
        onset_logs=(),
        horizon: float = 1.0,
        window_step: float | None = None,
        stride: int = 10,
        n_sub: int = 1,
        burn_in: float = 1.0,
        block: float = 2.0,
        max_rel_se: float = 1.0,
        max_offset_se: float = 0.05,
        max_nfev: int = 40,
        n_boot: int = 0,
        seed: int = 0,
        use_speed: bool = True,
        fit_rates: bool = True,
        pitch_limit: float | None = None,
        long_horizon: float | str | None = "auto",
        long_dt: float = 0.01,
        tr_solver: str = "lsmr",
        loss: str = "soft_l1",
        f_scale: float = 0.1,
    ):
        self.prior = prior
        self.free = free
        self.fit_offsets = fit_offsets
        self.onset_logs = onset_logs
        self.horizon = horizon
        self.window_step = window_step
        self.stride = stride
        self.n_sub = n_sub
        self.burn_in = burn_in
        self.block = block
        self.max_rel_se = max_rel_se
        self.max_offset_se = max_offset_se
        self.max_nfev = max_nfev
        self.n_boot = n_boot
        self.seed = seed
        self.use_speed = use_speed
        self.fit_rates = fit_rates
        self.pitch_limit = pitch_limit
        self.long_horizon = long_horizon
        self.long_dt = long_dt
        self.tr_solver = tr_solver
        self.loss = loss
        self.f_scale = f_scale

    # ---------------------------------------------------------------------------------- public
    @property
    def params_(self) -> HardwareParams:
        """The calibrated parameters (``result_.params``)."""
        return self.result_.params

    def fit(self, segments: list[Segment]) -> Calibrator:
        """Calibrate on ``segments`` (training data, one rig configuration, one sample period).

        Sets :attr:`result_` and returns ``self``.

        Raises
        ------
        ParameterError
            No segment, mixed sample periods, a parameter that is not fittable, a
            horizon shorter than ``stride`` samples or data shorter than one window.
        """
        t_start = time.perf_counter()
        fit = self._start(segments)
        eq = self._equation_error_stage(fit)
        short = self._short_window_stage(fit, eq)
        self._long_window_stage(fit, short)
        self.result_ = self._result(fit, short, eq)
        self.result_.elapsed = time.perf_counter() - t_start
        return self

    def model(self, log: str = "log", n_sub: int = 2, name: str = "calibrated") -> HardwareModel:
        """The calibrated plant for predictions on log ``log`` (its pitch offset and switch-on time)."""
        res = self.result_
        return HardwareModel(res.params, res.offset(log), n_sub, name, onset=res.onsets.get(log))

    def score(self, segment: Segment, *, start_step: float = 0.05, n_sub: int = 2) -> Score:
        """k-step-ahead and free-run fit of the calibrated plant on ``segment``
        (:func:`~aero2sim.identification.prediction.score`)."""
        return score(self.model(segment.log, n_sub), [segment], start_step=start_step)

    # ---------------------------------------------------------------------------------- stages
    def _start(self, segments: list[Segment]) -> _Fit:
        """Check the data and settings; the excitation and which parameters keep the prior from the outset."""
        if not segments:
            raise ParameterError("calibrate needs at least one Segment")
        dts = {round(s.dt, 12) for s in segments}
        if len(dts) != 1:
            raise ParameterError(f"all segments must share one sample period; got {sorted(dts)}")
        dt = segments[0].dt
        prior = self.prior or HardwareParams()
        if self.pitch_limit is not None:
            prior = prior.replace(pitch_limit=float(self.pitch_limit))
        free = set(FITTABLE if self.free is None else self.free)
        unknown = free - set(FITTABLE)
        if unknown:
            raise ParameterError(f"cannot fit {sorted(unknown)}; fittable parameters: {', '.join(FITTABLE)}")
        exc = excitation(segments)
        kept = unexcited(free, exc)
        names = [n for n in FITTABLE if n in free and n not in kept]
        H = int(round(self.horizon / dt))
        if H < self.stride:
            raise ParameterError(f"horizon {self.horizon} s is shorter than {self.stride} samples")
        step = int(round((self.window_step if self.window_step is not None else self.horizon) / dt))
        return _Fit(
            segments=segments,
            dt=dt,
            prior=prior,
            sim_prior=prior.replace(residual_imbalance=0.0),
            exc=exc,
            names=names,
            kept=kept,
            H=H,
            step=step,
        )

    def _equation_error_stage(self, fit: _Fit) -> EquationErrorResult:
        """Stage 1, and what the simulation error will fit: signal weights, offset and onset logs."""
        eq = equation_error(fit.segments, fit.sim_prior, set(fit.names), exc=fit.exc)
        # weights: 1/scale of each signal (signals that never moved are left out)
        fit.weights = signal_weights(fit.segments, fit.exc)
        if not any(w[0] > 0 or w[1] > 0 for w in fit.weights):
            fit.notes.append("no angle moved: nothing to fit by simulation error; the prior is kept")
        fit.logs = sorted({s.log for s in fit.segments}) if (self.fit_offsets and fit.exc["pitch"]) else []
        fit.onset_logs = [g for g in self.onset_logs if any(s.log == g for s in fit.segments)]
        return eq

    def _short_window_stage(self, fit: _Fit, eq: EquationErrorResult) -> StageFit:
        """Stage 2: simulation error over short windows, all parameters."""
        onsets = {g: guess_onset(fit.segments, g) for g in fit.onset_logs}
        prob = self._problem(
            fit,
            fit.segments,
            fit.weights,
            fit.names,
            fit.logs,
            fit.onset_logs,
            fit.H,
            fit.step,
            self.use_speed,
            self.block,
            self.fit_rates,
        )
        short = self._solve(fit, prob, fit.sim_prior, {}, onsets, eq_start=eq.params)
        fit.params, fit.offsets, fit.onsets = short.problem.decode(short.x)
        fit.stages.append(
            {
                "horizon_s": self.horizon,
                "dt_s": fit.dt,
                "windows": short.problem.n_windows,
                "nfev": short.nfev,
                "fitted": list(short.problem.names),
            }
        )
        fit.owner = {n: short for n in short.problem.names}
        fit.nfev = short.nfev
        return short

    def _long_window_stage(self, fit: _Fit, short: StageFit) -> None:
        """Stage 3: the body's slow dynamics over long windows (open-loop logs, if the short fit reaches)."""
        body = [n for n in fit.names if n in BODY]
        changes = voltage_change_fraction(fit.segments)
        ready = bool(body and short.problem.n and short.jac.size)
        long_horizon = self.long_horizon
        if long_horizon == "auto" and ready and changes <= LONG_MAX_CHANGES:
            long_horizon = round(oscillation_period(fit.segments, fit.exc), 2)
            fit.notes.append(f"long windows of {long_horizon:g} s: one period of the oscillation in the training data")
        fit.long_horizon = long_horizon
        if not (long_horizon and ready):
            return
        if changes > LONG_MAX_CHANGES:
            fit.notes.append(
                f"long-window stage skipped: the voltages change in {100 * changes:.0f} % of the samples "
                "(feedback control): the short windows see the slow dynamics through the loop, and "
                f"averaging the voltages to {self.long_dt:g} s ahead of the motors' current limit would "
                "bias the gains"
            )
            return
        dt = fit.dt
        f = max(1, int(round(self.long_dt / dt)))
        segL = [
            s.decimated(
                f, onset=fit.onsets.get(s.log), offset=fit.offsets.get(s.log, 0.0), rate_window=LONG_RATE_WINDOW
            )
            for s in fit.segments
        ]
        HL = int(round(long_horizon / (dt * f)))
        stepL = max(HL // 2, 1)
        ok = [s for s in segL if s.n > HL + 1]
        fitL = window_fit(fit.params, ok, HL, stepL, self.stride, self.burn_in) if ok else {}
        moved = [ax for ax in ("pitch", "yaw") if fit.exc[ax]]
        if not ok:
            fit.notes.append(f"long-window stage skipped: no segment is longer than {long_horizon:g} s")
            return
        if any(fitL.get(ax) is None or fitL[ax] < LONG_GATE for ax in moved):
            fit.notes.append(
                f"long-window stage skipped: with the logged voltages replayed, the short-window fit "
                f"predicts the angles {long_horizon:g} s ahead at "
                + ", ".join(f"{ax} " + ("n/a" if fitL.get(ax) is None else f"{fitL[ax]:.0f} %") for ax in moved)
                + f" (< {LONG_GATE:g} %): the log does not determine the slow dynamics without its "
                "feedback (closed loop), and the short-window estimates are kept"
            )
            return
        for n in body:
            fit.kept.pop(n, None)
        # a stiffness reverted by the short windows starts again from the prior 0 (searched by the grid)
        wL = signal_weights(ok, fit.exc, speed=False)
        probL = self._problem(fit, ok, wL, body, [], [], HL, stepL, False, max(self.block, long_horizon), False)
        longf = self._solve(fit, probL, fit.params, {}, {})
        pL, _, _ = longf.problem.decode(longf.x)
        fit.params = fit.params.replace(**{n: getattr(pL, n) for n in body})
        for n in body:
            fit.owner.pop(n, None)
        fit.owner.update({n: longf for n in longf.problem.names})
        fit.nfev += longf.nfev
        after = window_fit(fit.params, ok, HL, stepL, self.stride, self.burn_in)
        fit.stages.append(
            {
                "horizon_s": long_horizon,
                "dt_s": dt * f,
                "windows": longf.problem.n_windows,
                "nfev": longf.nfev,
                "fitted": list(longf.problem.names),
                "fit_before": {k: round(v, 2) for k, v in fitL.items() if v is not None},
                "fit_after": {k: round(v, 2) for k, v in after.items() if v is not None},
            }
        )
        fit.notes.append(
            f"long-window stage: {longf.problem.n_windows} windows of {long_horizon:g} s at "
            f"{1 / (dt * f):g} Hz refit {', '.join(longf.problem.names) or 'nothing'}; fit "
            f"{long_horizon:g} s ahead (training) "
            + ", ".join(f"{ax} {fitL[ax]:.1f} -> {after[ax]:.1f} %" for ax in moved)
        )

    def _dahl_start_stage(self, fit: _Fit, prob: SimulationErrorProblem, x0: np.ndarray) -> np.ndarray:
        """Start of each pre-sliding stiffness being fitted (:func:`~aero2sim.identification.dahl_start.dahl_start`)."""
        start = dahl_start(prob, x0, self.loss, self.f_scale)
        fit.notes.extend(start.notes)
        return start.x

    def _pruning_stage(
        self, fit: _Fit, prob: SimulationErrorProblem, x0: np.ndarray, eq_start: HardwareParams | None
    ) -> StageFit:
        """Solve; while the data leave pitch offsets or parameters undetermined, revert them and refit."""
        nfev = 0
        for attempt in range(_PRUNING_ROUNDS + 1):
            sol = prob.least_squares(
                x0, max_nfev=self.max_nfev, loss=self.loss, f_scale=self.f_scale, tr_solver=self.tr_solver
            )
            nfev += sol.nfev
            x = sol.x
            J, r = robust_weighted(prob.jac_at(x), prob.fun(x), self.loss, self.f_scale)
            cov = covariance(prob, J, r)
            if attempt == _PRUNING_ROUNDS:  # the last pruned problem is solved, not pruned again
                break
            bad = undetermined(prob, x, cov, self.max_rel_se, self.max_offset_se)
            if not bad:
                break
            self._revert(fit, bad)
            prob, x0 = self._without(fit, prob, x, bad, eq_start)
            if prob.n == 0:
                return StageFit(prob, x0, np.zeros((0, 0)), np.zeros((0, 0)), nfev)
            x0 = self._dahl_start_stage(fit, prob, x0)
        return StageFit(prob, x, J, cov, nfev)

    # ---------------------------------------------------------------------------------- helpers
    def _problem(
        self,
        fit: _Fit,
        segs: list[Segment],
        weights: list,
        names: list,
        logs: list,
        onset_logs: list,
        H: int,
        step: int,
        use_speed: bool,
        block: float,
        fit_rates: bool,
    ) -> SimulationErrorProblem:
        """The simulation-error problem over windows of ``H`` samples every ``step`` of ``segs``."""
        dt = segs[0].dt
        prob = SimulationErrorProblem(
            segs,
            fit.sim_prior,
            names,
            logs,
            onset_logs,
            stride=self.stride,
            n_sub=self.n_sub,
            horizon=H,
            window_step=max(step, 1),
            weights=weights,
            use_speed=use_speed,
            block=block,
            burn_in=int(round(self.burn_in / dt)),
            fit_rates=fit_rates,
        )
        if prob.n_windows == 0:
            raise ParameterError(f"the calibration data are shorter than one {H * dt:g} s window")
        return prob

    def _solve(
        self,
        fit: _Fit,
        prob: SimulationErrorProblem,
        start: HardwareParams,
        offsets: dict,
        onsets: dict,
        eq_start: HardwareParams | None = None,
    ) -> StageFit:
        """Simulation-error fit of ``prob`` from ``start`` (or ``eq_start`` where it predicts better),
        pre-sliding stiffness started by grid, then pruned (:meth:`_pruning_stage`)."""
        lo, hi = prob.bounds()
        if prob.n == 0 or not any(w[0] > 0 or w[1] > 0 for w in prob.weights):
            return StageFit(
                prob,
                np.clip(prob.encode(start, offsets, onsets), lo, hi),
                np.zeros((0, 0)),
                np.zeros((prob.n, prob.n)),
                0,
            )
        x0 = np.clip(prob.encode(start, offsets, onsets), lo, hi)
        if eq_start is not None:  # the equation-error estimates, where they predict better than the start
            x_eq = np.clip(prob.encode(eq_start, offsets, onsets), lo, hi)
            costs = 0.5 * np.sum(prob.residuals_batch(np.stack([x0, x_eq])) ** 2, 1)
            x0 = x_eq if costs[1] <= costs[0] else x0
            if costs[1] > costs[0]:
                fit.notes.append("equation-error estimates predicted worse than the prior; started from the prior")
        x0 = self._dahl_start_stage(fit, prob, x0)
        return self._pruning_stage(fit, prob, x0, eq_start)

    def _revert(self, fit: _Fit, bad: Undetermined) -> None:
        """Say why each undetermined offset is fixed at 0 and each undetermined parameter keeps the prior."""
        for g, se in bad.offsets.items():
            fit.notes.append(
                f"pitch offset of {g} not determined by the data (standard error "
                f"{se:.3g} rad > {self.max_offset_se:g} rad): fixed at 0"
            )
        for n, rel in bad.params:
            if rel is None:
                fit.kept[n] = (
                    "at the stiff end: the pre-sliding zone C/sigma came out below one encoder count "
                    f"(or sigma at its bound {PARAM_SPECS[n].hi:g} N m/rad): indistinguishable from "
                    "plain Coulomb friction, which is kept"
                )
            else:
                fit.kept[n] = (
                    f"poorly determined by these data (relative standard error {100 * rel:.0f} % "
                    f"> {100 * self.max_rel_se:.0f} %)"
                )

    @staticmethod
    def _without(
        fit: _Fit, prob: SimulationErrorProblem, x: np.ndarray, bad: Undetermined, eq_start: HardwareParams | None
    ) -> tuple[SimulationErrorProblem, np.ndarray]:
        """``prob`` without what ``bad`` names, and its start: the solution ``x`` with the reverted parameters at
        the prior (and, if an offset was dropped, the body back at the equation-error start)."""
        reverted = dict(bad.params)
        keep_names = [n for n in prob.names if n not in reverted]
        p_cur, off_cur, on_cur = prob.decode(x)
        rates_cur = prob.rates(x)
        p_cur = p_cur.replace(**{n: getattr(fit.sim_prior, n) for n in reverted})
        if bad.offsets and eq_start is not None:  # back to the equation-error start for what the offset distorted
            p_cur = p_cur.replace(**{n: getattr(eq_start, n) for n in keep_names if n in BODY})
        prob = prob.restricted(keep_names, [g for g in prob.logs if g not in bad.offsets])
        lo, hi = prob.bounds()
        return prob, np.clip(prob.encode(p_cur, off_cur, on_cur, rates_cur), lo, hi)

    def _result(self, fit: _Fit, short: StageFit, eq: EquationErrorResult) -> CalibrationResult:
        """Values and standard errors of every fitted parameter (from the stage that owns it), offsets, bootstrap."""
        prob, res_x, J, cov = short.problem, short.x, short.jac, short.cov
        prior = fit.prior
        params = fit.params.replace(residual_imbalance=prior.residual_imbalance)
        fitted, off_out = {}, {}
        boot = None
        r0 = prob.fun(res_x) if prob.n and J.size else None
        cost = float(0.5 * r0 @ r0) if r0 is not None else float("nan")
        if self.n_boot and prob.n and J.size:
            boot = block_bootstrap(prob, res_x, self.n_boot, self.seed, self.block, fit.dt)
            _, boot_se = prob.values_se(res_x, np.atleast_2d(np.cov(boot.T)))
            boot_se = dict(zip(prob.names, boot_se))
        for n in fit.names:
            if n not in fit.owner:
                continue
            own = fit.owner[n]
            pr = own.problem
            vals, ses = pr.values_se(own.x, own.cov)
            i = pr.names.index(n)
            spec = PARAM_SPECS[n]
            val, sev = vals[i], ses[i]
            fitted[n] = {
                "value": val,
                "stderr": sev,
                "prior": float(getattr(prior, n)),
                "rel_stderr": rel_stderr(spec, val, sev),
            }
            if pr is not prob:
                fitted[n]["method"] = (
                    f"simulation error, {fit.long_horizon:.3g} s windows at {1 / pr.segments[0].dt:.0f} Hz"
                )
            if boot is not None and n in boot_se and pr is prob:
                fitted[n]["bootstrap_stderr"] = boot_se[n]
        se = np.sqrt(np.maximum(np.diag(cov), 0)) if cov.size else np.zeros(prob.n)
        k = len(prob.names)
        for j, g in enumerate(prob.logs):
            off_out[g] = {"value": float(fit.offsets[g]), "stderr": float(OFFSET_SPEC.scale * se[k + j])}
        for g in sorted({s.log for s in fit.segments}):
            off_out.setdefault(g, {"value": 0.0, "stderr": None})
        kept_out = {n: fit.kept[n] for n in FITTABLE if n in fit.kept and n not in fitted}
        return CalibrationResult(
            params=params,
            prior=prior,
            fitted=fitted,
            kept_prior=kept_out,
            offsets=off_out,
            onsets={g: float(v) for g, v in fit.onsets.items()},
            stage1=eq.estimates,
            cost=cost,
            n_windows=sum(s["windows"] for s in fit.stages),
            nfev=fit.nfev,
            bootstrap=None if boot is None else {"replicates": self.n_boot},
            notes=fit.notes,
            stages=fit.stages,
        )
