"""Springs a builder can buy or wind: helical torsion springs of round wire, and flexures.

Formulas (Budynas & Nisbett, *Shigley's Mechanical Engineering Design*, 9th ed., Sec. 10-12)::

    C   = D / d                                      spring index
    K_i = (4 C^2 - C - 1) / (4 C (C - 1))            stress-correction factor, inner fibre (Eq. 10-43)
    sigma = K_i 32 M / (pi d^3)                      bending stress of the wire (Eq. 10-44)
    N_a = N_b + (l_1 + l_2) / (3 pi D)               active turns: body turns plus the legs (Eq. 10-47)
    k'  = d^4 E / (10.8 D N_a)                       rate per turn (Eq. 10-51; 10.8, not the ideal 10.19,
                                                     for the friction of the coils on the arbor)
    D'  = N_b D / (N_b + theta'),  theta' in turns   coil diameter wound up by theta' (Eq. 10-53)

A flexure is a stack of n equal leaves of length L, width w, thickness t bent by a pure moment:
each bends into a circular arc, so ``k = n E w t^3 / (12 L)`` and ``sigma = 6 M / (n w t^2)`` hold at
any angle (the elastica under a pure moment), though the centre of rotation moves by ~L/2 with the
angle. Leaves that slide on each other do not share shear, so the stack's rate is n times a leaf's.

Checks: static, ``allowable / max stress`` (the allowable of the material at that size); fatigue,
the Goodman margin ``1 / (sigma_a / S_e + sigma_m / S_ut)`` with the fully reversed endurance limit
S_e at 1e7 cycles. A spring whose margins fall below 1 at every size in the catalogue cannot be made
and is reported so (``feasible`` false, ``message`` says what it would take); a torque law with a
cubic term that is not negligible at the largest deflection is reported too: no standard part gives
it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache, partial
from typing import Any

import numpy as np

from flapmech.build.materials import Material, catalogue
from flapmech.errors import InputError, check_range

__all__ = [
    "KINDS",
    "SpringDesign",
    "SpringDuty",
    "SpringRules",
    "active_turns",
    "design_spring",
    "flexure_rate",
    "flexure_stress",
    "goodman_margin",
    "loaded_coil_diameter",
    "torsion_rate",
    "torsion_stress",
    "torsion_stress_factor",
]

KINDS = ("auto", "torsion", "flexure")
_ARBOR_FACTOR = 10.8  # Shigley Eq. 10-51 (the ideal beam value is 64 / (2 pi) = 10.19)


# ---- the formulas ----------------------------------------------------------------------------------

def torsion_stress_factor(index):
    """K_i, the inner-fibre stress-correction factor of a torsion spring of index C = D/d (Eq. 10-43)."""
    C = np.asarray(index, dtype=float)
    return (4.0 * C * C - C - 1.0) / (4.0 * C * (C - 1.0))


def torsion_stress(torque_Nm, wire_diameter_m, index):
    """Largest bending stress (Pa) of the wire, sigma = K_i 32 M / (pi d^3) (Eq. 10-44)."""
    d = np.asarray(wire_diameter_m, dtype=float)
    return torsion_stress_factor(index) * 32.0 * np.asarray(torque_Nm, dtype=float) / (math.pi * d ** 3)


def active_turns(body_turns, mean_coil_diameter_m, leg1_m, leg2_m):
    """N_a = N_b + (l_1 + l_2) / (3 pi D): the straight legs bend too (Eq. 10-47)."""
    return body_turns + (leg1_m + leg2_m) / (3.0 * math.pi * mean_coil_diameter_m)


def torsion_rate(wire_diameter_m, mean_coil_diameter_m, active_turns_, youngs_modulus_Pa):
    """Rate (N m/rad) of a helical torsion spring: k' = d^4 E / (10.8 D N_a) per turn (Eq. 10-51)."""
    per_turn = wire_diameter_m ** 4 * youngs_modulus_Pa / (_ARBOR_FACTOR * mean_coil_diameter_m * active_turns_)
    return per_turn / (2.0 * math.pi)


def loaded_coil_diameter(mean_coil_diameter_m, body_turns, deflection_rad):
    """Mean coil diameter (m) wound up by ``deflection_rad``: D' = N_b D / (N_b + theta') (Eq. 10-53)."""
    return body_turns * mean_coil_diameter_m / (body_turns + abs(deflection_rad) / (2.0 * math.pi))


