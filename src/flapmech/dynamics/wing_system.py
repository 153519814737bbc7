"""The wing on the paper's ideal drive as a hybrid system of ``flapmech.hybrid``.

State: the 8 components of ``dynamics/model.py`` (the first 4 mechanical: the variational
coordinates); one region, the lock state of Eq. (22) with the hold at the stop; no stop surface
(integrated to a given time). Parameters P = (p, r, c, dr, -, -): the kernel vector and the strips.
The equations are ``model.py``'s; this module only says how the integrator sees them.
"""

from __future__ import annotations

from numba import njit

from flapmech.dynamics.model import (PSI_STAR, drive_angle, lock_region, lock_transition, mass_matrix, rhs,
                                     wing_jacobian_into)
from flapmech.dynamics.springs import is_held, lock_state

PSI = 1  # the component whose crossing of +-psi* switches the lock
KINKS = (1, 2)  # psi and theta_dot: their sign changes are kinks of the blade-element field


@njit(_nrt=False, cache=True)
def wing_system_rhs(t, y, P, s, dy):
    rhs(t, y, P[0], P[1], P[2], P[3], s[0], dy)


@njit(_nrt=False, cache=True)
def wing_system_event(t, y, P, s):
    p = P[0]
    return lock_region(drive_angle(t, p)[0], y, s[0], p, P[1], P[2], P[3])


@njit(_nrt=False, cache=True)
def wing_system_surface(y, P, s):
    if is_held(s[0]):
        return -1, 0.0  # the hold ends smoothly (a continuous field)
    return PSI, (P[0][PSI_STAR] if y[PSI] > 0.0 else -P[0][PSI_STAR])


@njit(_nrt=False, cache=True)
def wing_system_transition(t, y, P, s, capture):
    p = P[0]
    return lock_transition(drive_angle(t, p)[0], y, s[0], p, P[1], P[2], P[3], capture)


@njit(_nrt=False, cache=True)
def wing_system_fallback(y, P):
    return lock_state(y[PSI], P[0][PSI_STAR])


@njit(_nrt=False, cache=True)
def wing_system_jacobian(t, y, P, s, J, qa):
    p = P[0]
    wing_jacobian_into(drive_angle(t, p)[0], y, p, P[1], P[2], P[3], s[0], J, qa)


@njit(_nrt=False, cache=True)
def wing_reset_into(y_plus, s_old, s_new, p, o, D, nvec):
    """D_R and the surface normal of a lock switch of the wing whose mechanics start at index ``o``.

    Returns True where the field is continuous across the switch (leaving a hold: S = I).
    Crossing psi = +-psi* the state is kept (D_R = I) unless the wing is caught and held: the
    stop's impulse then zeroes psi_dot and keeps p_theta, theta_dot+ = theta_dot- + m12/m11 psi_dot-.
    """
    n = D.shape[0]
    for a in range(n):
        nvec[a] = 0.0
        for b in range(n):
            D[a, b] = 1.0 if a == b else 0.0
    if is_held(s_old):
        return True
    nvec[o + 1] = 1.0
    if is_held(s_new):
        m11, m12, _ = mass_matrix(y_plus[o + 1], p)
        D[o + 1, o + 1] = 0.0
        D[o + 3, o + 3] = 0.0
        D[o + 2, o + 3] = m12 / m11
    return False
