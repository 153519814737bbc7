"""The coupled drive train: motor, crank, double four-bar and both wings as one system.

Beyond the paper. Sec. III drives each wing with an ideal sinusoid ``phi = Phi_o sin(omega t)`` at a
constant crank speed, and Sec. IV treats the motor (Eqs. 25-30) as if the load torque were steady.
Here the crank speed is a state: the motor's torque (Eq. 28, quasi-static electrics, no inductance)
accelerates the crank inertia I_1 against its friction B_1 (Eqs. 25-27) and against the torque the
two wings' flapping springs feed back through the linkage, and the levers follow the linkage's real
kinematics at whatever speed the crank has.

Model
-----
Crank (Eq. 25), with an optional flywheel of inertia I_fw on the motor shaft (Eq. 26)::

    (I_1 + n^2 I_fw) d omega_1/dt = n K_m I - B_1 omega_1 - tau_l
    I = (V - n K_b omega_1) / R                                         (Eq. 28)
    tau_l = sum_w G_w(theta_1) tau_w,   tau_w = K_f1 delta_w + K_f2 delta_w^3,  delta_w = phi_w - theta_w

``phi_w(theta_1)`` is wing w's lever angle: its rocker's rotation about the rocker's cycle mean, signed
wing-up positive on both sides so that left and right are mirror images
(``DoubleFourBar.flap_angles``); ``G_w = d phi_w / d theta_1`` is the transmission ratio
(``DoubleFourBar.flap_transmission_ratio``), so the lever rate is ``G_w omega_1`` and ``tau_l``
follows from virtual work on massless, frictionless links (the paper neglects link inertia and
four-bar friction too). Each wing is the one wing model, ``flapmech.dynamics.model.wing_rhs``, with
the lock rules ``lock_region`` / ``lock_transition``; both wings share the design (mirror images).

State: crank angle theta_1 (rad), crank speed omega_1 (rad/s), each wing's 8-component state
(``model.py``: theta, psi, theta_dot, psi_dot, and the running integrals of lift, input, aero and
loss power), and running integrals of the drive train's powers and torques (``_Q_*`` below).

Periodic steady state
---------------------
The system is autonomous: its period is one crank revolution at the mean speed the motor settles
at, unknown beforehand. ``drivetrain_steady_state`` shoots on the Poincare section theta_1 = 0 (mod
2 pi): the map takes (omega_1, both wings' (theta, psi, theta_dot, psi_dot)) at the section to their
values one revolution later, and Newton's method (finite-difference Jacobian, Broyden updates,
Deuflhard's monotonicity test) drives the difference to zero, after a transient from the
constant-speed solution. One revolution is integrated by a compiled Dormand-Prince 5(4) (the
tableau of ``flapmech.dynamics.integrator``) that stops exactly where either wing leaves its lock
region and where the crank reaches the section, or, with ``method="scipy"``, by scipy's DOP853 with
each wing's lock region and the section as terminal events (as ``tests/reference.py`` does for one
wing): the independent check, about six times slower.

Sign conventions: crank speed positive in the direction the motor drives under +V (CCW seen from
the front, ``flapmech.actuator.linkage``); ``tau_l`` positive opposing that rotation; the current
positive when the supply delivers power.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numba import njit

from flapmech.aerodynamics.blade_element import wing_loads
from flapmech.design import Design
from flapmech.dynamics.model import (
    AERO,
    AERO_ON,
    KF1,
    KF2,
    PSI_STAR,
    RHO,
    Oscillator,
    lock_region,
    lock_transition,
    wing_rhs,
)
from flapmech.dynamics.dopri5 import dense as _train_dense
from flapmech.dynamics.dopri5 import dense1 as _train_dense1
from flapmech.dynamics.dopri5 import error_norm, solution, stage_state
from flapmech.dynamics.springs import flap_spring_torque, lock_state
from flapmech.errors import ConvergenceError, InputError, check_range

__all__ = [
    "DriveTrainSteadyState",
    "FlywheelSizing",
    "IdealDriveComparison",
    "SinusoidalLinkage",
    "WingCycle",
    "compare_with_ideal_drive",
    "drivetrain_steady_state",
    "lever_kinematics",
    "size_flywheel",
]

TWO_PI = 2.0 * math.pi

# ---- layout of the drive-train state ------------------------------------------------------------
TH1, W1 = 0, 1  # crank angle (rad), crank speed (rad/s)
WL, WR = 2, 10  # first index of the left / right wing's 8-component state (model.py layout)
_Q_ELEC = 18  # int V I dt (J): electrical energy from the supply, Eq. (30)
_Q_COPPER = 19  # int I^2 R dt (J)
_Q_FRICTION = 20  # int B_1 omega_1^2 dt (J), Eq. (27)
_Q_IMPULSE = 21  # int (n K_m I - B_1 omega_1 - tau_l) dt (N m s): I_1 times the speed change
_Q_MOTOR_TORQUE = 22  # int (n K_m I - B_1 omega_1) dt (N m s): the torque of Eq. (29) at the crank
_Q_LOAD_TORQUE = 23  # int tau_l dt (N m s)
_Q_LIMITER = 24  # int (V - I R - n K_b omega_1) I dt (J): dissipated by a current limiter
_Q_SHAFT = 25  # int n K_m I omega_1 dt (J): mechanical power the motor delivers to the crank
N_TRAIN = 26

# ---- motor parameter vector (crank-referred) ---------------------------------------------------
MV, MR, MNKM, MNKB, MB1, MINV_I1, MILIM = range(7)
_N_MOTOR = 7

# ---- linkage parameter vector ------------------------------------------------------------------
LK_KIND, LK_AMP = 0, 1  # kind: 0 ideal sinusoid (amplitude LK_AMP), 1 double four-bar
_LK_LEFT, _LK_RIGHT = 2, 12  # per side: a, b, c, d, ground angle, branch sign, crank phase,
_LK_SIDE = 10  # wrap reference, mean rocker angle, flap sign
_N_LINKAGE = 2 + 2 * _LK_SIDE

#: Integrators of one revolution: the compiled Dormand-Prince 5(4) of this module, or scipy's DOP853.
METHODS = ("compiled", "scipy")

# Event functions cross zero this far past a region's boundary (rad for psi, or the fraction of
# K_r3 psi* of the held state): far below the integrator's tolerances.
_REGION_EPS = 1e-13


# =================================================================================================
# Linkage kinematics
# =================================================================================================

@dataclass(frozen=True)
class SinusoidalLinkage:
    """An ideal crank-to-lever drive: both levers at ``Phi_o sin(theta_1)``.

    The paper's assumption (Sec. III) as a linkage: lever angle ``phi = Phi_o sin(theta_1)`` and
    transmission ratio ``G = d phi / d theta_1 = Phi_o cos(theta_1)`` for both wings, so that at a
    constant crank speed omega it is exactly ``flapmech.simulate``'s drive at omega / 2 pi.

    Parameters
    ----------
    amplitude_rad : float
        Phi_o (rad), in (0, pi/2). Default 30 deg.
    """

    amplitude_rad: float = math.radians(30.0)

    def __post_init__(self):
        object.__setattr__(self, "amplitude_rad", check_range(self.amplitude_rad, "amplitude_rad", 0.0, math.pi / 2,
                                                              lo_open=True, hi_open=True, unit="rad"))

    def flap_angles(self, crank_angle_rad):
        """(left, right) lever angles (rad, wing-up positive) at crank angle theta_1 (rad)."""
        phi = self.amplitude_rad * np.sin(np.asarray(crank_angle_rad, dtype=float))
        return phi, phi.copy()

    def flap_transmission_ratio(self, crank_angle_rad):
        """(left, right) d(lever angle)/d(crank angle) (dimensionless)."""
        g = self.amplitude_rad * np.cos(np.asarray(crank_angle_rad, dtype=float))
        return g, g.copy()

    @property
    def symmetry_error_rad(self) -> float:
        return 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "sinusoidal", "amplitude_deg": math.degrees(self.amplitude_rad)}


def _linkage_vector(linkage) -> np.ndarray:
    """The parameter vector of ``lever_kinematics`` for a linkage object."""
    from flapmech.actuator.fourbar import branch_sign
    from flapmech.actuator.linkage import CYCLE_SAMPLES, DoubleFourBar

    lk = np.zeros(_N_LINKAGE)
    if isinstance(linkage, SinusoidalLinkage):
        lk[LK_KIND] = 0.0
        lk[LK_AMP] = linkage.amplitude_rad
    elif isinstance(linkage, DoubleFourBar):
        lk[LK_KIND] = 1.0
        lk[LK_AMP] = linkage.amplitude_rad
        # the same cycle mean as DoubleFourBar.flap_angles: CYCLE_SAMPLES equally spaced crank angles
        theta = TWO_PI * np.arange(CYCLE_SAMPLES) / CYCLE_SAMPLES
        left_angles, right_angles = linkage.rocker_angles(theta)
        for o, side, phase, angles, flap_sign in (
                (_LK_LEFT, linkage.left, linkage.left_crank_phase_rad, left_angles, -1.0),
                (_LK_RIGHT, linkage.right, linkage.right_crank_phase_rad, right_angles, 1.0)):
            if not side.is_crank_rocker:
                raise InputError(f"each side must be a crank-rocker; this one is a {side.grashof}", key="linkage")
            lk[o:o + _LK_SIDE] = (side.crank_m, side.coupler_m, side.rocker_m, side.ground_m,
                                  side.ground_angle_rad, branch_sign(side.branch), phase,
                                  side.rocker_reference_rad, float(np.mean(angles)), flap_sign)
    else:
        raise InputError(f"must be a DoubleFourBar or a SinusoidalLinkage, got {type(linkage).__name__}",
                         key="linkage")
    lk.setflags(write=False)
    return lk


@njit(cache=True)
def _fourbar_lever(theta1, lk, o):
    """Lever angle (rad) and d(lever)/d(theta1) of one side of the double four-bar.

    The closed-form position and transmission ratio of ``flapmech.actuator.fourbar`` (``_solve``,
    ``transmission_ratio``) for a scalar crank angle, with the rocker angle wrapped as
    ``FourBar.rocker_angle`` does and signed as ``DoubleFourBar.flap_angles``.
    """
    a = lk[o]
    b = lk[o + 1]
    c = lk[o + 2]
    d = lk[o + 3]
    g = lk[o + 4]
    sgn = lk[o + 5]
    t2 = theta1 + lk[o + 6]
    rx = a * math.cos(t2) - d * math.cos(g)
    ry = a * math.sin(t2) - d * math.sin(g)
    s = math.sqrt(rx * rx + ry * ry)
    alpha = math.atan2(ry, rx)
    f1 = max(s + c - b, 0.0)
    f2 = max(s - c + b, 0.0)
    f3 = max(-s + c + b, 0.0)
    gamma = math.atan2(math.sqrt(f1 * f2 * f3 * (s + c + b)), c * c + s * s - b * b)
    t4 = alpha - sgn * gamma
    bx = d * math.cos(g) + c * math.cos(t4)
    by = d * math.sin(g) + c * math.sin(t4)
    t3 = math.atan2(by - a * math.sin(t2), bx - a * math.cos(t2))
    ratio = a * math.sin(t2 - t3) / (c * math.sin(t4 - t3))
    ref = lk[o + 7]
    x = math.pi - (t4 - ref)
    x = x - TWO_PI * math.floor(x / TWO_PI)
    t4w = math.pi - x + ref  # within +-pi of the rocker's mid-swing
    fs = lk[o + 9]
    return fs * (t4w - lk[o + 8]), fs * ratio


@njit(cache=True)
def lever_kinematics(theta1, lk):
    """(phi_left, G_left, phi_right, G_right): lever angles (rad) and d phi / d theta_1 at theta_1 (rad)."""
    if lk[LK_KIND] == 0.0:
        phi = lk[LK_AMP] * math.sin(theta1)
        g = lk[LK_AMP] * math.cos(theta1)
        return phi, g, phi, g
    phi_l, g_l = _fourbar_lever(theta1, lk, _LK_LEFT)
    phi_r, g_r = _fourbar_lever(theta1, lk, _LK_RIGHT)
    return phi_l, g_l, phi_r, g_r


# =================================================================================================
# The coupled right-hand side
# =================================================================================================

def _motor_vector(motor, flywheel_inertia_kg_m2: float) -> np.ndarray:
    mp = np.zeros(_N_MOTOR)
    n = motor.gear_ratio
    mp[MV] = motor.voltage_V
    mp[MR] = motor.total_resistance_ohm
    mp[MNKM] = n * motor.torque_constant_Nm_per_A
    mp[MNKB] = n * motor.back_emf_constant_V_s_per_rad
    mp[MB1] = motor.crank_friction_Nms_per_rad  # Eq. (27)
    i1 = motor.crank_inertia_kg_m2 + n * n * flywheel_inertia_kg_m2  # Eq. (26), flywheel on the motor shaft
    mp[MINV_I1] = 0.0 if math.isinf(i1) else 1.0 / i1
    mp[MILIM] = motor.current_limit_A
    mp.setflags(write=False)
    return mp


@njit(cache=True)
def motor_current(w, mp):
    """Motor current I (A) at crank speed ``w`` (rad/s), Eq. (28), clipped to the current limit."""
    i = (mp[MV] - mp[MNKB] * w) / mp[MR]  # Eq. (28)
    lim = mp[MILIM]
    return min(max(i, -lim), lim)


@njit(cache=True)
def train_rhs(Y, mp, lk, p, r, c, dr, s_l, s_r, dY):
    """dY/dt of the drive train; ``s_l``, ``s_r`` are the wings' lock states. Writes ``dY``."""
    w = Y[W1]
    phi_l, g_l, phi_r, g_r = lever_kinematics(Y[TH1], lk)
    wing_rhs(phi_l, g_l * w, Y[WL:WL + 8], p, r, c, dr, s_l, dY[WL:WL + 8])
    wing_rhs(phi_r, g_r * w, Y[WR:WR + 8], p, r, c, dr, s_r, dY[WR:WR + 8])
    # virtual work on the massless links: the crank supplies sum G_w tau_w
    tau_l = (g_l * flap_spring_torque(phi_l - Y[WL], p[KF1], p[KF2])
             + g_r * flap_spring_torque(phi_r - Y[WR], p[KF1], p[KF2]))
    i_free = (mp[MV] - mp[MNKB] * w) / mp[MR]  # Eq. (28)
    i = min(max(i_free, -mp[MILIM]), mp[MILIM])
    tau_m = mp[MNKM] * i  # n tau_m with tau_m = K_m I, Eq. (28)
    net = tau_m - mp[MB1] * w - tau_l
    dY[TH1] = w
    dY[W1] = net * mp[MINV_I1]  # Eq. (25)
    dY[_Q_ELEC] = mp[MV] * i  # Eq. (30)
    dY[_Q_COPPER] = i * i * mp[MR]
    dY[_Q_FRICTION] = mp[MB1] * w * w
    dY[_Q_IMPULSE] = net
    dY[_Q_MOTOR_TORQUE] = tau_m - mp[MB1] * w
    dY[_Q_LOAD_TORQUE] = tau_l
    dY[_Q_LIMITER] = mp[MR] * (i_free - i) * i  # (V - I R - n K_b omega_1) I: zero unless clipped
    dY[_Q_SHAFT] = tau_m * w


