"""The coupled oscillator: derivation, conservation, symmetry, linear limit, independent integrator."""

import math

import numpy as np
import pytest

from flapmech.dynamics.derivation import numeric_functions
from flapmech.dynamics.model import (JH, JX, JY, JYZ, JZ, KF1, KF2, KR1, KR2, MGZ, OMEGA, PHI0, Oscillator,
                                     mass_matrix, potential_terms, velocity_terms)
from flapmech.solvers.simulate import Transient, run, simulate

from reference import reference_run


def test_kernel_equals_symbolic_lagrangian_derivation(design):
    Mf, Cf, Gf = numeric_functions()
    rng = np.random.default_rng(1)
    for _ in range(20):
        d = design.replace(
            wing=dict(holder_inertia_kg_m2=rng.uniform(1e-7, 1e-5), span_m=rng.uniform(0.05, 0.2),
                      chord_m=rng.uniform(0.01, 0.06)),
            springs=dict(K_f1_Nm_per_rad=rng.uniform(0.001, 0.05), K_f2_Nm_per_rad3=rng.uniform(-0.01, 0.05),
                         K_r1_Nm_per_rad=rng.uniform(1e-4, 1e-2), K_r2_Nm_per_rad3=rng.uniform(0, 1e-2)))
        osc = Oscillator.from_design(d, frequency_hz=rng.uniform(5, 20))
        p = osc.params
        t, th, ps = rng.uniform(0, 0.2), rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0)
        thd, psd = rng.uniform(-80, 80), rng.uniform(-200, 200)
        mg = p[MGZ]
        args = dict(t=t, theta=th, psi=ps, theta_d=thd, psi_d=psd, Jx=p[JX], Jy=p[JY], Jz=p[JZ], Jyz=p[JYZ],
                    Jh=p[JH], Mw=1.0, g=mg, zw=1.0, Kf1=p[KF1], Kf2=p[KF2], Kr1=p[KR1], Kr2=p[KR2],
                    Phi0=p[PHI0], omega=p[OMEGA])
        a = list(args.values())
        M = np.array(Mf(*a), dtype=float)
        C = np.array(Cf(*a), dtype=float).ravel()
        G = np.array(Gf(*a), dtype=float).ravel()
        m11, m12, m22 = mass_matrix(ps, p)
        np.testing.assert_allclose([[m11, m12], [m12, m22]], M, rtol=1e-12)
        np.testing.assert_allclose(velocity_terms(ps, thd, psd, p), C, rtol=1e-10, atol=1e-18)
        phi = p[PHI0] * math.sin(p[OMEGA] * t)
        np.testing.assert_allclose(potential_terms(phi, th, ps, p, 0), G, rtol=1e-10, atol=1e-18)


@pytest.mark.parametrize("law", ["paper", "hinge"])
def test_energy_is_conserved_without_drive_aero_and_friction(design, law):
    d = design.replace(springs=dict(lock_law=law, K_f2_Nm_per_rad3=0.01, K_r2_Nm_per_rad3=1e-3))
    osc = Oscillator.from_design(d, aero=False, friction=False, drive=False)
    y0 = np.array([0.6, 0.2, 0.0, 400.0])  # enough spin to hit the lock every swing
    T = 20 / osc.frequency_hz
    tr = run(osc, y0, 0.0, T, rtol=1e-12, atol=1e-14)
    assert tr.ok
    assert tr.event_times.size > 20, "the lock must engage repeatedly"
    e0 = osc.energy(0.0, y0)
    e1 = osc.energy(T, tr.y_end[:4], tr.s_end)
    assert abs(e1 - e0) / e0 <= 1e-8


def test_energy_balance_with_everything_on(design):
    """E(T) - E(0) = W_in - W_aero - W_friction over a transient from rest (Eq. 24 and the aero power)."""
    osc = Oscillator.from_design(design)
    T = 5 / osc.frequency_hz
    tr = run(osc, np.zeros(4), 0.0, T, rtol=1e-11)
    w_in, w_aero, w_fric = tr.y_end[5], tr.y_end[6], tr.y_end[7]
    de = osc.energy(T, tr.y_end[:4], tr.s_end) - osc.energy(0.0, np.zeros(4), 0)
    assert w_aero > 0 and w_fric > 0
    assert de == pytest.approx(w_in - w_aero - w_fric, abs=1e-7 * w_in)


@pytest.fixture(scope="module")
def steady(design):
    return simulate(design, cycles=40, method=Transient(samples_per_cycle=400))


