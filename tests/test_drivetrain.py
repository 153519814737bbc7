"""The coupled drive train (motor, crank, double four-bar, both wings): physics first.

The wings are the hand-estimated design (tests/data/hand_design.toml), not the embedded default,
whose regime these checks were built around. Most use it with a stiffer flapping spring
(K_f1 = 0.03 N m/rad): the motor then settles near the wings' resonance, the locks work every
stroke and the crank speed swings by more than its mean, which is where the coupling matters.
Eight strips: exactness, not resolution, is tested here.
"""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import flapmech
from flapmech.actuator.drivetrain import SinusoidalLinkage, lever_kinematics, linkage_vector
from flapmech.solvers.drivetrain import (DriveTrainShooting, Resonant, Warm, compare_with_ideal_drive,
                                         drivetrain_steady_state, size_flywheel)
from flapmech.actuator.motor import load_motor, load_torque_Nm
from flapmech.dynamics.model import N_STATE, PSI_STAR, Oscillator, lock_region, lock_transition, wing_rhs
from flapmech.errors import InputError
from flapmech.vehicle import VehicleParts

TWO_PI = 2.0 * math.pi


@pytest.fixture(scope="module")
def motor():
    return load_motor("kp00")


@pytest.fixture(scope="module")
def linkage():
    from flapmech.actuator.linkage import synthesize_double_fourbar

    return synthesize_double_fourbar()


@pytest.fixture(scope="module")
def light(hand_design):
    """The hand design on its own (the motor runs far above its resonance, no lock contact): cheap
    revolutions."""
    return hand_design.replace(aero=dict(n_strips=8))


@pytest.fixture(scope="module")
def resonant(light):
    return light.replace(springs=dict(K_f1_Nm_per_rad=0.03))


@pytest.fixture(scope="module")
def coupled(resonant, motor, linkage):
    """No flywheel: the crank speed swings by more than its mean."""
    res = drivetrain_steady_state(VehicleParts(resonant, motor, linkage),
                                  method=DriveTrainShooting(rtol=1e-9, tol=1e-8))
    assert res.converged, res.residual
    return res


# ------------------------------------------------------------------------------------ kinematics

def test_lever_kinematics_are_the_linkage_modules(linkage):
    lk = linkage_vector(linkage)
    theta = np.linspace(-1.0, 2 * TWO_PI, 777)
    k = np.array([lever_kinematics(t, lk) for t in theta])
    left, right = linkage.flap_angles(theta)
    g_left, g_right = linkage.flap_transmission_ratio(theta)
    assert np.max(np.abs(k[:, 0] - left)) < 1e-12 and np.max(np.abs(k[:, 2] - right)) < 1e-12
    assert np.max(np.abs(k[:, 1] - g_left)) < 1e-12 and np.max(np.abs(k[:, 3] - g_right)) < 1e-12
    # G is d phi / d theta_1 (the lever rate is G omega_1), and both levers swing wing-up first
    h = 1e-6
    fd = (np.array([lever_kinematics(t + h, lk) for t in theta]) - np.array([lever_kinematics(t - h, lk)
                                                                              for t in theta])) / (2 * h)
    assert np.max(np.abs(fd[:, [0, 2]] - k[:, [1, 3]])) < 1e-7
    assert abs(np.max(k[:, 2]) - linkage.amplitude_rad) < 1e-3
    sine = linkage_vector(SinusoidalLinkage(0.4))
    assert lever_kinematics(0.3, sine) == pytest.approx((0.4 * math.sin(0.3), 0.4 * math.cos(0.3)) * 2, abs=1e-15)


