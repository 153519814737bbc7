"""The study schedulers, the one way flapmech runs work in parallel.

A backend submits ``fn(*args)`` and returns a future; every backend has the same methods
(``submit``, ``wait_first``, ``is_worker_death``, ``after_failure``, ``close``, and ``warm_up``,
which runs a call once on every worker before the timed work and measures what a task costs the
scheduler: :class:`WarmUp`). Schedulers:
``serial`` (this process), ``processes`` (a ``concurrent.futures.ProcessPoolExecutor`` on the local
cores), ``local`` (a ``dask.distributed.LocalCluster``), ``tcp://HOST:PORT`` (a running Dask
scheduler). Studies (:mod:`flapmech.explore.run`), the optimizer's starts and the co-design's
starts all run on them.
"""

from __future__ import annotations

import gc
import math
import os
import statistics
import time
from dataclasses import dataclass
from typing import Any

from flapmech.errors import InputError
from flapmech.explore.evaluate import evaluate_batch


def local_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


#: Empty tasks timed one after another after a warm-up; their median is a task's scheduler cost.
ROUND_TRIPS = 7


@dataclass(frozen=True)
class WarmUp:
    """What warming a backend's workers up found.

    seconds : wall time (s) until every worker had run the warm-up call (its start-up: spawning,
        importing flapmech, loading the compiled kernels).
    results : the call's result on each worker warmed (one per worker that ran it).
    round_trip_s : median wall time (s) of an empty task submitted and waited for alone: what the
        scheduler costs a task (pickling, queues, its bookkeeping), 0 in this process.
    """

    seconds: float
    results: tuple
    round_trip_s: float


def noop() -> None:
    """An empty task (the scheduler's own cost of a task is its round trip)."""


def settle_worker() -> None:
    """Move what a warmed-up worker holds (flapmech, numba, numpy: some 160 000 objects) out of the
    garbage collector's reach (``gc.freeze``; worker processes only). It lives as long as the
    worker, and the first full collection after the imports, which falls among the study's points,
    would walk all of it: 70-80 ms of CPU, a worker's share of about 15 points."""
    gc.freeze()


def with_pid(fn, *args) -> tuple[int, Any]:
    """(this process's id, ``fn(*args)``): which worker ran a warm-up call (then settled:
    :func:`settle_worker`)."""
    out = fn(*args)
    settle_worker()
    return os.getpid(), out


#: How long (s) a worker done with its warm-up waits for the others (their spawn and import).
WARM_UP_WAIT_S = 300.0


def gathered(fn, args, folder: str, workers: int, wait_s: float) -> tuple[int, Any]:
    """(this process's id, ``fn(*args)``), returned once ``workers`` processes have each checked in
    (a file named by its process id in ``folder``) or after ``wait_s``: a worker holding this task
    cannot take another's, so ``workers`` such tasks run on ``workers`` different workers."""
    from pathlib import Path

    out = fn(*args)
    settle_worker()
    Path(folder, str(os.getpid())).touch()
    t_end = time.monotonic() + wait_s
    while len(os.listdir(folder)) < workers and time.monotonic() < t_end:
        time.sleep(0.002)
    return os.getpid(), out


def _round_trip(submit) -> float:
    times = []
    for _ in range(ROUND_TRIPS):
        t0 = time.perf_counter()
        submit().result()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


class SerialBackend:
    name = "serial"

    generation = 0

    def __init__(self):
        self.workers = 1

    def submit(self, args, fn=evaluate_batch):
        import concurrent.futures as cf

        fut = cf.Future()
        try:
            fut.set_result(fn(*args))
        except Exception as err:  # noqa: BLE001
            fut.set_exception(err)
        return fut

    def wait_first(self, futures):
        return list(futures)

    def warm_up(self, fn=noop, args=()) -> WarmUp:
        """``fn(*args)`` once here (loads the kernels it calls)."""
        t0 = time.perf_counter()
        out = fn(*args)
        return WarmUp(time.perf_counter() - t0, (out,), 0.0)

    def is_worker_death(self, err) -> bool:
        return False

    def after_failure(self, err, generation):
        pass

    def close(self, cancel=False):
        pass


def _exit_with_parent(parent_pid: int) -> None:
    """Pool-worker initializer: leave when the run that started us is gone (killed, even by SIGKILL).

    A pool worker blocks on its task queue, whose write end every worker holds too, so it would
    never see the parent go; a killed run must not leave workers computing for nobody.
    """
    import threading

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="flapmech-exit-with-parent", daemon=True).start()


