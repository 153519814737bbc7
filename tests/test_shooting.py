"""The shooting solver's own strategy: its fast default schedule, and orbits that break the symmetry."""

from pathlib import Path

import numpy as np
import pytest

import flapmech
from flapmech.dynamics.model import Oscillator
from flapmech.solvers import Shooting, steady_state
from flapmech.solvers.shooting import harmonic_guess
from flapmech.solvers.simulate import run

DATA = Path(__file__).parent / "data"


def test_fast_default_schedule_matches_a_tight_solve(design):
    # default: the seed's iterate at rtol 1e-2 (bounces cut at 1e-2 psi*), the coarse ones at
    # 1e-6, the last ones at 1e-7 (its Floquet multipliers from a fine iterate within 10 tol)
    fast = steady_state(design)
    tight = steady_state(design, method=Shooting(rtol=1e-11, coarse_rtol=1e-11, tol=1e-10))
    assert fast.converged and tight.converged and fast.symmetric_orbit
    assert fast.rhs_evaluations > 0
    assert fast.mean_lift_N == pytest.approx(tight.mean_lift_N, rel=1e-6)
    assert fast.mean_input_power_W == pytest.approx(tight.mean_input_power_W, rel=1e-6)
    assert fast.flap_amplitude_deg == pytest.approx(tight.flap_amplitude_deg, rel=1e-6)
    mu_f = np.sort(np.abs(fast.floquet_multipliers))
    mu_t = np.sort(np.abs(tight.floquet_multipliers))
    assert np.allclose(mu_f, mu_t, atol=1e-3)


def _scaled(f):
    w = 2 * np.pi * f
    return np.array([1.0, 1.0, 1.0 / w, 1.0 / w])


@pytest.mark.parametrize("f", [7.5, 9.2, 10.0, 11.0])
def test_the_seed_with_the_flip_starts_nearer_the_orbit_at_the_same_section(design, f):
    osc = Oscillator.from_design(design).at_frequency(f)
    ss = steady_state(design, f)
    t_flip, flip = harmonic_guess(osc, flip=True)
    t_plain, plain = harmonic_guess(osc)
    assert ss.converged and t_flip == t_plain == ss.section_time_s
    d_flip = np.max(np.abs(_scaled(f) * (flip - ss.section_state)))
    d_plain = np.max(np.abs(_scaled(f) * (plain - ss.section_state)))
    assert d_flip < 0.75 * d_plain, (d_flip, d_plain)
    # with the air off the flip's stiffness is gone: the same flapping guess as without it
    still = Oscillator.from_design(design, aero=False).at_frequency(f)
    assert harmonic_guess(still, flip=True)[1][0] == harmonic_guess(still)[1][0]


def test_the_coarse_stage_nears_the_orbit_within_the_fine_tolerance(design):
    """The coarse stage's later iterates are integrated at sqrt(coarse_rtol rtol): at the orbit the
    map there is within the Newton tolerance of the fine map's zero, at coarse_rtol it is not (a
    step from it would land at the coarse map's error, one more fine evaluation)."""
    m = Shooting()
    ss = steady_state(design)
    f, t0, x = ss.frequency_hz, ss.section_time_s, ss.section_state
    osc = Oscillator.from_design(design).at_frequency(f)

    def residual(rtol):
        y = run(osc, x, t0, t0 + 0.5 / f, rtol=rtol, atol=rtol * 1e-3).y_end[:4]
        return np.max(np.abs(_scaled(f) * (y + x)))

    assert residual(m.rtol) <= m.tol
    assert residual(np.sqrt(m.coarse_rtol * m.rtol)) <= 0.5 * m.tol < m.tol < residual(m.coarse_rtol)
    # the cold solve: three evaluations, twice one integration of its orbit at most
    floor = run(osc, x, t0, t0 + 0.5 / f, rtol=m.rtol, atol=m.rtol * 1e-3).n_fev
    assert ss.iterations == 3 and ss.rhs_evaluations <= 2.0 * floor


@pytest.mark.parametrize("f", [7.5, 9.2, 11.0])
def test_the_step_from_the_seed_on_the_cheap_map_lands_as_near_as_one_on_the_fine_map(design, f):
    """The seed's iterate is integrated at seed_rtol with the bounces below seed_capture psi*
    cut short: its Newton step from the seed lands at most twice as far from the orbit as the step
    on the fine map (rtol 1e-7, bounces to 1e-3 psi*; 1.0-1.8x here) for under 30 % of its
    right-hand sides (19-25 %)."""
    m = Shooting()
    ss = steady_state(design, f)
    osc = Oscillator.from_design(design).at_frequency(f)
    t0, y0 = harmonic_guess(osc, flip=True)
    D = _scaled(f)

    def step(rtol, capture):
        tr = run(osc, y0, t0, t0 + 0.5 / f, rtol=rtol, atol=rtol * 1e-3, capture=capture, monodromy=True)
        J = D[:, None] * (tr.monodromy + np.eye(4)) / D[None, :]
        z = D * y0 - np.linalg.solve(J, D * (tr.y_end[:4] + y0))
        return np.max(np.abs(z - D * ss.section_state)), tr.n_fev

    d_cheap, n_cheap = step(m.seed_rtol, m.seed_capture)
    d_fine, n_fine = step(m.rtol, 1e-3)
    d_seed = np.max(np.abs(D * (y0 - ss.section_state)))
    assert ss.converged and t0 == ss.section_time_s
    assert d_cheap <= 2.0 * d_fine and d_cheap <= 0.3 * d_seed, (d_cheap, d_fine, d_seed)
    assert n_cheap < 0.3 * n_fine


