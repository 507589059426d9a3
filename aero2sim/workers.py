"""A batch of runs split over processes (``simulate(..., workers=N)``), the results in shared memory.

Each process simulates its share of the runs with :func:`aero2sim.simulation.simulate` (``workers=1``)
and writes its signals and truth into arrays the parent reads without a copy: anonymous shared
mappings made before a ``fork`` (where the platform has it), else named shared memory with ``spawn``.
A run's arithmetic does not depend on its batch, so the bytes are the same for any worker count.
"""

from __future__ import annotations

import numpy as np

from .result import SimulationResult
from .scenarios import Scenario

__all__ = ["simulate_parallel", "process_map", "keep_freed_memory"]


def simulate_parallel(scenarios: list[Scenario], workers: int, kw: dict) -> SimulationResult:
    """Simulate ``scenarios`` over ``workers`` processes (contiguous shares of the runs).

    ``kw`` are :func:`aero2sim.simulation.simulate`'s keywords (``workers`` and the output buffer
    aside); the result is the one ``simulate`` gives in one process, the arrays in shared memory.
    """
    import multiprocessing as mp
    from multiprocessing import shared_memory

    from .simulation import LOGGED_HARDWARE, LOGGED_PAPER, signal_buffer

    n = len(scenarios)
    T = int(round(scenarios[0].duration * kw["rate"]))
    hw = kw["model"] == "hardware"
    names = list(LOGGED_HARDWARE if hw else LOGGED_PAPER)
    if kw["estimator"] is not None:
        names += ["gamma0", "gamma1"]
    if kw.get("detector") is not None:
        names += ["detected"]
    shapes = {"signals": (n, T, len(names)), "states": (n, T, 4), "gamma": (n, T, 2)}
    if hw:
        shapes["speed"] = (n, T, 2)
    bounds = np.linspace(0, n, workers + 1).astype(int)
    spans = [(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    if "fork" in mp.get_all_start_methods():
        # anonymous shared mappings made before the fork: the workers write their runs in
        # place, and the parent's arrays need no copy
        import mmap

        global _SHARED
        out = {
            k: np.frombuffer(mmap.mmap(-1, max(1, int(np.prod(v)) * 8)), dtype=float, count=int(np.prod(v))).reshape(v)
            for k, v in shapes.items()
            if k != "signals"
        }
        out["signals"] = signal_buffer(shapes["signals"], mmap.mmap(-1, max(1, int(np.prod(shapes["signals"])) * 8)))
        _SHARED = out
        try:
            parts = _map(mp.get_context("fork"), _worker_fork, [(scenarios[a:b], a, b, kw) for a, b in spans])
        finally:
            _SHARED = None
    else:
        blocks = {
            k: shared_memory.SharedMemory(create=True, size=max(1, int(np.prod(v)) * 8)) for k, v in shapes.items()
        }
        try:
            jobs = [(scenarios[a:b], a, b, kw, {k: (m.name, shapes[k]) for k, m in blocks.items()}) for a, b in spans]
            parts = _map(mp.get_context("spawn"), _worker, jobs)
            out = {}
            for k, m in blocks.items():
                shared = signal_buffer(shapes[k], m.buf) if k == "signals" else np.ndarray(shapes[k], buffer=m.buf)
                out[k] = shared.copy(order="K")  # keeps the signals' (runs, S, T) layout
                del shared  # no view may outlive the block (close() refuses exported buffers)
        finally:
            for m in blocks.values():
                m.close()
                m.unlink()
    meta = [m for part in parts for m in part[0]]
    labels = [lab for part in parts for lab in part[1]]
    truth = {k: out[k] for k in shapes if k != "signals"}
    return SimulationResult(
        t=np.arange(T) * (1.0 / kw["rate"]),  # as the one-process loop computes it (same bytes)
        signals=out["signals"],
        names=tuple(names),
        sample_rate=float(kw["rate"]),
        meta=meta,
        labels=labels,
        truth=truth,
    )


def _map(context, fn, jobs: list) -> list:
    """``fn(*job)`` for every job, one process each; a worker that dies raises instead of hanging."""
    return process_map(fn, jobs, len(jobs), context=context)


def process_map(fn, jobs: list, workers: int, *, context=None, progress: str | None = None) -> list:
    """``[fn(*job) for job in jobs]`` over ``workers`` processes, the results in the order of ``jobs``.

    ``context`` is a :mod:`multiprocessing` context (default: ``fork`` where the platform has it, so
    the workers start with the parent's imports and loaded kernels, else ``spawn``); ``fn`` and the jobs
    must be picklable under ``spawn``. ``progress`` names a tqdm bar counting finished jobs. An error
    raised in a job is raised here; a worker that dies raises :class:`RuntimeError` instead of hanging.
    Each worker starts with :func:`keep_freed_memory`.
    """
    import gc
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    if context is None:
        context = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    # the objects a forked worker inherits are left out of its garbage collections: scanning them costs
    # time and copies the pages they sit on
    gc.freeze()
    try:
        with ProcessPoolExecutor(
            max(1, min(int(workers), len(jobs))), mp_context=context, initializer=keep_freed_memory
        ) as pool:
            futures = [pool.submit(fn, *job) for job in jobs]
            if progress:
                from tqdm.auto import tqdm

                for _ in tqdm(as_completed(futures), total=len(futures), desc=progress, unit="task", leave=False):
                    pass
            return [f.result() for f in futures]
    except BrokenProcessPool as e:
        raise RuntimeError(f"a simulation worker process died ({e})") from None
    finally:
        gc.unfreeze()


#: glibc's ``mallopt`` parameters (malloc.h) and the values a worker sets: blocks up to 32 MiB (glibc's
#: largest mmap threshold) come from the heap, and up to 512 MiB of freed heap stays with the process
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_THRESHOLD, _TRIM_THRESHOLD = 32 << 20, 512 << 20


def keep_freed_memory() -> bool:
    """Let this process reuse the memory it frees (glibc only; a worker process's initializer).

    A task allocates and frees the same large arrays as the one before it (signals, noise, truth, tables:
    ~50 MB for 4 runs of 60 s). Under glibc's defaults (a dynamic mmap threshold from 128 kB, and the
    freed top of the heap trimmed past twice that) most of it goes back to the kernel when freed, so the
    next task takes fresh pages again: page faults and the kernel's zeroing of every page, about half the
    system time of ``aero2 simulate`` of 200 runs (``docs/performance.md``). Fixed thresholds keep those
    blocks in the process for the next task; a worker's resident memory stays at its largest task's.
    Returns whether the C library took both settings (False off glibc, where nothing changes).
    """
    import ctypes
    import platform

    if platform.libc_ver()[0] != "glibc":
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    ok = mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD) == 1
    return mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD) == 1 and ok


_SHARED: dict | None = None  # output arrays a forked worker writes into


def _worker_fork(scenarios, a, b, kw):
    from .simulation import simulate

    out = _SHARED
    res = simulate(scenarios, workers=1, _signals_out=out["signals"][a:b], **kw)
    for k, v in res.truth.items():
        out[k][a:b] = v
    return res.meta, res.labels


def _worker(scenarios, a, b, kw, blocks):
    from multiprocessing import shared_memory

    from .simulation import signal_buffer, simulate

    res = simulate(scenarios, workers=1, **kw)
    sources = {"signals": res.signals, **res.truth}
    for k, (name, shape) in blocks.items():
        m = shared_memory.SharedMemory(name=name)
        try:
            view = signal_buffer(shape, m.buf) if k == "signals" else np.ndarray(shape, dtype=float, buffer=m.buf)
            view[a:b] = sources[k]
            del view  # no view may outlive the block (close() refuses exported buffers)
        finally:
            m.close()
    return res.meta, res.labels