def test_compiled_revolution_equals_scipy_dop853(coupled, motor, linkage):
    """The hybrid integrator against scipy's DOP853 with terminal events (tests/reference.py), on
    the same model: one revolution of the strongly coupled orbit, and the periodic solve."""
    from flapmech.actuator.drivetrain.model import (ML, MR, Q_COPPER, Q_ELEC, Q_FRICTION, Q_IMPULSE, Q_LIMITER,
                                                    Q_LOAD_TORQUE, Q_MOTOR_TORQUE, Q_SHAFT)
    from flapmech.solvers.drivetrain.section import Train
    from reference import reference_revolution

    x, s = coupled.section_state, coupled.section_lock_states
    train = Train(coupled.design, motor, linkage, 0.0, 1e-10, 1e-3)
    rev = train.revolution(x, s)
    T2, y2, s2, n2 = reference_revolution(train, x, s, rtol=1e-10)
    y1 = rev.y_end
    assert rev.n_events == n2 > 10
    assert rev.s_end == s2
    assert rev.period_s == pytest.approx(T2, rel=1e-9)
    w = coupled.mean_crank_speed_rad_s
    scale = np.ones(10)
    scale[[1, ML + 2, ML + 3, MR + 2, MR + 3]] = w
    assert np.max(np.abs(y1[:10] - y2[:10]) / scale) < 1e-7
    energies = [Q_ELEC, Q_COPPER, Q_FRICTION, Q_LIMITER, Q_SHAFT]  # running integrals (J, N m s)
    torques = [Q_IMPULSE, Q_MOTOR_TORQUE, Q_LOAD_TORQUE]
    assert np.max(np.abs(y1[energies] - y2[energies])) < 1e-7 * y2[Q_ELEC]
    assert np.max(np.abs(y1[torques] - y2[torques])) < 1e-7 * y2[Q_MOTOR_TORQUE]
    # the periodic orbit the compiled solve found is periodic for scipy's integrator too
    assert abs(y2[1] - x[0]) / w < 1e-7
    assert np.max(np.abs(y2[ML:ML + 4] - x[1:5]) / scale[ML:ML + 4]) < 1e-7
    assert np.max(np.abs(y2[MR:MR + 4] - x[5:9]) / scale[MR:MR + 4]) < 1e-7
    assert coupled.period_s == pytest.approx(T2, rel=1e-9)


def test_section_map_derivative_equals_finite_differences(coupled, motor, linkage):
    """The variational equations with saltation at every lock switch and the projection onto the
    section give the Poincare map's derivative: against central differences of the map itself."""
    from flapmech.actuator.drivetrain.model import NV
    from flapmech.solvers.drivetrain.section import SECTION_UNKNOWNS, Train

    x, s = coupled.section_state, coupled.section_lock_states
    train = Train(coupled.design, motor, linkage, 0.0, 1e-12, 1e-3)
    rev = train.revolution(x, s, with_var=True)
    assert rev.Phi.shape == (NV, 9)  # d y[:NV](T) / d (section unknowns)
    analytic = rev.Phi[SECTION_UNKNOWNS]
    w = x[0]
    scale = np.array([w, 1, 1, w, w, 1, 1, w, w])
    fd = np.empty((9, 9))
    for j in range(9):
        h = 1e-6 * scale[j]
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        rp, rm = train.revolution(xp, s), train.revolution(xm, s)
        assert rp.s_end == rm.s_end == rev.s_end and rp.n_events == rm.n_events == rev.n_events
        fd[:, j] = (rp.y_end[SECTION_UNKNOWNS] - rm.y_end[SECTION_UNKNOWNS]) / (2 * h)
    # compare in the scaled coordinates (rad, rad/s over omega)
    A = analytic * scale[None, :] / scale[:, None]
    B = fd * scale[None, :] / scale[:, None]
    # (measured: 7e-5 at rtol 1e-12, 2e-4 at 1e-11, the same for h = 1e-5 ... 1e-7: integration error)
    assert np.max(np.abs(A - B)) < 2e-4
    # Floquet multipliers: the spectral radius of the map's derivative, as the solver reports it
    rho_fd = np.max(np.abs(np.linalg.eigvals(B)))
    assert np.max(np.abs(np.linalg.eigvals(A))) == pytest.approx(rho_fd, abs=1e-4)
    assert coupled.floquet_max_abs == pytest.approx(rho_fd, abs=1e-3)


