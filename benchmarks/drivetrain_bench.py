"""Drive-train benchmark (``make bench``): the coupled steady state against a cold wing steady state.

Targets, ratios measured in this run on the same machine:
- a cold drive-train steady state of the default vehicle (motor kp00 at 3.3 V, the 30 deg double
  four-bar, both wings; start "resonant") <= 10 cold wing steady states (``flapmech.steady_state``
  of the default design at 9.2 Hz, on the shooting schedule the targets were stated against:
  ``UNIT``), with its total lift agreeing with a long transient from the same
  orbit (40 revolutions of the hybrid integrator at rtol 1e-10) to 1e-5;
- a warm-started one (a continuation step: 3.31 V from the 3.3 V orbit) <= 3 cold wing steady states
  (it starts from the orbit predicted along the 3.3 V orbit's voltage tangent; also printed: the
  same step from an initial without the tangent, chord steps on the initial's Jacobian).
Also printed: the start from rest, the slow ramp, and a voltage continuation over 3.25-3.6 V.
Medians; the machine is shared and noisy.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from run import median_time  # noqa: E402  (the median timer of benchmarks/run.py)

#: The unit of both targets: the cold wing steady state on the schedule they are stated against (the
#: seed's iterate on the coarse map, the coarse stage ending at a residual of 0.1: 2313 right-hand
#: sides at 9.2 Hz, where the default schedule takes 1935, benchmarks/run.py line (a)). A unit that
#: followed the default schedule would move these targets without the drive train changing.
UNIT_SHOOTING = dict(seed_rtol=1e-5, seed_capture=1e-3, fine_predicted=0.0)


def main():
    import flapmech
    from flapmech.solvers.drivetrain import Warm, drivetrain_continuation, drivetrain_steady_state, start_from
    from flapmech.actuator.drivetrain.model import IL, IR
    from flapmech.solvers.drivetrain.section import Train, next_state
    from flapmech.vehicle import VehicleParts

    from flapmech.solvers.shooting import Shooting

    design = flapmech.default_design()
    unit = Shooting(**UNIT_SHOOTING)
    n_unit = flapmech.steady_state(design, method=unit).rhs_evaluations  # also compiles / loads the kernel
    res = drivetrain_steady_state()
    m33 = VehicleParts(motor=res.motor.with_voltage(3.31))
    untangent = dataclasses.replace(res, section_map_voltage_derivative=None)  # no tangent: no prediction
    # interleaved, so that every median sees the same load on the shared machine
    runs = {"wing": [], "cold": [], "warm": [], "warm_full": [], "warm_chord": []}
    for _ in range(9):
        runs["wing"] += [median_time(lambda: flapmech.steady_state(design, method=unit), 1) for _ in range(3)]
        runs["cold"].append(median_time(lambda: drivetrain_steady_state(), 1))
        runs["warm"].append(median_time(lambda: drivetrain_steady_state(m33, start=Warm(res, reuse_jacobian=True)),
                                        1))
        runs["warm_full"].append(median_time(lambda: drivetrain_steady_state(m33, start=Warm(res)), 1))
        runs["warm_chord"].append(median_time(
            lambda: drivetrain_steady_state(m33, start=Warm(untangent, reuse_jacobian=True)), 1))
    t_wing, t_cold, t_warm, t_warm_full, t_chord = (statistics.median(runs[k]) for k in
                                                     ("wing", "cold", "warm", "warm_full", "warm_chord"))
    warm, n_warm = counted(lambda: drivetrain_steady_state(m33, start=Warm(res, reuse_jacobian=True)))
    chord, n_chord = counted(lambda: drivetrain_steady_state(m33, start=Warm(untangent, reuse_jacobian=True)))
    _, n_full = counted(lambda: drivetrain_steady_state(m33, start=Warm(untangent)))
    # a long transient from the same orbit, independently of the Newton solve
    train = Train(res.design, res.motor, res.linkage, 0.0, 1e-10, 1e-3)
    x, s = res.section_state.copy(), res.section_lock_states
    lift = period = 0.0
    n_rev = 40
    for _ in range(n_rev):
        rev = train.revolution(x, s)
        lift += rev.y_end[IL] + rev.y_end[IR]
        period += rev.period_s
        x, s = next_state(train, x, rev), rev.s_end
    rel = abs(lift / period - res.total_lift_N) / res.total_lift_N
    print(f"cold wing steady state (default design, 9.2 Hz, the targets' schedule: {n_unit} right-hand sides): "
          f"median {t_wing*1e3:.2f} ms")
    print(f"(c) cold drive-train steady state (start resonant): median {t_cold*1e3:.1f} ms = {t_cold/t_wing:.1f} "
          f"wing steady states (target <= 10); {res.iterations} Newton iterations, {res.revolutions} revolutions; "
          f"{res.mean_crank_speed_hz:.4f} Hz, lift {res.total_lift_N*1e3:.3f} mN, stable={res.stable} "
          f"(|mu| {res.floquet_max_abs:.3f}); lift vs a {n_rev}-revolution transient from the orbit: {rel:.1e} "
          f"(target 1e-5)")
    print(f"(d) warm-started drive-train steady state (3.31 V from 3.3 V), reuse_jacobian=True: median "
          f"{t_warm*1e3:.1f} ms = {t_warm/t_wing:.1f} wing steady states (target <= 3: "
          f"{'met' if t_warm <= 3 * t_wing else 'NOT met'}); from the tangent prediction: {warm.iterations} "
          f"Newton iterations, revolutions {n_warm} (with / without the variational equations; the first "
          f"without at rtol 1e-5), histories from the last one; the default (reuse_jacobian=False: no prediction, "
          f"a Jacobian every iteration): {t_warm_full*1e3:.1f} ms "
          f"= {t_warm_full/t_wing:.1f}")
    print(f"    without the tangent (the initial's voltage column dropped): chord steps {t_chord*1e3:.1f} ms = "
          f"{t_chord/t_wing:.1f} ({chord.iterations} iterations, revolutions {n_chord}); a new Jacobian every "
          f"iteration: revolutions {n_full}")
    for start in ("rest", "ramp"):
        t0 = time.perf_counter()
        r = drivetrain_steady_state(start=start_from(start))
        dt = time.perf_counter() - t0
        print(f"    start {start!r}: {dt*1e3:.0f} ms, {r.mean_crank_speed_hz:.4f} Hz, lift {r.total_lift_N*1e3:.2f} mN,"
              f" stable={r.stable}, {r.revolutions} revolutions")
    t0 = time.perf_counter()
    sw = drivetrain_continuation(value_range=(3.25, 3.6))
    dt = time.perf_counter() - t0
    at = sw.states_at(3.3)
    print(f"    voltage continuation 3.25-3.6 V: {dt:.1f} s, {sw.parameter_value.size} points, folds at "
          f"{np.round(sw.fold_values, 4).tolist()} V; at 3.3 V: "
          + ", ".join(f"{r['mean_crank_speed_hz']:.3f} Hz ({'stable' if r['stable'] else 'unstable'})" for r in at))


def counted(solve):
    """(result, "v + p"): ``solve()`` and the revolutions it integrated with (v) and without (p) the
    variational equations (a revolution with them costs ~1.8 without)."""
    from flapmech.solvers.drivetrain.section import Train

    n = {True: 0, False: 0}
    revolution = Train.revolution

    def counting(self, x, s, **kw):
        n[bool(kw.get("with_var", False))] += 1
        return revolution(self, x, s, **kw)

    Train.revolution = counting
    try:
        res = solve()
    finally:
        Train.revolution = revolution
    return res, f"{n[True]} + {n[False]}"


if __name__ == "__main__":
    main()
