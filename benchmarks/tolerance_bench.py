"""Wall time of ``flapmech tolerance``: a Monte Carlo of a vehicle over the build's tolerances on
2 local processes, and the same samples on a dask.distributed LocalCluster of 2 workers, which
must give the identical result.

    .venv/bin/python benchmarks/tolerance_bench.py [--samples N] [--vehicle FILE] [--no-dask]

``--vehicle``: the co-designed default vehicle is ``flapmech optimize --drive coupled --out FILE``'s
(the issue's study); default: the embedded default vehicle, the paper's optimum. Each sample is two
operating points of the coupled drive train (the vehicle's start-up at full charge and at the
cell's cutoff). Printed:

- the CPU time a sample costs, the median over ``--cpu-samples`` samples evaluated in this process
  (CPU time hardly grows with the machine's load), with the sample's march from rest handed over
  to Newton at ``SAMPLE_SETTLE_CHANGE`` and, as the baseline in the same run, at the default
  start-up's ``SETTLED_CHANGE`` (the same orbits: the largest difference in crank speed is printed);
- ``1000 x per-sample / 2``: what 1000 samples take on 2 idle cores; the target is <= 120 s;
- the wall time of the N-sample study on 2 processes (its workers' start-up, the nominal build and
  its states, the samples, the worst case), with the load average at its start and end.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

TARGET_S = 120.0
TARGET_SAMPLES = 1000


def per_sample_cpu(vehicle, samples: int, seed: int, settle_change: float):
    """(median CPU s a sample, records) of ``samples`` samples evaluated here with the march handed
    over to Newton at ``settle_change``."""
    import numpy as np

    from flapmech.build.tolerances import default_tolerances
    from flapmech.explore import tolerance

    setup = tolerance._Setup(vehicle, default_tolerances(), (1.0, "cutoff"))
    u = tolerance._draw(np.random.default_rng(seed), "uniform", samples, len(setup.variables))
    saved = tolerance.SAMPLE_SETTLE_CHANGE
    tolerance.SAMPLE_SETTLE_CHANGE = settle_change
    try:
        tolerance.evaluate_samples(vehicle, setup.variables, setup.states, u[:1].tolist())  # kernels loaded
        cpu, recs = [], []
        for row in u:
            c0 = time.process_time()
            recs += tolerance.evaluate_samples(vehicle, setup.variables, setup.states, [row.tolist()])
            cpu.append(time.process_time() - c0)
    finally:
        tolerance.SAMPLE_SETTLE_CHANGE = saved
    return statistics.median(cpu), sum(cpu) / len(cpu), recs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=TARGET_SAMPLES, help=f"samples of the timed study "
                                                                        f"(default {TARGET_SAMPLES})")
    ap.add_argument("--cpu-samples", type=int, default=40, help="samples timed one by one in this process")
    ap.add_argument("--vehicle", type=Path, default=None, help="vehicle file (default: the embedded vehicle)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-dask", action="store_true", help="skip the LocalCluster run")
    args = ap.parse_args(argv)

    from flapmech.explore.schedulers import LocalCluster, Processes
    from flapmech.explore.tolerance import SAMPLE_SETTLE_CHANGE, tolerance_study
    from flapmech.solvers.drivetrain.startup import SETTLED_CHANGE
    from flapmech.vehicle import default_vehicle, load_vehicle

    v = default_vehicle() if args.vehicle is None else load_vehicle(args.vehicle)
    med, mean, recs = per_sample_cpu(v, args.cpu_samples, args.seed + 1, SAMPLE_SETTLE_CHANGE)
    med0, mean0, recs0 = per_sample_cpu(v, args.cpu_samples, args.seed + 1, SETTLED_CHANGE)
    diff = max((abs(a["mean_crank_speed_hz"] - b["mean_crank_speed_hz"]) / b["mean_crank_speed_hz"]
                for ra, rb in zip(recs, recs0) for a, b in zip(ra, rb) if b["converged"]), default=float("nan"))
    same = all(a["converged"] == b["converged"] and a["stable"] == b["stable"]
               for ra, rb in zip(recs, recs0) for a, b in zip(ra, rb))
    idle, idle0 = mean * TARGET_SAMPLES / 2, mean0 * TARGET_SAMPLES / 2
    print(f"{v.name}: CPU a sample over {args.cpu_samples} (median / mean): {1e3 * med:.0f} / {1e3 * mean:.0f} ms "
          f"handed over at {SAMPLE_SETTLE_CHANGE:g}, {1e3 * med0:.0f} / {1e3 * mean0:.0f} ms at {SETTLED_CHANGE:g} "
          f"(ratio {mean / mean0:.2f}); the same verdicts: {same}, crank speeds within {diff:.1e}")
    print(f"  {TARGET_SAMPLES} samples on 2 idle cores: {idle:.0f} s (baseline {idle0:.0f} s; target <= "
          f"{TARGET_S:.0f} s: {'met' if idle <= TARGET_S else 'NOT met'})")
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    r = tolerance_study(v, samples=args.samples, seed=args.seed, scheduler=Processes(2))
    wall = time.perf_counter() - t0
    lo, hi = r.fraction_flying_ci95
    print(f"  {args.samples} samples x {len(r.states)} states on 2 processes in {wall:.1f} s wall (load average "
          f"{load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end)")
    print(f"  fraction flying {100 * r.fraction_flying:.3g} % (95 %: {100 * lo:.3g}-{100 * hi:.3g} %), "
          + ", ".join(f"{s} {100 * f:.3g} %" for s, (f, _, _) in r.fraction_flying_by_state.items())
          + f"; {r.message}; worst case {'flies' if r.worst_case['flies'] else 'does not fly'}"
          + f" (L/W {r.worst_case['lift_to_weight']:.3g}); nominal L/W "
          + ", ".join(f"{s} {d['lift_to_weight']:.3g}" for s, d in r.nominal["states"].items()))
    top = sorted(r.sensitivities.items(), key=lambda kv: -abs(kv[1]))[:3]
    print("  sensitivities (" + r.sensitivity_method + "): " + ", ".join(f"{k} {s:+.3f}" for k, s in top))
    if not args.no_dask:
        n = 30
        a = tolerance_study(v, samples=n, seed=args.seed, scheduler=Processes(2)).to_dict()
        b = tolerance_study(v, samples=n, seed=args.seed, scheduler=LocalCluster(2)).to_dict()
        for d in (a, b):
            del d["run_time_s"], d["scheduler"]
        print(f"  LocalCluster (2) on {n} samples: {'identical to' if a == b else 'DIFFERENT from'} processes")
        if a != b:
            raise SystemExit(1)


if __name__ == "__main__":
    main()
