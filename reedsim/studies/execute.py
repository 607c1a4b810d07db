"""Executors: run chains of point tasks in-process or on a dask.distributed cluster.

A *chain* is a list of neighbouring points evaluated in order, each warm-started from the
previous successful result of its chain (a warm start cuts the revolutions a point needs).
Chains are independent, so a cluster runs as many at once as it has workers. On dask, a
chain is a sequence of futures each taking the previous one as its ``start`` argument, so
the scheduler keeps a chain on one worker and runs different chains side by side.

With ``chained=False`` every point starts from ``start`` itself (a fixed reference point's
converged state, the sweep's choice): a point's numbers are then a function of that point
alone, bit for bit the same whatever the number of workers, the chains or the order, and
the points are batched into independent tasks of many points (no task waits on another).

Every executor calls ``on_done(outcome)`` in the client process as each point finishes; the
study writes the result there, so a remote cluster needs no shared file system.

Three executors: :class:`SerialExecutor` (this process), :class:`ProcessExecutor` (worker
processes on this machine, ``--workers N``) and :class:`DaskExecutor` (a dask.distributed
cluster, ``--scheduler ADDRESS``; also a LocalCluster when asked for by name).
"""

from __future__ import annotations

import logging
import os
import sys
import warnings
from collections.abc import Callable, Sequence

from reedsim.studies import evaluate as ev

logger = logging.getLogger(__name__)

Chains = Sequence[Sequence[ev.PointTask]]


class SerialExecutor:
    """Everything in this process, one point after another (tests, ``--workers 1``)."""

    workers = 1
    in_process = True

    def run(self, chains: Chains, on_done: Callable[[ev.Outcome], None], *, start=None,
            chained: bool = True):
        for k, chain in enumerate(chains):
            prev = _chain_start(start, k)
            for task in chain:
                out = ev.evaluate_task(task, prev)
                if out.status == "ok" and chained:
                    prev = out
                on_done(out)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _chain_start(start, k: int):
    """The warm start of chain ``k``: ``start`` itself, or its ``k``-th entry when it is a
    list (one warm start per chain, e.g. each point's last result in a calibration)."""
    if isinstance(start, list):
        return start[k] if k < len(start) else None
    return start


def _evaluate_chunk(tasks: list[ev.PointTask], prev, start,
                    chained: bool = True) -> list[ev.Outcome]:
    """On a worker: a few consecutive points of a chain, each warm-started from the last
    success (``prev``: the previous chunk's outcomes), or each from ``start`` when not
    ``chained``."""
    warm = start
    for o in prev or ():
        if o.status == "ok" and chained:
            warm = o
    outs = []
    for task in tasks:
        out = ev.evaluate_task(task, warm)
        if out.status == "ok" and chained:
            warm = out
        outs.append(out)
    return outs


#: most points in one task of an unchained run (results reach the client per task)
MAX_POINTS_PER_TASK = 32


