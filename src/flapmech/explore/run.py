"""Running a study: batches of points on local processes or a Dask cluster, journaled as they finish.

``run_study(study, out)`` computes every point that the journal beside ``out`` does not already
hold, appends each finished batch to it, and assembles the Dataset at the end. Schedulers:

- ``serial``: in this process (debugging, reference results);
- ``processes`` (default): a ``concurrent.futures.ProcessPoolExecutor`` on the local cores;
- ``local``: a ``dask.distributed.LocalCluster`` of worker processes;
- ``tcp://HOST:PORT``: a ``dask.distributed.Client`` on a running scheduler (its workers need
  flapmech installed). ``local`` and ``tcp://`` share one code path: a Client.

A worker that dies takes its batch with it: those points are retried one at a time, alone, and
a point that kills its worker again is recorded as ``error`` with the reason. Any other failure
of the machinery (a lost scheduler, a worker without flapmech) stops the run with
:class:`ExploreError`; what was journaled stays, and the same command resumes.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from flapmech.errors import FlapmechError, InputError
from flapmech.explore.journal import MAGIC, Journal, journal_path
from flapmech.explore.results import assemble, check_out_path, open_results, write_results
from flapmech.explore.evaluate import warm_up_point
from flapmech.explore.schedulers import (Processes, Scheduler, SerialBackend, WarmUp, as_scheduler, batch_size_for,
                                         fewest_points_per_task, open_backend)
from flapmech.results import Result


class ExploreError(FlapmechError, RuntimeError):
    """The execution machinery failed (not a point: points never raise). The journal is intact."""


@dataclass(frozen=True, repr=False)
class StudyRun(Result):
    """What a run did: the assembled Dataset and how many points it computed or found done."""

    dataset: object
    computed: int
    resumed: int
    elapsed_s: float
    scheduler: str
    workers: int
    out: Path | None = None
    journal: Path | None = None
    journal_bad_lines: tuple = ()  # (line number, what is wrong): journal lines not taken, their points recomputed
    warmup_s: float = 0.0  # the workers' start-up (spawn, import, kernels loaded): before the points' clock
    points_wall_s: float = math.nan  # wall time from the first task submitted after the warm-up to the last result
    points_compute_s: float = math.nan  # the computed points' own compute times, summed (s)
    task_round_trip_s: float = math.nan  # an empty task's median round trip: the scheduler's cost of a task
    batch_sizes: tuple = ()  # (fewest, most) points per task

    @property
    def points_per_s(self) -> float:
        """Points computed per second of the whole run (start-up, warm-up and files included)."""
        return self.computed / self.elapsed_s if self.elapsed_s > 0 else float("nan")

    @property
    def steady_points_per_s(self) -> float:
        """Points computed per second of :attr:`points_wall_s`: warm workers, what a long study sees."""
        return self.computed / self.points_wall_s if self.points_wall_s > 0 else float("nan")

    @property
    def scheduler_overhead_per_point_s(self) -> float:
        """(points_wall_s - points_compute_s / workers) / computed (s): the wall time a point costs
        beyond its own compute on evenly busy workers (queues, pickling, the journal, idle tails)."""
        if not self.computed or not self.workers:
            return float("nan")
        return (self.points_wall_s - self.points_compute_s / self.workers) / self.computed

    @property
    def scheduler_share(self) -> float:
        """The scheduler's time as a fraction of the compute: workers x points_wall_s / points_compute_s - 1."""
        if not self.points_compute_s > 0:
            return float("nan")
        return self.workers * self.points_wall_s / self.points_compute_s - 1.0

    def counts(self) -> dict:
        """Points per status: ok, not_converged, invalid_design, error, missing."""
        return {s: int(self.dataset.attrs.get(f"n_{s}", 0))
                for s in ("ok", "not_converged", "invalid_design", "error", "missing")}

    @property
    def converged(self) -> bool:
        """Every point was computed and solved (status ok); see :meth:`counts` for the others."""
        c = self.counts()
        return c["ok"] == int(self.dataset.attrs.get("n_points", sum(c.values())))

    @property
    def message(self) -> str:
        return ", ".join(f"{n} {s}" for s, n in self.counts().items() if n) or "no points"

    def _repr_title(self) -> str:
        return f"StudyRun {self.dataset.attrs.get('title', '')}".rstrip()

    def _repr_figures(self) -> dict:
        return dict(points=int(self.dataset.attrs.get("n_points", 0)), computed=self.computed, resumed=self.resumed,
                    elapsed_s=self.elapsed_s, scheduler=self.scheduler, workers=self.workers)

    def _record(self) -> dict:
        """The run's counts and the dataset's attributes (spec, hash, sampling); the per-point
        values are in :meth:`to_xarray`."""
        attrs = {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in self.dataset.attrs.items()}
        return dict(converged=self.converged, message=self.message, counts=self.counts(),
                    computed=self.computed, resumed=self.resumed, elapsed_s=self.elapsed_s,
                    scheduler=self.scheduler, workers=self.workers, warmup_s=self.warmup_s,
                    points_wall_s=self.points_wall_s, points_compute_s=self.points_compute_s,
                    task_round_trip_s=self.task_round_trip_s, batch_sizes=list(self.batch_sizes),
                    scheduler_overhead_per_point_s=self.scheduler_overhead_per_point_s,
                    out=None if self.out is None else str(self.out), attrs=attrs)

    def to_xarray(self):
        """The study's Dataset (one dimension per grid parameter, or ``point``)."""
        return self.dataset

    def plot(self, ax=None, *, x: str | None = None, y: str | None = None, **kwargs):
        """Maps of the outputs over parameters ``x`` and ``y`` (default the study's first two) and the
        lift-power front (:func:`flapmech.explore.analysis.plot_study`; ``kwargs``: variables, at,
        weight_kg, power_W, wings). ``ax``: one Axes (the first map), one per panel, or None for a
        new Figure (no pyplot). Returns the Figure."""
        from flapmech.explore.analysis import parameter_keys, plot_study

        keys = parameter_keys(self.dataset)
        x = keys[0] if x is None and keys else x
        y = next((k for k in keys if k != x), None) if y is None else y
        return plot_study(self.dataset, x, y, ax=ax, **kwargs)


