"""The force actuator: a second drive kind, written as the paper's lever drive it is equivalent to.

A piezoelectric bimorph (or any linear actuator) is a displacement source x_s(t) = A sin(omega t)
behind its own stiffness k_a, with an effective mass m_a at its tip; a transmission of ratio T
(rad of flapping per m of tip travel, theta = T x) turns the tip's travel into the flapping angle,
and a flapping spring K_g (``springs.K_f1_Nm_per_rad``) ties the wing holder to the ground. The
wing, its rotation spring, lock and aerodynamics are the paper's.

The actuator adds, about the flap axis (virtual work of the tip force through x = theta / T),

    torque   k_a (x_s - theta / T) / T - K_g theta = K_a (T x_s - theta) - K_g theta,
    inertia  m_a / T^2 (kinetic energy m_a x_dot^2 / 2 = m_a theta_dot^2 / (2 T^2)),

with K_a = k_a / T^2 the actuator's stiffness reflected to the flap axis. The paper's drive applies
K_f1 (phi - theta) with phi = Phi_o sin(omega t) (Eq. 20, K_f2 = 0). The two are the same
equation of motion, exactly, for

    K_f1 = K_a + K_g,   Phi_o = K_a T A / (K_a + K_g),   J_h -> J_h + m_a / T^2,

since K_f1 (phi - theta) = K_a T x_s - (K_a + K_g) theta. The cycle-mean input power of Eq. 24
is the mean power of the source too: both are -K_a T A omega mean(theta cos omega t) on a
periodic orbit, although the instantaneous values differ (the equivalent lever also stores the
ground spring's energy). The identity needs linear springs (a cubic term on theta to ground is
not a cubic term on phi - theta), so the force actuator requires ``springs.K_f2_Nm_per_rad3`` = 0,
and a linear transmission (a bimorph's tip travel is small; a four-bar's non-linear ratio would
make T depend on theta). The kernel therefore integrates one system for both drive kinds.
"""

from __future__ import annotations

from dataclasses import dataclass

from flapmech.design import ACTUATOR_FIELDS, DRIVE_KINDS, FORCE_ACTUATOR, LEVER

__all__ = ["ACTUATOR_FIELDS", "DRIVE_KINDS", "FORCE_ACTUATOR", "LEVER", "LeverTerms", "is_force_actuator",
           "lever_terms", "reflected_inertia_kg_m2", "reflected_stiffness_Nm_per_rad"]


@dataclass(frozen=True)
class LeverTerms:
    """The flapping spring, the drive amplitude and the holder inertia the kernel integrates (SI).

    K_f1_Nm_per_rad, K_f2_Nm_per_rad3 : the flapping spring on delta = phi - theta (Eq. 20).
    amplitude_rad : Phi_o of phi = Phi_o sin(omega t).
    holder_inertia_kg_m2 : J_h of Eq. (18), the actuator's reflected mass included.
    """

    K_f1_Nm_per_rad: float
    K_f2_Nm_per_rad3: float
    amplitude_rad: float
    holder_inertia_kg_m2: float


def is_force_actuator(drive) -> bool:
    """Whether a ``[drive]`` section is a force actuator (unset ``kind``: the lever)."""
    return drive.kind == FORCE_ACTUATOR


def reflected_stiffness_Nm_per_rad(actuator_stiffness_N_per_m: float, transmission_ratio_rad_per_m: float) -> float:
    """K_a = k_a / T^2: the actuator's stiffness seen at the flap axis (N m/rad)."""
    return actuator_stiffness_N_per_m / transmission_ratio_rad_per_m ** 2


def reflected_inertia_kg_m2(actuator_mass_kg: float, transmission_ratio_rad_per_m: float) -> float:
    """m_a / T^2: the actuator's effective mass seen at the flap axis (kg m^2)."""
    return actuator_mass_kg / transmission_ratio_rad_per_m ** 2


def lever_terms(design) -> LeverTerms:
    """The paper's drive the kernel integrates for ``design``: its own for the lever, the exact
    equivalent (module docstring) for a force actuator.

    Parameters
    ----------
    design : Design
        Any design; its ``drive.kind`` decides.

    Returns
    -------
    LeverTerms
        K_f1 (N m/rad), K_f2 (N m/rad^3), Phi_o (rad), J_h (kg m^2).
    """
    dv, sp, w = design.drive, design.springs, design.wing
    if not is_force_actuator(dv):
        return LeverTerms(sp.K_f1_Nm_per_rad, sp.K_f2_Nm_per_rad3, dv.amplitude_rad, w.holder_inertia_kg_m2)
    T = dv.transmission_ratio_rad_per_m
    K_a = reflected_stiffness_Nm_per_rad(dv.actuator_stiffness_N_per_m, T)
    K = K_a + sp.K_f1_Nm_per_rad
    return LeverTerms(K_f1_Nm_per_rad=K, K_f2_Nm_per_rad3=0.0, amplitude_rad=K_a * T * dv.actuator_amplitude_m / K,
                      holder_inertia_kg_m2=w.holder_inertia_kg_m2 + reflected_inertia_kg_m2(dv.actuator_mass_kg, T))
