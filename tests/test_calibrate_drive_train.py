"""Calibration of a vehicle to a bench test (flapmech/calibrate/drive_train.py): rows at supply
voltages are fitted on the drive train's steady states; a synthetic round trip recovers a motor
constant and a spring within their intervals; motor constants set in [motor] reach the dynamics
as the DC-motor equations say; bench files are validated in one line."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from flapmech.calibrate import calibrate, load_measurements, measurements_at_voltages, predict_drive_train
from flapmech.calibrate.drive_train import DriveTrainModel
from flapmech.solvers.drivetrain import DriveTrainShooting, Rest, drivetrain_steady_state
from flapmech.vehicle import default_vehicle, load_vehicle

KEYS = ("motor.resistance_ohm", "springs.K_r1_Nm_per_rad")
QUANTITIES = ("frequency_hz", "flap_amplitude_deg", "rotation_max_deg", "total_lift_N", "electrical_power_W")
NOISE = {"frequency_hz": 0.02, "flap_amplitude_deg": 0.3, "rotation_max_deg": 0.3, "total_lift_N": 0.002,
         "electrical_power_W": 0.02}
#: Below the default vehicle's jump to its fast operating point (near 3.1 V): one orbit per voltage.
VOLTAGES = np.array([2.3, 2.4, 2.5, 2.6, 2.7, 2.8])


@pytest.fixture(scope="module")
def vehicle():
    """The default vehicle on 6 blade elements (fast; the fit does not depend on the resolution)."""
    return default_vehicle().replace(aero=dict(n_strips=6))


def bench(vehicle, values, rng, voltages=VOLTAGES):
    """Measurements made by flapmech's drive train of ``vehicle`` with ``KEYS`` at ``values``,
    each solved afresh from rest (no warm start shared with the fit), plus Gaussian noise."""
    v = vehicle.replace(motor=dict(resistance_ohm=values[0]), springs=dict(K_r1_Nm_per_rad=values[1]))
    exact = {q: [] for q in QUANTITIES}
    for volts in voltages:
        ss = drivetrain_steady_state(v.replace(supply=dict(voltage_V=float(volts))), start=Rest())
        assert ss.converged and ss.stable
        for q in QUANTITIES:
            exact[q].append(predict_drive_train(ss, q))
    noisy = {q: np.asarray(exact[q]) + rng.normal(0.0, NOISE[q], voltages.size) for q in QUANTITIES}
    return measurements_at_voltages(voltages, noisy, {q: np.full(voltages.size, NOISE[q]) for q in QUANTITIES})


@pytest.mark.parametrize("seed, factors", [(0, (1.10, 0.90)), (1, (0.92, 1.08))])
def test_a_bench_round_trip_recovers_the_motor_resistance_and_the_spring(vehicle, seed, factors):
    rng = np.random.default_rng(seed)
    start = np.array([vehicle.motor_gearbox().resistance_ohm, vehicle.springs.K_r1_Nm_per_rad])
    true = start * np.asarray(factors)
    data = bench(vehicle, true, rng)
    cal = calibrate(vehicle, data, KEYS)
    assert cal.converged, cal.message
    assert cal.identifiable.all(), cal.message
    # the motor key unset in the vehicle starts at the preset's value
    assert cal.start[0] == pytest.approx(1.635722)
    assert np.all((cal.ci95_low <= true) & (true <= cal.ci95_high)), (cal.ci95_low, true, cal.ci95_high)
    # the fit explains the data down to the noise, from a start the crank speed alone refutes
    for q, rms in cal.residual_rms.items():
        assert rms < min(2.5 * NOISE[q], cal.residual_rms_start[q]), (q, rms, cal.residual_rms_start[q])
    assert cal.residual_rms_start["frequency_hz"] > 5 * NOISE["frequency_hz"]
    assert 0.2 < cal.reduced_chi_square < 3.0
    assert cal.points_used == VOLTAGES.size and cal.values_used == len(QUANTITIES) * VOLTAGES.size
    # one steady state per row per evaluation, and a few more (lost warm starts, the restarts' fresh solves)
    assert VOLTAGES.size * cal.evaluations <= cal.steady_solves < 2 * VOLTAGES.size * cal.evaluations
    np.testing.assert_array_equal(cal.supply_voltage_V, VOLTAGES)
    assert np.allclose(cal.frequency_hz, cal.predicted["frequency_hz"])
    # exported and drawn along the supply voltage
    ds = cal.to_xarray()
    assert list(ds.coords) == ["supply_voltage_V"] and ds["frequency_hz_predicted"].dims == ("supply_voltage_V",)
    json.dumps(cal.to_dict())
    fig = cal.plot()
    assert len(fig.axes) >= 4 and fig.axes[len(QUANTITIES) - 1].get_xlabel() == "supply voltage (V)"


def test_the_calibrated_vehicle_file_reproduces_the_fitted_predictions(vehicle, tmp_path):
    """The command writes a vehicle whose [motor] sets the fitted constant; loaded back and solved
    afresh from rest at a measured voltage it gives what the fit predicted there."""
    rng = np.random.default_rng(4)
    true = np.array([1.635722 * 1.1, vehicle.springs.K_r1_Nm_per_rad])
    data = bench(vehicle, true, rng, VOLTAGES[::2])
    src = tmp_path / "vehicle.toml"
    vehicle.save(src)
    csv = tmp_path / "bench.csv"
    header = "supply_voltage_V," + ",".join(f"{q},{q}_std" for q in QUANTITIES)
    rows = [header] + [f"{v:g}," + ",".join(f"{data.values[q][i]:.9g},{NOISE[q]:g}" for q in QUANTITIES)
                       for i, v in enumerate(data.supply_voltage_V)]
    csv.write_text("\n".join(rows[:1] + rows[:0:-1]) + "\n")  # rows in any order: sorted by voltage
    out = tmp_path / "calibrated.toml"
    rc, stdout, err = _run(["calibrate", str(src), str(csv), "--fit", KEYS[0], "--out", str(out), "--json"])
    assert rc == 0, err
    d = json.loads(stdout)
    assert d["converged"] and d["points_used"] == 3, d["message"]
    p = d["parameters"][KEYS[0]]
    assert p["ci95_low"] < true[0] < p["ci95_high"]
    assert d["points"]["supply_voltage_V"] == list(VOLTAGES[::2])
    written = load_vehicle(out)
    assert written.motor.resistance_ohm == pytest.approx(p["value"], rel=1e-9)
    assert (written.springs, written.linkage, written.supply) == (vehicle.springs, vehicle.linkage, vehicle.supply)
    again = drivetrain_steady_state(written.replace(supply=dict(voltage_V=2.7)), start=Rest())
    i = list(VOLTAGES[::2]).index(2.7)
    for q in QUANTITIES:
        assert predict_drive_train(again, q) == pytest.approx(d["points"]["predicted"][q][i], rel=1e-5), q


def test_motor_constants_in_motor_reach_the_dynamics_as_the_dc_motor_equations_say(vehicle):
    """Eq. (28) without inductance, I = (V - n K_b w_1) / R, is linear in the crank speed, so over a
    period the mean current is (V - n K_b <w_1>) / R and the mean crank torque n K_m <I> - B_1 <w_1>
    (Eq. 29): the orbit must satisfy both with the constants set in [motor], not the preset's."""
    base = vehicle.motor_gearbox()
    over = dict(resistance_ohm=1.5 * base.resistance_ohm, torque_constant_Nm_per_A=0.9 * base.torque_constant_Nm_per_A,
                back_emf_constant_V_s_per_rad=0.9 * base.back_emf_constant_V_s_per_rad,
                shaft_friction_Nms_per_rad=2.0 * base.shaft_friction_Nms_per_rad)
    v = vehicle.replace(motor=over)
    m = v.motor_gearbox()
    assert (m.resistance_ohm, m.torque_constant_Nm_per_A) == (over["resistance_ohm"], over["torque_constant_Nm_per_A"])
    assert (m.gear_ratio, m.motor_friction_Nms_per_rad) == (base.gear_ratio, base.motor_friction_Nms_per_rad)
    # the stall torque at the crank, n K_m V / R, scales by 0.9 / 1.5
    assert m.load_line[0] == pytest.approx(base.load_line[0] * 0.9 / 1.5, rel=1e-12)
    ss = drivetrain_steady_state(v.replace(supply=dict(voltage_V=2.6)), start=Rest())
    assert ss.converged
    n, w = base.gear_ratio, 2.0 * math.pi * ss.mean_crank_speed_hz
    b1 = (n ** 2 * base.motor_friction_Nms_per_rad + base.intermediate_ratio ** 2
          * base.intermediate_friction_Nms_per_rad + over["shaft_friction_Nms_per_rad"])
    current = (2.6 - n * over["back_emf_constant_V_s_per_rad"] * w) / over["resistance_ohm"]
    assert ss.mean_current_A == pytest.approx(current, rel=1e-6)
    assert ss.electrical_power_W == pytest.approx(2.6 * current, rel=1e-6)
    assert ss.mean_motor_torque_Nm == pytest.approx(n * over["torque_constant_Nm_per_A"] * current - b1 * w, rel=1e-6)
    # the preset's constants do not describe this orbit
    assert abs(ss.mean_current_A - (2.6 - n * base.back_emf_constant_V_s_per_rad * w) / base.resistance_ohm) > 0.05


