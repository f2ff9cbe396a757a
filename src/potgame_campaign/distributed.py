"""Episodes on Dask distributed: an embedded LocalCluster or an existing scheduler.

Episodes are independent tasks (:func:`episode_task`, one per index), so a
campaign scales from one laptop core to a lab's machines without code
changes:

- default: an embedded :class:`distributed.LocalCluster` with one worker
  *process* per core (``--workers K`` to choose), one thread each (a solve
  and the physics are CPU-bound Python/C; threads would share one GIL),
  bound to 127.0.0.1, no dashboard (the scheduler still opens Dask's small
  HTTP endpoint for health and metrics, on 127.0.0.1 too: port 8787 or the
  next free one -- upstream behaviour, dask/distributed issue 7207);
- ``--scheduler tcp://HOST:PORT``: attach to a running cluster.  A lab starts
  one with the same pinned environment on every machine
  (``scripts/setup.sh``): ``dask scheduler --host HOST --port 8786`` on one,
  ``dask worker tcp://HOST:8786 --nworkers N --nthreads 1`` on each.

Each task gets the whole preset (including the base scenario's text), so
workers need no shared file system; results come back to the client, which
alone writes the output folder.  A worker keeps one built solver per problem
structure (:mod:`potgame_campaign.adapter`) across its tasks.

Why Dask and not Ray: the tasks are coarse (seconds each) and stateless, so
both would do; Dask's ``distributed`` is a pure-Python wheel pinned in
``requirements.txt`` with a two-command cluster (``dask scheduler`` /
``dask worker``), while Ray brings a large native runtime and its own object
store that this workload does not need.
"""
from __future__ import annotations

import logging
import os
from contextlib import contextmanager

_PRESETS: dict = {}


class SchedulerError(RuntimeError):
    """The scheduler address cannot be reached (or is malformed)."""


def episode_task(preset_data: dict, seed: int, index: int):
    """Run one episode on a worker: ``(record, timing, track)``."""
    from .episode import run_episode
    from .preset import preset_from_data
    key = repr(sorted(preset_data.items()))
    preset = _PRESETS.get(key)
    if preset is None:
        preset = _PRESETS[key] = preset_from_data(preset_data)
    return run_episode(preset, seed, index)


def _quiet_logs() -> None:
    # the progress bar is the output; Dask's INFO lines would drown it
    for name in ("distributed", "distributed.worker", "distributed.nanny",
                 "distributed.scheduler", "distributed.core", "distributed.comm"):
        logging.getLogger(name).setLevel(logging.ERROR)


def connect(scheduler: str, timeout_s: float = 5.0):
    """A client of the running scheduler at ``scheduler`` (``tcp://HOST:PORT``).

    Raises
    ------
    SchedulerError
        Unreachable within ``timeout_s`` or not an address.
    """
    from distributed import Client
    _quiet_logs()
    try:
        return Client(scheduler, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        raise SchedulerError(f"cannot reach the Dask scheduler {scheduler!r} within "
                             f"{timeout_s:g} s ({type(e).__name__})") from None


@contextmanager
def client_for(workers: int | None = None, scheduler: str | None = None):
    """A Dask client: attached to ``scheduler``, or on an embedded LocalCluster.

    Parameters
    ----------
    workers : int, optional
        LocalCluster worker processes (default: one per core).
    scheduler : str, optional
        Address of a running scheduler (then ``workers`` is ignored).
    """
    _quiet_logs()
    if scheduler:
        client = connect(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    from distributed import Client, LocalCluster
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           host="127.0.0.1", scheduler_port=0, dashboard_address=None,
                           silence_logs=logging.ERROR)
    try:
        client = Client(cluster, set_as_default=False)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()
