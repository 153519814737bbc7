"""DC motor + gearbox model (paper Sec. IV, Eqs. 25-30): physics first, then preset and CLI."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from flapmech.actuator.motor import (
    KP00_FIT_INPUTS,
    MotorGearbox,
    crank_speed_for_load_rad_s,
    efficiency,
    fit_to_operating_points,
    hz_to_rad_s,
    input_power_W,
    load_motor,
    load_torque_Nm,
    motor_current_A,
    motor_curves,
    motor_presets,
    operating_points,
    output_power_W,
    rad_s_to_hz,
)
from flapmech.errors import InputError

TWO_PI = 2 * math.pi


@pytest.fixture(scope="module")
def kp00() -> MotorGearbox:
    return load_motor("kp00")


def _no_friction(m: MotorGearbox) -> MotorGearbox:
    return dataclasses.replace(m, motor_friction_Nms_per_rad=0.0, intermediate_friction_Nms_per_rad=0.0,
                               shaft_friction_Nms_per_rad=0.0)


def _variants(m: MotorGearbox) -> list[MotorGearbox]:
    """kp00 and a few departures: battery resistance, K_m < K_b, heavy friction, another voltage."""
    return [
        m,
        dataclasses.replace(m, battery_resistance_ohm=0.4),
        dataclasses.replace(m, torque_constant_Nm_per_A=0.9 * m.back_emf_constant_V_s_per_rad),
        dataclasses.replace(m, shaft_friction_Nms_per_rad=3e-4, motor_friction_Nms_per_rad=2e-7),
        m.with_voltage(4.2),
    ]


def _dense(m: MotorGearbox, fun, num: int = 200_001):
    """Argmax and max of fun on a dense grid over [0, no-load]."""
    w0 = crank_speed_for_load_rad_s(m, 0.0)
    w = np.linspace(0.0, w0, num)
    y = np.asarray(fun(m, w))
    k = int(np.nanargmax(y))
    return w[k], y[k], w[1] - w[0]


# ---------------------------------------------------------------- Eqs. (27), (29)

def test_transmission_friction_is_the_gearbox_share_of_the_no_load_loss(kp00):
    """Without the gearbox's friction (B_i = B_s = 0, Fig. 9's dotted curves) the motor keeps its
    own and runs faster at no load, by the share of the loss the gearbox stages took (Eqs. 27, 29)."""
    bare = kp00.without_transmission_friction()
    assert bare.motor_friction_Nms_per_rad == kp00.motor_friction_Nms_per_rad
    assert bare.crank_inertia_kg_m2 == kp00.crank_inertia_kg_m2
    w_free, w_bare = (crank_speed_for_load_rad_s(m, 0.0) for m in (kp00, bare))
    assert w_bare > w_free
    # at no load the motor torque n K_m I is all friction: B_1 omega_0 on either motor
    assert load_torque_Nm(kp00, w_free) == pytest.approx(0.0, abs=1e-12)
    assert load_torque_Nm(bare, w_bare) == pytest.approx(0.0, abs=1e-12)


def test_load_torque_is_the_straight_line_of_eq_29(kp00):
    w = np.linspace(0.0, 150.0, 7)
    n, km, kb, r, v = (kp00.gear_ratio, kp00.torque_constant_Nm_per_A, kp00.back_emf_constant_V_s_per_rad,
                       kp00.resistance_ohm, kp00.voltage_V)
    expected = n * km * v / r - (n**2 * km * kb / r + kp00.crank_friction_Nms_per_rad) * w  # Eq. (29)
    np.testing.assert_allclose(load_torque_Nm(kp00, w), expected, rtol=1e-12)
    np.testing.assert_allclose(motor_current_A(kp00, w), (v - n * kb * w) / r, rtol=1e-12)  # Eq. (28)
    assert isinstance(load_torque_Nm(kp00, 10.0), float)
    assert rad_s_to_hz(hz_to_rad_s(9.2)) == pytest.approx(9.2)


# ---------------------------------------------------------------- maximum power

def test_max_power_theorem_without_friction(kp00):
    m = _no_friction(kp00)
    op = operating_points(m)
    w_e = m.voltage_V / (m.gear_ratio * m.back_emf_constant_V_s_per_rad)
    assert op.no_load_crank_hz == pytest.approx(w_e / TWO_PI, rel=1e-12)
    assert op.peak_power_crank_hz == pytest.approx(0.5 * w_e / TWO_PI, rel=1e-12)
    # matched load: half the supply voltage across R, P* = V^2 / (4 R) for K_m = K_b
    assert op.peak_power_W == pytest.approx(m.voltage_V**2 / (4 * m.resistance_ohm), rel=1e-12)
    w, p, dw = _dense(m, output_power_W)
    assert w == pytest.approx(0.5 * w_e, abs=dw)
    assert p == pytest.approx(op.peak_power_W, rel=1e-9)


@pytest.mark.parametrize("variant", range(5))
def test_peak_power_with_friction_is_at_a_over_2b(kp00, variant):
    m = _variants(kp00)[variant]
    a, b = m.load_line
    op = operating_points(m)
    assert op.peak_power_crank_hz * TWO_PI == pytest.approx(a / (2 * b), rel=1e-12)
    assert op.peak_power_W == pytest.approx(a * a / (4 * b), rel=1e-12)
    w, p, dw = _dense(m, output_power_W)
    assert w == pytest.approx(a / (2 * b), abs=dw)
    assert p == pytest.approx(op.peak_power_W, rel=1e-9)
    # friction moves the peak below half the electrical no-load speed
    assert a / (2 * b) < 0.5 * m.electrical_no_load_crank_speed_rad_s


# ---------------------------------------------------------------- efficiency

@pytest.mark.parametrize("variant", range(5))
def test_efficiency_in_unit_interval_and_zero_at_stall_and_no_load(kp00, variant):
    m = _variants(kp00)[variant]
    w0 = crank_speed_for_load_rad_s(m, 0.0)
    w = np.linspace(0.0, w0, 2001)
    eta = efficiency(m, w)
    assert np.all(np.isfinite(eta))
    assert np.all(eta >= -1e-12) and np.all(eta < 1.0)
    assert np.all(eta[1:-1] > 0.0)
    assert efficiency(m, 0.0) == 0.0
    assert efficiency(m, w0) == pytest.approx(0.0, abs=1e-9)
    # energy balance: V I = I^2 R + n K_b w I and n K_m I w = P_o + B_1 w^2
    i = motor_current_A(m, w)
    mech = output_power_W(m, w) + m.crank_friction_Nms_per_rad * w**2
    np.testing.assert_allclose(
        input_power_W(m, w),
        i**2 * m.total_resistance_ohm + m.back_emf_constant_V_s_per_rad / m.torque_constant_Nm_per_A * mech,
        rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("variant", range(5))
def test_peak_efficiency_closed_form_matches_numerical_maximisation(kp00, variant):
    m = _variants(kp00)[variant]
    op = operating_points(m)
    w0 = crank_speed_for_load_rad_s(m, 0.0)
    res = minimize_scalar(lambda w: -efficiency(m, w), bounds=(0.0, w0), method="bounded",
                          options={"xatol": 1e-9})
    assert op.peak_efficiency_crank_hz * TWO_PI == pytest.approx(res.x, rel=1e-5)
    assert op.peak_efficiency == pytest.approx(-res.fun, rel=1e-10)
    w, eta, dw = _dense(m, efficiency)
    assert op.peak_efficiency_crank_hz * TWO_PI == pytest.approx(w, abs=dw)
    assert op.power_at_peak_efficiency_W == pytest.approx(output_power_W(m, res.x), rel=1e-6)
    assert op.stall_torque_Nm == pytest.approx(load_torque_Nm(m, 0.0))


# ---------------------------------------------------------------- catalogue form

def test_catalogue_round_trip(kp00):
    cat = kp00.catalogue()
    gearbox = {k: getattr(kp00, k) for k in (
        "intermediate_ratio", "motor_inertia_kg_m2", "intermediate_inertia_kg_m2", "shaft_inertia_kg_m2",
        "intermediate_friction_Nms_per_rad", "shaft_friction_Nms_per_rad", "motor_mass_kg", "gearbox_mass_kg")}
    back = MotorGearbox.from_catalogue(**cat, gear_ratio=kp00.gear_ratio, **gearbox, name=kp00.name)
    assert back.name == kp00.name
    for f in dataclasses.fields(MotorGearbox):
        if f.name != "name":
            assert getattr(back, f.name) == pytest.approx(getattr(kp00, f.name), rel=1e-12), f.name
    # and the other way: datasheet -> model -> datasheet
    sheet = {"voltage_V": 3.0, "no_load_speed_rad_s": 2910.0, "no_load_current_A": 0.05,
             "stall_torque_Nm": 1.7e-3, "stall_current_A": 1.7}
    m = MotorGearbox.from_catalogue(**sheet, gear_ratio=20.0, **gearbox)
    assert m.catalogue() == pytest.approx(sheet, rel=1e-12)
    # the motor-only no-load point satisfies K_m I_nl = B_m w_nl
    assert m.torque_constant_Nm_per_A * 0.05 == pytest.approx(m.motor_friction_Nms_per_rad * 2910.0)
    # a datasheet whose torque constant is far above its back-EMF constant is refused
    with pytest.raises(InputError, match="torque_constant_Nm_per_A"):
        MotorGearbox.from_catalogue(**dict(sheet, no_load_speed_rad_s=4000.0), gear_ratio=20.0, **gearbox)


def test_catalogue_motor_speed_is_plausible_for_a_coreless_micro_motor(kp00):
    cat = kp00.catalogue()
    rpm = cat["no_load_speed_rad_s"] * 60 / TWO_PI
    assert 15_000 < rpm < 60_000
    assert 0.5e-3 < cat["stall_torque_Nm"] < 5e-3
    assert 0.01 < cat["no_load_current_A"] / cat["stall_current_A"] < 0.3
    assert 1e-9 <= kp00.motor_inertia_kg_m2 <= 1e-8


# ---------------------------------------------------------------- dynamics, Eq. (25)

def test_a_flywheel_on_the_motor_shaft_is_a_heavier_rotor(kp00):
    for m in (kp00, dataclasses.replace(kp00, gear_ratio=23.7, intermediate_ratio=4.9)):
        fw = 3.3e-9
        heavier = dataclasses.replace(m, motor_inertia_kg_m2=m.motor_inertia_kg_m2 + fw)
        assert m.crank_inertia_with_flywheel_kg_m2(fw) == pytest.approx(heavier.crank_inertia_kg_m2, rel=1e-14)
        assert m.crank_inertia_with_flywheel_kg_m2(0.0) == m.crank_inertia_kg_m2
        assert m.crank_inertia_with_flywheel_kg_m2(math.inf) == math.inf
        # and back: the flywheel that gives a target I_1, none where the bare crank already has it
        target = heavier.crank_inertia_kg_m2
        assert m.flywheel_for_crank_inertia_kg_m2(target) == pytest.approx(fw, rel=1e-9)
        assert m.flywheel_for_crank_inertia_kg_m2(0.5 * m.crank_inertia_kg_m2) == 0.0


@pytest.fixture(scope="module")
def light_wings(hand_design):
    """The hand design with eight strips: the motor runs far above the wings' resonance (cheap revolutions)."""
    return hand_design.replace(aero=dict(n_strips=8))


