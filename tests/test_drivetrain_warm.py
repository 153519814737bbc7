"""A warm-started drive-train steady state (a continuation step) with chord steps on the initial
orbit's Jacobian (``reuse_jacobian=True``), against the default solve with a new Jacobian every
iteration and against the retraced revolution its histories replace.
"""

import numpy as np
import pytest

from flapmech.actuator.drivetrain import drivetrain_steady_state
from flapmech.actuator.drivetrain.model import ML, MR, TH1, W1
from flapmech.actuator.drivetrain.solve import Train


@pytest.fixture(scope="module")
def base():
    res = drivetrain_steady_state(start="resonant")
    assert res.converged and res.section_map_derivative is not None
    return res


@pytest.fixture(scope="module")
def warm_pair(base):
    motor = base.motor.with_voltage(3.31)
    chord = drivetrain_steady_state(motor=motor, initial=base, reuse_jacobian=True)
    full = drivetrain_steady_state(motor=motor, initial=base)  # the default: a Jacobian every iteration
    return chord, full


def test_chord_warm_start_finds_the_orbit_of_the_full_newton_warm_start(warm_pair):
    chord, full = warm_pair
    assert chord.converged and full.converged
    sc = np.array([1 / chord.section_state[0]] + [1, 1, 1 / 60.0, 1 / 60.0] * 2)  # rad, rad/s over ~omega
    assert np.max(np.abs((chord.section_state - full.section_state) * sc)) < 1e-6
    assert chord.mean_crank_speed_hz == pytest.approx(full.mean_crank_speed_hz, rel=1e-8)
    assert chord.total_mean_lift_N == pytest.approx(full.total_mean_lift_N, rel=1e-7)
    assert chord.electrical_power_W == pytest.approx(full.electrical_power_W, rel=1e-7)
    assert abs(chord.energy_balance_error) < 1e-6
    # its multipliers are its own orbit's (a revolution with the variational equations within 100 tol)
    assert chord.stable == full.stable
    assert chord.floquet_max_abs == pytest.approx(full.floquet_max_abs, abs=1e-3)


def test_chord_warm_start_integrates_the_variational_equations_less(base, monkeypatch):
    import flapmech.actuator.drivetrain.solve as solve

    counts = {True: 0, False: 0}
    revolution = solve.Train.revolution

    def counted(self, x, s, **kw):
        counts[bool(kw.get("with_var", False))] += 1
        return revolution(self, x, s, **kw)

    monkeypatch.setattr(solve.Train, "revolution", counted)
    motor = base.motor.with_voltage(3.31)
    seen = {}
    for reuse in (True, False):
        counts.update({True: 0, False: 0})
        drivetrain_steady_state(motor=motor, initial=base, reuse_jacobian=reuse)
        seen[reuse] = dict(counts)
    # a revolution with the variational equations (11 x 9) costs ~1.9 without: one instead of three
    assert seen[True][True] == 1 and seen[False][True] >= 2
    assert seen[True][True] * 1.9 + seen[True][False] < seen[False][True] * 1.9 + seen[False][False]


def test_histories_are_the_orbits_own_samples(warm_pair):
    """The histories come from the last iterate's revolution, sampled over the previous iterate's
    period: they equal a fresh sampling of the converged orbit over its own period."""
    chord, _ = warm_pair
    n = chord.time_s.size
    assert chord.time_s[1] * n == pytest.approx(chord.period_s, rel=0.01 / n)
    train = Train(chord.design, chord.motor, chord.linkage, chord.flywheel_inertia_kg_m2, 1e-7, 1e-3)
    _, t, Y, out = train.periodic_samples(chord.section_state, chord.section_lock_states, n, chord.period_s)
    for mine, col in ((chord.crank_angle_rad, TH1), (chord.crank_speed_rad_s, W1), (chord.theta_left_rad, ML),
                      (chord.psi_right_rad, MR + 1)):
        # the sample times differ by at most 1 % of a spacing; the states by that much of their change
        scale = np.max(np.abs(np.diff(Y[:, col])))
        assert np.max(np.abs(mine - Y[:, col])) < 0.02 * scale + 1e-9
    assert np.mean(chord.lift_left_N + chord.lift_right_N) == pytest.approx(chord.total_mean_lift_N, rel=1e-3)


def test_a_warm_start_from_the_orbit_itself_keeps_its_jacobian(base):
    again = drivetrain_steady_state(initial=base, reuse_jacobian=True)
    assert again.converged and again.iterations == 1
    assert again.floquet_max_abs == base.floquet_max_abs  # the initial's Jacobian: within tol of this orbit
    assert again.total_mean_lift_N == pytest.approx(base.total_mean_lift_N, rel=1e-8)
