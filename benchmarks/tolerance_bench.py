"""Wall time of ``flapmech tolerance``: a Monte Carlo of the default vehicle over the build's
tolerances on 2 local processes, and the same samples on a dask.distributed LocalCluster of 2
workers, which must give the identical result.

    .venv/bin/python benchmarks/tolerance_bench.py [--samples N] [--vehicle FILE] [--no-dask]

Each sample is two operating points of the coupled drive train (the vehicle's start-up at full
charge and at the cell's cutoff). The time printed is the whole study: the nominal build and its
states, the samples, the fixed-corner worst case and the workers' start-up. Target: 1000 samples
in <= 120 s on 2 idle cores; a run of fewer samples is scaled to 1000 by its per-sample time
(after the fixed costs of an empty study, timed too) and says so. Machines are shared: the load
average at the start is printed beside the time.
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
    tolerance_study(v, samples=1, scheduler="serial")  # numba warm, the nominal build cached on disk
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    empty = tolerance_study(v, samples=1, seed=args.seed, scheduler=Processes(2))
    fixed = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = tolerance_study(v, samples=args.samples, seed=args.seed, scheduler=Processes(2))
    wall = time.perf_counter() - t0
    per = max(wall - fixed, 0.0) / max(args.samples - 1, 1)
    scaled = fixed + per * (TARGET_SAMPLES - 1)
    lo, hi = r.fraction_flying_ci95
    print(f"{v.name}: {args.samples} samples x {len(r.states)} states on 2 processes in {wall:.1f} s "
          f"(fixed {fixed:.1f} s, {1e3 * per:.0f} ms a sample; load average {load:.1f} at the start)")
    print(f"  fraction flying {100 * r.fraction_flying:.3g} % (95 %: {100 * lo:.3g}-{100 * hi:.3g} %), "
          + ", ".join(f"{s} {100 * f:.3g} %" for s, (f, _, _) in r.fraction_flying_by_state.items())
          + f"; worst case {'flies' if r.worst_case['flies'] else 'does not fly'}")
    label = "measured" if args.samples == TARGET_SAMPLES else f"scaled from {args.samples}"
    print(f"  {TARGET_SAMPLES} samples: {scaled:.0f} s ({label}; target <= {TARGET_S:.0f} s on 2 idle cores: "
          f"{'met' if scaled <= TARGET_S else 'NOT met'})")
    del empty
    if not args.no_dask:
        n = min(args.samples, 40)
        a = tolerance_study(v, samples=n, seed=args.seed, scheduler=Processes(2)).to_dict()
        b = tolerance_study(v, samples=n, seed=args.seed, scheduler=LocalCluster(2)).to_dict()
        for d in (a, b):
            del d["run_time_s"], d["scheduler"]
        print(f"  LocalCluster (2) on {n} samples: {'identical to' if a == b else 'DIFFERENT from'} processes")
        if a != b:
            raise SystemExit(1)


if __name__ == "__main__":
    main()