@njit(cache=True)
def train_region(Y, side, s, lk, p, r, c, dr):
    """``lock_region`` of wing ``side`` (0 left, 1 right) in lock state ``s``: >= 0 inside."""
    phi_l, _, phi_r, _ = lever_kinematics(Y[TH1], lk)
    if side == 0:
        return lock_region(phi_l, Y[WL:WL + 8], s, p, r, c, dr)
    return lock_region(phi_r, Y[WR:WR + 8], s, p, r, c, dr)


@njit(cache=True)
def train_transition(Y, side, s, lk, p, r, c, dr, capture):
    """``lock_transition`` of wing ``side``; may pin that wing's state in ``Y`` onto the stop."""
    phi_l, _, phi_r, _ = lever_kinematics(Y[TH1], lk)
    if side == 0:
        return lock_transition(phi_l, Y[WL:WL + 8], s, p, r, c, dr, capture)
    return lock_transition(phi_r, Y[WR:WR + 8], s, p, r, c, dr, capture)


@njit(cache=True)
def _sample_outputs(Y, mp, lk, p, r, c, dr, out):
    """Instantaneous outputs at one state: current (A), load torque (N m), levers (rad), lifts (N)."""
    w = Y[W1]
    phi_l, g_l, phi_r, g_r = lever_kinematics(Y[TH1], lk)
    out[0] = motor_current(w, mp)
    out[1] = (g_l * flap_spring_torque(phi_l - Y[WL], p[KF1], p[KF2])
              + g_r * flap_spring_torque(phi_r - Y[WR], p[KF1], p[KF2]))
    out[2] = phi_l
    out[3] = phi_r
    lift_l = 0.0
    lift_r = 0.0
    if p[AERO_ON] != 0.0:
        lift_l = wing_loads(r, c, dr, Y[WL + 1], Y[WL + 2], Y[WL + 3], p[RHO], int(p[AERO]))[2]
        lift_r = wing_loads(r, c, dr, Y[WR + 1], Y[WR + 2], Y[WR + 3], p[RHO], int(p[AERO]))[2]
    out[4] = lift_l
    out[5] = lift_r


# =================================================================================================
# Compiled integrator of one revolution
# =================================================================================================
# The Dormand-Prince 5(4) pair with its quartic dense output, as flapmech.dynamics.integrator
# steps one wing; here it steps the whole drive train and stops exactly where either wing leaves
# its lock region and where the crank reaches the section theta_1 = 2 pi.

_EV_LEFT, _EV_RIGHT, _EV_SECTION = 0, 1, 2
REV_OK, REV_MAX_STEPS, REV_STEP_TOO_SMALL, REV_NOT_FINITE, REV_NO_REVOLUTION = range(5)
_REV_STATUS_TEXT = {REV_OK: "ok", REV_MAX_STEPS: "maximum number of steps reached",
                    REV_STEP_TOO_SMALL: "step size underflow", REV_NOT_FINITE: "state became non-finite",
                    REV_NO_REVOLUTION: "the crank did not complete a revolution (stalled?)"}


@njit(cache=True)
def _train_step(Y, h, mp, lk, p, r, c, dr, s_l, s_r, K, Ynew, atol, rtol):
    """One DP5(4) step from Y with K[0] = f(Y) given; returns the scaled error norm."""
    ytmp = np.empty(Y.shape[0])
    for i in range(1, 6):
        stage_state(Y, h, K, i, ytmp)
        train_rhs(ytmp, mp, lk, p, r, c, dr, s_l, s_r, K[i])
    solution(Y, h, K, Ynew)
    train_rhs(Ynew, mp, lk, p, r, c, dr, s_l, s_r, K[6])
    return error_norm(Y, Ynew, h, K, atol, rtol)


@njit(cache=True)
def _event_value(Y, h, K, th, ev, s_l, s_r, lk, p, r, c, dr, tmp):
    """>= 0 inside: the left / right wing's lock region or the section (2 pi - theta_1), at ``th``."""
    if ev == _EV_SECTION:
        return TWO_PI - _train_dense1(Y, h, K, th, TH1)
    s = s_l if ev == _EV_LEFT else s_r
    if s == 2 or s == -2:
        _train_dense(Y, h, K, th, tmp)
        return train_region(tmp, ev, s, lk, p, r, c, dr)
    o = WL if ev == _EV_LEFT else WR
    tmp[o + 1] = _train_dense1(Y, h, K, th, o + 1)
    return lock_region(0.0, tmp[o:o + 8], s, p, r, c, dr)  # psi alone decides: phi unused


