"""Spring laws: the flapping spring, the rotation spring and the rotation lock (Eqs. 14, 20, 22).

Torques are restoring moments (what appears in G of Eq. 17); energies are their potentials, so
that the energy of the undriven, undamped oscillator is exactly conserved.

The lock has a discrete state ``s``: +1 while psi >= psi*, -1 while psi <= -psi*, 0 between. The
integrator switches ``s`` at the exact crossing instants, so the kernel never evaluates the
discontinuous law on the wrong side. The paper law has one more pair of states, s = +-2: the
wing held *at* +-psi* (a Filippov sliding mode; see dynamics/model.py), which is where a wing
pressed against the stop by the air comes to rest instead of bouncing forever.

Lock laws (``law`` id):
  0 ``paper``: Eq. (22) as printed, torque K_r3 psi while locked. Its potential is
    K_r3 (psi^2 - psi*^2)/2 while locked (Eq. 14 writes K_r3 psi^2/2, which is not the potential
    of the switched torque: see docs/paper-discrepancies.md).
  1 ``hinge``: a stop spring K_r3 (|psi| - psi*) sign(psi), continuous at psi*; potential
    K_r3 (|psi| - psi*)^2/2.
"""

from __future__ import annotations

from numba import njit

LOCK_LAW_IDS = {"paper": 0, "hinge": 1}

# Lock states s of a wing (Eq. 22 and the hold of docs/paper-discrepancies.md item 6): rotating
# freely, pressing into the lock spring beyond +psi* / -psi*, or held at +psi* / -psi* by the air
# (the sliding limit of the bounces). ``s + 2`` indexes arrays by state.
FREE = 0
LOCKED_POS = 1
LOCKED_NEG = -1
HELD_POS = 2
HELD_NEG = -2


# ``_nrt=False``: no allocation, so no reference counting (see dynamics/model.py).


@njit(_nrt=False, cache=True)
def flap_spring_torque(delta, k_f1, k_f2):
    """Torque (N m) the flapping spring applies to the holder, delta = phi - theta (Eqs. 20, 24)."""
    return k_f1 * delta + k_f2 * delta * delta * delta


@njit(_nrt=False, cache=True)
def flap_spring_energy(delta, k_f1, k_f2):
    """Potential (J) of the flapping spring (Eq. 14)."""
    d2 = delta * delta
    return 0.5 * k_f1 * d2 + 0.25 * k_f2 * d2 * d2


@njit(_nrt=False, cache=True)
def rotation_spring_torque(psi, k_r1, k_r2):
    """Restoring torque (N m) of the rotation spring K_r1 psi + K_r2 psi^3 (Eq. 20)."""
    return k_r1 * psi + k_r2 * psi * psi * psi


@njit(_nrt=False, cache=True)
def rotation_spring_energy(psi, k_r1, k_r2):
    """Potential (J) of the rotation spring (Eq. 14)."""
    p2 = psi * psi
    return 0.5 * k_r1 * p2 + 0.25 * k_r2 * p2 * p2


@njit(_nrt=False, cache=True)
def lock_state(psi, psi_star):
    """The lock state s of an angle: +1 beyond +psi*, -1 beyond -psi*, else 0 (Eq. 22)."""
    if psi >= psi_star:
        return 1
    if psi <= -psi_star:
        return -1
    return 0


@njit(_nrt=False, cache=True)
def is_held(s):
    """Whether lock state ``s`` is a hold at the stop (psi = +-psi*, psi_dot = 0)."""
    return s == HELD_POS or s == HELD_NEG


@njit(_nrt=False, cache=True)
def lock_torque(psi, k_r3, psi_star, law, s):
    """Restoring torque (N m) of the lock in state ``s`` (Eq. 22 for law 0)."""
    if s == 0:
        return 0.0
    if law == 0:
        return k_r3 * psi  # Eq. (22)
    return k_r3 * (psi - (1 if s > 0 else -1) * psi_star)


@njit(_nrt=False, cache=True)
def lock_energy(psi, k_r3, psi_star, law, s):
    """Potential (J) of the lock in state ``s``; zero at the lock angle for both laws."""
    if s == 0:
        return 0.0
    if law == 0:
        return 0.5 * k_r3 * (psi * psi - psi_star * psi_star)
    d = psi - (1 if s > 0 else -1) * psi_star
    return 0.5 * k_r3 * d * d
