"""Compiled adaptive Dormand-Prince 5(4) integrator that stops exactly at lock switches.

The lock torque (Eq. 22) is discontinuous at |psi| = psi* (paper law) or has a discontinuous
slope (hinge law). Stepping over such a point costs accuracy and order, so each accepted step is
checked for a change of the lock region, the crossing instant is found on the step's dense
output (quartic interpolant, Shampine 1986 -- the coefficients scipy's RK45 uses), the step is
retaken to end exactly there, and the lock state switches. The Runge-Kutta pair, its dense
output and error norm are in :mod:`flapmech.dynamics.dopri5` (shared with the drive train).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flapmech.dynamics.dopri5 import A as _A, B as _B, C as _C, dense as _dense, dense1 as _dense1
from flapmech.dynamics.dopri5 import error_norm, solution, stage_state
from flapmech.dynamics.model import (AERO_ON, PSI_STAR, drive_angle, lock_region, lock_transition, mass_matrix, rhs,
                                     wing_jacobian_into)
from flapmech.dynamics.springs import lock_state

STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_TOO_SMALL = 2
STATUS_NOT_FINITE = 3


# ``_nrt=False``: no allocation, so no reference counting (see dynamics/model.py).

@njit(_nrt=False, cache=True)
def _step(t, y, h, p, r, c, dr, s, K, ynew, atol, rtol, Ys):
    """One DP5(4) step from (t, y) with K[0] = f(t, y) given; returns the scaled error norm.

    The stage states are left in ``Ys`` for the variational equations.
    """
    for i in range(1, 6):
        stage_state(y, h, K, i, Ys[i])
        rhs(t + _C[i] * h, Ys[i], p, r, c, dr, s, K[i])
    solution(y, h, K, ynew)
    rhs(t + h, ynew, p, r, c, dr, s, K[6])
    return error_norm(y, ynew, h, K, atol, rtol)


@njit(_nrt=False, cache=True)
def _region_dense(t, y, h, K, th, s, p, r, c, dr, tmp):
    if s == 2 or s == -2:
        _dense(y, h, K, th, tmp)
        return lock_region(drive_angle(t + th * h, p)[0], tmp, s, p, r, c, dr)
    tmp[1] = _dense1(y, h, K, th, 1)
    return lock_region(0.0, tmp, s, p, r, c, dr)  # psi alone decides: phi unused


@njit(_nrt=False, cache=True)
def _find_crossing(t, y, h, K, s, p, r, c, dr, g0, tmp):
    """theta in [0, 1] where the step first leaves region ``s``, or -1 if it stays inside."""
    prev_th = 0.0
    prev_g = g0
    sliding = s == 2 or s == -2
    # the hold at the stop ends smoothly (continuous field): coarse checks and a loose root do;
    # the lock angle is crossed fast and then refined by Newton on the step (integrate)
    n_chk = 2 if sliding else 8
    x_tol = 1e-9 if sliding else 1e-12
    for m in range(1, n_chk + 1):
        th = m / n_chk
        g = _region_dense(t, y, h, K, th, s, p, r, c, dr, tmp)
        if g < 0.0:
            if prev_g < 0.0:
                return 0.0  # was already (numerically) outside at the start
            # Illinois false position on [prev_th, th]
            a, fa, b, fb = prev_th, prev_g, th, g
            side = 0
            for _ in range(100):
                x = (a * fb - b * fa) / (fb - fa)
                fx = _region_dense(t, y, h, K, x, s, p, r, c, dr, tmp)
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
                if b - a < x_tol:
                    break
            return b  # just past the crossing, so the new state's region holds there
        prev_th = th
        prev_g = g
    return -1.0


@njit(_nrt=False, cache=True)
def _kink_fraction(y, ynew, h, K):
    """theta in (0, 1) where psi or theta_dot first changes sign over the step, or -1.

    Located on the step's dense output (Illinois false position); the step is then retaken to
    end just past it.
    """
    best = 2.0
    for k in (1, 2):
        if (y[k] > 0.0) == (ynew[k] > 0.0) or y[k] == 0.0:
            continue
        a, fa, b, fb = 0.0, y[k], 1.0, ynew[k]
        side = 0
        for _ in range(60):
            x = (a * fb - b * fa) / (fb - fa)
            fx = _dense1(y, h, K, x, k)
            if (fx > 0.0) == (fa > 0.0):
                a, fa = x, fx
                if side == 1:
                    fb *= 0.5
                side = 1
            else:
                b, fb = x, fx
                if side == -1:
                    fa *= 0.5
                side = -1
            if b - a < 1e-9:
                break
        if b < best:
            best = b
    if best > 0.999 or best < 1e-6:
        return -1.0
    return best


@njit(_nrt=False, cache=True)
def _propagate_var(t, y, h, Ys, s, p, r, c, dr, Phi, KP, J, Pi, qa):
    """Carry the monodromy ``Phi`` (4x4) through the accepted step (t, y) -> t + h.

    The variational equations Phi' = J(t, y(t)) Phi are integrated with the same Runge-Kutta
    stages as the state (internal differentiation), so Phi is the derivative of the computed
    step map itself. ``KP`` (6x4x4), ``J``, ``Pi`` (4x4) and ``qa`` (2x3) are scratch.
    """
    for i in range(6):
        for a in range(4):
            for b in range(4):
                acc = 0.0
                for j in range(i):
                    acc += _A[i, j] * KP[j, a, b]
                Pi[a, b] = Phi[a, b] + h * acc
        yi = y if i == 0 else Ys[i]
        phi, _ = drive_angle(t + _C[i] * h, p)
        wing_jacobian_into(phi, yi, p, r, c, dr, s, J, qa)
        for a in range(4):
            for b in range(4):
                acc = 0.0
                for k in range(4):
                    acc += J[a, k] * Pi[k, b]
                KP[i, a, b] = acc
    for a in range(4):
        for b in range(4):
            acc = 0.0
            for j in range(6):
                acc += _B[j] * KP[j, a, b]
            Phi[a, b] += h * acc


@njit(cache=True)
def _saltation(t, y_minus, s_old, y_plus, s_new, p, r, c, dr, Phi):
    """Apply the saltation matrix of a lock switch at time t to ``Phi``.

    Crossing the lock angle (surface psi = +-psi*, normal e_psi) with the field jumping from f-
    to f+ and the state mapped by R: S = D_R + (f+ - D_R f-) e_psi^T / psi_dot-. Leaving the stop
    (a sliding exit) is continuous in the field: S = I.
    """
    if s_old == 2 or s_old == -2:
        return
    fm = np.empty(y_minus.shape[0])
    fp = np.empty(y_minus.shape[0])
    rhs(t, y_minus, p, r, c, dr, s_old, fm)
    rhs(t, y_plus, p, r, c, dr, s_new, fp)
    den = fm[1]
    if abs(den) < 1e-300:
        return
    D = np.eye(4)
    if (s_new == 2 or s_new == -2):
        m11, m12, _ = mass_matrix(y_plus[1], p)
        D[1, 1] = 0.0
        D[3, 3] = 0.0
        D[2, 3] = m12 / m11
    S = D.copy()
    for a in range(4):
        dfa = fp[a]
        for k in range(4):
            dfa -= D[a, k] * fm[k]
        S[a, 1] += dfa / den
    tmp = S @ Phi
    Phi[:, :] = tmp


@njit(cache=True)
def integrate(p, r, c, dr, y0, s0, t0, t1, rtol, atol, h0, h_max, t_out, Y_out, S_out, ev_t, ev_s,
              max_steps, capture, with_var, Phi):
    """Integrate the oscillator from (t0, y0, s0) to t1.

    Writes y at the sorted times ``t_out`` (within [t0, t1]) into ``Y_out`` (and the lock state
    into ``S_out``) and lock switches into ``ev_t``/``ev_s`` (as many as fit). A wing whose next bounce
    off the paper-law stop would rise less than ``capture * psi*`` is held there (see
    :func:`flapmech.dynamics.model.lock_transition`). With ``with_var`` the 4x4 ``Phi`` is
    carried along as d y(t1) / d y(t0) of the mechanical states (monodromy, saltation at switches).

    Returns
    -------
    (y1, s1, status, n_steps, n_rejected, n_events, n_written, n_fev)
    """
    n = y0.shape[0]
    psi_star = p[PSI_STAR]
    y = y0.copy()
    ynew = np.empty(n)
    K = np.empty((7, n))
    Ys = np.empty((7, n))
    y_minus = np.empty(n)
    tmp = np.empty(n)
    KP = np.empty((6, 4, 4))
    Jv = np.empty((4, 4))
    Pi = np.empty((4, 4))
    qa = np.empty((2, 3))
    h_mem = np.zeros(5)  # last step accepted in each lock state s (index s + 2)
    kinks = p[AERO_ON] != 0.0
    s = s0
    t = t0
    rhs(t, y, p, r, c, dr, s, K[0])
    h = min(h0, h_max, t1 - t0)
    n_out = t_out.shape[0]
    i_out = 0
    while i_out < n_out and t_out[i_out] < t0:
        i_out += 1
    while i_out < n_out and t_out[i_out] == t0:
        Y_out[i_out, :] = y
        S_out[i_out] = s
        i_out += 1
    n_steps = 0
    n_rej = 0
    n_ev = 0
    n_fev = 1
    status = STATUS_OK
    zero_len = 0
    while t1 - t > 1e-14 * max(1.0, abs(t1)):
        if n_steps + n_rej >= max_steps:
            status = STATUS_MAX_STEPS
            break
        if h > t1 - t:
            h = t1 - t
        if h < 1e-14 * max(1.0, abs(t)):
            status = STATUS_STEP_TOO_SMALL
            break
        n_fev += 6
        err = _step(t, y, h, p, r, c, dr, s, K, ynew, atol, rtol, Ys)
        if kinks and err > 0.1 and math.isfinite(err):
            # the blade-element field has a kink where V_t = r theta_dot sin(psi) changes sign
            # (alpha = atan(|V_n|/|V_t|)): a step across it loses its order. End it there.
            th_k = _kink_fraction(y, ynew, h, K)
            if th_k > 0.0:
                h *= th_k
                n_fev += 6
                err = _step(t, y, h, p, r, c, dr, s, K, ynew, atol, rtol, Ys)
        if not math.isfinite(err):
            h *= 0.2
            n_rej += 1
            if not np.all(np.isfinite(y)):
                status = STATUS_NOT_FINITE
                break
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** -0.2)
            n_rej += 1
            continue
        h_next = h * min(10.0, max(0.2, 0.9 * err ** -0.2 if err > 0 else 10.0))
        # --- did the step leave the lock region? ---
        th_e = _find_crossing(t, y, h, K, s, p, r, c, dr, lock_region(drive_angle(t, p)[0], y, s, p, r, c, dr), tmp)
        if th_e >= 0.0:
            h_e = th_e * h
            if h_e <= 1e-13 * max(1.0, abs(t)):
                # switch at the current instant (a graze, or a start exactly on the boundary)
                zero_len += 1
                y_minus[:] = y
                s_old = s
                if zero_len > 2:
                    s = lock_state(y[1], psi_star)
                else:
                    s = lock_transition(drive_angle(t, p)[0], y, s, p, r, c, dr, capture)
                if with_var:
                    _saltation(t, y_minus, s_old, y, s, p, r, c, dr, Phi)
                if n_ev < ev_t.shape[0]:
                    ev_t[n_ev] = t
                    ev_s[n_ev] = s
                n_ev += 1
                rhs(t, y, p, r, c, dr, s, K[0])
                continue
            n_fev += 6
            err = _step(t, y, h_e, p, r, c, dr, s, K, ynew, atol, rtol, Ys)
            # The switch must happen on the boundary psi = +-psi* itself, not where the (less
            # accurate) dense output put it: the step ends dt = -(psi - psi*)/psi_dot later.
            # A tiny dt is taken by one Euler step on the field already evaluated at the end
            # (K[6], error O(dt^2)); a larger one by Newton on the step length.
            bnd = psi_star if ynew[1] > 0.0 else -psi_star
            dt = 0.0
            if s != 2 and s != -2:
                for _ in range(4):
                    res = ynew[1] - bnd
                    if abs(res) <= 4e-16 * psi_star or ynew[3] == 0.0 or not math.isfinite(err):
                        break
                    dt = -res / ynew[3]
                    if abs(dt) <= 1e-4 * h_e:
                        for k in range(n):
                            ynew[k] += dt * K[6, k]
                        ynew[1] = bnd
                        break
                    dt = 0.0
                    h_try = h_e - res / ynew[3]
                    if h_try <= 0.0 or h_try > 1.5 * h_e:
                        break
                    h_e = h_try
                    n_fev += 6
                    err = _step(t, y, h_e, p, r, c, dr, s, K, ynew, atol, rtol, Ys)
            if err > 1.0 or not math.isfinite(err):
                h = 0.5 * h_e
                n_rej += 1
                rhs(t, y, p, r, c, dr, s, K[0])
                continue
            t_end = t + h_e
            while i_out < n_out and t_out[i_out] <= t_end:
                _dense(y, h_e, K, (t_out[i_out] - t) / h_e, Y_out[i_out])
                S_out[i_out] = s
                i_out += 1
            if with_var:
                _propagate_var(t, y, h_e, Ys, s, p, r, c, dr, Phi, KP, Jv, Pi, qa)
                if dt != 0.0:  # ... and through the Euler step onto the lock angle: Phi += dt J Phi
                    wing_jacobian_into(drive_angle(t_end + dt, p)[0], ynew, p, r, c, dr, s, Jv, qa)
                    for a in range(4):
                        for b in range(4):
                            acc = 0.0
                            for k in range(4):
                                acc += Jv[a, k] * Phi[k, b]
                            Pi[a, b] = Phi[a, b] + dt * acc
                    Phi[:, :] = Pi
            t = t_end + dt
            y[:] = ynew
            y_minus[:] = y
            s_old = s
            s = lock_transition(drive_angle(t, p)[0], y, s, p, r, c, dr, capture)
            if with_var:
                _saltation(t, y_minus, s_old, y, s, p, r, c, dr, Phi)
            if n_ev < ev_t.shape[0]:
                ev_t[n_ev] = t
                ev_s[n_ev] = s
            n_ev += 1
            n_steps += 1
            zero_len = 0
            rhs(t, y, p, r, c, dr, s, K[0])
            # The lock changes the time scale: restart with the step last accepted in the new
            # state (the bounces off the stop repeat, each a little shorter), else cautiously.
            h = h_mem[s + 2] if h_mem[s + 2] > 0.0 else max(h_e, 0.25 * h)
            h = min(h, h_max)
            continue
        zero_len = 0
        t_end = t + h
        while i_out < n_out and t_out[i_out] <= t_end:
            _dense(y, h, K, (t_out[i_out] - t) / h, Y_out[i_out])
            S_out[i_out] = s
            i_out += 1
        if with_var:
            _propagate_var(t, y, h, Ys, s, p, r, c, dr, Phi, KP, Jv, Pi, qa)
        t = t_end
        y[:] = ynew
        K[0, :] = K[6, :]
        n_steps += 1
        h_mem[s + 2] = h
        h = min(h_next, h_max)
    while i_out < n_out and t_out[i_out] <= t1 * (1 + 1e-14) and status == STATUS_OK:
        Y_out[i_out, :] = y
        S_out[i_out] = s
        i_out += 1
    return y, s, status, n_steps, n_rej, n_ev, i_out, n_fev
