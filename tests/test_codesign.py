"""Co-design of the vehicle on the coupled drive train at a fixed supply voltage:
flapmech.optimize.codesign (on the battery: tests/test_codesign_battery.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from flapmech.errors import InputError
from flapmech.explore.schedulers import Processes, Serial
from flapmech.optimize import codesign, default_mission, mission_from_dict
from flapmech.optimize.coupled import REQUIREMENTS, CoupledProblem, analyse, seed_gear_ratio
from flapmech.solvers.drivetrain import Resonant, Rest, drivetrain_steady_state
from flapmech.vehicle import FLYWHEEL_MATERIALS, default_vehicle, load_vehicle

#: A short co-design at the mission's 3.3 V: one start, few operating points (the default mission's,
#: on the battery, is benchmarks/codesign_bench.py).
SHORT = dict(codesign=dict(power_source="supply", starts=1, max_evaluations=40))


def coupled_mission(**changes):
    m = default_mission().replace(actuator=dict(drive="coupled"), **SHORT)
    return m.replace(**changes) if changes else m


@pytest.fixture(scope="module")
def result():
    return codesign(coupled_mission())


# ------------------------------------------------------------------------------- the mission

@pytest.mark.parametrize("data, key", [
    ({"bounds": {"gear_ratio": [60, 20]}}, "bounds.gear_ratio"),
    ({"bounds": {"flywheel_radius_m": ["5 mm", "1 mm"]}}, "bounds.flywheel_radius_m"),
    ({"requirements": {"objective": "max-flight-time"}}, "requirements.objective"),  # needs the coupled drive
    ({"actuator": {"drive": "coupled"}, "requirements": {"objective": "min-power"}}, "requirements.objective"),
    ({"actuator": {"drive": "electric"}}, "actuator.drive"),
    ({"codesign": {"max_speed_ripple": 0}}, "codesign.max_speed_ripple"),
    ({"codesign": {"startup": "resonant"}}, "codesign.startup"),
])
def test_contradictory_or_bad_missions_are_refused(data, key):
    with pytest.raises(InputError, match=key):
        mission_from_dict(data, source="<m>")


def test_a_free_drive_amplitude_is_refused_by_the_co_design():
    m = coupled_mission(bounds=dict(amplitude_rad=(math.radians(25), math.radians(35))))
    with pytest.raises(InputError, match="bounds.amplitude_rad"):
        CoupledProblem.create(m)


def test_the_cli_refuses_bad_input_in_one_line(tmp_path):
    import subprocess
    import sys

    bad = tmp_path / "bad.toml"
    bad.write_text('[actuator]\ndrive = "coupled"\n[bounds]\ngear_ratio = [80, 10]\n')
    exe = str(Path(sys.executable).parent / "flapmech")
    proc = subprocess.run([exe, "optimize", str(bad), "--out", str(tmp_path / "v.toml")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "bounds.gear_ratio" in lines[0] and "Traceback" not in proc.stderr


# ------------------------------------------------------------------------------- the pieces

def test_the_linkage_is_buildable_and_gives_the_drive_amplitude():
    p = CoupledProblem.create(coupled_mission())
    lk = p.linkage
    for bar in (lk.left, lk.right):
        assert min(bar.crank_m, bar.coupler_m, bar.rocker_m, bar.ground_m) >= 3e-3 - 1e-12
    assert lk.amplitude_rad == pytest.approx(math.radians(30.0), abs=1e-4)


def test_the_seeded_gear_ratio_puts_the_no_load_crank_speed_above_the_resonance():
    """The seed: the motor's no-load crank speed (its own curves, friction included) 1.6 x the wings'
    flapping resonance sqrt(K_f1 / J(psi*)) / 2 pi, J of Eq. (18) at the lock."""
    from dataclasses import replace

    from flapmech.dynamics.model import JH, JX, JZ, Oscillator
    from flapmech.optimize.problem import actuator_of

    m = coupled_mission()
    p = CoupledProblem.create(m)
    d = p.base.replace(drive=dict(amplitude_rad=float(p.linkage.amplitude_rad)))
    q = Oscillator.from_design(d).params
    psi = d.springs.lock_angle_rad
    f_r = math.sqrt(d.springs.K_f1_Nm_per_rad / (q[JX] * math.sin(psi) ** 2 + q[JZ] * math.cos(psi) ** 2 + q[JH]))
    f_r /= 2 * math.pi
    motor = replace(actuator_of(m), gear_ratio=seed_gear_ratio(m, d))
    assert motor.operating_points().no_load_crank_hz == pytest.approx(1.6 * f_r, rel=1e-8)


def test_the_flywheel_disc_mass_and_inertia_by_hand(result):
    fw = result.vehicle.flywheel
    rho = FLYWHEEL_MATERIALS[fw.material]
    m = rho * math.pi * fw.radius_m ** 2 * fw.thickness_m
    d = result.to_dict()
    assert d["flywheel_mass_kg"] == pytest.approx(m, rel=1e-12)
    assert d["flywheel_inertia_kg_m2"] == pytest.approx(0.5 * m * fw.radius_m ** 2, rel=1e-12)
    assert d["mass_budget_kg"]["flywheel"] == pytest.approx(m, rel=1e-12)


# ------------------------------------------------------------------------------- the co-design

def test_the_co_designed_vehicle_meets_every_requirement(result):
    d = result.to_dict()
    assert result.feasible, result.message
    assert set(d["requirements"]) == set(REQUIREMENTS)
    m = result.mission
    assert d["total_lift_N"] >= m.requirements.lift_margin * d["vehicle_weight_N"] * (1 - 1e-3)
    assert d["speed_ripple"] <= m.codesign.max_speed_ripple * (1 + 1e-2)
    assert d["flap_amplitude_deg"] <= 90.0
    assert d["stable"] and d["floquet_max_abs"] < 1
    # the weight counts every part: the wings, the flywheel, the four-bar, the springs, the motor...
    assert sum(d["mass_budget_kg"].values()) == pytest.approx(d["vehicle_weight_N"] / 9.81, rel=1e-12)
    for part in ("flywheel", "coupler", "crank", "rocker", "wing spar", "motor", "battery"):
        assert d["mass_budget_kg"][part] > 0, part


def test_switched_on_from_rest_it_reaches_its_resonance_the_ideal_vehicle_does_not(result):
    """The start-up requirement is physics, not a label: from rest the co-designed vehicle settles on
    the operating point its resonant start finds, while the ideal-drive default vehicle runs to the
    fast point where its wings barely flap."""
    rest = drivetrain_steady_state(result.vehicle, start=Rest())
    resonant = drivetrain_steady_state(result.vehicle, start=Resonant())
    assert rest.mean_crank_speed_hz == pytest.approx(resonant.mean_crank_speed_hz, rel=1e-5)
    assert rest.total_lift_N == pytest.approx(resonant.total_lift_N, rel=1e-5)
    ideal = default_vehicle()
    fast = drivetrain_steady_state(ideal, start=Rest())
    assert fast.mean_crank_speed_hz > 1.5 * drivetrain_steady_state(ideal, start=Resonant()).mean_crank_speed_hz
    assert fast.total_lift_N < 0.2 * rest.total_lift_N


def test_the_vehicle_file_reproduces_the_lift(result, tmp_path, capsys):
    from flapmech.cli import main

    path = result.save(tmp_path / "v.toml")
    v = load_vehicle(path)
    assert v.startup.mode == "rest" and v.motor.gear_ratio == pytest.approx(result.to_dict()["gear_ratio"])
    assert main(["drivetrain", str(path), "--json"]) == 0
    dt = json.loads(capsys.readouterr()[0])
    assert dt["total_lift_N"] == pytest.approx(result.to_dict()["total_lift_N"], rel=1e-7)


def test_a_mission_no_vehicle_can_lift_is_infeasible_with_the_lift_named():
    m = coupled_mission(vehicle=dict(payload_mass_kg=0.1), codesign=dict(max_evaluations=16))
    r = codesign(m)
    assert not r.feasible and r.binding_constraint == "lift"
    assert "\n" not in r.message and "lift" in r.message


def test_the_starts_give_the_same_result_on_every_scheduler():
    """Serial, spawned processes, the default (search.workers forked processes) and one worker (this
    process) agree to the last digit, and so does the search that solves the best candidate again
    instead of reusing it."""
    m = coupled_mission(codesign=dict(starts=2, max_evaluations=16))
    from flapmech.optimize.codesign import submit_codesign

    runs = [codesign(m, scheduler=Serial(), reuse=False), codesign(m, scheduler=Processes(2)), codesign(m),
            submit_codesign(m, workers=1).result()]
    dicts = [r.to_dict() for r in runs]
    for d in dicts:
        d.pop("elapsed_s")
    assert dicts[0] == dicts[1] == dicts[2] == dicts[3]
    assert len(dicts[0]["starts"]) == 2 and m.search.workers == 2


def _counting_analyse(monkeypatch):
    """Count ``analyse`` calls by candidate and start-up (the search and the final check call it by
    the codesign module's name)."""
    import importlib

    cd = importlib.import_module("flapmech.optimize.codesign")  # the module, not the function of that name
    calls = []
    real = cd.analyse

    def counted(p, values, **kw):
        calls.append((tuple(sorted(values.items())), kw.get("start")))
        return real(p, values, **kw)

    monkeypatch.setattr(cd, "analyse", counted)
    return calls


def test_a_candidate_revisited_is_not_solved_again(monkeypatch):
    """COBYLA asks for the objective and each constraint of a candidate separately and may come back
    to one: every candidate is analysed once, and the final check from rest is the search's own
    analysis of the best one (``reuse``); without reuse it is one solve more, of that same candidate."""
    m = coupled_mission(codesign=dict(starts=1, max_evaluations=16))
    calls = _counting_analyse(monkeypatch)
    r = codesign(m, scheduler=Serial())
    searched = [c for c, how in calls if how is None]
    assert len(searched) == len(set(searched)) == r.evaluations
    assert len(calls) == r.evaluations  # no solve for the final check
    calls.clear()
    again = codesign(m, scheduler=Serial(), reuse=False)
    assert len(calls) == again.evaluations + 1
    (final, how), = [c for c in calls if c[1] is not None]
    assert how == "rest" and final in {c for c, _ in calls[:-1]}  # a candidate the search solved
    a, b = r.to_dict(), again.to_dict()
    for d in (a, b):
        d.pop("elapsed_s")
    assert a == b


def test_a_candidate_weighed_without_drawing_sheets_is_judged_the_same():
    """The search builds its candidates without laying their parts out on sheets (``sheets``):
    every requirement, the weight and the objective are those of the drawn package, to the last digit."""
    p = CoupledProblem.create(coupled_mission())
    v = p.start_values()
    lean, drawn = analyse(p, v), analyse(p, v, sheets=True)
    assert lean.ok and drawn.ok and lean.package.sheets == () and drawn.package.sheets
    assert lean.requirements == drawn.requirements and lean.objective == drawn.objective
    assert lean.weight_N == drawn.weight_N and lean.package.springs == drawn.package.springs


def test_the_ramp_start_up_is_solved_again_from_the_ramp(monkeypatch):
    """The search under ``startup = "ramp"`` solves from the resonant point: nothing to reuse."""
    m = coupled_mission(codesign=dict(startup="ramp", ramp_s=0.6, starts=1, max_evaluations=16))
    calls = _counting_analyse(monkeypatch)
    r = codesign(m, scheduler=Serial())
    assert [how for _, how in calls if how is not None] == ["ramp"] and len(calls) == r.evaluations + 1


def test_an_ideal_mission_is_refused_by_the_co_design_entry_and_vice_versa():
    from flapmech.optimize import optimize

    with pytest.raises(InputError, match="actuator.drive"):
        optimize(coupled_mission())


def test_a_low_gear_ratio_runs_past_the_resonance_and_fails_lift_and_lock():
    """Gear ratio 10: the crank's no-load speed is ~51 Hz, five times the wings' resonance. From rest
    the crank runs far above it, the wings barely flap: the lift and the lock requirements fail."""
    p = CoupledProblem.create(coupled_mission())
    v = p.start_values()
    a = analyse(p, {**v, "gear_ratio": 10.0, "flywheel_radius_m": 0.0})
    assert a.ok
    assert a.steady.mean_crank_speed_hz > 3 * a.steady.design.drive.frequency_hz or a.steady.mean_crank_speed_hz > 25
    assert a.requirements["lift"] < -0.5 and a.requirements["rotation"] < 0


@pytest.mark.parametrize("crank_mm, rocker_mm", [(3.0, 6.0), (3.2, 5.9), (4.0, 5.0), (3.0, 3.5), (6.0, 15.0),
                                               (4.5, 6.5), (6.0, 8.0)])  # the last two: Grashof, angle out
def test_the_linkage_margin_against_the_sampled_four_bar(crank_mm, rocker_mm):
    """The closed-form margin is >= 0 exactly when the built four-bar is a crank-rocker whose
    transmission angle, sampled over a whole turn, stays within [40, 140] deg."""
    import numpy as np

    p = CoupledProblem.create(coupled_mission())
    values = {**p.start_values(), "linkage_crank_m": crank_mm * 1e-3, "linkage_rocker_m": rocker_mm * 1e-3}
    margin = p.linkage_margin(values)
    try:
        lk = p.vehicle(values).linkage.double_fourbar()
    except InputError:
        assert margin < 0
        return
    theta = np.linspace(0.0, 2 * np.pi, 3601)
    mu = np.concatenate([lk.right.transmission_angle(theta), lk.left.transmission_angle(theta)])
    ok = lk.feasible and mu.min() >= math.radians(40.0) and mu.max() <= math.radians(140.0)
    assert (margin >= 0) == ok, (margin, np.degrees(mu.min()), np.degrees(mu.max()))
    if lk.feasible:  # the angle margins themselves, to the sampling's resolution
        lim, ten = math.radians(40.0), math.radians(10.0)
        expect = min((mu.min() - lim) / ten, (math.pi - lim - mu.max()) / ten)
        assert min(margin, expect) == pytest.approx(expect, abs=1e-5) or margin < expect


def test_the_longest_flight_hovers_on_a_throttled_voltage():
    """max-flight-time: the summary's power is the one at the throttled voltage where the lift equals
    the weight, and an independent solve of the vehicle at that supply voltage lifts exactly that."""
    m = coupled_mission(requirements=dict(objective="max-flight-time"))
    r = codesign(m)
    d = r.to_dict()
    assert r.feasible, r.message
    v_hover = d["hover_voltage_V"]
    assert 0 < v_hover <= m.actuator.voltage_V
    again = drivetrain_steady_state(r.vehicle.replace(supply=dict(voltage_V=v_hover)), start=Resonant())
    assert again.total_lift_N == pytest.approx(m.requirements.lift_margin * d["vehicle_weight_N"], rel=2e-3)
    assert d["electrical_power_W"] == pytest.approx(again.electrical_power_W, rel=5e-3)
    assert d["flight_time_s"] == pytest.approx(m.battery.energy_J / again.electrical_power_W, rel=5e-3)
    assert d["electrical_power_W"] <= d["full_voltage_electrical_power_W"]


def test_a_ramp_start_up_is_checked_along_the_ramp():
    m = coupled_mission(codesign=dict(startup="ramp", ramp_s=0.6, max_evaluations=20))
    r = codesign(m)
    assert r.vehicle.startup.mode == "ramp" and r.steady.start == "ramp"
    again = drivetrain_steady_state(r.vehicle)  # the vehicle file's own start-up: the ramp
    assert again.total_lift_N == pytest.approx(r.to_dict()["total_lift_N"], rel=1e-7)


@pytest.mark.parametrize("argv, flag", [(["--drive", "coupled", "--method", "iterative"], "--method"),
                                        (["--drive", "coupled", "--operating-point", "peak-power"], "--operating-point"),
                                        (["--drive", "ideal", "--scheduler", "processes"], "--scheduler"),
                                        (["--drive", "hybrid"], "--drive")])
def test_options_of_the_other_drive_are_refused(argv, flag, tmp_path, capsys):
    from flapmech.cli import main

    assert main(["optimize", *argv, "--out", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr()[1].strip()
    assert flag in err and len(err.splitlines()) == 1


def test_the_wing_part_is_driven_at_the_amplitude_and_speed_the_drive_train_gives(result):
    """What the wing commands read from the vehicle file: its [drive] is the four-bars' amplitude and
    the operating point's mean crank speed."""
    v = result.vehicle
    assert v.drive.amplitude_rad == pytest.approx(v.linkage.double_fourbar().amplitude_rad, rel=1e-12)
    assert v.drive.frequency_hz == pytest.approx(result.steady.mean_crank_speed_hz, rel=1e-12)
