"""The hybrid systems ``flapmech.hybrid.integrator`` integrates, behind one interface.

A system is chosen by ``kind`` (a compile-time-cheap integer switch: numba caches one integrator
for all systems, where passing functions would recompile it in every process). Each supplies:

- ``system_rhs``: dy/dt in discrete states ``s`` (one per region);
- ``event_value(k)``: >= 0 while inside region k (k < len(s)), or before the stop surface (k = len(s));
- ``event_surface(k)``: the component and value whose crossing is the switch (-1 for a smooth exit);
- ``transition(k)``: the discrete state after leaving region k (may reset the state);
- ``fallback_state(k)``: the state the angle alone says, for a switch that repeats on the spot;
- ``jacobian``: d f / d y of the variational coordinates (the first nv states);
- ``reset_jacobian(k)``: the reset's derivative D_R and the surface normal (True: continuous field);
- ``has_stop``: whether the system ends at a stop surface (a Poincare section).

Systems: ``WING`` (one wing on the ideal sinusoid, ``dynamics/wing_system.py``) and ``TRAIN``
(the coupled drive train, ``actuator/drivetrain/model.py``). P = (p, r, c, dr, mp, lk) for both.
"""

from __future__ import annotations

from numba import njit

from flapmech.actuator.drivetrain.model import (train_event, train_fallback, train_jacobian, train_reset, train_rhs,
                                                train_surface, train_transition)
from flapmech.dynamics.wing_system import (wing_reset_into, wing_system_event, wing_system_fallback,
                                           wing_system_jacobian, wing_system_rhs, wing_system_surface,
                                           wing_system_transition)

WING = 0
TRAIN = 1


@njit(_nrt=False, cache=True)
def has_stop(kind):
    return kind == TRAIN


@njit(_nrt=False, cache=True)
def system_rhs(kind, t, y, P, s, dy, ws):
    if kind == TRAIN:
        train_rhs(y, P, s, dy, ws)
    else:
        wing_system_rhs(t, y, P, s, dy)


@njit(_nrt=False, cache=True)
def event_value(kind, k, t, y, P, s, ws):
    if kind == TRAIN:
        return train_event(k, y, P, s, ws)
    return wing_system_event(t, y, P, s)


@njit(_nrt=False, cache=True)
def event_surface(kind, k, y, P, s):
    if kind == TRAIN:
        return train_surface(k, y, P, s)
    return wing_system_surface(y, P, s)


@njit(_nrt=False, cache=True)
def transition(kind, k, t, y, P, s, capture, ws):
    if kind == TRAIN:
        return train_transition(k, y, P, s, capture, ws)
    return wing_system_transition(t, y, P, s, capture)


@njit(_nrt=False, cache=True)
def fallback_state(kind, k, y, P):
    if kind == TRAIN:
        return train_fallback(k, y, P)
    return wing_system_fallback(y, P)


@njit(_nrt=False, cache=True)
def jacobian(kind, t, y, P, s, J, ws):
    if kind == TRAIN:
        train_jacobian(y, P, s, J, ws)
    else:
        wing_system_jacobian(t, y, P, s, J, ws[2])


@njit(_nrt=False, cache=True)
def reset_jacobian(kind, k, t, y_plus, s_old, s_new, P, D, nvec, ws):
    if kind == TRAIN:
        return train_reset(k, y_plus, s_old, s_new, P, D, nvec)
    return wing_reset_into(y_plus, s_old, s_new, P[0], 0, D, nvec)
