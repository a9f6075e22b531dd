"""Dask settings for the workers of a sweep, and a local cluster started with them.

A run of a sweep is about 50 ms of Python that holds the GIL throughout. A Dask
worker runs it in a thread beside the worker's event loop, and with Dask's
defaults that loop wakes often even when there is nothing to do: the profiler
samples every thread every 10 ms, the tick that watches the loop fires every
20 ms, the memory monitor every 100 ms and the system monitor every 500 ms.
Each wake takes the GIL from the run for a moment, and the run pays for the
switch (the GIL's convoy effect, dask/distributed#6325).

:data:`WORKER_CONFIG` turns the profiler off and slows the other timers to a
pace that still serves their purpose for sweeps (runs of milliseconds, a few
hundred MB per worker). Nothing in it changes which worker runs what, or any
row of the results. What it bought, measured on the project's 2-core machine:

* the thread running the plans was preempted 219 times per run with Dask's
  defaults, 58 with these settings, and 35 with these settings and 8 runs per
  task (``pfik.experiments.sweep.DASK_BATCH``, what ``Sweep.run`` sends);
  in a local (loky) worker process, 14 times (counted over 189-252 runs of
  the figure-3 study on 2 workers, nothing else running);
* an idle 2-worker cluster used 0.085 of a core with the profiler off and
  Dask's other defaults, and 0.03 with these settings;
* the same 30 plans in a worker's task thread took 9-19 % more CPU time than on
  the same worker's event-loop thread (the loop stopped meanwhile) with Dask's
  timers, and -8 to +1 % with these settings.

What the remaining preemptions cost a whole study is measured by
``benchmarks/sweep.py`` (``benchmarks/results/sweep.md``).

:func:`local_cluster` starts a cluster on this machine with these settings; for
a cluster started elsewhere, give the same settings to its workers (Dask reads
them from ``DASK_...`` environment variables, :data:`WORKER_ENVIRONMENT`, or
from a YAML file).

Examples
--------
>>> from pfik.experiments import Sweep, local_cluster
>>> sweep = Sweep.grid("far_goal", {"particles": [5]}, runs=2)
>>> with local_cluster(n_workers=2, processes=False) as client:
...     df = sweep.run(client=client, progress=False)
>>> df[["scene", "run", "reached"]].values.tolist()
[['far_goal', 0, False], ['far_goal', 1, False]]
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from pfik._validate import is_integer
from pfik.experiments.grid import SweepError

__all__ = ["WORKER_CONFIG", "WORKER_ENVIRONMENT", "local_cluster", "require_distributed"]

#: Dask configuration for workers running pfik sweeps (``dask.config`` keys).
WORKER_CONFIG: dict[str, Any] = {
    # The statistical profiler is for finding slow tasks; a sweep measures its
    # runs itself (the time columns of every row).
    "distributed.worker.profile.enabled": False,
    # Only warns when the loop is blocked for more than tick.limit (3 s).
    "distributed.admin.tick.interval": "200ms",
    # Memory limits are still enforced, checked once a second.
    "distributed.worker.memory.monitor-interval": "1s",
    # Feeds the dashboard's CPU, memory and network plots.
    "distributed.admin.system-monitor.interval": "2s",
}


def _environment_name(key: str) -> str:
    return "DASK_" + key.upper().replace(".", "__").replace("-", "_")


#: The same settings as environment variables, for ``dask worker`` started by hand
#: or by a cluster manager, e.g. ``DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL=200ms``.
WORKER_ENVIRONMENT: dict[str, str] = {
    _environment_name(key): str(value) for key, value in WORKER_CONFIG.items()}


def require_distributed(what: str) -> Any:
    """``dask.distributed``, or a :class:`SweepError` saying that ``what`` needs it."""
    try:
        import dask.distributed
    except ImportError:
        raise SweepError("scheduler", f"{what} needs dask.distributed "
                         "(pip install 'dask[distributed]')") from None
    return dask.distributed


@contextmanager
def local_cluster(n_workers: int = 2, *, threads_per_worker: int = 1,
                  config: dict[str, Any] | None = None, **cluster_options: Any) -> Iterator[Any]:
    """A ``dask.distributed.LocalCluster`` on loopback with :data:`WORKER_CONFIG`, and its client.

    Parameters
    ----------
    n_workers : int
        Worker processes. Default 2.
    threads_per_worker : int
        Threads per worker. Default 1: a run holds the GIL, so more threads
        in one process do not run more plans at once.
    config : dict, optional
        Dask settings to use instead of :data:`WORKER_CONFIG` (``{}``: Dask's
        own defaults).
    **cluster_options
        Passed on to ``LocalCluster`` (for example ``processes=False``).

    Yields
    ------
    dask.distributed.Client
        Connected to the cluster; both are closed when the block ends.

    Raises
    ------
    SweepError
        ``n_workers`` or ``threads_per_worker`` is not an integer >= 1, or
        dask.distributed is not installed.
    """
    for name, value in (("n_workers", n_workers), ("threads_per_worker", threads_per_worker)):
        if not is_integer(value) or value < 1:
            raise SweepError(name, f"expected an integer >= 1, got {value!r}")
    distributed = require_distributed("a local Dask cluster")
    import dask
    # TCP on loopback, as a real cluster talks (in-process workers would default to inproc://).
    options = {"processes": True, "host": "127.0.0.1", "protocol": "tcp", "dashboard_address": None,
               **cluster_options}
    # Workers take their settings from the configuration in force when they start.
    with dask.config.set(WORKER_CONFIG if config is None else config), distributed.LocalCluster(
            n_workers=int(n_workers), threads_per_worker=int(threads_per_worker), **options) as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        yield client