def flexure_rate(youngs_modulus_Pa, width_m, thickness_m, length_m, leaves=1):
    """Rate (N m/rad) of a stack of leaves bent by a pure moment, n E w t^3 / (12 L)."""
    return leaves * youngs_modulus_Pa * width_m * thickness_m ** 3 / (12.0 * length_m)


def flexure_stress(torque_Nm, width_m, thickness_m, leaves=1):
    """Surface bending stress (Pa) of a stack of leaves under a moment, 6 M / (n w t^2)."""
    return 6.0 * np.asarray(torque_Nm, dtype=float) / (leaves * width_m * thickness_m ** 2)


def goodman_margin(stress_amplitude_Pa, stress_mean_Pa, endurance_limit_Pa, tensile_strength_Pa):
    """Fatigue margin n = 1 / (sigma_a / S_e + sigma_m / S_ut) (modified Goodman; Shigley Eq. 6-46)."""
    demand = stress_amplitude_Pa / endurance_limit_Pa + max(stress_mean_Pa, 0.0) / tensile_strength_Pa
    return math.inf if demand == 0.0 else 1.0 / demand


# ---- what a spring must do, and the rules of the search -------------------------------------------

@dataclass(frozen=True)
class SpringDuty:
    """What one spring of the vehicle must do (SI).

    Attributes
    ----------
    name : str
        ``flapping``, ``rotation`` or ``lock``.
    stiffness_Nm_per_rad : float
        The linear rate the part must give.
    cubic_Nm_per_rad3 : float
        The cubic term of the torque law (K_f2, K_r2); a part gives none.
    max_torque_Nm, min_torque_Nm : float
        Extremes of the spring's torque over a cycle (signed; a reversing spring has min = -max).
    max_deflection_rad : float
        Largest deflection from the spring's free position.
    frequency_hz : float
        Load cycles per second (the flapping frequency).
    quantity : int
        Parts of this duty on the vehicle.
    """

    name: str
    stiffness_Nm_per_rad: float
    cubic_Nm_per_rad3: float
    max_torque_Nm: float
    min_torque_Nm: float
    max_deflection_rad: float
    frequency_hz: float
    quantity: int = 1

    @property
    def stored_energy_J(self) -> float:
        """Largest elastic energy of a linear part of this rate at the largest torque, M^2 / (2 k) (J)."""
        m = max(abs(self.max_torque_Nm), abs(self.min_torque_Nm))
        return m * m / (2.0 * self.stiffness_Nm_per_rad) if self.stiffness_Nm_per_rad > 0 else math.inf

    @property
    def cubic_share(self) -> float:
        """|cubic torque| / |linear torque| at the largest deflection (dimensionless)."""
        x = self.max_deflection_rad
        lin = self.stiffness_Nm_per_rad * x
        return abs(self.cubic_Nm_per_rad3) * x ** 3 / lin if lin > 0 else (math.inf if self.cubic_Nm_per_rad3 else 0.0)


@dataclass(frozen=True)
class SpringRules:
    """Rules of the spring search.

    Attributes
    ----------
    kind : {"auto", "torsion", "flexure"}
        The kind of part to consider; ``auto`` takes the lightest of both.
    safety_factor : float
        The margins a chosen part should have (static and fatigue). A part with margins between 1
        and this is made but flagged; below 1 at every size it cannot be made.
    spring_index : (float, float)
        Range of C = D/d of a torsion spring (Shigley recommends 4-12).
    body_turns : (float, float)
        Range of body turns N_b of a torsion spring.
    leg_length_m : float
        Length of each straight leg of a torsion spring.
    flexure_length_m, flexure_width_m : (float, float)
        Ranges of a flexure's free length and width.
    min_flexure_aspect : float
        Least width / thickness of a flexure (a leaf, not a bar).
    max_leaves : int
        Most leaves in a flexure stack.
    cubic_tolerance : float
        Largest cubic share (cubic / linear torque at the largest deflection) a linear part may ignore.
    clamp_length_m : float
        Length of each clamped end of a flexure's leaves, beyond its free length.
    """

    kind: str = "auto"
    safety_factor: float = 1.5
    spring_index: tuple = (4.0, 12.0)
    body_turns: tuple = (2.0, 30.0)
    leg_length_m: float = 5e-3
    flexure_length_m: tuple = (2e-3, 40e-3)
    flexure_width_m: tuple = (1e-3, 20e-3)
    min_flexure_aspect: float = 3.0
    max_leaves: int = 8
    cubic_tolerance: float = 0.05
    clamp_length_m: float = 3e-3

    def __post_init__(self):
        if self.kind not in KINDS:
            raise InputError(f"must be one of {', '.join(KINDS)}, got {self.kind!r}", key="kind")
        check_range(self.safety_factor, "safety_factor", 1.0, 100.0)
        check_range(self.leg_length_m, "leg_length_m", 0.0, 1.0, unit="m")
        check_range(self.clamp_length_m, "clamp_length_m", 0.0, 0.1, lo_open=True, unit="m")
        check_range(self.cubic_tolerance, "cubic_tolerance", 0.0, 10.0)
        check_range(self.max_leaves, "max_leaves", 1, 100)
        for name in ("spring_index", "body_turns", "flexure_length_m", "flexure_width_m"):
            lo, hi = getattr(self, name)
            if not 0 < lo < hi:
                raise InputError(f"must be (min, max) with 0 < min < max, got {(lo, hi)!r}", key=name)
        if self.spring_index[0] <= 1.0:
            raise InputError("the spring index must exceed 1 (K_i is singular at C = 1)", key="spring_index")


