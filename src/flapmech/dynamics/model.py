"""The coupled 2-DOF wing oscillator (Eqs. 12-22): the one model every solver calls.

State y = (theta, psi, theta_dot, psi_dot, L, W_in, W_aero, W_loss): the first four are the
mechanics; the last four are running integrals of the lift L (N s), of the drive's input power
(Eq. 24), of the aerodynamic power given to the air and of the other losses (J): spar friction
plus the small energy the paper-law stop absorbs when it catches the wing (integrator.py), so
that cycle means come from the integrator at its own accuracy and the energy balance closes.

Equation of motion (Eq. 17), derived in :mod:`flapmech.dynamics.derivation` from the Lagrangian
of Eqs. (12)-(14):

    M(psi) q_dd + C(psi, q_d) + G(t, q) = Q(q, q_d)

    M = [[J_x sin^2 psi + J_z cos^2 psi + J_h, J_yz cos psi], [J_yz cos psi, J_y]]   (Eq. 18)
    C = [sin 2psi (J_x - J_z) theta_d psi_d - J_yz sin psi psi_d^2,
         -1/2 sin 2psi (J_x - J_z) theta_d^2]                                          (Eq. 19*)
    G = [-(K_f1 delta + K_f2 delta^3),
         M_w g z_w sin psi + K_r1 psi + K_r2 psi^3 + lock(psi)]                          (Eq. 20*)
    Q = [Q_theta^aero, Q_psi^aero - c_r psi_d]                                           (Eq. 21*)

(* signs as derived; the printed Eqs. 19-21 differ: docs/paper-discrepancies.md.) With the aero
term ``added_mass`` the air's kinetic energy joins T, which only raises J_z, J_yz and J_y
(aerodynamics/blade_element.py::added_inertia): M, C and the energy include the air set moving.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from flapmech.aerodynamics.blade_element import (A_MODEL, A_RHO, N_AERO, added_inertia, aero_block, loads,
                                                 loads_jacobian_sc, loads_sc)
from flapmech.design import Design
from flapmech.dynamics.force_actuator import lever_terms
from flapmech.dynamics.springs import (
    LOCK_LAW_IDS,
    flap_spring_energy,
    flap_spring_torque,
    lock_energy,
    lock_torque,
    rotation_spring_energy,
    rotation_spring_torque,
)
from flapmech.wing.geometry import MassProperties, Strips, mass_properties, strips

# Indices into the flat parameter vector of the compiled kernel. J_z, J_yz and J_y include the air's
# added inertias when the design's aero terms have ``added_mass`` (DJZ, DJYZ, DJY record them).
JX, JY, JZ, JYZ, JH, MGZ, KF1, KF2, KR1, KR2, KR3, PSI_STAR, LAW, CR, PHI0, OMEGA = range(16)
AERO_BLOCK = 16  # the blade-element kernel's parameters (aerodynamics/blade_element.py, offsets A_*)
RHO = AERO_BLOCK + A_RHO
AERO = AERO_BLOCK + A_MODEL
AERO_ON, DJZ, DJYZ, DJY = range(AERO_BLOCK + N_AERO, AERO_BLOCK + N_AERO + 4)
N_PARAMS = AERO_BLOCK + N_AERO + 4
N_STATE = 8  # 4 mechanical + 4 running integrals


# Kernel functions compiled with ``_nrt=False`` never allocate: without numba's reference counting
# the arrays they pass each other cost no atomic increments (those took ~40 % of a steady state;
# docs/benchmarks.md). A function that allocates keeps the default.


@njit(_nrt=False, cache=True)
def drive_angle(t, p):
    """phi(t) = Phi_o sin(omega t) and its rate (rad, rad/s)."""
    w = p[OMEGA]
    return p[PHI0] * math.sin(w * t), p[PHI0] * w * math.cos(w * t)


@njit(_nrt=False, cache=True)
def mass_matrix(psi, p):
    """Entries (M11, M12, M22) of the inertia matrix, Eq. (18) (kg m^2)."""
    return _mass_matrix(math.sin(psi), math.cos(psi), p)


@njit(_nrt=False, cache=True, inline="always")
def _mass_matrix(sp, cp, p):
    return p[JX] * sp * sp + p[JZ] * cp * cp + p[JH], p[JYZ] * cp, p[JY]


def flap_inertia_at_lock(p) -> float:
    """J(psi*) = J_x sin^2 psi* + J_z cos^2 psi* + J_h (kg m^2): the flapping entry M11 of Eq. (18)
    with the wing at its lock angle psi*, from the parameter vector ``p`` (``Oscillator.params``;
    J_z includes the air's added inertia where the aero terms have ``added_mass``). The inertia
    of the wings' flapping resonance sqrt(K_f1 / J(psi*)), the seed of the periodic solvers."""
    ps = p[PSI_STAR]
    return float(p[JX] * math.sin(ps) ** 2 + p[JZ] * math.cos(ps) ** 2 + p[JH])


@njit(_nrt=False, cache=True)
def velocity_terms(psi, theta_d, psi_d, p):
    """Centrifugal and Coriolis terms (C1, C2) of Eq. (19) as derived (N m)."""
    return _velocity_terms(math.sin(psi), math.cos(psi), theta_d, psi_d, p)


@njit(_nrt=False, cache=True, inline="always")
def _velocity_terms(sp, cp, theta_d, psi_d, p):
    s2 = 2.0 * sp * cp  # sin(2 psi)
    dj = p[JX] - p[JZ]
    c1 = s2 * dj * theta_d * psi_d - p[JYZ] * sp * psi_d * psi_d
    c2 = -0.5 * s2 * dj * theta_d * theta_d  # Eq. (19) prints +1/2
    return c1, c2


@njit(_nrt=False, cache=True)
def potential_terms(phi, theta, psi, p, s):
    """Potential terms (G1, G2) = dV/dq of Eq. (20) as derived, lever at ``phi``, lock state ``s`` (N m)."""
    return _potential_terms(phi, theta, psi, math.sin(psi), p, s)


@njit(_nrt=False, cache=True, inline="always")
def _potential_terms(phi, theta, psi, sp, p, s):
    g1 = -flap_spring_torque(phi - theta, p[KF1], p[KF2])  # Eq. (20) prints +
    g2 = (p[MGZ] * sp + rotation_spring_torque(psi, p[KR1], p[KR2])
          + lock_torque(psi, p[KR3], p[PSI_STAR], int(p[LAW]), s))
    return g1, g2


@njit(_nrt=False, cache=True)
def rhs(t, y, p, r, c, dr, s, dy):
    """Right-hand side dy/dt of the sinusoidally driven oscillator in lock state ``s``; writes ``dy``."""
    phi, phi_d = drive_angle(t, p)
    wing_rhs(phi, phi_d, y, p, r, c, dr, s, dy)


@njit(_nrt=False, cache=True)
def wing_rhs(phi, phi_d, y, p, r, c, dr, s, dy):
    """dy/dt of one wing whose driving lever is at ``phi`` moving at ``phi_d`` (any drive)."""
    theta = y[0]
    psi = y[1]
    th_d = y[2]
    ps_d = y[3]
    sp = math.sin(psi)
    cp = math.cos(psi)
    m11, m12, m22 = _mass_matrix(sp, cp, p)
    c1, c2 = _velocity_terms(sp, cp, th_d, ps_d, p)
    g1, g2 = _potential_terms(phi, theta, psi, sp, p, s)
    tau_f = -g1  # the flapping spring's torque on the holder
    qa_th = 0.0
    qa_ps = 0.0
    lift = 0.0
    if p[AERO_ON] != 0.0:
        qa_th, qa_ps, lift, _ = loads_sc(r, c, dr, cp, sp, th_d, ps_d, p, AERO_BLOCK)
    f1 = tau_f + qa_th - c1
    dy[0] = th_d
    if s == 2 or s == -2:
        # held at the lock: psi = +-psi*, psi_d = 0, the stop supplies what keeps it there
        dy[1] = 0.0
        dy[2] = f1 / m11
        dy[3] = 0.0
    else:
        f2 = qa_ps - p[CR] * ps_d - c2 - g2
        det = m11 * m22 - m12 * m12
        dy[1] = ps_d
        dy[2] = (m22 * f1 - m12 * f2) / det
        dy[3] = (m11 * f2 - m12 * f1) / det
    dy[4] = lift  # Eq. (23) integrand
    dy[5] = tau_f * phi_d  # Eq. (24) integrand
    dy[6] = -(qa_th * th_d + qa_ps * ps_d)
    dy[7] = p[CR] * ps_d * ps_d


@njit(cache=True)
def wing_jacobian(phi, y, p, r, c, dr, s, J):
    """d(theta_d, psi_d, theta_dd, psi_dd)/d(theta, psi, theta_d, psi_d) of :func:`wing_rhs` -> ``J`` (4x4).

    The exact derivative of the same equations (variational equations of the steady-state
    solver); ``tests/test_steady.py`` checks it against finite differences.
    """
    qa = np.empty((2, 3))
    wing_jacobian_into(phi, y, p, r, c, dr, s, J, qa)


@njit(_nrt=False, cache=True)
def wing_jacobian_into(phi, y, p, r, c, dr, s, J, qa):
    """:func:`wing_jacobian` with the aero-derivative scratch ``qa`` (2x3) given (no allocation)."""
    theta = y[0]
    psi = y[1]
    th_d = y[2]
    ps_d = y[3]
    for i in range(4):
        for k in range(4):
            J[i, k] = 0.0
    J[0, 2] = 1.0
    delta = phi - theta
    dtau_dth = -(p[KF1] + 3.0 * p[KF2] * delta * delta)
    sp_ = math.sin(psi)
    cp_ = math.cos(psi)
    m11, m12, m22 = _mass_matrix(sp_, cp_, p)
    c1, c2 = _velocity_terms(sp_, cp_, th_d, ps_d, p)
    g1, g2 = _potential_terms(phi, theta, psi, sp_, p, s)
    qa_th = 0.0
    qa_ps = 0.0
    if p[AERO_ON] != 0.0:
        qa_th, qa_ps = loads_jacobian_sc(r, c, dr, cp_, sp_, th_d, ps_d, p, AERO_BLOCK, qa)
    else:
        for i in range(2):
            for k in range(3):
                qa[i, k] = 0.0
    f1 = -g1 + qa_th - c1
    s2 = 2.0 * sp_ * cp_
    co2 = cp_ * cp_ - sp_ * sp_
    dj = p[JX] - p[JZ]
    # d f1 / d(theta, psi, theta_d, psi_d)
    df1 = (dtau_dth,
           qa[0, 0] - (2.0 * co2 * dj * th_d * ps_d - p[JYZ] * cp_ * ps_d * ps_d),
           qa[0, 1] - s2 * dj * ps_d,
           qa[0, 2] - (s2 * dj * th_d - 2.0 * p[JYZ] * sp_ * ps_d))
    if s == 2 or s == -2:
        # held at the stop: only theta moves, and psi, psi_d perturbations are frozen at zero
        J[2, 0] = df1[0] / m11
        J[2, 2] = df1[2] / m11
        J[0, 2] = 1.0
        return
    J[1, 3] = 1.0
    f2 = qa_ps - p[CR] * ps_d - c2 - g2
    dg2 = p[MGZ] * cp_ + p[KR1] + 3.0 * p[KR2] * psi * psi + (p[KR3] if s != 0 else 0.0)
    df2 = (0.0,
           qa[1, 0] - (-co2 * dj * th_d * th_d) - dg2,
           qa[1, 1] - (-s2 * dj * th_d),
           qa[1, 2] - p[CR])
    det = m11 * m22 - m12 * m12
    a1 = (m22 * f1 - m12 * f2) / det
    a2 = (m11 * f2 - m12 * f1) / det
    dm11 = s2 * dj
    dm12 = -p[JYZ] * sp_
    for k in range(4):
        g1k = df1[k]
        g2k = df2[k]
        if k == 1:  # M depends on psi: d(M^-1 f) = M^-1 (df - dM a)
            g1k -= dm11 * a1 + dm12 * a2
            g2k -= dm12 * a1
        J[2, k] = (m22 * g1k - m12 * g2k) / det
        J[3, k] = (m11 * g2k - m12 * g1k) / det


@njit(_nrt=False, cache=True)
def wing_aero(psi, theta_d, psi_d, p, r, c, dr):
    """(Q_theta, Q_psi, lift, drag) of every aero term of the design in ``p`` (the added mass is in
    the mass matrix); for drives that need one wing's lift."""
    return loads(r, c, dr, psi, theta_d, psi_d, p, AERO_BLOCK)


@njit(_nrt=False, cache=True)
def sliding_ratio(phi, y, p, r, c, dr, s):
    """Lock torque needed to hold psi at +-psi* with psi_d = 0, as a fraction of K_r3 psi*.

    The paper's lock (Eq. 22) jumps from 0 to K_r3 psi* at the lock angle. Where the air presses
    the wing against it with less than that, both sides' vector fields point into the switching
    surface and the motion slides along it (Filippov): the wing is held at psi* by a torque
    between the two one-sided values. The hold lasts while this ratio stays in [0, 1]; below 0
    the wing leaves the stop, above 1 it pushes into the lock.
    """
    sgn = 1.0 if s > 0 else -1.0
    psi = sgn * p[PSI_STAR]
    th_d = y[2]
    tau_f = flap_spring_torque(phi - y[0], p[KF1], p[KF2])
    m11, m12, _ = mass_matrix(psi, p)
    c1, c2 = velocity_terms(psi, th_d, 0.0, p)
    qa_th = 0.0
    qa_ps = 0.0
    if p[AERO_ON] != 0.0:
        qa_th, qa_ps, _, _ = wing_aero(psi, th_d, 0.0, p, r, c, dr)
    th_dd = (tau_f + qa_th - c1) / m11
    g2_free = p[MGZ] * math.sin(psi) + rotation_spring_torque(psi, p[KR1], p[KR2])
    lam = qa_ps - c2 - g2_free - m12 * th_dd
    return lam / (sgn * p[KR3] * p[PSI_STAR])


@njit(_nrt=False, cache=True)
def mechanical_energy(phi, y, p, s):
    """Kinetic (Eq. 12) plus potential (Eq. 14, lock as in springs.py) energy (J), lever at ``phi``."""
    psi = y[1]
    m11, m12, m22 = mass_matrix(psi, p)
    kin = 0.5 * (m11 * y[2] * y[2] + 2.0 * m12 * y[2] * y[3] + m22 * y[3] * y[3])
    pot = (-p[MGZ] * math.cos(psi) + flap_spring_energy(phi - y[0], p[KF1], p[KF2])
           + rotation_spring_energy(psi, p[KR1], p[KR2])
           + lock_energy(psi, p[KR3], p[PSI_STAR], int(p[LAW]), s))
    return kin + pot


@njit(_nrt=False, cache=True)
def lock_region(phi, yv, s, p, r, c, dr):
    """>= 0 while the state ``yv`` is inside the region of lock state ``s``."""
    psi_star = p[PSI_STAR]
    if s == 0:
        return psi_star - abs(yv[1])
    if s == 1:
        return yv[1] - psi_star
    if s == -1:
        return -yv[1] - psi_star
    sig = sliding_ratio(phi, yv, p, r, c, dr, s)  # held at the stop while 0 <= sig <= 1
    return min(sig, 1.0 - sig)


@njit(_nrt=False, cache=True)
def lock_transition(phi, yv, s, p, r, c, dr, capture):
    """The lock state after leaving region ``s`` at state ``yv``, lever at ``phi``; may pin yv onto the stop."""
    if s == 2 or s == -2:
        sig = sliding_ratio(phi, yv, p, r, c, dr, s)
        if sig < 0.5:
            return 0  # the air no longer holds the wing against the stop
        return 1 if s > 0 else -1  # pressed harder than the stop's jump: into the lock
    sgn = 1 if yv[1] > 0.0 else -1
    # Without a lock spring (K_r3 = 0) the stop exerts no torque and there is nothing to catch.
    if p[LAW] == 0 and capture > 0.0 and p[KR3] > 0.0:
        # A wing pressed onto the stop by the air bounces off the lock spring in ever smaller
        # bounces (their number grows without bound as they shrink). Once a bounce would rise
        # less than ``capture * psi*`` the wing is held at the stop: the sliding limit of the
        # bounces, reached without resolving them.
        keep1 = yv[1]
        keep2 = yv[2]
        keep3 = yv[3]
        e_before = mechanical_energy(phi, yv, p, s)
        m11, m12, m22 = mass_matrix(sgn * p[PSI_STAR], p)
        yv[1] = sgn * p[PSI_STAR]
        yv[2] = keep2 + m12 / m11 * keep3  # the stop's impulse acts on psi only: p_theta is kept
        yv[3] = 0.0
        sig = sliding_ratio(phi, yv, p, r, c, dr, 2 * sgn)
        if 0.0 < sig <= 1.0:
            hold = sig * p[KR3] * p[PSI_STAR]  # net torque pressing the wing onto the stop
            rise = 0.5 * (m22 - m12 * m12 / m11) * keep3 * keep3 / hold
            if rise <= capture * p[PSI_STAR]:
                yv[7] += e_before - mechanical_energy(phi, yv, p, 2 * sgn)  # absorbed by the stop
                return 2 * sgn
        yv[1] = keep1
        yv[2] = keep2
        yv[3] = keep3
    if s != 0:
        return 0
    return sgn


@njit(_nrt=False, cache=True)
def instantaneous_outputs(t, y, p, r, c, dr, out):
    """Lift (N), drag (N), drive torque (N m), input power (W), aero power (W) at one instant."""
    phi, phi_d = drive_angle(t, p)
    tau_f = flap_spring_torque(phi - y[0], p[KF1], p[KF2])
    qa_th = 0.0
    qa_ps = 0.0
    lift = 0.0
    drag = 0.0
    if p[AERO_ON] != 0.0:
        qa_th, qa_ps, lift, drag = wing_aero(y[1], y[2], y[3], p, r, c, dr)
    out[0] = lift
    out[1] = drag
    out[2] = tau_f
    out[3] = tau_f * phi_d
    out[4] = -(qa_th * y[2] + qa_ps * y[3])
    out[5] = phi


@njit(_nrt=False, cache=True)
def outputs_along(t, Y, p, r, c, dr, out):
    """:func:`instantaneous_outputs` at every row of a history ``Y`` (n x N_STATE) -> ``out`` (n x 6).

    Rows that are not finite (an integration that stopped early) give NaN.
    """
    for i in range(t.shape[0]):
        if math.isfinite(Y[i, 0]):
            instantaneous_outputs(t[i], Y[i], p, r, c, dr, out[i])
        else:
            out[i, :] = np.nan


@dataclass(frozen=True)
class Oscillator:
    """A design resolved into what the compiled kernel needs: the parameter vector and the strips.

    Build it with :meth:`from_design`. Switches turn physics off for the analytic checks
    (energy conservation, linear resonance, Duffing backbone).
    """

    design: Design
    params: np.ndarray
    strips: Strips
    mass: MassProperties

    @classmethod
    def from_design(cls, design: Design, *, aero: bool = True, friction: bool = True, drive: bool = True,
                    gravity: bool = True, frequency_hz: float | None = None) -> "Oscillator":
        w, sp, dv = design.wing, design.springs, design.drive
        mp = mass_properties(w)
        st = strips(w, design.aero.n_strips)
        f = dv.frequency_hz if frequency_hz is None else frequency_hz
        p = np.zeros(N_PARAMS)
        p[JX], p[JY], p[JZ], p[JYZ] = mp.Jx_kg_m2, mp.Jy_kg_m2, mp.Jz_kg_m2, mp.Jyz_kg_m2
        drive_terms = lever_terms(design)  # a force actuator as its exact lever equivalent
        p[JH] = drive_terms.holder_inertia_kg_m2
        p[MGZ] = mp.mass_kg * design.environment.gravity_m_s2 * mp.com_chord_offset_m if gravity else 0.0
        p[KF1], p[KF2] = drive_terms.K_f1_Nm_per_rad, drive_terms.K_f2_Nm_per_rad3
        p[KR1], p[KR2], p[KR3] = sp.K_r1_Nm_per_rad, sp.K_r2_Nm_per_rad3, sp.K_r3_Nm_per_rad
        p[PSI_STAR] = sp.lock_angle_rad
        p[LAW] = LOCK_LAW_IDS[sp.lock_law]
        p[CR] = sp.spar_friction_Nms_per_rad if friction else 0.0
        p[PHI0] = drive_terms.amplitude_rad if drive else 0.0
        p[OMEGA] = 2.0 * math.pi * f
        rho = design.environment.air_density_kg_m3
        x0 = w.pitch_axis_chord_fraction
        p[AERO_BLOCK:AERO_BLOCK + N_AERO] = aero_block(design.aero.model, design.aero.terms, rho, x0)
        p[AERO_ON] = 1.0 if aero else 0.0
        if aero and "added_mass" in design.aero.terms:
            # the air's kinetic energy has the form of a rigid body's: it adds to Eq. (18)'s inertias
            p[DJZ], p[DJYZ], p[DJY] = added_inertia(st, rho, x0)
            p[JZ] += p[DJZ]
            p[JYZ] += p[DJYZ]
            p[JY] += p[DJY]
        p.setflags(write=False)
        return cls(design, p, st, mp)

    def at_frequency(self, frequency_hz: float) -> "Oscillator":
        """The same oscillator driven at another frequency (itself at its own: it is immutable, and
        what it has prepared for the kernel carries over)."""
        w = 2.0 * math.pi * float(frequency_hz)
        if w == self.params[OMEGA]:
            return self
        p = self.params.copy()
        p[OMEGA] = w
        p.setflags(write=False)
        return Oscillator(self.design, p, self.strips, self.mass)

    def with_params(self, **values) -> "Oscillator":
        """A copy with raw kernel parameters changed, e.g. ``with_params(KF2=0.0)``."""
        p = self.params.copy()
        for k, v in values.items():
            p[globals()[k]] = v
        p.setflags(write=False)
        return Oscillator(self.design, p, self.strips, self.mass)

    @property
    def frequency_hz(self) -> float:
        return float(self.params[OMEGA] / (2.0 * math.pi))

    @property
    def kernel_args(self):
        return self.params, self.strips.r_m, self.strips.chord_m, self.strips.width_m

    @cached_property
    def writable_kernel_args(self):
        """:attr:`kernel_args` as writable copies, made once: the compiled integrator is typed for
        writable arrays (numba makes a read-only one another type) and never writes them."""
        return tuple(np.array(a) for a in self.kernel_args)

    def derivative(self, t: float, y, s: int = 0) -> np.ndarray:
        """dy/dt at one state (numpy in, numpy out)."""
        yy = np.zeros(N_STATE)
        yy[: len(y)] = y
        dy = np.zeros(N_STATE)
        rhs(float(t), yy, *self.kernel_args, int(s), dy)
        return dy

    def energy(self, t: float, y, s: int | None = None) -> float:
        """Mechanical energy (J); ``s`` defaults to the lock state of psi."""
        from flapmech.dynamics.springs import lock_state

        yy = np.zeros(N_STATE)
        yy[: len(y)] = y
        if s is None:
            s = lock_state(yy[1], self.params[PSI_STAR])
        phi, _ = drive_angle(float(t), self.params)
        return float(mechanical_energy(phi, yy, self.params, int(s)))

    def linear_natural_frequencies_hz(self) -> np.ndarray:
        """Natural frequencies of the free (lock-off) oscillator linearised about rest (Hz).

        Eigenvalues of M(0)^-1 K with K = diag(K_f1, K_r1 + M_w g z_w); psi* > 0 keeps the
        lock off near rest.
        """
        p = self.params
        m11, m12, m22 = p[JZ] + p[JH], p[JYZ], p[JY]
        M = np.array([[m11, m12], [m12, m22]])
        K = np.diag([p[KF1], p[KR1] + p[MGZ]])
        ev = np.linalg.eigvals(np.linalg.solve(M, K))
        return np.sort(np.sqrt(np.abs(ev.real))) / (2 * math.pi)

    def model_dict(self) -> dict:
        """The resolved model, SI, for every ``--json`` output (the ``"model"`` contract); a new dict
        each call."""
        m = self._model
        return {**m, "aero_terms": list(m["aero_terms"])}

    @cached_property
    def _model(self) -> dict:
        # every steady state carries the model; it does not depend on the drive frequency
        d, w, sp = self.design, self.design.wing, self.design.springs
        return dict(
            air_density_kg_m3=d.environment.air_density_kg_m3,
            gravity_m_s2=d.environment.gravity_m_s2,
            planform=w.planform,
            span_m=w.span_m,
            chord_m=w.chord_m,
            root_offset_m=w.root_offset_m,
            wing_mass_kg=self.mass.mass_kg,
            com_chord_offset_m=self.mass.com_chord_offset_m,
            Jx_kg_m2=self.mass.Jx_kg_m2,
            Jy_kg_m2=self.mass.Jy_kg_m2,
            Jz_kg_m2=self.mass.Jz_kg_m2,
            Jyz_kg_m2=self.mass.Jyz_kg_m2,
            holder_inertia_kg_m2=w.holder_inertia_kg_m2,
            K_f1_Nm_per_rad=sp.K_f1_Nm_per_rad,
            K_f2_Nm_per_rad3=sp.K_f2_Nm_per_rad3,
            K_r1_Nm_per_rad=sp.K_r1_Nm_per_rad,
            K_r2_Nm_per_rad3=sp.K_r2_Nm_per_rad3,
            K_r3_Nm_per_rad=sp.K_r3_Nm_per_rad,
            lock_angle_rad=sp.lock_angle_rad,
            lock_law=sp.lock_law,
            spar_friction_Nms_per_rad=sp.spar_friction_Nms_per_rad,
            drive_amplitude_rad=d.drive.amplitude_rad,
            aero_model=d.aero.model,
            aero_terms=list(d.aero.terms),
            pitch_axis_chord_fraction=w.pitch_axis_chord_fraction,
            added_Jz_kg_m2=float(self.params[DJZ]),
            added_Jyz_kg_m2=float(self.params[DJYZ]),
            added_Jy_kg_m2=float(self.params[DJY]),
            n_strips=d.aero.n_strips,
        )
