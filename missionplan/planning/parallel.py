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
import pickle
import signal
import sys

from .. import _interrupt
from ..errors import MissionPlanError

__all__ = ["zone_runner", "default_workers", "background", "PARALLEL_FROM"]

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


def background(workers: int | None = 1, scheduler: str | None = None, n_points: int = 0) -> "Background":
    """Where a plan's independent stages run beside each other: forked processes, or in turn in this one.

    A small scene (below :data:`PARALLEL_FROM` points) with more than one
    worker (``None``: the cores) and no ``scheduler`` computes, on Linux,
    its zones and its lower bound in forked processes while this one builds
    the global roadmap. The stages are pure functions of the scene and
    their own seeds, so the plan is the same bytes either way. Large scenes
    use the worker pool for their zones instead (:func:`zone_runner`).
    """
    if workers is None:
        workers = default_workers()
    # Linux only: macOS lists fork too, but its system libraries (Accelerate, which numpy's wheels use there, and
    # the GCD it runs on) are not documented safe in a forked child; there the stages run in turn, as before.
    fork = sys.platform.startswith("linux")
    return Background(fork and scheduler is None and workers > 1 and n_points < PARALLEL_FROM)


class Background:
    """Jobs computed beside the caller (``forked``) or at once in the caller; used as a context manager.

    ``submit(fn, *args)`` returns a job whose ``result()`` is ``fn(*args)``
    or raises what ``fn`` raised. Leaving the block by an exception (a
    Ctrl-C while waiting) terminates the jobs still running.
    """

    def __init__(self, forked: bool) -> None:
        self.forked = forked
        self.jobs: list[_Job] = []

    def submit(self, fn, *args) -> "_Job":
        job = _Job()
        self.jobs.append(job)  # tracked before it starts: an interrupt at its start still stops it
        job.start(fn, args, self.forked)
        return job

    def __enter__(self) -> "Background":
        return self

    def __exit__(self, kind, value, tb) -> None:
        for job in self.jobs:
            job.stop()


class _Job:
    def __init__(self) -> None:
        self.process = self.conn = None
        self.outcome = None

    def start(self, fn, args, forked: bool) -> None:
        if forked:
            try:
                self._fork(fn, args)
                return
            except OSError:  # no process to be had (EAGAIN, ENOMEM): the job runs here instead
                self.stop()
        try:
            self.outcome = ("ok", fn(*args))
        except Exception as exc:  # raised by result(), where a forked job's error is raised
            self.outcome = ("error", exc)

    def _fork(self, fn, args) -> None:
        ctx = multiprocessing.get_context("fork")
        self.conn, child = ctx.Pipe(duplex=False)
        self.process = ctx.Process(target=_run_job, args=(child, os.getpid(), fn, args), daemon=True)
        try:
            with _interrupt.deferred():  # a process half started cannot be stopped: no interrupt in here
                self.process.start()
        finally:
            child.close()

    def result(self):
        if self.outcome is None:
            try:
                payload = self.conn.recv_bytes()
            except EOFError:  # the process died without answering (killed, out of memory)
                self.process.join()
                code = self.process.exitcode
                raise MissionPlanError(f"a planning process ended without a result (exit status {code})") from None
            self.outcome = pickle.loads(payload)
            self.stop()
        kind, value = self.outcome
        if kind == "error":
            raise value
        return value

    def stop(self) -> None:
        if self.process is None:
            return
        with _interrupt.deferred():
            if self.process.pid is not None:  # started
                if self.process.is_alive():
                    self.process.terminate()
                self.process.join()
            self.conn.close()
        self.process = None


def _run_job(conn, parent: int, fn, args) -> None:
    """A forked job: Ctrl-C is the parent's, death with the parent, the outcome pickled back."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent)
    _fresh_streams()
    try:
        outcome = ("ok", fn(*args))
    except Exception as exc:
        outcome = ("error", _portable(exc))
    try:
        payload = pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # a result that cannot be pickled: the caller gets why
        payload = pickle.dumps(("error", MissionPlanError(f"a planning result could not be pickled ({exc})")))
    conn.send_bytes(payload)
    conn.close()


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


def _fresh_streams() -> None:
    """A forked child's own Python-level stdout and stderr, on the same descriptors.

    A thread of the parent (the progress display) may have held the old
    streams' locks at the fork; a warning written through them would wait
    for ever.
    """
    for name, fd in (("stdout", 1), ("stderr", 2)):
        old = getattr(sys, name)
        try:
            setattr(sys, name, open(os.dup(fd), "w", encoding=getattr(old, "encoding", None) or "utf-8",
                                    errors="backslashreplace", buffering=1))
        except OSError:  # the descriptor is closed: keep the old object
            pass


def _init_worker(scene, parent: int) -> None:
    global _SCENE
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and terminates us
    _die_with_parent(parent)
    _fresh_streams()
    _SCENE = scene


def _call(job):
    k, fn, args = job
    try:
        return k, fn(_SCENE, *args)
    except Exception as exc:
        error = _portable(exc)
    # Raised outside the handler, so the original is not its __context__: with tblib's exception pickling
    # installed (distributed installs it) the context is pickled too, and an error that cannot be rebuilt
    # there would stop the pool as before.
    raise error


def _portable(error: Exception) -> Exception:
    """``error`` if it survives pickling both ways, else a :class:`MissionPlanError` with its text.

    An error that pickles but cannot be rebuilt (its ``__init__`` wants
    more than its message) would fail in the parent: in a pool's result
    thread that failure leaves the map waiting for ever.
    """
    try:
        pickle.loads(pickle.dumps(error, protocol=pickle.HIGHEST_PROTOCOL))
        return error
    except Exception:
        return MissionPlanError(f"{type(error).__name__}: {error}")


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