# --------------------------------------------------------------------------- the run


def _changed(out: Path, new_hash: str):
    def msg(old: dict) -> str:
        j = journal_path(out)
        return (f"{out}: was made by a different study spec (spec hash {str(old.get('spec_hash'))[:12]}, "
                f"this spec {new_hash[:12]}); use another --out, or delete {out.name} and {j.name} to start over")
    return msg


def _error_record(i: int, err) -> dict:
    from flapmech.explore.evaluate import _blank

    return dict(_blank("peak"), id=int(i), status="error", compute_time_s=float("nan"), pid=0,
                reason=f"the worker died on this point ({type(err).__name__}: {' '.join(str(err).split())})")


def run_study(study, out=None, *, scheduler: Scheduler = Processes(), batch_size: int | None = None,
              progress=None) -> StudyRun:
    """Compute every point of ``study``, journaled beside ``out``, and write the Dataset to ``out``.

    Parameters
    ----------
    study : Study
    out : path, optional
        ``RESULTS.nc`` or ``RESULTS.zarr``. Its journal ``RESULTS.nc.journal`` holds every finished
        point; a run on an existing journal of the same spec resumes it, one of another spec is
        refused (:class:`InputError`). ``None``: compute in memory, no files.
    scheduler : Scheduler
        ``Processes(workers=None)`` (default: every local core), ``LocalCluster(workers)``,
        ``Serial()`` or ``Cluster("tcp://HOST:PORT")`` (:mod:`flapmech.explore.schedulers`).
    batch_size : int, optional
        Most points per task (default: the spec's ``batch_size``; where the spec leaves it out,
        at least the fewest below, so that a scheduler with a long round trip gets large enough
        tasks). Tasks shrink towards the end of
        the run so that the workers finish together, but not below the batch in which the
        scheduler's round trip stays under ``schedulers.SCHEDULER_SHARE`` of the points' compute
        (:func:`fewest_points_per_task`, from the warm-up: a Dask cluster's few milliseconds a task
        against a few milliseconds a point). The batches do not change the results.
    progress : callable(done, total), optional
        Called after every finished batch.
    """
    t_start = time.perf_counter()
    n = study.n_points
    out = Path(out) if out is not None else None
    journal = None
    scheduler = as_scheduler(scheduler)
    if out is not None:
        check_out_path(out)
        jp = journal_path(out)
        if out.exists() and not jp.exists():
            # a finished run whose journal was removed: the results file is the record
            ds = open_results(out)
            if ds.attrs.get("spec_hash") != study.spec_hash:
                raise InputError(_changed(out, study.spec_hash)(ds.attrs))
            if int(ds.attrs.get("n_missing", 0)) == 0:
                return StudyRun(ds, 0, n, time.perf_counter() - t_start, scheduler.name, 0, out, None)
        from flapmech import __version__

        header = dict(kind=MAGIC, spec_hash=study.spec_hash, n_points=n, flapmech_version=__version__,
                      created=time.strftime("%Y-%m-%dT%H:%M:%S%z"), spec_source=str(study.source), spec=study.text)
        journal = Journal.open(jp, header, changed_message=_changed(out, study.spec_hash),
                               check=_record_check(study.compute.kind, n))
        records = journal.records
    else:
        records = {}
    resumed = len(records)
    try:
        pending = np.array([i for i in range(n) if i not in records], dtype=np.int64)
        if pending.size == 0 and out is not None and out.exists():
            ds = open_results(out)
            if ds.attrs.get("spec_hash") == study.spec_hash and int(ds.attrs.get("n_missing", 1)) == 0:
                return StudyRun(ds, 0, resumed, time.perf_counter() - t_start, scheduler.name, 0, out, journal.path,
                                journal.bad_lines)
        stats = _Timing(0)
        if pending.size:
            stats = _compute(study, pending, records, journal, scheduler, batch_size, progress)
        ds = assemble(study, records)
        if out is not None:
            write_results(ds, out)
    finally:
        if journal is not None:
            journal.close()
    return StudyRun(ds, int(pending.size), resumed, time.perf_counter() - t_start, scheduler.name, stats.workers, out,
                    journal.path if journal is not None else None, journal.bad_lines if journal is not None else (),
                    *stats[1:])