class ProcessBackend:
    """Worker processes on this machine.

    ``start="spawn"`` (studies): a clean interpreter per worker (numba loads its cache there),
    safe beside threads. ``start="fork"`` (the optimizer's starts): the workers inherit the
    compiled kernels, so a short run pays no start-up.
    """

    name = "processes"

    def __init__(self, workers: int, start: str = "spawn"):
        self.workers = workers
        self.start = start
        self.generation = 0
        self._pool = self._new()

    def _new(self):
        import concurrent.futures as cf
        import multiprocessing as mp

        return cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=mp.get_context(self.start),
                                      initializer=_exit_with_parent, initargs=(os.getpid(),))

    def submit(self, args, fn=evaluate_batch):
        return self._pool.submit(fn, *args)

    def warm_up(self, fn=noop, args=()) -> WarmUp:
        """``fn(*args)`` once on every worker (the pool starts its workers on the first tasks): each
        call, done, waits until every worker has done its own (:func:`gathered`), so no worker
        takes two."""
        import shutil
        import tempfile

        t0 = time.perf_counter()
        folder = tempfile.mkdtemp(prefix="flapmech-warm-up-")
        try:
            futures = [self._pool.submit(gathered, fn, args, folder, self.workers, WARM_UP_WAIT_S)
                       for _ in range(self.workers)]
            out = dict(f.result() for f in futures)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        seconds = time.perf_counter() - t0
        return WarmUp(seconds, tuple(out.values()), _round_trip(lambda: self._pool.submit(noop)))

    def wait_first(self, futures):
        import concurrent.futures as cf

        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return list(done)

    def is_worker_death(self, err) -> bool:
        from concurrent.futures.process import BrokenProcessPool

        return isinstance(err, BrokenProcessPool)

    def after_failure(self, err, generation):
        if self.is_worker_death(err) and generation == self.generation:  # one new pool per breakage
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new()
            self.generation += 1

    def close(self, cancel=False):
        self._pool.shutdown(wait=not cancel, cancel_futures=cancel)


class DaskBackend:
    generation = 0

    def __init__(self, client, name: str, cluster=None):
        self.client = client
        self.cluster = cluster
        self.name = name
        self.workers = max(1, sum(client.nthreads().values()))

    @classmethod
    def local(cls, workers: int):
        import logging

        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        return cls(Client(cluster), "local", cluster)

    @classmethod
    def connect(cls, address: str):
        from distributed import Client

        try:
            client = Client(address, timeout="10s")
        except (OSError, TimeoutError) as err:
            raise InputError(f"cannot connect to the Dask scheduler {address} ({type(err).__name__}: {err})",
                             key="--scheduler") from None
        if not client.nthreads():
            client.wait_for_workers(1, timeout=60)
        return cls(client, address)

    def submit(self, args, fn=evaluate_batch):
        return self.client.submit(fn, *args, pure=False)

    def warm_up(self, fn=noop, args=()) -> WarmUp:
        """``fn(*args)`` once on every worker of the cluster (``Client.run``)."""
        t0 = time.perf_counter()
        out = self.client.run(with_pid, fn, *args)
        seconds = time.perf_counter() - t0
        return WarmUp(seconds, tuple(r for _, r in out.values()),
                      _round_trip(lambda: self.client.submit(noop, pure=False)))

    def wait_first(self, futures):
        from distributed import wait

        return list(wait(futures, return_when="FIRST_COMPLETED").done)

    def is_worker_death(self, err) -> bool:
        from distributed import KilledWorker

        return isinstance(err, KilledWorker)

    def after_failure(self, err, generation):
        pass

    def close(self, cancel=False):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


@dataclass(frozen=True)
class Serial:
    """Run in this process, one call after another (debugging, reference results)."""

    name = "serial"

    def open(self):
        return SerialBackend()


@dataclass(frozen=True)
class Processes:
    """Worker processes on this machine (a ``concurrent.futures.ProcessPoolExecutor``, spawned)."""

    workers: int | None = None  # default: every core this process may run on

    name = "processes"

    def __post_init__(self):
        _check_workers(self.workers)

    def open(self):
        return ProcessBackend(self.workers or local_cores())


@dataclass(frozen=True)
class LocalCluster:
    """A ``dask.distributed.LocalCluster`` of worker processes on this machine."""

    workers: int | None = None  # default: every core this process may run on

    name = "local"

    def __post_init__(self):
        _check_workers(self.workers)

    def open(self):
        return DaskBackend.local(self.workers or local_cores())