@njit(cache=True)
def _first_crossing(Y, h, K, s_l, s_r, lk, p, r, c, dr, g0):
    """(fraction of the step, event) of the first exit from a region, or (-1, -1) if none."""
    tmp = np.zeros(Y.shape[0])
    prev_th = 0.0
    prev = g0.copy()
    cur = np.empty(3)
    for m in range(1, 9):
        th = m / 8.0
        hit = False
        for ev in range(3):
            cur[ev] = _event_value(Y, h, K, th, ev, s_l, s_r, lk, p, r, c, dr, tmp)
            if cur[ev] < 0.0:
                hit = True
        if hit:
            best_th = 2.0
            best_ev = -1
            for ev in range(3):
                if cur[ev] >= 0.0:
                    continue
                if prev[ev] < 0.0:
                    return 0.0, ev  # (numerically) outside at the start already
                a, fa, b, fb = prev_th, prev[ev], th, cur[ev]
                side = 0
                for _ in range(100):  # Illinois false position
                    x = (a * fb - b * fa) / (fb - fa)
                    fx = _event_value(Y, h, K, x, ev, s_l, s_r, lk, p, r, c, dr, tmp)
                    if fx < 0.0:
                        b, fb = x, fx
                        if side == -1:
                            fa *= 0.5
                        side = -1
                    else:
                        a, fa = x, fx
                        if side == 1:
                            fb *= 0.5
                        side = 1
                    if b - a < 1e-15:
                        break
                if b < best_th:  # just past the crossing, so the new region holds there
                    best_th = b
                    best_ev = ev
            return best_th, best_ev
        prev_th = th
        for ev in range(3):
            prev[ev] = cur[ev]
    return -1.0, -1


@njit(cache=True)
def _train_revolution(Y0, s_l0, s_r0, mp, lk, p, r, c, dr, rtol, atol, h0, h_max, t_max, capture,
                      t_out, Y_out, max_steps):
    """Integrate the drive train from theta_1 = 0 until theta_1 = 2 pi.

    Writes the state at the sorted times ``t_out`` into ``Y_out``. Returns
    (Y_end, s_l, s_r, t_end, status, n_steps, n_rejected, n_events).
    """
    n = Y0.shape[0]
    psi_star = p[PSI_STAR]
    Y = Y0.copy()
    Ynew = np.empty(n)
    K = np.empty((7, n))
    s_l = s_l0
    s_r = s_r0
    t = 0.0
    train_rhs(Y, mp, lk, p, r, c, dr, s_l, s_r, K[0])
    h = min(h0, h_max)
    n_out = t_out.shape[0]
    i_out = 0
    n_steps = 0
    n_rej = 0
    n_ev = 0
    zero_len = 0
    g0 = np.empty(3)
    while True:
        if n_steps + n_rej >= max_steps:
            return Y, s_l, s_r, t, REV_MAX_STEPS, n_steps, n_rej, n_ev
        if t >= t_max:
            return Y, s_l, s_r, t, REV_NO_REVOLUTION, n_steps, n_rej, n_ev
        if h < 1e-14 * max(1.0, t):
            return Y, s_l, s_r, t, REV_STEP_TOO_SMALL, n_steps, n_rej, n_ev
        err = _train_step(Y, h, mp, lk, p, r, c, dr, s_l, s_r, K, Ynew, atol, rtol)
        if not math.isfinite(err):
            h *= 0.2
            n_rej += 1
            for k in range(n):
                if not math.isfinite(Y[k]):
                    return Y, s_l, s_r, t, REV_NOT_FINITE, n_steps, n_rej, n_ev
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** -0.2)
            n_rej += 1
            continue
        h_next = h * min(10.0, max(0.2, 0.9 * err ** -0.2 if err > 0.0 else 10.0))
        g0[_EV_LEFT] = train_region(Y, 0, s_l, lk, p, r, c, dr)
        g0[_EV_RIGHT] = train_region(Y, 1, s_r, lk, p, r, c, dr)
        g0[_EV_SECTION] = TWO_PI - Y[TH1]
        th_e, ev = _first_crossing(Y, h, K, s_l, s_r, lk, p, r, c, dr, g0)
        if th_e < 0.0:
            zero_len = 0
            while i_out < n_out and t_out[i_out] <= t + h:
                _train_dense(Y, h, K, (t_out[i_out] - t) / h, Y_out[i_out])
                i_out += 1
            t += h
            Y[:] = Ynew
            K[0, :] = K[6, :]
            n_steps += 1
            h = min(h_next, h_max)
            continue
        h_e = th_e * h
        if h_e > 1e-13 * max(1.0, t):
            err = _train_step(Y, h_e, mp, lk, p, r, c, dr, s_l, s_r, K, Ynew, atol, rtol)
            # Newton on the step length, so the switch happens on the boundary itself and not
            # where the (less accurate) dense output put it
            s_ev = s_l if ev == _EV_LEFT else s_r
            if ev == _EV_SECTION:
                comp, rate, bnd = TH1, W1, TWO_PI
            else:
                o = WL if ev == _EV_LEFT else WR
                comp, rate = o + 1, o + 3
                bnd = psi_star if Ynew[comp] > 0.0 else -psi_star
            n_newton = 0 if (ev != _EV_SECTION and (s_ev == 2 or s_ev == -2)) else 4
            for _ in range(n_newton):
                res = Ynew[comp] - bnd
                if abs(res) <= 4e-16 * abs(bnd) or Ynew[rate] == 0.0 or not math.isfinite(err):
                    break
                h_try = h_e - res / Ynew[rate]
                if h_try <= 0.0 or h_try > 1.5 * h_e:
                    break
                h_e = h_try
                err = _train_step(Y, h_e, mp, lk, p, r, c, dr, s_l, s_r, K, Ynew, atol, rtol)
            if err > 1.0 or not math.isfinite(err):
                h = 0.5 * h_e
                n_rej += 1
                train_rhs(Y, mp, lk, p, r, c, dr, s_l, s_r, K[0])
                continue
            while i_out < n_out and t_out[i_out] <= t + h_e:
                _train_dense(Y, h_e, K, (t_out[i_out] - t) / h_e, Y_out[i_out])
                i_out += 1
            t += h_e
            Y[:] = Ynew
            n_steps += 1
            zero_len = 0
            h = min(h, h_max)
        else:
            zero_len += 1  # a switch at the current instant (a graze, or a start on the boundary)
        if ev == _EV_SECTION:
            return Y, s_l, s_r, t, REV_OK, n_steps, n_rej, n_ev
        n_ev += 1
        o = WL if ev == _EV_LEFT else WR
        if zero_len > 2:
            s_new = lock_state(Y[o + 1], psi_star)  # switching back and forth on the spot
        else:
            s_new = train_transition(Y, ev, s_l if ev == _EV_LEFT else s_r, lk, p, r, c, dr, capture)
        if ev == _EV_LEFT:
            s_l = s_new
        else:
            s_r = s_new
        train_rhs(Y, mp, lk, p, r, c, dr, s_l, s_r, K[0])


# =================================================================================================
# One revolution (the Poincare map)
# =================================================================================================

@dataclass
class _Revolution:
    period_s: float
    y_end: np.ndarray  # drive-train state at theta_1 = 2 pi
    s_end: tuple[int, int]
    segments: list  # (t0, t1, OdeSolution or None, s_l, s_r)
    n_events: int
    n_rhs: int
    samples: np.ndarray | None = None