def test_motor_overrides_write_and_read_back_and_the_default_writes_none(tmp_path):
    v = default_vehicle()
    assert "resistance_ohm" not in v.to_toml().split("[motor]")[1].split("[supply]")[0]
    changed = v.replace(motor=dict(resistance_ohm=1.9, motor_friction_Nms_per_rad=3e-8))
    path = changed.save(tmp_path / "v.toml")
    back = load_vehicle(path)
    assert back == changed and back.motor_gearbox() == changed.motor_gearbox()
    assert back.motor_gearbox().resistance_ohm == 1.9


def test_a_fit_follows_the_operating_point_up_the_voltages(vehicle):
    """Above the jump to the fast operating point the rows are the orbit the vehicle reaches when
    switched on there: a warm start from the slow orbit below that is lost (unstable) is replaced
    by the vehicle's start-up, as the bench shows it."""
    volts = np.array([3.0, 3.2, 3.4])
    data = measurements_at_voltages(volts, {"frequency_hz": np.ones(3)})
    pred, ok = DriveTrainModel(vehicle, (), np.ones(0), data, DriveTrainShooting())(np.zeros(0))
    assert ok.all()
    fresh = [drivetrain_steady_state(vehicle.replace(supply=dict(voltage_V=x)), start=Rest()).mean_crank_speed_hz
             for x in volts]
    assert pred["frequency_hz"] == pytest.approx(fresh, rel=1e-6)
    assert pred["frequency_hz"][0] < 10.0 < 15.0 < pred["frequency_hz"][1]  # slow at 3.0 V, fast from 3.2 V


