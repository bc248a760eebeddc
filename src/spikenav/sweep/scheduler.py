"""Where work runs: in this process (``serial``), a fresh ``LocalCluster`` or a running cluster.

Dask is imported only here (:func:`require_distributed`, which the sweep runner and the
exhaustive evaluation go through) and only when asked for, so the rest of spikenav works without
it; a missing ``dask[distributed]`` is a one-line :class:`SchedulerError` with the install hint.
"""

from __future__ import annotations

import os
import re
from contextlib import contextmanager

from spikenav.core.errors import SpikenavError

SERIAL = "serial"
LOCAL = "local"

#: ``host:port`` or ``scheme://host:port`` (tcp, tls, inproc, ws, wss, ucx).
_ADDRESS = re.compile(r"^((tcp|tls|inproc|ws|wss|ucx)://)?[^\s:/]+(:\d+)?(/.*)?$")


class SchedulerError(SpikenavError):
    """The scheduler cannot be used: bad name or address, Dask missing, cluster unreachable."""


def require_distributed():
    """The ``distributed`` module, or a :class:`SchedulerError` with the install hint."""
    try:
        import distributed
    except ImportError:
        raise SchedulerError("Dask is not installed: pip install 'spikenav[dask]' (dask[distributed])") from None
    return distributed


def check_scheduler(scheduler: str, workers: int | None = None) -> str:
    """Validate ``scheduler`` (``serial``, ``local`` or an address) and ``workers``; returns it.

    Raises
    ------
    SchedulerError
        Unknown name, malformed address, or ``workers < 1``.
    """
    scheduler = str(scheduler).strip()
    if workers is not None and int(workers) < 1:
        raise SchedulerError(f"--workers must be >= 1, got {workers}")
    if scheduler in (SERIAL, LOCAL):
        return scheduler
    if not scheduler or "://" not in scheduler and ":" not in scheduler or not _ADDRESS.match(scheduler):
        raise SchedulerError(
            f"--scheduler is serial, local or a cluster address such as tcp://host:8786, got {scheduler!r}"
        )
    return scheduler


def default_workers() -> int:
    """Workers of a ``local`` cluster when none are asked for: one per core."""
    return max(1, os.cpu_count() or 1)


@contextmanager
def open_client(scheduler: str = LOCAL, workers: int | None = None, timeout_s: float = 10.0):
    """Yield a ``distributed.Client`` (``None`` for ``serial``) and shut down what was started.

    ``local`` starts ``LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)``;
    each worker runs numba single-threaded, so ``workers`` processes use ``workers`` cores.
    An address connects to a running scheduler (``workers`` is then ignored), waiting up to
    ``timeout_s`` seconds.

    Raises
    ------
    SchedulerError
        Bad scheduler, Dask missing, or no scheduler answering at the address.

    Examples
    --------
    >>> from spikenav.sweep import open_client
    >>> with open_client("serial") as client:  # serial: cells run in this process, no Dask
    ...     print(client)
    None
    """
    scheduler = check_scheduler(scheduler, workers)
    if scheduler == SERIAL:
        yield None
        return
    distributed = require_distributed()
    if scheduler == LOCAL:
        n = int(workers) if workers else default_workers()
        cluster = distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
        )
        try:
            with distributed.Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    try:
        client = distributed.Client(scheduler, timeout=f"{float(timeout_s)}s")
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    with client:
        yield client
