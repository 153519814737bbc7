"""Tolerances of the build and the Monte Carlo of the built vehicle (build/tolerances.py,
explore/tolerance.py, ``flapmech tolerance``)."""

import dataclasses
import json
import math
from types import MappingProxyType, SimpleNamespace

import numpy as np
import pytest

from flapmech.build.springs import SpringDuty, SpringRules, design_spring, flexure_rate, torsion_rate
from flapmech.build.tolerances import (MaterialTolerance, built_variables, default_tolerances, load_tolerances,
                                       quantity_intervals, tolerances_from_dict)
from flapmech.errors import InputError
from flapmech.vehicle import default_vehicle


def _only(tol, material, **fractions):
    """``tol`` with every half-width zero but ``fractions`` of ``material``."""
    zero = tol.scaled(0.0)
    mats = dict(zero.materials)
    mats[material] = dataclasses.replace(MaterialTolerance(), **fractions)
    return dataclasses.replace(zero, materials=MappingProxyType(mats))


def _package_of(spring, vehicle):
    """A build package holding one spring (the flapping one) and no built masses."""
    return SimpleNamespace(springs=(spring,), budget=SimpleNamespace(items=()))


def _duty(k=0.03776):
    return SpringDuty("flapping", k, 0.0, 0.02, -0.02, 0.6, 9.2, 2)


@pytest.mark.parametrize("e", [0.05, 0.02])
def test_a_flexure_stiffness_interval_is_its_thickness_tolerance_cubed(e):
    """+-e on the strip's thickness: the rate's interval is the rate of the same flexure rebuilt
    (build/springs.py's own formula) at the thin and at the thick stock, [(1-e)^3, (1+e)^3] K."""
    spring = design_spring(_duty(), SpringRules(kind="flexure"))
    assert spring.kind == "flexure"
    v = default_vehicle()
    tol = _only(default_tolerances(), spring.material.key, thickness_fraction=e)
    variables = built_variables(v, _package_of(spring, v), tol)
    nominal, lo, hi = quantity_intervals(variables, {x.quantity: 1.0 for x in variables})["springs.K_f1_Nm_per_rad"]
    E, w, t, L, n = (spring.material.youngs_modulus_Pa, spring.width_m, spring.thickness_m, spring.length_m,
                     spring.leaves)
    built = flexure_rate(E, w, t, L, n)
    assert built == pytest.approx(spring.realized_stiffness_Nm_per_rad, rel=1e-12)
    assert lo / nominal == pytest.approx(flexure_rate(E, w, t * (1 - e), L, n) / built, rel=1e-12)
    assert hi / nominal == pytest.approx(flexure_rate(E, w, t * (1 + e), L, n) / built, rel=1e-12)
    assert (lo / nominal, hi / nominal) == pytest.approx(((1 - e) ** 3, (1 + e) ** 3), rel=1e-12)


def test_a_torsion_spring_goes_as_its_wire_diameter_to_the_fourth():
    spring = design_spring(_duty(), SpringRules(kind="torsion"))
    assert spring.kind == "torsion"
    v = default_vehicle()
    e = 0.01
    tol = _only(default_tolerances(), spring.material.key, diameter_fraction=e)
    variables = built_variables(v, _package_of(spring, v), tol)
    _, lo, hi = quantity_intervals(variables, {x.quantity: 1.0 for x in variables})["springs.K_f1_Nm_per_rad"]
    d, D, na, E = spring.wire_diameter_m, spring.mean_coil_diameter_m, spring.active_turns, spring.material.youngs_modulus_Pa
    k = torsion_rate(d, D, na, E)
    assert (lo, hi) == pytest.approx((torsion_rate(d * (1 - e), D, na, E) / k, torsion_rate(d * (1 + e), D, na, E) / k),
                                     rel=1e-12)


def test_an_absolute_stock_tolerance_wins_on_thin_stock():
    m = MaterialTolerance(thickness_fraction=0.05, thickness_min_m=0.01e-3)
    assert m.size_fraction("strip", 0.1e-3) == pytest.approx(0.10)
    assert m.size_fraction("strip", 1e-3) == pytest.approx(0.05)


def test_tolerances_round_trip_through_their_tables():
    tol = default_tolerances()
    again = tolerances_from_dict(json.loads(json.dumps(tol.to_dict())), source="again")
    assert again == tol