def _neighbour(span_m, K_f1):
    """The default design with another wing span and flapping stiffness (the exploration benchmark's ranges)."""
    from flapmech.explore.spec import apply_changes

    return apply_changes(flapmech.default_design(), {"wing.span_m": span_m, "springs.K_f1_Nm_per_rad": K_f1})


@pytest.mark.parametrize("span_m, K_f1", [(0.149, 0.0351), (0.149, 0.0404), (0.171, 0.0351), (0.171, 0.0404)])
def test_the_flip_stiffens_the_flapping_as_the_airs_moment_on_the_wing(span_m, K_f1):
    """The stiffness the flapping of a converged orbit behaves as if it had beyond K_f1 (from theta's
    fundamental against phi's, with the inertia J(psi*) and the damping taken out) is the seed's
    FLIP_STIFFNESS rho omega^2 sum r^2 c^2 dr within 10 % from a span of 149 to 171 mm (the fitted
    stiffness grows 1.5x, J(psi*) omega^2 1.1x), and the seed's flapping state at the section is
    within 0.07 of the orbit's (scaled; up to 0.14 with the stiffness scaled as the inertia)."""
    from flapmech.dynamics.model import KF1, PHI0, RHO, flap_inertia_at_lock
    from flapmech.solvers.shooting import FLIP_STIFFNESS

    f = 9.2
    design = _neighbour(span_m, K_f1)
    osc = Oscillator.from_design(design).at_frequency(f)
    ss = steady_state(design, f)
    assert ss.converged and ss.stable and ss.max_rotation_deg == pytest.approx(60.0, abs=0.1)
    w = 2 * np.pi * f
    ph = np.exp(-1j * w * ss.t[:-1])
    theta1, phi1 = np.sum(ss.theta_rad[:-1] * ph), np.sum(ss.phi_rad[:-1] * ph)
    p = osc.params
    assert abs(phi1) * 2 / ph.size == pytest.approx(p[PHI0], rel=1e-6)
    k_orbit = p[KF1] * ((phi1 / theta1).real - 1.0) + flap_inertia_at_lock(p) * w * w
    st = osc.strips
    k_seed = FLIP_STIFFNESS * p[RHO] * w * w * np.sum(st.r_m ** 2 * st.chord_m ** 2 * st.width_m)
    assert k_seed == pytest.approx(k_orbit, rel=0.1)
    t0, y0 = harmonic_guess(osc, flip=True)
    assert t0 == ss.section_time_s
    err = _scaled(f) * (y0 - ss.section_state)
    assert max(abs(err[0]), abs(err[2])) < 0.07, err


@pytest.mark.parametrize("span_m, K_f1", [(0.149, 0.0351), (0.149, 0.0404), (0.171, 0.0404)])
def test_cold_solves_at_the_neighbours_take_three_evaluations(span_m, K_f1):
    """At these corners of the exploration benchmark's grid the step from the seed on the cheap map
    lands within about 1e-3 of the orbit, and the coarse and the fine evaluation finish (four
    evaluations each with the flip's stiffness scaled as the flapping inertia)."""
    m = Shooting()
    f = 9.2
    design = _neighbour(span_m, K_f1)
    ss = steady_state(design, f)
    osc = Oscillator.from_design(design).at_frequency(f)
    floor = run(osc, ss.section_state, ss.section_time_s, ss.section_time_s + 0.5 / f, rtol=m.rtol,
                atol=m.rtol * 1e-3).n_fev
    assert ss.converged and ss.stable and ss.symmetric_orbit
    assert ss.iterations == 3 and ss.rhs_evaluations <= 2.0 * floor, (ss.iterations, ss.rhs_evaluations, floor)


