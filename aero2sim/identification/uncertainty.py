"""Uncertainty of the simulation-error estimates, and the rule that reverts undetermined ones to the prior.

Standard errors come from the Jacobian with a cluster-robust (sandwich)
covariance, windows grouped in blocks so that serially correlated residuals do
not shrink them (:func:`covariance`), or from a block bootstrap
(:func:`block_bootstrap`). Parameters the data do not determine keep the prior
(:func:`undetermined`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .simulation_error import SimulationErrorProblem
from .specs import DAHL_PAIRS, OFFSET_SPEC, PARAM_SPECS, rel_stderr

__all__ = [
    "MIN_CLUSTERS",
    "PRIOR_REJECT_Z",
    "cluster_covariance",
    "covariance",
    "autocorrelation_factor",
    "block_bootstrap",
    "zone_unresolved",
    "Undetermined",
    "undetermined",
]

#: Fewest independent clusters for the sandwich covariance (below: autocorrelation-inflated covariance).
MIN_CLUSTERS = 8
#: A parameter whose relative standard error exceeds ``max_rel_se`` keeps the prior only where the prior
#: lies within this many standard errors of the estimate (else the data reject the prior: a damping
#: estimated near 0 +- its error is not "undetermined" when the prior is 3 errors away).
PRIOR_REJECT_Z = 2.0


def cluster_covariance(J: np.ndarray, r: np.ndarray, clusters: np.ndarray, dof: int) -> np.ndarray:
    """Cluster-robust (sandwich) covariance (n, n) of least-squares estimates.

    ``J`` (m, n) and ``r`` (m,): Jacobian and residuals at the solution; ``clusters``
    (m,): the independent group of each residual; ``dof``: fitted parameters (for
    the small-sample correction ``G/(G-1) (m-1)/(m-dof)``).
    """
    JtJ = J.T @ J
    Ainv = np.linalg.pinv(JtJ)
    meat = np.zeros_like(JtJ)
    ug = np.unique(clusters)
    for g in ug:
        m = clusters == g
        sg = J[m].T @ r[m]
        meat += np.outer(sg, sg)
    G = len(ug)
    corr = G / max(G - 1, 1) * (len(r) - 1) / max(len(r) - dof, 1)
    return corr * Ainv @ meat @ Ainv


def covariance(prob: SimulationErrorProblem, J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Covariance of the search variables.

    Cluster-robust (sandwich), clusters being blocks of ``prob.block`` seconds of
    consecutive windows, where there are at least :data:`MIN_CLUSTERS` of them;
    with fewer (a few long windows) the sandwich has almost no degrees of freedom
    and comes out far too small, so the ordinary covariance ``s^2 (J'J)^-1`` is
    inflated by the residuals' autocorrelation within windows instead
    (:func:`autocorrelation_factor`).
    """
    per = max(1, int(round(prob.block / (prob.window_step * prob.segments[0].dt))))
    clusters = prob.window_ids // per
    if np.unique(clusters).size >= MIN_CLUSTERS:
        return cluster_covariance(J, r, clusters, J.shape[1])
    dof = max(r.size - J.shape[1], 1)
    s2 = float(r @ r) / dof
    return s2 * autocorrelation_factor(r, prob.block_shapes) * np.linalg.pinv(J.T @ J)


def autocorrelation_factor(r: np.ndarray, shapes: list) -> float:
    """Variance inflation ``1 + 2 sum_k (1 - k/K) rho_k`` (>= 1) of residuals correlated along each window.

    ``r`` is laid out as blocks of shape (windows, K samples, signals) per segment (``shapes``);
    ``rho_k`` is the lag-``k`` autocorrelation along the samples, pooled over windows and signals
    (Bartlett weights, all lags of a window).
    """
    c = None
    i = 0
    for W, K, S in shapes:
        x = r[i : i + W * K * S].reshape(W, K, S)
        i += W * K * S
        ck = np.array([np.sum(x[:, k:] * x[:, : K - k]) for k in range(K)])
        c = ck if c is None else c + ck  # one horizon per problem: every window has K samples
    if c is None or c[0] <= 0:
        return 1.0
    K = c.size
    rho = c[1:] / c[0]
    return float(max(1.0, 1.0 + 2.0 * np.sum((1.0 - np.arange(1, K) / K) * rho)))


