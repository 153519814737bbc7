"""The vehicle file: a wing design plus motor, supply, flywheel, double four-bar and start-up."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import flapmech
from flapmech.actuator.linkage import synthesize_double_fourbar
from flapmech.actuator.motor import load_motor
from flapmech.cli import main
from flapmech.design import default_design, load_design, save_design
from flapmech.errors import InputError
from flapmech.solvers.drivetrain import Ramp, drivetrain_steady_state, vehicle_start
from flapmech.vehicle import (FLYWHEEL_MATERIALS, SECTIONS, Flywheel, Vehicle, default_vehicle, load_vehicle,
                              save_vehicle, vehicle_from_dict, vehicle_to_toml)

# A vehicle unlike the default in every drive-train section (its periodic state still converges).
CUSTOM = """name = "custom"
[wing]
span_m = "150 mm"
[motor]
preset = "kp00"
gear_ratio = 24
[supply]
voltage_V = "3.1 V"
series_resistance_ohm = "0.2 ohm"
[flywheel]
radius_m = "5 mm"
thickness_m = "2 mm"
material = "brass"
[startup]
mode = "ramp"
ramp_s = "1 s"
"""


@pytest.fixture(scope="module")
def custom(tmp_path_factory):
    p = tmp_path_factory.mktemp("vehicle") / "custom.toml"
    p.write_text(CUSTOM)
    return p


def test_default_vehicle_is_the_default_design_on_the_kp00_and_the_synthesized_linkage():
    v = default_vehicle()
    assert dataclasses.replace(v.design, name="x") == dataclasses.replace(default_design(), name="x")
    assert Vehicle() == dataclasses.replace(v, name="vehicle")
    design, motor, linkage, fw = v.parts()
    assert motor == load_motor("kp00")
    assert fw == 0.0 and v.flywheel_mass_kg == 0.0
    assert v.startup.mode == "rest" and v.startup.ramp_s == 2.0  # switched on as the paper's vehicle would be
    synth = synthesize_double_fourbar()
    # the synthesis is an iterative optimum: its last digits follow the CPU's floating-point kernels
    for got, want in ((linkage.left, synth.left), (linkage.right, synth.right)):
        for f in dataclasses.fields(got):
            a, b = getattr(got, f.name), getattr(want, f.name)
            if isinstance(a, str):
                assert a == b, f.name
            else:
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-10, err_msg=f.name)  # 0.1 nm
    # the written-out geometry gives the synthesized linkage's lever kinematics
    theta = np.linspace(0.0, 2 * np.pi, 721)
    for got, want in zip(linkage.flap_angles(theta), synth.flap_angles(theta)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    for got, want in zip(linkage.flap_transmission_ratio(theta), synth.flap_transmission_ratio(theta)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_round_trip_is_exact(tmp_path, custom):
    for v in (default_vehicle(), load_vehicle(custom),
              load_vehicle(custom).replace(flywheel=Flywheel(inertia_kg_m2=3.3e-9),
                                           startup=dict(mode="rest", ramp_s=0.75),
                                           linkage=dict(right_coupler_m=0.0401, left_coupler_m=0.0401,
                                                        right_crank_phase_rad=1.0 / 3.0))):
        p = save_vehicle(v, tmp_path / "v.toml")
        back = load_vehicle(p)
        assert back == v
        assert vehicle_to_toml(back) == vehicle_to_toml(v)
        assert back.keys_from_file == frozenset(f"{s}.{k}" for s, t in back.to_dict().items()
                                                if isinstance(t, dict) for k in t)


def test_partial_file_takes_the_defaults(custom):
    v = load_vehicle(custom)
    d = default_vehicle()
    assert v.name == "custom"
    assert v.wing.span_m == pytest.approx(0.15) and v.wing.chord_m == d.wing.chord_m
    assert v.springs == d.springs and v.linkage == d.linkage
    assert v.startup.mode == "ramp" and v.startup.ramp_s == 1.0
    assert vehicle_from_dict({"startup": {"mode": "ramp"}}).startup.ramp_s == d.startup.ramp_s
    assert "wing.span_m" in v.keys_from_file and "wing.chord_m" not in v.keys_from_file
    motor = v.parts().motor
    kp00 = load_motor("kp00")
    assert motor.voltage_V == pytest.approx(3.1)
    assert motor.battery_resistance_ohm == pytest.approx(0.2)
    assert motor.total_resistance_ohm == pytest.approx(kp00.resistance_ohm + 0.2)
    assert motor.gear_ratio == 24 and motor.intermediate_ratio == kp00.intermediate_ratio  # the output stage kept
    # one linkage key: the others are the default vehicle's
    one = vehicle_from_dict({"linkage": {"right_coupler_m": "40 mm"}})
    assert one.linkage.right_coupler_m == pytest.approx(0.04)
    assert one.linkage.left_coupler_m == d.linkage.left_coupler_m


def test_load_design_of_a_vehicle_file_is_its_wing(custom, tmp_path):
    d = load_design(custom)
    assert d == load_vehicle(custom).design
    assert d.wing.span_m == pytest.approx(0.15)
    assert d.keys_from_file == frozenset({"wing.span_m"})
    p = tmp_path / "motor_only.toml"
    p.write_text('[motor]\npreset = "kp00"\n')
    assert dataclasses.replace(load_design(p), name="x") == dataclasses.replace(default_design(), name="x")


def test_flywheel_disc_against_the_hand_formula():
    r, t = 0.010, 0.002
    fw = Flywheel(radius_m=r, thickness_m=t, material="steel")
    mass = 7850.0 * math.pi * r ** 2 * t  # steel 7850 kg/m^3, solid disc
    assert fw.mass_kg == pytest.approx(4.932300e-3, rel=1e-6)
    assert fw.mass_kg == pytest.approx(mass, rel=1e-14)
    # I = integral of r^2 dm over thin rings dm = rho t 2 pi r dr: m r^2 / 2
    ring_sum, _ = quad(lambda x: x ** 2 * 7850.0 * t * 2 * math.pi * x, 0.0, r, epsabs=0, epsrel=1e-13)
    assert fw.inertia == pytest.approx(ring_sum, rel=1e-12)
    assert fw.inertia == pytest.approx(2.466150e-7, rel=1e-6)
    dense = Flywheel(radius_m=r, thickness_m=t, material="tungsten")
    assert dense.inertia / fw.inertia == pytest.approx(19250.0 / 7850.0)
    assert set(FLYWHEEL_MATERIALS) >= {"steel", "brass", "tungsten"}
    assert Flywheel(inertia_kg_m2=1e-9).inertia == 1e-9 and math.isnan(Flywheel(inertia_kg_m2=1e-9).mass_kg)
    assert Flywheel().inertia == 0.0 and Flywheel().mass_kg == 0.0


BAD = [
    ('[flywheel]\ninertia_kg_m2 = 1e-9\nradius_m = "5 mm"\n', "flywheel.radius_m", "not both"),
    ('[flywheel]\nradius_m = "5 mm"\nmaterial = "steel"\n', "flywheel.thickness_m", "missing"),
    ('[flywheel]\nradius_m = "5 mm"\nthickness_m = "1 mm"\nmaterial = "gold"\n', "flywheel.material", "tungsten"),
    ('[flywheel]\ninertia_kg_m2 = -1e-9\n', "flywheel.inertia_kg_m2", "allowed"),
    ('[supply]\nvoltage_V = "-3 V"\n', "supply.voltage_V", "allowed"),
    ('[supply]\nseries_resistance_ohm = "2 m"\n', "supply.series_resistance_ohm", "ohm"),
    ('[motor]\npreset = "kp99"\n', "motor.preset", "kp00"),
    ('[motor]\ngear_ratio = 0\n', "motor.gear_ratio", "allowed"),
    ('[motor]\nvoltage_V = 3\n', "motor.voltage_V", "unknown key"),
    ('[startup]\nmode = "fast"\n', "startup.mode", "'rest'"),
    ('[startup]\nramp_s = "0 s"\n', "startup.ramp_s", "allowed"),
    ('[startup]\nramp_s = "2 mm"\n', "startup.ramp_s", "s"),
    ('[startup]\nramp_revolutions = 200\n', "startup.ramp_revolutions", "unknown key"),
    ('[startup]\nmode = "resonant"\n', "startup.mode", "solver seed"),
    ('[linkage]\nright_crank_m = "30 mm"\n', "linkage.right_crank_m", "crank-rocker"),
    ('[linkage]\nleft_branch = "sideways"\n', "linkage.left_branch", "'crossed'"),
    ('[linkage]\nleft_crank_pivot_x_m = "1 mm"\n', "linkage.left_crank_pivot_x_m", "coincide"),
    ('[linkage]\nright_rocker_pivot_x_m = "0 mm"\nright_rocker_pivot_y_m = "0 mm"\n',
     "linkage.right_rocker_pivot_x_m", "coincides"),
    ('[cargo]\nvoltage_V = 3\n', "cargo", "allowed: name, environment"),
    ('name = "only a name"\n', "names no vehicle key", "vehicle export"),
]


@pytest.mark.parametrize("text, key, words", BAD, ids=[b[1] for b in BAD])
def test_bad_values_get_one_line_naming_the_key(tmp_path, capsys, text, key, words):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    assert main(["vehicle", "validate", str(p)]) == 2
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("flapmech: error: ")
    assert str(p) in lines[0] and key in lines[0] and words in lines[0], lines[0]
    assert cap.out == ""
    with pytest.raises(InputError):
        load_vehicle(p)


def test_cli_show_export_validate(tmp_path, capsys, custom):
    out = tmp_path / "exported.toml"
    assert main(["vehicle", "export", "--out", str(out)]) == 0
    assert load_vehicle(out) == default_vehicle()
    assert main(["vehicle", "export", str(custom)]) == 0
    assert capsys.readouterr().out == vehicle_to_toml(load_vehicle(custom))
    assert main(["vehicle", "validate", str(custom)]) == 0
    assert capsys.readouterr().out.strip() == f"{custom}: valid vehicle 'custom'"
    assert main(["vehicle", "show", str(custom), "--json"]) == 0
    cap = capsys.readouterr()
    shown = json.loads(cap.out)
    assert "gives 10 of" in cap.err
    assert shown["keys_from_file"] == sorted(load_vehicle(custom).keys_from_file)
    assert shown["derived"]["flywheel_mass_kg"] == pytest.approx(8500.0 * math.pi * 0.005 ** 2 * 0.002)
    assert shown["derived"]["linkage_amplitude_deg"] == pytest.approx(30.0, abs=1e-6)
    assert set(shown["vehicle"]) >= set(SECTIONS)
    assert main(["vehicle", "show"]) == 0
    assert "linkage.right_coupler_m" in capsys.readouterr().out


def test_motor_file_is_found_beside_the_vehicle_file(tmp_path, monkeypatch):
    kp00 = load_motor("kp00")
    folder = tmp_path / "airframe"
    folder.mkdir()
    lines = [f"{f.name} = {getattr(kp00, f.name)!r}" for f in dataclasses.fields(kp00)
             if f.name not in ("name", "current_limit_A")]
    (folder / "mymotor.toml").write_text("\n".join(lines).replace("voltage_V = 3.3", "voltage_V = 3.7") + "\n")
    (folder / "v.toml").write_text('[motor]\npreset = "mymotor.toml"\n')
    monkeypatch.chdir(tmp_path)
    motor = load_vehicle("airframe/v.toml").parts().motor
    assert motor.voltage_V == 3.7 and motor.name == "mymotor"


@pytest.fixture(scope="module")
def drivetrain_pair(custom):
    """`flapmech drivetrain VEHICLE --json` and drivetrain_steady_state on the vehicle's parts (one solve each)."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["drivetrain", str(custom), "--json"]) == 0
    v = load_vehicle(custom)
    direct = flapmech.drivetrain_steady_state(v.parts(), start=Ramp(v.startup.ramp_s))
    return json.loads(buf.getvalue()), direct