# ---- the result ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SpringDesign:
    """One realized spring: the part, its stresses and margins, its mass (SI).

    ``kind`` is ``torsion`` (``wire_diameter_m``, ``mean_coil_diameter_m``, ``active_turns``,
    ``body_turns``, ``leg_length_m``) or ``flexure`` (``length_m``, ``width_m``, ``thickness_m`` of each of ``leaves``);
    the other kind's fields are NaN. ``feasible`` is false when no part in the catalogue reaches a
    margin of 1 or the torque law has a cubic term no standard part gives; ``message`` says why and
    what it would take. ``stiffness_Nm_per_rad`` is what the vehicle asks;
    ``realized_stiffness_Nm_per_rad`` is the part's rate from the formulas (turns and widths are
    continuous, so they agree to rounding).
    """

    duty: SpringDuty
    kind: str
    material: Material | None
    max_stress_Pa: float
    allowable_stress_Pa: float
    endurance_limit_Pa: float
    tensile_strength_Pa: float
    stress_margin: float
    fatigue_margin: float
    mass_kg: float
    realized_stiffness_Nm_per_rad: float
    feasible: bool
    message: str
    wire_diameter_m: float = math.nan
    mean_coil_diameter_m: float = math.nan
    active_turns: float = math.nan
    body_turns: float = math.nan
    leg_length_m: float = math.nan
    loaded_coil_diameter_m: float = math.nan
    length_m: float = math.nan
    width_m: float = math.nan
    thickness_m: float = math.nan
    leaves: int = 0
    candidates: int = field(default=0, compare=False)

    @property
    def name(self) -> str:
        return self.duty.name

    @property
    def stiffness_Nm_per_rad(self) -> float:
        return self.duty.stiffness_Nm_per_rad

    @property
    def hours_to_1e7_cycles(self) -> float:
        """Flight time (h) in which the spring sees the 1e7 cycles of its endurance limit."""
        return 1e7 / self.duty.frequency_hz / 3600.0

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``flapmech build``: each spring's geometry, stiffness and stress, its duty and its margins."""
        d = self.duty
        out: dict[str, Any] = {
            "name": d.name, "stiffness_Nm_per_rad": d.stiffness_Nm_per_rad, "kind": self.kind,
            "material": None if self.material is None else self.material.key,
            "material_name": None if self.material is None else self.material.name,
            "youngs_modulus_Pa": math.nan if self.material is None else self.material.youngs_modulus_Pa,
            "max_stress_Pa": self.max_stress_Pa, "allowable_stress_Pa": self.allowable_stress_Pa,
            "endurance_limit_Pa": self.endurance_limit_Pa, "stress_margin": self.stress_margin,
            "fatigue_margin": self.fatigue_margin, "mass_kg": self.mass_kg, "quantity": d.quantity,
            "realized_stiffness_Nm_per_rad": self.realized_stiffness_Nm_per_rad,
            "cubic_Nm_per_rad3": d.cubic_Nm_per_rad3, "cubic_share": d.cubic_share,
            "max_torque_Nm": d.max_torque_Nm, "min_torque_Nm": d.min_torque_Nm,
            "max_deflection_rad": d.max_deflection_rad, "stored_energy_J": d.stored_energy_J,
            "frequency_hz": d.frequency_hz,
            "hours_to_1e7_cycles": self.hours_to_1e7_cycles,
            "feasible": self.feasible, "message": self.message,
        }
        if self.kind == "torsion":
            out.update(wire_diameter_m=self.wire_diameter_m, mean_coil_diameter_m=self.mean_coil_diameter_m,
                       active_turns=self.active_turns, body_turns=self.body_turns, leg_length_m=self.leg_length_m,
                       loaded_coil_diameter_m=self.loaded_coil_diameter_m)
        elif self.kind == "flexure":
            out.update(length_m=self.length_m, width_m=self.width_m, thickness_m=self.thickness_m, leaves=self.leaves)
        return out


