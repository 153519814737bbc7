"""The default vehicle's two stable operating points at 3.3 V, how each is reached, and the
voltage continuation through the folds between them (the Sommerfeld effect).

The paper's constant-speed drive has one operating point per voltage; the coupled drive train of
the default vehicle has two stable ones at the KP-00's 3.3 V: near the wings' resonance (about
9.4 Hz, the wings flapping +-70 deg) and a fast one (about 17.6 Hz, the wings barely flapping).
"""

import json
import math

import numpy as np
import pytest

from flapmech.solvers.drivetrain import (DriveTrainSweep, Ramp, Resonant, Rest, Warm, drivetrain_continuation,
                                         drivetrain_steady_state, start_from, vehicle_start)
from flapmech.errors import InputError
from flapmech.vehicle import VehicleParts


@pytest.fixture(scope="module")
def resonant():
    res = drivetrain_steady_state(start=Resonant())
    assert res.converged and res.stable, res.message
    return res


@pytest.fixture(scope="module")
def from_rest():
    res = drivetrain_steady_state(start=Rest())
    assert res.converged and res.stable, res.message
    return res


def test_two_stable_operating_points_at_3v3(resonant, from_rest):
    assert 9.0 < resonant.mean_crank_speed_hz < 10.0
    assert from_rest.mean_crank_speed_hz > 15.0
    assert resonant.left.flap_amplitude_deg > 60.0 and from_rest.left.flap_amplitude_deg < 20.0
    # the resonant one carries the vehicle's weight (22.3 gf), the fast one does not
    weight_N = 22.3e-3 * 9.81
    assert resonant.total_lift_N > weight_N > 5 * from_rest.total_lift_N
    for r in (resonant, from_rest):
        assert r.floquet_max_abs < 1.0
        assert abs(r.energy_balance_error) < 1e-6  # K_m = K_b: the electrical power is all spent


def test_a_start_from_rest_settles_on_the_fast_point_by_an_independent_integration(from_rest):
    """scipy's DOP853 (tests/reference.py) marching the coupled equations from rest at full voltage."""
    from flapmech.solvers.drivetrain.section import Train
    from reference import reference_revolution

    train = Train(from_rest.design, from_rest.motor, from_rest.linkage, 0.0, 1e-7, 1e-3)
    x = np.zeros(9)
    x[0] = 1e-3  # the crank just starting to turn
    s = (0, 0)
    speeds = []
    for _ in range(14):
        T, y, s, _ = reference_revolution(train, x, s, rtol=1e-7)
        speeds.append(1.0 / T)
        x = y[[1, 2, 3, 4, 5, 6, 7, 8, 9]]
    assert speeds[-1] == pytest.approx(from_rest.mean_crank_speed_hz, rel=1e-4)
    assert abs(speeds[-1] - speeds[-2]) < 1e-4 * speeds[-1]  # settled


def test_a_slow_voltage_ramp_reaches_the_resonant_point(resonant, from_rest):
    ramp = drivetrain_steady_state(start=Ramp(2.0))
    assert ramp.converged and ramp.start == "ramp"
    assert ramp.mean_crank_speed_hz == pytest.approx(resonant.mean_crank_speed_hz, rel=1e-6)
    assert ramp.total_lift_N == pytest.approx(resonant.total_lift_N, rel=1e-5)
    # ... where switching on at full voltage runs off to the fast point, and so does a ramp too short
    # for the crank to follow (0.3 s measured; 0.35 s reaches the resonance)
    assert from_rest.mean_crank_speed_hz > 1.5 * ramp.mean_crank_speed_hz
    short = drivetrain_steady_state(start=Ramp(0.1))
    assert short.mean_crank_speed_hz == pytest.approx(from_rest.mean_crank_speed_hz, rel=1e-6)


def _train(vehicle_or_parts):
    from flapmech.solvers.drivetrain.section import Train
    from flapmech.solvers.drivetrain.solve import vehicle_parts

    p = vehicle_parts(vehicle_or_parts)
    return Train(p.design, p.motor, p.linkage, p.flywheel_inertia_kg_m2, 1e-7, 1e-3)


def _at_rest():
    x = np.zeros(9)
    x[0] = 1e-3
    return x


