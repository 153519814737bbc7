"""Translational force coefficients of the quasi-steady blade element (Eq. 9 and measured fits).

Each model gives, for an angle of attack alpha in [0, pi/2] (the blade-element kernel folds the
signs of the velocity out first), the coefficients of the force on a translating plate. How the
force is resolved differs (docs/model-reference.md, "Aerodynamics"):

- ``paper``: a force normal to the chord, C_N = (7/pi) alpha (Eq. 9). Its sectional lift and
  drag are its projections, C_L = C_N cos(alpha), C_D = C_N sin(alpha) (Eq. 11), so L/D = cot(alpha).
- ``dickinson1999``: the robofly fits of Dickinson, Lehmann & Sane (1999, Science 284, 1954-1960,
  Fig. 3), C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20 deg), C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)
  (alpha in deg inside the trigonometric arguments).
- ``whitney2010``: the fits used by Whitney & Wood (2010, J. Fluid Mech. 660, 197-220, Sec. 2.2),
  C_L = 1.8 sin(2 alpha), C_D = 1.9 - 1.5 cos(2 alpha).

The two measured models are resolved as their sources define the coefficients: lift
perpendicular to the velocity of the air relative to the strip, drag along it. On the chord
axes that is a normal coefficient C_N = C_L cos(alpha) + C_D sin(alpha) and a chordwise one
C_T = C_D cos(alpha) - C_L sin(alpha) (along the chord, towards the trailing edge for the air
coming from the leading edge); the paper's model has C_T = 0.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flapmech.errors import InputError

MODEL_IDS = {"paper": 0, "dickinson1999": 1, "whitney2010": 2}

_DEG = math.pi / 180.0


# ``_nrt=False``: no allocation, so no reference counting (see dynamics/model.py).


@njit(_nrt=False, cache=True, inline="always")
def _measured(alpha, model_id):
    """(C_L, C_D, dC_L/dalpha, dC_D/dalpha) of a measured model (model_id 1 or 2)."""
    if model_id == 1:
        a_l = 2.13 * alpha - 7.20 * _DEG
        a_d = 2.04 * alpha - 9.82 * _DEG
        return (0.225 + 1.58 * math.sin(a_l), 1.92 - 1.55 * math.cos(a_d),
                1.58 * 2.13 * math.cos(a_l), 1.55 * 2.04 * math.sin(a_d))
    s2 = math.sin(2.0 * alpha)
    c2 = math.cos(2.0 * alpha)
    return 1.8 * s2, 1.9 - 1.5 * c2, 3.6 * c2, 3.0 * s2


@njit(_nrt=False, cache=True)
def lift_drag_coefficients(alpha, model_id):
    """Sectional (C_L, C_D) at ``alpha`` (rad, in [0, pi/2]): lift across, drag along the velocity."""
    if model_id == 0:
        cn = (7.0 / math.pi) * alpha  # Eq. (9)
        return cn * math.cos(alpha), cn * math.sin(alpha)  # Eq. (11)
    cl, cd, _, _ = _measured(alpha, model_id)
    return cl, cd


@njit(_nrt=False, cache=True)
def normal_force_coefficient(alpha, model_id):
    """C_N for angle of attack ``alpha`` (rad, in [0, pi/2]); ``model_id`` from MODEL_IDS."""
    if model_id == 0:
        return (7.0 / math.pi) * alpha  # Eq. (9)
    cl, cd, _, _ = _measured(alpha, model_id)
    return cl * math.cos(alpha) + cd * math.sin(alpha)


@njit(_nrt=False, cache=True)
def normal_force_coefficient_slope(alpha, model_id):
    """dC_N/d alpha (1/rad) of :func:`normal_force_coefficient`, for the variational equations."""
    if model_id == 0:
        return 7.0 / math.pi
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    cl, cd, dcl, dcd = _measured(alpha, model_id)
    return dcl * ca - cl * sa + dcd * sa + cd * ca


@njit(_nrt=False, cache=True, inline="always")
def chord_coefficients(alpha, model_id):
    """(C_N, C_T, dC_N/dalpha, dC_T/dalpha): the coefficients on the chord axes and their slopes."""
    if model_id == 0:
        return (7.0 / math.pi) * alpha, 0.0, 7.0 / math.pi, 0.0  # Eq. (9): no chordwise force
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    cl, cd, dcl, dcd = _measured(alpha, model_id)
    cn = cl * ca + cd * sa
    ct = cd * ca - cl * sa
    return cn, ct, dcl * ca + dcd * sa + ct, dcd * ca - dcl * sa - cn


@njit(_nrt=False, cache=True, inline="always")
def chord_force_factors(u, w, alpha, model_id):
    """Strip forces on the chord axes per K = rho/2 c dr, from the velocity components u = |V_n|, w = |V_t|.

    Returns (g, h, dg/du, dg/dw, dh/du, dh/dw) with F_n = -K g sign(V_n), F_t = -K h sign(V_t):
    g = C_N(alpha) |V|^2, h = C_T(alpha) |V|^2, alpha = arctan(u / w) given (Eq. 9). For
    ``whitney2010`` the trigonometric fit is algebraic in u, w (sin alpha = u/|V|, cos alpha = w/|V|):
    g = u (4.0 w^2 + 3.4 u^2)/|V|, h = w (0.4 w^2 - 0.2 u^2)/|V|, with no trigonometric call.
    """
    v2 = u * u + w * w
    if model_id == 2:
        if v2 == 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        iv = 1.0 / math.sqrt(v2)
        a = 4.0 * w * w + 3.4 * u * u
        b = 0.4 * w * w - 0.2 * u * u
        g = u * a * iv
        h = w * b * iv
        iv2 = iv * iv
        return (g, h, (4.0 * w * w + 10.2 * u * u) * iv - g * u * iv2, 8.0 * u * w * iv - g * w * iv2,
                -0.4 * u * w * iv - h * u * iv2, (1.2 * w * w - 0.2 * u * u) * iv - h * w * iv2)
    cn, ct, dcn, dct = chord_coefficients(alpha, model_id)
    # v^2 dalpha/du = w, v^2 dalpha/dw = -u
    return cn * v2, ct * v2, dcn * w + 2.0 * cn * u, -dcn * u + 2.0 * cn * w, dct * w + 2.0 * ct * u, \
        -dct * u + 2.0 * ct * w


def model_id(name: str) -> int:
    """Integer id of a coefficient model for the compiled kernel."""
    try:
        return MODEL_IDS[name]
    except KeyError:
        raise InputError(f"unknown aero model {name!r}; allowed: {', '.join(MODEL_IDS)}", key="aero.model") from None


def sectional_coefficients(alpha_rad, model: str = "paper"):
    """Normal, lift and drag coefficients (C_N, C_L, C_D) at ``alpha_rad`` (array, rad)."""
    a = np.asarray(alpha_rad, dtype=float)
    mid = model_id(model)
    cn = np.vectorize(lambda x: normal_force_coefficient(x, mid), otypes=[float])(a)
    cl, cd = np.vectorize(lambda x: lift_drag_coefficients(x, mid), otypes=[float, float])(a)
    return cn, cl, cd
