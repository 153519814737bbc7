"""Wing planform, blade-element strips, mass and inertia about the wing base.

Frame (the paper's Fig. 2A): y along the spar (span), measured from the wing base B on the
flapping axis; d chordwise, the distance *behind* the spar (the paper's -z_w direction); the
wing normal is x. A thin wing has all its mass at x = 0, so

    J_y  = int d^2 dm          (about the spar axis)
    J_z  = int y^2 dm          (about the root chord line)
    J_x  = int (y^2 + d^2) dm  (about the normal, = J_y + J_z)
    J_yz = int y d dm          (> 0 for a wing behind its spar; Eq. 13)
    z_w  = int d dm / M_w      (centre of mass behind the spar; the paper's z_w = c/2)

The membrane lies between y = r0 and y = r0 + R (``root_offset_m``, ``span_m``) and between the
leading edge d = -x0 c(y) and the trailing edge d = (1 - x0) c(y), with the spar (the pitch axis)
a fraction x0 = ``pitch_axis_chord_fraction`` of the chord behind the leading edge (0 in the paper).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate

from flapmech.design import Wing


def chord_at(wing: Wing, eta):
    """Chord c (m) at normalised span position ``eta`` = (y - r0)/R in [0, 1].

    All planforms have mean chord ``wing.chord_m``:
    rectangular c = c_bar; tapered c = 2 c_bar/(1+lam) (1 - (1-lam) eta);
    elliptical c = (4/pi) c_bar sqrt(1 - eta^2).
    """
    eta = np.asarray(eta, dtype=float)
    cbar = wing.chord_m
    if wing.planform == "rectangular":
        return np.full_like(eta, cbar)
    if wing.planform == "tapered":
        lam = wing.taper_ratio
        return 2.0 * cbar / (1.0 + lam) * (1.0 - (1.0 - lam) * eta)
    if wing.planform == "elliptical":
        return (4.0 / math.pi) * cbar * np.sqrt(np.clip(1.0 - eta * eta, 0.0, None))
    raise ValueError(f"unknown planform {wing.planform!r}")


@dataclass(frozen=True)
class Strips:
    """Blade elements: equal-width strips, evaluated at their mid-span (midpoint rule).

    Attributes
    ----------
    r_m : ndarray
        Radial position of each strip's centre from the flapping axis (m).
    chord_m : ndarray
        Chord of each strip (m).
    width_m : ndarray
        Strip width dr (m).
    """

    r_m: np.ndarray
    chord_m: np.ndarray
    width_m: np.ndarray

    @property
    def area_m2(self) -> float:
        return float(np.sum(self.chord_m * self.width_m))


def strips(wing: Wing, n: int) -> Strips:
    """``n`` equal-width blade elements of ``wing``.

    For the elliptical planform the strip chord is the strip's mean chord (exact area), so the
    tip strip is not starved by the square-root singularity of dc/dy there.
    """
    n = int(n)
    edges = np.linspace(0.0, 1.0, n + 1)
    eta = 0.5 * (edges[1:] + edges[:-1])
    R = wing.span_m
    width = np.full(n, R / n)
    if wing.planform == "elliptical":
        # exact mean of sqrt(1 - eta^2) over each strip
        F = lambda e: 0.5 * (e * np.sqrt(1 - e * e) + np.arcsin(e))  # noqa: E731
        mean = (F(edges[1:]) - F(edges[:-1])) / np.diff(edges)
        chord = (4.0 / math.pi) * wing.chord_m * mean
    else:
        chord = chord_at(wing, eta)
    r = wing.root_offset_m + eta * R
    return Strips(r_m=r, chord_m=np.asarray(chord, float), width_m=width)


@dataclass(frozen=True)
class MassProperties:
    """Mass, centre of mass and the inertia tensor entries of Eq. (13) about the wing base (SI)."""

    mass_kg: float
    com_chord_offset_m: float  # z_w
    com_span_m: float
    Jx_kg_m2: float
    Jy_kg_m2: float
    Jz_kg_m2: float
    Jyz_kg_m2: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(4)  # exact to degree 7 on [-1, 1]
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W   # ... mapped to [0, 1]


def _membrane_moments(wing: Wing):
    """Integrals over the membrane per unit areal density: area, int d, int y, int d^2, int y^2, int y d."""
    R, r0 = wing.span_m, wing.root_offset_m

    def q(fun):
        # integrate over eta in [0,1]; y = r0 + eta R, dy = R d eta
        if wing.planform == "elliptical":
            # eta = sin(t) removes the square-root end singularity
            g = lambda t: fun(math.sin(t), float(chord_at(wing, math.sin(t)))) * math.cos(t)  # noqa: E731
            val, _ = integrate.quad(g, 0.0, math.pi / 2, epsabs=0, epsrel=1e-13, limit=200)
        else:
            # chord linear in eta: every integrand is a cubic, exact with Gauss-Legendre nodes
            val = float(np.sum(_GL_W * fun(_GL_X, chord_at(wing, _GL_X))))
        return val * R

    y = lambda e: r0 + e * R  # noqa: E731
    x0 = wing.pitch_axis_chord_fraction  # d runs from -x0 c to (1 - x0) c
    k1, k2 = (1.0 - 2.0 * x0) / 2.0, ((1.0 - x0) ** 3 + x0 ** 3) / 3.0
    area = q(lambda e, c: c)
    Id = q(lambda e, c: k1 * c * c)
    Iy = q(lambda e, c: y(e) * c)
    Idd = q(lambda e, c: k2 * c ** 3)
    Iyy = q(lambda e, c: y(e) ** 2 * c)
    Iyd = q(lambda e, c: k1 * y(e) * c * c)
    return area, Id, Iy, Idd, Iyy, Iyd


@functools.lru_cache(maxsize=256)  # a Wing is frozen: every solve of one design reuses its quadratures
def mass_properties(wing: Wing) -> MassProperties:
    """Mass, centre of mass and inertias of ``wing`` about the base B (Eq. 13).

    ``spar_membrane``: a thin spar along d = 0 of linear density lambda over the span plus a
    membrane of areal density sigma. ``total``: ``wing_mass_kg`` spread uniformly over the
    membrane. ``inertia``: the given values.
    """
    if wing.mass_model == "inertia":
        return MassProperties(wing.wing_mass_kg, wing.com_chord_offset_m, float("nan"),
                              wing.Jx_kg_m2, wing.Jy_kg_m2, wing.Jz_kg_m2, wing.Jyz_kg_m2)
    area, Id, Iy, Idd, Iyy, Iyd = _membrane_moments(wing)
    if wing.mass_model == "total":
        sigma, lam = wing.wing_mass_kg / area, 0.0
    else:
        sigma, lam = wing.membrane_areal_density_kg_m2, wing.spar_linear_density_kg_m
    R, r0 = wing.span_m, wing.root_offset_m
    spar_m = lam * R
    spar_y = lam * ((r0 + R) ** 2 - r0 ** 2) / 2
    spar_yy = lam * ((r0 + R) ** 3 - r0 ** 3) / 3
    M = sigma * area + spar_m
    Jy = sigma * Idd
    Jz = sigma * Iyy + spar_yy
    return MassProperties(
        mass_kg=M,
        com_chord_offset_m=sigma * Id / M,
        com_span_m=(sigma * Iy + spar_y) / M,
        Jx_kg_m2=Jy + Jz,
        Jy_kg_m2=Jy,
        Jz_kg_m2=Jz,
        Jyz_kg_m2=sigma * Iyd,
    )