@pytest.mark.parametrize("limit_A", [math.inf, 0.2])  # 0.2 A: below the least current of the unlimited orbit
def test_eq_29_is_the_settled_speed_of_eq_25(kp00, light_wings, limit_A):
    """Switched on from rest against the wings (the drive train's kernel), the crank settles where
    the mean load torque meets Eq. (29), on its current-limited piece where the limit acts."""
    from flapmech.actuator.drivetrain import SinusoidalLinkage
    from flapmech.solvers.drivetrain import Rest, drivetrain_steady_state
    from flapmech.vehicle import VehicleParts

    m = dataclasses.replace(kp00, current_limit_A=limit_A)
    run = drivetrain_steady_state(VehicleParts(light_wings, m, SinusoidalLinkage()), start=Rest())
    assert run.converged
    tau = run.mean_load_torque_Nm
    w_ss = crank_speed_for_load_rad_s(m, tau)
    # Eq. (29) is linear in speed on each piece, so the mean over the ripple lies on it
    assert TWO_PI * run.mean_crank_speed_hz == pytest.approx(w_ss, rel=1e-6)
    assert load_torque_Nm(m, w_ss) == pytest.approx(tau, abs=1e-12)
    assert np.all(np.abs(run.current_A) <= limit_A + 1e-12)
    if math.isfinite(limit_A):
        np.testing.assert_allclose(run.current_A, limit_A, rtol=1e-12)  # clipped all round
        assert run.mean_crank_speed_hz < crank_speed_for_load_rad_s(kp00, tau) / TWO_PI


