"""Symbolic derivation of the equations of motion from the Lagrangian of Eqs. (12)-(14).

Run ``python -m flapmech.dynamics.derivation`` to print M, C and G; the tests compare them with
the compiled kernel of :mod:`flapmech.dynamics.model` at random states. Not on the hot path.

Kinematics: the wing frame is the fixed frame turned by theta about the vertical stroke axis
z_o and then by psi about the spar y_w, so the wing's angular velocity in its own frame is

    omega = (-theta_d sin psi, psi_d, theta_d cos psi).

With I_B of Eq. (13), T = 1/2 omega^T I_B omega + 1/2 J_h theta_d^2 (Eq. 12). The potential is
Eq. (14) with the lock term left out (it is a switched force, added in springs.py with its own
potential). The generalised aerodynamic forces follow from the virtual power of each strip's
forces (blade_element.py). The air's added mass (aero term ``added_mass``) needs no new derivation:
its strip-wise kinetic energy is T of Eq. (12) with J_z, J_yz, J_y raised (blade_element.added_inertia;
tests/test_aero_terms.py checks that identity symbolically), so M, C and G here hold with those inertias.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp


@lru_cache(maxsize=1)
def derive():
    """Return a dict of sympy expressions: ``M`` (2x2), ``C`` (2x1), ``G`` (2x1), ``T``, ``V``, symbols."""
    t = sp.symbols("t", real=True)
    Jx, Jy, Jz, Jyz, Jh, Mw, g, zw = sp.symbols("J_x J_y J_z J_yz J_h M_w g z_w", real=True)
    Kf1, Kf2, Kr1, Kr2 = sp.symbols("K_f1 K_f2 K_r1 K_r2", real=True)
    Phi0, w = sp.symbols("Phi_o omega", positive=True)
    theta = sp.Function("theta", real=True)(t)
    psi = sp.Function("psi", real=True)(t)
    thd, psd = theta.diff(t), psi.diff(t)

    omega = sp.Matrix([-thd * sp.sin(psi), psd, thd * sp.cos(psi)])
    IB = sp.Matrix([[Jx, 0, 0], [0, Jy, Jyz], [0, Jyz, Jz]])  # Eq. (13)
    T = sp.Rational(1, 2) * (omega.T * IB * omega)[0, 0] + sp.Rational(1, 2) * Jh * thd ** 2  # Eq. (12)
    phi = Phi0 * sp.sin(w * t)
    delta = phi - theta
    V = (-Mw * g * zw * sp.cos(psi) + Kf1 * delta ** 2 / 2 + Kf2 * delta ** 4 / 4
         + Kr1 * psi ** 2 / 2 + Kr2 * psi ** 4 / 4)  # Eq. (14) without the switched lock term
    L = T - V
    q = [theta, psi]
    qdd = [theta.diff(t, 2), psi.diff(t, 2)]
    eom = [sp.expand(sp.diff(L.diff(qi.diff(t)), t) - L.diff(qi)) for qi in q]
    M = sp.Matrix(2, 2, lambda i, j: sp.simplify(eom[i].coeff(qdd[j])))
    rest = [sp.expand(eom[i] - sum(M[i, j] * qdd[j] for j in range(2))) for i in range(2)]
    # split the remainder into velocity terms C and position terms G
    th_s, ps_s, thd_s, psd_s = sp.symbols("theta psi theta_d psi_d", real=True)
    sub = {thd: thd_s, psd: psd_s}
    rest = [r.subs(sub).subs({theta: th_s, psi: ps_s}) for r in rest]
    G = sp.Matrix([sp.simplify(r.subs({thd_s: 0, psd_s: 0})) for r in rest])
    C = sp.Matrix([sp.simplify(sp.expand(rest[i] - G[i])) for i in range(2)])
    Ms = M.subs({theta: th_s, psi: ps_s})
    syms = dict(t=t, theta=th_s, psi=ps_s, theta_d=thd_s, psi_d=psd_s, Jx=Jx, Jy=Jy, Jz=Jz, Jyz=Jyz, Jh=Jh,
                Mw=Mw, g=g, zw=zw, Kf1=Kf1, Kf2=Kf2, Kr1=Kr1, Kr2=Kr2, Phi0=Phi0, omega=w)
    Tsub = sp.simplify(T.subs(sub).subs({theta: th_s, psi: ps_s}))
    Vsub = V.subs({theta: th_s, psi: ps_s})
    return dict(M=sp.simplify(Ms), C=C, G=G, T=Tsub, V=Vsub, symbols=syms)


def numeric_functions():
    """Lambdified (M, C, G) taking keyword arguments named as in ``derive()['symbols']``."""
    d = derive()
    s = d["symbols"]
    args = [s[k] for k in ("t", "theta", "psi", "theta_d", "psi_d", "Jx", "Jy", "Jz", "Jyz", "Jh", "Mw", "g", "zw",
                           "Kf1", "Kf2", "Kr1", "Kr2", "Phi0", "omega")]
    return tuple(sp.lambdify(args, d[k], "numpy") for k in ("M", "C", "G"))


if __name__ == "__main__":  # pragma: no cover - a reader's tool
    d = derive()
    sp.pprint(d["M"])
    sp.pprint(d["C"])
    sp.pprint(d["G"])