@pytest.mark.parametrize("text, match", [
    ('[motor]\nresistance_fraction = 0.7\n', r"motor\.resistance_fraction: 0\.7 is out of range; allowed \[0, 0\.5\]"),
    ('[motor]\nresistence_fraction = 0.1\n', r"motor\.resistence_fraction: unknown key; allowed: resistance_fraction"),
    ('[parts]\nflexure_process = "edm"\n', r"parts\.flexure_process: 'edm' is not among \[processes\]"),
    ('distribution = "triangular"\n', r"distribution: must be one of uniform, normal"),
    ('[materials.carbon_fibre_strip]\nthickness_min_m = "5 um"\n', r"thickness_min_m: must be a number"),
    ('[shop]\nx = 1\n', r"shop: unknown section"),
])
def test_a_bad_tolerance_file_is_one_line_naming_file_and_key(tmp_path, text, match):
    p = tmp_path / "tol.toml"
    p.write_text(text)
    with pytest.raises(InputError, match=match) as err:
        load_tolerances(p)
    assert str(p) in str(err.value) and "\n" not in str(err.value)


def test_a_tolerance_file_overrides_only_its_keys(tmp_path):
    p = tmp_path / "tol.toml"
    p.write_text('[materials.carbon_fibre_strip]\nthickness_fraction = 0.02\n[motor]\nresistance_fraction = 0.05\n')
    tol, base = load_tolerances(p), default_tolerances()
    assert tol.materials["carbon_fibre_strip"].thickness_fraction == 0.02
    assert tol.materials["carbon_fibre_strip"].youngs_modulus_fraction == base.materials["carbon_fibre_strip"].youngs_modulus_fraction
    assert tol.resistance_fraction == 0.05 and tol.torque_constant_fraction == base.torque_constant_fraction