class _Train:
    """A drive train resolved into kernel arrays, with the one-revolution integration."""

    def __init__(self, design: Design, motor, linkage, flywheel_inertia_kg_m2: float, rtol: float,
                 capture: float, method: str = "compiled"):
        if method not in METHODS:
            raise InputError(f"must be one of {', '.join(METHODS)}, got {method!r}", key="method")
        self.method = method
        self.design = design.replace(drive=dict(amplitude_rad=float(linkage.amplitude_rad)))
        self.osc = Oscillator.from_design(self.design)
        self.p, self.r, self.c, self.dr = self.osc.kernel_args
        self.motor = motor
        self.linkage = linkage
        self.flywheel_inertia_kg_m2 = flywheel_inertia_kg_m2
        self.crank_inertia_kg_m2 = motor.crank_inertia_kg_m2 + motor.gear_ratio ** 2 * flywheel_inertia_kg_m2
        self.mp = _motor_vector(motor, flywheel_inertia_kg_m2)
        self.lk = _linkage_vector(linkage)
        self.rtol = rtol
        self.capture = capture
        self.psi_star = float(self.p[PSI_STAR])

    def atol(self, w_ref: float) -> np.ndarray:
        a = np.full(N_TRAIN, self.rtol * 1e-9)  # running integrals: relative control
        a[TH1] = 1e-3 * self.rtol
        a[W1] = 1e-3 * self.rtol * w_ref
        for o in (WL, WR):
            a[o:o + 4] = 1e-3 * self.rtol * np.array([1.0, 1.0, w_ref, w_ref])
        return a

    def revolution(self, w0: float, y_l, y_r, s_l: int, s_r: int, *, dense: bool = False,
                   t_max: float | None = None) -> _Revolution:
        """Integrate from the section theta_1 = 0 to theta_1 = 2 pi (``dense``: keep dense output)."""
        if self.method == "scipy":
            return self._revolution_scipy(w0, y_l, y_r, s_l, s_r, dense=dense, t_max=t_max)
        return self._revolution_compiled(w0, y_l, y_r, s_l, s_r, t_max=t_max)

    def _start(self, w0, y_l, y_r):
        Y = np.zeros(N_TRAIN)
        Y[W1] = w0
        Y[WL:WL + 4] = y_l
        Y[WR:WR + 4] = y_r
        return Y

    def _revolution_compiled(self, w0, y_l, y_r, s_l, s_r, t_max=None, t_out=None):
        Y = self._start(w0, y_l, y_r)
        w_ref = max(abs(w0), 1.0)
        period = TWO_PI / w_ref
        if t_max is None:
            t_max = 20.0 * period
        t_out = np.zeros(0) if t_out is None else np.ascontiguousarray(t_out, dtype=float)
        Y_out = np.full((t_out.size, N_TRAIN), np.nan)
        y_end, sl, sr, t_end, status, n_steps, n_rej, n_ev = _train_revolution(
            Y, int(s_l), int(s_r), self.mp, self.lk, self.p, self.r, self.c, self.dr, float(self.rtol),
            self.atol(w_ref), period / 200.0, period / 40.0, float(t_max), float(self.capture), t_out, Y_out,
            5_000_000)
        if status != REV_OK:
            raise ConvergenceError(f"drive train: the integration of a revolution failed "
                                   f"({_REV_STATUS_TEXT.get(int(status), 'unknown')} at t = {t_end:.4g} s)")
        rev = _Revolution(float(t_end), y_end, (int(sl), int(sr)), [], int(n_ev), 7 * int(n_steps + n_rej))
        rev.samples = Y_out
        return rev

    def _revolution_scipy(self, w0, y_l, y_r, s_l, s_r, *, dense=False, t_max=None):
        from scipy.integrate import solve_ivp

        Y = self._start(w0, y_l, y_r)
        mp, lk, p, r, c, dr = self.mp, self.lk, self.p, self.r, self.c, self.dr
        w_ref = max(abs(w0), 1.0)
        atol = self.atol(w_ref)
        if t_max is None:
            t_max = 20.0 * TWO_PI / w_ref
        t = 0.0
        s = [int(s_l), int(s_r)]
        segments = []
        n_events = 0
        n_rhs = 0
        n_stall = 0
        first_step = None
        while True:
            sl, sr = s

            def fun(_t, yy, sl=sl, sr=sr):
                dy = np.empty(N_TRAIN)
                train_rhs(yy, mp, lk, p, r, c, dr, sl, sr, dy)
                return dy

            # A state that starts (to round-off) just outside its new region would never see the
            # region function cross zero: measure the crossing from where it starts instead, and a
            # hair below it, so that the root finder cannot stop at the start of a step inside
            # which a whole bounce takes place.
            g0 = [train_region(Y, k, s[k], lk, p, r, c, dr) for k in (0, 1)]
            off = [min(g, 0.0) - _REGION_EPS for g in g0]

            def leave_left(_t, yy, sl=sl, o=off[0]):
                return train_region(yy, 0, sl, lk, p, r, c, dr) - o

            def leave_right(_t, yy, sr=sr, o=off[1]):
                return train_region(yy, 1, sr, lk, p, r, c, dr) - o

            def section(_t, yy):
                return yy[TH1] - TWO_PI

            for ev in (leave_left, leave_right):
                ev.terminal, ev.direction = True, -1
            section.terminal, section.direction = True, 1
            sol = solve_ivp(fun, (t, t_max), Y, method="DOP853", rtol=self.rtol, atol=atol,
                            events=[leave_left, leave_right, section], dense_output=dense,
                            first_step=first_step)
            n_rhs += sol.nfev
            if not sol.success:
                raise ConvergenceError(f"drive train: the integrator failed ({sol.message}); try a looser rtol")
            t_new = float(sol.t[-1])
            segments.append((t, t_new, sol.sol if dense else None, sl, sr))
            if sol.t.size >= 3:
                first_step = float(sol.t[-2] - sol.t[-3])
            Y = sol.y[:, -1].copy()
            t = t_new
            if sol.status != 1:
                raise ConvergenceError(
                    f"drive train: the crank did not complete a revolution in {t_max:.3g} s (stalled?); "
                    "check that the motor can drive this wing")
            if sol.t_events[2].size:
                return _Revolution(t, Y, (s[0], s[1]), segments, n_events, n_rhs)
            stalled = t_new - segments[-1][0] <= 1e-13 * max(1.0, t_new)
            n_stall = n_stall + 1 if stalled else 0
            for k in (0, 1):
                if sol.t_events[k].size:
                    n_events += 1
                    if n_events > 200_000:
                        raise ConvergenceError("drive train: more than 200000 lock switches in one revolution")
                    if n_stall > 2:  # switching back and forth on the spot: let the angle decide
                        s[k] = int(lock_state(Y[WL + 1 if k == 0 else WR + 1], self.psi_star))
                    else:
                        s[k] = int(train_transition(Y, k, s[k], lk, p, r, c, dr, self.capture))

    def periodic_samples(self, x, s, n: int):
        """The revolution from section state ``x`` with ``n`` equally spaced samples in [0, T).

        Returns (rev, t, Y, out, extreme) with ``extreme(comp, sign)`` the largest ``sign * Y[comp]``
        over the period, refined between the samples.
        """
        if self.method == "scipy":
            rev = self.revolution(x[0], x[1:5], x[5:9], s[0], s[1], dense=True)
            t, Y = self._sample_scipy(rev, n)
        else:
            rev = self.revolution(x[0], x[1:5], x[5:9], s[0], s[1])
            t = rev.period_s * np.arange(n) / n
            # the integrator is deterministic: the second pass retraces the first and samples it
            rev = self._revolution_compiled(x[0], x[1:5], x[5:9], s[0], s[1], t_max=2.0 * rev.period_s, t_out=t)
            Y = rev.samples
        if not np.all(np.isfinite(Y)):
            raise ConvergenceError("drive train: sampling the periodic revolution failed")
        out = np.empty((n, 6))
        for i in range(n):
            _sample_outputs(Y[i], self.mp, self.lk, self.p, self.r, self.c, self.dr, out[i])
        dt = rev.period_s / n

        def extreme(comp, sign):
            v = sign * Y[:, comp]
            i = int(np.argmax(v))
            if self.method == "scipy":
                return self._extremum_scipy(rev, comp, t[i], 1.5 * dt, sign)
            # parabola through the largest sample and its neighbours (the history is periodic)
            a, b, c = v[i - 1], v[i], v[(i + 1) % n]
            den = a - 2.0 * b + c
            if den >= 0.0:
                return float(b)
            return float(b - 0.125 * (c - a) ** 2 / den)

        return rev, t, Y, out, extreme

    def _sample_scipy(self, rev: _Revolution, n: int):
        T = rev.period_s
        t = T * np.arange(n) / n
        Y = np.empty((n, N_TRAIN))
        k = 0
        for i, ti in enumerate(t):
            while k < len(rev.segments) - 1 and ti > rev.segments[k][1]:
                k += 1
            t0, t1, sol, _, _ = rev.segments[k]
            Y[i] = sol(min(max(ti, t0), t1))
        return t, Y

    def _extremum_scipy(self, rev: _Revolution, comp: int, t_guess: float, width: float, sign: float) -> float:
        """The largest ``sign * Y[comp]`` near ``t_guess`` on the dense output (a bounded search)."""
        from scipy.optimize import minimize_scalar

        T = rev.period_s

        def value(tt):
            tt = tt % T
            for t0, t1, sol, _, _ in rev.segments:
                if tt <= t1:
                    return float(sol(max(tt, t0))[comp])
            return float(rev.segments[-1][2](rev.segments[-1][1])[comp])

        res = minimize_scalar(lambda tt: -sign * value(tt), bounds=(t_guess - width, t_guess + width),
                              method="bounded", options={"xatol": 1e-12 * T})
        return max(sign * value(t_guess), -float(res.fun))


# =================================================================================================
# Results
# =================================================================================================

@dataclass(frozen=True)
class WingCycle:
    """One wing's cycle quantities in the periodic steady state (SI unless the name says deg).

    Attributes
    ----------
    flap_amplitude_deg : float
        max |theta| over the period (deg).
    rotation_max_deg : float
        max |psi| over the period (deg).
    mean_lift_N : float
        Cycle-mean lift (N), Eq. (23).
    input_power_W : float
        Mean power the lever puts into the flapping spring (W), Eq. (24) with the lever's real rate.
    aero_power_W : float
        Mean power given to the air (W).
    loss_power_W : float
        Mean spar friction plus lock-capture loss (W).
    """

    flap_amplitude_deg: float
    rotation_max_deg: float
    mean_lift_N: float
    input_power_W: float
    aero_power_W: float
    loss_power_W: float

    def to_dict(self) -> dict[str, float]:
        return dict(flap_amplitude_deg=self.flap_amplitude_deg, rotation_max_deg=self.rotation_max_deg,
                    mean_lift_N=self.mean_lift_N, input_power_W=self.input_power_W,
                    aero_power_W=self.aero_power_W, loss_power_W=self.loss_power_W)


_SCALARS = ("mean_crank_speed_hz", "period_s", "speed_ripple", "min_crank_speed_hz", "max_crank_speed_hz",
            "mean_current_A", "peak_current_A", "electrical_power_W", "copper_loss_W", "friction_loss_W",
            "current_limiter_loss_W", "motor_shaft_power_W", "wing_input_power_W", "mean_motor_torque_Nm",
            "mean_load_torque_Nm", "total_mean_lift_N", "crank_inertia_kg_m2", "flywheel_inertia_kg_m2",
            "converged", "residual", "iterations", "revolutions", "solve_time_s")

_HISTORIES = ("crank_angle_rad", "crank_speed_rad_s", "current_A", "load_torque_Nm", "phi_left_rad",
              "phi_right_rad", "theta_left_rad", "psi_left_rad", "theta_right_rad", "psi_right_rad",
              "lift_left_N", "lift_right_N")


