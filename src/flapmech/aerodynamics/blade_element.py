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

from flapmech.aerodynamics.coefficients import chord_coefficients, model_id

# Strip loops are compiled with reassociation and contraction allowed, so that the sums over
# the strips vectorise; results then differ from a left-to-right sum by a few ulp.
_FAST = {"reassoc", "contract"}

_PIO2 = 0.5 * math.pi
_PIO4 = 0.25 * math.pi
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - fl(pi/2)

TERMS = ("translation", "rotational_circulation", "rotational_damping", "added_mass")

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


@njit(_nrt=False, cache=True, fastmath=_FAST, inline="always")
def _loads(r, c, dr, cps, sps, theta_dot, psi_dot, rho, mid, trans, xv, xf, c_rot, k_rdf, k_rdm):
    crot = c_rot * rho * abs(theta_dot) * psi_dot
    rd = rho * psi_dot * abs(psi_dot)
    krdf = k_rdf * rd
    krdm = k_rdm * rd
    sum_rn = 0.0  # sum r F_n
    sum_rt = 0.0  # sum r F_t
    sum_n = 0.0
    sum_t = 0.0
    q_ps = 0.0
    for i in range(r.shape[0]):
        ri = r[i]
        ci = c[i]
        fn = 0.0
        ft = 0.0
        if trans:
            vn = xv * ci * psi_dot + ri * theta_dot * cps  # Eq. (8)
            vt = ri * theta_dot * sps
            v2 = vn * vn + vt * vt
            alpha = angle_of_attack(abs(vn), abs(vt))  # Eq. (9), folded into [0, pi/2]
            cn, ct, _, _ = chord_coefficients(alpha, mid)
            q = 0.5 * rho * v2 * ci * dr[i]
            fn = -cn * q * _sgn(vn)  # Eq. (7)
            ft = -ct * q * _sgn(vt)
        fn -= crot * ri * ci * ci * dr[i]
        q_ps += xf * ci * fn - krdm * ci * ci * ci * ci * dr[i]
        fn -= krdf * ci * ci * ci * dr[i]
        sum_rn += ri * fn
        sum_rt += ri * ft
        sum_n += fn
        sum_t += ft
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
    trans = p[k + A_TRANS] != 0.0
    xv = p[k + A_XV]
    xf = p[k + A_XF]
    sth = _sgn(theta_dot)
    g_rot = p[k + A_CROT] * rho
    crot = g_rot * abs(theta_dot) * psi_dot
    dcrot_dthd = g_rot * sth * psi_dot
    dcrot_dpsd = g_rot * abs(theta_dot)
    rd = rho * psi_dot * abs(psi_dot)
    drd = 2.0 * rho * abs(psi_dot)
    krdf = p[k + A_KRDF]
    krdm = p[k + A_KRDM]
    sum_rn = 0.0
    sum_rt = 0.0
    q_ps = 0.0
    n0 = 0.0  # sum r dF_n/d(psi, theta_dot, psi_dot)
    n1 = 0.0
    n2 = 0.0
    t0 = 0.0  # sum r dF_t/d(...)
    t1 = 0.0
    t2 = 0.0
    m0 = 0.0  # dQ_psi/d(...)
    m1 = 0.0
    m2 = 0.0
    for i in range(r.shape[0]):
        ri = r[i]
        ci = c[i]
        cdr = ci * dr[i]
        fn = 0.0
        ft = 0.0
        dn0 = 0.0
        dn1 = 0.0
        dn2 = 0.0
        dt0 = 0.0
        dt1 = 0.0
        if trans:
            a = xv * ci
            vn = a * psi_dot + ri * theta_dot * cps
            vt = ri * theta_dot * sps
            u = abs(vn)
            w = abs(vt)
            v2 = u * u + w * w
            alpha = angle_of_attack(u, w)
            cn, ct, dcn, dct = chord_coefficients(alpha, mid)
            K = 0.5 * rho * cdr
            sn = _sgn(vn)
            st = _sgn(vt)
            fn = -cn * K * v2 * sn
            ft = -ct * K * v2 * st
            # alpha = atan(u / w): v^2 dalpha/du = w, v^2 dalpha/dw = -u
            dfn_dvn = -K * (dcn * w + 2.0 * cn * u)
            dfn_dvt = -sn * st * K * (-dcn * u + 2.0 * cn * w)
            dft_dvn = -sn * st * K * (dct * w + 2.0 * ct * u)
            dft_dvt = -K * (-dct * u + 2.0 * ct * w)
            # v_n, v_t against (psi, theta_dot, psi_dot)
            dvn0 = -ri * theta_dot * sps
            dvt0 = ri * theta_dot * cps
            dvn1 = ri * cps
            dvt1 = ri * sps
            dn0 = dfn_dvn * dvn0 + dfn_dvt * dvt0
            dn1 = dfn_dvn * dvn1 + dfn_dvt * dvt1
            dn2 = dfn_dvn * a
            dt0 = dft_dvn * dvn0 + dft_dvt * dvt0
            dt1 = dft_dvn * dvn1 + dft_dvt * dvt1
            t2 += ri * dft_dvn * a
        g = ri * ci * cdr  # rotational circulation: F = -crot r c^2 dr
        fn -= crot * g
        dn1 -= dcrot_dthd * g
        dn2 -= dcrot_dpsd * g
        arm = xf * ci
        c4 = ci * ci * ci * cdr
        q_ps += arm * fn - krdm * rd * c4
        m0 += arm * dn0
        m1 += arm * dn1
        m2 += arm * dn2 - krdm * drd * c4
        c3 = ci * ci * cdr  # rotational damping's normal force: -krdf rd c^3 dr
        fn -= krdf * rd * c3
        dn2 -= krdf * drd * c3
        sum_rn += ri * fn
        sum_rt += ri * ft
        n0 += ri * dn0
        n1 += ri * dn1
        n2 += ri * dn2
        t0 += ri * dt0
        t1 += ri * dt1
    out[0, 0] = cps * n0 - sps * sum_rn + sps * t0 + cps * sum_rt
    out[0, 1] = cps * n1 + sps * t1
    out[0, 2] = cps * n2 + sps * t2
    out[1, 0] = m0
    out[1, 1] = m1
    out[1, 2] = m2
    return cps * sum_rn + sps * sum_rt, q_ps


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
    from flapmech.aerodynamics.coefficients import normal_force_coefficient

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
    """Per-strip normal and chordwise force, lift and drag (N) of the translation term, for analysis and plots."""
    mid = model_id(model)
    out = np.array([wing_loads(np.array([r]), np.array([c]), np.array([w]), psi, theta_dot, psi_dot, rho, mid)
                    for r, c, w in zip(strips.r_m, strips.chord_m, strips.width_m)])
    cps, sps = math.cos(psi), math.sin(psi)
    lift, drag = out[:, 2], out[:, 3]
    # invert lift = F_n sin - F_t cos, drag sign(theta_dot) = -(F_n cos + F_t sin)
    horiz = -drag * np.sign(theta_dot)
    return dict(normal_force_N=lift * sps + horiz * cps, chordwise_force_N=horiz * sps - lift * cps,
                lift_N=lift, drag_N=drag)


@njit(_nrt=False, cache=True)
def loads_along(r, c, dr, psi, theta_dot, psi_dot, p, k, out):
    """:func:`loads` at every sample of the histories ``psi``, ``theta_dot``, ``psi_dot`` -> ``out`` (n x 4)."""
    for i in range(psi.shape[0]):
        q_th, q_ps, lift, drag = loads(r, c, dr, psi[i], theta_dot[i], psi_dot[i], p, k)
        out[i, 0] = q_th
        out[i, 1] = q_ps
        out[i, 2] = lift
        out[i, 3] = drag
