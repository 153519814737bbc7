"""Quasi-steady blade-element loads on one wing (Eqs. 7-11, 16, 21). The lift equation lives here.

Conventions (docs/model-reference.md, "Aerodynamics"). Each strip (radius r, chord c, width dr)
turns about the pitch axis, a fraction x0 of the chord behind the leading edge (x0 = 0: the
paper's spar at the leading edge). A chord point a distance s behind the axis moves along the
wing normal n at s psi_dot + r theta_dot cos(psi) and along the chord at r theta_dot sin(psi).
Forces normal to the chord act at mid-chord, (1/2 - x0) c behind the axis, and chordwise forces
act along the chord line, so they have no moment about the axis. The terms, each chosen per design:

``translation``
    The force of a translating plate at the angle of attack alpha = arctan(|V_n| / |V_t|) (Eq. 9).
    Paper model: V is the velocity of the 3/4-chord point (Eq. 8), V_n = (3/4 - x0) c psi_dot +
    r theta_dot cos(psi), V_t = r theta_dot sin(psi), and the force is normal to the chord,
    F_n = -C_N(alpha) rho/2 |V|^2 c dr sign(V_n) (Eq. 7). Measured models (coefficients.py): V is
    the strip's translational velocity (psi_dot left to the rotational terms, as in Sane &
    Dickinson 2002 and Whitney & Wood 2010), with lift across it and drag along it, i.e.
    F_n = -C_N q sign(V_n) and F_t = -C_T q sign(V_t), q = rho/2 |V|^2 c dr.
``rotational_circulation``
    Sane & Dickinson (2002, J. Exp. Biol. 205, 1087-1096, Eq. 6): F_rot = C_rot rho U_t psi_dot
    c^2 dr normal to the chord, C_rot = pi (3/4 - x0), U_t = |r theta_dot|; signed to oppose
    the normal velocity of the 3/4-chord point that it stands for.
``rotational_damping``
    Whitney & Wood (2010, J. Fluid Mech. 660, 197-220, Sec. 2.2.3): each chord element moving
    normal to itself at s psi_dot feels a drag -C_rd rho/2 (s psi_dot)|s psi_dot| ds dr, with C_rd
    the model's C_N at 90 deg. Integrated over the chord: a normal force
    -C_rd rho/2 psi_dot|psi_dot| c^3 dr ((1-x0)^3 - x0^3)/3 and a moment about the axis
    -C_rd rho/2 psi_dot|psi_dot| c^4 dr ((1-x0)^4 + x0^4)/4.
``added_mass``
    Not a force here: the strip-wise potential-flow kinetic energy of the air,
    T_a = 1/2 sum [m_a v_mid^2 + I_a psi_dot^2] dr with m_a = pi rho c^2/4, I_a = pi rho c^4/128
    (flat plate; Newman 1977, Marine Hydrodynamics, Table 4.2) and v_mid the mid-chord normal
    velocity, has the form of a rigid body's kinetic energy, so it adds to the inertias of the
    mass matrix (:func:`added_inertia`; Eq. 18 with J_z, J_yz, J_y increased). Its forces follow
    from the Lagrange equations; in pure normal acceleration they are -m_a a_n (Whitney & Wood 2010).

The generalised forces follow from the virtual power of each strip's forces,

    Q_theta = cos(psi) sum r F_n + sin(psi) sum r F_t,   Q_psi = sum (1/2 - x0) c F_n + sum M_rd.

These are Eq. (21) with the opposite sign: the printed Eqs. (16)/(21), combined with Eqs. (7)-(8),
would let the air push the wing along its motion (see docs/paper-discrepancies.md). The wing's
normal is n = (cos psi, sin psi) in (flapping direction, up) and its chord t = (sin psi, -cos psi),
so lift = sum (F_n sin psi - F_t cos psi) (Eq. 11 for F_t = 0) and the drag, the force opposing
the flapping velocity, is -sign(theta_dot) sum (F_n cos psi + F_t sin psi).

The kernel reads its aerodynamic parameters from a block of the model's parameter vector, at
offsets ``A_*`` from the block's start (:func:`aero_block` fills it from a design).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flapmech.aerodynamics.coefficients import (chord_force_factors, model_id, normal_force_coefficient,
                                               normal_force_coefficient_slope)

# Strip loops are compiled with reassociation and contraction allowed, so that the sums over
# the strips vectorise; results then differ from a left-to-right sum by a few ulp.
_FAST = {"reassoc", "contract"}

_PIO2 = 0.5 * math.pi
_PIO4 = 0.25 * math.pi
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - fl(pi/2)

# Offsets in the aero block of a parameter vector: air density, coefficient model, translation
# on (1/0), the chord point of the translational velocity behind the axis (fraction of c), the
# normal force's arm behind the axis (fraction of c), C_rot, and the rotational-damping force
# and moment factors (C_rd ((1-x0)^3 - x0^3)/6, C_rd ((1-x0)^4 + x0^4)/8).
A_RHO, A_MODEL, A_TRANS, A_XV, A_XF, A_CROT, A_KRDF, A_KRDM = range(8)
N_AERO = 8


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


@njit(_nrt=False, cache=True, inline="always")
def _sgn(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(_nrt=False, cache=True, fastmath=_FAST)
def loads_sc(r, c, dr, cps, sps, theta_dot, psi_dot, p, k):
    """Aerodynamic loads on one wing, the aero block of ``p`` starting at ``k``; cos, sin(psi) given.

    Returns
    -------
    Q_theta, Q_psi : float
        Generalised aerodynamic forces on theta and psi (N m), Eq. (21) as derived.
    lift : float
        Vertical force, + up (N), Eq. (11) summed.
    drag : float
        Horizontal force opposing the flapping motion (N).
    """
    return _loads(r, c, dr, cps, sps, theta_dot, psi_dot, p[k + A_RHO], int(p[k + A_MODEL]), p[k + A_TRANS] != 0.0,
                  p[k + A_XV], p[k + A_XF], p[k + A_CROT], p[k + A_KRDF], p[k + A_KRDM])


@njit(_nrt=False, cache=True, inline="always")
def _translation_strip(ri, ci, dri, cps, sps, theta_dot, psi_dot, rho, mid, xv):
    """(F_n, F_t) of the translation term on one strip."""
    vn = xv * ci * psi_dot + ri * theta_dot * cps  # Eq. (8)
    vt = ri * theta_dot * sps
    u = abs(vn)
    w = abs(vt)
    alpha = angle_of_attack(u, w) if mid != 2 else 0.0  # Eq. (9), folded into [0, pi/2]
    if mid == 0:  # Eq. (7), in the operation order the paper's model has always had (same bits)
        return -normal_force_coefficient(alpha, 0) * 0.5 * rho * (u * u + w * w) * ci * dri * _sgn(vn), 0.0
    g, h, _, _, _, _ = chord_force_factors(u, w, alpha, mid)
    K = 0.5 * rho * ci * dri
    return -K * g * _sgn(vn), -K * h * _sgn(vt)  # Eq. (7)


@njit(_nrt=False, cache=True, fastmath=_FAST, inline="always")
def _loads(r, c, dr, cps, sps, theta_dot, psi_dot, rho, mid, trans, xv, xf, c_rot, k_rdf, k_rdm):
    sum_rn = 0.0  # sum r F_n
    sum_rt = 0.0  # sum r F_t
    sum_n = 0.0
    sum_t = 0.0
    sum_cn = 0.0  # sum c F_n of the mid-chord forces
    if trans and mid == 0:  # the paper's normal force alone: its own loop, which vectorises
        for i in range(r.shape[0]):
            fn, _ = _translation_strip(r[i], c[i], dr[i], cps, sps, theta_dot, psi_dot, rho, 0, xv)
            sum_rn += r[i] * fn
            sum_n += fn
            sum_cn += c[i] * fn
    elif trans:
        for i in range(r.shape[0]):
            fn, ft = _translation_strip(r[i], c[i], dr[i], cps, sps, theta_dot, psi_dot, rho, mid, xv)
            sum_rn += r[i] * fn
            sum_n += fn
            sum_cn += c[i] * fn
            sum_rt += r[i] * ft
            sum_t += ft
    q_ps = xf * sum_cn
    if c_rot != 0.0 or k_rdf != 0.0 or k_rdm != 0.0:
        crot = c_rot * rho * abs(theta_dot) * psi_dot  # F_rot = -crot r c^2 dr, at mid-chord
        rd = rho * psi_dot * abs(psi_dot)  # F_rd = -k_rdf rd c^3 dr, M_rd = -k_rdm rd c^4 dr
        for i in range(r.shape[0]):
            ci = c[i]
            c2dr = ci * ci * dr[i]
            f_rot = -crot * r[i] * c2dr
            f_rd = -k_rdf * rd * ci * c2dr
            q_ps += xf * ci * f_rot - k_rdm * rd * ci * ci * c2dr
            sum_rn += r[i] * (f_rot + f_rd)
            sum_n += f_rot + f_rd
    q_th = cps * sum_rn + sps * sum_rt
    lift = sum_n * sps - sum_t * cps
    drag = -(sum_n * cps + sum_t * sps) * _sgn(theta_dot)
    return q_th, q_ps, lift, drag


@njit(_nrt=False, cache=True, fastmath=_FAST)
def loads_jacobian_sc(r, c, dr, cps, sps, theta_dot, psi_dot, p, k, out):
    """Partial derivatives of (Q_theta, Q_psi) of :func:`loads_sc` with respect to (psi, theta_dot, psi_dot).

    Writes ``out[0, :]`` = dQ_theta/d(psi, theta_dot, psi_dot) and ``out[1, :]`` = dQ_psi/d(...),
    differentiating exactly the strip laws of :func:`loads_sc` (used by the variational equations
    of the steady-state solver; tested against finite differences). Returns (Q_theta, Q_psi) from
    the same pass over the strips.
    """
    rho = p[k + A_RHO]
    mid = int(p[k + A_MODEL])
    xv = p[k + A_XV]
    xf = p[k + A_XF]
    c_rot, k_rdf, k_rdm = p[k + A_CROT], p[k + A_KRDF], p[k + A_KRDM]
    # sums over the strips: r F_n, r F_t, c F_n and their derivatives by (psi, theta_dot, psi_dot)
    s_rn = s_rt = s_cn = 0.0
    n0 = n1 = n2 = 0.0  # d(sum r F_n)
    t0 = t1 = t2 = 0.0  # d(sum r F_t)
    m0 = m1 = m2 = 0.0  # d(sum c F_n)
    if p[k + A_TRANS] != 0.0:
        for i in range(r.shape[0]):
            ri = r[i]
            ci = c[i]
            a = xv * ci
            vn = a * psi_dot + ri * theta_dot * cps
            vt = ri * theta_dot * sps
            u = abs(vn)
            w = abs(vt)
            alpha = angle_of_attack(u, w) if mid != 2 else 0.0
            K = 0.5 * rho * ci * dr[i]
            sn = _sgn(vn)
            snt = sn * _sgn(vt)
            if mid == 0:  # the paper's model in its own operation order (as :func:`_translation_strip`)
                C = normal_force_coefficient(alpha, 0)
                dC = normal_force_coefficient_slope(alpha, 0)
                fn = -C * K * (u * u + w * w) * sn
                dfn_dvn = -K * (dC * w + 2.0 * C * u)
                dfn_dvt = -snt * K * (-dC * u + 2.0 * C * w)
            else:
                g, h, gu, gw, hu, hw = chord_force_factors(u, w, alpha, mid)
                fn = -K * g * sn
                dfn_dvn = -K * gu
                dfn_dvt = -snt * K * gw
            # v_n, v_t against (psi, theta_dot, psi_dot): (-r thd sps, r cps, a), (r thd cps, r sps, 0)
            dn0 = dfn_dvn * (-ri * theta_dot * sps) + dfn_dvt * (ri * theta_dot * cps)
            dn1 = dfn_dvn * (ri * cps) + dfn_dvt * (ri * sps)
            dn2 = dfn_dvn * a
            s_rn += ri * fn
            s_cn += ci * fn
            n0 += ri * dn0
            n1 += ri * dn1
            n2 += ri * dn2
            m0 += ci * dn0
            m1 += ci * dn1
            m2 += ci * dn2
            if mid != 0:  # the chordwise force of a resolved model
                ft = -K * h * _sgn(vt)
                dft_dvn = -snt * K * hu
                dft_dvt = -K * hw
                s_rt += ri * ft
                t0 += ri * (dft_dvn * (-ri * theta_dot * sps) + dft_dvt * (ri * theta_dot * cps))
                t1 += ri * (dft_dvn * (ri * cps) + dft_dvt * (ri * sps))
                t2 += ri * dft_dvn * a
    q_ps = xf * s_cn
    j0 = xf * m0
    j1 = xf * m1
    j2 = xf * m2
    if c_rot != 0.0 or k_rdf != 0.0 or k_rdm != 0.0:
        g_rot = c_rot * rho
        crot = g_rot * abs(theta_dot) * psi_dot
        dcrot_dthd = g_rot * _sgn(theta_dot) * psi_dot
        dcrot_dpsd = g_rot * abs(theta_dot)
        rd = rho * psi_dot * abs(psi_dot)
        drd = 2.0 * rho * abs(psi_dot)
        s_r2c2 = s_rc3 = s_c4 = 0.0
        for i in range(r.shape[0]):
            ci = c[i]
            c2dr = ci * ci * dr[i]
            s_r2c2 += r[i] * r[i] * c2dr
            s_rc3 += r[i] * ci * c2dr
            s_c4 += ci * ci * c2dr
        # F_rot = -crot r c^2 dr at mid-chord; F_rd = -k_rdf rd c^3 dr; M_rd = -k_rdm rd c^4 dr
        s_rn += -crot * s_r2c2 - k_rdf * rd * s_rc3
        n1 += -dcrot_dthd * s_r2c2
        n2 += -dcrot_dpsd * s_r2c2 - k_rdf * drd * s_rc3
        q_ps += -xf * crot * s_rc3 - k_rdm * rd * s_c4
        j1 += -xf * dcrot_dthd * s_rc3
        j2 += -xf * dcrot_dpsd * s_rc3 - k_rdm * drd * s_c4
    out[1, 0] = j0
    out[1, 1] = j1
    out[1, 2] = j2
    if mid == 0:  # no chordwise force: the sums as the paper's model has always formed them
        out[0, 0] = cps * n0 - sps * s_rn
        out[0, 1] = cps * n1
        out[0, 2] = cps * n2
        return cps * s_rn, q_ps
    out[0, 0] = cps * n0 - sps * s_rn + sps * t0 + cps * s_rt
    out[0, 1] = cps * n1 + sps * t1
    out[0, 2] = cps * n2 + sps * t2
    return cps * s_rn + sps * s_rt, q_ps


@njit(_nrt=False, cache=True)
def loads(r, c, dr, psi, theta_dot, psi_dot, p, k):
    """:func:`loads_sc` at the angle ``psi`` (rad)."""
    return loads_sc(r, c, dr, math.cos(psi), math.sin(psi), theta_dot, psi_dot, p, k)


@njit(_nrt=False, cache=True, fastmath=_FAST)
def wing_loads(r, c, dr, psi, theta_dot, psi_dot, rho, model_id):
    """(Q_theta, Q_psi, lift, drag) of the translation term of coefficient model ``model_id`` alone,
    with the pitch axis at the leading edge (the paper's geometry); :func:`loads` has every term."""
    xv = 0.75 if model_id == 0 else 0.0  # Eq. (8): the paper's 3/4-chord point
    return _loads(r, c, dr, math.cos(psi), math.sin(psi), theta_dot, psi_dot, rho, model_id, True, xv, 0.5,
                  0.0, 0.0, 0.0)


def added_inertia(strips, rho: float, pitch_axis_chord_fraction: float = 0.0):
    """The air's added inertias (dJ_z, dJ_yz, dJ_y) in kg m^2, to add to Eq. (18)'s J_z, J_yz, J_y.

    From the strip-wise kinetic energy of the air set moving by a flat plate,
    T_a = 1/2 sum [m_a (r theta_dot cos(psi) + s_m psi_dot)^2 + I_a psi_dot^2] dr, with
    m_a = pi rho c^2 / 4 per span (a circle of air on the chord), I_a = pi rho c^4 / 128 about
    mid-chord (Newman 1977, Marine Hydrodynamics, Table 4.2, ellipse of zero thickness) and
    s_m = (1/2 - x0) c the mid-chord's distance behind the pitch axis. Comparing with
    T = 1/2 omega^T I_B omega, omega = (-theta_dot sin psi, psi_dot, theta_dot cos psi) (Eq. 12-13):
    dJ_z = sum m_a r^2 dr, dJ_yz = sum m_a r s_m dr, dJ_y = sum (m_a s_m^2 + I_a) dr; no dJ_x.
    """
    r, c, dr = strips.r_m, strips.chord_m, strips.width_m
    m_a = 0.25 * math.pi * rho * c * c * dr
    s_m = (0.5 - pitch_axis_chord_fraction) * c
    return (float(np.sum(m_a * r * r)), float(np.sum(m_a * r * s_m)),
            float(np.sum(m_a * s_m * s_m + math.pi * rho * c ** 4 / 128.0 * dr)))


def rotational_damping_coefficient(model: str) -> float:
    """C_rd: the model's normal-force coefficient at 90 deg (a chord element moving normal to itself)."""
    return float(normal_force_coefficient(_PIO2, model_id(model)))


def aero_block(model: str, terms, rho: float, pitch_axis_chord_fraction: float = 0.0) -> np.ndarray:
    """The kernel's aero block (``N_AERO`` floats, offsets ``A_*``) for a coefficient model and term set.

    ``added_mass`` is not in the block: it goes into the mass matrix (:func:`added_inertia`).
    """
    x0 = float(pitch_axis_chord_fraction)
    mid = model_id(model)
    terms = tuple(terms)
    b = np.zeros(N_AERO)
    b[A_RHO] = rho
    b[A_MODEL] = mid
    b[A_TRANS] = 1.0 if "translation" in terms else 0.0
    b[A_XV] = (0.75 - x0) if mid == 0 else 0.0  # Eq. (8); measured models: translational velocity
    b[A_XF] = 0.5 - x0
    if "rotational_circulation" in terms:
        b[A_CROT] = math.pi * (0.75 - x0)  # Sane & Dickinson (2002), C_rot = pi (3/4 - x0)
    if "rotational_damping" in terms:
        crd = rotational_damping_coefficient(model)
        b[A_KRDF] = 0.5 * crd * ((1.0 - x0) ** 3 - x0 ** 3) / 3.0
        b[A_KRDM] = 0.5 * crd * ((1.0 - x0) ** 4 + x0 ** 4) / 4.0
    return b


def strip_loads(strips, psi, theta_dot, psi_dot, rho=1.225, model="paper"):
    """Per-strip normal and chordwise force, lift and drag (N) of one model's translation term
    (pitch axis at the leading edge), for analysis and plots."""
    mid = model_id(model)
    cps, sps = math.cos(psi), math.sin(psi)
    xv = 0.75 if mid == 0 else 0.0  # Eq. (8)
    f = np.array([_translation_strip(r, c, w, cps, sps, theta_dot, psi_dot, rho, mid, xv)
                  for r, c, w in zip(strips.r_m, strips.chord_m, strips.width_m)])
    fn, ft = f[:, 0], f[:, 1]
    return dict(normal_force_N=fn, chordwise_force_N=ft, lift_N=fn * sps - ft * cps,
                drag_N=-(fn * cps + ft * sps) * np.sign(theta_dot))


@njit(_nrt=False, cache=True)
def loads_along(r, c, dr, psi, theta_dot, psi_dot, p, k, out):
    """:func:`loads` at every sample of the histories ``psi``, ``theta_dot``, ``psi_dot`` -> ``out`` (n x 4)."""
    for i in range(psi.shape[0]):
        q_th, q_ps, lift, drag = loads(r, c, dr, psi[i], theta_dot[i], psi_dot[i], p, k)
        out[i, 0] = q_th
        out[i, 1] = q_ps
        out[i, 2] = lift
        out[i, 3] = drag