@dataclass(frozen=True, eq=False)
class DriveTrainSteadyState:
    """The periodic steady state of the coupled drive train (SI; angles in rad unless 'deg').

    Means are over one period ``period_s`` = one crank revolution; the mean crank speed is exactly
    ``1 / period_s``. Powers are time means (W). ``left`` / ``right`` hold each wing's cycle.

    Attributes
    ----------
    mean_crank_speed_hz : float
        Mean crank speed = 1 / period (Hz, revolutions/s).
    speed_ripple : float
        (max - min) / mean crank speed (dimensionless).
    min_crank_speed_hz, max_crank_speed_hz : float
        Extremes of the crank speed over the period (Hz).
    mean_current_A, peak_current_A : float
        Mean and largest motor current (A), Eq. (28).
    electrical_power_W : float
        Mean V I drawn from the supply (W), Eq. (30).
    copper_loss_W : float
        Mean I^2 R (W), R including any battery resistance.
    friction_loss_W : float
        Mean B_1 omega_1^2 (W): motor, intermediate and crank shaft friction (Eq. 27).
    current_limiter_loss_W : float
        Mean power dissipated by the current limiter (W); 0 without one.
    motor_shaft_power_W : float
        Mean n K_m I omega_1 (W), the mechanical power the motor delivers to the crank.
    wing_input_power_W : float
        Mean power into both wings' flapping springs (W), the paper's P (Eq. 24) for the real lever rates.
    mean_motor_torque_Nm : float
        Mean of n K_m I - B_1 omega_1 (N m): the crank torque of Eq. (29), averaged over the ripple.
    mean_load_torque_Nm : float
        Mean tau_l (N m).
    total_mean_lift_N : float
        Both wings' mean lift (N).
    left, right : WingCycle
    crank_inertia_kg_m2, flywheel_inertia_kg_m2 : float
        I_1 including the flywheel (Eq. 26), and the flywheel on the motor shaft (kg m^2).
    converged : bool
        Whether the shooting residual fell below the tolerance.
    residual : float
        Infinity norm of the section residual over one revolution: each wing's change of theta and
        psi (rad) and of theta_dot and psi_dot divided by the section's crank speed (rad), and the
        crank speed's relative change (or, for a crank slower than a revolution, its mean net
        torque divided by b omega_1, b the slope of Eq. 29).
    iterations, revolutions : int
        Newton iterations, and crank revolutions integrated in all (transient, Jacobians, steps).
    solve_time_s : float
        Wall time of the solve (s).
    time_s, crank_angle_rad, crank_speed_rad_s, current_A, load_torque_Nm, phi_left_rad, phi_right_rad,
    theta_left_rad, psi_left_rad, theta_right_rad, psi_right_rad, lift_left_N, lift_right_N : ndarray
        One period of time histories at equally spaced times from the section theta_1 = 0.
    """

    mean_crank_speed_hz: float
    period_s: float
    speed_ripple: float
    min_crank_speed_hz: float
    max_crank_speed_hz: float
    mean_current_A: float
    peak_current_A: float
    electrical_power_W: float
    copper_loss_W: float
    friction_loss_W: float
    current_limiter_loss_W: float
    motor_shaft_power_W: float
    wing_input_power_W: float
    mean_motor_torque_Nm: float
    mean_load_torque_Nm: float
    total_mean_lift_N: float
    left: WingCycle
    right: WingCycle
    crank_inertia_kg_m2: float
    flywheel_inertia_kg_m2: float
    converged: bool
    residual: float
    iterations: int
    revolutions: int
    solve_time_s: float
    time_s: np.ndarray = field(repr=False)
    crank_angle_rad: np.ndarray = field(repr=False)
    crank_speed_rad_s: np.ndarray = field(repr=False)
    current_A: np.ndarray = field(repr=False)
    load_torque_Nm: np.ndarray = field(repr=False)
    phi_left_rad: np.ndarray = field(repr=False)
    phi_right_rad: np.ndarray = field(repr=False)
    theta_left_rad: np.ndarray = field(repr=False)
    psi_left_rad: np.ndarray = field(repr=False)
    theta_right_rad: np.ndarray = field(repr=False)
    psi_right_rad: np.ndarray = field(repr=False)
    lift_left_N: np.ndarray = field(repr=False)
    lift_right_N: np.ndarray = field(repr=False)
    section_state: np.ndarray = field(repr=False)  # (omega_1, left theta psi theta_d psi_d, right ...)
    section_lock_states: tuple[int, int] = field(repr=False)
    design: Design | None = field(default=None, repr=False)
    motor: Any = field(default=None, repr=False)
    linkage: Any = field(default=None, repr=False)

    @property
    def mean_crank_speed_rad_s(self) -> float:
        return TWO_PI * self.mean_crank_speed_hz

    @property
    def energy_balance_error(self) -> float:
        """(electrical - copper - limiter - friction - wing input) / electrical over the period.

        Zero for a periodic orbit when K_m = K_b (the crank's kinetic energy returns); the
        integrator's and the shooting's errors show up here.
        """
        rest = (self.copper_loss_W + self.current_limiter_loss_W + self.friction_loss_W
                + self.wing_input_power_W)
        return (self.electrical_power_W - rest) / self.electrical_power_W

    def to_dict(self, histories: bool = False) -> dict[str, Any]:
        """Scalars (SI, keys with units), both wings' cycles, and optionally the time histories."""
        out: dict[str, Any] = {k: getattr(self, k) for k in _SCALARS}
        out["converged"] = bool(self.converged)
        out["energy_balance_error"] = self.energy_balance_error
        out["left"] = self.left.to_dict()
        out["right"] = self.right.to_dict()
        if histories:
            out["time_s"] = self.time_s
            for k in _HISTORIES:
                out[k] = getattr(self, k)
        return out

    def to_xarray(self):
        """One period of time histories as an ``xarray.Dataset`` along ``time_s``; scalars as attrs."""
        import xarray as xr

        attrs: dict[str, Any] = {}
        for k, v in self.to_dict().items():
            if isinstance(v, dict):
                attrs.update({f"{k}_{kk}": vv for kk, vv in v.items()})
            else:
                attrs[k] = int(v) if isinstance(v, bool) else v
        return xr.Dataset({k: ("time_s", getattr(self, k)) for k in _HISTORIES},
                          coords={"time_s": self.time_s}, attrs=attrs)

    def plot(self, axes=None, against: str = "crank_angle"):
        """Crank speed, motor current and both wings' flapping angle over one period.

        Parameters
        ----------
        axes : sequence of 3 Axes, optional
            Where to draw; default a new Figure (no pyplot: safe under Agg).
        against : {"crank_angle", "time"}
            Abscissa: crank angle (deg) or time (s).

        Returns
        -------
        matplotlib.figure.Figure
        """
        if against not in ("crank_angle", "time"):
            raise InputError(f"must be 'crank_angle' or 'time', got {against!r}", key="against")
        if axes is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            fig = Figure(figsize=(7, 7), layout="constrained")
            FigureCanvasAgg(fig)
            axes = fig.subplots(3, 1, sharex=True)
        fig = axes[0].figure

        def closed(v):  # one full period: repeat the section at its end
            return np.append(v, v[0])

        x = (np.append(np.degrees(self.crank_angle_rad), 360.0) if against == "crank_angle"
             else np.append(self.time_s, self.period_s))
        ax = axes[0]
        ax.plot(x, closed(self.crank_speed_rad_s / TWO_PI), color="C0", lw=1.8)
        from flapmech.viz.style import label_hline, legend_outside

        label_hline(ax, self.mean_crank_speed_hz, f"mean {self.mean_crank_speed_hz:.3g} Hz\nripple "
                    f"{100 * self.speed_ripple:.3g} %", color="C0", ls="--")
        ax.set_ylabel("crank speed (Hz)")
        ax.set_title(f"coupled drive train, flywheel {self.flywheel_inertia_kg_m2:.3g} kg m$^2$"
                     + ("" if self.converged else " (NOT converged)"))
        ax = axes[1]
        ax.plot(x, closed(self.current_A), color="C3", lw=1.8)
        label_hline(ax, self.mean_current_A, f"mean\n{self.mean_current_A:.3g} A", color="C3", ls="--")
        ax.set_ylabel("motor current (A)")
        ax = axes[2]
        ax.plot(x, closed(np.degrees(self.theta_left_rad)), color="C0", lw=1.8, label=r"left $\theta$")
        ax.plot(x, closed(np.degrees(self.theta_right_rad)), color="C1", lw=1.2, ls="--", label=r"right $\theta$")
        ax.plot(x, closed(np.degrees(self.phi_right_rad)), color="0.5", lw=0.8, ls=":", label="right lever φ\n(four-bar)")
        ax.set_ylabel("flapping angle (deg)")
        ax.set_xlabel("crank angle (deg)" if against == "crank_angle" else "time (s)")
        legend_outside(ax)
        for a in axes:
            a.grid(alpha=0.3)
        return fig


# =================================================================================================
# Defaults and the constant-speed initial guess
# =================================================================================================

@lru_cache(maxsize=1)
def _default_linkage():
    from flapmech.actuator.linkage import synthesize_double_fourbar

    return synthesize_double_fourbar()


def _resolve(design, motor, linkage):
    from flapmech.actuator.motor import MotorGearbox, load_motor
    from flapmech.design import default_design

    design = default_design() if design is None else design
    if not isinstance(design, Design):
        raise InputError(f"must be a Design, got {type(design).__name__}", key="design")
    motor = load_motor("kp00") if motor is None else motor
    if isinstance(motor, str):
        motor = load_motor(motor)
    if not isinstance(motor, MotorGearbox):
        raise InputError(f"must be a MotorGearbox or a preset name, got {type(motor).__name__}", key="motor")
    linkage = _default_linkage() if linkage is None else linkage
    _linkage_vector(linkage)  # validates
    return design, motor, linkage


