"""Quasi-steady blade-element loads on one wing (Eqs. 7-11, 16, 21). The lift equation lives here.

Conventions (docs/model-reference.md): V is the velocity of the strip's 3/4-chord point
relative to still air, split into its component along the wing normal n (Eq. 8),

    V_n = (3c/4) psi_dot + r theta_dot cos(psi),    V_t = r theta_dot sin(psi),

alpha = arctan(|V_n| / |V_t|) in [0, pi/2] (Eq. 9), and the force on the strip acts along n at
mid-chord, opposing V_n (Eq. 7):

    F_n = -C_N(alpha) rho/2 |V|^2 c dr sign(V_n).

Its vertical component is the lift, F_n sin(psi) (Eq. 11); the generalised forces follow from
the virtual power of F_n at the mid-chord point, whose normal velocity is
r theta_dot cos(psi) + (c/2) psi_dot:

    Q_theta = cos(psi) sum r_i F_i,   Q_psi = sum (c_i/2) F_i.

These are Eq. (21) with the opposite sign: the printed Eqs. (16)/(21), combined with Eqs. (7)-(8),
would let the air push the wing along its motion (see docs/paper-discrepancies.md).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flapmech.aerodynamics.coefficients import model_id, normal_force_coefficient, normal_force_coefficient_slope


# Strip loops are compiled with reassociation and contraction allowed, so that the sums over
# the strips vectorise; results then differ from a left-to-right sum by a few ulp.
_FAST = {"reassoc", "contract"}

_PIO2 = 0.5 * math.pi
_PIO4 = 0.25 * math.pi
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - fl(pi/2)


# ``_nrt=False``: no allocation, so no reference counting (see dynamics/model.py).


@njit(_nrt=False, cache=True, inline="always")
def angle_of_attack(u, w):
    """alpha = arctan(u / w) in [0, pi/2] for u = |V_n| >= 0, w = |V_t| >= 0 (Eq. 9); 0 when both are 0.

    The same value as ``math.atan2(u, w)`` to 3e-16 relative (tests/test_aerodynamics.py), in
    half the time and without a library call, so that the strip loops vectorise. Reduction to
    [0, 0.66] and the rational approximation of atan are those of the Cephes library's atan.c
    (S. L. Moshier), whose published coefficients these are.
    """
    hi = max(u, w)
    lo = min(u, w)
    if hi == 0.0:
        return 0.0
    t = lo / hi
    big = t > 0.66
    x = (t - 1.0) / (t + 1.0) if big else t  # atan(t) = pi/4 + atan((t - 1)/(t + 1))
    z = x * x
    num = ((((-8.750608600031904122785e-1 * z - 1.615753718733365076637e1) * z - 7.500855792314704667340e1) * z
            - 1.228866684490136173410e2) * z - 6.485021904942025371773e1)
    den = (((((z + 2.485846490142306297962e1) * z + 1.650270098316988542046e2) * z + 4.328810604912902668951e2) * z
            + 4.853903996359136964868e2) * z + 1.945506571482613964425e2)
    a = x + x * z * num / den
    if big:
        a += _PIO4 + 0.5 * _MOREBITS
    if u > w:
        a = (_PIO2 - a) + _MOREBITS
    return a


@njit(_nrt=False, cache=True)
def strip_normal_force(r, c, dr, psi, theta_dot, psi_dot, rho, model_id):
    """Normal force F_n (N) on one strip at radius ``r`` with chord ``c`` and width ``dr``."""
    return _strip_force(r, c, dr, math.cos(psi), math.sin(psi), theta_dot, psi_dot, rho, model_id)


@njit(_nrt=False, cache=True, inline="always")
def _strip_force(r, c, dr, cps, sps, theta_dot, psi_dot, rho, model_id):
    vn = 0.75 * c * psi_dot + r * theta_dot * cps  # Eq. (8)
    vt = r * theta_dot * sps
    v2 = vn * vn + vt * vt
    alpha = angle_of_attack(abs(vn), abs(vt))  # Eq. (9), folded into [0, pi/2]
    sgn = 1.0 if vn > 0.0 else (-1.0 if vn < 0.0 else 0.0)
    return -normal_force_coefficient(alpha, model_id) * 0.5 * rho * v2 * c * dr * sgn  # Eq. (7)


@njit(_nrt=False, cache=True)
def wing_loads(r, c, dr, psi, theta_dot, psi_dot, rho, model_id):
    """Total aerodynamic loads on one wing.

    Returns
    -------
    Q_theta, Q_psi : float
        Generalised aerodynamic forces on theta and psi (N m), Eq. (21) as derived.
    lift : float
        Vertical force, + up (N), Eq. (11) summed.
    drag : float
        Horizontal force opposing the flapping motion (N).
    """
    return wing_loads_sc(r, c, dr, math.cos(psi), math.sin(psi), theta_dot, psi_dot, rho, model_id)


@njit(_nrt=False, cache=True, fastmath=_FAST)
def wing_loads_sc(r, c, dr, cps, sps, theta_dot, psi_dot, rho, model_id):
    """:func:`wing_loads` with cos(psi) and sin(psi) given (the kernel has them already)."""
    q_th = 0.0
    q_ps = 0.0
    fsum = 0.0
    for i in range(r.shape[0]):
        f = _strip_force(r[i], c[i], dr[i], cps, sps, theta_dot, psi_dot, rho, model_id)
        q_th += r[i] * f
        q_ps += 0.5 * c[i] * f
        fsum += f
    q_th *= cps
    sgn = 1.0 if theta_dot > 0.0 else (-1.0 if theta_dot < 0.0 else 0.0)
    return q_th, q_ps, fsum * sps, -fsum * cps * sgn


@njit(_nrt=False, cache=True)
def wing_loads_jacobian(r, c, dr, psi, theta_dot, psi_dot, rho, model_id, out):
    """Partial derivatives of (Q_theta, Q_psi) with respect to (psi, theta_dot, psi_dot).

    Writes ``out[0, :]`` = dQ_theta/d(psi, theta_dot, psi_dot) and ``out[1, :]`` = dQ_psi/d(...),
    differentiating exactly the strip law of :func:`strip_normal_force` (used by the variational
    equations of the steady-state solver; tested against finite differences). Returns
    (Q_theta, Q_psi) of :func:`wing_loads` from the same pass over the strips.
    """
    return wing_loads_jacobian_sc(r, c, dr, math.cos(psi), math.sin(psi), theta_dot, psi_dot, rho, model_id, out)


@njit(_nrt=False, cache=True, fastmath=_FAST)
def wing_loads_jacobian_sc(r, c, dr, cps, sps, theta_dot, psi_dot, rho, model_id, out):
    """:func:`wing_loads_jacobian` with cos(psi) and sin(psi) given."""
    sum_rf = 0.0
    sum_cf = 0.0
    a00 = 0.0
    a01 = 0.0
    a02 = 0.0
    a10 = 0.0
    a11 = 0.0
    a12 = 0.0
    for i in range(r.shape[0]):
        ri = r[i]
        a = 0.75 * c[i]
        vn = a * psi_dot + ri * theta_dot * cps
        vt = ri * theta_dot * sps
        u = abs(vn)
        w = abs(vt)
        v2 = u * u + w * w
        alpha = angle_of_attack(u, w)
        C = normal_force_coefficient(alpha, model_id)
        dC = normal_force_coefficient_slope(alpha, model_id)
        K = 0.5 * rho * c[i] * dr[i]
        sn = 1.0 if vn > 0.0 else (-1.0 if vn < 0.0 else 0.0)
        st = 1.0 if vt > 0.0 else (-1.0 if vt < 0.0 else 0.0)
        f = -C * K * v2 * sn
        sum_rf += ri * f
        sum_cf += 0.5 * c[i] * f
        dF_dvn = -K * (dC * w + 2.0 * C * u)
        dF_dvt = -sn * st * K * (-dC * u + 2.0 * C * w)
        # v_n, v_t against (psi, theta_dot, psi_dot)
        dF_dpsi = dF_dvn * (-ri * theta_dot * sps) + dF_dvt * (ri * theta_dot * cps)
        dF_dthd = dF_dvn * (ri * cps) + dF_dvt * (ri * sps)
        dF_dpsd = dF_dvn * a
        a00 += ri * dF_dpsi
        a01 += ri * dF_dthd
        a02 += ri * dF_dpsd
        a10 += 0.5 * c[i] * dF_dpsi
        a11 += 0.5 * c[i] * dF_dthd
        a12 += 0.5 * c[i] * dF_dpsd
    out[0, 0] = cps * a00 - sps * sum_rf
    out[0, 1] = cps * a01
    out[0, 2] = cps * a02
    out[1, 0] = a10
    out[1, 1] = a11
    out[1, 2] = a12
    return cps * sum_rf, sum_cf


def strip_loads(strips, psi, theta_dot, psi_dot, rho=1.225, model="paper"):
    """Per-strip normal force, lift and drag (N) as arrays, for analysis and plots."""
    mid = model_id(model)
    f = np.array([strip_normal_force(r, c, w, psi, theta_dot, psi_dot, rho, mid)
                  for r, c, w in zip(strips.r_m, strips.chord_m, strips.width_m)])
    sgn = np.sign(theta_dot)
    return dict(normal_force_N=f, lift_N=f * math.sin(psi), drag_N=-f * math.cos(psi) * sgn)