def test_section_map_voltage_column_equals_finite_differences(coupled, motor, linkage):
    """The voltage as a constant variational coordinate: Phi's column is d(section map)/dV at a fixed
    section state, against central differences of the map at V +- dV; the other columns unchanged."""
    from flapmech.actuator.drivetrain.model import NV
    from flapmech.solvers.drivetrain.section import SECTION_UNKNOWNS, Train

    x, s = coupled.section_state, coupled.section_lock_states
    V = motor.voltage_V
    train = Train(coupled.design, motor, linkage, 0.0, 1e-12, 1e-3)
    rev = train.revolution(x, s, with_var=True, voltage_column=True)
    assert rev.Phi.shape == (NV + 1, 10)
    assert np.allclose(rev.Phi[:NV, :9], train.revolution(x, s, with_var=True).Phi, rtol=0, atol=1e-12)
    assert np.array_equal(rev.Phi[NV], np.eye(10)[9])  # dV/dt = 0: V stays V
    dV = 1e-5 * V
    ends = [Train(coupled.design, motor.with_voltage(V + sg * dV), linkage, 0.0, 1e-12, 1e-3).revolution(x, s)
            for sg in (1, -1)]
    assert ends[0].s_end == ends[1].s_end == rev.s_end and ends[0].n_events == ends[1].n_events == rev.n_events
    fd = (ends[0].y_end[SECTION_UNKNOWNS] - ends[1].y_end[SECTION_UNKNOWNS]) / (2 * dV)
    w = x[0]
    scale = np.array([w, 1, 1, w, w, 1, 1, w, w])  # rad, rad/s over omega, per volt
    assert np.max(np.abs(fd / scale)) > 0.1  # the voltage moves the orbit
    # (measured: 7e-6 of the largest, the same for dV = 1e-4 ... 1e-6 V)
    assert np.max(np.abs((rev.Phi[SECTION_UNKNOWNS, 9] - fd) / scale)) < 1e-4 * np.max(np.abs(fd / scale))


def test_steady_state_is_periodic_for_an_independent_long_integration(coupled, motor, linkage):
    """Lift and power of the periodic orbit against scipy's DOP853 marching 5 revolutions from it."""
    from flapmech.actuator.drivetrain.model import IL, IR, Q_ELEC
    from flapmech.solvers.drivetrain.section import Train
    from reference import reference_revolution

    train = Train(coupled.design, motor, linkage, 0.0, 1e-10, 1e-3)
    x, s = coupled.section_state.copy(), coupled.section_lock_states
    lift = elec = period = 0.0
    for _ in range(5):
        T, y, s, _ = reference_revolution(train, x, s, rtol=1e-10)
        lift += y[IL] + y[IR]
        elec += y[Q_ELEC]
        period += T
        x = y[[1, 2, 3, 4, 5, 6, 7, 8, 9]]
    assert lift / period == pytest.approx(coupled.total_lift_N, rel=1e-5)
    assert elec / period == pytest.approx(coupled.electrical_power_W, rel=1e-5)
    assert 5 / period == pytest.approx(coupled.mean_crank_speed_hz, rel=1e-6)
    assert np.max(np.abs(x - coupled.section_state) / np.abs(coupled.section_state).clip(1.0)) < 1e-5


# ------------------------------------------------------------- (1) the constant-speed limit

def _constant_speed_wing(osc, lever, y0, t1, capture=1e-3):
    """One wing at constant crank speed with scipy's DOP853, lever(t) -> (phi, phi_dot), as
    tests/reference.py does for the sinusoid; returns the final 8-state."""
    p, r, c, dr = osc.kernel_args
    y = np.zeros(N_STATE)
    y[:4] = y0
    s = 0 if abs(y[1]) < p[PSI_STAR] else (1 if y[1] > 0 else -1)
    t = 0.0
    while t < t1 - 1e-15:
        def fun(tt, yy, s=s):
            dy = np.empty(N_STATE)
            wing_rhs(*lever(tt), yy, p, r, c, dr, s, dy)
            return dy

        off = min(lock_region(lever(t)[0], y, s, p, r, c, dr), 0.0) - 1e-13

        def leave(tt, yy, s=s, off=off):
            return lock_region(lever(tt)[0], yy, s, p, r, c, dr) - off

        leave.terminal, leave.direction = True, -1
        sol = solve_ivp(fun, (t, t1), y, method="DOP853", rtol=1e-10, atol=1e-12, events=[leave])
        assert sol.success
        t, y = sol.t[-1], sol.y[:, -1].copy()
        if sol.status == 1:
            s = int(lock_transition(lever(t)[0], y, s, p, r, c, dr, capture))
    return y