# ---- the search ---------------------------------------------------------------------------------------

def _stresses(duty: SpringDuty, stress_per_Nm: float):
    """(max |stress|, amplitude, mean) in Pa for a part whose stress is ``stress_per_Nm`` x torque."""
    hi, lo = duty.max_torque_Nm * stress_per_Nm, duty.min_torque_Nm * stress_per_Nm
    return max(abs(hi), abs(lo)), 0.5 * abs(hi - lo), 0.5 * abs(hi + lo)


def _strengths(mat: Material, size_m: float) -> tuple:
    """(allowable stress, endurance limit, S_ut) in Pa of ``mat`` at ``size_m``."""
    return mat.allowable_stress(size_m), mat.endurance_limit(size_m), mat.tensile_strength(size_m)


def _margins(duty, mat: Material, size_m: float, stress_per_Nm: float):
    return _margins_at(duty, _strengths(mat, size_m), stress_per_Nm)


def _margins_at(duty, strengths: tuple, stress_per_Nm: float):
    """(max |stress|, static margin, fatigue margin) of a part with ``strengths`` (:func:`_strengths`)."""
    allowable, endurance, s_ut = strengths
    s_max, s_a, s_m = _stresses(duty, stress_per_Nm)
    static = allowable / s_max if s_max > 0 else math.inf
    return s_max, static, goodman_margin(s_a, s_m, endurance, s_ut)


@lru_cache(maxsize=64)
def _torsion_grid(mat: Material, spring_index: tuple) -> tuple:
    """What every duty's torsion candidates of ``mat`` share, per wire size d (the catalogue's and
    the rules' numbers, computed once per process with the search's own expressions): d, its
    strengths, and over the 33 spring indices C the mean diameters D = C d, d^4 E, 10.8 D, 3 pi D,
    pi D, the stress per N m and rho pi d^2 / 4."""
    rows = []
    for d in mat.sizes_m:
        index = np.linspace(spring_index[0], spring_index[1], 33)
        D = np.array([C * d for C in index])
        rows.append((d, _strengths(mat, d), D, d ** 4 * mat.youngs_modulus_Pa,
                     np.array([_ARBOR_FACTOR * x for x in D]), np.array([3.0 * math.pi * x for x in D]),
                     np.array([math.pi * x for x in D]), np.array([float(torsion_stress(1.0, d, C)) for C in index]),
                     mat.density_kg_m3 * math.pi * d * d / 4.0))
    return tuple(rows)


def _torsion_candidates(duty: SpringDuty, rules: SpringRules, mat: Material):
    """The torsion springs of ``mat`` within the rules, each as (mass, worst margin, the part's
    fields on demand): the search weighs hundreds and keeps one.

    Elementwise over the spring indices, each number is the same IEEE operations in the same order
    as one part at a time: N_a = d^4 E / (10.8 D 2 pi k) (Eq. 10-51), N_b = N_a - 2 l / (3 pi D)
    (Eq. 10-47), the stresses of :func:`_stresses` and the margins of :func:`_margins_at`."""
    k_turn = 2.0 * math.pi * duty.stiffness_Nm_per_rad
    legs = 2.0 * rules.leg_length_m
    lo, hi = rules.body_turns
    for d, strengths, D, d4E, arbor_D, three_pi_D, pi_D, per_Nm, mass_per_length in _torsion_grid(
            mat, tuple(rules.spring_index)):
        n_a = d4E / (arbor_D * k_turn)
        n_b = n_a - legs / three_pi_D
        idx = np.flatnonzero((n_b >= lo) & (n_b <= hi))
        if idx.size == 0:
            continue
        allowable, endurance, s_ut = strengths
        t_hi, t_lo = duty.max_torque_Nm * per_Nm[idx], duty.min_torque_Nm * per_Nm[idx]
        s_max = np.maximum(np.abs(t_hi), np.abs(t_lo))
        s_a, s_m = 0.5 * np.abs(t_hi - t_lo), 0.5 * np.abs(t_hi + t_lo)
        with np.errstate(divide="ignore", invalid="ignore"):
            static = np.where(s_max > 0, allowable / s_max, math.inf)
            demand = s_a / endurance + np.maximum(s_m, 0.0) / s_ut
            fatigue = np.where(demand == 0.0, math.inf, 1.0 / demand)
        mass = mass_per_length * (pi_D[idx] * n_b[idx] + legs)
        for j, i in enumerate(idx):
            st, fa = float(static[j]), float(fatigue[j])
            yield mass[j], min(st, fa), partial(_torsion_part, duty, rules, mat, d, D[i], n_a[i], n_b[i],
                                                float(s_max[j]), st, fa, mass[j])


