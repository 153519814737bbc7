"""The frequency response with chord steps (Jacobian reuse) against the full-Newton sweep.

``Continuation()`` starts each natural step with chord steps on the previous point's Jacobian
and a quartic predictor; ``Continuation(reuse_jacobian=False, predictor_points=3)`` is the full-Newton
sweep (a Jacobian for every point, quadratic predictor). Both solve the same shooting
equations to the same tolerance, so they must return the same curve: the same orbits at the
requested frequencies to the convergence tolerance, the same stability labels, the same folds.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from flapmech.dynamics.model import Oscillator
from flapmech.solvers import Continuation, Shooting, frequency_response, steady_state
from flapmech.solvers.simulate import run
from helpers import hardening_wing as _hardening

FULL = Continuation(reuse_jacobian=False, predictor_points=3)
REFERENCE = Path(__file__).parent / "data" / "default-response-7-12hz.csv"
#: the peak's independent computation: steady states far tighter than the response's, the amplitude
#: sampled as densely (512 a half period), every 0.25 mHz over the peak
TIGHT = Shooting(rtol=1e-10, tol=1e-10, samples=1024)
TIGHT_HZ = np.linspace(9.195, 9.1965, 7)


def _at(fr, g):
    return np.flatnonzero(fr.requested & (np.abs(fr.frequency_hz - g) <= 1e-9 * g))


def _stored_peak():
    """The reference's peak line (how it was made: :func:`_tight_peak`)."""
    line = REFERENCE.read_text().splitlines()[2].lstrip("# ").split(" from ")[0]
    return {k: float(v) for k, v in (item.split("=") for item in line.split())}


def _tight_peak(design):
    """The parabola through the tight steady states' amplitudes: (f0 Hz, A0 deg, A'' deg/Hz^2, the
    largest residual of the fit in deg)."""
    amp = []
    for g in TIGHT_HZ:
        ss = steady_state(design, g, method=TIGHT)
        assert ss.converged and ss.stable, g
        amp.append(ss.flap_amplitude_deg)
    x = TIGHT_HZ - TIGHT_HZ.mean()
    c = np.polyfit(x, amp, 2)
    x0 = -c[1] / (2 * c[0])
    return TIGHT_HZ.mean() + x0, float(np.polyval(c, x0)), 2 * c[0], float(np.max(np.abs(np.polyval(c, x) - amp)))


def _assert_the_tight_peak(fr, method):
    """The response's peak where the tight steady states put it, to what the response's tolerance
    allows. Every amplitude its search compares is its orbit's to eps = the corrector's tolerance in
    rad (an iterate within ~tol of the orbit; the integration's rtol 1e-7 adds less, ~8e-6 deg):
    the best it evaluated is within eps of the peak amplitude A0, and on A0 + A''/2 (f - f0)^2 the
    frequencies whose amplitude is within 2 eps of A0 lie within sqrt(4 eps / |A''|) of f0 (3.5 mHz
    here), plus the search's own tolerance (half of peak_rtol, relative)."""
    ref = _stored_peak()
    eps = math.degrees(method.tol)
    f0, a0 = ref["peak_frequency_hz"], ref["peak_amplitude_deg"]
    df = math.sqrt(4 * eps / abs(ref["curvature_deg_per_hz2"])) + 0.5 * method.peak_rtol * f0
    assert abs(fr.peak_frequency_hz - f0) <= df
    assert abs(fr.peak_amplitude_deg - a0) <= eps


def test_the_stored_peak_is_that_of_tight_steady_states(design):
    f0, a0, curvature, misfit = _tight_peak(design)
    assert TIGHT_HZ[0] < f0 < TIGHT_HZ[-1] and curvature < 0  # a maximum inside the sampled span
    assert misfit < 1e-8  # a parabola there, to far below the response's amplitude error
    ref = _stored_peak()
    assert f0 == pytest.approx(ref["peak_frequency_hz"], abs=1e-6)
    assert a0 == pytest.approx(ref["peak_amplitude_deg"], abs=1e-8)
    assert curvature == pytest.approx(ref["curvature_deg_per_hz2"], rel=1e-3)


@pytest.fixture(scope="module")
def default_pair(design):
    f = np.linspace(7.0, 12.0, 200)  # the benchmark's sweep: kinks, a symmetry-breaking orbit
    return f, frequency_response(design, f), frequency_response(design, f, method=FULL)


