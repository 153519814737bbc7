"""Report benchmark: ``flapmech reproduce`` end to end (the whole paper, both optimizations).

``python benchmarks/report_bench.py [--repeats N]``

Prints the median wall and CPU time of ``--repeats`` builds (default 1) into a temporary
directory against the 30 s target, with the load average. The numba kernels are loaded first, so
the figure is the report itself. Machines are shared and noisy: wall time counts other jobs too,
CPU time (this process and its worker processes: the co-design's starts, the two optimizations,
the build page) does not; CPU time over the cores is the least wall time the work can take on this
machine. The CPU of this process alone (the sections and their figures) is printed beside it.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

TARGET_S = 30.0


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args(argv)

    import flapmech
    from flapmech.report.reproduce import reproduce

    flapmech.steady_state(flapmech.default_design())  # numba: load (or compile) the kernels first
    load0 = os.getloadavg()[0]
    walls, cpus, mains = [], [], []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as out:
            t, c, m = time.perf_counter(), _cpu(), time.process_time()
            with contextlib.redirect_stdout(io.StringIO()):
                reproduce(Path(out))
            walls.append(time.perf_counter() - t)
            cpus.append(_cpu() - c)
            mains.append(time.process_time() - m)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    print(f"flapmech reproduce: wall median {wall:.1f} s, cpu median {cpu:.1f} s over {args.repeats} run(s); "
          f"target <= {TARGET_S:.0f} s: {'met' if wall <= TARGET_S else 'NOT met'} "
          f"(ratio {wall / TARGET_S:.2f} of the target); cpu / {os.cpu_count()} cores {cpu / os.cpu_count():.1f} s "
          f"({'met' if cpu / os.cpu_count() <= TARGET_S else 'NOT met'}), of which this process "
          f"{statistics.median(mains):.1f} s; load average {load0:.1f} -> "
          f"{os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
