"""Wall time of ``flapmech tolerance``: a Monte Carlo of the default vehicle over the build's
tolerances on 2 local processes, and the same samples on a dask.distributed LocalCluster of 2
workers, which must give the identical result.

    .venv/bin/python benchmarks/tolerance_bench.py [--samples N] [--vehicle FILE] [--no-dask]

Each sample is two operating points of the coupled drive train (the vehicle's start-up at full
charge and at the cell's cutoff). Printed: the wall time of an N-sample study on 2 processes (the
nominal build and its states, the samples, the worst case and the workers' start-up), and the
CPU time a sample costs, from two serial studies (30 and 60 samples: the difference is 30
samples' work, the rest the fixed cost). CPU time does not grow with the machine's load, so
``fixed + 1000 x per-sample / 2`` is what 1000 samples take on 2 idle cores; the target is
<= 120 s. The load average at the start is printed beside the wall time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

TARGET_S = 120.0
TARGET_SAMPLES = 1000


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=200, help="samples of the timed study (default 200)")
    ap.add_argument("--vehicle", type=Path, default=None, help="vehicle file (default: the embedded vehicle)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-dask", action="store_true", help="skip the LocalCluster run")
    args = ap.parse_args(argv)

    from flapmech.explore.schedulers import LocalCluster, Processes
    from flapmech.explore.tolerance import tolerance_study
    from flapmech.vehicle import default_vehicle, load_vehicle

    v = default_vehicle() if args.vehicle is None else load_vehicle(args.vehicle)
    cpu = {}
    for n in (30, 60):
        c0 = time.process_time()
        tolerance_study(v, samples=n, seed=args.seed, scheduler="serial")
        cpu[n] = time.process_time() - c0
    per = (cpu[60] - cpu[30]) / 30
    fixed = cpu[30] - 30 * per
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    r = tolerance_study(v, samples=args.samples, seed=args.seed, scheduler=Processes(2))
    wall = time.perf_counter() - t0
    idle = fixed + per * TARGET_SAMPLES / 2
    lo, hi = r.fraction_flying_ci95
    print(f"{v.name}: {args.samples} samples x {len(r.states)} states on 2 processes in {wall:.1f} s wall "
          f"(load average {load:.1f} at the start)")
    print(f"  fraction flying {100 * r.fraction_flying:.3g} % (95 %: {100 * lo:.3g}-{100 * hi:.3g} %), "
          + ", ".join(f"{s} {100 * f:.3g} %" for s, (f, _, _) in r.fraction_flying_by_state.items())
          + f"; worst case {'flies' if r.worst_case['flies'] else 'does not fly'}")
    print(f"  CPU: {1e3 * per:.0f} ms a sample, {fixed:.1f} s fixed; {TARGET_SAMPLES} samples on 2 idle cores "
          f"{idle:.0f} s (target <= {TARGET_S:.0f} s: {'met' if idle <= TARGET_S else 'NOT met'})")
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