@dataclass(frozen=True)
class Cluster:
    """A running Dask scheduler at ``address`` (``tcp://HOST:PORT``); its workers need flapmech."""

    address: str

    @property
    def name(self) -> str:
        return self.address

    def __post_init__(self):
        if not isinstance(self.address, str) or not self.address.startswith(("tcp://", "tls://")):
            raise InputError(f"{self.address!r} is not a scheduler address; use tcp://HOST:PORT", key="--scheduler")

    def open(self):
        return DaskBackend.connect(self.address)


#: The scheduler's round trip a task may cost, as a fraction of the compute of the points it carries.
SCHEDULER_SHARE = 0.1
#: Tasks left towards the end of a run: about this many per worker, so the workers end together.
TAIL_TASKS_PER_WORKER = 2


def fewest_points_per_task(round_trip_s: float, point_s: float, share: float = SCHEDULER_SHARE) -> int:
    """The fewest points per task for which a task's scheduler round trip ``round_trip_s`` is at most
    ``share`` of the compute of its points (``point_s`` each); 1 where either is unknown."""
    if not (math.isfinite(round_trip_s) and math.isfinite(point_s) and point_s > 0 and round_trip_s > 0):
        return 1
    return max(1, math.ceil(round_trip_s / (share * point_s)))


def batch_size_for(remaining: int, workers: int, fewest: int, most: int, regular: int) -> int:
    """Points of the next task with ``remaining`` points left: ``regular`` while there is plenty,
    then about ``remaining / (TAIL_TASKS_PER_WORKER * workers)`` (the workers end together), never
    below ``fewest`` nor above ``most``."""
    tail = math.ceil(remaining / (TAIL_TASKS_PER_WORKER * workers))
    return max(1, min(most, remaining, max(fewest, min(regular, tail))))


#: A scheduler: where a study's points, an optimizer's or a co-design's starts run.
Scheduler = Serial | Processes | LocalCluster | Cluster


def _check_workers(workers) -> None:
    if workers is not None and not (isinstance(workers, int) and 1 <= workers <= 4096):
        raise InputError(f"{workers} is out of range; allowed [1, 4096]", key="--workers")


def scheduler_from_text(scheduler: str, workers: int | None = None) -> Scheduler:
    """The scheduler the command line names: ``serial``, ``processes``, ``local`` or
    ``tcp://HOST:PORT``, with ``--workers`` for the local ones (one-line InputError otherwise)."""
    if scheduler in ("serial", "processes", "local"):
        _check_workers(workers)
        return {"serial": lambda: Serial(), "processes": lambda: Processes(workers),
                "local": lambda: LocalCluster(workers)}[scheduler]()
    if scheduler.startswith(("tcp://", "tls://")):
        if workers is not None:
            raise InputError("--workers is for local schedulers; a remote cluster has its own workers",
                             key="--workers")
        return Cluster(scheduler)
    raise InputError(f"{scheduler!r} is not allowed; use processes, local, serial or tcp://HOST:PORT",
                     key="--scheduler")


def as_scheduler(scheduler) -> Scheduler:
    """``scheduler`` itself, or the one a command-line word names (see :func:`scheduler_from_text`)."""
    if isinstance(scheduler, (Serial, Processes, LocalCluster, Cluster)):
        return scheduler
    if isinstance(scheduler, str):
        return scheduler_from_text(scheduler)
    raise InputError(f"must be Serial(), Processes(), LocalCluster() or Cluster(address), got "
                     f"{type(scheduler).__name__}", key="scheduler")


def map_on(scheduler: Scheduler, fn, calls: list) -> list:
    """``[fn(*args) for args in calls]`` on a scheduler, results in the order of ``calls``; an
    exception of ``fn`` is raised here. ``fn`` must be importable by name (a module-level
    function) for the process and Dask schedulers."""
    pool = open_backend(as_scheduler(scheduler))
    try:
        futures = [pool.submit(tuple(args), fn=fn) for args in calls]
        return [f.result() for f in futures]
    finally:
        pool.close()


def open_backend(scheduler: Scheduler):
    """The backend a scheduler runs on (``submit``, ``wait_first``, ``is_worker_death``,
    ``after_failure``, ``close``, ``warm_up``); the studies' tests stand one in here."""
    return scheduler.open()
