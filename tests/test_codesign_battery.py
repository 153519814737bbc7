"""Co-design on the battery: the mission's cell, checked from full charge to cutoff (optimize/cell.py)."""

from __future__ import annotations

import pytest

from flapmech.actuator.battery import load_battery
from flapmech.design import default_design
from flapmech.errors import InputError
from flapmech.optimize import codesign, default_mission, load_mission, mission_to_toml
from flapmech.optimize.coupled import CELL_REQUIREMENTS, CoupledProblem, analyse, constraint_vector, violation
from flapmech.solvers.drivetrain import Rest, Warm, drivetrain_steady_state
from flapmech.vehicle import vehicle_at

#: A cheap co-design on the cell: one start, the fewest candidates, 8 blade elements.
CHEAP = dict(codesign=dict(power_source="battery", starts=1, max_evaluations=16))
START = default_design().replace(aero=dict(n_strips=8))


def wing_resonance_hz(vehicle) -> float:
    """The wings' flapping resonance with the rotation on the lock (the start-up module's estimate)."""
    from flapmech.solvers.drivetrain.section import Train
    from flapmech.solvers.drivetrain.startup import wing_resonance_hz as resonance

    design, motor, linkage, fw = vehicle.parts()
    return resonance(Train(design, motor, linkage, fw, 1e-7, 1e-3))


def battery_mission(**changes):
    m = default_mission().replace(actuator=dict(drive="coupled"), **CHEAP)
    return m.replace(**changes) if changes else m


@pytest.fixture(scope="module")
def problem():
    return CoupledProblem.create(battery_mission(), START)


@pytest.fixture(scope="module")
def result():
    return codesign(battery_mission(), start=START)


# ------------------------------------------------------------------------------- the mission's cell

def test_the_default_cell_gives_the_paper_budget_and_the_ideal_drive_its_energy():
    m = default_mission()
    cell = load_battery("lipo-1s-50mah")
    assert m.battery.cell.with_changes(mass_kg=cell.mass_kg) == cell
    assert m.vehicle.fixed_mass_kg == pytest.approx(0.0221, abs=1e-12)  # Sec. IV-A: 5 + 3 + 3.6 + 5.5 + 5.0 g
    assert m.vehicle.battery_mass_kg == m.battery.mass_kg == pytest.approx(cell.mass_kg, rel=1e-12)
    assert m.battery.energy_J == pytest.approx(50 * 3.6 * 3.7)  # 50 mAh at 3.7 V nominal: 666 J


def test_the_cell_mass_is_counted_once(tmp_path):
    p = tmp_path / "m.toml"
    p.write_text('[vehicle]\nbattery_mass_kg = "3 g"\n[battery]\nmass_kg = "2 g"\n')
    with pytest.raises(InputError, match="vehicle.battery_mass_kg") as err:
        load_mission(p)
    assert "\n" not in str(err.value) and "twice" in str(err.value)
    p.write_text('[vehicle]\nbattery_mass_kg = "3 g"\n')  # the mass alone replaces the preset's
    m = load_mission(p)
    assert m.battery.mass_kg == 0.003 and m.vehicle.fixed_mass_kg == pytest.approx(0.0215, abs=1e-12)
    p.write_text('[battery]\nmass_kg = "5 g"\ncapacity_C = "80 mA*h"\n')
    m = load_mission(p)
    assert m.vehicle.fixed_mass_kg == pytest.approx(0.0235, abs=1e-12) and m.battery.capacity_C == pytest.approx(288)
    assert default_mission().replace(vehicle=dict(battery_mass_kg=0.005)).battery.mass_kg == 0.005


def test_the_mission_file_round_trips_with_its_cell(tmp_path):
    m = default_mission().replace(battery=dict(internal_resistance_ohm=0.5, nominal_voltage_V=3.8))
    text = mission_to_toml(m)
    assert text.count("battery_mass_kg") == 0 and "[battery]" in text
    p = tmp_path / "m.toml"
    p.write_text(text)
    again = load_mission(p)
    assert again.battery == m.battery and again.vehicle == m.vehicle


