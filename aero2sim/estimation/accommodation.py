"""Fault accommodation (paper eq. 19): scale each command by ``1/(1 - gamma_hat)``.

With the fault model ``u_f = (1 - gamma) u`` the paper's eq. 19 restores the
effective input: the command sent is ``u / (1 - gamma_hat)``, so the rotor makes
``(1 - gamma)/(1 - gamma_hat) u ~ u``. Two limits keep it safe:

* ``gamma_hat`` is capped at ``gamma_cap`` (default 0.9) before dividing, so the
  gain ``1/(1 - gamma_hat)`` never exceeds ``1/(1 - gamma_cap)`` (10x): a dead
  or nearly dead rotor would otherwise demand unbounded voltage and amplify the
  feedback of sensor noise without limit;
* the result is saturated to ``+-v_max`` (24 V, the amplifier's maximum) --
  accommodation cannot create thrust the motor cannot make.

On a rig whose thrust is not linear in the voltage (thrust ``~ Omega|Omega|``:
the hardware plant, a real Aero 2), dividing the *voltage* by ``1 - gamma_hat``
over-compensates (at low speed thrust grows about as ``V^2``). Given the
estimator's actuator model (:class:`~aero2sim.estimation.ActuatorModel`) the
division is done on the settled thrust instead::

    u_cmd = g_ss^-1( g_ss(u) / (1 - gamma_hat) )

with ``g_ss`` the actuator's :meth:`~aero2sim.estimation.ActuatorModel.steady_thrust`
-- for the paper's linear model ``g_ss(u) = u`` and this is eq. 19 exactly.

The estimator must be fed what is actually applied (the output of
:func:`accommodate`), since that is the voltage the rotor sees.
Array convention: runs x motors, volts (``aero2sim``).
"""

from __future__ import annotations

import numpy as np

from .._validation import check_range
from ..errors import ParameterError

__all__ = ["ACCOMMODATION_SPACES", "accommodate"]

#: where :func:`aero2sim.simulation.simulate` divides by ``1 - gamma_hat``: the settled thrust of the
#: estimator's actuator model, or the voltage (eq. 19 as printed)
ACCOMMODATION_SPACES = ("thrust", "voltage")


def accommodate(u, gamma_hat, v_max: float = 24.0, gamma_cap: float = 0.9, actuator=None) -> np.ndarray:
    """Eq. 19: ``clip(u / (1 - min(max(gamma_hat, 0), gamma_cap)), -v_max, v_max)``.

    Parameters
    ----------
    u : array_like (runs, 2)
        Controller output [V].
    gamma_hat : array_like (runs, 2) or (2,)
        Estimated loss of effectiveness per motor (values outside [0, 1] are
        clipped to [0, gamma_cap]).
    v_max : float or None
        Saturation [V] (default 24); None = no saturation.
    gamma_cap : float
        Largest estimate acted on, in [0, 1) (default 0.9).
    actuator : aero2sim.estimation.ActuatorModel, optional
        The rotor's thrust model: scale the settled thrust, not the voltage
        (module docstring). None or a linear actuator: eq. 19 as printed.

    Returns
    -------
    ndarray (runs, 2)
        Command to apply [V].
    """
    v_max = np.inf if v_max is None else float(check_range("v_max", v_max, 0.0, np.inf, inclusive=False))
    gamma_cap = float(check_range("gamma_cap", gamma_cap, 0.0, 1.0))
    if gamma_cap >= 1.0:
        raise ParameterError(f"gamma_cap must be below 1 (the gain 1/(1 - gamma_cap) must be finite); got {gamma_cap}")
    u = np.asarray(u, dtype=float)
    g = np.asarray(gamma_hat, dtype=float)
    if u.ndim != 2 or u.shape[1] != 2:
        raise ParameterError(f"u must have shape (runs, 2); got {u.shape}")
    try:
        g = np.broadcast_to(g, u.shape)
    except ValueError:
        raise ParameterError(f"gamma_hat must have shape (runs, 2) like u {u.shape}; got {g.shape}") from None
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(g))):
        raise ParameterError("u and gamma_hat must be finite")
    gain = 1.0 / (1.0 - np.clip(g, 0.0, gamma_cap))
    if actuator is None or actuator.is_linear:
        return np.clip(u * gain, -v_max, v_max)
    return np.clip(actuator.steady_voltage(actuator.steady_thrust(u) * gain), -v_max, v_max)