@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.7, 0.97])  # 0.97: on the current-limited piece
@pytest.mark.parametrize("limit_A", [math.inf, 1.2])
def test_crank_speed_for_load_inverts_the_torque_speed_line(kp00, fraction, limit_A):
    m = dataclasses.replace(kp00, current_limit_A=limit_A)
    tau = fraction * operating_points(m).stall_torque_Nm
    w_ss = crank_speed_for_load_rad_s(m, tau)
    assert load_torque_Nm(m, w_ss) == pytest.approx(tau, abs=1e-12)
    assert abs(motor_current_A(m, w_ss)) <= limit_A + 1e-12


# ---------------------------------------------------------------- the kp00 preset (Fig. 9)

def test_preset_reproduces_the_paper_operating_points(kp00):
    assert "kp00" in motor_presets()
    op = operating_points(kp00)
    op0 = operating_points(kp00.without_transmission_friction())
    assert kp00.voltage_V == 3.3
    assert op.peak_power_W == pytest.approx(1.5, rel=1e-3)
    assert op.peak_power_crank_hz == pytest.approx(9.2, rel=1e-3)
    assert op.peak_efficiency_crank_hz == pytest.approx(14.0, rel=1e-3)
    assert op0.peak_power_W == pytest.approx(1.6, rel=1e-3)
    assert kp00.motor_mass_kg == 0.005 and kp00.gearbox_mass_kg == 0.003
    # the paper's P_o = 0.45 W at the efficiency peak cannot lie on the same line: on
    # P = P* x (2 - x), x = w / w*, the power at 14.0 Hz is fixed by the other two numbers
    x = 14.0 / 9.2
    assert op.power_at_peak_efficiency_W == pytest.approx(1.5 * x * (2 - x), rel=1e-3)
    assert op.power_at_peak_efficiency_W > 2 * 0.45
    assert op.peak_efficiency == pytest.approx(12 / 23, rel=1e-3)  # (1 - s)/(1 + s), s = 18.4/14 - 1


