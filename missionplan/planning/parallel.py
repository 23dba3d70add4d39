"""Running the zones' step 2 in parallel: in-process, in local processes, or on a Dask cluster.

Zones are independent until the global tour: each zone's
:func:`~missionplan.planning.hierarchy.plan_zone` is a pure function of
the scene, the zone and its own seed, so any process may run it and the
plan is byte-identical whichever ran it (on one kind of machine: another
CPU or BLAS could round differently). :func:`zone_runner` returns the map
the planner calls.

* ``workers=1``: in this process.
* ``workers=N``: ``N`` local processes (``multiprocessing``, forked where
  the platform allows it, so the scene is not copied); the workers ignore
  Ctrl-C and are terminated when the parent is interrupted. A Ctrl-C while
  the pool starts or stops is held back until it has (an interrupt there
  left workers running, holding the command's stdout and stderr open), and
  on Linux a worker is killed when its parent dies, whatever the parent
  died of.
* ``scheduler="tcp://host:8786"``: the zones run on an existing Dask
  distributed cluster (``pip install 'missionplan[dask]'``); the scene is
  scattered to every worker once. The workers need missionplan installed.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys

from .. import _interrupt
from ..errors import MissionPlanError

__all__ = ["zone_runner", "default_workers", "PARALLEL_FROM"]

#: With the default worker count, scenes of fewer points are planned in-process:
#: starting processes would cost more than they save.
PARALLEL_FROM = 1000


_SCENE = None  # the scene of this worker process (set once by _init_worker)


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def zone_runner(workers: int | None = 1, scheduler: str | None = None, n_points: int = 0):
    """A map ``run(fn, scene, jobs, tick=None) -> [fn(scene, *job) for job in jobs]``, in job order.

    ``workers=None`` means :func:`default_workers`, in-process below
    :data:`PARALLEL_FROM` points. ``tick(done, total)`` after each job.
    ``fn`` must be a module-level function.
    """
    if workers is None:
        workers = default_workers() if n_points >= PARALLEL_FROM else 1

    def run(fn, scene, jobs, tick=None):
        tick = tick or (lambda done, total: None)
        jobs = list(jobs)
        if scheduler is not None:
            return _dask_map(scheduler, fn, scene, jobs, tick)
        if workers <= 1 or len(jobs) <= 1:
            return _serial_map(fn, scene, jobs, tick)
        return _process_map(workers, fn, scene, jobs, tick)

    return run


def _serial_map(fn, scene, jobs, tick):
    out = []
    for job in jobs:
        out.append(fn(scene, *job))
        tick(len(out), len(jobs))
    return out


def _die_with_parent(parent: int) -> None:
    """Linux: SIGKILL this process when its parent dies (prctl PR_SET_PDEATHSIG); elsewhere nothing."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - no libc prctl
        return
    if os.getppid() != parent:  # the parent died before the prctl took effect
        os._exit(1)


def _init_worker(scene, parent: int) -> None:
    global _SCENE
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and terminates us
    _die_with_parent(parent)
    _SCENE = scene


def _call(job):
    k, fn, args = job
    return k, fn(_SCENE, *args)


def _process_map(workers, fn, scene, jobs, tick):
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    out: list = [None] * len(jobs)
    tasks = [(k, fn, args) for k, args in enumerate(jobs)]
    with _interrupt.deferred():  # a pool half started cannot be stopped: no interrupt in here
        pool = ctx.Pool(min(workers, len(jobs)), initializer=_init_worker, initargs=(scene, os.getpid()))
    try:
        for done, (k, result) in enumerate(pool.imap_unordered(_call, tasks), start=1):
            out[k] = result
            tick(done, len(jobs))
    except BaseException:
        with _interrupt.deferred():
            pool.terminate()
            pool.join()
        raise
    with _interrupt.deferred():
        pool.close()
        pool.join()
    return out


def _dask_map(address, fn, scene, jobs, tick):
    try:
        from distributed import Client, as_completed  # optional extra missionplan[dask]
    except ImportError as exc:  # pragma: no cover - depends on the environment

        raise MissionPlanError(f"--scheduler {address}: needs dask distributed (pip install 'missionplan[dask]')") from exc
    client = Client(address)
    futures = []
    try:
        shared = client.scatter(scene, broadcast=True)
        futures = [client.submit(fn, shared, *args, pure=False) for args in jobs]
        index = {f.key: k for k, f in enumerate(futures)}
        out: list = [None] * len(jobs)
        for done, fut in enumerate(as_completed(futures), start=1):
            out[index[fut.key]] = fut.result()
            tick(done, len(jobs))
        return out
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        client.close()