def _run(argv):
    from flapmech.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


BENCH_HEADER = "supply_voltage_V,frequency_hz,electrical_power_W"


@pytest.mark.parametrize("text, needles", [
    (BENCH_HEADER + "\n2.5,8.4,1.6\n2.5,8.5,1.7\n", ("row 3, column supply_voltage_V", "duplicate supply voltage 2.5 V",
                                                      "also row 2")),
    (BENCH_HEADER + "\n2.5,8.4,1.6\n,8.5,1.7\n", ("row 3, column supply_voltage_V", "missing supply voltage")),
    (BENCH_HEADER + ",supply_voltage_V_std\n2.5,8.4,1.6,0.01\n", ("column supply_voltage_V_std", "taken as exact")),
    (BENCH_HEADER + "\n2.5,-8.4,1.6\n", ("row 2, column frequency_hz", "out of range")),
    ("frequency_hz,electrical_power_W\n9,1.6\n", ("row 1, column electrical_power_W", "give each row's supply_voltage_V")),
    ("frequency_hz,frequency_hz_std,flap_amplitude_deg\n9,0.1,50\n", ("column frequency_hz_std", "taken as exact")),
])
def test_a_bad_bench_file_is_one_line_naming_file_row_and_column(tmp_path, text, needles):
    csv = tmp_path / "bad.csv"
    csv.write_text(text)
    src = tmp_path / "vehicle.toml"
    default_vehicle().save(src)
    rc, out, err = _run(["calibrate", str(src), str(csv), "--fit", KEYS[0], "--out", str(tmp_path / "o.toml")])
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("flapmech: error:"), err
    assert str(csv) in lines[0]
    for n in needles:
        assert n in lines[0], lines[0]
    assert not (tmp_path / "o.toml").exists()