def test_preset_is_what_the_fit_function_gives(kp00):
    fitted = fit_to_operating_points(**KP00_FIT_INPUTS)
    for f in dataclasses.fields(MotorGearbox):
        a, b = getattr(fitted, f.name), getattr(kp00, f.name)
        if isinstance(a, str):
            assert a == b
        else:
            assert a == pytest.approx(b, rel=1e-6), f.name


def test_fit_is_exact_for_other_operating_points():
    inputs = dict(KP00_FIT_INPUTS, voltage_V=3.7, peak_power_W=2.0, peak_power_crank_hz=20.0,
                  peak_efficiency_crank_hz=31.0, frictionless_peak_power_W=2.1, gear_ratio=30.0)
    m = fit_to_operating_points(**inputs)
    op, op0 = operating_points(m), operating_points(m.without_transmission_friction())
    assert (op.peak_power_W, op.peak_power_crank_hz, op.peak_efficiency_crank_hz, op0.peak_power_W) == \
        pytest.approx((2.0, 20.0, 31.0, 2.1), rel=1e-12)
    with pytest.raises(InputError, match="peak_efficiency_crank_hz"):
        fit_to_operating_points(**dict(inputs, peak_efficiency_crank_hz=45.0))
    with pytest.raises(InputError, match="frictionless_peak_power_W"):
        fit_to_operating_points(**dict(inputs, frictionless_peak_power_W=1.9))


# ---------------------------------------------------------------- current limit

