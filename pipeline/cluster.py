"""Work spread over a Dask cluster (``--dask ADDRESS|local`` of ``aero2 simulate`` and ``aero2 features``).

Local processes are the default everywhere; a Dask scheduler is used only when asked for.
:func:`dask_map` runs one function over a list of independent tasks on the cluster and gives
the results back in task order, so a table built from them is the same, row for row and byte
for byte, as one built in local processes (each task's arithmetic does not depend on where it
ran). ``docs/report.md`` (*A sweep on a cluster*) says how a large sweep is run and what it costs.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from contextlib import contextmanager

from .errors import InputError

__all__ = ["LOCAL", "NO_DASK", "check_address", "dask_client", "dask_map"]

#: ``--dask local``: a :class:`distributed.LocalCluster` on this machine (one single-threaded worker process per core).
LOCAL = "local"
#: ``--dask none`` (the default of the pipeline's params): no Dask, local processes.
NO_DASK = "none"


def check_address(address: str | None) -> str | None:
    """``address`` normalised: None for no Dask (None, ``""``, ``none``), ``local``, or a scheduler address.

    Raises
    ------
    InputError
        An address that is neither ``local`` nor ``host:port`` / ``tcp://host:port`` (or another
        scheme Dask knows: ``tls://``, ``ucx://``, ``inproc://``).
    """
    if address is None or address.strip().lower() in ("", NO_DASK):
        return None
    address = address.strip()
    if address.lower() == LOCAL:
        return LOCAL
    if "://" not in address and ":" not in address:
        raise InputError(
            f"--dask must be 'local', 'none' or a scheduler address such as tcp://host:8786; got {address!r}"
        )
    return address


@contextmanager
def dask_client(address: str):
    """A connected :class:`distributed.Client`: to a new ``LocalCluster`` for ``local``, else to ``address``.

    Raises
    ------
    InputError
        dask/distributed not installed, or no scheduler answered at ``address``.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - distributed is a dependency
        raise InputError("--dask needs the 'distributed' package (pip install 'dask[distributed]')") from None
    if address == LOCAL:
        n = os.cpu_count() or 1
        with (
            LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
            Client(cluster) as client,
        ):
            yield client
        return
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError) as e:
        raise InputError(f"--dask {address}: no Dask scheduler answered ({e})") from None
    try:
        yield client
    finally:
        client.close()


def dask_map(fn: Callable, tasks: Sequence, address: str, *, progress: bool = False) -> list:
    """``[fn(task) for task in tasks]``, each task run on a worker of the cluster at ``address``.

    Results come back in the order of ``tasks``; an error raised in a task is raised here.
    ``fn`` and the tasks must be picklable (module-level functions, plain data).
    """
    from distributed import as_completed

    with dask_client(address) as client:
        futures = client.map(fn, list(tasks), pure=False)
        if progress:
            from tqdm import tqdm

            for _ in tqdm(as_completed(futures), total=len(futures), desc="dask", unit="task", leave=False):
                pass
        return client.gather(futures)
