"""The vehicle on its cell: the supply at a state of charge, "does it fly?", and the hovering flight."""

import json

import numpy as np
import pytest

from flapmech.actuator.battery import PwmDriver
from flapmech.cli import main
from flapmech.errors import InputError
from flapmech.solvers.drivetrain.flight import LIFT_RTOL, discharge_time_s, hover_flight
from flapmech.vehicle import default_vehicle, load_vehicle, vehicle_at, vehicle_to_toml
from helpers import FLAT_CELL, FLAT_CELL_TOML, LIGHT_MISSION, SOFT_START

HEAVY_MISSION = "[vehicle]\npayload_mass_kg = \"40 g\"\n"


@pytest.fixture(scope="module")
def flat_flight():
    return hover_flight(default_vehicle().replace(battery=FLAT_CELL, startup=SOFT_START), 0.15, samples=10)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("flight")
    (folder / "flat.toml").write_text(FLAT_CELL_TOML)
    (folder / "light.toml").write_text(LIGHT_MISSION)
    (folder / "heavy.toml").write_text(HEAVY_MISSION)
    return folder


def test_the_default_vehicle_carries_the_default_cell_and_driver(tmp_path):
    v = default_vehicle()
    assert v.battery.name.startswith("one-cell LiPo") and v.battery.capacity_mAh == pytest.approx(50.0)
    assert v.driver == PwmDriver()
    p = tmp_path / "v.toml"
    p.write_text(vehicle_to_toml(v.replace(battery=dict(capacity_C=360.0), driver=dict(on_resistance_ohm=0.1))))
    back = load_vehicle(p)  # [battery] and [driver] are written out and read back
    assert back.battery.capacity_mAh == pytest.approx(100.0) and back.driver.on_resistance_ohm == 0.1


@pytest.mark.parametrize("soc, throttle", [(1.0, 1.0), (0.5, 0.7), (0.03, 0.25)])
def test_vehicle_at_puts_the_drivers_supply_on_the_motor(soc, throttle):
    v = default_vehicle().replace(driver=dict(on_resistance_ohm=0.05), supply=dict(series_resistance_ohm=0.1))
    motor = vehicle_at(v, soc, throttle).motor
    want = v.driver.motor_supply(v.battery, soc, throttle)
    assert motor.voltage_V == want.voltage_V
    assert motor.battery_resistance_ohm == pytest.approx(want.series_resistance_ohm + 0.1, rel=1e-15)
    assert motor.voltage_V == pytest.approx(throttle * v.battery.open_circuit_voltage_V(soc), rel=1e-15)
    # everything else is the bench vehicle's
    bench = v.parts()
    assert vehicle_at(v, soc, throttle).linkage == bench.linkage and motor.gear_ratio == bench.motor.gear_ratio