def test_the_wilson_interval_matches_scipy():
    from scipy.stats import binomtest

    from flapmech.explore.tolerance import wilson_interval

    for k, n in ((0, 10), (3, 40), (40, 40), (512, 1000)):
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert wilson_interval(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


# ------------------------------------------------------------------------------- the Monte Carlo

@pytest.fixture(scope="module")
def bench_serial():
    from flapmech.explore.tolerance import tolerance_study

    return tolerance_study(default_vehicle(), samples=4, seed=7, scheduler="serial", soc=None)


def test_a_zero_width_tolerance_gives_exactly_the_nominal_verdict():
    """Built exactly to the drawing, every sample is the nominal vehicle: the yield is 1 where it
    flies and 0 where it does not, and every sample's lift is the nominal's."""
    from flapmech.explore.tolerance import tolerance_study

    zero = default_tolerances().scaled(0.0)
    for soc in (None, (1.0,)):
        r = tolerance_study(default_vehicle(), zero, samples=3, seed=1, scheduler="serial", soc=soc)
        (state, nominal), = r.nominal["states"].items()
        assert r.fraction_flying == float(nominal["flies"])
        assert np.all(r.total_lift_N[:, 0] == nominal["total_lift_N"])
        assert np.all(r.weight_N == r.nominal["weight_N"])
    assert r.nominal["flies"] is False  # at full charge the default vehicle's start-up reaches no lift-off


def test_the_samples_are_seeded_and_within_the_bands(bench_serial):
    r = bench_serial
    assert r.samples_u.shape == (4, len(r.variables))
    assert np.all(np.abs(r.samples_u) <= 1.0)
    again = np.random.default_rng(7).uniform(-1.0, 1.0, size=r.samples_u.shape)
    assert np.array_equal(r.samples_u, again)
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert {"samples", "fraction_flying", "fraction_flying_ci95", "sensitivities", "worst_case"} <= set(d)
    assert len(d["samples"]) == 4 and set(d["sensitivities"]) == set(r.keys)


def test_the_worst_case_sits_at_the_harmful_corner(bench_serial):
    r = bench_serial
    for key, u in r.worst_case["u"].items():
        s = r.sensitivities[key]
        assert u == (0.0 if s == 0.0 or not math.isfinite(s) else -math.copysign(1.0, s))


def test_serial_processes_and_dask_give_identical_samples_and_results(bench_serial):
    from flapmech.explore.schedulers import LocalCluster, Processes
    from flapmech.explore.tolerance import tolerance_study

    for where in (Processes(2), LocalCluster(1)):
        r = tolerance_study(default_vehicle(), samples=4, seed=7, scheduler=where, soc=None)
        assert np.array_equal(r.samples_u, bench_serial.samples_u)
        for name in ("total_lift_N", "mean_crank_speed_hz", "speed_ripple", "flies", "weight_N"):
            assert np.array_equal(getattr(r, name), getattr(bench_serial, name), equal_nan=name != "flies"), name
        mine, serial = r.to_dict(), bench_serial.to_dict()
        for d in (mine, serial):
            del d["run_time_s"], d["scheduler"]
        assert mine == serial  # NaN as null: sensitivities, worst case, every sample's record


def test_the_command_refuses_a_bad_tolerance_file(tmp_path):
    from flapmech.cli import main

    p = tmp_path / "tol.toml"
    p.write_text('[holder]\ninertia_fraction = -0.1\n')
    assert main(["tolerance", "--tolerances", str(p)]) == 2
    assert main(["tolerance", "--samples", "0"]) == 2


def test_normal_samples_are_three_sigma_within_the_band():
    from flapmech.explore.tolerance import _draw

    u = _draw(np.random.default_rng(3), "normal", 20000, 3)
    assert np.all(np.abs(u) <= 1.0)
    assert np.std(u) == pytest.approx(1.0 / 3.0, rel=0.03)  # clipping at 3 sigma takes 0.3 % of the tails
    assert np.mean(np.abs(u) == 1.0) == pytest.approx(0.0027, abs=0.0015)


def test_the_worst_case_alone_is_the_studys_corner(bench_serial):
    """--worst-case runs the corner only; with as few samples as bench_serial's the study takes its
    directions one-at-a-time too, so both land on the same corner and the same outcome."""
    from flapmech.explore.tolerance import worst_case_study

    r = worst_case_study(default_vehicle(), soc=None)
    assert r.n_samples == 0 and r.sensitivity_method == bench_serial.sensitivity_method == "one-at-a-time"
    assert json.dumps(r.to_dict()["worst_case"]) == json.dumps(bench_serial.to_dict()["worst_case"])
    assert r.to_dict()["fraction_flying"] is None
    r.plot()


# ------------------------------------------------------------- a sample's start-up, handed over early

@pytest.mark.parametrize("soc", [None, 1.0, 0.0], ids=["bench", "full", "cutoff"])
def test_an_early_hand_over_to_newton_lands_where_the_start_up_goes(soc):
    """A sample's march from rest hands over to Newton at SAMPLE_SETTLE_CHANGE: the orbit of the
    march to the default's criterion (the default vehicle: the fast branch on the bench and at full
    charge, the resonance at cutoff), in fewer revolutions. A march stopped one revolution after the
    switch-on, far from any orbit, goes on: the default's start-up, bit for bit."""
    from flapmech.explore.tolerance import SAMPLE_SETTLE_CHANGE
    from flapmech.solvers.drivetrain import DriveTrainShooting, drivetrain_steady_state
    from flapmech.solvers.drivetrain.solve import vehicle_start
    from flapmech.vehicle import vehicle_at

    v = default_vehicle()
    parts, start = (v.parts(), vehicle_start(v)) if soc is None else (vehicle_at(v, soc), vehicle_start(v, 1.0))
    full = drivetrain_steady_state(parts, start=start)
    early = drivetrain_steady_state(parts, start=start, method=DriveTrainShooting(settle_change=SAMPLE_SETTLE_CHANGE))
    assert full.converged and early.converged and early.stable == full.stable
    assert early.mean_crank_speed_hz == pytest.approx(full.mean_crank_speed_hz, rel=1e-6)
    assert early.total_lift_N == pytest.approx(full.total_lift_N, rel=1e-5)
    assert early.revolutions < full.revolutions
    far = drivetrain_steady_state(parts, start=start, method=DriveTrainShooting(settle_change=0.1))
    assert np.array_equal(far.section_state, full.section_state)
    assert (far.total_lift_N, far.mean_crank_speed_hz, far.speed_ripple) == (
        full.total_lift_N, full.mean_crank_speed_hz, full.speed_ripple)


def test_a_build_that_from_rest_runs_off_its_resonance_does_not_fly():
    """On its 3.3 V bench supply the default vehicle has a stable resonant orbit that lifts its
    weight, but switched on from rest it runs off to the fast branch (17.6 Hz) and never lifts off:
    every sample of the exact build is counted as not flying, at the fast branch's crank speed."""
    from flapmech.explore.tolerance import tolerance_study
    from flapmech.solvers.drivetrain import drivetrain_steady_state
    from flapmech.solvers.drivetrain.startup import Resonant

    v = default_vehicle()
    r = tolerance_study(v, default_tolerances().scaled(0.0), samples=2, seed=0, scheduler="serial", soc=None,
                        worst_case_only=False)
    resonant = drivetrain_steady_state(v.parts(), start=Resonant())
    assert resonant.converged and resonant.stable and resonant.total_lift_N > r.weight_N[0]
    rest = drivetrain_steady_state(v)
    assert rest.mean_crank_speed_hz > 1.5 * resonant.mean_crank_speed_hz
    np.testing.assert_allclose(r.mean_crank_speed_hz[:, 0], rest.mean_crank_speed_hz, rtol=1e-6)
    assert r.fraction_flying == 0.0 and not r.flies.any() and r.nominal["flies"] is False
