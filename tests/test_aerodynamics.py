"""Blade-element aerodynamics, coefficient models, Fig. 5 and momentum theory."""

import math

import numpy as np
import pytest

from flapmech.aerodynamics.blade_element import angle_of_attack, strip_loads, wing_loads
from flapmech.aerodynamics.coefficients import MODEL_IDS, normal_force_coefficient, sectional_coefficients
from flapmech.aerodynamics.momentum import (figure_of_merit, ideal_hover_power_W, induced_velocity_m_s,
                                            lift_for_power_N)
from flapmech.aerodynamics.sectional import max_lift_angle, optimal_angle_of_attack, sectional_polar
from flapmech.design import Wing
from flapmech.errors import InputError
from flapmech.wing.geometry import strips


def test_angle_of_attack_is_atan2_to_the_last_bits():
    # the kernel's own arctan (Cephes reduction and rational form) against the C library's,
    # over 13 decades of |V_n| / |V_t| and on the edges (zero speeds, equal components)
    rng = np.random.default_rng(7)
    u = np.abs(rng.standard_normal(20000)) * 10.0 ** rng.uniform(-6, 6, 20000)
    w = np.abs(rng.standard_normal(20000)) * 10.0 ** rng.uniform(-6, 6, 20000)
    edges = [(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0), (0.66, 1.0), (1.0, 0.66), (1e-300, 1.0), (3.0, 1e-300)]
    u = np.concatenate([u, [e[0] for e in edges]])
    w = np.concatenate([w, [e[1] for e in edges]])
    got = np.array([angle_of_attack(a, b) for a, b in zip(u, w)])
    ref = np.arctan2(u, w)
    assert np.all((got >= 0) & (got <= math.pi / 2))
    assert np.max(np.abs(got - ref) / np.maximum(ref, 1e-300)) < 5e-16
    assert angle_of_attack(0.0, 0.0) == 0.0


def test_coefficient_models_at_published_points():
    a = math.radians(45)
    assert normal_force_coefficient(a, MODEL_IDS["paper"]) == pytest.approx(7 / math.pi * a)
    # Dickinson et al. 1999 at 45 deg: C_L = 0.225 + 1.58 sin(88.65 deg), C_D = 1.92 - 1.55 cos(81.98 deg)
    cl = 0.225 + 1.58 * math.sin(math.radians(2.13 * 45 - 7.2))
    cd = 1.92 - 1.55 * math.cos(math.radians(2.04 * 45 - 9.82))
    assert cl == pytest.approx(1.8046, abs=1e-4) and cd == pytest.approx(1.7037, abs=1e-4)
    assert normal_force_coefficient(a, MODEL_IDS["dickinson1999"]) == pytest.approx((cl + cd) * math.sqrt(0.5))
    # Whitney & Wood 2010 at 45 deg: C_L = 1.8, C_D = 1.9
    assert normal_force_coefficient(a, MODEL_IDS["whitney2010"]) == pytest.approx(3.7 * math.sqrt(0.5))
    # at 90 deg the normal force is all drag
    assert normal_force_coefficient(math.pi / 2, MODEL_IDS["whitney2010"]) == pytest.approx(3.4)


def test_paper_normal_force_gives_cot_alpha_and_measured_models_their_published_fits():
    a = np.radians(np.linspace(5, 85, 17))
    _, cl, cd = sectional_coefficients(a, "paper")
    np.testing.assert_allclose(cl / cd, 1 / np.tan(a), rtol=1e-12)
    # the published fits, written out here (Dickinson et al. 1999 Fig. 3; Whitney & Wood 2010 Sec. 2.2)
    d = np.degrees(a)
    cn, cl, cd = sectional_coefficients(a, "dickinson1999")
    np.testing.assert_allclose(cl, 0.225 + 1.58 * np.sin(np.radians(2.13 * d - 7.20)), rtol=1e-13)
    np.testing.assert_allclose(cd, 1.92 - 1.55 * np.cos(np.radians(2.04 * d - 9.82)), rtol=1e-13)
    np.testing.assert_allclose(cn, cl * np.cos(a) + cd * np.sin(a), rtol=1e-13)
    _, cl, cd = sectional_coefficients(a, "whitney2010")
    np.testing.assert_allclose(cl, 1.8 * np.sin(2 * a), rtol=1e-13)
    np.testing.assert_allclose(cd, 1.9 - 1.5 * np.cos(2 * a), rtol=1e-13)