def test_battery_keys_are_checked_with_one_line(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[battery]\ncapacity_C = -1\n")
    assert main(["vehicle", "validate", str(p)]) == 2
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and str(p) in line and "battery.capacity_C" in line
    with pytest.raises(InputError, match="state_of_charge"):
        vehicle_at(default_vehicle(), 1.2)


def test_the_flight_time_is_the_discharge_integral_of_the_samples(flat_flight):
    f = flat_flight
    assert f.feasible, f.message
    assert len(f.hover) >= 10 and f.hover[0].state_of_charge == 1.0
    s = np.array([h.state_of_charge for h in f.hover])
    i = np.array([h.current_A for h in f.hover])
    assert np.all(np.diff(s) < 0)
    # dt = dQ / I, trapezoid in the charge, summed independently of discharge_time_s
    q = f.battery.capacity_C * (1.0 - s)
    t = sum((q[k + 1] - q[k]) * (1.0 / i[k] + 1.0 / i[k + 1]) / 2.0 for k in range(len(s) - 1))
    assert f.flight_time_s == pytest.approx(t, rel=1e-12)
    assert f.time_s[-1] == f.flight_time_s and f.time_s[0] == 0.0
    # the cell's current is the throttle times the motor's
    assert all(h.current_A < 1.0 and h.terminal_voltage_V >= f.battery.cutoff_voltage_V - 1e-3 for h in f.hover)


def test_a_constant_current_empties_the_cell_in_capacity_over_current():
    capacity = 180.0
    assert discharge_time_s(np.linspace(1.0, 0.0, 11), np.full(11, 0.4), capacity) == pytest.approx(capacity / 0.4,
                                                                                                rel=1e-14)


def test_lift_equals_weight_at_every_sample(flat_flight):
    for h in flat_flight.hover:
        assert abs(h.total_lift_N - flat_flight.weight_N) <= LIFT_RTOL * flat_flight.weight_N
        assert h.stable and 0.0 < h.throttle <= 1.0


def test_the_flight_ends_at_the_cutoff():
    v = default_vehicle().replace(battery=dict(FLAT_CELL, cutoff_voltage_V=3.35), startup=SOFT_START)
    f = hover_flight(v, 0.15, samples=10)
    assert f.feasible, f.message
    last = f.hover[-1]
    assert 0.0 < last.state_of_charge < 1.0 and f.end == "cutoff"
    assert last.terminal_voltage_V == pytest.approx(3.35, abs=2e-3)


def test_full_throttle_cutoff_is_where_the_terminal_voltage_meets_the_cutoff():
    # a fixed point on the current: V_oc(s) - R_i I(s) = V_cutoff at the current drawn at s itself
    from flapmech.solvers.drivetrain import drivetrain_steady_state, vehicle_start
    from flapmech.solvers.drivetrain.flight import full_throttle_cutoff

    v = default_vehicle().replace(battery=dict(FLAT_CELL, cutoff_voltage_V=3.35), startup=SOFT_START)
    full = drivetrain_steady_state(vehicle_at(v, 1.0), start=vehicle_start(v))
    soc, cut = full_throttle_cutoff(v, full, iterations=6, tol=1e-5)
    assert cut.converged and 0.0 < soc < 1.0
    terminal = v.battery.open_circuit_voltage_V(soc) - v.battery.internal_resistance_ohm * cut.mean_current_A
    assert terminal == pytest.approx(3.35, abs=1e-4)
    # the full-charge current would put it elsewhere: the iteration is not a no-op here
    assert abs(v.battery.state_of_charge_at_cutoff(full.mean_current_A) - soc) > 1e-3


def test_flight_cli_json(files, capsys):
    assert main(["flight", str(files / "flat.toml"), "--mission", str(files / "light.toml"), "--samples", "10",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] and out["reason"] == "" and out["flight_time_s"] > 0
    assert set(out["battery"]) >= {"capacity_mAh", "internal_resistance_ohm", "cutoff_voltage_V", "mass_kg"}
    assert len(out["hover"]) >= 10
    for h in out["hover"]:
        assert set(h) >= {"state_of_charge", "open_circuit_voltage_V", "throttle", "mean_crank_speed_hz",
                          "total_lift_N", "electrical_power_W", "current_A"}
        assert abs(h["total_lift_N"] - out["weight_N"]) <= LIFT_RTOL * out["weight_N"]


def test_a_heavy_vehicle_does_not_hover_and_says_why_in_one_line(files, capsys):
    assert main(["flight", str(files / "flat.toml"), "--mission", str(files / "heavy.toml"), "--samples", "10"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    err = [ln for ln in lines if not ln.startswith("flapmech: [")]  # the stage lines, with their times
    assert len(err) == 1 and err[0].startswith("flapmech: flight: does not hover: at state of charge 1")


def test_drivetrain_on_the_cell(files, capsys):
    assert main(["drivetrain", str(files / "flat.toml"), "--state-of-charge", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    v = load_vehicle(files / "flat.toml")
    assert out["open_circuit_voltage_V"] == pytest.approx(3.45) and out["throttle"] == 1.0
    assert out["cell_current_A"] == pytest.approx(out["mean_current_A"])
    assert out["lift_to_weight"] == pytest.approx(out["total_lift_N"] / out["vehicle_weight_N"])
    assert out["flies"] == (out["lift_to_weight"] > 1 and out["converged"] and out["stable"])
    assert out["vehicle_weight_N"] > 0 and v.battery.mass_kg > 0
    assert main(["drivetrain", str(files / "flat.toml"), "--state-of-charge", "1"]) == 0
    assert ("flies: lift" in capsys.readouterr().out) == out["flies"]


@pytest.mark.parametrize("soc", ["1.5", "-0.1"])
def test_state_of_charge_out_of_range_is_refused(soc, capsys):
    assert main(["drivetrain", "--state-of-charge", soc]) == 2
    err = capsys.readouterr().err
    assert "--state-of-charge" in err and "[0, 1]" in err


def test_a_given_flywheel_is_weighed_as_a_disc_of_that_inertia(files, capsys):
    """--flywheel I: the built weight counts a 0.3 mm steel disc (the co-design's stock) of inertia
    I = m r^2 / 2, so m = sqrt(2 I rho pi t); the same vehicle carrying that disc in its file weighs
    the same at that operating point."""
    import math

    from flapmech.cli.vehicle_cmd import built_weight_N
    from flapmech.solvers.drivetrain import drivetrain_steady_state, vehicle_start

    inertia, rho, t = 2.0e-7, 7850.0, 0.3e-3
    assert main(["drivetrain", str(files / "flat.toml"), "--flywheel", str(inertia), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    fw = out["flywheel"]
    assert fw["material"] == "steel" and fw["thickness_m"] == t
    assert fw["mass_kg"] == pytest.approx(math.sqrt(2 * inertia * rho * math.pi * t), rel=1e-12)
    assert 0.5 * fw["mass_kg"] * fw["radius_m"] ** 2 == pytest.approx(inertia, rel=1e-12)
    v = load_vehicle(files / "flat.toml")
    disc = v.replace(flywheel=dict(radius_m=fw["radius_m"], thickness_m=t, material="steel"))
    st = drivetrain_steady_state(disc.parts(), start=vehicle_start(disc))
    assert st.mean_crank_speed_hz == pytest.approx(out["mean_crank_speed_hz"], rel=1e-9)
    assert out["vehicle_weight_N"] == pytest.approx(built_weight_N(disc, st), rel=1e-12)
    bare = built_weight_N(v.replace(flywheel=dict(inertia_kg_m2=None)), st)
    assert out["vehicle_weight_N"] - bare == pytest.approx(v.environment.gravity_m_s2 * fw["mass_kg"], rel=1e-6)
    assert "flywheel counted" in out["verdict"]