def test_huge_flywheel_holds_the_speed_and_the_wings_follow_the_linkage_at_that_speed(resonant, motor, linkage):
    res = drivetrain_steady_state(VehicleParts(resonant, motor, linkage, 1e-2))  # I_1 = 6 kg m^2
    assert res.converged
    assert res.speed_ripple < 1e-6
    w = res.mean_crank_speed_rad_s
    # the wings' periodic cycle is the constant-speed one of the real (non-sinusoidal) lever motion,
    # integrated independently: the linkage module's numpy kinematics, scipy, one wing at a time
    osc = Oscillator.from_design(res.design)
    x = res.section_state
    for side, y0, cycle in ((0, x[1:5], res.left), (1, x[5:9], res.right)):
        def lever(t, side=side):
            angles = linkage.flap_angles(w * t)
            ratios = linkage.flap_transmission_ratio(w * t)
            return float(angles[side]), float(ratios[side]) * w

        y = _constant_speed_wing(osc, lever, y0, res.period_s)
        assert np.max(np.abs(y[:2] - y0[:2])) < 1e-6  # back on the section after one period
        assert np.max(np.abs(y[2:4] - y0[2:4])) / w < 1e-6
        assert y[4] / res.period_s == pytest.approx(cycle.mean_lift_N, rel=1e-6)
        assert y[5] / res.period_s == pytest.approx(cycle.mean_input_power_W, rel=1e-6)
    # and the speed is where the mean torques balance on the motor's line (Eq. 29)
    assert res.mean_load_torque_Nm == pytest.approx(load_torque_Nm(motor, w), rel=1e-6)


def test_huge_flywheel_on_a_sinusoidal_linkage_is_the_papers_drive(resonant, motor):
    amp = math.radians(30.0)
    rigid = drivetrain_steady_state(VehicleParts(resonant, motor, SinusoidalLinkage(amp), math.inf))
    assert rigid.converged and rigid.speed_ripple == 0.0
    res = drivetrain_steady_state(VehicleParts(resonant, motor, SinusoidalLinkage(amp), 1e-2), start=Warm(rigid))
    assert res.converged and res.speed_ripple < 1e-6
    assert res.mean_crank_speed_hz == pytest.approx(rigid.mean_crank_speed_hz, rel=1e-7)  # I_1 -> inf
    assert res.total_lift_N == pytest.approx(rigid.total_lift_N, rel=1e-6)
    for name, value in res.left.to_dict().items():  # identical levers, identical wings
        assert getattr(res.right, name) == pytest.approx(value, rel=1e-6), name
    sim = flapmech.simulate(resonant.replace(drive=dict(amplitude_rad=amp)), res.mean_crank_speed_hz, 60)
    assert sim.cycle_to_cycle_change < 1e-8
    assert res.left.mean_lift_N == pytest.approx(sim.mean_lift_N, rel=1e-5)
    assert res.left.mean_input_power_W == pytest.approx(sim.mean_input_power_W, rel=1e-5)
    assert res.left.flap_amplitude_deg == pytest.approx(sim.flap_amplitude_deg, rel=2e-4)  # sim: sampled
    # the two wings absorb what the motor delivers at that constant speed (Eq. 30)
    po = res.mean_load_torque_Nm * res.mean_crank_speed_rad_s
    assert res.total_input_power_W == pytest.approx(po, rel=1e-6)
    assert po == pytest.approx(float(load_torque_Nm(motor, res.mean_crank_speed_rad_s)) * res.mean_crank_speed_rad_s,
                               rel=1e-6)


# ---------------------------------------------------------------------- (2) energy balance

def test_energy_balance_over_one_steady_period(coupled, motor):
    assert motor.torque_constant_Nm_per_A == motor.back_emf_constant_V_s_per_rad  # premise: K_m = K_b
    assert coupled.speed_ripple > 0.5  # a strongly coupled case, not a constant-speed one
    supplied = coupled.electrical_power_W
    spent = coupled.copper_loss_W + coupled.friction_loss_W + coupled.total_input_power_W
    assert coupled.current_limiter_loss_W == 0.0
    assert spent == pytest.approx(supplied, rel=1e-6)
    assert coupled.motor_shaft_power_W == pytest.approx(coupled.friction_loss_W + coupled.total_input_power_W,
                                                        rel=1e-6)
    for wing in (coupled.left, coupled.right):
        assert wing.mean_aero_power_W + wing.mean_loss_power_W == pytest.approx(wing.mean_input_power_W, rel=1e-6)
    # I^2 R from the sampled current: the running integral is what the histories say
    R = motor.total_resistance_ohm
    assert np.mean(coupled.current_A ** 2) * R == pytest.approx(coupled.copper_loss_W, rel=1e-3)