def test_current_limit_clips_current_and_caps_stall_torque(kp00):
    lim = 1.0
    m = dataclasses.replace(kp00, current_limit_A=lim)
    assert m.is_current_limited and not kp00.is_current_limited
    w = np.linspace(0.0, 130.0, 1301)
    assert np.max(np.abs(motor_current_A(m, w))) == pytest.approx(lim)
    op, op_free = operating_points(m), operating_points(kp00)
    assert op.stall_torque_Nm == pytest.approx(kp00.gear_ratio * kp00.torque_constant_Nm_per_A * lim)
    knee = (m.voltage_V - m.resistance_ohm * lim) / (m.gear_ratio * m.back_emf_constant_V_s_per_rad)
    above = w > knee
    np.testing.assert_allclose(load_torque_Nm(m, w[above]), load_torque_Nm(kp00, w[above]), rtol=1e-12)
    assert np.all(load_torque_Nm(m, w) <= load_torque_Nm(kp00, w) + 1e-15)
    assert op.peak_power_W <= op_free.peak_power_W
    assert op.no_load_crank_hz == pytest.approx(op_free.no_load_crank_hz, rel=1e-12)
    # the numerical fallback finds the true maxima of the kinked curves
    for fun, (w_ref, f_ref) in ((output_power_W, (op.peak_power_crank_hz, op.peak_power_W)),
                                (efficiency, (op.peak_efficiency_crank_hz, op.peak_efficiency))):
        wd, yd, dw = _dense(m, fun)
        assert f_ref >= yd * (1 - 1e-12)  # at least as good as the grid, and close to it
        assert f_ref == pytest.approx(yd, rel=1e-5)
        assert w_ref * TWO_PI == pytest.approx(wd, abs=2 * dw)


def test_a_current_limit_above_stall_current_changes_nothing(kp00):
    m = dataclasses.replace(kp00, current_limit_A=10.0)
    assert operating_points(m) == operating_points(kp00)


# ---------------------------------------------------------------- curves

def test_frictionless_curves_lie_above_the_friction_curves(kp00):
    c = motor_curves(kp00)
    inside = (c.crank_speed_hz > 0) & (c.crank_speed_hz < c.operating_points.no_load_crank_hz)
    assert np.all(c.output_power_frictionless_W[inside] > c.output_power_W[inside])
    assert np.all(c.efficiency_frictionless[inside] > c.efficiency[inside])
    np.testing.assert_allclose(c.current_frictionless_A, c.current_A)  # friction does not change I(w)
    assert c.operating_points_frictionless.peak_power_W > c.operating_points.peak_power_W
    assert c.operating_points_frictionless.peak_efficiency > c.operating_points.peak_efficiency


def test_curve_exports(kp00):
    c = kp00.curves(num=51)
    d = c.to_dict()
    assert set(d) >= {"crank_speed_hz", "load_torque_Nm", "output_power_W", "input_power_W", "efficiency",
                      "current_A", "output_power_frictionless_W", "efficiency_frictionless"}
    assert all(len(d[k]) == c.crank_speed_hz.size for k in c._ARRAYS)
    import json

    json.dumps(d, allow_nan=False)  # JSON-safe: NaN (generator-mode efficiency) is None
    assert d["operating_points"]["peak_power_W"] == pytest.approx(c.operating_points.peak_power_W)
    ds = c.to_xarray()
    assert ds["output_power_W"].attrs["units"] == "W"
    assert ds["crank_speed_hz"].attrs["units"] == "Hz"
    assert ds.attrs["peak_power_W"] == pytest.approx(c.operating_points.peak_power_W)
    k = int(np.argmax(ds["output_power_W"].values))
    assert float(ds["crank_speed_hz"][k]) == pytest.approx(c.operating_points.peak_power_crank_hz)


def test_plot_draws_both_axes_without_pyplot(kp00):
    fig = kp00.curves(num=51).plot()
    ax, ax_eta = fig.axes
    assert len(ax.get_lines()) >= 3 and len(ax_eta.get_lines()) >= 3
    assert "Hz" in ax.get_xlabel() and "(W)" in ax.get_ylabel()
    assert len(ax.get_legend().get_texts()) == 5


# ---------------------------------------------------------------- bad input

@pytest.mark.parametrize("key, value", [
    ("voltage_V", -1.0), ("voltage_V", 0.0), ("resistance_ohm", 0.0), ("gear_ratio", float("nan")),
    ("motor_inertia_kg_m2", -1e-9), ("shaft_friction_Nms_per_rad", -1.0), ("current_limit_A", 0.0),
    ("battery_resistance_ohm", float("inf")), ("torque_constant_Nm_per_A", 1.0), ("motor_mass_kg", "heavy"),
])
def test_bad_values_raise_one_line_naming_the_field(kp00, key, value):
    with pytest.raises(InputError) as err:
        dataclasses.replace(kp00, **{key: value})
    msg = str(err.value)
    assert "\n" not in msg and key in msg
    assert "allowed" in msg or "number" in msg


def test_with_voltage_validates(kp00):
    assert kp00.with_voltage(4.0).voltage_V == 4.0
    with pytest.raises(InputError, match="voltage_V"):
        kp00.with_voltage(-1)


