"""Normal-force coefficient models C_N(alpha) of the quasi-steady blade element (Eq. 9).

Each model gives the coefficient of the force normal to the chord, for an angle of attack
alpha in [0, pi/2] (the blade-element kernel folds the sign of the velocity out first):

- ``paper``: C_N = (7/pi) alpha (Eq. 9).
- ``dickinson1999``: Dickinson, Lehmann & Sane (1999) robofly fits,
  C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20 deg), C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)
  (alpha in deg inside the trigonometric arguments), projected on the normal:
  C_N = C_L cos(alpha) + C_D sin(alpha).
- ``whitney2010``: Whitney & Wood (2010), C_L = 1.8 sin(2 alpha), C_D = 1.9 - 1.5 cos(2 alpha),
  C_N = C_L cos(alpha) + C_D sin(alpha).

With the force normal to the plate, sectional lift and drag follow from C_N alone:
C_L = C_N cos(alpha), C_D = C_N sin(alpha) (Eq. 11 with alpha = pi/2 - psi).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MODEL_IDS = {"paper": 0, "dickinson1999": 1, "whitney2010": 2}

_DEG = math.pi / 180.0


# ``_nrt=False``: no allocation, so no reference counting (see dynamics/model.py).


@njit(_nrt=False, cache=True)
def normal_force_coefficient(alpha, model_id):
    """C_N for angle of attack ``alpha`` (rad, in [0, pi/2]); ``model_id`` from MODEL_IDS."""
    if model_id == 0:
        return (7.0 / math.pi) * alpha  # Eq. (9)
    if model_id == 1:
        cl = 0.225 + 1.58 * math.sin(2.13 * alpha - 7.20 * _DEG)
        cd = 1.92 - 1.55 * math.cos(2.04 * alpha - 9.82 * _DEG)
    else:
        cl = 1.8 * math.sin(2.0 * alpha)
        cd = 1.9 - 1.5 * math.cos(2.0 * alpha)
    return cl * math.cos(alpha) + cd * math.sin(alpha)


@njit(_nrt=False, cache=True)
def normal_force_coefficient_slope(alpha, model_id):
    """dC_N/d alpha (1/rad) of :func:`normal_force_coefficient`, for the variational equations."""
    if model_id == 0:
        return 7.0 / math.pi
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    if model_id == 1:
        cl = 0.225 + 1.58 * math.sin(2.13 * alpha - 7.20 * _DEG)
        cd = 1.92 - 1.55 * math.cos(2.04 * alpha - 9.82 * _DEG)
        dcl = 1.58 * 2.13 * math.cos(2.13 * alpha - 7.20 * _DEG)
        dcd = 1.55 * 2.04 * math.sin(2.04 * alpha - 9.82 * _DEG)
    else:
        cl = 1.8 * math.sin(2.0 * alpha)
        cd = 1.9 - 1.5 * math.cos(2.0 * alpha)
        dcl = 3.6 * math.cos(2.0 * alpha)
        dcd = 3.0 * math.sin(2.0 * alpha)
    return dcl * ca - cl * sa + dcd * sa + cd * ca


def model_id(name: str) -> int:
    """Integer id of a coefficient model for the compiled kernel."""
    from flapmech.errors import InputError

    try:
        return MODEL_IDS[name]
    except KeyError:
        raise InputError(f"unknown aero model {name!r}; allowed: {', '.join(MODEL_IDS)}", key="aero.model") from None


def sectional_coefficients(alpha_rad, model: str = "paper"):
    """Normal, lift and drag coefficients (C_N, C_L, C_D) at ``alpha_rad`` (array, rad)."""
    a = np.asarray(alpha_rad, dtype=float)
    mid = model_id(model)
    cn = np.vectorize(lambda x: normal_force_coefficient(x, mid), otypes=[float])(a)
    return cn, cn * np.cos(a), cn * np.sin(a)