def _torsion_part(duty, rules, mat, d, D, n_a, n_b, s_max, static, fatigue, mass) -> dict:
    """The fields of one torsion spring of :func:`_torsion_candidates` (and its size, d)."""
    return dict(kind="torsion", material=mat, max_stress_Pa=s_max, stress_margin=static, fatigue_margin=fatigue,
                mass_kg=mass, wire_diameter_m=d, mean_coil_diameter_m=D, active_turns=n_a, body_turns=n_b,
                leg_length_m=rules.leg_length_m,
                loaded_coil_diameter_m=loaded_coil_diameter(D, n_b, duty.max_deflection_rad),
                realized_stiffness_Nm_per_rad=torsion_rate(d, D, n_a, mat.youngs_modulus_Pa), size=d)


def _flexure_candidates(duty: SpringDuty, rules: SpringRules, mat: Material):
    """For each thickness: the length that gives the safety factor (stress ~ 1/L at a fixed rate:
    n w = 12 k L / (E t^3) so sigma = 6 M / (n w t^2) = M E t / (2 k L)), then the width of each of
    the fewest leaves that fit the width range."""
    k, E = duty.stiffness_Nm_per_rad, mat.youngs_modulus_Pa
    L_lo, L_hi = rules.flexure_length_m
    for t in mat.sizes_m:
        per_Nm_at_1m = E * t / (2.0 * k)  # stress per N m at L = 1 m
        _, static1, fatigue1 = _margins(duty, mat, t, per_Nm_at_1m)
        L_need = rules.safety_factor / min(static1, fatigue1)  # margins grow like L
        for L in sorted({min(max(L_need, L_lo), L_hi), L_lo, L_hi}):
            total_w = 12.0 * k * L / (E * t ** 3)
            n = max(1, math.ceil(total_w / rules.flexure_width_m[1]))
            w = total_w / n
            if not (n <= rules.max_leaves and w >= rules.flexure_width_m[0] and w >= rules.min_flexure_aspect * t):
                continue
            per_Nm = per_Nm_at_1m / L
            s_max, static, fatigue = _margins(duty, mat, t, per_Nm)
            yield dict(kind="flexure", material=mat, max_stress_Pa=s_max, stress_margin=static,
                       fatigue_margin=fatigue, mass_kg=mat.density_kg_m3 * n * w * t * L, length_m=L, width_m=w,
                       thickness_m=t, leaves=n, realized_stiffness_Nm_per_rad=flexure_rate(E, w, t, L, n), size=t)