def test_design_angle_is_the_papers_30_deg_and_max_lift_solves_alpha_tan_alpha_1():
    assert math.degrees(optimal_angle_of_attack("paper")) == pytest.approx(30.0)
    a = max_lift_angle("paper")
    assert a * math.tan(a) == pytest.approx(1.0, abs=1e-8)
    assert math.degrees(a) == pytest.approx(49.29, abs=0.01)
    pol = sectional_polar("paper")
    assert math.degrees(pol.alpha_star_rad) == pytest.approx(30.0)
    assert np.argmax(pol.lift_to_drag[1:]) == 0  # L/D falls monotonically: no interior maximum
    with pytest.raises(InputError, match="min_lift_to_drag"):
        optimal_angle_of_attack("paper", min_lift_to_drag=-1)


def test_flapping_phase_force_matches_eq10():
    """psi fixed, psi_dot = 0: total normal force -> C(alpha) rho/2 theta_d^2 c R^3/3 (Eq. 10)."""
    # theta_dot > 0 with psi < 0: the side the passive rotation takes (leading edge ahead)
    R, c, rho, thd, psi = 0.1, 0.03, 1.2, 50.0, -math.radians(60)
    exact = 7 / math.pi * (math.pi / 2 - abs(psi)) * rho / 2 * c * thd ** 2 * R ** 3 / 3
    errs = []
    for n in (10, 20, 40, 80):
        st = strips(Wing(span_m=R, chord_m=c), n)
        loads = strip_loads(st, psi, thd, 0.0, rho, "paper")
        total = -loads["normal_force_N"].sum()  # the force opposes the motion
        errs.append(abs(total - exact) / exact)
        assert loads["lift_N"].sum() == pytest.approx(total * math.sin(abs(psi)))  # Eq. (11)
        assert loads["drag_N"].sum() == pytest.approx(total * math.cos(psi))
    # midpoint rule: second order in strip count
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    np.testing.assert_allclose(rates, 2.0, atol=0.05)


def test_loads_oppose_motion_and_lift_is_up_with_passive_pitch():
    st = strips(Wing(span_m=0.1, chord_m=0.03), 20)
    r, c, dr = st.r_m, st.chord_m, st.width_m
    for thd in (40.0, -40.0):
        psi = -math.copysign(math.radians(60), thd)  # leading edge ahead, as the passive rotation gives
        q_th, q_ps, lift, drag = wing_loads(r, c, dr, psi, thd, 0.0, 1.225, 0)
        assert q_th * thd < 0  # aerodynamic damping of flapping
        assert lift > 0 and drag > 0
        assert math.copysign(1, q_ps) == math.copysign(1, psi)


def test_momentum_theory_closed_forms():
    L, phi, R, rho = 0.216, math.radians(60), 0.13, 1.225
    A = 2 * phi * R ** 2
    v = induced_velocity_m_s(L, phi, R, rho)
    assert L == pytest.approx(2 * rho * A * v ** 2)  # Eq. (5)
    assert ideal_hover_power_W(L, phi, R, rho) == pytest.approx(L * v)  # Eq. (6)
    assert ideal_hover_power_W(L, phi, R, rho) == pytest.approx(L ** 1.5 / math.sqrt(2 * rho * A))
    assert lift_for_power_N(ideal_hover_power_W(L, phi, R, rho), phi, R, rho) == pytest.approx(L)
    # doubling amplitude at fixed lift cuts ideal power by sqrt(2)
    assert ideal_hover_power_W(L, phi, R, rho) / ideal_hover_power_W(L, 2 * phi, R, rho) == pytest.approx(
        math.sqrt(2))
    assert figure_of_merit(L, 2 * L * v, phi, R, rho) == pytest.approx(0.5)
    with pytest.raises(InputError, match="wing_length_m"):
        induced_velocity_m_s(L, phi, -1.0)
    with pytest.raises(InputError, match="lift_N"):
        ideal_hover_power_W(float("nan"), phi, R)
