"""Throughput of ``flapmech explore``: design points per second, serial against 2 local processes
against a dask.distributed LocalCluster of 2 workers.

    .venv/bin/python benchmarks/explore_bench.py [--points N] [--strips S] [--batch B] [--repeat R]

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

The serial run's CPU time a point (this process's, which hardly grows with the machine's load)
with the processes' overhead gives what 2 processes do on 2 idle cores, 2 / (CPU + 2 x overhead),
printed beside the measured rate. Medians over ``--repeat`` runs; ratios against the serial run
of the same points in this process.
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
    idle = 2 / (ref["cpu"] + 2 * proc["overhead"])
    print(f"serial: {1e3 * ref['cpu']:.2f} ms of CPU a point (CPU time hardly grows with the load); 2 processes "
          f"on idle cores: 2 / ({1e3 * ref['cpu']:.2f} + 2 x {1e3 * proc['overhead']:.3f} ms) = {idle:.0f} points/s")
    print(f"2 processes: {proc['rate']:.0f} points/s (target >= {TARGET_POINTS_PER_S:.0f}: "
          f"{'met' if proc['rate'] >= TARGET_POINTS_PER_S else 'NOT met'}), {1e3 * proc['overhead']:.3f} ms "
          f"scheduler overhead a point; LocalCluster (2): the scheduler's share {100 * dask['share']:.1f} % of "
          f"the compute (target < {100 * TARGET_SHARE:.0f} %: {'met' if dask['share'] < TARGET_SHARE else 'NOT met'})"
          f"; results identical across schedulers")


if __name__ == "__main__":
    main()