def _write(tmp_path, text: str):
    p = tmp_path / "m.toml"
    p.write_text(text)
    return p


def _electrical_toml(m: MotorGearbox, drop: str | None = None, extra: str = "") -> str:
    lines = [f"{f.name} = {getattr(m, f.name)!r}" if not isinstance(getattr(m, f.name), str)
             else f'{f.name} = "{getattr(m, f.name)}"'
             for f in dataclasses.fields(m) if f.name not in (drop, "current_limit_A")]
    return "\n".join(lines) + "\n" + extra


def test_toml_files_in_both_forms(kp00, tmp_path):
    m = load_motor(_write(tmp_path, _electrical_toml(kp00)))
    assert m == kp00
    cat = kp00.catalogue()
    gearbox = {k: getattr(kp00, k) for k in (
        "gear_ratio", "intermediate_ratio", "motor_inertia_kg_m2", "intermediate_inertia_kg_m2",
        "shaft_inertia_kg_m2", "intermediate_friction_Nms_per_rad", "shaft_friction_Nms_per_rad",
        "motor_mass_kg", "gearbox_mass_kg")}
    rpm = cat.pop("no_load_speed_rad_s") * 60 / TWO_PI
    text = "\n".join(f"{k} = {v!r}" for k, v in {**cat, **gearbox}.items()) + f"\nno_load_speed_rpm = {rpm!r}\n"
    m2 = load_motor(str(_write(tmp_path, text)))
    assert operating_points(m2).peak_power_W == pytest.approx(operating_points(kp00).peak_power_W, rel=1e-10)
    assert m2.name == "m"


@pytest.mark.parametrize("mutate, key", [
    (lambda m: _electrical_toml(m, extra="colour = 3\n"), "colour"),
    (lambda m: _electrical_toml(m, drop="gear_ratio"), "gear_ratio"),
    (lambda m: _electrical_toml(m, drop="voltage_V", extra='voltage_V = "3.3"\n'), "voltage_V"),
    (lambda m: _electrical_toml(m, drop="resistance_ohm", extra="resistance_ohm = -2.0\n"), "resistance_ohm"),
    (lambda m: _electrical_toml(m, extra="stall_current_A = 2.0\n"), "stall_current_A"),
])
def test_bad_toml_names_file_and_key(kp00, tmp_path, mutate, key):
    path = _write(tmp_path, mutate(kp00))
    with pytest.raises(InputError) as err:
        load_motor(path)
    msg = str(err.value)
    assert "\n" not in msg and str(path) in msg and key in msg


def test_a_motor_file_read_again_is_an_equal_new_motor_and_a_changed_one_its_new_motor(kp00, tmp_path):
    path = _write(tmp_path, _electrical_toml(kp00))
    first, again = load_motor(path), load_motor(path)
    assert first == again == kp00 and first is not again
    assert load_motor("kp00") == kp00 and load_motor("kp00") is not load_motor("kp00")
    _write(tmp_path, _electrical_toml(kp00, drop="gear_ratio", extra="gear_ratio = 30.0\n"))
    changed = load_motor(path)
    assert changed.gear_ratio == 30.0 and changed == dataclasses.replace(kp00, gear_ratio=30.0)
    path.write_text("")
    with pytest.raises(InputError, match="is empty"):
        load_motor(path)


def test_unknown_preset_and_missing_file(tmp_path):
    with pytest.raises(InputError, match="unknown motor preset 'kp99'.*kp00"):
        load_motor("kp99")
    with pytest.raises(InputError, match="file not found"):
        load_motor(tmp_path / "absent.toml")


# ---------------------------------------------------------------- CLI

@pytest.fixture
def cli(monkeypatch, capsys):
    from flapmech.cli import main
    from flapmech.cli.app import _load_commands, app

    _load_commands()
    if len(app.registered_commands) < 2 and app.registered_callback is None and not app.registered_groups:
        # typer runs a lone command without its name; the other command modules may not exist yet
        from typer.models import CommandInfo

        monkeypatch.setattr(app, "registered_commands", [
            *app.registered_commands, CommandInfo(name="zz-placeholder", callback=lambda: None, hidden=True)])

    def run(*argv):
        rc = main(list(argv))
        out, err = capsys.readouterr()
        return rc, out, err

    return run


