"""Battery benchmark: the default mission co-designed on its cell, then ``flapmech envelope`` and
``flapmech flight`` of the vehicle it writes.

``python benchmarks/battery_bench.py [--repeats N] [--vehicle FILE]``

1. The battery-aware co-design (``flapmech optimize --drive coupled`` on the default mission: every
   candidate on the cell at full charge, mid charge and cutoff, the optimum's hovering flight);
   target <= 180 s. Skipped with ``--vehicle`` (that file is timed instead).
2. ``flapmech envelope VEHICLE --json`` (target <= 30 s) and ``flapmech flight VEHICLE --json``
   (target <= 10 s) on that vehicle, each run ``--repeats`` times (default 3) in this process, the
   commands' own code path (``flapmech.cli.main``).

Printed: median wall and CPU time against each target (ratio, met / NOT met), the load average
(the machine is shared: wall time counts other jobs, CPU time does not), the work counted
(candidates of the co-design; states of charge, branches and folds of the envelope; samples of the
flight) and the numbers a builder reads: the vehicle, its flight time, its start-up lift / weight at
full charge and at cutoff and its climb margin at each state of charge checked. Numba loading is
done before timing.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from optimize_bench import _cpu  # noqa: E402  (CPU seconds of this process and its finished children)

TARGET_S = dict(codesign=180.0, envelope=30.0, flight=10.0)


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def _line(name: str, walls, cpus, work: str) -> str:
    wall, target = statistics.median(walls), TARGET_S[name]
    return (f"  {name}: wall median {wall:.1f} s, cpu median {statistics.median(cpus):.1f} s over {len(walls)} run(s); "
            f"target <= {target:.0f} s: {_met(wall <= target)} (ratio {wall / target:.2f}); {work}")


def _command(argv) -> tuple[float, float, dict]:
    """One CLI command in this process: (wall s, cpu s, its JSON)."""
    from flapmech.cli import main

    out = io.StringIO()
    t0, c0 = time.perf_counter(), _cpu()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        code = main(list(argv))
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    if code not in (0, 1):
        raise SystemExit(f"flapmech {' '.join(argv)} exited {code}")
    return wall, cpu, json.loads(out.getvalue())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs of envelope and flight (default 3)")
    ap.add_argument("--vehicle", type=Path, default=None, help="time this vehicle file instead of co-designing one")
    args = ap.parse_args(argv)

    import flapmech  # noqa: F401  (numba cache load)
    from flapmech.optimize import codesign, default_mission
    from flapmech.solvers.drivetrain import drivetrain_steady_state
    from flapmech.vehicle import default_vehicle

    drivetrain_steady_state(default_vehicle())  # compile / load the kernels before timing
    load0 = os.getloadavg()[0]
    tmp = tempfile.TemporaryDirectory()
    lines = []
    if args.vehicle is None:
        mission = default_mission().replace(actuator=dict(drive="coupled"))
        t0, c0 = time.perf_counter(), _cpu()
        res = codesign(mission)
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
        d = res.to_dict()
        path = res.save(Path(tmp.name) / f"{res.vehicle.name}.toml")
        lines.append(_line("codesign", [wall], [cpu], f"{d['evaluations']} candidates; {res.message}"))
        g = res.vehicle.environment.gravity_m_s2
        lines.append(f"    vehicle: gear ratio {d['gear_ratio']:.2f}, flywheel {1e3 * d['flywheel_radius_m']:.2f} mm "
                     f"({1e3 * d['flywheel_mass_kg']:.3f} g), span {1e3 * d['span_m']:.1f} x chord "
                     f"{1e3 * d['chord_m']:.1f} mm, weight {1e3 * d['vehicle_weight_N'] / g:.2f} g, ripple "
                     f"{100 * d['speed_ripple']:.2f} %")
        full, cut, margin = (d["full_charge_startup_lift_to_weight"], d["cutoff_startup_lift_to_weight"],
                             mission.requirements.lift_margin)
        lines.append(f"    start-up lift / weight at full charge {full:.3f}, at cutoff {cut:.3f} (target > {margin:g}: "
                     f"{_met(min(full, cut) > margin)})")
        lines.append("    climb margin (full-throttle lift / weight) "
                     + ", ".join(f"{p['how']} at {p['state_of_charge']:.3g}: {p['lift_to_weight']:.3f}"
                                 for p in d["cell_checks"] if p["lift_to_weight"] is not None)
                     + f" (target >= {d['climb_margin']:g}: {_met(d['min_climb_margin'] >= d['climb_margin'])})")
        flight = d["flight"]
        lines.append(f"    flight: {flight['message'] if flight else 'not flown (a requirement fails)'}")
    else:
        path = args.vehicle
    walls, cpus = [], []
    for _ in range(args.repeats):
        w, c, env = _command(["envelope", str(path), "--json"])
        walls.append(w)
        cpus.append(c)
    charges = env["states_of_charge"]
    lines.append(_line("envelope", walls, cpus, f"{len(charges)} states of charge, "
                       f"{sum(len(s['branches']) for s in charges)} branches, {sum(len(s['folds']) for s in charges)} "
                       "folds; hover throttle " + ", ".join(
                           f"{s['state_of_charge']:.3g}: {s['hover_throttle']:.3f}" if s["hover_throttle"] is not None
                           else f"{s['state_of_charge']:.3g}: none" for s in charges)))
    walls, cpus = [], []
    for _ in range(args.repeats):
        w, c, fl = _command(["flight", str(path), "--json"])
        walls.append(w)
        cpus.append(c)
    lines.append(_line("flight", walls, cpus, f"{len(fl['hover'])} hover samples; "
                       + (f"{fl['flight_time_s'] / 60:.2f} min" if fl["feasible"] else f"infeasible: {fl['reason']}")))
    print(f"battery benchmark on {path.name} (load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores)")
    print("\n".join(lines))
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