def _record_check(kind: str, n_points: int):
    """What is wrong with a journal's point record, or None: its id in [0, n_points), a known
    status, and every output of ``kind`` present with its type (JSON null for a NaN float)."""
    from flapmech.explore.evaluate import OUTPUTS, PEAK_OUTPUTS, STATUSES, output_names

    meta = {**OUTPUTS, **PEAK_OUTPUTS}
    types = {"f": (int, float), "i": (int,), "b": (bool,)}

    def check(rec: dict) -> str | None:
        if not 0 <= rec["id"] < n_points:
            return f"point {rec['id']} is not one of the study's {n_points}"
        if rec.get("status") not in STATUSES:
            return f"status {rec.get('status')!r} is not one of {', '.join(STATUSES)}"
        for name in output_names(kind):
            v = rec.get(name, ...)
            k = meta[name][0]
            if v is ... or (v is None and k != "f"):
                return f"point {rec['id']} has no {name}"
            if v is not None and (not isinstance(v, types[k]) or (k != "b" and isinstance(v, bool))):
                return f"point {rec['id']}'s {name} is {v!r}, not a {dict(f='number', i='integer', b='boolean')[k]}"
        return None

    return check


class _Timing(NamedTuple):
    """What :func:`_compute` measured (the :class:`StudyRun` fields of the same names)."""

    workers: int
    warmup_s: float = 0.0
    points_wall_s: float = math.nan
    points_compute_s: float = math.nan
    task_round_trip_s: float = math.nan
    batch_sizes: tuple = ()


