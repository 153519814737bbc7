"""flapmech benchmarks (``make bench``): medians and ratios against baselines measured in the same run.

(a) one periodic steady state of the default design at its operating frequency, cold: in counted
    work against its floor (one integration of its converged orbit over the shooting interval at
    the solve's fine tolerance, from the orbit's section state), and in wall time against a naive
    reference: scipy solve_ivp (DOP853) on a numpy right-hand side of the same model and strip
    count, marching from rest until successive cycles agree to 1e-6; beside it, in counted work
    only, the same cold solve at nine other frequencies over 7.5-12 Hz against their floors;
(b) a 200-point frequency response of the default design: in counted work against its floor (one
    integration of each requested point's own orbit, nothing else), and in wall time against cold
    steady states timed interleaved with it.

Targets: (a) <= 2x its floor in counted work; <= 5 ms and >= 300x the baseline (the wall-clock
ratio, kept beside it); (b) <= 1.5x its floor in counted work, <= 1 s.
The drive train's targets: benchmarks/drivetrain_bench.py.

First-call compile time (numba) is reported separately. Machines are shared and noisy: medians.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))


def numpy_rhs(osc):
    """The model's right-hand side in plain numpy, vectorised over strips: the naive baseline.

    Same equations as dynamics/model.py::wing_rhs (paper coefficient model); checked against the
    kernel at the start of the benchmark.
    """
    from flapmech.dynamics.model import (AERO_ON, CR, JH, JX, JY, JYZ, JZ, KF1, KF2, KR1, KR2, KR3, LAW, MGZ,
                                         OMEGA, PHI0, PSI_STAR, RHO)

    p = osc.params.copy()
    r, c, dr = osc.strips.r_m, osc.strips.chord_m, osc.strips.width_m

    def f(t, y, s):
        th, ps, thd, psd = y[:4]
        phi = p[PHI0] * math.sin(p[OMEGA] * t)
        phid = p[PHI0] * p[OMEGA] * math.cos(p[OMEGA] * t)
        delta = phi - th
        tau = p[KF1] * delta + p[KF2] * delta ** 3
        sp, cp = math.sin(ps), math.cos(ps)
        m11, m12, m22 = p[JX] * sp * sp + p[JZ] * cp * cp + p[JH], p[JYZ] * cp, p[JY]
        dj = p[JX] - p[JZ]
        c1 = math.sin(2 * ps) * dj * thd * psd - p[JYZ] * sp * psd * psd
        c2 = -0.5 * math.sin(2 * ps) * dj * thd * thd
        lock = 0.0
        if s != 0:
            lock = p[KR3] * ps if p[LAW] == 0 else p[KR3] * (ps - math.copysign(p[PSI_STAR], s))
        g2 = p[MGZ] * sp + p[KR1] * ps + p[KR2] * ps ** 3 + lock
        vn = 0.75 * c * psd + r * thd * cp
        vt = r * thd * sp
        alpha = np.arctan2(np.abs(vn), np.abs(vt))
        F = -(7 / math.pi) * alpha * 0.5 * p[RHO] * (vn * vn + vt * vt) * c * dr * np.sign(vn)
        on = 1.0 if p[AERO_ON] else 0.0
        qth, qps = on * cp * np.sum(r * F), on * np.sum(0.5 * c * F)
        f1 = tau + qth - c1
        dy = np.zeros(y.shape[0])
        dy[0] = thd
        if abs(s) == 2:
            dy[2] = f1 / m11
        else:
            f2 = qps - p[CR] * psd - c2 - g2
            det = m11 * m22 - m12 * m12
            dy[1] = psd
            dy[2] = (m22 * f1 - m12 * f2) / det
            dy[3] = (m11 * f2 - m12 * f1) / det
        dy[4] = on * sp * np.sum(F)
        dy[5] = tau * phid
        dy[6] = -(qth * thd + qps * psd)
        dy[7] = p[CR] * psd * psd
        return dy

    return f


def reference_steady(osc, rtol=1e-12, tol=1e-6, max_cycles=400):
    """March from rest with scipy DOP853 until two successive cycles' mean lift agree to ``tol``.

    The right-hand side is :func:`numpy_rhs`; lock switches end the integration at each event
    and restart it (as tests/reference.py does). scipy's event location needs the tight rtol:
    at 1e-10 it lands off the lock angle by more than the smallest bounces and loses them.
    """
    from scipy.integrate import solve_ivp

    from flapmech.dynamics.model import N_STATE, drive_angle, lock_region, lock_transition

    fn = numpy_rhs(osc)
    p, r, c, dr = osc.kernel_args
    T = 1 / osc.frequency_hz
    y = np.zeros(N_STATE)
    s = 0
    t = 0.0
    prev = None
    lift = float("nan")
    for k in range(max_cycles):
        t_end = (k + 1) * T
        L0 = y[4]
        while t < t_end - 1e-15:
            def fun(tt, yy, s=s):
                return fn(tt, yy, s)

            def leave(tt, yy, s=s):
                return lock_region(drive_angle(tt, p)[0], yy, s, p, r, c, dr)

            leave.terminal, leave.direction = True, -1
            sol = solve_ivp(fun, (t, t_end), y, method="DOP853", rtol=rtol, atol=1e-14, events=[leave])
            t, y = sol.t[-1], sol.y[:, -1].copy()
            if sol.status == 1:
                s = int(lock_transition(drive_angle(t, p)[0], y, s, p, r, c, dr, 1e-3))
        lift = (y[4] - L0) / T
        if prev is not None and abs(lift - prev) <= tol * abs(lift):
            return lift, k + 1
        prev = lift
    return lift, max_cycles


def steady_floor(design, ss, rtol):
    """The least work a steady state can do: one integration of its converged orbit over the
    shooting interval (half a period; a whole one where the orbit breaks the symmetry; ``periods``
    drive periods for a subharmonic) at the solve's fine tolerance ``rtol``, from its section state.
    Returns the right-hand sides."""
    from flapmech.dynamics.model import Oscillator
    from flapmech.solvers.simulate import run

    osc = Oscillator.from_design(design).at_frequency(ss.frequency_hz)
    t0 = ss.section_time_s
    span = (0.5 if ss.symmetric_orbit and ss.periods == 1 else float(ss.periods)) / ss.frequency_hz
    return run(osc, ss.section_state, t0, t0 + span, rtol=rtol, atol=rtol * 1e-3).n_fev


def response_floor(design, fr, rtol):
    """The least work any point-by-point frequency response can do: one integration of each requested
    point's own orbit (half a period, or a whole one where it breaks the symmetry) at the solution's
    tolerance, from its section state. Returns (right-hand sides, median seconds of 5)."""
    from flapmech.dynamics.model import Oscillator
    from flapmech.solvers.simulate import run

    osc = Oscillator.from_design(design)
    m = fr.requested
    jobs = []
    for f, t0, x, sym in zip(fr.frequency_hz[m], fr.section_time_s[m], fr.section_state[m], fr.symmetric_orbit[m]):
        jobs.append((osc.at_frequency(f), x, t0, t0 + (0.5 if sym else 1.0) / f))
    n = sum(run(o, x, a, b, rtol=rtol, atol=rtol * 1e-3).n_fev for o, x, a, b in jobs)
    return n, median_time(lambda: [run(o, x, a, b, rtol=rtol, atol=rtol * 1e-3) for o, x, a, b in jobs], 5)


#: Drive frequencies (Hz) of the cold steady states printed beside line (a)
SPREAD_HZ = (7.5, 8.0, 8.5, 9.0, 9.5, 10.0, 10.5, 11.0, 12.0)


def median_time(fn, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    import flapmech
    from flapmech.dynamics.model import Oscillator
    from flapmech.solvers.shooting import Shooting

    design = flapmech.default_design()
    osc0 = Oscillator.from_design(design)
    from flapmech.dynamics.model import N_STATE, rhs

    y = np.array([0.3, -0.9, 50.0, 3.0, 0, 0, 0, 0])
    for s in (0, 1, -2):
        dy = np.zeros(N_STATE)
        rhs(0.01, y, *osc0.kernel_args, s, dy)
        assert np.allclose(dy, numpy_rhs(osc0)(0.01, y, s), rtol=1e-12, atol=0), "baseline rhs differs from kernel"
    t0 = time.perf_counter()
    ss = flapmech.steady_state(design)
    compile_s = time.perf_counter() - t0
    print(f"first call (numba compile or cache load): {compile_s:.2f} s")
    t_ss = median_time(lambda: flapmech.steady_state(design), 15)
    osc = Oscillator.from_design(design)
    t0 = time.perf_counter()
    ref_lift, ref_cycles = reference_steady(osc)
    t_ref = time.perf_counter() - t0
    rel = abs(ss.mean_lift_N - ref_lift) / abs(ref_lift)
    n_floor_ss = steady_floor(design, ss, Shooting().rtol)
    ratio_ss = ss.rhs_evaluations / n_floor_ss
    print(f"(a) steady state at {ss.frequency_hz} Hz: {ss.iterations} Newton iterations, {ss.rhs_evaluations} "
          f"right-hand sides against a floor of {n_floor_ss} (one integration of its orbit over the shooting "
          f"interval at rtol {Shooting().rtol:.0e}): it does {ratio_ss:.2f}x its floor (target <= 2x: "
          f"{'met' if ratio_ss <= 2.0 else 'NOT met'}); median {t_ss*1e3:.1f} ms (target <= 5 ms); "
          f"reference scipy DOP853 + numpy rhs marching {ref_cycles} cycles: {t_ref:.2f} s; "
          f"ratio {t_ref/t_ss:.0f}x (target >= 300x: {'met' if t_ref / t_ss >= 300 else 'NOT met'}); "
          f"mean lift {ss.mean_lift_N:.8f} N agrees to {rel:.1e} (target 1e-4)")
    # the same solve at other frequencies (counted work only): a schedule tuned to 9.2 Hz alone
    # would show here
    spread = [flapmech.steady_state(design, f) for f in SPREAD_HZ]
    n_spread = sum(s.rhs_evaluations for s in spread)
    floor_spread = [steady_floor(design, s, Shooting().rtol) for s in spread]
    worst = max(zip(spread, floor_spread), key=lambda p: p[0].rhs_evaluations / p[1])
    print(f"    cold steady states at {len(SPREAD_HZ)} frequencies over {SPREAD_HZ[0]:g}-{SPREAD_HZ[-1]:g} Hz: "
          f"{n_spread} right-hand sides against floors of {sum(floor_spread)}: {n_spread / sum(floor_spread):.2f}x "
          f"(the most, {worst[0].rhs_evaluations / worst[1]:.2f}x at {worst[0].frequency_hz:g} Hz); "
          f"{sum(s.converged for s in spread)} of {len(spread)} converged")
    f = np.linspace(7.0, 12.0, 200)
    # the response and cold steady states interleaved, so that both medians see the same load
    ts_fr, ts_ss = [], []
    for _ in range(5):
        ts_fr.append(median_time(lambda: flapmech.frequency_response(design, f), 1))
        ts_ss += [median_time(lambda: flapmech.steady_state(design), 1) for _ in range(5)]
    t_fr, t_ss2 = statistics.median(ts_fr), statistics.median(ts_ss)
    fr = flapmech.frequency_response(design, f)
    print(f"(b) 200-point frequency response: median {t_fr:.2f} s (target <= 1 s) = {t_fr/t_ss2:.0f} cold steady "
          f"states (interleaved medians); in counted work {fr.rhs_evaluations} right-hand sides = "
          f"{fr.rhs_evaluations/ss.rhs_evaluations:.0f} cold steady states ({ss.rhs_evaluations}), "
          f"{fr.variational_evaluations} of its half periods with variational equations; "
          f"{fr.frequency_hz.size} points, peak {fr.peak_amplitude_deg:.3f} deg at {fr.peak_frequency_hz:.5f} Hz; "
          f"per point {t_fr/200*1e3:.1f} ms")
    n_floor, t_floor = response_floor(design, fr, 1e-7)
    print(f"    floor (one integration of each requested point's own orbit, nothing else): {n_floor} right-hand "
          f"sides = {n_floor/ss.rhs_evaluations:.0f} cold steady states in counted work, {t_floor:.2f} s = "
          f"{t_floor/t_ss2:.0f} in time; the response does {fr.rhs_evaluations/n_floor:.2f}x its floor "
          f"(target <= 1.5x: {'met' if fr.rhs_evaluations <= 1.5 * n_floor else 'NOT met'})")


if __name__ == "__main__":
    main()