def test_an_orbit_that_breaks_the_mirror_symmetry_is_found_over_the_whole_period():
    # A peak-efficiency design met by the optimizer: at 14.283 Hz its stable orbit is not odd
    # under the half-period shift (the symmetric shooting has no fixed point nearby). A long
    # transient from rest settles on it; steady_state must find the same orbit.
    design = flapmech.load_design(DATA / "asymmetric-orbit-design.toml")
    f = 14.283
    ss = steady_state(design, f)
    assert ss.converged and ss.stable, ss.message
    n = ss.theta_rad.size - 1
    half = n // 2
    sym = np.max(np.abs(ss.theta_rad[half:half + n // 4] + ss.theta_rad[: n // 4]))
    assert sym > 1e-3, "the orbit found is the symmetric one"
    sim = flapmech.simulate(design, f, cycles=80, method=flapmech.Transient(rtol=1e-10))
    assert sim.cycle_to_cycle_change < 1e-8
    assert ss.mean_lift_N == pytest.approx(sim.mean_lift_N, rel=1e-6)
    assert ss.mean_input_power_W == pytest.approx(sim.mean_input_power_W, rel=1e-6)
    assert not ss.symmetric_orbit
    # the symmetric shooting alone (from a guess, so without the fallbacks) stalls, and says so
    only_sym = steady_state(design, f, initial=(ss.section_time_s, -ss.section_state))
    assert not only_sym.converged and "stalled" in only_sym.message


def test_the_frequency_response_includes_the_orbits_that_break_the_symmetry():
    # the half-period curve ends where the symmetry breaks (about 14.2 Hz for this design); past
    # it the response carries the whole-period orbits, flagged, each a real periodic orbit
    design = flapmech.load_design(DATA / "asymmetric-orbit-design.toml")
    fr = flapmech.frequency_response(design, np.linspace(13.9, 14.4, 11))
    asym = np.where(~fr.symmetric_orbit)[0]
    assert asym.size >= 3 and "breaks the mirror symmetry" in fr.message
    assert np.all(fr.symmetric_orbit[fr.frequency_hz < 14.1])
    for k in asym[-2:]:
        f = fr.frequency_hz[k]
        tr = run_period(design, f, fr.section_time_s[k], fr.section_state[k])
        w = 2 * np.pi * f
        assert np.max(np.abs((tr - fr.section_state[k]) * [1, 1, 1 / w, 1 / w])) < 1e-5
        ss = steady_state(design, f, method=Shooting(symmetric=False, transient_cycles=10.0))
        assert ss.mean_lift_N == pytest.approx(fr.mean_lift_N[k], rel=1e-6)


def run_period(design, f, t0, y0):
    """The state one drive period after (t0, y0), integrated tightly."""
    from flapmech.dynamics.model import Oscillator
    from flapmech.solvers.simulate import run

    osc = Oscillator.from_design(design).at_frequency(f)
    return run(osc, y0, t0, t0 + 1.0 / f, rtol=1e-11, atol=1e-14).y_end[:4]


def test_where_the_wing_grazes_its_lock_the_steady_state_is_a_period_3_orbit():
    """At 11.22 Hz the default wing's one lock contact per stroke lasts ~2 us (a graze: the
    half-period map has a square-root term there, docs/paper-discrepancies.md item 20). The
    symmetric shooting has no fixed point, the whole-period one finds an unstable orbit, and a
    march settles on an orbit that repeats after three drive periods: steady_state returns that."""
    design = flapmech.default_design()
    f = 11.2211055
    ss = steady_state(design, f)
    assert ss.converged and ss.stable and ss.periods == 3, ss.message
    assert "period-3" in ss.message and ss.to_dict()["periods"] == 3
    one = steady_state(design, f, method=Shooting(max_periods=1))
    assert one.converged and not one.symmetric_orbit and not one.stable  # what it gave before
    # checked by integration alone: back to the start after 3 periods, not after 1 or 2
    from flapmech.dynamics.model import Oscillator
    from flapmech.solvers.simulate import run

    osc = Oscillator.from_design(design).at_frequency(f)
    t0, x, T, w = ss.section_time_s, ss.section_state, 1 / f, 2 * np.pi * f
    tr = run(osc, x, t0, t0 + 3 * T, t0 + T * np.arange(4), rtol=1e-11, atol=1e-14)
    gap = [np.max(np.abs((tr.y[k, :4] - x) * [1, 1, 1 / w, 1 / w])) for k in (1, 2, 3)]
    assert gap[2] < 1e-6 and min(gap[:2]) > 1e-4
    assert ss.mean_lift_N == pytest.approx((tr.y[3, 4] - tr.y[0, 4]) / (3 * T), rel=1e-6)
    assert ss.t[-1] - ss.t[0] == pytest.approx(3 * T)
    # stable: a perturbed start comes back (decay per 3 periods ~ |mu|)
    e = 1e-5 * np.array([1.0, -1.0, w, w])
    a = run(osc, x + e, t0, t0 + 12 * T, rtol=1e-11, atol=1e-14).y_end[:4]
    b = run(osc, x, t0, t0 + 12 * T, rtol=1e-11, atol=1e-14).y_end[:4]
    assert np.max(np.abs((a - b) * [1, 1, 1 / w, 1 / w])) < 1e-5 * ss.floquet_max_abs ** 2


def test_an_aperiodic_graze_is_reported_as_such():
    ss = steady_state(flapmech.default_design(), 8.51515)
    assert not ss.converged and "aperiodic" in ss.message