def _compute(study, pending, records, journal, scheduler: Scheduler, batch_size, progress) -> _Timing:
    """Compute the ``pending`` point ids into ``records`` (and the journal). Returns what it measured."""
    X = study.points()
    base, keys, compute = study.base, list(study.keys), study.compute.normalized()
    backend = open_backend(scheduler)
    nw = backend.workers
    most = batch_size or study.batch_size
    suspects: deque = deque()
    inflight: dict = {}
    # serial: journal every batch as it is done; parallel: two batches queued per worker
    max_inflight = 1 if isinstance(backend, SerialBackend) else 2 * nw + 2
    total = study.n_points
    cursor = 0

    def args(ids):
        return (base, keys, compute, np.asarray(ids, dtype=np.int64), X[ids])

    def record(recs):
        nonlocal compute_s
        compute_s += sum(r["compute_time_s"] for r in recs if math.isfinite(r["compute_time_s"]))
        if journal is not None:
            journal.append(recs)
        else:
            for r in recs:
                records.setdefault(int(r["id"]), r)
        if progress is not None:
            progress(len(records), total)

    compute_s = 0.0
    cancel = True
    try:
        warm = _warm_up(backend, (base, keys, compute, X[pending[0]]))
        point_s = float(np.median(warm.results)) if warm.results else math.nan
        need = fewest_points_per_task(warm.round_trip_s, point_s)
        if batch_size is None and "batch_size" in study.defaults_taken:
            most = max(most, need)  # left to the run: large enough for the scheduler's share
        # enough tasks to keep every worker busy to the end, at most `most` points each
        regular = max(1, min(most, math.ceil(pending.size / (4 * nw))))
        fewest = min(regular, need)
        t0 = time.perf_counter()
        while cursor < pending.size or suspects or inflight:
            if suspects:
                if not inflight:  # a point under suspicion of killing its worker runs alone
                    ids = suspects.popleft()
                    inflight[backend.submit(args(ids))] = (ids, True, backend.generation)
            else:
                while cursor < pending.size and len(inflight) < max_inflight:
                    k = batch_size_for(int(pending.size - cursor), nw, fewest, most, regular)
                    ids = pending[cursor:cursor + k]
                    cursor += k
                    inflight[backend.submit(args(ids))] = (ids, False, backend.generation)
            for fut in backend.wait_first(list(inflight)):
                ids, alone, generation = inflight.pop(fut)
                try:
                    recs = fut.result()
                except Exception as err:  # noqa: BLE001
                    if not backend.is_worker_death(err):
                        raise _machinery_failed(backend, err) from err
                    backend.after_failure(err, generation)
                    if alone:
                        record([_error_record(int(ids[0]), err)])
                    else:
                        suspects.extend(ids[k:k + 1] for k in range(len(ids)))
                    continue
                record(recs)
        wall = time.perf_counter() - t0
        cancel = False
    finally:
        backend.close(cancel=cancel)
    return _Timing(nw, warm.seconds, wall, compute_s, warm.round_trip_s, (fewest, most))


def _machinery_failed(backend, err) -> ExploreError:
    return ExploreError(f"the {backend.name} scheduler failed ({type(err).__name__}: {' '.join(str(err).split())}); "
                        "finished points are saved, rerun to resume")


def _warm_up(backend, point_args):
    """The backend's workers started and their kernels loaded on one of the run's points
    (:func:`~flapmech.explore.evaluate.warm_up_point`), before the points' clock starts. A worker
    that dies there is replaced and the run goes on without the estimate: its points are isolated
    in the run as any others."""
    t0 = time.perf_counter()
    try:
        return backend.warm_up(warm_up_point, point_args)
    except Exception as err:  # noqa: BLE001
        if not backend.is_worker_death(err):
            raise _machinery_failed(backend, err) from err
        backend.after_failure(err, backend.generation)
        return WarmUp(time.perf_counter() - t0, (), math.nan)
