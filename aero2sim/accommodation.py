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
estimator's actuator model (:class:`aero2sim.estimator.ActuatorModel`) the
division is done on the settled thrust instead::

    u_cmd = g_ss^-1( g_ss(u) / (1 - gamma_hat) )

with ``g_ss`` the actuator's :meth:`~aero2sim.estimator.ActuatorModel.steady_thrust`
-- for the paper's linear model ``g_ss(u) = u`` and this is eq. 19 exactly.

The estimator must be fed what is actually applied (the output of
:func:`accommodate`), since that is the voltage the rotor sees.
Array convention: runs x motors, volts (``aero2sim``).
"""

from __future__ import annotations

import numpy as np

from ._validation import check_range
from .errors import ParameterError

__all__ = ["ACCOMMODATION_SPACES", "accommodate", "Accommodator"]

#: where :func:`aero2sim.simulate.simulate` divides by ``1 - gamma_hat``: the settled thrust of the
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
    actuator : aero2sim.estimator.ActuatorModel, optional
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


class Accommodator:
    """Switchable accommodation, optionally acting only on detected faults.

    Parameters
    ----------
    enabled : bool
        False passes the command through (only saturated).
    gamma_cap : float
        See :func:`accommodate`.
    v_max : float
        Saturation [V].
    only_detected : bool
        Act on a motor only while its fault is detected (pass the detector's
        ``active`` state to :meth:`__call__`); healthy motors then get exactly
        the controller's command, not one scaled by estimation noise.
    actuator : aero2sim.estimator.ActuatorModel, optional
        Accommodate in thrust space (see :func:`accommodate`).

    Examples
    --------
    >>> acc = Accommodator(gamma_cap=0.9)
    >>> acc(np.array([[6.0, -3.0]]), np.array([[0.5, 0.0]]))
    array([[12., -3.]])
    """

    def __init__(self, enabled: bool = True, gamma_cap: float = 0.9, v_max: float = 24.0,
                 only_detected: bool = False, actuator=None):
        self.enabled = bool(enabled)
        self.gamma_cap = float(check_range("gamma_cap", gamma_cap, 0.0, 1.0))
        if self.gamma_cap >= 1.0:
            raise ParameterError(f"gamma_cap must be below 1; got {gamma_cap}")
        self.v_max = float(check_range("v_max", v_max, 0.0, np.inf, inclusive=False))
        self.only_detected = bool(only_detected)
        if actuator is not None and not (hasattr(actuator, "steady_thrust") and hasattr(actuator, "steady_voltage")):
            raise ParameterError(f"actuator must be an aero2sim.estimator.ActuatorModel or None; "
                                 f"got {type(actuator).__name__}")
        self.actuator = actuator

    def __call__(self, u, gamma_hat, active=None) -> np.ndarray:
        """Command to apply (runs, 2) [V] for controller output ``u`` and estimates ``gamma_hat``.

        ``active`` (runs, 2) bool is required when ``only_detected`` is set.
        """
        u = np.asarray(u, dtype=float)
        if not self.enabled:
            if u.ndim != 2 or u.shape[1] != 2:
                raise ParameterError(f"u must have shape (runs, 2); got {u.shape}")
            return np.clip(u, -self.v_max, self.v_max)
        g = np.asarray(gamma_hat, dtype=float)
        if self.only_detected:
            if active is None:
                raise ParameterError("active (the detector's alarm state) is required when only_detected=True")
            g = np.where(np.asarray(active, bool), g, 0.0)
        return accommodate(u, g, self.v_max, self.gamma_cap, self.actuator)

    def __repr__(self) -> str:
        return (f"Accommodator(enabled={self.enabled}, gamma_cap={self.gamma_cap}, v_max={self.v_max}, "
                f"only_detected={self.only_detected})")
