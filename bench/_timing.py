"""Timing helper shared by the benchmarks."""

import time


def best_of(fn, repeat: int = 3, clock=time.perf_counter) -> float:
    """Fastest of ``repeat`` calls of ``fn()`` [s] (the least disturbed by other load) by ``clock``.

    ``clock=time.process_time`` gives this process's CPU time instead of the wall time: what an otherwise
    idle core would take (on a loaded machine the wall time also counts the waits for a core).
    """
    times = []
    for _ in range(repeat):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return min(times)
