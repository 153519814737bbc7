"""Periodic steady state and frequency response: against transients, FD monodromy, analytic limits."""

import math

import numpy as np
import pytest

import flapmech
from flapmech.dynamics.model import Oscillator
from flapmech.solvers.simulate import run
from flapmech.solvers import Shooting, frequency_response, steady_state

from reference import check_wing_jacobian


@pytest.fixture(scope="module")
def ss(design):
    return steady_state(design, method=Shooting(rtol=1e-10, tol=1e-8))


def test_steady_state_agrees_with_long_transient(design, ss):
    assert ss.converged and ss.stable
    sim = flapmech.simulate(design, cycles=100, method=flapmech.Transient(rtol=1e-11))
    assert sim.cycle_to_cycle_change < 1e-8
    assert ss.mean_lift_N == pytest.approx(sim.mean_lift_N, rel=1e-6)
    assert ss.mean_input_power_W == pytest.approx(sim.mean_input_power_W, rel=1e-6)
    assert ss.flap_amplitude_deg == pytest.approx(sim.flap_amplitude_deg, rel=1e-4)
    # power balance of the orbit
    assert ss.mean_input_power_W == pytest.approx(ss.mean_aero_power_W + ss.mean_loss_power_W, rel=1e-6)


def test_floquet_multipliers_agree_with_finite_difference_monodromy(design, ss):
    osc = Oscillator.from_design(design)
    T = 1 / ss.frequency_hz
    t0, y0 = ss.section_time_s, ss.section_state
    M = np.zeros((4, 4))
    w = 2 * math.pi * ss.frequency_hz
    for k in range(4):
        h = 1e-6 * (1 if k < 2 else w)
        e = np.zeros(4)
        e[k] = h
        yp = run(osc.at_frequency(ss.frequency_hz), y0 + e, t0, t0 + T, rtol=1e-12, atol=1e-15).y_end[:4]
        ym = run(osc.at_frequency(ss.frequency_hz), y0 - e, t0, t0 + T, rtol=1e-12, atol=1e-15).y_end[:4]
        M[:, k] = (yp - ym) / (2 * h)
    mu_fd = np.sort(np.abs(np.linalg.eigvals(M)))[::-1]
    mu = np.sort(np.abs(ss.floquet_multipliers))[::-1]
    np.testing.assert_allclose(mu[:2], mu_fd[:2], rtol=1e-4, atol=1e-6)


def test_floquet_modulus_is_the_decay_rate_of_a_marched_perturbation(design):
    """What |mu| means, checked without variational equations or differences: a perturbed orbit
    marched period by period (rtol 1e-11) approaches the unperturbed one by |mu| per period once
    the faster mode has died. 8.5 Hz: the slowest-decaying orbit of the default sweep (|mu| 0.79),
    just below the grazes of the lock at 8.51-8.7 Hz (docs/paper-discrepancies.md, item 20)."""
    f = 8.5
    ss = steady_state(design, f)
    assert ss.converged and ss.stable
    osc = Oscillator.from_design(design).at_frequency(f)
    T, t0, w = 1 / f, ss.section_time_s, 2 * math.pi * f
    D = np.array([1.0, 1.0, 1 / w, 1 / w])

    def period(y):
        return run(osc, y, t0, t0 + T, rtol=1e-11, atol=1e-14).y_end[:4]

    ref = pert = ss.section_state
    pert = pert + 1e-5 * np.array([0.5, -0.5, 0.5, 0.5]) / D
    dev = []
    for _ in range(10):
        ref, pert = period(ref), period(pert)
        dev.append(np.linalg.norm(D * (pert - ref)))
    rate = (dev[-1] / dev[3]) ** (1 / 6)
    assert rate == pytest.approx(ss.floquet_max_abs, rel=0.02)


def test_steady_states_of_one_oscillator_agree_and_own_their_model(design):
    # one prepared oscillator solves many points (a study): each result is the one a fresh
    # oscillator gives, and the model it carries is its own to change
    osc = Oscillator.from_design(design, frequency_hz=9.2)
    assert osc.at_frequency(9.2) is osc and osc.at_frequency(9.3).frequency_hz == pytest.approx(9.3)
    a = steady_state(design, 9.2, oscillator=osc)
    a.model["span_m"] = -1.0
    a.model["aero_terms"].append("none")
    steady_state(design, 10.0, oscillator=osc)
    b = steady_state(design, 9.2, oscillator=osc)
    c = steady_state(design, 9.2, oscillator=Oscillator.from_design(design))
    assert b.model == c.model == Oscillator.from_design(design).model_dict()
    assert b.model["span_m"] == design.wing.span_m and "none" not in b.model["aero_terms"]
    for name in ("theta_rad", "lift_N", "floquet_multipliers", "section_state"):
        assert np.array_equal(getattr(b, name), getattr(c, name))
    assert (b.mean_lift_N, b.phase_lag_deg, b.rhs_evaluations) == (c.mean_lift_N, c.phase_lag_deg, c.rhs_evaluations)


def test_variational_jacobian_is_the_derivative_of_the_rhs(design):
    rng = np.random.default_rng(3)
    for model in ("paper", "dickinson1999", "whitney2010"):
        d = design.replace(aero=dict(model=model), springs=dict(K_f2_Nm_per_rad3=0.02, K_r2_Nm_per_rad3=1e-3))
        check_wing_jacobian(Oscillator.from_design(d), rng)


def _bare_flapper(design, **springs):
    """No coupling to rotation (J_yz = 0, z_w = 0): theta alone, a (Duffing) oscillator."""
    return design.replace(wing=dict(mass_model="inertia", wing_mass_kg=1e-4, com_chord_offset_m=0.0,
                                    Jx_kg_m2=2e-6, Jy_kg_m2=1e-8, Jz_kg_m2=2e-6, Jyz_kg_m2=0.0),
                          springs=dict(springs))


