"""Spring formulas against a textbook example worked by hand, and the part search's physics.

Reference: Budynas & Nisbett, *Shigley's Mechanical Engineering Design*, 9th ed. (2011),
Example 10-8: a stock torsion spring of 0.072 in music wire (A228), 4 1/4 body turns, straight
legs 1 in long, coil outside diameter 19/32 in, E = 28.5 Mpsi (Table 10-5). Worked by hand:

    S_ut = 201 kpsi in^m / 0.072^0.145 = 294.4 kpsi (Table 10-4), S_y = 0.78 S_ut = 229.6 kpsi (Eq. 10-57)
    D = 19/32 - 0.072 = 0.5218 in, C = 7.247, K_i = (4C^2 - C - 1) / (4C(C - 1)) = 1.115
    M at S_y: pi d^3 S_y / (32 K_i) = 7.546 lbf in
    N_a = 4.25 + (1 + 1) / (3 pi 0.5218) = 4.657 turns
    k' = d^4 E / (10.8 D N_a) = 29.18 lbf in/turn;  theta' = M / k' = 0.2586 turn = 93.1 deg
    D' = N_b D / (N_b + theta') = 0.4919 in (the coil wound up by theta')
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flapmech.build.materials import catalogue, material
from flapmech.build.springs import (SpringDuty, SpringRules, active_turns, design_spring, flexure_rate,
                                    flexure_stress, goodman_margin, loaded_coil_diameter, torsion_rate,
                                    torsion_stress, torsion_stress_factor)
from flapmech.errors import InputError

IN, LBF, KPSI, MPSI = 0.0254, 4.4482216152605, 6.894757293168e6, 6.894757293168e9


def test_shigley_example_10_8_within_one_percent():
    d = 0.072 * IN
    D = 19 / 32 * IN - d
    C = D / d
    assert torsion_stress_factor(C) == pytest.approx(1.115, rel=1e-2)
    s_y = 0.78 * 201 * KPSI / 0.072 ** 0.145
    assert s_y == pytest.approx(229.6 * KPSI, rel=1e-2)
    M = 7.546 * LBF * IN  # the example's torque at the yield strength
    assert torsion_stress(M, d, C) == pytest.approx(s_y, rel=1e-2)  # the stress formula, Eq. 10-44
    n_a = active_turns(4.25, D, 1 * IN, 1 * IN)
    assert n_a == pytest.approx(4.657, rel=1e-2)
    k = torsion_rate(d, D, n_a, 28.5 * MPSI)  # N m/rad
    assert k * 2 * math.pi == pytest.approx(29.18 * LBF * IN, rel=1e-2)
    theta = M / k
    assert theta == pytest.approx(math.radians(93.1), rel=1e-2)
    assert loaded_coil_diameter(D, 4.25, theta) == pytest.approx(0.4919 * IN, rel=1e-2)


def test_stress_factor_limits():
    # a slender coil is a straight beam (K_i -> 1); a tight coil concentrates stress on its inner fibre
    assert torsion_stress_factor(1e6) == pytest.approx(1.0, abs=1e-6)
    assert torsion_stress_factor(4.0) > torsion_stress_factor(8.0) > torsion_stress_factor(16.0) > 1.0


def test_catalogue_has_every_material_with_its_source():
    cat = catalogue()
    assert {"music_wire", "stainless_302", "spring_steel_strip", "carbon_fibre_strip"} <= set(cat)
    for m in cat.values():
        assert m.source and m.sizes_m and m.youngs_modulus_Pa > 1e9 and m.density_kg_m3 > 1000
        assert 0 < m.endurance_fraction < m.allowable_fraction < 1
    # Shigley Table 10-4: S_ut = A / d^m, A = 2211 MPa mm^m at d = 1 mm
    assert material("music_wire").tensile_strength(1e-3) == pytest.approx(2211e6)
    assert material("music_wire").tensile_strength(0.5e-3) > material("music_wire").tensile_strength(1e-3)
    with pytest.raises(InputError, match="allowed"):
        material("unobtainium")


def test_goodman_margin_limits():
    assert goodman_margin(100.0, 0.0, 400.0, 1000.0) == pytest.approx(4.0)  # fully reversed: S_e / sigma_a
    assert goodman_margin(0.0, 500.0, 400.0, 1000.0) == pytest.approx(2.0)  # static: S_ut / sigma_m


FLAP = SpringDuty("flapping", 0.0378, 0.0, 0.0476, -0.0476, 1.25, 9.4, 2)


@pytest.mark.parametrize("kind", ["torsion", "flexure"])
def test_a_designed_part_gives_the_rate_and_the_stress_it_reports(kind):
    s = design_spring(FLAP, SpringRules(kind=kind))
    assert s.feasible and s.kind == kind
    assert s.realized_stiffness_Nm_per_rad == pytest.approx(FLAP.stiffness_Nm_per_rad, rel=1e-9)
    E = s.material.youngs_modulus_Pa
    if kind == "flexure":
        # independent route to the stress: a pure moment bends a leaf to curvature theta / L (theta = M / k),
        # surface strain t/2 times that
        theta = FLAP.max_torque_Nm / s.realized_stiffness_Nm_per_rad
        assert s.max_stress_Pa == pytest.approx(E * s.thickness_m / 2 * theta / s.length_m, rel=1e-9)
        assert s.max_stress_Pa == pytest.approx(flexure_stress(0.0476, s.width_m, s.thickness_m, s.leaves), rel=1e-9)
        assert s.mass_kg == pytest.approx(s.material.density_kg_m3 * s.leaves * s.width_m * s.thickness_m * s.length_m)
    else:
        assert 4.0 <= s.mean_coil_diameter_m / s.wire_diameter_m <= 12.0
        # beam energy, k theta^2 / 2 = int M^2 / (2 E I) ds: the body under the whole moment, each leg
        # under a moment growing linearly along it (a third of its length counts)
        I = math.pi * s.wire_diameter_m ** 4 / 64
        legs_equiv = math.pi * s.mean_coil_diameter_m * s.body_turns + 2 * s.leg_length_m / 3
        # Shigley's 10.8 (coil friction on the arbor) in place of the beam's 64 / (2 pi) = 10.19
        assert s.realized_stiffness_Nm_per_rad == pytest.approx(E * I / legs_equiv * (64 / (2 * math.pi)) / 10.8,
                                                                rel=1e-9)
    assert min(s.stress_margin, s.fatigue_margin) >= 1.5
    assert s.to_dict()["kind"] == kind


def test_the_lightest_part_is_chosen_and_margins_scale():
    auto = design_spring(FLAP)
    for kind in ("torsion", "flexure"):
        assert auto.mass_kg <= design_spring(FLAP, SpringRules(kind=kind)).mass_kg
    # a flexure's stress at a fixed rate grows with thickness: sigma = M E t / (2 k L)
    assert flexure_rate(200e9, 0.01, 1e-4, 0.02, leaves=3) == pytest.approx(3 * 200e9 * 0.01 * 1e-12 / (12 * 0.02))


def test_a_spring_that_cannot_be_made_is_reported():
    impossible = SpringDuty("lock", 50.0, 0.0, 50.0, -50.0, 1.0, 10.0, 4)  # 25 J in a MAV spring
    s = design_spring(impossible)
    assert not s.feasible
    assert "cannot be made" in s.message
    assert min(s.stress_margin, s.fatigue_margin) < 1.0 or s.kind == "none"


def test_a_cubic_term_no_part_gives_is_reported():
    cubic = SpringDuty("flapping", 0.0378, 0.02, 0.08, -0.08, 1.25, 9.4, 2)  # 83 % of the torque at 1.25 rad
    assert cubic.cubic_share == pytest.approx(0.02 * 1.25 ** 2 / 0.0378)
    s = design_spring(cubic)
    assert not s.feasible and "cubic" in s.message and "springs.K_f2_Nm_per_rad3 is 0" in s.message
    assert "[bounds]" not in s.message  # a design file names no mission key
    negligible = SpringDuty("flapping", 0.0378, 2e-4, 0.0476, -0.0476, 1.25, 9.4, 2)
    assert design_spring(negligible).feasible


def test_bad_rules_are_refused():
    with pytest.raises(InputError, match="kind"):
        SpringRules(kind="coil")
    with pytest.raises(InputError, match="spring_index"):
        SpringRules(spring_index=(1.0, 12.0))
    with pytest.raises(InputError, match="rate"):
        design_spring(SpringDuty("flapping", 0.0, 0.0, 0.0, 0.0, 0.0, 1.0))


def test_stress_is_linear_in_torque():
    assert np.allclose(torsion_stress(np.array([1.0, 2.0]), 1e-3, 8.0) / torsion_stress(1.0, 1e-3, 8.0), [1, 2])


def _lightest_torsion_by_the_formulas(duty: SpringDuty, rules: SpringRules):
    """Every wire size and spring index of the catalogue's wires, each part computed from the
    formulas one at a time (Eqs. 10-44, 10-47, 10-51): the lightest with both margins >= the
    safety factor, as (material key, d, D, N_b, N_a, mass, stress), and how many parts fit."""
    best, count = None, 0
    for mat in catalogue().values():
        if mat.form != "wire" or mat.key == "steel_pin":
            continue
        for d in mat.sizes_m:
            for C in np.linspace(rules.spring_index[0], rules.spring_index[1], 33):
                D = C * d
                n_a = d ** 4 * mat.youngs_modulus_Pa / (10.8 * D * (2.0 * math.pi * duty.stiffness_Nm_per_rad))
                n_b = n_a - 2.0 * rules.leg_length_m / (3.0 * math.pi * D)
                if not rules.body_turns[0] <= n_b <= rules.body_turns[1]:
                    continue
                count += 1
                hi, lo = (float(torsion_stress(t, d, C)) for t in (duty.max_torque_Nm, duty.min_torque_Nm))
                s_max = max(abs(hi), abs(lo))
                static = mat.allowable_stress(d) / s_max
                fatigue = goodman_margin(0.5 * abs(hi - lo), 0.5 * abs(hi + lo), mat.endurance_limit(d),
                                         mat.tensile_strength(d))
                mass = mat.density_kg_m3 * math.pi * d * d / 4.0 * (math.pi * D * n_b + 2.0 * rules.leg_length_m)
                if min(static, fatigue) >= rules.safety_factor and (best is None or mass < best[5]):
                    best = (mat.key, d, D, n_b, n_a, mass, s_max)
    return best, count


@pytest.mark.parametrize("stiffness, torque, rules", [
    (2e-3, 2e-3, SpringRules(kind="torsion")),
    (4e-4, 6e-4, SpringRules(kind="torsion", leg_length_m=3e-3, spring_index=(5.0, 10.0))),
    (1.5e-2, 8e-3, SpringRules(kind="torsion", safety_factor=2.0, body_turns=(3.0, 20.0))),
])
def test_the_torsion_search_is_the_formulas_part_by_part(stiffness, torque, rules):
    """The search's per-size table (what every duty shares, computed once) gives the part the
    formulas give one part at a time: the same wire, coil, turns and mass, and as many parts."""
    duty = SpringDuty("flapping", stiffness, 0.0, torque, -0.6 * torque, 0.9, 9.0, 2)
    for _ in range(2):  # the second call reads the table the first one made
        s = design_spring(duty, rules)
        best, count = _lightest_torsion_by_the_formulas(duty, rules)
        assert best is not None and s.feasible and s.candidates == count
        assert s.material.key == best[0]
        got = (s.wire_diameter_m, s.mean_coil_diameter_m, s.body_turns, s.active_turns, s.mass_kg)
        assert got == pytest.approx(best[1:6], rel=1e-12)
        assert s.max_stress_Pa == pytest.approx(best[6], rel=1e-12)
        assert s.realized_stiffness_Nm_per_rad == pytest.approx(stiffness, rel=1e-9)