def test_cli_json_keys_and_numbers(cli, kp00):
    rc, out, err = cli("motor", "--json")
    assert rc == 0, err
    data = json.loads(out)
    op = operating_points(kp00)
    for key, value in op.to_dict().items():
        assert data[key] == pytest.approx(value, rel=1e-12), key
    p = data["parameters"]
    assert set(p) >= {"voltage_V", "resistance_ohm", "torque_constant_Nm_per_A", "back_emf_constant_V_s_per_rad",
                      "gear_ratio", "friction_crank_Nms_per_rad"}
    assert p["friction_crank_Nms_per_rad"] == pytest.approx(kp00.crank_friction_Nms_per_rad)
    assert p["gear_ratio"] == kp00.gear_ratio
    # the numbers hang together: stall torque n K_m V / R, P* = tau_s w_0 / 4 on a straight line
    assert data["stall_torque_Nm"] == pytest.approx(
        p["gear_ratio"] * p["torque_constant_Nm_per_A"] * p["voltage_V"] / p["resistance_ohm"], rel=1e-12)
    assert data["peak_power_W"] == pytest.approx(
        data["stall_torque_Nm"] * TWO_PI * data["no_load_crank_hz"] / 4, rel=1e-12)


def test_cli_voltage_scales_like_the_physics(cli):
    _, out33, _ = cli("motor", "--json")
    rc, out42, err = cli("motor", "kp00", "--voltage", "4.2 V", "--json")
    assert rc == 0, err
    d33, d42 = json.loads(out33), json.loads(out42)
    r = 4.2 / 3.3
    assert d42["parameters"]["voltage_V"] == pytest.approx(4.2)
    assert d42["stall_torque_Nm"] == pytest.approx(r * d33["stall_torque_Nm"], rel=1e-9)  # a ~ V
    assert d42["peak_power_W"] == pytest.approx(r**2 * d33["peak_power_W"], rel=1e-9)  # a^2/4b ~ V^2
    assert d42["peak_efficiency"] == pytest.approx(d33["peak_efficiency"], rel=1e-9)  # (1-s)/(1+s)


def test_cli_table_and_plot(cli, tmp_path):
    png = tmp_path / "fig9.png"
    rc, out, err = cli("motor", "--plot", str(png))
    assert rc == 0, err
    assert "peak output power" in out and "9.2" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, key", [
    (("motor", "--voltage", "-1"), "--voltage"),
    (("motor", "--voltage", "0"), "--voltage"),
    (("motor", "--voltage", "fast"), "--voltage"),
    (("motor", "kp99"), "kp99"),
])
def test_cli_bad_input_is_one_line_and_exit_2(cli, argv, key):
    rc, out, err = cli(*argv)
    assert rc == 2
    assert out == ""
    assert err.count("\n") == 1 and key in err


# ---------------------------------------------------------------- motor files: export, datasheet form

def test_export_loads_back_to_the_same_motor(cli, kp00, tmp_path):
    out = tmp_path / "mine.toml"
    rc, stdout, err = cli("motor", "export", "kp00", "--out", str(out))
    assert rc == 0, err
    text = out.read_text()
    for f in dataclasses.fields(kp00):
        if f.name not in ("name", "current_limit_A"):
            line = next(ln for ln in text.splitlines() if ln.startswith(f"{f.name} = "))
            assert "#" in line, f"{f.name} has no comment with its unit and meaning"
    assert load_motor(out) == kp00
    rc, table, err = cli("motor", str(out))
    assert rc == 0 and "1.5" in table, err


def test_export_of_a_computed_motor_is_tidy_and_round_trips(kp00, tmp_path):
    from flapmech.actuator.motor.motor_file import motor_toml

    m = dataclasses.replace(kp00, resistance_ohm=0.1 + 0.2, motor_mass_kg=0.004 * 1.1)  # 0.30000000000000004
    text = motor_toml(m)
    assert "resistance_ohm = 0.3 " in text
    for line in text.splitlines():
        digits = line.split("#")[0].split("=")[-1].strip().split("e")[0].replace(".", "").lstrip("-0")
        assert len(digits) <= 12, line
    back = load_motor(_write(tmp_path, text))
    for f in dataclasses.fields(m):
        if f.name != "name":
            assert getattr(back, f.name) == pytest.approx(getattr(m, f.name), rel=1e-11), f.name