def block_bootstrap(
    prob: SimulationErrorProblem, x: np.ndarray, n_boot: int, seed: int, block: float, dt: float
) -> np.ndarray:
    """Block-bootstrap replicates (n_boot, n) of the search vector: resample window blocks, one Gauss-Newton
    refit each.

    Blocks are ``block`` seconds of consecutive windows (sample period ``dt`` [s]); ``seed`` seeds the
    resampling (:func:`numpy.random.default_rng`).
    """
    rng = np.random.default_rng(seed)
    J = prob.jac(x)
    r = prob.fun(x)
    wid = prob.window_ids
    bl = wid // max(1, int(round(block / (prob.window_step * dt))))
    ub = np.unique(bl)
    reps = []
    for _ in range(n_boot):
        pick = rng.choice(ub, size=ub.size, replace=True)
        counts = np.bincount(np.searchsorted(ub, pick), minlength=ub.size)
        wts = counts[np.searchsorted(ub, bl)].astype(float)
        Jw = J * np.sqrt(wts)[:, None]
        rw = r * np.sqrt(wts)
        dx = np.linalg.lstsq(Jw, -rw, rcond=None)[0]
        reps.append(x + dx)
    return np.array(reps)


def zone_unresolved(prob: SimulationErrorProblem, x: np.ndarray, name: str) -> bool:
    """The fitted pre-sliding zone ``C / sigma`` of ``name``'s axis is below one encoder count, or sigma at
    (95 % of) its upper bound: no pre-sliding seen, plain Coulomb friction."""
    params, _, _ = prob.decode(x)
    j = 0 if name == "presliding_pitch" else 1
    sig = float(getattr(params, name))
    C = float(getattr(params, DAHL_PAIRS[j][1]))
    count = float(params.encoder_resolution[j])
    return sig >= 0.95 * PARAM_SPECS[name].hi or C / max(sig, 1e-300) < count


@dataclass
class Undetermined:
    """What a simulation-error solution leaves undetermined (:func:`undetermined`).

    Attributes
    ----------
    offsets : dict
        Log -> standard error [rad] of each pitch offset above ``max_offset_se`` (checked first: while
        one is undetermined, the parameters are not judged).
    params : list of (str, float or None)
        Parameters to revert to the prior, with their relative standard error (None: a pre-sliding
        zone below one encoder count, :func:`zone_unresolved`).
    """

    offsets: dict = field(default_factory=dict)
    params: list = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.offsets or self.params)


def undetermined(
    prob: SimulationErrorProblem, x: np.ndarray, cov: np.ndarray, max_rel_se: float, max_offset_se: float
) -> Undetermined:
    """The identifiability rule: which pitch offsets and parameters the data do not determine at ``x``.

    1. Pitch offsets first: one whose standard error exceeds ``max_offset_se`` [rad] trades off
       against the thrust gain and stiffness (only the equilibrium and the local stiffness are seen).
    2. Then (only if every offset is determined) the parameters: a pre-sliding stiffness whose zone
       is unresolved, and any parameter whose relative standard error exceeds ``max_rel_se`` -- unless
       the data reject the prior (it lies more than :data:`PRIOR_REJECT_Z` standard errors away; not
       for the pre-sliding stiffness, whose prior 0 is off the search scale).

    ``cov`` (n, n) is the covariance of the search variables (:func:`covariance`).
    """
    se = np.sqrt(np.maximum(np.diag(cov), 0))
    k0 = len(prob.names)
    out = Undetermined()
    for j, g in enumerate(prob.logs):
        if not OFFSET_SPEC.scale * se[k0 + j] <= max_offset_se:
            out.offsets[g] = float(OFFSET_SPEC.scale * se[k0 + j])
    if out.offsets:
        return out
    vals, ses = prob.values_se(x, cov)
    for i, n in enumerate(prob.names):
        spec = PARAM_SPECS[n]
        val, sev = vals[i], ses[i]
        rel = rel_stderr(spec, val, sev)
        if spec.transform == "logabs" and zone_unresolved(prob, x, n):
            out.params.append((n, None))  # at the stiff end: no pre-sliding zone seen
        elif not np.isfinite(rel) or rel > max_rel_se:
            if (
                spec.transform != "logabs"
                and np.isfinite(sev)
                and abs(val - getattr(prob.prior, n)) > PRIOR_REJECT_Z * sev
            ):
                continue  # weak, but the data reject the prior: the estimate is kept
            out.params.append((n, rel))
    return out
