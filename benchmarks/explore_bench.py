"""Throughput of ``flapmech explore``: design points per second, serial against 2 local processes
against a dask.distributed LocalCluster of 2 workers.

    .venv/bin/python benchmarks/explore_bench.py [--points N] [--strips S] [--batch B] [--repeat R] [--parts P]

Each point is one periodic steady state of the default design (``--strips`` blade elements) at
9.2 Hz, on a grid of wing span and flapping stiffness within about +-7 % of the default's (160 mm,
0.03776 N m/rad): every point a converged steady state near the default. Each run first warms its
workers up (spawned, flapmech imported, the kernels loaded on one of the study's points:
``StudyRun.warmup_s``, printed and left out of the rate); then, from the first task to the last
result (``StudyRun.points_wall_s``):

- ``pts/s``: points per second with warm workers, what a long study sees;
- ``compute ms``: a point's own compute time (inside the worker), the median point's;
- ``overhead ms``: the scheduler's wall time a point costs beyond its compute on evenly busy workers,
  (wall - compute / workers) / points: pickling, queues, the idle tail;
- ``share``: the scheduler's time as a fraction of the compute, workers x wall / compute - 1;
- ``round trip ms``: an empty task's (the warm-up's probe), from which the fewest points per task
  are chosen so that it stays under 10 % of a task's compute (``fewest/most`` points per task).

The serial run's CPU time a point (this process's, which grows less with the machine's load than
the wall time does; xarray imported beforehand, a one-off that no worker pays) with the processes'
overhead gives what 2 processes do on 2 idle cores, 2 / (CPU + 2 x overhead), printed beside the
measured rate. Medians over ``--repeat`` runs;
ratios against the serial run of the same points in this process.

A point's CPU time is then taken apart on ``--parts`` of the study's points in this process, each
part the least of 5 timings of each point (the load only ever adds to a timing): the point's
design (beside its whole table validated, the reference way, timed alike), its oscillator, the
steady state's kernel (the compiled integrator's calls) and the rest of the steady state (Newton,
the shooting map's set-up, the result), and the record (the whole point less the design, the
oscillator and the steady state, each total the least of its timings); with the right-hand sides
a point takes. Beside it, what a study sees: each point timed once, in sequence (the first pass),
and the mean of the 5 timings. A point's first solve costs what its repeats do (within about 1 %
in CPU time); the least of 5 is below both by the spread of single timings on a loaded machine, so
it is the parts' floor, not a study's cost.

Targets: >= 500 points per second on 2 processes; on the LocalCluster the scheduler's share < 10 %
of the compute; and the results identical across schedulers. On a shared machine the wall rates
move with the load (printed), the compute and overhead per point say where the time goes.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

SPEC = """
name = "bench"
base = "default"
{batch}
[fixed]
aero.n_strips = {strips}
[parameters]
wing.span_m = {{min = "149 mm", max = "171 mm", n = {n1}}}
springs.K_f1_Nm_per_rad = {{min = 0.0351, max = 0.0404, n = {n2}}}
[compute]
frequency_hz = 9.2
"""
TARGET_POINTS_PER_S = 500.0
TARGET_SHARE = 0.10


def whole_table_design(base, changes):
    """The reference way to a point's design: the base's whole table, changed and validated."""
    from flapmech.design import design_from_dict

    d = base.to_dict()
    for key, v in changes.items():
        sec, name = key.split(".")
        d[sec][name] = v
    return design_from_dict(d)


def point_parts(study, n_points, repeat):
    """A point's CPU time (ms) and its parts, each the least of ``repeat`` timings of the point (the
    machine's load only ever adds), averaged over the study's first ``n_points`` points: the
    design (and the whole-table validation it replaces), the oscillator, the steady state's
    kernel (the compiled integrator) and the rest of it; the record, the point less the three
    before it (each total the least of its timings); and the right-hand sides."""
    import numpy as np

    from flapmech.dynamics.model import Oscillator
    from flapmech.explore.evaluate import evaluate_point
    from flapmech.explore.spec import apply_changes
    from flapmech.solvers import steady_state

    simulate = sys.modules["flapmech.solvers.simulate"]
    integrate = simulate.integrate
    kernel = [0.0]

    def timed_integrate(*args):
        c = time.process_time()
        try:
            return integrate(*args)
        finally:
            kernel[0] += time.process_time() - c

    X = study.points()[:n_points]
    keys, compute = list(study.keys), study.compute.normalized()
    f = compute["frequency_hz"]
    best = np.full((len(X), 7), np.inf)
    first = np.zeros((len(X), 7))  # the first pass: each point timed once, after the one before it
    total = np.zeros((len(X), 7))
    rhs = []
    clock = time.process_time
    simulate.integrate = timed_integrate
    try:
        for r in range(repeat):
            for i, row in enumerate(X):
                changes = dict(zip(keys, (float(v) for v in row)))
                took = {}
                # the two ways to the (same) design take turns at going first, which meets colder caches
                for way in (whole_table_design, apply_changes)[::1 if r % 2 else -1]:
                    t0 = clock()
                    design = way(study.base, changes)
                    took[way] = clock() - t0
                t2 = clock()
                osc = Oscillator.from_design(design)
                t3 = clock()
                kernel[0] = 0.0
                ss = steady_state(design, f, oscillator=osc)
                t4 = clock()
                k = kernel[0]
                evaluate_point(study.base, keys, row, compute)
                t5 = clock()
                parts = [took[whole_table_design], took[apply_changes], t3 - t2, k, t4 - t3 - k,
                         took[apply_changes] + t4 - t2, t5 - t4]
                best[i] = np.minimum(best[i], parts)
                total[i] += parts
                if r == 0:
                    first[i] = parts
                    rhs.append(ss.rhs_evaluations)
    finally:
        simulate.integrate = integrate
    ms = 1e3 * best.mean(axis=0)
    whole, design, osc, kern, rest, solved, point = ms
    # what a study sees: every point once (its design, oscillator and steady state in the first pass)
    once = 1e3 * first[:, 5].mean() + point - solved
    mean = 1e3 * total[:, 5].mean() / repeat + point - solved
    return dict(whole_table=whole, design=design, oscillator=osc, kernel=kern, steady_rest=rest, point=point,
                record=point - solved, once=once, mean=mean, rhs=float(np.median(rhs)))


def timed_run(study, scheduler, workers=None):
    import numpy as np

    from flapmech.explore import run_study
    from flapmech.explore.schedulers import scheduler_from_text

    c0 = time.process_time()
    run = run_study(study, None, scheduler=scheduler_from_text(scheduler, workers))
    cpu = (time.process_time() - c0) / study.n_points  # this process's CPU: the serial run's points
    assert run.computed == study.n_points
    t = run.dataset["compute_time_s"].values.ravel()
    return dict(cpu=cpu, rate=run.steady_points_per_s, wall_rate=run.points_per_s, warmup=run.warmup_s,
                compute=float(np.median(t)), overhead=run.scheduler_overhead_per_point_s, share=run.scheduler_share,
                round_trip=run.task_round_trip_s, batches=run.batch_sizes,
                bad=int((run.dataset["status"].values != "ok").sum()), dataset=run.dataset)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=1024, help="points in the study (a square grid near it)")
    ap.add_argument("--strips", type=int, default=20, help="blade elements of the design (default 20)")
    ap.add_argument("--batch", type=int, default=0,
                    help="most points per task (default: the spec's default, 16, raised where a task's round trip "
                         "needs more)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each scheduler; medians are reported")
    ap.add_argument("--parts", type=int, default=128,
                    help="points whose CPU time is taken apart in this process (0: none; least of 5 timings each)")
    args = ap.parse_args(argv)

    import numpy as np

    import flapmech
    from flapmech.explore import load_study

    n1 = max(2, int(round(math.sqrt(args.points))))
    n2 = max(2, int(round(args.points / n1)))
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "bench.toml"
        spec.write_text(SPEC.format(batch=f"batch_size = {args.batch}" if args.batch else "", strips=args.strips,
                                    n1=n1, n2=n2))
        study = load_study(spec)
    flapmech.steady_state(study.base, 9.2)  # numba warm in this process
    # the results' assembly imports xarray once a process (about 0.5 s of CPU): left in, it would add some
    # 0.5 ms to the serial run's CPU a point, which no worker of the processes' runs pays
    import xarray  # noqa: F401
    load = os.getloadavg()[0]
    tasks = f"at most {args.batch} points a task" if args.batch else "tasks sized by the run"
    print(f"{study.n_points} steady states ({args.strips} strips, 9.2 Hz), {tasks}; "
          f"medians of {args.repeat}; load average {load:.1f}")
    results = {}
    for label, sched, workers in (("serial", "serial", None), ("processes (2)", "processes", 2),
                                  ("LocalCluster (2)", "local", 2)):
        runs = [timed_run(study, sched, workers) for _ in range(args.repeat)]
        med = {k: statistics.median(r[k] for r in runs) for k in ("cpu", "rate", "wall_rate", "warmup", "compute",
                                                                  "overhead", "share", "round_trip")}
        results[label] = dict(med, batches=runs[-1]["batches"], bad=max(r["bad"] for r in runs),
                              datasets=[r["dataset"] for r in runs])
    ref = results["serial"]
    print(f"{'scheduler':<17} {'pts/s':>7} {'x serial':>8} {'warm-up s':>9} {'compute ms':>10} {'overhead ms':>11}"
          f" {'share':>7} {'round trip ms':>13} {'fewest/most':>11} {'wall pts/s':>10}")
    for label, r in results.items():
        print(f"{label:<17} {r['rate']:7.1f} {r['rate'] / ref['rate']:8.2f} {r['warmup']:9.2f} "
              f"{1e3 * r['compute']:10.2f} {1e3 * r['overhead']:11.3f} {100 * r['share']:6.1f}% "
              f"{1e3 * r['round_trip']:13.2f} {'%d/%d' % r['batches']:>11} {r['wall_rate']:10.1f}")
    for label, r in results.items():
        for ds in r["datasets"]:
            for name in ("mean_lift_N", "mean_input_power_W", "flap_amplitude_deg", "status"):
                np.testing.assert_array_equal(ds[name].values, ref["datasets"][0][name].values)
    proc, dask = results["processes (2)"], results["LocalCluster (2)"]
    if args.parts:
        pt = point_parts(study, min(args.parts, study.n_points), 5)
        print(f"a point's CPU (least of 5 timings of each of {min(args.parts, study.n_points)} points): "
              f"{pt['point']:.2f} ms; design {pt['design']:.3f} (its whole table validated: {pt['whole_table']:.3f}, "
              f"{pt['whole_table'] / pt['design']:.1f}x), oscillator {pt['oscillator']:.3f}, steady state's kernel "
              f"{pt['kernel']:.2f} ({pt['rhs']:.0f} right-hand sides, median), the rest of the steady state "
              f"{pt['steady_rest']:.2f}, record {pt['record']:.3f}; 500 points/s on 2 processes needs "
              f"<= {1e3 * 2 / TARGET_POINTS_PER_S - 2e3 * proc['overhead']:.2f} ms a point")
        print(f"each point timed once, in sequence (what a study sees): {pt['once']:.2f} ms a point; the mean of its "
              f"5 timings {pt['mean']:.2f} ms: the least of 5 is {pt['once'] - pt['point']:.2f} ms below the once "
              f"figure, {pt['mean'] - pt['point']:.2f} ms below the mean")
    idle = 2 / (ref["cpu"] + 2 * proc["overhead"])
    print(f"serial: {1e3 * ref['cpu']:.2f} ms of CPU a point (it grows less with the load than the wall time); "
          f"2 processes on idle cores: 2 / ({1e3 * ref['cpu']:.2f} + 2 x {1e3 * proc['overhead']:.3f} ms) = "
          f"{idle:.0f} points/s")
    print(f"2 processes: {proc['rate']:.0f} points/s (target >= {TARGET_POINTS_PER_S:.0f}: "
          f"{'met' if proc['rate'] >= TARGET_POINTS_PER_S else 'NOT met'}), {1e3 * proc['overhead']:.3f} ms "
          f"scheduler overhead a point; LocalCluster (2): the scheduler's share {100 * dask['share']:.1f} % of "
          f"the compute (target < {100 * TARGET_SHARE:.0f} %: {'met' if dask['share'] < TARGET_SHARE else 'NOT met'})"
          f"; results identical across schedulers")


if __name__ == "__main__":
    main()