@pytest.mark.parametrize("text, key", [('[battery]\nvoltage_V = 3.7\n', "battery.voltage_V"),
                                       ('[battery]\npreset = "nicd"\n', "battery.preset"),
                                       ('[battery]\nnominal_voltage_V = 0\n', "battery.nominal_voltage_V"),
                                       ('[codesign]\npower_source = "solar"\n', "codesign.power_source")])
def test_a_bad_battery_or_power_source_is_refused_in_one_line(tmp_path, text, key):
    p = tmp_path / "m.toml"
    p.write_text(text)
    with pytest.raises(InputError, match=key) as err:
        load_mission(p)
    assert "\n" not in str(err.value)


# ------------------------------------------------------------------------------- the constraints

def test_a_vehicle_its_fresh_cell_runs_off_resonance_is_refused(problem):
    """Geared for 3.3 V (the seed at the mission's fixed voltage), the vehicle switched on from rest
    at full charge (4.17 V) runs to the fast operating point, where its wings barely flap; switched
    on at cutoff it reaches its resonance. The full-charge start-up requirement catches it."""
    m33 = battery_mission(codesign=dict(power_source="supply"))
    p33 = CoupledProblem.create(m33, START)
    values = p33.start_values()
    a = analyse(problem, values)
    assert a.ok
    full, cut = a.cell.flown[0], a.cell.cutoff_start
    # the fast branch at full charge, near the wings' flapping resonance at cutoff
    assert full.steady.mean_crank_speed_hz > 1.5 * cut.steady.mean_crank_speed_hz
    assert cut.steady.mean_crank_speed_hz == pytest.approx(wing_resonance_hz(a.vehicle), rel=0.15)
    assert full.lift_N < 0.3 * a.weight_N < cut.lift_N  # it does not take off; at cutoff it would
    assert a.requirements["lift"] < -0.5 and violation(a) > 0
    assert min(constraint_vector(a)) < 0


def test_the_checks_agree_with_independent_solves(problem):
    """Each start-up point of the checks is drivetrain_steady_state(vehicle_at(vehicle, s), Rest()),
    and the requirements are those lifts over the built weight."""
    a = analyse(problem, problem.start_values())
    assert a.ok and a.names == CELL_REQUIREMENTS
    checks = a.cell
    s_cut = checks.cutoff_state_of_charge
    b = a.vehicle.battery
    i = checks.flown[-1].steady.mean_current_A  # the cutoff: V_oc(s) = V_cutoff + R_i I at full throttle
    assert s_cut == pytest.approx(b.state_of_charge_at_cutoff(i), abs=2e-3)
    full = drivetrain_steady_state(vehicle_at(a.vehicle, 1.0, 1.0), start=Rest())
    cut = drivetrain_steady_state(vehicle_at(a.vehicle, s_cut, 1.0), start=Rest())
    assert full.total_lift_N == pytest.approx(checks.flown[0].lift_N, rel=1e-6)
    assert cut.total_lift_N == pytest.approx(checks.cutoff_start.lift_N, rel=1e-6)
    w, margin = a.weight_N, problem.mission.requirements.lift_margin
    assert a.requirements["lift"] == pytest.approx(full.total_lift_N / (margin * w) - 1, abs=1e-6)
    assert a.requirements["startup_cutoff"] == pytest.approx(cut.total_lift_N / (margin * w) - 1, abs=1e-6)
    lifts = [q.lift_N for q in checks.points]
    assert a.requirements["climb"] == pytest.approx(min(lifts) / (margin * w) - 1, abs=1e-9)
    assert a.objective == pytest.approx(-min(lifts) / w)
    # the states of charge checked run from full to cutoff, and the cell falls with them
    socs = [q.state_of_charge for q in checks.flown]
    assert socs[0] == 1.0 and socs[-1] == s_cut and socs == sorted(socs, reverse=True)


# ------------------------------------------------------------------------------- the co-design

def test_the_result_reports_both_start_ups_and_its_flight(result):
    d = result.to_dict()
    assert d["power_source"] == "battery" and set(d["requirements"]) == set(CELL_REQUIREMENTS)
    checks = result.analysis.cell
    w = result.analysis.weight_N
    assert d["full_charge_startup_lift_to_weight"] == pytest.approx(result.steady.total_lift_N / w)
    assert d["cutoff_startup_lift_to_weight"] == pytest.approx(checks.cutoff_start.lift_N / w)
    assert d["min_climb_margin"] == pytest.approx(min(q.lift_N for q in checks.points) / w)
    assert d["battery"]["mass_kg"] == d["mass_budget_kg"]["battery"] == pytest.approx(0.0036, rel=1e-12)
    assert "\n" not in result.message
    if result.feasible:
        assert d["flight"]["feasible"] and d["flight_time_s"] > 0
    else:
        assert "relax" in result.reason


