"""Where chunks run: in-process, a local process pool or Dask; retries; cluster loss."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim._atomic import is_disk_full
from mavsim.batch.chunks import ChunkOutcome, ChunkTask
from mavsim.batch.schedule import _Scheduler
from mavsim.errors import InputError, OutputError

if TYPE_CHECKING:
    pass


#: Attempts of a chunk whose worker process died before it is reported as failed.
MAX_ATTEMPTS = 3
#: How long to wait for a Dask scheduler before giving up (s).
DASK_CONNECT_TIMEOUT_S = 10.0
#: How long closing a Dask client may take (s), e.g. after its scheduler was lost.
DASK_CLOSE_TIMEOUT_S = 5.0
#: How often the parent checks that its executor can still run chunks (s).
CLUSTER_POLL_S = 1.0
#: A Dask cluster without any worker for this long is lost (s), unless
#: ``$MAVSIM_DASK_NO_WORKERS_S`` says otherwise.
NO_WORKERS_GRACE_S = 10.0
#: The environment variable that sets how long a Dask cluster may be without workers.
NO_WORKERS_ENV = "MAVSIM_DASK_NO_WORKERS_S"


def no_workers_grace_s() -> float:
    """How long a Dask cluster may have no worker before the sweep ends (s).

    ``$MAVSIM_DASK_NO_WORKERS_S``, else :data:`NO_WORKERS_GRACE_S`. A restarted worker
    rejoins within it; a cluster whose workers all went away ends the sweep after it.

    Raises
    ------
    InputError
        If the variable is not a positive number of seconds.
    """
    from mavsim.limits import positive_env

    return positive_env(NO_WORKERS_ENV, NO_WORKERS_GRACE_S, "seconds")


# -- executors -----------------------------------------------------------------------------


class _Executor:
    """A concurrent.futures executor that can be recreated after a worker died."""

    kind = "inline"

    def __init__(self) -> None:
        self.capacity = 1
        self.workers_write = True

    def submit(self, fn: Callable[[ChunkTask], Any], task: ChunkTask) -> cf.Future[Any]:
        future: cf.Future[Any] = cf.Future()
        try:
            future.set_result(fn(task))
        except Exception as exc:  # reported per chunk by the caller
            future.set_exception(exc)
        return future

    def restart(self) -> None:
        """Replace broken workers (nothing to do in-process)."""

    def lost(self) -> str | None:
        """What was lost if the executor can no longer run anything (else None)."""
        return None

    def shutdown(self, *, cancel: bool) -> None:
        """Release the workers; with `cancel`, stop outstanding work now."""

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "workers": self.capacity}


def _worker_init(lifeline: Any, environ: dict[str, str]) -> None:
    """Set up a pool worker: the parent's environment; leave Ctrl-C to it, and die with it.

    A worker forks from a server that kept the environment of the moment it started (the
    first sweep of the process); `environ` is the parent's when this pool was made, so a
    variable set or removed since (in a notebook, say) reaches the workers.

    A worker blocked on the task queue never notices that the parent was killed
    (SIGKILL), so a daemon thread waits on the read end of a pipe whose only writer is
    the parent; it reads EOF when the parent is gone and ends the worker. A chunk then
    stops mid-way and leaves at most a temporary file, which resume removes.
    """
    os.environ.clear()
    os.environ.update(environ)
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        with contextlib.suppress(EOFError, OSError):
            lifeline.recv()  # nothing is ever sent: this returns only at EOF
        os._exit(1)

    threading.Thread(target=watch, name="mavsim-lifeline", daemon=True).start()


#: Modules the fork server imports once, so that new workers start in milliseconds.
#: Everything a chunk imports on first use belongs here: a module left out is imported
#: again by every worker (and again after each restart of the pool), and the theory
#: columns alone pull in scipy.stats, pandas and networkx, about 1.5 s per worker.
_PRELOAD = (
    "mavsim.batch",
    "mavsim.records",
    "mavsim.record_columns",
    "mavsim.analysis",
    "mavsim.sim",
    "mavsim.sim.prepare",
    "mavsim.sim.fast",
    "mavsim.sim.vector",
    "mavsim.sim.bulk",
    "mavsim.mission",
    "mavsim.physics.energy",
    "mavsim.terrain.landmarks",
    "mavsim.terrain.csgraph",
    "mavsim.theory",
    "mavsim.theory_beyond",
    "mavsim.models.paper.des",
    "mavsim.models.paper.fast",
    "mavsim.models.java.des",
    "mavsim.models.java.fast",
    # pyarrow loads these on its first pa.array() (the shard of a chunk)
    "pandas",
    "pyarrow.pandas_compat",
    "pyarrow.vendored.version",
)


class _ProcessExecutor(_Executor):
    kind = "process"

    def __init__(self, workers: int) -> None:
        super().__init__()
        self.capacity = workers
        method = _fork_method()
        self._ctx = multiprocessing.get_context(method)
        if method == "forkserver":
            # Workers fork from a server that has imported the engines once.
            self._ctx.set_forkserver_preload(list(_PRELOAD))
        self._pool, self._lifeline = self._new()

    def _new(self) -> tuple[cf.ProcessPoolExecutor, Any]:
        # Only this process holds the write end: when it dies, even by SIGKILL, the
        # workers read EOF and exit instead of lingering.
        read_end, write_end = self._ctx.Pipe(duplex=False)
        pool = cf.ProcessPoolExecutor(
            max_workers=self.capacity,
            mp_context=self._ctx,
            initializer=_worker_init,
            initargs=(read_end, dict(os.environ)),
        )
        return pool, write_end

    def submit(self, fn: Callable[[ChunkTask], Any], task: ChunkTask) -> cf.Future[Any]:
        return self._pool.submit(fn, task)

    def restart(self) -> None:
        self._stop(cancel=True)
        self._pool, self._lifeline = self._new()

    def _stop(self, *, cancel: bool) -> None:
        if cancel:
            # Stop at once: a killed chunk leaves only a temporary file, which is ignored.
            procs = list((getattr(self._pool, "_processes", None) or {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                with contextlib.suppress(Exception):
                    p.terminate()
        else:
            self._pool.shutdown(wait=True)
        self._lifeline.close()

    def shutdown(self, *, cancel: bool) -> None:
        self._stop(cancel=cancel)


def _quiet_loggers(prefix: str) -> dict[str, int]:
    """Set `prefix` and its loggers that have a level of their own to CRITICAL.

    Returns their previous levels. (A child's own level, as Dask's logging configuration
    sets, wins over its parent's, so the parent alone is not enough.)
    """
    names = [prefix] + [
        n
        for n, lg in logging.root.manager.loggerDict.items()
        if n.startswith(prefix + ".") and isinstance(lg, logging.Logger) and lg.level
    ]
    levels = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL)
    return levels


def _fork_method() -> str:
    # Never plain fork: the parent may run threads (e.g. a Dask client), and a forked
    # worker would inherit the write end of the process pool's lifeline pipe.
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


def _worker_processes_config() -> Any:
    """Dask configuration under which a LocalCluster's workers fork from a preloaded server.

    Dask spawns its workers by default: each fresh interpreter imports NumPy, pandas and
    the engines again (seconds per worker on a small machine), and again for each worker a
    nanny restarts. Forked from this process's one fork server, shared with the process
    pool, they start in a fraction of that. Returns the configuration object; its
    ``__exit__`` restores the previous method.
    """
    import dask
    from distributed.utils import get_mp_context

    method = _fork_method()
    config = dask.config.set({"distributed.worker.multiprocessing-method": method})
    if method == "forkserver":
        # Dask sets its own preload on first use; set it now, and add the engines.
        get_mp_context().set_forkserver_preload(["distributed", *_PRELOAD])
    return config


class _DaskExecutor(_Executor):
    kind = "dask"

    def __init__(self, address: str, workers: int | None) -> None:
        super().__init__()
        try:
            import distributed
        except ImportError:
            raise InputError(
                "dask: needs Dask distributed, an optional extra: pip install 'mavsim[dask]'"
            ) from None
        self.address = address
        # read before anything starts: a bad value is refused without touching a cluster
        self._grace_s = no_workers_grace_s()
        self._cluster: Any = None
        self._mp_config: Any = None
        # The client logs every dropped connection with a traceback; a lost scheduler or
        # worker is reported by this module in one line instead (see lost()).
        # tornado and asyncio log the futures a lost connection cancels ("Exception in
        # callback ... FutureCancelledError"), which would add lines to the one we print.
        self._log_levels = {
            name: level
            for prefix in ("distributed", "tornado", "asyncio")
            for name, level in _quiet_loggers(prefix).items()
        }
        self._was_lost = False
        try:
            if address == "local":
                self._mp_config = _worker_processes_config()
                self._cluster = distributed.LocalCluster(
                    n_workers=workers or os.cpu_count() or 1,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
                self._client = distributed.Client(self._cluster)
                from mavsim.batch.dask_environ import _SweepEnviron

                # forked from the preloaded server: give them this process's environment
                # (a remote cluster's workers keep their own)
                self._client.register_plugin(_SweepEnviron(dict(os.environ)))
            else:
                self._client = distributed.Client(address, timeout=DASK_CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            self._close()
            raise InputError(f"dask: {address}: cannot reach the scheduler ({exc})") from None
        # A remote cluster may not see our disk: workers return tables, the parent writes.
        self.workers_write = address == "local"
        self.capacity = max(sum(self._client.nthreads().values()), 1)
        # Tasks of a worker that dies are rescheduled by the scheduler itself.
        self._executor = self._client.get_executor(pure=False)
        self._no_workers_since: float | None = None
        self._polled = 0.0

    def lost(self) -> str | None:
        what = self._check_lost()
        self._was_lost |= what is not None
        return what

    def _check_lost(self) -> str | None:
        # The client stops "running" as soon as its connection to the scheduler drops,
        # and cancels every future; nothing finishes after that (the command would hang).
        if self._client.status != "running":
            return f"lost the Dask scheduler at {self.address}"
        now = time.monotonic()
        if now - self._polled < CLUSTER_POLL_S:
            return None
        self._polled = now
        try:
            workers = self._client.scheduler_info(n_workers=-1).get("workers", {})
        except Exception:  # the scheduler went away between the two checks
            return f"lost the Dask scheduler at {self.address}"
        if workers:
            self._no_workers_since = None
            return None
        # A new worker may join soon (e.g. a restarted one); a cluster without workers
        # for a while, though, will never finish the sweep.
        if self._no_workers_since is None:
            self._no_workers_since = now
        if now - self._no_workers_since >= self._grace_s:
            return f"lost every worker of the Dask cluster at {self.address}"
        return None

    def submit(self, fn: Callable[[ChunkTask], Any], task: ChunkTask) -> cf.Future[Any]:
        return self._executor.submit(fn, task)

    def _close(self) -> None:
        with contextlib.suppress(Exception):
            if getattr(self, "_client", None) is not None:
                # bounded: closing a client whose scheduler is gone must not hang
                self._client.close(timeout=DASK_CLOSE_TIMEOUT_S)
        with contextlib.suppress(Exception):
            if self._cluster is not None:
                self._cluster.close()
        if self._mp_config is not None:
            self._mp_config.__exit__(None, None, None)
            self._mp_config = None
        if not self._was_lost:
            # After a loss the client's own threads still log their reconnection attempts.
            for name, level in self._log_levels.items():
                logging.getLogger(name).setLevel(level)

    def shutdown(self, *, cancel: bool) -> None:
        with contextlib.suppress(Exception):
            self._executor.shutdown(wait=not cancel)
        self._close()

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "address": self.address, "workers": self.capacity}


def _make_executor(workers: int | None, dask: str | None) -> _Executor:
    if workers is not None and workers < 1:
        raise InputError(f"workers: {workers}; give at least 1")
    if dask is not None:
        if workers is not None and dask != "local":
            raise InputError(
                "workers: applies to the local pool or a local Dask cluster, not "
                f"to the cluster at {dask}"
            )
        return _DaskExecutor(dask, workers)
    n = workers if workers is not None else (os.cpu_count() or 1)
    return _Executor() if n == 1 else _ProcessExecutor(n)


class ClusterLostError(OutputError):
    """The executor can no longer run chunks (Dask scheduler or every worker lost).

    Attributes
    ----------
    what : str
        What was lost.
    kept : int
        Finished shards in the sweep folder (``--resume`` keeps them).
    """

    def __init__(self, what: str, kept: int, folder: Path) -> None:
        self.what, self.kept, self.folder = what, kept, folder
        super().__init__(
            f"{what}; {kept} finished chunks are kept in {folder}; resume the sweep to "
            "finish (on another cluster or with other workers)"
        )


class _LostError(Exception):
    """Raised inside :func:`_drive` when the executor is lost (see ClusterLostError)."""


def _drive(
    sched: _Scheduler,
    executor: _Executor,
    fn: Callable[[ChunkTask], ChunkOutcome],
) -> None:
    """Run the scheduler's queue on the executor until every cell has stopped.

    Raises
    ------
    _LostError
        If the executor reports that it can no longer run anything.
    """
    inflight: dict[cf.Future[Any], ChunkTask] = {}
    # A bounded window keeps the workers fed without queueing the whole sweep at once.
    limit = 1 if executor.kind == "inline" else 2 * executor.capacity
    while sched.queue or inflight:
        lost = executor.lost()
        if lost:
            raise _LostError(lost)
        broken = _submit_window(sched, executor, fn, inflight, limit)
        if not broken and inflight:
            # A timeout, so that a lost cluster (futures that never finish) is noticed.
            finished, _ = cf.wait(
                list(inflight), timeout=CLUSTER_POLL_S, return_when=cf.FIRST_COMPLETED
            )
            for fut in finished:
                broken |= _collect(sched, fut, inflight.pop(fut))
        if broken:
            # Every outstanding future of a broken pool fails: collect them, then resubmit.
            for fut in cf.as_completed(list(inflight)):
                _collect(sched, fut, inflight.pop(fut))
            executor.restart()


def _submit_window(
    sched: _Scheduler,
    executor: _Executor,
    fn: Callable[[ChunkTask], ChunkOutcome],
    inflight: dict[cf.Future[Any], ChunkTask],
    limit: int,
) -> bool:
    """Submit queued chunks until `limit` are in flight; True if the pool broke.

    Raises
    ------
    _LostError
        If submitting fails because the executor was lost.
    """
    while sched.queue and len(inflight) < limit:
        # A chunk retried after a worker died runs alone, so that a chunk that kills
        # its worker every time uses up its own attempts and nobody else's.
        suspect = sched.queue.peek().attempt > 0
        if suspect and inflight:
            return False
        task = sched.queue.popleft()
        if not executor.workers_write:
            task = _replace_task(task, shard_path=None)
        try:
            inflight[executor.submit(fn, task)] = task
        except BrokenProcessPool:
            _worker_died(sched, task)
            return True
        except Exception:
            sched.queue.appendleft(task)
            lost = executor.lost()
            if lost:
                raise _LostError(lost) from None
            raise
        if suspect:
            return False
    return False


def _replace_task(task: ChunkTask, **changes: Any) -> ChunkTask:
    from dataclasses import replace

    return replace(task, **changes)


def _worker_died(sched: _Scheduler, task: ChunkTask) -> None:
    """Retry a chunk whose worker process died, up to :data:`MAX_ATTEMPTS` attempts."""
    if task.attempt + 1 >= MAX_ATTEMPTS:
        hint = ""
        if sched.chunks_run == 0:
            # Typical cause: the workers re-import the main script and fail there.
            hint = (
                " before any chunk finished (does the calling script guard its entry point "
                "with `if __name__ == '__main__':`? A script read from stdin cannot start "
                "worker processes; use workers=1 there)"
            )
        sched.failed(task, f"its worker process died {MAX_ATTEMPTS} times{hint}")
    else:
        sched.queue.appendleft(_replace_task(task, attempt=task.attempt + 1))


def _collect(sched: _Scheduler, fut: cf.Future[Any], task: ChunkTask) -> bool:
    """Hand a finished future to the scheduler; True if its worker process died."""
    if fut.cancelled():
        # Only a lost Dask scheduler cancels our futures: run the chunk again later (the
        # drive loop notices the loss and stops first).
        sched.queue.appendleft(task)
        return False
    try:
        outcome = fut.result()
    except BrokenProcessPool:
        _worker_died(sched, task)
        return True
    except cf.CancelledError:
        sched.queue.appendleft(task)
        return False
    except Exception as exc:
        sched.failed(task, _describe_error(exc), disk_full=is_disk_full(exc))
        return False
    try:
        sched.done(task, outcome)
    except OSError as exc:  # the parent writes the shard of a remote worker
        sched.failed(task, _describe_error(exc), disk_full=is_disk_full(exc))
    return False


def _describe_error(exc: BaseException) -> str:
    """One line for a chunk's error (an OSError as its reason and file)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename}" if exc.filename else ""
        return f"{exc.strerror}{where}"
    return f"{type(exc).__name__}: {exc}"