def _ideal_wing_state(design: Design, frequency_hz: float, warm):
    """One wing on the ideal drive at ``frequency_hz``: (mean input power W, state at t = 0 mod T, warm).

    The periodic solver ``flapmech.steady_state`` where it exists and converges (warm-started
    from ``warm`` = (t0, y0) of a neighbouring speed), else a ``flapmech.simulate`` transient.
    """
    import flapmech
    from flapmech.dynamics.simulate import run, simulate

    if hasattr(flapmech, "steady_state"):
        try:
            ss = flapmech.steady_state(design, frequency_hz, initial=warm)
            if not ss.converged and warm is not None:
                ss = flapmech.steady_state(design, frequency_hz)
            if ss.converged:
                osc = Oscillator.from_design(design, frequency_hz=frequency_hz)
                T = 1.0 / frequency_hz
                t0 = float(ss.section_time_s)
                t1 = T * math.ceil(t0 / T - 1e-9)
                y = np.asarray(ss.section_state, dtype=float)[:4]
                if t1 > t0:
                    tr = run(osc, y, t0, t1)
                    y = tr.y_end[:4] if tr.ok else np.full(4, np.nan)
                if np.all(np.isfinite(y)):
                    return float(ss.mean_input_power_W), np.array(y), (t0, np.asarray(ss.section_state)[:4].copy())
        except (AttributeError, TypeError, ConvergenceError):
            pass  # another interface, or no convergence: simulate instead
    y0 = None if warm is None else warm[1]
    sim = simulate(design, frequency_hz, 20 if y0 is None else 12, y0=y0, samples_per_cycle=16)
    y = np.array([sim.theta_rad[-1], sim.psi_rad[-1], sim.theta_dot_rad_s[-1], sim.psi_dot_rad_s[-1]])
    if not np.all(np.isfinite(y)):
        raise ConvergenceError(f"the constant-speed guess at {frequency_hz:.4g} Hz failed ({sim.solver_message})")
    return float(sim.mean_input_power_W), y, (0.0, y)


def _constant_speed_guess(train: _Train, f_guess_hz: float | None):
    """Crank speed (Hz) and wing state (theta, psi, theta_d, psi_d) at theta_1 = 0 from the ideal drive.

    The wings run on the ideal sinusoid at the linkage's amplitude and a constant speed. Without
    ``f_guess_hz`` the speed is where the motor's output power (Eq. 30) first falls to what both
    wings absorb, sweeping up from low speed with warm starts: the operating point a slow spin-up
    from rest reaches.
    """
    from flapmech.actuator.motor import crank_speed_for_load_rad_s, output_power_W

    design, motor = train.design, train.motor

    def surplus(f, warm):
        pw, y, warm = _ideal_wing_state(design, f, warm)
        return float(output_power_W(motor, TWO_PI * f)) - 2.0 * pw, y, warm

    if f_guess_hz is not None:
        _, y, _ = _ideal_wing_state(design, f_guess_hz, None)
        return f_guess_hz, y
    f_nl = crank_speed_for_load_rad_s(motor, 0.0) / TWO_PI
    grid = f_nl * np.arange(1, 17) / 16.0
    prev = None
    warm = None
    for f in grid:
        s_k, y_k, w_k = surplus(f, warm)
        if s_k <= 0.0:
            if prev is None:  # the wings absorb more than the motor gives even at low speed
                lo, s_lo, w_lo = 0.0, float(output_power_W(motor, 0.0)), None
            else:
                lo, s_lo, w_lo = prev
            hi, s_hi, w_hi, y_hi = f, s_k, w_k, y_k
            break
        prev = (f, s_k, w_k)
        warm = w_k
    else:  # cannot happen: at the no-load speed the motor gives nothing
        return grid[-1], y_k
    side = 0
    f_best, s_best, y_best = hi, s_hi, y_hi
    for _ in range(8):  # Illinois regula falsi on the power balance
        f = (lo * s_hi - hi * s_lo) / (s_hi - s_lo)
        near = w_lo if (f - lo) < (hi - f) and w_lo is not None else w_hi
        s_f, y_f, w_f = surplus(f, near)
        if abs(s_f) < abs(s_best):
            f_best, s_best, y_best = f, s_f, y_f
        if abs(s_f) <= 1e-6 * float(output_power_W(motor, TWO_PI * f)):
            break
        if s_f > 0.0:
            lo, s_lo, w_lo = f, s_f, w_f
            if side == 1:
                s_hi *= 0.5
            side = 1
        else:
            hi, s_hi, w_hi = f, s_f, w_f
            if side == -1:
                s_lo *= 0.5
            side = -1
    return f_best, y_best


# =================================================================================================
# Shooting
# =================================================================================================

class _Shooting:
    """Newton's method on the Poincare map theta_1 = 0 -> 2 pi.

    Unknowns (scaled): omega_1 / w_ref and, per wing, theta, psi, theta_d / w_ref, psi_d / w_ref, with
    psi and psi_d left out for a wing held at its stop (they are pinned there). Residual: the
    speed equation and each wing's four state differences over one revolution. The speed
    equation is (omega_1(T) - omega_1(0)) / w_ref when the crank's own time constant is shorter
    than a revolution, else the crank's angular impulse over the revolution divided by T b w_ref
    (b: the slope of Eq. 29), which stays well conditioned as I_1 -> infinity (exactly: the mean net
    torque) and is computed as a running integral, free of cancellation.
    """

    def __init__(self, train: _Train, w_ref: float):
        self.train = train
        self.w_ref = w_ref
        _, b = train.motor.load_line
        self.impulse_scale = TWO_PI * b  # T_ref b w_ref with T_ref = 2 pi / w_ref
        self.use_impulse = train.crank_inertia_kg_m2 >= TWO_PI / w_ref * b
        self.n_rev = 0

    def _scale(self):
        return np.array([1.0, 1.0, 1.0 / self.w_ref, 1.0 / self.w_ref])

    def free_mask(self, s):
        m = np.ones(9, dtype=bool)
        for k, o in ((0, 1), (1, 5)):
            if abs(s[k]) == 2:
                m[o + 1] = m[o + 3] = False  # psi, psi_d of a held wing
        return m

    def to_z(self, x, mask):
        z = np.concatenate([[x[0] / self.w_ref], x[1:5] * self._scale(), x[5:9] * self._scale()])
        return z[mask]

    def from_z(self, z, mask, x_template):
        full = np.concatenate([[x_template[0] / self.w_ref], x_template[1:5] * self._scale(),
                               x_template[5:9] * self._scale()])
        full[mask] = z
        return np.concatenate([[full[0] * self.w_ref], full[1:5] / self._scale(), full[5:9] / self._scale()])

    def evaluate(self, x, s):
        self.n_rev += 1
        rev = self.train.revolution(x[0], x[1:5], x[5:9], s[0], s[1])
        y = rev.y_end
        if self.use_impulse:
            f_w = y[_Q_IMPULSE] / self.impulse_scale
        else:
            f_w = (y[W1] - x[0]) / self.w_ref
        sc = self._scale()
        F = np.concatenate([[f_w], (y[WL:WL + 4] - x[1:5]) * sc, (y[WR:WR + 4] - x[5:9]) * sc])
        return F, rev

    def next_state(self, x, rev):
        """The state one revolution later (the fixed-point iteration's step)."""
        y = rev.y_end
        w = y[W1]
        if self.use_impulse and self.train.mp[MINV_I1] == 0.0:
            _, b = self.train.motor.load_line
            w = x[0] + y[_Q_IMPULSE] / rev.period_s / b
        return np.concatenate([[w], y[WL:WL + 4], y[WR:WR + 4]])

    def jacobian(self, x, s, F0, mask, h=1e-6):
        z0 = self.to_z(x, mask)
        J = np.empty((F0.size, z0.size))
        for j in range(z0.size):
            z = z0.copy()
            z[j] += h
            Fj, _ = self.evaluate(self.from_z(z, mask, x), s)
            J[:, j] = (Fj - F0) / h
        return J

    def solve(self, x, s, tol, max_iterations):
        """Newton iterations from section state ``x`` with lock states ``s``.

        Steps are damped by Deuflhard's natural monotonicity test (the simplified Newton
        correction must shrink), which does not care how the residual's components are scaled;
        the Jacobian is kept with Broyden updates while the iteration contracts well.
        """
        F, rev = self.evaluate(x, s)
        J = None
        mask = self.free_mask(s)
        it = 0
        while it < max_iterations:
            if rev.s_end != tuple(s):
                # the lock state at the section changed: take one revolution's state and restart
                x, s = self.next_state(x, rev), rev.s_end
                mask = self.free_mask(s)
                F, rev = self.evaluate(x, s)
                J = None
                it += 1
                continue
            if float(np.max(np.abs(F))) <= tol:
                return x, s, F, rev, it, True
            it += 1
            if J is None:
                J = self.jacobian(x, s, F, mask)
            z = self.to_z(x, mask)
            dz = np.linalg.lstsq(J, -F, rcond=None)[0]
            n_dz = float(np.linalg.norm(dz))
            lam = 1.0
            accepted = False
            while lam >= 1.0 / 16.0:
                x_new = self.from_z(z + lam * dz, mask, x)
                F_new, rev_new = self.evaluate(x_new, s)
                if rev_new.s_end != tuple(s):
                    break
                dz_bar = np.linalg.lstsq(J, -F_new, rcond=None)[0]
                theta = float(np.linalg.norm(dz_bar)) / n_dz if n_dz > 0.0 else 0.0
                if theta <= 1.0 - 0.25 * lam or float(np.max(np.abs(F_new))) <= tol:
                    accepted = True
                    break
                lam *= 0.5
            if accepted:
                step = lam * dz
                if lam == 1.0 and theta < 0.25:
                    J = J + np.outer(F_new - F - J @ step, step) / float(step @ step)  # Broyden
                else:
                    J = None  # a poor contraction: rebuild the Jacobian where we are
                x, F, rev = x_new, F_new, rev_new
            else:
                # no acceptable step along the Newton direction: march one revolution instead
                x = self.next_state(x, rev)
                F, rev = self.evaluate(x, s)
                J = None
        ok = rev.s_end == tuple(s) and float(np.max(np.abs(F))) <= tol
        return x, s, F, rev, it, ok


# =================================================================================================
# Public solvers
# =================================================================================================