def test_a_ramp_tending_to_zero_length_is_the_switch_on_at_full_voltage():
    """The state one revolution after switching on: a ramp of length e differs from it by O(e)."""
    from flapmech.solvers.drivetrain.section import next_state
    from flapmech.solvers.drivetrain.startup import ramped_from_rest

    train = _train(None)
    rev = train.revolution(_at_rest(), (0, 0), rtol=1e-10)
    x_rest = next_state(train, _at_rest(), rev)
    gaps = []
    for e in (1e-3, 1e-4):
        x, s, n = ramped_from_rest(train, Ramp(e), _at_rest(), (0, 0), rtol=1e-10)
        assert n == 1 and s == rev.s_end
        gaps.append(np.max(np.abs(x - x_rest) / np.maximum(np.abs(x_rest), 1.0)))
    assert gaps[1] < 1e-3
    assert gaps[1] < 0.2 * gaps[0]  # first order in the ramp's length


def test_the_time_ramp_converges_as_its_slices_shrink(monkeypatch):
    """The supply held over slices of RAMP_SLICE_S: halving them moves the state after a 2 s ramp by ~1e-6."""
    import flapmech.solvers.drivetrain.startup as startup

    train = _train(None)
    got = {}
    for slice_s in (1e-3, 2.5e-4):
        monkeypatch.setattr(startup, "RAMP_SLICE_S", slice_s)
        x, s, n = startup.ramped_from_rest(train, Ramp(2.0), _at_rest(), (0, 0))
        got[slice_s] = x
    rel = np.max(np.abs(got[1e-3] - got[2.5e-4]) / np.maximum(np.abs(got[2.5e-4]), 1.0))
    assert rel < 1e-5
    assert 8.0 < got[1e-3][0] / (2 * np.pi) < 11.0  # near the wings' resonance when the ramp ends


def test_the_throttle_ramp_on_the_cell_is_the_driver_at_each_throttle():
    """What the motor sees part way up the ramp is the driver's (V, R) at that throttle: d V_oc behind
    J(d) R_i + R_on (``vehicle.cell_supply``), the motor's own resistance added."""
    from flapmech.solvers.drivetrain.startup import ramp_supply
    from flapmech.vehicle import cell_supply, default_vehicle, vehicle_at

    v = default_vehicle().replace(driver=dict(on_resistance_ohm=0.05))
    for soc, d in ((1.0, 1.0), (0.4, 0.7)):
        train = _train(vehicle_at(v, soc, d))
        ramp = vehicle_start(v.replace(startup=dict(mode="ramp")), d)
        r_m = train.motor.resistance_ohm
        for u in (0.0, 0.3, 1.0):
            V, R = ramp_supply(train, ramp, u)
            want = cell_supply(v, soc, u * d)
            assert V == pytest.approx(want[0], rel=1e-12, abs=1e-15)
            assert R == pytest.approx(want[1] + r_m, rel=1e-12)
        assert ramp_supply(train, ramp, 1.0) == (train.motor.voltage_V, train.motor.total_resistance_ohm)


@pytest.fixture(scope="module")
def half_charge():
    from flapmech.vehicle import default_vehicle, vehicle_at

    v = default_vehicle()
    parts = vehicle_at(v, 0.5, 1.0)
    return {mode: drivetrain_steady_state(parts, start=vehicle_start(v, 1.0, mode)) for mode in ("rest", "ramp")}


def test_on_the_cell_a_soft_start_reaches_the_resonant_branch_where_rest_does_not(half_charge):
    """The default vehicle at state of charge 0.5 (3.82 V) and full throttle: switched on at once it
    runs off to the fast point; its 2 s throttle ramp brings it onto the resonant branch."""
    rest, ramp = half_charge["rest"], half_charge["ramp"]
    assert rest.converged and ramp.converged and rest.stable and ramp.stable
    assert rest.mean_crank_speed_hz > 19.0 and ramp.mean_crank_speed_hz < 11.0
    assert ramp.total_lift_N > 10 * rest.total_lift_N
    assert ramp.left.flap_amplitude_deg > 60.0 > 20.0 > rest.left.flap_amplitude_deg