# ------------------------------------------------------------ (3) on the torque-speed line

def test_mean_speed_lies_on_the_motor_torque_speed_line(coupled, motor):
    w_mean = coupled.mean_crank_speed_rad_s
    assert w_mean == pytest.approx(np.mean(coupled.crank_speed_rad_s), rel=1e-3)
    # the crank's angular momentum returns: mean Eq. (29) torque = mean load torque
    assert coupled.mean_motor_torque_Nm == pytest.approx(coupled.mean_load_torque_Nm, rel=1e-7)
    # Eq. (29) is linear in speed, so its mean over the ripple is the line at the mean speed
    assert coupled.mean_load_torque_Nm == pytest.approx(load_torque_Nm(motor, w_mean), rel=1e-6)
    assert coupled.min_crank_speed_hz < coupled.mean_crank_speed_hz < coupled.max_crank_speed_hz
    # peak current at the slowest crank (Eq. 28 falls with speed)
    i_min_speed = (motor.voltage_V - motor.gear_ratio * motor.back_emf_constant_V_s_per_rad
                   * TWO_PI * coupled.min_crank_speed_hz) / motor.total_resistance_ohm
    assert coupled.max_current_A == pytest.approx(i_min_speed, rel=1e-6)


def test_speed_ripple_costs_lift_against_the_ideal_drive(coupled, resonant, motor, linkage):
    cmp = compare_with_ideal_drive(result=coupled)
    assert cmp.frequency_hz == coupled.mean_crank_speed_hz
    # a crank that slows down in every power stroke delivers less than a steady one at the same mean
    assert cmp.lift_relative_difference < -0.05
    assert cmp.total_input_power_relative_difference < -0.05
    assert cmp.flap_amplitude_difference_deg < 0.0


# ------------------------------------------------------------------------ (4) flywheel sizing

def test_flywheel_sizing_reaches_the_ripple_target(light, motor, linkage):
    sized = size_flywheel(VehicleParts(light, motor, linkage), ripple_target=0.05)
    assert sized.converged
    assert sized.ripple == pytest.approx(0.05, rel=0.01)
    assert sized.result.speed_ripple == sized.ripple
    # more flywheel, less ripple, along every evaluation
    inertia, ripple = np.array(sorted(sized.evaluations)).T
    assert inertia[0] == 0.0 and ripple[0] > 0.05
    assert np.all(np.diff(ripple) < 0)
    # and the target is not reached with 20 % less
    less = drivetrain_steady_state(VehicleParts(light, motor, linkage, 0.8 * sized.flywheel_inertia_kg_m2),
                                   start=Warm(sized.result))
    assert less.converged and less.speed_ripple > 0.05
    # Eq. (26): a flywheel on the motor shaft is the same as a heavier rotor
    from dataclasses import replace

    heavy = replace(motor, motor_inertia_kg_m2=motor.motor_inertia_kg_m2 + 0.8 * sized.flywheel_inertia_kg_m2)
    same = drivetrain_steady_state(VehicleParts(light, heavy, linkage), start=Warm(less))
    assert same.crank_inertia_kg_m2 == pytest.approx(less.crank_inertia_kg_m2, rel=1e-12)
    assert same.speed_ripple == pytest.approx(less.speed_ripple, rel=1e-6)


# -------------------------------------------------------------------------- results, errors

def test_result_exports_and_plot(coupled):
    d = coupled.to_dict()
    assert d["converged"] is True and d["left"]["mean_lift_N"] == coupled.left.mean_lift_N
    assert d["total_lift_N"] == pytest.approx(coupled.left.mean_lift_N + coupled.right.mean_lift_N)
    json.dumps(d)
    ds = coupled.to_xarray()
    assert ds.sizes["time_s"] == coupled.time_s.size
    assert ds.attrs["mean_crank_speed_hz"] == coupled.mean_crank_speed_hz
    assert np.all(np.diff(ds["crank_angle_rad"].values) > 0) or coupled.min_crank_speed_hz <= 0
    fig = coupled.plot()
    assert len(fig.axes) == 3
    fig.savefig("/dev/null", format="png")
    with pytest.raises(InputError):
        coupled.plot(against="phase")


