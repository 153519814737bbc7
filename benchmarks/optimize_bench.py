"""Design-optimizer benchmark: one operating point of the default mission, end to end.

``python benchmarks/optimize_bench.py [--repeats N] [--method simultaneous|iterative] [OPERATING_POINT ...]``

Each run is what ``flapmech optimize`` does: the multi-start search at the mission's
``search.n_strips``, the re-solve at the design's own strips, the peak search and the 60-cycle
transient re-check. Prints the median wall and CPU time of ``--repeats`` runs (default 3) per
operating point against the 60 s target, with the steady states solved and the result (which
must not change between repeats: the optimizer is deterministic). The first call's numba
loading is done before timing. Machines are shared and noisy: wall time counts other jobs too,
CPU time (this process and the worker processes of the starts) does not.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

TARGET_S = 60.0


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the starts' worker processes)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("points", nargs="*", default=["peak-power", "peak-efficiency"], metavar="OPERATING_POINT")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--method", default="simultaneous", choices=("simultaneous", "iterative"))
    args = ap.parse_args(argv)

    import flapmech
    import flapmech.optimize as opt

    flapmech.steady_state(flapmech.default_design())  # numba: load (or compile) the kernels first
    mission = opt.default_mission()
    print(f"design optimizer, default mission, method {args.method}, {args.repeats} runs per point")
    print(f"{'operating point':16s} {'wall median':>12s} {'cpu median':>11s} {'solves':>7s}  result")
    worst = 0.0
    for op in args.points:
        walls, cpus, results = [], [], []
        for _ in range(args.repeats):
            t, c = time.perf_counter(), _cpu()
            res = opt.optimize(mission, op, method=opt.method_named(args.method))
            walls.append(time.perf_counter() - t)
            cpus.append(_cpu() - c)
            s = res.summary
            results.append((round(s.total_lift_N, 9), round(s.span_m, 9), s.feasible))
        s = res.summary
        same = "deterministic" if len(set(results)) == 1 else "RESULTS DIFFER BETWEEN RUNS"
        wall, cpu = statistics.median(walls), statistics.median(cpus)
        worst = max(worst, wall)
        print(f"{op:16s} {wall:10.1f} s {cpu:9.1f} s {res.solves:7d}  "
              f"{'feasible' if s.feasible else 'infeasible'} ({s.binding_constraint}), lift {s.total_lift_gf:.2f} gf "
              f"/ weight {s.vehicle_weight_gf:.2f} gf; {same}")
    verdict = "meets" if worst <= TARGET_S else "MISSES"
    print(f"target: <= {TARGET_S:.0f} s per operating point; slowest median {worst:.1f} s ({verdict} it)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
