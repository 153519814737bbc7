"""The one periodic-orbit Newton (solvers/newton.py): chord steps on a neighbour's Jacobian.

A small analytic "period map" with a known zero stands in for a shooting residual; it counts the
evaluations that asked for the Jacobian (the variational equations) so that the chord logic's
cost can be checked, not only its answer.
"""

import numpy as np
import pytest

from flapmech.solvers.newton import MapEvaluation, Newton, newton

Z_STAR = np.array([0.3, -0.2, 0.5])


class Map:
    """F(z) = A (z - z*) + c * sin(z - z*) (componentwise): one zero at z*, Jacobian A + c cos(.)."""

    def __init__(self, A, c=0.3):
        self.A, self.c = np.asarray(A, float), c
        self.calls = self.var_calls = 0

    def jac(self, z):
        return self.A + self.c * np.diag(np.cos(z - Z_STAR))

    def __call__(self, z, with_var, fine):
        self.calls += 1
        self.var_calls += bool(with_var)
        F = self.A @ (z - Z_STAR) + self.c * np.sin(z - Z_STAR)
        return MapEvaluation(F, self.jac(z) if with_var else None)


A = np.array([[2.0, 0.3, 0.0], [-0.4, 1.5, 0.2], [0.1, 0.0, -1.2]])


def test_chord_from_a_neighbours_jacobian_finds_the_same_zero_with_fewer_jacobians():
    z0 = Z_STAR + np.array([2e-3, -1e-3, 1.5e-3])
    full = Map(A)
    nf = newton(full, z0, Newton(tol=1e-12))
    chord = Map(A)
    J_near = chord.jac(Z_STAR + 0.02)  # a neighbouring solution's Jacobian
    nc = newton(chord, z0, Newton(tol=1e-12, chord_contraction=0.2), jacobian0=J_near)
    assert nf.converged and nc.converged
    assert np.max(np.abs(nc.z - Z_STAR)) < 1e-11 and np.max(np.abs(nf.z - Z_STAR)) < 1e-11
    assert chord.var_calls == 0 < full.var_calls  # every step on the neighbour's Jacobian
    assert not nc.jacobian_fresh and nf.jacobian_fresh
    # the next (chord) step is an estimate of the zero at least as good as the converged iterate
    assert np.max(np.abs(nc.z_next - Z_STAR)) <= np.max(np.abs(nc.z - Z_STAR))


def test_a_wrong_initial_jacobian_is_replaced_and_newton_still_converges():
    z0 = Z_STAR + np.array([1e-2, 1e-2, -1e-2])
    m = Map(A)
    J_bad = -m.jac(Z_STAR)  # a chord step on it goes the wrong way
    nm = newton(m, z0, Newton(tol=1e-12, chord_contraction=0.2), jacobian0=J_bad)
    assert nm.converged and np.max(np.abs(nm.z - Z_STAR)) < 1e-11
    assert m.var_calls >= 1 and nm.jacobian_fresh
    assert np.allclose(nm.jacobian, m.jac(Z_STAR), atol=1e-3)  # the Jacobian returned is a computed one


def test_broyden_updates_need_fewer_chord_steps_than_a_frozen_jacobian():
    z0 = Z_STAR + np.array([3e-2, -2e-2, 2e-2])
    J_off = 1.25 * Map(A).jac(Z_STAR)  # 25 % off: the frozen chord contracts by ~0.2 a step
    frozen, upd = Map(A), Map(A)
    n1 = newton(frozen, z0, Newton(tol=1e-12, chord_contraction=0.5, max_iter=60), jacobian0=J_off)
    n2 = newton(upd, z0, Newton(tol=1e-12, chord_contraction=0.5, max_iter=60, broyden=True), jacobian0=J_off)
    assert n1.converged and n2.converged
    assert np.max(np.abs(n2.z - Z_STAR)) < 1e-11
    assert upd.calls < frozen.calls
    assert upd.var_calls == 0


def test_chord_accept_asks_a_chord_converged_iterate_for_more_margin():
    z0 = Z_STAR + np.array([1e-4, 1e-4, 1e-4])
    J_near = Map(A).jac(Z_STAR + 0.05)
    loose, strict = Map(A), Map(A)
    tol = 1e-7
    a = newton(loose, z0, Newton(tol=tol, chord_contraction=0.5), jacobian0=J_near)
    b = newton(strict, z0, Newton(tol=tol, chord_contraction=0.5, chord_accept=1e-3), jacobian0=J_near)
    assert a.converged and b.converged
    assert b.residual <= 1e-3 * tol < a.residual <= tol
    assert strict.calls > loose.calls


