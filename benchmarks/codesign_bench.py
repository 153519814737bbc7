"""Co-design benchmark: the default mission co-designed on the coupled drive train.

``python benchmarks/codesign_bench.py [--repeats N] [--scheduler default|serial|processes]
[--power-source battery|supply]``

Each run is what ``flapmech optimize --drive coupled`` does: the multi-start COBYLA search (every
candidate solved from rest, built and weighed), the best start checked from the mission's
start-up. Every repeat runs it twice: the baseline (the starts one after another in this process,
every candidate's parts laid out on drawing sheets as ``flapmech build`` lays them out, the best
start solved again from the start-up:
``codesign(scheduler=Serial(), reuse=False)``) and
the search as ``flapmech optimize`` runs it (``--scheduler default``: the starts on the mission's
``search.workers`` forked processes, the candidates built without drawing sheets, the search's own
solve of the best candidate reused); target:
the second in at most half the baseline's wall time, with the same optimum, and the same ratio in
counted work (the candidates the busiest worker solves). ``battery`` (the default mission's
``codesign.power_source``): every candidate on the mission's cell, at full charge, mid charge and
cutoff, and the optimum's hovering flight from full charge to cutoff; target 180 s. ``supply``:
the paper's fixed 3.3 V, the search of ``flapmech reproduce`` (4 starts of 160 operating points,
here on the mission's workers; the report runs one process a start); target 120 s. Prints the median wall and CPU time of both against the target with the load
average, their ratio, both optima, and the requirements on the result. Results must not change
between repeats, schedulers or the baseline (the search is deterministic). Numba loading is done
before timing. Machines are shared: wall time counts other jobs too, CPU time (this process and
its finished children) does not.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from optimize_bench import _cpu  # noqa: E402  (CPU seconds of this process and its finished children)

TARGET_S = dict(battery=180.0, supply=120.0)
#: The search on both cores against the serial baseline, wall time.
RATIO_TARGET = 0.5
LIFT_TO_WEIGHT = 1.1
RIPPLE = 0.10


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def _objective(d: dict) -> float:
    """The objective of the start the result came from (the best of the starts)."""
    ok = [s for s in d["starts"] if s["feasible"]]
    return min(s["objective"] for s in ok) if ok else min(s["objective"] for s in d["starts"])


def _longest_worker(counts, workers: int) -> int:
    """Candidates solved by the busiest worker when each start goes, in start order, to the worker
    that is free first (what the process pool does), a candidate counted as one unit of time."""
    load = [0] * max(1, workers)
    for n in counts:
        load[load.index(min(load))] += n
    return max(load)


def _mN(lift_N) -> str:
    return "none" if lift_N is None else f"{1e3 * lift_N:.4f} mN"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--scheduler", default="default")
    ap.add_argument("--power-source", choices=tuple(TARGET_S), default="battery")
    args = ap.parse_args(argv)

    import flapmech  # noqa: F401  (numba cache load)
    from flapmech.explore.schedulers import Serial, scheduler_from_text
    from flapmech.optimize import codesign, default_mission
    from flapmech.solvers.drivetrain import Resonant, Rest, drivetrain_steady_state
    from flapmech.vehicle import default_vehicle

    drivetrain_steady_state(default_vehicle())  # compile / load the kernels before timing
    mission = default_mission().replace(actuator=dict(drive="coupled"))
    if args.power_source == "supply":  # flapmech reproduce's co-design (report/codesign.py)
        from flapmech.report.codesign import paper_codesign_mission

        mission = paper_codesign_mission()
    target = TARGET_S[args.power_source]
    load0 = os.getloadavg()[0]
    where = None if args.scheduler == "default" else scheduler_from_text(args.scheduler, 2)
    walls, cpus, results = [], [], []
    base_walls, base_cpus, base_results = [], [], []
    for _ in range(args.repeats):
        for w, c, r, kw in ((base_walls, base_cpus, base_results, dict(scheduler=Serial(), reuse=False)),
                            (walls, cpus, results, dict(scheduler=where))):
            t0, c0 = time.perf_counter(), _cpu()
            res = codesign(mission, **kw)
            w.append(time.perf_counter() - t0)
            c.append(_cpu() - c0)
            d = res.to_dict()
            d.pop("elapsed_s")
            r.append(d)
    d = results[-1]
    same = all(r == d for r in results + base_results)
    wall, base = statistics.median(walls), statistics.median(base_walls)
    starts = mission.codesign.starts or mission.search.starts
    print(f"co-design of {mission.name} on the coupled drive train ({args.power_source}), {starts} starts on "
          f"{args.scheduler}, {args.repeats} run(s)")
    print(f"  wall median {wall:.1f} s, cpu median {statistics.median(cpus):.1f} s, {d['evaluations']} candidates; "
          f"target <= {target:.0f} s: {_met(wall <= target)} (ratio {wall / target:.2f}); load average "
          f"{load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; "
          f"{'deterministic' if same else 'RESULTS DIFFER'}")
    b = base_results[-1]
    print(f"  baseline (serial, every candidate drawn on sheets, the best start solved again): wall median "
          f"{base:.1f} s, cpu median {statistics.median(base_cpus):.1f} s; ratio {wall / base:.2f} (target <= "
          f"{RATIO_TARGET}: {_met(wall <= RATIO_TARGET * base)})")
    counts = [st["evaluations"] for st in d["starts"]]
    print(f"  cpu a candidate (the whole run's cpu over its candidates): {1e3 * statistics.median(cpus) / sum(counts):.0f} "
          f"ms, baseline {1e3 * statistics.median(base_cpus) / (sum(counts) + 1):.0f} ms")
    longest = _longest_worker(counts, min(mission.search.workers, len(counts)))
    print(f"  counted work: starts of {', '.join(map(str, counts))} candidates; the baseline solves "
          f"{sum(counts) + 1} (the best one again), the busiest of {min(mission.search.workers, len(counts))} "
          f"workers {longest}: ratio {longest / (sum(counts) + 1):.2f} in counted work (target <= {RATIO_TARGET}: "
          f"{_met(longest <= RATIO_TARGET * (sum(counts) + 1))})")
    for label, r in (("baseline", b), ("search", d)):
        print(f"  optimum ({label}): best start's objective {_objective(r):.6f}, "
              f"gear ratio {r['gear_ratio']:.6f}, flywheel {1e3 * r['flywheel_radius_m']:.6f} mm, span "
              f"{1e3 * r['span_m']:.6f} mm, lift {_mN(r['total_lift_N'])}")
    print(f"  {res.message}")
    if d["total_lift_N"] is None:
        return 0
    g = res.vehicle.environment.gravity_m_s2
    print(f"  gear ratio {d['gear_ratio']:.2f}, flywheel {1e3 * d['flywheel_radius_m']:.2f} mm "
          f"({1e3 * d['flywheel_mass_kg']:.3f} g, {d['flywheel_inertia_kg_m2']:.3g} kg m^2), span "
          f"{1e3 * d['span_m']:.1f} mm x chord {1e3 * d['chord_m']:.1f} mm, flap {d['flap_amplitude_deg']:.1f} deg, "
          f"weight {1e3 * d['vehicle_weight_N']:.1f} mN ({1e3 * d['vehicle_weight_N'] / g:.2f} g, every part)")
    if args.power_source == "battery":
        margin = mission.requirements.lift_margin
        print(f"  start-up from rest at full charge: lift / weight {d['full_charge_startup_lift_to_weight']:.3f}, at "
              f"cutoff (state of charge {d['cutoff_state_of_charge']:.3g}): "
              f"{d['cutoff_startup_lift_to_weight']:.3f} (target > {margin:g}: "
              f"{_met(min(d['full_charge_startup_lift_to_weight'], d['cutoff_startup_lift_to_weight']) > margin)})")
        print(f"  least climb margin {d['min_climb_margin']:.3f} (target >= {d['climb_margin']:g}: "
              f"{_met(d['min_climb_margin'] >= d['climb_margin'])}); full throttle: "
              + ", ".join(f"{p['how']} at {p['state_of_charge']:.3g}: {p['mean_crank_speed_hz']:.3f} Hz, "
                          f"L/W {p['lift_to_weight']:.3f}" for p in d["cell_checks"] if p["total_lift_N"] is not None))
        flight = d["flight"]
        print(f"  flight: {flight['message'] if flight else 'not flown (a requirement fails)'}")
        return 0
    lw = d["total_lift_N"] / d["vehicle_weight_N"]
    rest = drivetrain_steady_state(res.vehicle, start=Rest())
    resonant = drivetrain_steady_state(res.vehicle, start=Resonant())
    print(f"  lift / weight {lw:.3f} (target >= {LIFT_TO_WEIGHT}: {_met(lw >= LIFT_TO_WEIGHT)}); "
          f"lift {1e3 * d['total_lift_N']:.1f} mN")
    print(f"  ripple {100 * d['speed_ripple']:.2f} % (target <= {100 * RIPPLE:.0f} %: "
          f"{_met(d['speed_ripple'] <= RIPPLE * (1 + 1e-9))}); crank {d['mean_crank_speed_hz']:.3f} Hz "
          f"from rest, {resonant.mean_crank_speed_hz:.3f} Hz from the resonant start "
          f"({'the same point' if abs(rest.mean_crank_speed_hz / resonant.mean_crank_speed_hz - 1) < 1e-4 else 'DIFFERENT'})"
          f"; {d['electrical_power_W']:.3f} W, {d['flight_time_s'] / 60:.2f} min on the battery")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