def test_a_design_file_with_a_supply_column_is_refused_in_one_line(tmp_path):
    import flapmech

    design = tmp_path / "wing.toml"
    flapmech.default_design().save(design)
    csv = tmp_path / "bench.csv"
    csv.write_text(BENCH_HEADER + "\n2.5,8.4,1.6\n2.7,8.8,1.9\n")
    rc, out, err = _run(["calibrate", str(design), str(csv), "--fit", "springs.K_f1_Nm_per_rad",
                         "--out", str(tmp_path / "o.toml")])
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, err
    assert f"{csv}: supply_voltage_V:" in lines[0] and "design without a drive train" in lines[0], lines[0]


@pytest.mark.parametrize("keys, rows, needle", [
    ("motor.resistance_ohm", "frequency_hz,flap_amplitude_deg\n9,50\n9.5,52\n", "acts on the drive train"),
    ("supply.voltage_V", BENCH_HEADER + "\n2.5,8.4,1.6\n", "each measured row's supply_voltage_V"),
    ("motor.preset", BENCH_HEADER + "\n2.5,8.4,1.6\n", "not a continuous number"),
    ("motor.resistance", BENCH_HEADER + "\n2.5,8.4,1.6\n", "unknown key"),
])
def test_drive_train_keys_are_checked(tmp_path, keys, rows, needle):
    src = tmp_path / "vehicle.toml"
    default_vehicle().save(src)
    csv = tmp_path / "m.csv"
    csv.write_text(rows)
    rc, out, err = _run(["calibrate", str(src), str(csv), "--fit", keys, "--out", str(tmp_path / "o.toml")])
    assert rc == 2 and len(err.strip().splitlines()) == 1 and needle in err, err


def test_a_bench_file_reads_sorted_by_voltage_with_the_crank_speed_measured(tmp_path):
    csv = tmp_path / "bench.csv"
    csv.write_text("# bench, 2 runs\nsupply_voltage_V,frequency_hz,frequency_hz_std,total_lift_N\n"
                   "2.8,9.0,0.05,0.14\n2.4,,,0.09\n")
    m = load_measurements(csv)
    assert m.at_supply and m.axis[0] == "supply_voltage_V"
    np.testing.assert_array_equal(m.supply_voltage_V, [2.4, 2.8])
    assert np.isnan(m.frequency_hz[0]) and m.frequency_hz[1] == 9.0
    assert m.values["frequency_hz"][1] == 9.0 and m.std["frequency_hz"][1] == 0.05 and m.rows == (4, 3)
    assert m.n_values == 3


def test_the_example_bench_test_is_what_its_comments_say():
    """examples/bench-test.csv: the default vehicle with the resistance +10 % and K_r1 -10 %, within
    a few of its stated standard uncertainties of what flapmech predicts for that vehicle."""
    from pathlib import Path

    data = load_measurements(Path(__file__).resolve().parents[1] / "examples" / "bench-test.csv")
    v = default_vehicle()
    true = np.array([1.1 * v.motor_gearbox().resistance_ohm, 0.9 * v.springs.K_r1_Nm_per_rad])
    pred, ok = DriveTrainModel(v, KEYS, true, data, DriveTrainShooting())(np.ones(2))
    assert ok.all() and data.supply_voltage_V.size == 7
    for q in QUANTITIES:
        z = (data.values[q] - pred[q]) / data.std[q]
        assert np.all(np.abs(z) < 4.0), (q, z)