def test_the_optimum_agrees_with_an_independent_integration_at_full_charge_and_cutoff(result):
    """scipy's DOP853 marching the coupled equations from rest (tests/reference.py: its own event
    handling, no compiled integrator, section map or Newton) settles where the co-design's solver
    says, at full charge and at cutoff."""
    from reference import reference_transient_from_rest

    veh, checks = result.vehicle, result.analysis.cell
    for soc, point in ((1.0, checks.flown[0]), (checks.cutoff_state_of_charge, checks.cutoff_start)):
        tr = reference_transient_from_rest(vehicle_at(veh, soc, 1.0), rtol=1e-8, tol=1e-6)
        assert tr.converged
        assert tr.mean_crank_speed_hz == pytest.approx(point.steady.mean_crank_speed_hz, rel=1e-4)
        assert tr.total_lift_N == pytest.approx(point.steady.total_lift_N, rel=1e-4)


def test_an_infeasible_co_design_exits_1_with_what_binds(tmp_path, capsys):
    from flapmech.cli import main

    mission = tmp_path / "heavy.toml"
    mission.write_text('[actuator]\ndrive = "coupled"\n[vehicle]\npayload_mass_kg = "30 g"\n'
                       '[codesign]\nstarts = 1\nmax_evaluations = 16\n')
    start = START.save(tmp_path / "start.toml")
    assert main(["optimize", str(mission), "--start", str(start), "--out", str(tmp_path / "v.toml"), "--json"]) == 1
    out, err = capsys.readouterr()
    line = [ln for ln in err.strip().splitlines() if not ln.startswith("flapmech: [")]  # not the stage lines
    assert len(line) == 1 and "not feasible" in line[0] and "relax" in line[0]
    assert '"feasible": false' in out


#: A candidate the default mission's search reached (2 starts of 120 candidates): it flies from full
#: charge to within half a per cent of its weight at cutoff, so it hovers at lift_margin 0.9.
NEAR_OPTIMUM = {'span_m': 0.16, 'aspect_ratio': 2.5, 'holder_inertia_kg_m2': 9.36662e-06, 'K_f1_Nm_per_rad': 0.0535282,
                'K_f2_Nm_per_rad3': 0.000203143, 'K_r1_Nm_per_rad': 0.00485234, 'K_r2_Nm_per_rad3': 2.56767e-05,
                'K_r3_Nm_per_rad': 0.188444, 'gear_ratio': 36.3947, 'flywheel_radius_m': 0.012,
                'linkage_crank_m': 0.0032959, 'linkage_rocker_m': 0.00547013}


def test_the_flight_estimate_is_a_hover_at_mid_charge():
    """max-flight-time's estimate: the throttle that holds lift = margin x weight at state of charge 0.5
    on the flown branch (an independent solve at that throttle lifts exactly that), and the cell
    current there held to cutoff."""
    m = default_mission().replace(actuator=dict(drive="coupled"), requirements=dict(
        objective="max-flight-time", lift_margin=0.9))
    p = CoupledProblem.create(m)
    a = analyse(p, {**p.start_values(), **NEAR_OPTIMUM})
    assert a.ok and a.requirements["hover"] > 0 and 0 < a.hover_throttle < 1
    soc = a.cell.hover_state_of_charge
    again = drivetrain_steady_state(vehicle_at(a.vehicle, soc, a.hover_throttle), start=Warm(a.cell.flown[1].steady))
    assert again.total_lift_N == pytest.approx(0.9 * a.weight_N, rel=1e-4)
    current = a.hover_throttle * again.mean_current_A  # the averaged driver: the cell delivers d i
    b = a.vehicle.battery
    expect = b.capacity_C * (1 - b.state_of_charge_at_cutoff(current)) / current
    assert -60 * a.objective == pytest.approx(expect, rel=1e-3)
    assert 60 < expect < 3600