def independent_chunks(tasks: list, workers: int, smallest: int) -> list[list]:
    """Independent points cut into tasks of falling size, in order (guided self-scheduling):
    each task takes ``1 / (2 workers)`` of the points not yet cut, at least ``smallest`` and
    at most :data:`MAX_POINTS_PER_TASK`. The first tasks are large (few round trips); the
    last are ``smallest`` points, so the workers run out of work within a few points of each
    other. Equal tasks of 32 left a whole task's imbalance at the end: 400 points on two
    workers were 13 tasks, one worker ran 7 of them (224 points), which caps the speed-up
    at 1.78x. A point's numbers do not depend on its task (each starts from ``start``)."""
    out, i, w = [], 0, 2 * max(workers, 1)
    while i < len(tasks):
        size = max(smallest, min(MAX_POINTS_PER_TASK, -(-(len(tasks) - i) // w)))
        out.append(tasks[i:i + size])
        i += size
    return out


#: dask settings of the LocalCluster a study starts: fewer wake-ups of its servers (the
#: scheduler and the nannies run in this process, one worker per core beside it), which a
#: compute-bound sweep does not need. No statistical profiler in the workers (sampling every
#: worker's stack cost about 1.6 % of a core per worker); the system monitor (dashboard
#: figures) and the memory monitor (spill, pause) at 2 s and 1 s instead of 500 ms and
#: 100 ms. Idle two-worker cluster, CPU per 10 s at load 13: this process 0.44 -> 0.32-0.35
#: s, each worker 0.18-0.22 -> 0.15-0.18 s. The event-loop tick (20 ms) costs more still
#: (with it at 1 s: 0.08 and 0.03 s), but a 200-point sweep then took 11.4-12.7 s of wall
#: time instead of 7.7-10.5 s (alternated, load 12-13), so it stays (docs/studies.md
#: "Performance").
CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
}


def prepare_worker(coolprop: bool = True) -> bool:
    """On a worker, before its first point: load the cycle's compiled kernels (numba's
    cache) and, with ``coolprop``, CoolProp: 3-5 s of CPU that a worker would otherwise spend
    inside its first task (:meth:`DaskExecutor.run` runs it on every worker at once, the
    first time). False when an import fails: the points then fail with their own error, in
    the table."""
    try:
        if coolprop:
            from CoolProp import CoolProp  # noqa: F401

        import rom._gas  # noqa: F401
        import rom._kernels  # noqa: F401
    except ImportError:
        return False
    return True


def _failed(chunk: Sequence[ev.PointTask], why: str) -> list[ev.Outcome]:
    """The outcomes of points that did not run (their task failed) for the reason ``why``."""
    return [ev.Outcome(t.key, t.index, t.point, "error", error=why) for t in chunk]


def _start_method() -> str:
    """``fork`` on Linux (the workers start from this process's memory: the compiled kernels,
    CoolProp's fluid library and the gas tables it has loaded, nothing to import again);
    ``spawn`` elsewhere (macOS and Windows, where forking a process that has loaded system
    frameworks is unsafe; each worker then imports and loads what it needs itself)."""
    return "fork" if sys.platform.startswith("linux") else "spawn"


def _worker_init(parent_pid: int) -> None:
    """In a local worker process, once: leave Ctrl-C to the client (which stops the pool,
    so an interrupted study prints no traceback per worker), exit when the client is gone,
    and load the kernels when the worker did not inherit them (``spawn``)."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(parent_pid,), daemon=True,
                     name="reedsim-parent-watch").start()
    if _start_method() != "fork":
        prepare_worker()


def _exit_with_parent(parent_pid: int, interval_s: float = 1.0) -> None:
    """A worker whose client was killed (SIGTERM, SIGKILL, a crash) would wait for tasks
    forever: its copy of the task pipe keeps the pipe open. Exit within ``interval_s`` of
    the client's end instead (the worker is then re-parented, ``getppid`` changes)."""
    import time

    while os.getppid() == parent_pid:
        time.sleep(interval_s)
    os._exit(1)


class ProcessExecutor:
    """Worker processes on this machine (``--workers N``): a process pool, one
    single-threaded worker per core by default.

    On Linux the workers are forked from this process when the first batch of tasks is
    submitted, so they start in milliseconds with what this process has already loaded: the
    cycle's compiled kernels, CoolProp's fluid library (3-4 s to load in each new process)
    and the gas tables. A sweep computes its reference point first, in this process (it is
    the one point every other point waits for), so its workers are forked warm; a 400-point
    sweep on two workers then spends its wall time on the points, not on starting a cluster
    (docs/studies.md "Performance"). Tasks are the same as on dask: chains of up to
    ``points_per_task`` points, or the falling-size batches of an unchained run
    (:func:`independent_chunks`); a chain's next task is submitted when its previous one
    returns, warm-started from the chain's last success (as :class:`SerialExecutor` does).

    A worker that dies (killed, out of memory, a crash in compiled code) breaks the pool: the
    points not finished are recorded as failed with that reason (``--retry-failed`` runs them
    again) and the next :meth:`run` starts a new pool.
    """

    in_process = False

    def __init__(self, *, workers: int | None = None, points_per_task: int = 4):
        self.points_per_task = max(1, int(points_per_task))
        self.n_workers = max(1, int(workers or os.cpu_count() or 1))
        self._pool = None
        self._broken = "a worker process died"   # why, once the pool has broken

    @property
    def workers(self) -> int:
        return self.n_workers

    def _get_pool(self):
        if self._pool is None:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            if _start_method() == "fork":
                # the compiled kernels once here, not once per worker (CoolProp only when
                # this process has loaded it: an ideal-gas study never needs it)
                prepare_worker(coolprop=False)

            logger.info("starting %d local worker processes (%s)", self.n_workers,
                        _start_method())
            pool = ProcessPoolExecutor(
                max_workers=self.n_workers, initializer=_worker_init,
                initargs=(os.getpid(),), mp_context=multiprocessing.get_context(_start_method()))
            with warnings.catch_warnings():
                # Python >= 3.12 warns when a process with threads forks (numpy's BLAS
                # pool, a progress bar's ticker): the workers only evaluate points and
                # never take those threads' locks. With "fork" the pool starts all its
                # workers at its first task, here.
                warnings.filterwarnings("ignore", message=r".*fork\(\) may lead to deadlocks",
                                        category=DeprecationWarning)
                pool.submit(os.getpid).result()
            self._pool = pool
        return self._pool

    def worker_pids(self) -> list[int]:
        """The process ids of the running workers (empty before the first pool starts)."""
        procs = getattr(self._pool, "_processes", None) or {}
        return sorted(int(p) for p in procs)

    def run(self, chains: Chains, on_done: Callable[[ev.Outcome], None], *, start=None,
            chained: bool = True):
        if self._pool is None and sum(len(c) for c in chains) == 1:
            # one point (a sweep's reference): here, which also loads what the workers
            # will inherit; no pool for a single task
            SerialExecutor().run(chains, on_done, start=start, chained=chained)
            return
        from concurrent.futures import FIRST_COMPLETED, wait

        pool, k = self._get_pool(), self.points_per_task
        pending = {}   # future -> (chain number or None, its tasks)
        queues, warm = [], []

        def submit(n, chunk, prev):
            pending[pool.submit(_evaluate_chunk, chunk, None, prev, chained)] = (n, chunk)

        if not chained:   # every point from `start`: independent batches of many points
            flat = [t for chain in chains for t in chain]
            for chunk in independent_chunks(flat, self.workers, k):
                submit(None, chunk, start)
        else:
            for n, chain in enumerate(chains):
                queues.append([list(chain[i:i + k]) for i in range(0, len(chain), k)])
                warm.append(_chain_start(start, n))
                if queues[n]:
                    submit(n, queues[n].pop(0), warm[n])
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    n, chunk = pending.pop(fut)
                    outs = self._results(fut, chunk)
                    for out in outs:
                        if n is not None and out.status == "ok":
                            warm[n] = out.warm   # only the state travels to the worker
                        on_done(out)
                    if n is None or not queues[n]:
                        continue
                    if self._pool is pool:
                        submit(n, queues[n].pop(0), warm[n])
                    else:   # the pool broke: the chain's other points fail with it
                        why = self._broken
                        for out in _failed([t for rest in queues[n] for t in rest], why):
                            on_done(out)
                        queues[n] = []
        except BaseException:
            for fut in pending:
                fut.cancel()
            self._stop(kill=True)
            raise

    def _results(self, fut, chunk: list[ev.PointTask]) -> list[ev.Outcome]:
        from concurrent.futures.process import BrokenProcessPool

        try:
            return fut.result()
        except BrokenProcessPool as exc:
            if self._pool is not None:
                self._broken = f"a worker process died ({exc})"
                self._stop(kill=True)   # unusable now; the next run starts a new one
            why = self._broken
        except Exception as exc:  # noqa: BLE001 - an unpicklable task or result: record, go on
            why = f"{type(exc).__name__}: {exc}"
        return _failed(chunk, why)

    def _stop(self, *, kill: bool) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if kill:
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        self._stop(kill=False)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class DaskExecutor:
    """A dask.distributed client: a LocalCluster (one single-threaded worker process per
    core by default) or an existing scheduler at ``address``.

    ``points_per_task``: consecutive points of a chain evaluated in one dask task (a cycle
    takes ~0.1 s, so one point per task would spend a good part of it on scheduling round
    trips); their results reach the client, and the store, together.
    """

    def __init__(self, *, address: str | None = None, workers: int | None = None,
                 points_per_task: int = 4):
        self.points_per_task = max(1, int(points_per_task))
        self.address = address
        self.n_workers = workers or os.cpu_count() or 1
        self._cluster = None
        self._client = None
        self._prepared = False

    @property
    def client(self):
        if self._client is None:
            self._client = self._connect()
        return self._client

    in_process = False

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {})) or self.n_workers

    def _connect(self):
        from distributed import Client, LocalCluster

        if self.address is not None:
            logger.info("connecting to the dask scheduler at %s", self.address)
            return Client(self.address)
        logger.info("starting a dask LocalCluster with %d workers", self.n_workers)
        # the in-process scheduler logs its start and close at INFO: keep the CLI quiet
        logging.getLogger("distributed").setLevel(max(logging.WARNING, logger.getEffectiveLevel()))
        import dask

        with dask.config.set(CLUSTER_CONFIG):
            self._cluster = LocalCluster(
                n_workers=self.n_workers, threads_per_worker=1, processes=True,
                # no fixed dashboard port: None would still bind the scheduler's HTTP server
                # to 8787 and warn when another cluster holds it; a free local port never
                # clashes
                dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
        return Client(self._cluster)

    def run(self, chains: Chains, on_done: Callable[[ev.Outcome], None], *, start=None,
            chained: bool = True):
        from distributed import as_completed

        client = self.client
        if not self._prepared:   # every worker loads the kernels and CoolProp at once
            try:
                client.run(prepare_worker)
            except Exception as exc:  # noqa: BLE001 - a lost worker: its tasks will tell
                logger.warning("preparing the dask workers failed (%s: %s); going on",
                               type(exc).__name__, exc)
            self._prepared = True
        tasks, futures = {}, []
        k = self.points_per_task
        if not chained:  # every point from `start`: independent tasks of many points
            flat = [t for chain in chains for t in chain]
            for chunk in independent_chunks(flat, self.workers, k):
                fut = client.submit(_evaluate_chunk, chunk, None, start, False, pure=False)
                tasks[fut.key] = chunk
                futures.append(fut)
            chains = ()
        for n, chain in enumerate(chains):
            prev = None
            first = _chain_start(start, n)
            for i in range(0, len(chain), k):
                chunk = list(chain[i:i + k])
                fut = client.submit(_evaluate_chunk, chunk, prev, first, pure=False)
                tasks[fut.key] = chunk
                futures.append(fut)
                prev = fut
        try:
            for fut in as_completed(futures):
                for out in _results(fut, tasks[fut.key]):
                    on_done(out)
        except BaseException:
            client.cancel(futures)
            raise

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
            self._prepared = False
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _results(fut, chunk: list[ev.PointTask]) -> list[ev.Outcome]:
    try:
        return fut.result()
    except Exception as exc:  # a lost worker or an unpicklable result: record, go on
        return _failed(chunk, f"{type(exc).__name__}: {exc}")


def make_executor(*, workers: int | None = None, scheduler: str | None = None):
    """``--workers 1`` -> in-process; ``--scheduler ADDRESS`` -> that dask cluster; else
    ``workers`` (default: one per core) local worker processes (:class:`ProcessExecutor`)."""
    if scheduler is not None:
        return DaskExecutor(address=scheduler)
    if (workers or os.cpu_count() or 1) == 1:   # one core: no pool to feed
        return SerialExecutor()
    return ProcessExecutor(workers=workers)