def _datasheet(**keys):
    base = {"voltage_V": 3.3, "no_load_speed_rpm": 29440.0, "resistance_ohm": 1.635722,
            "stall_torque_Nm": 0.002076, "motor_mass_kg": "5 g", "gear_ratio": 25.0}
    base.update(keys)
    return "\n".join(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
                     for k, v in base.items() if v is not None) + "\n"


def test_datasheet_form_gives_the_datasheet_back(kp00, tmp_path):
    m = load_motor(_write(tmp_path, _datasheet()))
    cat = m.catalogue()
    # an independent re-computation from the datasheet: stall torque K_m V / R, no-load speed V / K_b
    assert cat["stall_torque_Nm"] == pytest.approx(0.002076, rel=1e-12)
    assert cat["no_load_speed_rad_s"] * 60 / TWO_PI == pytest.approx(29440.0, rel=1e-12)
    assert cat["stall_current_A"] == pytest.approx(3.3 / 1.635722, rel=1e-12)
    assert m.motor_mass_kg == pytest.approx(0.005)
    assert m.intermediate_ratio == pytest.approx(5.0)  # two equal stages of a 25:1 gearbox
    assert m.gearbox_mass_kg == pytest.approx(0.003)
    assert cat["no_load_current_A"] == pytest.approx(0.039 * 3.3 / 1.635722, rel=1e-12)
    # the KP-00's datasheet (to four digits) with the stated defaults is the KP-00: Fig. 9's points
    op, ref = operating_points(m), operating_points(kp00)
    assert op.peak_power_W == pytest.approx(ref.peak_power_W, rel=1e-3)
    assert op.peak_efficiency_crank_hz == pytest.approx(ref.peak_efficiency_crank_hz, rel=1e-3)


def test_datasheet_with_stall_current_takes_an_ideal_motor(tmp_path):
    m = load_motor(_write(tmp_path, _datasheet(stall_torque_Nm=None, stall_current_A=2.0)))
    assert m.torque_constant_Nm_per_A == pytest.approx(m.back_emf_constant_V_s_per_rad)
    with pytest.raises(InputError, match="stall_current_A.*10 %"):
        load_motor(_write(tmp_path, _datasheet(stall_torque_Nm=None, stall_current_A=20.0)))


def test_every_missing_and_unknown_key_is_reported_at_once(tmp_path):
    path = _write(tmp_path, "voltage_V = 3.3\nresistance_ohm = 1.6\nno_load_speed_rpm = 29000\ncolour = 1\n"
                            "gearbox_mass_kg = true\n")
    with pytest.raises(InputError) as err:
        load_motor(path)
    msg = str(err.value)
    assert "\n" not in msg and str(path) in msg and "datasheet" in msg
    for key in ("colour", "gear_ratio", "motor_mass_kg", "stall_torque_Nm", "gearbox_mass_kg"):
        assert key in msg, key


def test_datasheet_template_loads_to_the_preset_motor_speeds(cli, kp00, tmp_path):
    out = tmp_path / "sheet.toml"
    rc, _, err = cli("motor", "export", "--form", "datasheet", "--out", str(out))
    assert rc == 0, err
    m = load_motor(out)
    for key, value in kp00.catalogue().items():
        assert m.catalogue()[key] == pytest.approx(value, rel=1e-2 if key == "no_load_current_A" else 1e-5), key


def test_a_mission_takes_its_motor_files_masses_unless_it_gives_them(tmp_path):
    from flapmech.optimize.mission import default_mission, load_mission

    (tmp_path / "sheet.toml").write_text(_datasheet(motor_mass_kg="7 g"))
    (tmp_path / "m.toml").write_text('[actuator]\nmotor = "sheet.toml"\n')
    (tmp_path / "own.toml").write_text('[vehicle]\nmotor_mass_kg = "6 g"\n[actuator]\nmotor = "sheet.toml"\n')
    base = default_mission().vehicle
    took = load_mission(tmp_path / "m.toml").vehicle
    assert took.motor_mass_kg == pytest.approx(0.007) and took.gearbox_mass_kg == pytest.approx(0.003)
    assert took.fixed_mass_kg == pytest.approx(base.fixed_mass_kg + 0.002)
    assert load_mission(tmp_path / "own.toml").vehicle.motor_mass_kg == pytest.approx(0.006)  # the override