def drivetrain_steady_state(design: Design | None = None, motor=None, linkage=None, *,
                            flywheel_inertia_kg_m2: float = 0.0, initial: DriveTrainSteadyState | None = None,
                            initial_crank_speed_hz: float | None = None, transient_revolutions: int = 3,
                            rtol: float = 1e-9, tol: float = 1e-8, max_iterations: int = 25,
                            samples: int = 720, capture: float = 1e-3,
                            method: str = "compiled") -> DriveTrainSteadyState:
    """Periodic steady state of motor, crank, double four-bar and both wings, coupled.

    Parameters
    ----------
    design : Design, optional
        One wing (both wings are identical mirror images). Default ``flapmech.default_design()``.
        Its ``drive.amplitude_rad`` is replaced by the linkage's rocker amplitude
        (``linkage.amplitude_rad``) and ``drive.frequency_hz`` is not used: the crank speed is
        whatever the motor settles at.
    motor : MotorGearbox or str, optional
        Motor and gearbox (or a preset name). Default ``load_motor('kp00')``.
    linkage : DoubleFourBar or SinusoidalLinkage, optional
        Crank-to-lever kinematics. Default ``synthesize_double_fourbar()`` (30 deg).
    flywheel_inertia_kg_m2 : float
        Flywheel on the motor shaft (kg m^2), >= 0; adds n^2 I_fw to I_1 (Eq. 26). ``math.inf``
        holds the crank speed constant at the speed where the mean torques balance.
    initial : DriveTrainSteadyState, optional
        Warm start from a solved state (skips the constant-speed guess and the transient).
    initial_crank_speed_hz : float, optional
        Start the constant-speed guess at this crank speed (Hz) instead of searching the
        power balance; picks another periodic orbit where there are several.
    transient_revolutions : int
        Revolutions of the coupled model integrated after the constant-speed guess, >= 0.
    rtol : float
        Relative tolerance of the integrator.
    tol : float
        Convergence tolerance on the infinity norm of the scaled section residual.
    max_iterations : int
        Newton iterations at most.
    samples : int
        Time-history samples over the period.
    capture : float
        Bounce-capture threshold of the paper-law lock, as a fraction of psi* (``model.lock_transition``).
    method : {"compiled", "scipy"}
        Integrator of one revolution: this module's compiled Dormand-Prince 5(4), stopping exactly at
        every lock switch and at the section, or scipy's DOP853 with terminal events (slower; the
        independent check).

    Returns
    -------
    DriveTrainSteadyState
        ``converged`` says whether the residual reached ``tol``; a non-converged result is still
        returned (the caller decides; the CLI raises ``ConvergenceError`` unless ``--json``).

    Raises
    ------
    InputError
        Bad arguments.
    ConvergenceError
        The integration itself failed (e.g. the crank stalls and never completes a revolution).
    """
    t_start = time.perf_counter()
    design, motor, linkage = _resolve(design, motor, linkage)
    fw = float(flywheel_inertia_kg_m2) if isinstance(flywheel_inertia_kg_m2, (int, float)) else flywheel_inertia_kg_m2
    if not (isinstance(fw, float) and math.isinf(fw) and fw > 0):
        fw = check_range(fw, "flywheel_inertia_kg_m2", 0.0, unit="kg m^2")
    rtol = check_range(rtol, "rtol", 1e-13, 1e-3)
    tol = check_range(tol, "tol", 0.0, 1.0, lo_open=True)
    max_iterations = int(check_range(max_iterations, "max_iterations", 1, 1000))
    transient_revolutions = int(check_range(transient_revolutions, "transient_revolutions", 0, 10000))
    samples = int(check_range(samples, "samples", 16, 1e6))
    capture = check_range(capture, "capture", 0.0, 1.0)
    train = _Train(design, motor, linkage, fw, rtol, capture, method)
    if motor.crank_inertia_kg_m2 + motor.gear_ratio ** 2 * fw <= 0.0:
        raise InputError("the crank inertia I_1 (Eq. 26) is 0; give the motor an inertia or a flywheel",
                         key="crank_inertia_kg_m2")

    if initial is not None:
        if not isinstance(initial, DriveTrainSteadyState):
            raise InputError(f"must be a DriveTrainSteadyState, got {type(initial).__name__}", key="initial")
        x = np.array(initial.section_state, dtype=float)
        s = tuple(initial.section_lock_states)
        w_ref = x[0]
        shoot = _Shooting(train, w_ref)
    else:
        if initial_crank_speed_hz is not None:
            initial_crank_speed_hz = check_range(initial_crank_speed_hz, "initial_crank_speed_hz", 0.0, 1000.0,
                                                 lo_open=True, unit="Hz")
        f0, y0 = _constant_speed_guess(train, initial_crank_speed_hz)
        w_ref = TWO_PI * f0
        x = np.concatenate([[w_ref], y0, y0])
        s = (int(lock_state(y0[1], train.psi_star)),) * 2
        shoot = _Shooting(train, w_ref)
        for _ in range(transient_revolutions):
            shoot.n_rev += 1
            rev = train.revolution(x[0], x[1:5], x[5:9], s[0], s[1])
            x, s = shoot.next_state(x, rev), rev.s_end
    x, s, F, _, iterations, converged = shoot.solve(x, s, tol, max_iterations)
    shoot.n_rev += 1
    return _result(train, x, s, F, iterations, converged, shoot.n_rev, samples, time.perf_counter() - t_start)


def _result(train: _Train, x, s, F, iterations, converged, n_rev, samples, run_time) -> DriveTrainSteadyState:
    rev, t, Y, out, ext = train.periodic_samples(x, s, samples)
    T = rev.period_s
    y = rev.y_end
    w = Y[:, W1]
    w_max = ext(W1, 1.0)
    w_min = -ext(W1, -1.0)
    wings = []
    for o in (WL, WR):
        amp = max(ext(o, 1.0), ext(o, -1.0))
        rot = max(ext(o + 1, 1.0), ext(o + 1, -1.0))
        wings.append(WingCycle(
            flap_amplitude_deg=math.degrees(amp), rotation_max_deg=math.degrees(rot),
            mean_lift_N=float(y[o + 4] / T), input_power_W=float(y[o + 5] / T),
            aero_power_W=float(y[o + 6] / T), loss_power_W=float(y[o + 7] / T)))
    mp = train.mp
    y = [float(v) for v in y]
    mean_w = TWO_PI / T
    i_peak = max(float(np.max(out[:, 0])), motor_current(w_min, mp))
    return DriveTrainSteadyState(
        mean_crank_speed_hz=1.0 / T, period_s=T, speed_ripple=(w_max - w_min) / mean_w,
        min_crank_speed_hz=w_min / TWO_PI, max_crank_speed_hz=w_max / TWO_PI,
        mean_current_A=y[_Q_ELEC] / (mp[MV] * T), peak_current_A=i_peak,
        electrical_power_W=y[_Q_ELEC] / T, copper_loss_W=y[_Q_COPPER] / T, friction_loss_W=y[_Q_FRICTION] / T,
        current_limiter_loss_W=y[_Q_LIMITER] / T, motor_shaft_power_W=y[_Q_SHAFT] / T,
        wing_input_power_W=wings[0].input_power_W + wings[1].input_power_W,
        mean_motor_torque_Nm=y[_Q_MOTOR_TORQUE] / T, mean_load_torque_Nm=y[_Q_LOAD_TORQUE] / T,
        total_mean_lift_N=wings[0].mean_lift_N + wings[1].mean_lift_N, left=wings[0], right=wings[1],
        crank_inertia_kg_m2=train.crank_inertia_kg_m2, flywheel_inertia_kg_m2=train.flywheel_inertia_kg_m2,
        converged=bool(converged), residual=float(np.max(np.abs(F))), iterations=int(iterations),
        revolutions=int(n_rev), solve_time_s=float(run_time),
        time_s=t, crank_angle_rad=Y[:, TH1], crank_speed_rad_s=w, current_A=out[:, 0], load_torque_Nm=out[:, 1],
        phi_left_rad=out[:, 2], phi_right_rad=out[:, 3], theta_left_rad=Y[:, WL], psi_left_rad=Y[:, WL + 1],
        theta_right_rad=Y[:, WR], psi_right_rad=Y[:, WR + 1], lift_left_N=out[:, 4], lift_right_N=out[:, 5],
        section_state=np.array(x, dtype=float), section_lock_states=(int(s[0]), int(s[1])),
        design=train.design, motor=train.motor, linkage=train.linkage,
    )


# =================================================================================================
# The ideal drive, for comparison
# =================================================================================================

@dataclass(frozen=True)
class IdealDriveComparison:
    """The coupled drive train against the paper's ideal drive at the same mean crank speed.

    The ideal drive is Sec. III's: both wings driven by ``Phi_o sin(omega t)`` at the constant
    crank speed ``frequency_hz`` (the coupled solution's mean), Phi_o the linkage's amplitude.
    Differences are coupled minus ideal; relative ones are divided by the ideal value.

    Attributes
    ----------
    frequency_hz : float
        The coupled solution's mean crank speed (Hz), at which the ideal drive runs.
    ideal_flap_amplitude_deg, ideal_rotation_max_deg : float
        The ideal drive's wing amplitude and largest rotation (deg).
    ideal_total_mean_lift_N, ideal_wing_input_power_W : float
        Both wings' mean lift (N) and input power (W), Eqs. (23)-(24).
    ideal_method : str
        How the ideal cycle was found (``flapmech.steady_state`` or ``flapmech.simulate``).
    flap_amplitude_difference_deg : float
        Mean of the coupled wings' amplitudes minus the ideal amplitude (deg).
    lift_difference_N, lift_relative_difference : float
    wing_input_power_difference_W, wing_input_power_relative_difference : float
    drivetrain : DriveTrainSteadyState
    """

    frequency_hz: float
    ideal_flap_amplitude_deg: float
    ideal_rotation_max_deg: float
    ideal_total_mean_lift_N: float
    ideal_wing_input_power_W: float
    ideal_method: str
    flap_amplitude_difference_deg: float
    lift_difference_N: float
    lift_relative_difference: float
    wing_input_power_difference_W: float
    wing_input_power_relative_difference: float
    drivetrain: DriveTrainSteadyState = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The comparison's scalars (SI, keys with units); the coupled result is not included."""
        return {k: getattr(self, k) for k in (
            "frequency_hz", "ideal_flap_amplitude_deg", "ideal_rotation_max_deg", "ideal_total_mean_lift_N",
            "ideal_wing_input_power_W", "ideal_method", "flap_amplitude_difference_deg", "lift_difference_N",
            "lift_relative_difference", "wing_input_power_difference_W", "wing_input_power_relative_difference")}


