"""The broken-blade count the rotors' drag and 1P imbalance imply jointly (a physics feature for the count head).

A blade cut by a share ``f`` of its span loses ``L(f) = 1 - rho_Q(f)`` of its drag (0.60 at a quarter, 0.88 at
half, 1 at the root: the tip drags most) and makes an imbalance ``f m_b r_c(f)`` pointing away from it
(:func:`aero2sim.faults.blade_break_effects`). ``n`` broken blades lose ``D = n L(f)`` blades' worth of drag, so
the drag alone puts ``n`` in ``[D, D / 0.6]``: one blade (``D <= 1``) and two (``D >= 1.19``) are apart, but from
three on the counts overlap, and a count and its fraction trade off. The imbalance's size breaks the tie for
all but the symmetric sets (2, 4, 6, 8 spread: none): e.g. three adjacent blades at a quarter span
(``D = 1.79``, ``|U| = 3.4e-5 kg m``) against two at half span (``D = 1.75``, ``|U| = 4.7e-5``).

:func:`implied_blades` weighs, per row, the candidates ``(n, pattern, f)`` of each rotor -- ``n`` 0-8,
``spread``/``adjacent``, ``f`` on a grid -- and the rig's common drag factor ``c`` (a rig's drag coefficient
is one constant for both rotors; ``log c`` has a Gaussian prior of spread ``sigma_rig``) against the fitted
drags ``d_m = c (1 - D_m / 8)`` (``motor{m}_drag``, over nominal) and the imbalances ``|U_m|``
(``rotor{m}_imbalance``):

    -2 log L = (log c / sigma_rig)^2 + sum_m  2 log(1 + x_m^2) + R(|U_m|; A(n_m, p_m, f_m)),
    x_m = (log d_m - log c - log eta_Q(n_m, f_m)) / sigma_d

a Gaussian prior on ``log c``, a Cauchy error of the drag fit (it has rare gross errors), ``A`` the candidate's
imbalance and ``R`` ``-2 log`` of the Rice density (the break's imbalance plus a residual of random phase,
spread ``sigma_U`` per component: a healthy rotor's ``|U|`` is not zero but Rayleigh-distributed). Each
count's likelihood is the mean over its candidates (uniform priors over pattern and fraction, as the designs
draw them), marginalised over ``c`` and the other rotor's count; the count of highest posterior
probability (uniform prior over 0-8) is the answer. ``docs/classifier.md`` (*Blade index and blade count*)
gives what it can and cannot tell.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.special import i0e, logsumexp

from aero2sim.faults import PATTERNS, blade_break_effects, broken_blade_indices
from aero2sim.params import HardwareParams

__all__ = ["candidate_table", "implied_blades"]

#: Break fractions of the candidates (the designs draw 0.2-1).
FRACTIONS = np.round(np.arange(0.2, 1.0001, 0.025), 4)
#: Spread of a fitted drag's log against the truth (robust, single-motor breaks of the training table: 0.024).
SIGMA_LOG_DRAG = 0.03
#: Spread per component of the residual imbalance added to the break's [kg m] (measured ``|U|`` against the
#: break's: 2.3e-6 on the training table; the designs' residual is 2e-6 x 0.5-2 x U(0.5, 1.5), random phase).
SIGMA_IMBALANCE = 2.5e-6
#: Spread of the log of a healthy rig's fitted drag over nominal (robust: 0.074 training, 0.12 held out).
SIGMA_LOG_RIG = 0.1


@lru_cache(maxsize=4)
def _candidates(rotor_radius: float, hub_radius: float, blade_mass: float, n_blades: int, fractions: tuple):
    p = HardwareParams().replace(rotor_radius=rotor_radius, hub_radius=hub_radius, blade_mass=blade_mass)
    n, eta, amp = [0], [1.0], [0.0]
    for pattern in PATTERNS:
        for k in range(1, n_blades + 1):
            idx = broken_blade_indices(k, pattern, n_blades)
            for f in fractions:
                e = blade_break_effects(idx, f, p)
                n.append(k)
                eta.append(e.drag_retention)
                amp.append(abs(e.imbalance))
    return np.array(n, float), np.log(np.maximum(np.array(eta), 1e-3)), np.array(amp)


def candidate_table(p: HardwareParams | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(n, log eta_Q, |U|)`` of every candidate (healthy first), each (K,)."""
    p = p or HardwareParams()
    return _candidates(p.rotor_radius, p.hub_radius, p.blade_mass, p.n_blades, tuple(FRACTIONS))


