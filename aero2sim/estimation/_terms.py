"""The two-stage filter's parameter vector: which terms it holds and how they enter the prediction.

The parameters ``theta`` (gamma of both motors, then the slow stage's extras) act on
the one-step prediction through the sensitivity recursion ``U_{k+1} = F U_k + D_k``;
each column of ``D_k`` is a sum of *terms* ``direction * signal``. This module holds
the layout and the algebra the online (:mod:`._online`) and the offline
(:mod:`._offline`) evaluations share: the regressors, gamma's columns and the whole
parameter vector in relative mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..friction import coulomb as coulomb_friction

__all__ = ["EXTRA_TERMS", "MOTOR_TERMS", "ParameterTerms", "extra_names"]

#: Extra parameters the slow stage can estimate besides gamma: name -> (axis the
#: acceleration acts on, regressor signal). Signals: g0/g1 thrust-equivalent
#: voltages, x0..x3 filtered states, "one" a constant, r0/r1 the actuator's
#: reaction accelerations of pitch / yaw (the react_* terms are used only when
#: the actuator has reaction torques), f0/f1 the Coulomb shape ``-sat(rate / speed)`` of
#: the filtered pitch / yaw rate.
EXTRA_TERMS = {
    "b_pitch_u1": (0, "g1"),  # pitch acceleration per volt of motor 1 (B[2, 1] error)
    "b_yaw_u0": (1, "g0"),  # yaw acceleration per volt of motor 0 (B[3, 0] error)
    "a_pitch_angle": (0, "x0"),  # A[2, 0] error (stiffness / gravity)
    "a_pitch_rate": (0, "x2"),  # A[2, 2] error (pitch damping)
    "a_yaw_rate": (1, "x3"),  # A[3, 3] error (yaw damping)
    "d_pitch": (0, "one"),  # additive pitch acceleration [rad/s^2]
    "d_yaw": (1, "one"),  # additive yaw acceleration [rad/s^2]
    "react_pitch": (0, "r0"),  # relative error of rotor 1's reaction torque on pitch (Jr/Jp)
    "react_yaw": (1, "r1"),  # relative error of rotor 0's reaction torque on yaw (Jr/Jy)
    "c_pitch": (0, "f0"),  # Coulomb friction of the pitch bearing beyond the model's [rad/s^2]
    "c_yaw": (1, "f1"),  # Coulomb friction of the yaw bearing (slip ring) beyond the model's [rad/s^2]
}
#: Motor constants the ``model`` calibration fits when the actuator integrates the
#: DC-motor ODE: name -> (motor, parameter of :meth:`ActuatorModel.apply_with_sensitivities`); each a
#: relative error acting through the motor's thrust and its rotor's reaction torque.
MOTOR_TERMS = {"km0": (0, 0), "km1": (1, 0), "Jr0": (0, 1), "Jr1": (1, 1)}


def extra_names(
    *,
    model_calibration: bool,
    disturbance: bool,
    baseline: bool,
    has_motor: bool,
    has_reaction: bool,
    rig_terms: bool = False,
) -> tuple[str, ...]:
    """Names of the slow stage's extra parameters (after gamma0, gamma1).

    ``model_calibration``: a baseline window with ``calibrate="model"`` on the two-stage
    filter (every :data:`EXTRA_TERMS` entry, the ``react_*`` ones only with reaction
    torques, the ``c_*`` friction ones only with ``rig_terms``); else ``disturbance``: the two
    offsets. With a baseline window and a DC-motor actuator the :data:`MOTOR_TERMS` follow.
    """
    names = []
    if model_calibration:
        names += [
            k
            for k in EXTRA_TERMS
            if (not k.startswith("react_") or has_reaction) and (not k.startswith("c_") or rig_terms)
        ]
    elif disturbance:
        names += ["d_pitch", "d_yaw"]
    if names and baseline and has_motor:
        names += list(MOTOR_TERMS)  # the motor's constants, through the ODE's sensitivities
    return tuple(names)


@dataclass(frozen=True, eq=False)
class ParameterTerms:
    """Layout of the parameter vector and its regressor terms (build with :meth:`build`).

    Attributes
    ----------
    names : tuple of str
        Extra parameters after gamma0, gamma1 (:func:`extra_names`).
    p : int
        Number of parameters (``2 + len(names)``).
    n_cols : int
        Columns of ``U``: the ``p`` parameters, then one "shadow" column per motor
        constant (its thrust term alone, which the fault scales).
    terms : tuple of (column, direction (4,), signal)
        The regressor terms; a column is the sum of its terms.
    signals : tuple of str
        The distinct signals the terms use.
    rotor_parts : ((int, int), ...) per rotor
        ``(parameter index, U column)`` of the extras driven by each rotor's thrust
        (relative mode only; else empty).
    relative : bool
        Gamma scales each rotor's calibrated effect (a baseline window).
    prior : ndarray (p, p)
        Prior information (diagonal) of the parameters.
    needs_sensitivities : bool
        Some term uses the actuator's motor sensitivities.
    friction_speed : float
        Rate over which the Coulomb shapes ``f0``/``f1`` saturate [rad/s].
    """

    names: tuple
    p: int
    n_cols: int
    terms: tuple
    signals: tuple
    rotor_parts: tuple
    relative: bool
    prior: np.ndarray
    needs_sensitivities: bool
    friction_speed: float = 0.02

    @classmethod
    def build(
        cls,
        names,
        A,
        B,
        Bd,
        Dd,
        *,
        relative: bool,
        gamma_prior_std: float,
        calibration_prior: float,
        offset_prior: float,
        friction_prior: float = 0.3,
        friction_speed: float = 0.02,
    ) -> ParameterTerms:
        """The terms of parameters ``names`` on the model ``A`` (4, 4), ``B`` (4, 2) discretised to
        ``Bd`` (4, 2), ``Dd`` (4, 2), with the prior SDs of the filter's constructor."""
        p = 2 + len(names)
        # regressor terms: U column, direction (4,) and signal; a parameter's column is the sum of its
        # terms. Motor constants act through two terms (thrust and reaction); the thrust term also
        # gets a "shadow" column of its own (after the p parameter columns) so the fault can scale it.
        terms = [(0, -Bd[:, 0], "g0"), (1, -Bd[:, 1], "g1")]
        prior = [gamma_prior_std**-2] * 2
        rotor_parts: tuple[list, list] = ([], [])  # per rotor: (parameter index, U column) pairs
        b_scale = np.abs(B[2:]).max()
        shadow = p
        for j, name in enumerate(names, start=2):
            if name in MOTOR_TERMS:
                i, q = MOTOR_TERMS[name]
                terms.append((j, Bd[:, i], f"dg{i}{q}"))
                terms.append((j, Dd[:, 1 - i], f"da{i}{q}"))  # rotor 0 reacts on yaw, rotor 1 on pitch
                terms.append((shadow, Bd[:, i], f"dg{i}{q}"))
                rotor_parts[i].append((j, shadow))
                shadow += 1
                prior.append(calibration_prior**-2)
                continue
            axis, sg = EXTRA_TERMS[name]
            terms.append((j, Dd[:, axis], sg))
            nominal = {
                "b_pitch_u1": B[2, 1],
                "b_yaw_u0": B[3, 0],
                "a_pitch_angle": A[2, 0],
                "a_pitch_rate": A[2, 2],
                "a_yaw_rate": A[3, 3],
            }.get(name)
            if name.startswith("d_"):
                sd = offset_prior
            elif name.startswith("c_"):
                sd = friction_prior
            elif name.startswith("react_"):  # relative already
                sd = calibration_prior
            else:  # relative to the nominal entry (or to the largest input gain if it is zero)
                sd = calibration_prior * (abs(nominal) if nominal else 0.1 * b_scale)
            prior.append(max(sd, 1e-9) ** -2)
            if sg in ("g0", "g1"):  # a correction of a rotor's thrust effect: the fault scales it too
                rotor_parts[int(sg[1])].append((j, j))
        # relative mode (a baseline window): the fault scales each rotor's *calibrated* effect, i.e.
        # its column of B (times the window's effectiveness) plus the calibrated corrections driven
        # by that rotor's thrust
        return cls(
            names=tuple(names),
            p=p,
            n_cols=shadow,
            terms=tuple(terms),
            signals=tuple(dict.fromkeys(t[2] for t in terms)),
            rotor_parts=tuple(tuple(r) if relative else () for r in rotor_parts),
            relative=relative,
            prior=np.diag(prior),
            needs_sensitivities=any(t[2].startswith("d") and t[2][1] in "ga" for t in terms),
            friction_speed=float(friction_speed),
        )

    def regressors(self, g, xf, a, sens=None) -> np.ndarray:
        """Inputs ``sum_terms direction * signal`` (..., 4, n_cols) of the sensitivity recursion.

        From thrust-equivalent volts ``g`` (..., 2) [V], filtered states ``xf`` (..., 4), reaction
        accelerations ``a`` (..., 2) [rad/s^2] and, for the motor terms, the actuator's sensitivities
        ``sens = (dg, da)`` (..., 2, 2) each.
        """
        sig = {}
        for sname in self.signals:
            if sname == "one":
                v = np.ones(g.shape[:-1])
            elif sname[0] == "g":
                v = g[..., int(sname[1])]
            elif sname[0] == "r":
                v = a[..., int(sname[1])]
            elif sname[0] == "d":  # dg{i}{q} / da{i}{q}: motor sensitivities
                v = sens[0 if sname[1] == "g" else 1][..., int(sname[2]), int(sname[3])]
            elif sname[0] == "f":  # Coulomb shape of the filtered rate of axis f{j}
                v = -coulomb_friction(xf[..., 2 + int(sname[1])], 1.0, speed=self.friction_speed)
            else:
                v = xf[..., int(sname[1])]
            sig[sname] = v
        cols: list = [None] * self.n_cols
        for col, direction, sname in self.terms:
            term = sig[sname][..., None] * direction
            cols[col] = term if cols[col] is None else cols[col] + term
        return np.stack(cols, -1)

    def slow_effective(self, th_s: np.ndarray) -> np.ndarray:
        """The slow-stage parameters the fast stage takes as known (..., p): all of them in relative
        mode (the calibrated healthy model, the window's gamma included), else the extras only."""
        if self.relative:
            return th_s
        out = th_s.copy()
        out[..., :2] = 0.0
        return out

    def gamma_columns(self, U: np.ndarray, th_s: np.ndarray) -> np.ndarray:
        """Sensitivities (..., 4, 2) of the prediction to the fast-stage gamma.

        In relative mode gamma scales each rotor's calibrated effect:
        ``(1 - th_i) U_i - sum_j th_j U_j`` over the extras ``j`` driven by rotor ``i``'s thrust.
        """
        if not self.relative:
            return U[..., :2]
        cols = []
        for i in range(2):
            c = U[..., i] * (1.0 - th_s[..., None, i])
            for j, col in self.rotor_parts[i]:
                c = c - U[..., col] * th_s[..., None, j]
            cols.append(c)
        return np.stack(cols, -1)

    def total_theta(self, gam: np.ndarray, th_s: np.ndarray) -> np.ndarray:
        """Fast gamma and slow parameters as one vector (..., n_cols) on the columns of ``U``:
        ``U @ theta`` is the whole modelled effect (shadow columns included)."""
        tot = np.zeros(th_s.shape[:-1] + (self.n_cols,))
        tot[..., : self.p] = self.slow_effective(th_s)
        if not self.relative:
            tot[..., :2] = gam
            return tot
        for i in range(2):
            tot[..., i] += gam[..., i] * (1.0 - th_s[..., i])
            for j, col in self.rotor_parts[i]:
                tot[..., col] -= gam[..., i] * th_s[..., j]
        return tot