def test_chord_sweep_equals_the_full_newton_sweep_on_the_default_design(default_pair):
    f, chord, full = default_pair
    assert chord.converged == full.converged
    for g in f:
        i, j = _at(chord, g), _at(full, g)
        assert i.size == 1 and j.size == 1, g
        i, j = i[0], j[0]
        assert chord.symmetric_orbit[i] == full.symmetric_orbit[j], g
        assert chord.stable[i] == full.stable[j], g
        # the same orbit: cycle quantities to (a few times) the shooting tolerance 1e-6, amplified
        # where a half-period multiplier is near -1 (the kinks near 8.5 Hz)
        for name, rel in (("flap_amplitude_deg", 5e-5), ("max_rotation_deg", 5e-5), ("mean_lift_N", 5e-5),
                          ("mean_input_power_W", 5e-5)):
            assert getattr(chord, name)[i] == pytest.approx(getattr(full, name)[j], rel=rel), (name, g)
        # multipliers inherited from a neighbour at most four steps back (clear of |mu| = 1)
        assert abs(chord.floquet_frequency_hz[i] - g) <= 4.5 * (f[1] - f[0])
        if chord.floquet_frequency_hz[i] == g:  # its own, from an iterate within 1e-4 of the orbit
            assert chord.floquet_max_abs[i] == pytest.approx(full.floquet_max_abs[j], abs=1e-2), g
        else:
            assert abs(full.floquet_max_abs[j] - 1.0) > 0.2 and abs(chord.floquet_max_abs[i] - 1.0) > 0.2
    _assert_the_tight_peak(chord, Continuation())
    _assert_the_tight_peak(full, FULL)
    assert chord.fold_frequencies_hz.size == full.fold_frequencies_hz.size


def test_chord_sweep_does_less_work(default_pair):
    _, chord, full = default_pair
    assert chord.variational_evaluations < 0.8 * full.variational_evaluations
    assert chord.rhs_evaluations < full.rhs_evaluations


def test_the_sweep_gives_the_reference_response_at_every_requested_frequency(default_pair):
    """The stored response (tests/data): the same orbit at every requested frequency, to a few
    times the shooting tolerance (amplified near the kinks at 8.5 Hz, as between the two sweeps),
    the same stability label and symmetry; the peak that of tight steady states."""
    f, chord, _ = default_pair
    lines = REFERENCE.read_text().splitlines()
    names = lines[3].split(",")
    ref = [dict(zip(names, map(float, line.split(",")))) for line in lines[4:] if line]
    assert len(ref) == f.size
    for row in ref:
        g = row["frequency_hz"]
        i = _at(chord, g)
        assert i.size == 1, g
        i = i[0]
        assert bool(chord.stable[i]) == bool(row["stable"]), g
        assert bool(chord.symmetric_orbit[i]) == bool(row["symmetric_orbit"]), g
        for name in ("flap_amplitude_deg", "mean_lift_N", "mean_input_power_W"):
            assert getattr(chord, name)[i] == pytest.approx(row[name], rel=5e-5), (name, g)
    _assert_the_tight_peak(chord, Continuation())


def test_the_orbits_that_break_the_symmetry_are_the_cold_solves_orbits(design, default_pair):
    """Where the wing grazes its lock the sweep shoots the whole period from its last point: the
    orbit is the one a cold solve (its transients, no neighbour) finds, the same stability."""
    _, chord, _ = default_pair
    asym = np.flatnonzero(~chord.symmetric_orbit)
    assert asym.size == 2
    for k in asym:
        g = chord.frequency_hz[k]
        cold = steady_state(design, g, method=Shooting(max_periods=1))
        assert cold.converged and not cold.symmetric_orbit, g
        assert bool(cold.stable) == bool(chord.stable[k])
        assert chord.mean_lift_N[k] == pytest.approx(cold.mean_lift_N, rel=1e-6)
        assert chord.flap_amplitude_deg[k] == pytest.approx(cold.flap_amplitude_deg, rel=1e-6)


def test_the_sweep_does_at_most_2_7_times_its_floor_in_counted_work(design, default_pair):
    """The floor: one integration of each requested point's own orbit from its section state (half
    a period; a whole one where it breaks the symmetry) at the sweep's rtol, nothing else."""
    _, chord, _ = default_pair
    osc = Oscillator.from_design(design)
    m = chord.requested
    floor = 0
    for g, t0, x, sym in zip(chord.frequency_hz[m], chord.section_time_s[m], chord.section_state[m],
                             chord.symmetric_orbit[m]):
        floor += run(osc.at_frequency(g), x, t0, t0 + (0.5 if sym else 1.0) / g, rtol=1e-7, atol=1e-10).n_fev
    assert chord.rhs_evaluations <= 2.7 * floor


@pytest.fixture(scope="module")
def duffing_pair(hand_design):
    d, osc, J = _hardening(hand_design)
    f_n = math.sqrt(0.02 / J) / (2 * math.pi)
    freqs = np.linspace(0.9 * f_n, 1.8 * f_n, 50)
    return (freqs, frequency_response(d, freqs, oscillator=osc),
            frequency_response(d, freqs, oscillator=osc, method=FULL))


def test_chord_sweep_finds_the_same_folds_and_branches_of_a_hardening_wing(duffing_pair):
    freqs, chord, full = duffing_pair
    assert chord.converged and full.converged
    assert chord.fold_frequencies_hz.size == full.fold_frequencies_hz.size == 2
    assert np.allclose(chord.fold_frequencies_hz, full.fold_frequencies_hz, rtol=1e-6)
    for g in freqs:
        i, j = _at(chord, g), _at(full, g)
        assert i.size == j.size, g  # three states in the hysteresis range, one elsewhere
        order_c, order_f = np.argsort(-chord.flap_amplitude_deg[i]), np.argsort(-full.flap_amplitude_deg[j])
        assert np.allclose(chord.flap_amplitude_deg[i][order_c], full.flap_amplitude_deg[j][order_f], rtol=1e-5)
        assert list(chord.stable[i][order_c]) == list(full.stable[j][order_f]), g