def test_steady_response_is_odd_under_half_period_shift(steady):
    n = 400
    th = steady.theta_rad[-n - 1:]
    ps = steady.psi_rad[-n - 1:]
    half = n // 2
    amp = np.max(np.abs(th))
    np.testing.assert_allclose(th[half:], -th[: half + 1], atol=1e-5 * amp)
    np.testing.assert_allclose(ps[half:], -ps[: half + 1], atol=1e-5)
    assert steady.cycle_to_cycle_change < 1e-5


def test_lift_is_positive_on_both_half_strokes(steady):
    lift, thd = steady.lift_N[-400:], steady.theta_dot_rad_s[-400:]  # one period, each instant once
    up, down = lift[thd > 0].mean(), lift[thd < 0].mean()
    assert up > 0 and down > 0
    assert up == pytest.approx(down, rel=1e-3)  # and equal, by the mirror symmetry
    assert steady.max_rotation_deg == pytest.approx(60, abs=1.0)  # the lock holds psi* during the stroke


def test_input_power_equals_dissipation_in_steady_state(steady):
    assert steady.mean_input_power_W == pytest.approx(steady.mean_aero_power_W + steady.mean_loss_power_W,
                                                      rel=1e-4)


def _fd_jacobian(osc, y, s=0, h=1e-7):
    J = np.zeros((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        J[:, j] = (osc.derivative(0.0, y + e, s)[:4] - osc.derivative(0.0, y - e, s)[:4]) / (2 * h)
    return J


def test_small_amplitude_frequencies_are_eigenvalues_of_linearised_M_and_K(design):
    osc = Oscillator.from_design(design, aero=False, friction=False, drive=False)
    f_lin = osc.linear_natural_frequencies_hz()
    J = _fd_jacobian(osc, np.zeros(4))
    ev = np.linalg.eigvals(J)
    np.testing.assert_allclose(np.abs(ev.real), 0, atol=1e-6 * np.abs(ev).max())
    np.testing.assert_allclose(np.sort(np.unique(np.round(np.abs(ev.imag), 6))) / (2 * math.pi), f_lin,
                               rtol=1e-6)
    # and a free oscillation started on the slow mode swings at that frequency
    w, V = np.linalg.eig(J)
    k = np.argmin(np.abs(w.imag - 2 * math.pi * f_lin[0]))
    y0 = np.real(V[:, k]) * 1e-4 / np.abs(V[0, k])
    T = 30 / f_lin[0]
    t = np.linspace(0, T, 30001)
    tr = run(osc, y0, 0.0, T, t, rtol=1e-12, atol=1e-16)
    th = tr.y[:, 0]
    zc = t[1:][np.diff(np.sign(th)) != 0]
    f_meas = (len(zc) - 1) / (2 * (zc[-1] - zc[0]))
    assert f_meas == pytest.approx(f_lin[0], rel=1e-3)


def test_compiled_integrator_agrees_with_scipy_dop853(design):
    osc = Oscillator.from_design(design)
    T = 3 / osc.frequency_hz
    tr = run(osc, np.zeros(4), 0.0, T, rtol=1e-10, atol=1e-13)
    y_ref, s_ref, n_ev = reference_run(osc, np.zeros(4), 0.0, T, rtol=1e-12, atol=1e-14)
    assert n_ev >= 4 and tr.event_times.size >= 4
    assert tr.s_end == s_ref
    np.testing.assert_allclose(tr.y_end[:2], y_ref[:2], rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr.y_end[2:4], y_ref[2:4], rtol=0, atol=1e-7 * osc.params[OMEGA])
    np.testing.assert_allclose(tr.y_end[4:], y_ref[4:], rtol=1e-7)


def test_results_converge_with_strip_count(design):
    vals = [simulate(design.replace(aero=dict(n_strips=n)), cycles=30).mean_lift_N for n in (10, 20, 40)]
    e1, e2 = abs(vals[0] - vals[2]), abs(vals[1] - vals[2])
    assert e2 < 0.4 * e1  # at least first-order convergence
    assert e2 / abs(vals[2]) < 5e-3


def test_a_design_without_lock_spring_runs_under_either_lock_law(design):
    # K_r3 = 0: neither law puts a torque on the wing at the stop, so both give one motion; the
    # paper law's catch at the stop (which divides by the lock's torque) must not be reached.
    from flapmech.solvers import steady_state

    free = {law: steady_state(design.replace(springs=dict(lock_law=law, K_r3_Nm_per_rad=0.0)))
            for law in ("paper", "hinge")}
    assert all(s.converged for s in free.values())
    assert free["paper"].mean_lift_N == pytest.approx(free["hinge"].mean_lift_N, rel=1e-6)
    assert free["paper"].flap_amplitude_deg == pytest.approx(free["hinge"].flap_amplitude_deg, rel=1e-6)
