"""The force actuator (drive.kind = "force_actuator"): its equations written in the actuator's own
terms and integrated independently agree with the kernel's lever equivalent; its mean power is
the source's; bad files are refused in one line."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import flapmech
from flapmech.design import load_design, save_design
from flapmech.dynamics.force_actuator import lever_terms
from flapmech.dynamics.model import Oscillator
from flapmech.errors import InputError

K_A = 300.0  # N/m, the bimorph's stiffness
M_A = 4e-5  # kg, its effective tip mass
T_RATIO = 120.0  # rad/m
A_FREE = 3.5e-3  # m, free tip amplitude
K_G = 0.008  # N m/rad, flapping spring to ground


def actuated(**drive):
    d = flapmech.default_design().replace(aero=dict(n_strips=8))
    fields = dict(kind="force_actuator", actuator_stiffness_N_per_m=K_A, actuator_mass_kg=M_A,
                  transmission_ratio_rad_per_m=T_RATIO, actuator_amplitude_m=A_FREE, frequency_hz=8.0)
    fields.update(drive)
    # K_r3 = 0: no lock, so the independent integration below needs no switching
    return d.replace(drive=fields, springs=dict(K_f1_Nm_per_rad=K_G, K_f2_Nm_per_rad3=0.0, K_r3_Nm_per_rad=0.0))


def actuator_rhs(design):
    """d/dt (theta, psi, theta_dot, psi_dot) with the actuator as a tip force through x = theta / T:
    the wing's own generalized forces from the kernel with no flapping spring and no drive, the
    actuator's force, mass and the ground spring added here in the actuator's terms."""
    dv = design.drive
    bare = Oscillator.from_design(design)
    jh = design.wing.holder_inertia_kg_m2
    bare = bare.with_params(KF1=0.0, KF2=0.0, PHI0=0.0, JH=jh)
    mp = bare.mass
    omega = 2 * math.pi * dv.frequency_hz

    def mass_matrix(psi, j_holder):  # Eq. (18)
        return np.array([[math.sin(psi) ** 2 * mp.Jx_kg_m2 + math.cos(psi) ** 2 * mp.Jz_kg_m2 + j_holder,
                          math.cos(psi) * mp.Jyz_kg_m2],
                         [math.cos(psi) * mp.Jyz_kg_m2, mp.Jy_kg_m2]])

    def f(t, y):
        acc0 = bare.derivative(t, y)[2:4]
        q_wing = mass_matrix(y[1], jh) @ acc0  # the wing's generalized forces without the drive
        x_tip = y[0] / dv.transmission_ratio_rad_per_m
        force = dv.actuator_stiffness_N_per_m * (dv.actuator_amplitude_m * math.sin(omega * t) - x_tip)
        torque = force / dv.transmission_ratio_rad_per_m - design.springs.K_f1_Nm_per_rad * y[0]
        m = mass_matrix(y[1], jh)
        m[0, 0] += dv.actuator_mass_kg * (1.0 / dv.transmission_ratio_rad_per_m) ** 2  # x_dot = theta_dot / T
        acc = np.linalg.solve(m, q_wing + np.array([torque, 0.0]))
        return [y[2], y[3], acc[0], acc[1]]

    return f


def test_kernel_matches_the_actuator_written_in_its_own_terms():
    d = actuated()
    sim = flapmech.simulate(d, cycles=2, method=flapmech.Transient(rtol=1e-10, samples_per_cycle=50))
    ref = solve_ivp(actuator_rhs(d), (0.0, sim.t[-1]), np.zeros(4), t_eval=sim.t, rtol=1e-10, atol=1e-12,
                    method="DOP853")
    assert ref.success
    assert np.max(np.abs(sim.theta_rad)) > math.radians(20)  # a real stroke, not a trivial agreement
    assert np.max(np.abs(sim.psi_rad)) > math.radians(10)
    assert np.max(np.abs(sim.theta_rad - ref.y[0])) < 1e-6
    assert np.max(np.abs(sim.psi_rad - ref.y[1])) < 1e-6


def test_mean_input_power_is_the_sources():
    d = actuated()
    ss = flapmech.steady_state(d)
    assert ss.converged
    omega = 2 * math.pi * d.drive.frequency_hz
    t = ss.t[:-1]
    theta = ss.theta_rad[:-1]
    x_s = A_FREE * np.sin(omega * t)
    force = K_A * (x_s - theta / T_RATIO)  # the bimorph's force on the transmission
    p_source = float(np.mean(force * A_FREE * omega * np.cos(omega * t)))
    assert ss.mean_input_power_W > 0
    assert ss.mean_input_power_W == pytest.approx(p_source, rel=2e-3)


def test_equivalent_lever_of_a_stiff_actuator_and_no_ground_spring_is_the_source_through_T():
    # k_a -> infinity with K_g = 0: the tip follows the source, theta -> T x_s, Phi_o -> T A
    d = actuated(actuator_stiffness_N_per_m=1e9).replace(springs=dict(K_f1_Nm_per_rad=0.0))
    lt = lever_terms(d)
    assert lt.amplitude_rad == pytest.approx(T_RATIO * A_FREE, rel=1e-12)
    d_lever = flapmech.default_design()
    assert lever_terms(d_lever).K_f1_Nm_per_rad == d_lever.springs.K_f1_Nm_per_rad
    assert lever_terms(d_lever).amplitude_rad == d_lever.drive.amplitude_rad


def test_toml_round_trip(tmp_path):
    d = actuated()
    p = save_design(d, tmp_path / "bimorph.toml")
    assert load_design(p) == d


@pytest.mark.parametrize("edit, key", [
    ("actuator_mass_kg = ", "actuator_mass_kg"),
    ("K_f2_Nm_per_rad3 = ", "K_f2_Nm_per_rad3"),
])
def test_bad_force_actuator_files_get_one_line(tmp_path, edit, key):
    text = actuated().to_toml()
    lines = []
    for line in text.splitlines():
        if line.startswith(edit):
            if key == "K_f2_Nm_per_rad3":
                lines.append("K_f2_Nm_per_rad3 = 1e-4")
            continue
        lines.append(line)
    p = tmp_path / "bad.toml"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as err:
        load_design(p)
    msg = str(err.value)
    assert "\n" not in msg and "bad.toml" in msg and key in msg


def test_a_vehicle_refuses_a_force_actuator_drive():
    # a vehicle's motor drives the lever through its four-bar: there is no bimorph to drive
    from flapmech.vehicle import Vehicle

    d = actuated()
    with pytest.raises(InputError, match="force_actuator") as err:
        Vehicle(wing=d.wing, springs=d.springs, drive=d.drive, aero=d.aero)
    assert err.value.key == "drive.kind"
