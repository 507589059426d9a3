"""Fault estimation, detection and accommodation for the Aero 2 (paper eq. 9-19, Fig. 7).

``docs/estimator.md`` has the models, the options and the measured numbers.

=====================  ===============================================================
module                 holds
=====================  ===============================================================
``kalman``             :class:`AugmentedKalmanFilter`: settings, ``for_model``, ``step``, ``run``
``actuator``           :class:`ActuatorModel`: what the filter assumes between command and torque
``design``             :class:`FilterDesign` (discrete model, gains, modes, terms, gates),
                       :func:`discretise`, :func:`measurement_noise`
``result``             :class:`EstimatorResult`
``augmented``          the paper-literal 6-state filter (eq. 12-18), one sample
``_online``            the two-stage filter, one sample (batched over runs)
``_offline``           the two-stage filter over whole logs (vectorised over time)
``_terms``             the parameter vector and its regressors (:data:`EXTRA_TERMS`, :data:`MOTOR_TERMS`)
``_modal``             the first stage on the modes of ``F``
``_recursions``        vectorised scans and small stacked-matrix products
``_checks``            argument checks (shapes, finiteness, batch sizes)
``detection``          :class:`FaultDetector`, :class:`Detection` (CUSUM / threshold)
``diagnosis``          :func:`diagnose`, :class:`Diagnosis` (estimator + detector over logs)
``accommodation``      :func:`accommodate` (eq. 19)
=====================  ===============================================================

Array convention: runs x time x signals, SI units, radians (``aero2sim``).
"""

from aero2sim.lazy import attach

#: public name -> module it lives in (imported on first use)
_PUBLIC = {
    "AugmentedKalmanFilter": "kalman",
    "ActuatorModel": "actuator",
    "EstimatorResult": "result",
    "FilterDesign": "design",
    "discretise": "design",
    "measurement_noise": "design",
    "METHODS": "kalman",
    "MODELS": "kalman",
    "SPRINGS": "kalman",
    "CALIBRATIONS": "kalman",
    "EXTRA_TERMS": "_terms",
    "MOTOR_TERMS": "_terms",
    "FaultDetector": "detection",
    "Detection": "detection",
    "RULES": "detection",
    "Diagnosis": "diagnosis",
    "diagnose": "diagnosis",
    "accommodate": "accommodation",
    "HealthyReference": "reference",
    "fit_reference": "reference",
    "ACCOMMODATION_SPACES": "accommodation",
}
__getattr__, __dir__ = attach(__name__, _PUBLIC)
__all__ = [*_PUBLIC]