def design_spring(duty: SpringDuty, rules: SpringRules | None = None, materials=None) -> SpringDesign:
    """The lightest part from the catalogue that gives ``duty``'s rate with the safety factor.

    Parameters
    ----------
    duty : SpringDuty
        Rate, torque extremes, largest deflection, cycles per second.
    rules : SpringRules, optional
        Kinds, safety factor and geometric ranges.
    materials : iterable of Material, optional
        Default: every wire (torsion springs) and strip (flexures) of the catalogue except the
        structural plate and the pin steel.

    Returns
    -------
    SpringDesign
        The lightest part whose static and fatigue margins both reach the safety factor; else the
        lightest whose margins reach 1 (``message`` says it misses the safety factor); else, with
        ``feasible`` false, the part that comes closest (largest smaller margin) and what it would
        take. A cubic share above ``rules.cubic_tolerance`` makes any part infeasible.
    """
    rules = SpringRules() if rules is None else rules
    if not isinstance(duty, SpringDuty):
        raise InputError(f"must be a SpringDuty, got {type(duty).__name__}", key="duty")
    if not duty.stiffness_Nm_per_rad > 0:
        raise InputError(f"a part needs a positive rate, got {duty.stiffness_Nm_per_rad:g} N m/rad",
                         key=f"{duty.name}.stiffness_Nm_per_rad")
    if materials is None:
        materials = [m for k, m in catalogue().items() if k not in ("carbon_fibre_plate", "steel_pin")]
    cands = []  # (mass, worst margin, the part's fields), in the catalogue's order
    for mat in materials:
        if mat.form == "wire" and rules.kind in ("auto", "torsion"):
            cands += list(_torsion_candidates(duty, rules, mat))
        if mat.form == "strip" and rules.kind in ("auto", "flexure"):
            cands += [(c["mass_kg"], min(c["stress_margin"], c["fatigue_margin"]), (lambda c=c: c))
                      for c in _flexure_candidates(duty, rules, mat)]

    def worst(c):
        return min(c["stress_margin"], c["fatigue_margin"])

    # min / max keep the first of equal keys: the catalogue's order decides a tie
    good = [c for c in cands if c[1] >= rules.safety_factor]
    made = [c for c in cands if c[1] >= 1.0]
    if good:
        best, feasible = min(good, key=lambda c: c[0])[2](), True
        msg = (f"lightest of {len(good)} parts with both margins >= {rules.safety_factor:g}")
    elif made:
        best, feasible = min(made, key=lambda c: c[0])[2](), True
        msg = (f"no part reaches the safety factor {rules.safety_factor:g}; this one has margin "
               f"{worst(best):.2f}")
    elif cands:
        best, feasible = max(cands, key=lambda c: c[1])[2](), False
        msg = (f"cannot be made: the best of {len(cands)} catalogue parts ({_describe(best)}) reaches a margin "
               f"of only {worst(best):.2f}; it would take a material with {1 / worst(best):.2f} x the allowable "
               f"stress, or {worst(best):.2f} x the torque (it must store {1e3 * duty.stored_energy_J:.3g} mJ)")
    else:
        return SpringDesign(duty=duty, kind="none", material=None, max_stress_Pa=math.nan,
                            allowable_stress_Pa=math.nan, endurance_limit_Pa=math.nan,
                            tensile_strength_Pa=math.nan, stress_margin=math.nan, fatigue_margin=math.nan,
                            mass_kg=math.nan, realized_stiffness_Nm_per_rad=math.nan, feasible=False,
                            message=(f"cannot be made: no catalogue size gives {duty.stiffness_Nm_per_rad:.3g} "
                                     f"N m/rad within the geometric ranges (index {rules.spring_index}, body turns "
                                     f"{rules.body_turns}, flexure length/width ranges)"))
    if duty.cubic_share > rules.cubic_tolerance:
        feasible = False
        msg = (f"no standard part gives the cubic term {duty.cubic_Nm_per_rad3:.3g} N m/rad^3 "
               f"({100 * duty.cubic_share:.1f} % of the torque at {math.degrees(duty.max_deflection_rad):.1f} deg); "
               f"it would take a shaped (cam-profile or "
               f"variable-width) flexure made and measured to order, or a design whose "
               f"springs.{'K_f2_Nm_per_rad3' if duty.name == 'flapping' else 'K_r2_Nm_per_rad3'} is 0. "
               f"Linear part shown: " + msg)
    size = best.pop("size")
    mat = best["material"]
    return SpringDesign(duty=duty, allowable_stress_Pa=mat.allowable_stress(size),
                        endurance_limit_Pa=mat.endurance_limit(size), tensile_strength_Pa=mat.tensile_strength(size),
                        feasible=feasible, message=msg, candidates=len(cands), **best)


def _describe(c) -> str:
    if c["kind"] == "torsion":
        return (f"{c['material'].key} d = {1e3 * c['wire_diameter_m']:.2f} mm, "
                f"D = {1e3 * c['mean_coil_diameter_m']:.2f} mm, "
                f"{c['body_turns']:.1f} turns")
    return (f"{c['material'].key} {c['leaves']} x {1e3 * c['thickness_m']:.3g} x {1e3 * c['width_m']:.3g} x "
            f"{1e3 * c['length_m']:.3g} mm")