@pytest.mark.parametrize("solve, key", [
    (lambda d: drivetrain_steady_state(VehicleParts(d, flywheel_inertia_kg_m2=-1.0)), "flywheel_inertia_kg_m2"),
    (lambda d: drivetrain_steady_state(VehicleParts(d, linkage="fourbar")), "linkage"),
    (lambda d: drivetrain_steady_state(VehicleParts(d, motor=3.3)), "motor"),
    (lambda d: drivetrain_steady_state(VehicleParts(d), method=DriveTrainShooting(rtol=0.1)), "rtol"),
    (lambda d: drivetrain_steady_state(d), "vehicle"),
    (lambda d: drivetrain_steady_state(VehicleParts(d), start="rest"), "start"),
    (lambda d: drivetrain_steady_state(VehicleParts(d), start=Resonant(transient_revolutions=-1)),
     "transient_revolutions"),
    (lambda d: drivetrain_steady_state(VehicleParts(d), start=Warm(d)), "initial"),
])
def test_bad_input_raises_input_error(light, solve, key):
    with pytest.raises(InputError, match=key):
        solve(light)


# ---------------------------------------------------------------------------------- (5) CLI

@pytest.fixture
def cli(capsys):
    import flapmech.cli.drivetrain_cmd  # noqa: F401  (registers the command)
    from flapmech.cli import main

    def run(*argv):
        rc = main(list(argv))
        out, err = capsys.readouterr()
        return rc, out, err

    return run


@pytest.fixture(scope="module")
def light_file(light, tmp_path_factory):
    path = tmp_path_factory.mktemp("drivetrain") / "light.toml"
    flapmech.save_design(light, path)
    return path


def test_cli_json_keys(cli, light_file, tmp_path):
    png = tmp_path / "dt.png"
    rc, out, err = cli("drivetrain", str(light_file), "--json", "--plot", str(png))
    assert rc == 0, err
    data = json.loads(out)
    for key in ("mean_crank_speed_hz", "speed_ripple", "mean_current_A", "electrical_power_W",
                "total_input_power_W", "total_lift_N", "converged", "ideal_drive"):
        assert key in data, key
    assert data["converged"] is True
    ideal = data["ideal_drive"]
    assert ideal["frequency_hz"] == data["mean_crank_speed_hz"]
    for key in ("ideal_total_lift_N", "ideal_total_input_power_W", "ideal_flap_amplitude_deg",
                "lift_difference_N", "total_input_power_difference_W", "flap_amplitude_difference_deg"):
        assert key in ideal, key
    assert data["total_lift_N"] - ideal["ideal_total_lift_N"] == pytest.approx(ideal["lift_difference_N"])
    # the numbers hang together: V I = P_el, and the power split closes
    assert data["mean_current_A"] * 3.3 == pytest.approx(data["electrical_power_W"], rel=1e-9)
    assert data["copper_loss_W"] + data["friction_loss_W"] + data["total_input_power_W"] == pytest.approx(
        data["electrical_power_W"], rel=1e-6)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, key", [
    (("--flywheel", "-1"), "--flywheel"),
    (("--flywheel", "3 kg"), "--flywheel"),
    (("--flywheel", "1e-8", "--ripple-target", "0.05"), "--ripple-target"),
    (("--ripple-target", "0"), "--ripple-target"),
    (("--motor", "kp99"), "kp99"),
])
def test_cli_bad_input_is_one_line_and_exit_2(cli, argv, key):
    rc, out, err = cli("drivetrain", *argv)
    assert rc == 2
    assert out == ""
    assert err.count("\n") == 1 and key in err