def test_fresh_jacobian_within_gives_a_jacobian_near_the_zero():
    """A warm start that needs its Floquet multipliers: the first iterate predicted within the
    given residual of the zero carries the variational equations."""
    z0 = Z_STAR + np.array([5e-2, -5e-2, 5e-2])
    m = Map(A)
    J_old = Map(A).jac(Z_STAR + 0.1)
    nm = newton(m, z0, Newton(tol=1e-10, chord_contraction=0.5, fresh_jacobian_within=1e-4), jacobian0=J_old)
    assert nm.converged and nm.jacobian_fresh and m.var_calls == 1
    assert np.allclose(nm.jacobian, m.jac(Z_STAR), atol=1e-3)


@pytest.mark.parametrize("kw", [dict(), dict(chord_contraction=0.2, broyden=True)])
def test_a_map_without_a_zero_is_reported_as_not_converged(kw):
    def no_zero(z, with_var, fine):  # F = (z - z*)^2 + 0.1 > 0 componentwise
        d = z - Z_STAR
        return MapEvaluation(d * d + 0.1, np.diag(2.0 * d + 1e-3) if with_var else None)

    nm = newton(no_zero, Z_STAR + 0.3, Newton(tol=1e-8, max_iter=12, **kw),
                jacobian0=np.eye(3) if kw else None)
    assert not nm.converged and nm.message != "converged" and nm.residual >= 0.1


def test_a_square_root_kink_makes_newton_cycle_and_the_stall_window_stops_it_early():
    """F(z) = sign(z) sqrt|z| (the shape of a map at a grazing contact): Newton's step is exactly
    z -> -z, a two-cycle that never converges. The default stall test gives up after 9 iterates;
    a window of 2 after 3 gives up at the 4th, with the same message."""
    calls = []

    def kink(z, with_var, fine):
        calls.append(1)
        x = float(z[0])
        r = np.sqrt(abs(x))
        return MapEvaluation(np.array([np.sign(x) * r]), np.array([[0.5 / r]]) if with_var else None)

    slow = newton(kink, [0.01], Newton(tol=1e-10, max_step=1.0, skip_last_variational=False))
    n_slow = len(calls)
    calls.clear()
    fast = newton(kink, [0.01], Newton(tol=1e-10, max_step=1.0, skip_last_variational=False,
                                       stall_window=2, stall_after=3))
    assert not slow.converged and not fast.converged
    assert "stalled" in slow.message and "stalled" in fast.message
    assert np.allclose(slow.history, 0.1)  # the residual repeats: |F(+-0.01)| = 0.1
    assert len(fast.history) == 4 and n_slow == len(slow.history) == 9
    assert len(calls) == 4


class CoarseFine(Map):
    """The map above, its coarse evaluations off by a constant ``error`` (an integration at a looser
    tolerance, whose zero lies beside the fine one); counts the fine evaluations."""

    def __init__(self, A, error):
        super().__init__(A)
        self.error, self.fine_calls = error, 0

    def __call__(self, z, with_var, fine):
        ev = super().__call__(z, with_var, fine)
        self.fine_calls += bool(fine)
        if not fine:
            ev.F = ev.F + self.error
        return ev


def test_fine_predicted_ends_the_coarse_stage_only_where_the_next_step_meets_the_tolerance():
    """From 0.02 off the zero the first residual (0.04) is below coarse_until (0.1): the fine stage
    starts there and takes two fine evaluations. Predicted from the rate (C r^2), the coarse stage
    takes one more step, which lands within tol of the fine zero: one fine evaluation, the same
    count of evaluations. Where the coarse map's zero is farther than tol from the fine one, the
    coarse stage converges to it and the fine stage still ends at the fine zero."""
    z0 = Z_STAR + 2e-2 * np.array([1.0, -0.8, 0.6])
    err = 1e-9 * np.array([1.0, -2.0, 1.0])  # the coarse map's zero lies ~1e-9 beside the fine one
    by_level, predicted = CoarseFine(A, err), CoarseFine(A, err)
    a = newton(by_level, z0, Newton(tol=1e-8))
    b = newton(predicted, z0, Newton(tol=1e-8, fine_predicted=1e-9))
    assert a.converged and b.converged
    assert np.max(np.abs(b.z - Z_STAR)) < 1e-8 and np.max(np.abs(a.z - Z_STAR)) < 1e-8
    assert predicted.fine_calls == 1 < by_level.fine_calls == 2
    assert predicted.calls == by_level.calls
    far = CoarseFine(A, err)
    c = newton(far, z0, Newton(tol=1e-11, fine_predicted=1e-12))
    assert c.converged and np.max(np.abs(c.z - Z_STAR)) < 1e-11 and far.fine_calls >= 1