def test_drivetrain_cli_on_a_vehicle_is_the_steady_state_of_its_parts(drivetrain_pair, custom):
    payload, direct = drivetrain_pair
    assert direct.converged and payload["converged"]
    assert payload["total_lift_N"] == pytest.approx(direct.total_lift_N, rel=0, abs=1e-9)
    assert payload["mean_crank_speed_hz"] == pytest.approx(direct.mean_crank_speed_hz, rel=1e-12)
    assert payload["flywheel_inertia_kg_m2"] == pytest.approx(load_vehicle(custom).flywheel_inertia_kg_m2, rel=1e-15)
    assert payload["design"] == "custom" and payload["vehicle"] == str(custom)


def test_drivetrain_options_with_a_vehicle(custom, capsys, drivetrain_pair):
    assert main(["drivetrain", str(custom), "--motor", "kp00"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "--motor" in err[0] and "vehicle file" in err[0]
    # --flywheel replaces the vehicle's; the rest of the vehicle (its supply, gear ratio) stays
    assert main(["drivetrain", str(custom), "--json", "--flywheel", "0"]) == 0
    bare = json.loads(capsys.readouterr().out)
    v = load_vehicle(custom)
    direct = flapmech.drivetrain_steady_state(v.parts()._replace(flywheel_inertia_kg_m2=0.0), start=vehicle_start(v))
    assert bare["flywheel_inertia_kg_m2"] == 0.0
    assert bare["total_lift_N"] == pytest.approx(direct.total_lift_N, rel=0, abs=1e-9)
    assert bare["speed_ripple"] > 2 * drivetrain_pair[0]["speed_ripple"]  # the flywheel smoothed the crank


def test_vehicle_method_is_the_steady_state_of_its_parts(custom, drivetrain_pair):
    res = drivetrain_steady_state(load_vehicle(custom))
    assert res.total_lift_N == pytest.approx(drivetrain_pair[1].total_lift_N, rel=0, abs=1e-12)


def test_steady_on_a_vehicle_file_uses_its_wing(custom, tmp_path, capsys):
    wing_only = save_design(load_vehicle(custom).design, tmp_path / "wing.toml")
    results = []
    for path in (custom, wing_only):
        assert main(["steady", str(path), "--json"]) == 0
        results.append(json.loads(capsys.readouterr().out))
    assert results[0] == results[1]
    default_lift = flapmech.steady_state(default_design()).mean_lift_N
    assert results[0]["mean_lift_N"] != pytest.approx(default_lift, rel=1e-6)  # the 150 mm wing, not the default


def test_resonant_is_refused_as_a_way_to_switch_a_vehicle_on():
    with pytest.raises(InputError, match="--start resonant") as err:
        default_vehicle().replace(startup=dict(mode="resonant"))
    assert "\n" not in str(err.value)
    with pytest.raises(InputError, match="startup.mode"):
        vehicle_from_dict({"startup": {"mode": "resonant"}})


@pytest.fixture(scope="module")
def on_the_cell(custom):
    """`flapmech drivetrain VEHICLE --state-of-charge 0.5 --json` of the custom vehicle."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["drivetrain", str(custom), "--state-of-charge", "0.5", "--json"]) == 0
    return json.loads(buf.getvalue())


def test_drivetrain_json_on_the_cell_says_how_it_was_switched_on_and_whether_it_flies(custom, on_the_cell):
    from flapmech.vehicle import cell_supply

    v = load_vehicle(custom)
    d = on_the_cell
    assert d["startup"] == {"mode": "ramp", "ramp_s": 1.0} and d["start"] == "ramp"
    assert d["state_of_charge"] == 0.5 and d["throttle"] == 1.0
    # the motor sees the cell's open-circuit voltage at full throttle behind R_m + R_i + R_on + wiring
    b = v.battery
    assert d["drive"]["voltage_V"] == pytest.approx(b.open_circuit_voltage_V(0.5), rel=1e-12)
    assert d["open_circuit_voltage_V"] == pytest.approx(b.open_circuit_voltage_V(0.5), rel=1e-12)
    kp00 = load_motor("kp00")
    assert d["drive"]["resistance_ohm"] == pytest.approx(
        kp00.resistance_ohm + b.internal_resistance_ohm + v.driver.on_resistance_ohm + 0.2, rel=1e-12)
    assert cell_supply(v, 0.5).voltage_V == pytest.approx(d["drive"]["voltage_V"], rel=1e-15)
    # lift / weight from the JSON's own numbers, and the weight from its parts: the cell, the brass
    # disc (rho pi r^2 t) and the mission's motor, gearbox and control are lines of it
    assert d["lift_to_weight"] == pytest.approx(d["total_lift_N"] / d["vehicle_weight_N"], rel=1e-12)
    assert d["flies"] == (d["lift_to_weight"] > 1.0 and d["stable"])
    assert d["verdict"].startswith("flies" if d["flies"] else "does not fly")
    from flapmech.cli.vehicle_cmd import built_budget
    from flapmech.optimize.mission import default_mission

    budget = built_budget(v, drivetrain_steady_state(v.parts_at(0.5), start=vehicle_start(v, 1.0)))
    lines = {i.part: i.mass_kg for i in budget.items}
    assert lines["battery"] == b.mass_kg
    assert lines["flywheel"] == pytest.approx(8500.0 * math.pi * 0.005 ** 2 * 0.002, rel=1e-12)
    m = default_mission().vehicle
    assert (lines["motor"], lines["gearbox"], lines["control"]) == (m.motor_mass_kg, m.gearbox_mass_kg,
                                                                   m.control_mass_kg)
    assert d["vehicle_weight_N"] == pytest.approx(math.fsum(lines.values()) * v.environment.gravity_m_s2, rel=1e-12)


def test_drivetrain_json_on_the_bench_supply_also_weighs_the_vehicle(drivetrain_pair):
    payload, direct = drivetrain_pair
    assert payload["startup"] == {"mode": "ramp", "ramp_s": 1.0}
    assert "state_of_charge" not in payload
    assert payload["lift_to_weight"] == pytest.approx(payload["total_lift_N"] / payload["vehicle_weight_N"],
                                                      rel=1e-12)


def test_vehicle_show_prints_units_the_built_weight_and_a_verdict(custom, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # one table row a line
    assert main(["vehicle", "show", str(custom), "--json"]) == 0
    fly = json.loads(capsys.readouterr().out)["does_it_fly"]
    assert fly["startup"] == {"mode": "ramp", "ramp_s": 1.0}
    parts = {i["part"]: i["mass_kg"] for i in fly["mass_budget"]}
    assert {"battery", "flywheel", "motor", "wing spar"} <= set(parts)
    assert fly["vehicle_weight_N"] == pytest.approx(math.fsum(parts.values()) * 9.81, rel=1e-12)
    assert fly["lift_to_weight"] == pytest.approx(fly["total_lift_N"] / fly["vehicle_weight_N"], rel=1e-12)
    assert main(["vehicle", "show", str(custom)]) == 0
    out = capsys.readouterr().out
    rows = {line.split("│")[1].strip(): line.split("│")[2].strip() for line in out.splitlines()
            if line.count("│") >= 4}
    assert rows["wing.span_m"] == "150 mm"
    assert rows["supply.voltage_V"] == "3.1 V" and rows["supply.series_resistance_ohm"] == "0.2 ohm"
    assert rows["flywheel.radius_m"] == "5 mm" and rows["startup.ramp_s"] == "1 s"
    assert rows["battery.mass_kg"].endswith(" g") and rows["linkage.right_crank_phase_rad"].endswith(" deg")
    assert rows["built weight"].endswith(" gf") and " N = " in rows["built weight"]
    verdict = out.strip().splitlines()[-1]
    assert verdict.startswith("custom: flies" if fly["flies"] else "custom: does not fly"), verdict


def test_a_throttle_alone_flies_on_a_full_cell(custom, capsys):
    from flapmech.vehicle import cell_supply

    v = load_vehicle(custom)
    assert main(["drivetrain", str(custom), "--throttle", "0.9", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["state_of_charge"] == 1.0 and d["throttle"] == 0.9 and d["start"] == "ramp"
    assert d["drive"]["voltage_V"] == pytest.approx(0.9 * v.battery.open_circuit_voltage_V(1.0), rel=1e-12)
    assert d["drive"]["resistance_ohm"] == pytest.approx(
        load_motor("kp00").resistance_ohm + cell_supply(v, 1.0, 0.9).series_resistance_ohm, rel=1e-12)