def test_cli_non_convergence_exit_1_unless_json(cli, light_file, monkeypatch):
    import flapmech.solvers.drivetrain as dtm

    real = dtm.drivetrain_steady_state

    def hopeless(vehicle, start=None, method=None):
        return real(vehicle, start=start, method=DriveTrainShooting(tol=1e-300, max_iterations=1))

    monkeypatch.setattr(dtm, "drivetrain_steady_state", hopeless)
    rc, out, err = cli("drivetrain", str(light_file))
    assert rc == 1 and out == "" and err.count("\n") == 1 and "residual" in err
    rc, out, err = cli("drivetrain", str(light_file), "--json")
    assert rc == 0, err
    assert json.loads(out)["converged"] is False


@pytest.mark.parametrize("s", [(0, 0), (1, -1), (2, 0), (0, -2)])
def test_train_jacobian_equals_finite_differences(resonant, motor, linkage, s):
    """The drive train's Jacobian (variational coordinates: crank angle and speed, both wings'
    mechanics, the crank impulse) against central differences of its right-hand side, at random
    states of every lock state; the four-bar's d G / d theta_1 included."""
    from flapmech.actuator.drivetrain.model import (MV, N_TRAIN, NV, NV_V, PSI_STAR as _P, SUPPLY_V,
                                                    train_jacobian, train_rhs)
    from flapmech.solvers.drivetrain.section import Train

    train = Train(resonant, motor, linkage, 0.0, 1e-8, 1e-3)
    ws = (np.empty((4, 8)), np.empty((4, 4)), np.empty((2, 3)))
    rng = np.random.default_rng(7)
    sv = np.array(s, dtype=np.int64)
    psi_star = train.P[0][_P]
    for _ in range(5):
        y = np.zeros(N_TRAIN)
        y[0] = rng.uniform(0, TWO_PI)
        y[1] = rng.uniform(20, 120)
        for o, sk in ((2, s[0]), (6, s[1])):
            y[o] = rng.uniform(-1, 1)
            y[o + 2] = rng.uniform(-60, 60)
            if abs(sk) == 2:
                y[o + 1], y[o + 3] = np.sign(sk) * psi_star, 0.0
            elif sk == 0:
                y[o + 1], y[o + 3] = rng.uniform(-0.9, 0.9) * psi_star, rng.uniform(-60, 60)
            else:
                y[o + 1], y[o + 3] = np.sign(sk) * psi_star * rng.uniform(1.0, 1.1), rng.uniform(-60, 60)
        J = np.empty((NV, NV))
        train_jacobian(y, train.P, sv, J, ws)
        fd = np.empty((NV, NV))
        for j in range(NV):
            h = 1e-6 * max(1.0, abs(y[j]))
            yp, ym = y.copy(), y.copy()
            yp[j] += h
            ym[j] -= h
            dp, dm = np.empty(N_TRAIN), np.empty(N_TRAIN)
            train_rhs(yp, train.P, sv, dp, ws)
            train_rhs(ym, train.P, sv, dm, ws)
            fd[:, j] = (dp[:NV] - dm[:NV]) / (2 * h)
        for k in (2, 6):  # a held wing's psi, psi_dot are pinned: their columns are not used
            if abs(s[(k - 2) // 4]) == 2:
                fd[:, k + 1] = J[:, k + 1]
                fd[:, k + 3] = J[:, k + 3]
        scale = np.maximum(np.abs(fd).max(axis=1, keepdims=True), 1e-9)
        assert np.max(np.abs(J - fd) / scale) < 1e-5
        # with the supply voltage as a 12th coordinate: the same block, a zero row, d f / d V
        JV = np.empty((NV_V, NV_V))
        train_jacobian(y, train.P, sv, JV, ws)
        assert np.array_equal(JV[:NV, :NV], J) and not np.any(JV[SUPPLY_V])
        h = 1e-6 * train.P[4][MV]
        dfdv = []
        for sign in (1, -1):
            mp = train.P[4].copy()
            mp[MV] += sign * h
            d = np.empty(N_TRAIN)
            train_rhs(y, train.P[:4] + (mp, train.P[5]), sv, d, ws)
            dfdv.append(d[:NV])
        fd_v = (dfdv[0] - dfdv[1]) / (2 * h)
        assert np.any(fd_v != 0.0)
        assert np.max(np.abs(JV[:NV, SUPPLY_V] - fd_v)) < 1e-6 * np.max(np.abs(fd_v))
