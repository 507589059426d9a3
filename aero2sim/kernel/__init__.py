"""The compiled closed-loop kernel of :func:`aero2sim.simulation.simulate` (numba).

:mod:`~aero2sim.kernel.loop` holds every compiled function (plant physics, sensors, in-loop sensor
faults, LQR/LQI/PD controllers, the logged motor and IMU channels, the loop) and
:mod:`~aero2sim.kernel.pack` the arrays it takes from the numpy reference objects. The numpy loop
stays the oracle: ``tests/test_kernel.py`` compares the two on every scenario kind
(``docs/performance.md``). Importing this package does not import numba; running a loop does.
"""

from __future__ import annotations

__all__ = ["available", "unsupported", "load"]


def available() -> bool:
    """Whether numba can be imported (else :func:`aero2sim.simulation.simulate` runs the numpy loop)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def unsupported(controller, estimator) -> str | None:
    """Why a batch cannot run compiled (an online estimator, a controller the kernel does not know), or None."""
    from .pack import supported

    return supported(controller, estimator)


def load() -> None:
    """Load the compiled loop into this process now (from numba's cache, or compiling it the first time).

    A parent that forks worker processes calls this first, so the workers start with the machine code
    loaded instead of each loading it (~0.3 s of CPU each). Simulates one 10 ms run; no-op without numba.
    """
    if not available():
        return
    from ..scenarios import Scenario
    from ..simulation import simulate

    simulate([Scenario(duration=0.01)], engine="compiled")
