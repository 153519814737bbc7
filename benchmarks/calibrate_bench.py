"""Calibration benchmark (``make bench``): the cost of a fit, and whether its intervals hold.

(a) Two keys (springs.K_f1_Nm_per_rad, wing.holder_inertia_kg_m2) of the default design (20
    blade elements) fitted to 12 measured frequencies (8-10.75 Hz; flap amplitude and max rotation,
    made by flapmech from the design with the keys moved by +8 % and -6 %, noise 0.5 deg).
    Target: <= 20 s on the 2-core machine (the fit runs on one core).
(b) Round-trip coverage: over SEEDS seeded trials, both keys moved by factors drawn uniformly in
    [0.85, 1.15], synthetic data at 8 frequencies with Gaussian noise of 0.5 deg (the stated
    uncertainty), the fit started from the unmoved design (6 blade elements, for time). Target: in
    >= 90 % of the trials every true value lies in its reported 95 % interval. Also printed: the
    coverage per key (95 % expected), the rms of (estimate - truth) / std (1 expected) and how
    many fits found residuals larger than the stated noise and scaled their intervals up by
    Birge's ratio (docs/calibration.md). Exact 95 % intervals of two keys hold together in about
    90-92 % of trials (95 % squared, more when the keys correlate): the target asks for intervals
    that are right, not wide.

Machines are shared: the load average is printed beside the times.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

KEYS = ("springs.K_f1_Nm_per_rad", "wing.holder_inertia_kg_m2")
NOISE_DEG = 0.5


def synthetic(design, freqs, rng):
    import flapmech
    from flapmech.calibrate import measurements_from_table

    ss = [flapmech.steady_state(design, f) for f in freqs]
    vals = {"flap_amplitude_deg": np.array([s.flap_amplitude_deg for s in ss]),
            "rotation_max_deg": np.array([s.max_rotation_deg for s in ss])}
    vals = {q: v + rng.normal(0.0, NOISE_DEG, v.size) for q, v in vals.items()}
    return measurements_from_table(freqs, vals, {q: np.full(len(freqs), NOISE_DEG) for q in vals})


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40, help="trials of the coverage benchmark (b)")
    args = ap.parse_args()

    import flapmech
    from flapmech.calibrate import calibrate, with_values

    base = flapmech.default_design()
    start = np.array([base.springs.K_f1_Nm_per_rad, base.wing.holder_inertia_kg_m2])
    flapmech.steady_state(base)  # compile / load the kernels before timing
    freqs = np.linspace(8.0, 10.75, 12)
    data = synthetic(with_values(base, KEYS, start * [1.08, 0.94]), freqs, np.random.default_rng(0))
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    cal = calibrate(base, data, KEYS)
    dt = time.perf_counter() - t0
    inside = bool(np.all((cal.ci95_low <= start * [1.08, 0.94]) & (start * [1.08, 0.94] <= cal.ci95_high)))
    print(f"(a) 2 keys, 12 frequencies, {base.aero.n_strips} strips: {dt:.2f} s (target <= 20 s: "
          f"{'met' if dt <= 20 else 'NOT met'}); {cal.evaluations} model evaluations, {cal.steady_solves} steady "
          f"states ({dt / cal.steady_solves * 1e3:.1f} ms each); converged={cal.converged}, truth inside the "
          f"intervals: {inside}; load average {load0:.2f} -> {os.getloadavg()[0]:.2f}")

    small = base.replace(aero=dict(n_strips=6))
    start = np.array([small.springs.K_f1_Nm_per_rad, small.wing.holder_inertia_kg_m2])
    f8 = np.linspace(8.0, 10.5, 8)
    hits, per_key, z, failed, widened = 0, np.zeros(2), [], 0, 0
    t0 = time.perf_counter()
    for seed in range(args.seeds):
        rng = np.random.default_rng(1000 + seed)
        true = start * rng.uniform(0.85, 1.15, 2)
        cal = calibrate(small, synthetic(with_values(small, KEYS, true), f8, rng), KEYS)
        if not (cal.converged and cal.identifiable.all()):
            failed += 1
            continue
        widened += cal.std_scaled_by_residuals
        ok = (cal.ci95_low <= true) & (true <= cal.ci95_high)
        hits += bool(ok.all())
        per_key += ok
        z += list((cal.value - true) / cal.std)
    n = args.seeds
    cover = hits / n
    print(f"(b) round trip over {n} seeds (keys moved by up to +-15 %, noise {NOISE_DEG} deg, 8 frequencies): "
          f"both true values inside their 95 % intervals in {hits} of {n} = {cover:.0%} (target >= 90 %: "
          f"{'met' if cover >= 0.9 else 'NOT met'}); per key {per_key[0] / n:.0%}, {per_key[1] / n:.0%}; "
          f"rms z {math.sqrt(np.mean(np.square(z))) if z else float('nan'):.2f}; {failed} fits failed; "
          f"{widened} with the stated uncertainties scaled up by the residuals; "
          f"{time.perf_counter() - t0:.0f} s; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
