"""Start of the Dahl pre-sliding stiffness search: a grid, short fits from its best points, the cheapest end.

The prior 0 of a pre-sliding stiffness means "off" and is no point of the search
(:mod:`.specs`); :func:`dahl_start` finds where the full simulation-error fit
should start instead.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .simulation_error import SimulationErrorProblem, robust_cost
from .specs import DAHL_PAIRS, PARAM_SPECS

__all__ = ["DAHL_GRID_SIGMA", "DAHL_GRID_ZONE", "DahlStart", "dahl_start"]

#: Start grid of the Dahl pre-sliding stiffness [N m/rad] and of the pre-sliding zone C / sigma [rad].
DAHL_GRID_SIGMA = (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.2)
DAHL_GRID_ZONE = (1e-3, 3e-3, 1e-2, 3e-2)


class DahlStart(NamedTuple):
    """Start of the full fit found by :func:`dahl_start`."""

    x: np.ndarray  #: search vector (n,)
    notes: list  #: one line per stiffness searched: grid point, costs, end value


def dahl_start(
    prob: SimulationErrorProblem,
    x0: np.ndarray,
    loss: str,
    f_scale: float,
    n_starts: int = 1,
    nfev_start: int = 8,
    max_windows: int = 16,
) -> DahlStart:
    """Start value of each pre-sliding stiffness being fitted (and its axis' Coulomb torque).

    The prior 0 ("off") is not a point of the search (it is the smoothed-Coulomb
    limit, reached at the stiff end of the range), and the cost has several
    minima in (stiffness, zone), each needing the stiffness ``Ksp`` and the
    damping to move with it. So: every combination of :data:`DAHL_GRID_SIGMA`,
    the pre-sliding zones :data:`DAHL_GRID_ZONE` (if the Coulomb torque is
    fitted; else the current torque), ``Ksp`` (with ``Kpp``: same equilibrium)
    x 1 or 0.96 and the axis' viscous damping x 1 or 0.5 is simulated in one
    batch; from the best
    point of each of the ``n_starts`` best stiffnesses, and from the stiff end
    (plain Coulomb friction), a short ``least_squares`` run (``nfev_start``
    evaluations, all parameters free) is made, and the cheapest end point is the
    start of the full fit. The search runs on at most ``max_windows`` windows
    spread over the data (it only picks a start). A stiffness already inside the range (a prior from a
    parameter file) is kept as the start.

    Returns
    -------
    DahlStart
        The start (n,) of ``prob`` (clipped to its bounds) and a note per stiffness searched.
    """
    notes = []
    full, x_full = prob, x0
    prob = full.thinned(max_windows)
    x0 = np.concatenate([x_full[: full.n_glob], np.zeros(prob.n - prob.n_glob)])
    lo, hi = prob.bounds()
    for sn, cn in DAHL_PAIRS:
        if sn not in prob.names:
            continue
        params, offs, ons = prob.decode(x0)
        if getattr(params, sn) > 1.001 * PARAM_SPECS[sn].lo:
            continue
        rates = prob.rates(x0)
        zones = DAHL_GRID_ZONE if cn in prob.names else (None,)
        # the friction takes over part of the spring and of the damping: scale them with it
        dn, kn = ("Dp", "Ksp") if sn == "presliding_pitch" else ("Dy", None)
        kf = (1.0, 0.96) if kn in prob.names else (1.0,)
        df = (1.0, 0.5) if dn in prob.names else (1.0,)
        grid, X = [], []
        for sg in DAHL_GRID_SIGMA:
            for zz in zones:
                c = getattr(params, cn) if zz is None else sg * zz
                for a in kf:
                    for b in df:
                        ch = {sn: sg, cn: c}
                        if a != 1.0:  # stiffness and thrust gain together: the same equilibrium
                            ch.update(Ksp=params.Ksp * a, Kpp=params.Kpp * a if "Kpp" in prob.names else params.Kpp)
                        if b != 1.0:
                            ch[dn] = getattr(params, dn) * b
                        grid.append((sg, c))
                        X.append(np.clip(prob.encode(params.replace(**ch), offs, ons, rates), lo, hi))
        X = np.stack(X)
        cost = robust_cost(prob.residuals_batch(X), loss, f_scale)
        best = {}
        for k in np.argsort(cost):
            best.setdefault(grid[k][0], int(k))
        stiff = max(DAHL_GRID_SIGMA)
        picks = [best[sg] for sg in list(best)[:n_starts]]
        if best[stiff] not in picks:
            picks.append(best[stiff])
        ends = []
        for k in picks:
            sol = prob.least_squares(X[k], max_nfev=nfev_start, loss=loss, f_scale=f_scale)
            ends.append((float(sol.cost), k, sol.x))
        _, k, x0 = min(ends, key=lambda e: e[0])
        p_end, _, _ = prob.decode(x0)
        notes.append(
            f"{sn}: started from {grid[k][0]:g} N m/rad, {cn} {grid[k][1]:.3g} N m (best of "
            f"{len(picks)} short fits from a grid of {len(grid)}; costs "
            + ", ".join(f"{e[0]:.5g}" for e in ends)
            + f"); at {getattr(p_end, sn):.4g} N m/rad after it"
            + (f"; on {prob.n_windows} of the {full.n_windows} windows" if prob is not full else "")
        )
    flo, fhi = full.bounds()
    return DahlStart(np.clip(np.concatenate([x0[: full.n_glob], x_full[full.n_glob :]]), flo, fhi), notes)