def _rician_cost(x: float, amp: np.ndarray, sigma: float) -> np.ndarray:
    """``-2 log`` of the Rice density of a measured ``|U| = x`` for breaks of imbalance ``amp`` plus a residual of
    spread ``sigma`` per component (up to a constant): a healthy rotor's ``|U|`` is Rayleigh, not zero."""
    z = x * amp / sigma**2
    return (x * x + amp * amp) / sigma**2 - 2.0 * (np.log(i0e(z)) + z)


def implied_blades(
    drag: np.ndarray,
    imbalance: np.ndarray,
    p: HardwareParams | None = None,
    sigma_rig: float = SIGMA_LOG_RIG,
    sigma_drag: float = SIGMA_LOG_DRAG,
    sigma_imbalance: float = SIGMA_IMBALANCE,
) -> np.ndarray:
    """Broken blades per rotor implied by the drags and imbalances of both rotors.

    Parameters
    ----------
    drag : ndarray (N, 2)
        Fitted drag coefficient per rotor over nominal (``motor0_drag``, ``motor1_drag``).
    imbalance : ndarray (N, 2)
        ``|U|`` per rotor [kg m] (``rotor0_imbalance``...); NaN where the IMU or rotor angle is not logged
        (the drag decides alone).
    p : HardwareParams
        Blade geometry of the candidates.
    sigma_rig : float
        Spread of the log of the rig's common drag factor ``c`` (a Gaussian prior on ``log c``).
    sigma_drag, sigma_imbalance : float
        Spread of a fitted drag's log and of a measured imbalance [kg m].

    Returns
    -------
    ndarray (N, 2)
        Each rotor's most probable count; NaN where either rotor's drag is not finite and positive.
    """
    drag = np.atleast_2d(np.asarray(drag, dtype=float))
    imb = np.atleast_2d(np.asarray(imbalance, dtype=float))
    n, log_eta, amp = candidate_table(p)
    counts = np.arange(int(n.max()) + 1)
    member = (n[:, None] == counts[None, :]).astype(float)  # (K, 9): which candidates have each count
    weight = member / member.sum(axis=0)  # the mean over a count's candidates
    logc = np.linspace(-5 * sigma_rig, 5 * sigma_rig, 101)  # (C,)
    log_prior = -0.5 * (logc / sigma_rig) ** 2
    out = np.full(drag.shape, np.nan)
    ok = np.all(np.isfinite(drag) & (drag > 0), axis=1)
    for r in np.flatnonzero(ok):
        per_count = []  # log-likelihood of each count at each c, (C, 9), per rotor
        for m in range(2):
            res = (np.log(drag[r, m]) - logc[:, None] - log_eta[None, :]) / sigma_drag  # (C, K)
            ll = -np.log1p(res * res)  # Cauchy
            if np.isfinite(imb[r, m]):
                ll = ll - 0.5 * _rician_cost(imb[r, m], amp, sigma_imbalance)[None, :]
            # each count's candidates averaged (a uniform prior over pattern and fraction given the count)
            top = ll.max(axis=1, keepdims=True)
            mean = (np.exp(ll - top) @ weight) + 1e-300
            per_count.append(np.log(mean) + top)
        for m in range(2):
            other = logsumexp(per_count[1 - m], axis=1)  # (C,)
            post = logsumexp(log_prior[:, None] + per_count[m] + other[:, None], axis=0)  # (9,)
            out[r, m] = counts[int(np.argmax(post))]
    return out