def test_warm_start_reproduces_and_json_contract(resonant):
    warm = drivetrain_steady_state(start=Warm(resonant))
    assert warm.converged and warm.iterations <= 2
    assert warm.total_lift_N == pytest.approx(resonant.total_lift_N, rel=1e-7)
    d = json.loads(json.dumps(resonant.to_dict(), allow_nan=False))
    drive = d["drive"]
    m = resonant.motor
    assert drive["voltage_V"] == m.voltage_V and drive["gear_ratio"] == m.gear_ratio
    assert drive["crank_inertia_kg_m2"] == pytest.approx(m.crank_inertia_kg_m2)
    assert drive["current_limit_A"] is None or drive["current_limit_A"] > 0
    lev = d["lever"]
    assert len(lev["left_drive_angle_rad"]) == len(lev["right_drive_angle_rad"]) == 360
    phi_l, _ = resonant.linkage.flap_angles(np.array(lev["crank_angle_rad"]))
    assert np.allclose(lev["left_drive_angle_rad"], phi_l, atol=1e-12)
    assert d["model"]["drive_amplitude_rad"] == pytest.approx(resonant.linkage.amplitude_rad)
    sec = d["section_state"]
    assert sec["crank_speed_rad_s"] == resonant.section_state[0]
    assert sec["left"]["psi_rad"] == resonant.section_state[2]
    assert d["stable"] is True and d["floquet_max_abs"] < 1.0


@pytest.fixture(scope="module")
def sweep():
    return drivetrain_continuation(value_range=(3.25, 3.6))


def test_voltage_continuation_passes_the_fold_and_finds_both_stable_branches(sweep, resonant, from_rest):
    assert isinstance(sweep, DriveTrainSweep)
    # the resonant branch folds back above 3.3 V (the speed cannot climb past the resonance)
    assert np.any((sweep.fold_values > 3.4) & (sweep.fold_values < 3.6))
    at = sweep.states_at(3.3)
    stable = sorted(r["mean_crank_speed_hz"] for r in at if r["stable"])
    assert len(stable) >= 2
    assert stable[0] == pytest.approx(resonant.mean_crank_speed_hz, rel=1e-3)
    assert stable[-1] == pytest.approx(from_rest.mean_crank_speed_hz, rel=1e-3)
    # and an unstable operating point between them
    assert any(not r["stable"] and stable[0] < r["mean_crank_speed_hz"] < stable[-1] for r in at)
    # stability changes at the fold: the multiplier passes through +1 there
    i = int(np.argmin(np.abs(sweep.parameter_value - sweep.fold_values[-1])))
    assert abs(sweep.floquet_max_abs[i] - 1.0) < 0.2
    ds = sweep.to_xarray()
    assert ds.sizes["point"] == sweep.parameter_value.size
    fig = sweep.plot()
    assert len(fig.axes) == 3


def test_continuation_bad_input():
    with pytest.raises(InputError, match="value_range"):
        drivetrain_continuation(value_range=(3.5, 4.0))  # does not contain the motor's 3.3 V
    with pytest.raises(InputError, match="parameter"):
        drivetrain_continuation(parameter="colour", value_range=(1, 2))
    with pytest.raises(InputError, match="start"):
        drivetrain_steady_state(start=start_from("sideways"))


def test_cli_start_and_sweep(tmp_path):
    from flapmech.cli import main

    assert main(["drivetrain", "--start", "sideways"]) == 2
    out = tmp_path / "sweep.csv"
    png = tmp_path / "sweep.png"
    assert main(["drivetrain-sweep", "--voltage-min", "3.25", "--voltage-max", "3.4", "--out", str(out),
                 "--plot", str(png)]) == 0
    rows = out.read_text().splitlines()
    assert rows[0].startswith("parameter_value") and len(rows) > 10
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["drivetrain-sweep", "--voltage-min", "3.4", "--voltage-max", "3.6"]) == 2


def test_sampled_lift_carries_every_aero_term():
    """With every quasi-steady term on, the drive train's lift histories (sampled) average to the
    running integral of the lift the equations of motion use."""
    import flapmech

    d = flapmech.default_design().replace(aero=dict(model="whitney2010", terms=[
        "translation", "rotational_circulation", "rotational_damping", "added_mass"]))
    r = drivetrain_steady_state(VehicleParts(d))
    assert r.converged, r.message
    for wing, hist in ((r.left, r.lift_left_N), (r.right, r.lift_right_N)):
        assert np.mean(hist) == pytest.approx(wing.mean_lift_N, rel=2e-3)