def _ideal_wing_cycle(design: Design, frequency_hz: float, cycles: float):
    """(amplitude deg, rotation deg, lift N, input power W, method) of one wing on the ideal drive."""
    import flapmech

    if hasattr(flapmech, "steady_state"):  # the periodic solver, where it exists
        try:
            ss = flapmech.steady_state(design, frequency_hz)
            values = (float(ss.flap_amplitude_deg), float(getattr(ss, "rotation_max_deg", math.nan)),
                      float(ss.mean_lift_N), float(ss.mean_input_power_W))
            finite = all(math.isfinite(v) for v in (values[0], values[2], values[3]))
            if bool(getattr(ss, "converged", True)) and finite:
                return (*values, "flapmech.steady_state")
        except (AttributeError, TypeError, ConvergenceError):
            pass  # a solver with another interface, or one that did not converge: simulate instead
    from flapmech.dynamics.simulate import simulate

    sim = simulate(design, frequency_hz, cycles)
    if not sim.solver_ok:
        raise ConvergenceError(f"the ideal-drive simulation at {frequency_hz:.4g} Hz failed ({sim.solver_message})")
    return (sim.flap_amplitude_deg, sim.rotation_max_deg, sim.mean_lift_N, sim.mean_input_power_W,
            f"flapmech.simulate ({cycles:g} cycles from rest, change of the last cycle "
            f"{sim.cycle_to_cycle_change:.1e})")


def compare_with_ideal_drive(design: Design | None = None, motor=None, linkage=None, *,
                             result: DriveTrainSteadyState | None = None, cycles: float = 60,
                             **solve_kwargs) -> IdealDriveComparison:
    """Compare the coupled drive train with the ideal sinusoidal drive at its mean crank speed.

    Parameters
    ----------
    design, motor, linkage
        As in :func:`drivetrain_steady_state` (defaults: default design, ``kp00``, the 30 deg
        double four-bar). The linkage's amplitude replaces ``design.drive.amplitude_rad``.
    result : DriveTrainSteadyState, optional
        An already solved coupled state of these parts (skips the solve); parts not given are
        taken from it.
    cycles : float
        Cycles from rest that ``flapmech.simulate`` runs for the ideal drive when
        ``flapmech.steady_state`` is not available.
    **solve_kwargs
        Passed to :func:`drivetrain_steady_state` (e.g. ``flywheel_inertia_kg_m2``).

    Returns
    -------
    IdealDriveComparison
    """
    if result is not None:  # the parts it was solved with, unless given
        design = result.design if design is None else design
        motor = result.motor if motor is None else motor
        linkage = result.linkage if linkage is None else linkage
    design, motor, linkage = _resolve(design, motor, linkage)
    if result is None:
        result = drivetrain_steady_state(design, motor, linkage, **solve_kwargs)
    cycles = check_range(cycles, "cycles", 1, 1e5)
    ideal_design = design.replace(drive=dict(amplitude_rad=float(linkage.amplitude_rad)))
    f = result.mean_crank_speed_hz
    amp, rot, lift, power, method = _ideal_wing_cycle(ideal_design, f, cycles)
    coupled_amp = 0.5 * (result.left.flap_amplitude_deg + result.right.flap_amplitude_deg)
    lift2, power2 = 2.0 * lift, 2.0 * power
    return IdealDriveComparison(
        frequency_hz=f, ideal_flap_amplitude_deg=amp, ideal_rotation_max_deg=rot, ideal_total_mean_lift_N=lift2,
        ideal_wing_input_power_W=power2, ideal_method=method, flap_amplitude_difference_deg=coupled_amp - amp,
        lift_difference_N=result.total_mean_lift_N - lift2,
        lift_relative_difference=(result.total_mean_lift_N - lift2) / lift2 if lift2 else math.nan,
        wing_input_power_difference_W=result.wing_input_power_W - power2,
        wing_input_power_relative_difference=(result.wing_input_power_W - power2) / power2 if power2 else math.nan,
        drivetrain=result)


# =================================================================================================
# Flywheel sizing
# =================================================================================================

@dataclass(frozen=True)
class FlywheelSizing:
    """The flywheel that brings the crank-speed ripple down to a target (paper, after Eq. 28).

    Attributes
    ----------
    flywheel_inertia_kg_m2 : float
        Flywheel inertia on the motor shaft (kg m^2); 0 when the ripple is already below target.
    crank_inertia_kg_m2 : float
        The resulting I_1 = n^2 (I_m + I_fw) + n_i^2 I_i + I_s (kg m^2), Eq. (26).
    ripple, ripple_target : float
        Speed ripple reached and asked for ((max - min) / mean crank speed).
    converged : bool
        Whether the ripple is within ``rtol`` of the target (or below it at no flywheel) and every
        periodic solve converged.
    evaluations : tuple of (float, float)
        (flywheel inertia kg m^2, ripple) of every periodic solve, in order.
    result : DriveTrainSteadyState
        The periodic steady state with the sized flywheel.
    """

    flywheel_inertia_kg_m2: float
    crank_inertia_kg_m2: float
    ripple: float
    ripple_target: float
    converged: bool
    evaluations: tuple
    result: DriveTrainSteadyState = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        return dict(flywheel_inertia_kg_m2=self.flywheel_inertia_kg_m2, crank_inertia_kg_m2=self.crank_inertia_kg_m2,
                    ripple=self.ripple, ripple_target=self.ripple_target, converged=bool(self.converged),
                    evaluations=[list(e) for e in self.evaluations])


def size_flywheel(design: Design | None = None, motor=None, linkage=None, ripple_target: float = 0.05, *,
                  rtol: float = 0.01, max_evaluations: int = 12, **solve_kwargs) -> FlywheelSizing:
    """The flywheel inertia on the motor shaft that brings the crank-speed ripple to ``ripple_target``.

    A bracketing root find (Illinois regula falsi) on u = log I_1 for log(ripple / target): the
    ripple falls roughly as 1 / I_1 once inertia dominates, so this is nearly linear in u. Each
    evaluation is a periodic solve warm-started from the nearest one already solved.

    Parameters
    ----------
    design, motor, linkage
        As in :func:`drivetrain_steady_state`.
    ripple_target : float
        Target (max - min) / mean crank speed, in (0, 10).
    rtol : float
        Accept when |ripple / target - 1| <= rtol.
    max_evaluations : int
        Periodic solves at most.
    **solve_kwargs
        Passed to :func:`drivetrain_steady_state` (not ``flywheel_inertia_kg_m2`` or ``initial``).

    Returns
    -------
    FlywheelSizing
    """
    design, motor, linkage = _resolve(design, motor, linkage)
    target = check_range(ripple_target, "ripple_target", 0.0, 10.0, lo_open=True, hi_open=True)
    rtol = check_range(rtol, "rtol", 0.0, 0.5, lo_open=True)
    max_evaluations = int(check_range(max_evaluations, "max_evaluations", 2, 1000))
    for bad in ("flywheel_inertia_kg_m2", "initial"):
        if bad in solve_kwargs:
            raise InputError("is chosen by size_flywheel", key=bad)
    n2 = motor.gear_ratio ** 2
    i1_bare = motor.crank_inertia_kg_m2
    solved: list[tuple[float, DriveTrainSteadyState]] = []  # (u, result)

    def solve(u):
        fw = max(math.exp(u) - i1_bare, 0.0) / n2
        warm = min(solved, key=lambda item: abs(item[0] - u))[1] if solved else None
        res = drivetrain_steady_state(design, motor, linkage, flywheel_inertia_kg_m2=fw, initial=warm, **solve_kwargs)
        solved.append((u, res))
        return math.log(res.speed_ripple / target), res

    def finish(res, ok):
        return FlywheelSizing(
            flywheel_inertia_kg_m2=res.flywheel_inertia_kg_m2, crank_inertia_kg_m2=res.crank_inertia_kg_m2,
            ripple=res.speed_ripple, ripple_target=target,
            converged=bool(ok and all(r.converged for _, r in solved)),
            evaluations=tuple((r.flywheel_inertia_kg_m2, r.speed_ripple) for _, r in solved), result=res)

    if i1_bare <= 0.0:
        raise InputError("the bare crank inertia (Eq. 26) is 0; give the motor an inertia", key="crank_inertia_kg_m2")
    tol_g = math.log1p(rtol)
    u_lo = math.log(i1_bare)
    g_lo, r_lo = solve(u_lo)
    if g_lo <= tol_g:
        return finish(r_lo, True)  # no flywheel needed
    # first guess: ripple ~ 1 / I_1
    u_hi = u_lo + g_lo
    g_hi, r_hi = solve(u_hi)
    while g_hi > 0.0:
        if abs(g_hi) <= tol_g:
            return finish(r_hi, True)
        if len(solved) >= max_evaluations:
            return finish(r_hi, False)
        u_lo, g_lo, r_lo = u_hi, g_hi, r_hi
        u_hi = u_hi + 1.5 * g_hi
        g_hi, r_hi = solve(u_hi)
    side = 0
    best = min(((g_lo, r_lo), (g_hi, r_hi)), key=lambda item: abs(item[0]))
    while abs(best[0]) > tol_g and len(solved) < max_evaluations:
        u = (u_lo * g_hi - u_hi * g_lo) / (g_hi - g_lo)
        g, r = solve(u)
        if abs(g) < abs(best[0]):
            best = (g, r)
        if g > 0.0:
            u_lo, g_lo = u, g
            if side == 1:
                g_hi *= 0.5
            side = 1
        else:
            u_hi, g_hi = u, g
            if side == -1:
                g_lo *= 0.5
            side = -1
    return finish(best[1], abs(best[0]) <= tol_g)