def test_linear_aero_free_limit_is_the_analytic_forced_response(design):
    d = _bare_flapper(design, K_f1_Nm_per_rad=0.02, K_f2_Nm_per_rad3=0.0)
    osc = Oscillator.from_design(d, aero=False, friction=False)
    J = 2e-6 + d.wing.holder_inertia_kg_m2
    K = 0.02
    f_n = math.sqrt(K / J) / (2 * math.pi)
    for f in (0.6 * f_n, 1.4 * f_n):
        w = 2 * math.pi * f
        ss = steady_state(d, f, oscillator=osc, method=Shooting(rtol=1e-10, tol=1e-9))
        amp = d.drive.amplitude_rad * K / abs(K - J * w * w)
        assert ss.converged
        assert math.radians(ss.flap_amplitude_deg) == pytest.approx(amp, rel=1e-6)
        assert ss.mean_input_power_W == pytest.approx(0.0, abs=1e-9)
        assert ss.phase_lag_deg == pytest.approx(0.0 if f < f_n else 180.0, abs=1e-3) or \
            ss.phase_lag_deg == pytest.approx(-180.0, abs=1e-3)


def test_duffing_backbone_and_hysteresis(design):
    """A hardening spring, weak (air) damping: the peak bends along the Duffing backbone and folds."""
    k1, k3 = 0.02, 0.05
    d = _bare_flapper(design, K_f1_Nm_per_rad=k1, K_f2_Nm_per_rad3=k3)
    d = d.replace(environment=dict(air_density_kg_m3=0.2), drive=dict(amplitude_rad=math.radians(3)))
    osc = Oscillator.from_design(d, friction=False)
    J = 2e-6 + d.wing.holder_inertia_kg_m2
    f_n = math.sqrt(k1 / J) / (2 * math.pi)
    fr = frequency_response(d, np.linspace(0.9 * f_n, 1.8 * f_n, 50), oscillator=osc)
    assert fr.converged
    A = math.radians(fr.peak_amplitude_deg)
    # exact period of the free oscillation of amplitude A: T = 4 int_0^A dx / sqrt(2 (V(A) - V(x)) / J)
    from scipy.integrate import quad

    V = lambda x: 0.5 * k1 * x * x + 0.25 * k3 * x ** 4  # noqa: E731
    T, _ = quad(lambda u: A * math.cos(u) / math.sqrt(2 * (V(A) - V(A * math.sin(u))) / J), 0, math.pi / 2)
    f_backbone = 1 / (4 * T)
    assert f_backbone > 1.05 * f_n  # it really is bent
    assert fr.peak_frequency_hz == pytest.approx(f_backbone, rel=0.02)
    # hysteresis: the curve folds back at the top of the bent peak (the unstable middle branch,
    # branch -1) and again below it; under the upper fold two stable states coexist
    assert fr.fold_frequencies_hz.size == 2
    f_fold = fr.fold_frequencies_hz[0]
    assert fr.peak_frequency_hz < f_fold
    near = (np.abs(fr.frequency_hz - f_fold) < 0.05 * f_n) & (fr.frequency_hz < f_fold) & fr.stable
    assert np.any(fr.branch == -1) and np.all(fr.floquet_max_abs[fr.branch == -1] > 0.99)
    up, down = fr.flap_amplitude_deg[near & (fr.branch == 1)], fr.flap_amplitude_deg[near]
    assert up.size and down.min() < 0.5 * up.max()  # two stable states below the fold


def test_frequency_response_peak_of_the_default_design(design):
    fr = frequency_response(design, np.linspace(8.0, 10.5, 26))
    assert fr.converged and fr.stable.all()
    k = np.argmax(fr.flap_amplitude_deg)
    assert fr.peak_amplitude_deg >= fr.flap_amplitude_deg[k] - 1e-9
    ss = steady_state(design, fr.peak_frequency_hz)
    assert ss.flap_amplitude_deg == pytest.approx(fr.peak_amplitude_deg, rel=1e-5)
    for df in (-2e-3, 2e-3):  # and it is a maximum
        assert steady_state(design, fr.peak_frequency_hz * (1 + df)).flap_amplitude_deg < fr.peak_amplitude_deg
    ds = fr.to_xarray()
    assert ds.sizes["point"] == fr.frequency_hz.size


def test_bad_requests_are_refused(design):
    with pytest.raises(flapmech.InputError, match="frequency_hz"):
        steady_state(design, -1.0)
    with pytest.raises(flapmech.InputError, match="frequencies_hz"):
        frequency_response(design, [9.0])


def test_cli_steady_and_sweep(tmp_path, capsys):
    import json

    from flapmech.cli import main

    assert main(["steady", "--freq", "9.2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("frequency_hz", "flap_amplitude_deg", "max_rotation_deg", "mean_lift_N", "mean_input_power_W",
                "converged", "stable", "floquet_max_abs", "model"):
        assert key in out, key
    assert out["converged"] is True and out["model"]["n_strips"] == 20
    csv, png = tmp_path / "fr.csv", tmp_path / "fr.png"
    assert main(["sweep", "--freq-min", "8", "--freq-max", "10", "--points", "6", "--out", str(csv),
                 "--plot", str(png)]) == 0
    assert csv.read_text().splitlines()[0].startswith("frequency_hz,flap_amplitude_deg")
    assert len(csv.read_text().splitlines()) >= 7 and png.stat().st_size > 1000
    capsys.readouterr()
    assert main(["steady", "--freq", "-3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "frequency_hz" in err[0]
    assert main(["sweep", "--freq-min", "9", "--freq-max", "8"]) == 2
