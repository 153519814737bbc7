"""Tolerances of the built vehicle as data, and the interval of every built quantity the model sees.

The tolerances (``data/tolerances.toml``, or a file that overrides some of its keys): each stock
material's thickness or wire diameter, Young's modulus and density spread; each cutting process's
position tolerance and kerf residual; the pin fit's clearance; the motor constants' spread; the
wing holder's inertia and mass spread. All are half-widths: a fraction of the nominal value, or a
length in metres that :func:`built_variables` turns into a fraction of the part it applies to.

A built quantity q the model takes (a spring rate, J_h, a link length, a motor constant, the
built mass) goes as a product of powers of the made dimensions, q = q0 prod_i (1 + e_i u_i)^p_i,
with u_i in [-1, 1] the place of dimension i within its tolerance band: a flexure's rate
n E w t^3 / (12 L) has p = 3 for the thickness t, 1 for the width w and the modulus E, -1 for the
length L; a torsion spring's d^4 E / (10.8 D N_a) has p = 4 for the wire diameter, -1 for the coil
diameter. :func:`built_variables` lists the u_i of one build package (:class:`Variable`),
:func:`quantity_intervals` gives each quantity's interval, the product of the extremes of its
factors (each factor is monotone in its own u_i): a +-5 % thickness gives exactly
[(1 - 0.05)^3, (1 + 0.05)^3] K = [0.857, 1.158] K.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from flapmech.errors import InputError

__all__ = ["DISTRIBUTIONS", "Fit", "MaterialTolerance", "ProcessTolerance", "Tolerances", "Variable",
           "built_variables", "default_tolerances", "load_tolerances", "nominal_quantities", "perturbed_motor",
           "perturbed_vehicle", "quantity_factors", "quantity_intervals", "tolerances_from_dict"]

#: How a sample is drawn within a tolerance band (see data/tolerances.toml).
DISTRIBUTIONS = ("uniform", "normal")
_MAX_FRACTION = 0.5  # a tolerance of more than half the nominal value is not a tolerance
_MAX_LENGTH_M = 1e-3

#: The model quantity each built spring sets (build/package.py's spring names).
SPRING_QUANTITY = MappingProxyType({"flapping": "springs.K_f1_Nm_per_rad", "rotation": "springs.K_r1_Nm_per_rad",
                                    "lock": "springs.K_r3_Nm_per_rad"})
_LINKS = ("crank", "coupler", "rocker")
_SIDES = ("right", "left")


@dataclass(frozen=True)
class MaterialTolerance:
    """One stock material's tolerances (fractions; lengths in m). The stock's size tolerance is the
    larger of the fraction and the absolute half-width (:meth:`size_fraction`)."""

    thickness_fraction: float = 0.0
    thickness_min_m: float = 0.0
    diameter_fraction: float = 0.0
    diameter_min_m: float = 0.0
    youngs_modulus_fraction: float = 0.0
    density_fraction: float = 0.0
    source: str = ""

    def size_fraction(self, form: str, size_m: float) -> float:
        """Half-width of a strip's thickness (``form`` "strip") or a wire's diameter, a fraction of ``size_m``."""
        frac, least = ((self.thickness_fraction, self.thickness_min_m) if form == "strip"
                       else (self.diameter_fraction, self.diameter_min_m))
        return max(frac, least / size_m)


@dataclass(frozen=True)
class ProcessTolerance:
    """A cutting process: the position of a cut (hole or contour, m) and the kerf left after
    compensation on each cut edge (m)."""

    position_m: float = 0.0
    kerf_residual_m: float = 0.0
    source: str = ""


@dataclass(frozen=True)
class Fit:
    """A pin fit: the diametral clearance between pin and hole (m)."""

    min_clearance_m: float = 0.0
    max_clearance_m: float = 0.0
    source: str = ""


@dataclass(frozen=True)
class Tolerances:
    """Every tolerance of the build (``data/tolerances.toml`` is the default; see its comments).

    Fractions are half-widths relative to the nominal value; ``*_m`` half-widths in m.
    """

    distribution: str
    materials: Mapping[str, MaterialTolerance]
    processes: Mapping[str, ProcessTolerance]
    fits: Mapping[str, Fit]
    flexure_process: str
    link_process: str
    pin_fit: str
    coil_diameter_fraction: float
    resistance_fraction: float
    torque_constant_fraction: float
    friction_fraction: float
    holder_inertia_fraction: float
    holder_mass_fraction: float
    source: str = field(default="<default tolerances>", compare=False)

    def material(self, key: str) -> MaterialTolerance:
        """The tolerances of catalogue material ``key`` (none: every spread zero)."""
        return self.materials.get(key, MaterialTolerance())

    def scaled(self, factor: float) -> Tolerances:
        """Every half-width times ``factor`` (0: a vehicle built exactly to its drawing); fits' clearances too."""
        def scale(obj):
            return replace(obj, **{f.name: factor * getattr(obj, f.name) for f in fields(obj)
                                   if isinstance(getattr(obj, f.name), float)})

        return replace(scale(self), materials=MappingProxyType({k: scale(m) for k, m in self.materials.items()}),
                       processes=MappingProxyType({k: scale(p) for k, p in self.processes.items()}),
                       fits=MappingProxyType({k: scale(f) for k, f in self.fits.items()}))

    def to_dict(self) -> dict[str, Any]:
        """The tolerances as the TOML file's tables (SI)."""
        def plain(obj):
            return {f.name: getattr(obj, f.name) for f in fields(obj)}

        return {"distribution": self.distribution,
                "materials": {k: plain(m) for k, m in self.materials.items()},
                "processes": {k: plain(p) for k, p in self.processes.items()},
                "fits": {k: plain(f) for k, f in self.fits.items()},
                "parts": {"flexure_process": self.flexure_process, "link_process": self.link_process,
                          "pin_fit": self.pin_fit, "coil_diameter_fraction": self.coil_diameter_fraction},
                "motor": {"resistance_fraction": self.resistance_fraction,
                          "torque_constant_fraction": self.torque_constant_fraction,
                          "friction_fraction": self.friction_fraction},
                "holder": {"inertia_fraction": self.holder_inertia_fraction,
                           "mass_fraction": self.holder_mass_fraction}}


# ------------------------------------------------------------------------------------ reading

def _number(value, where: str, source: str, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"must be a number in [0, {hi:g}], got {value!r}", source=source, key=where)
    if not 0.0 <= value <= hi:
        raise InputError(f"{value!r} is out of range; allowed [0, {hi:g}]", source=source, key=where)
    return float(value)


def _text(value, where: str, source: str) -> str:
    if not isinstance(value, str):
        raise InputError(f"must be a string, got {value!r}", source=source, key=where)
    return value


def _record(cls, raw, where: str, source: str, base=None):
    """A ``cls`` (MaterialTolerance, ProcessTolerance, Fit) from a table over ``base``."""
    if not isinstance(raw, dict):
        raise InputError("must be a table", source=source, key=where)
    names = [f.name for f in fields(cls)]
    out = {} if base is None else {n: getattr(base, n) for n in names}
    for k, v in raw.items():
        if k not in names:
            raise InputError(f"unknown key; allowed: {', '.join(names)}", source=source, key=f"{where}.{k}")
        if k == "source":
            out[k] = _text(v, f"{where}.{k}", source)
        else:
            out[k] = _number(v, f"{where}.{k}", source, _MAX_LENGTH_M if k.endswith("_m") else _MAX_FRACTION)
    return cls(**out)


_SECTIONS = {"parts": ("flexure_process", "link_process", "pin_fit", "coil_diameter_fraction"),
             "motor": ("resistance_fraction", "torque_constant_fraction", "friction_fraction", "source"),
             "holder": ("inertia_fraction", "mass_fraction", "source")}
_TABLES = {"materials": MaterialTolerance, "processes": ProcessTolerance, "fits": Fit}
#: (section, key) -> Tolerances field
_FIELD = {("motor", "resistance_fraction"): "resistance_fraction",
          ("motor", "torque_constant_fraction"): "torque_constant_fraction",
          ("motor", "friction_fraction"): "friction_fraction",
          ("holder", "inertia_fraction"): "holder_inertia_fraction",
          ("holder", "mass_fraction"): "holder_mass_fraction",
          ("parts", "coil_diameter_fraction"): "coil_diameter_fraction",
          ("parts", "flexure_process"): "flexure_process", ("parts", "link_process"): "link_process",
          ("parts", "pin_fit"): "pin_fit"}


def tolerances_from_dict(data: Mapping, *, source: str = "<tolerances>", base: Tolerances | None = None) -> Tolerances:
    """Tolerances from a parsed TOML table: ``data``'s keys over ``base`` (default: the embedded
    defaults; a material, process or fit table given whole or in part). One-line InputError naming
    ``source`` and the key for an unknown key, a value out of range or a process or fit not defined."""
    if not isinstance(data, Mapping):
        raise InputError("must be a table", source=source)
    if base is None and source != _DEFAULT_SOURCE:
        base = default_tolerances()
    allowed = ("distribution", *_TABLES, *_SECTIONS)
    for k in data:
        if k not in allowed:
            raise InputError(f"unknown section; allowed: {', '.join(allowed)}", source=source, key=k)
    kw: dict[str, Any] = {} if base is None else {f.name: getattr(base, f.name) for f in fields(Tolerances)}
    kw["source"] = source
    if "distribution" in data or base is None:
        dist = data.get("distribution")
        if dist not in DISTRIBUTIONS:
            raise InputError(f"must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}", source=source,
                             key="distribution")
        kw["distribution"] = dist
    for name, cls in _TABLES.items():
        raw = data.get(name, {})
        if not isinstance(raw, dict):
            raise InputError("must be a table of tables", source=source, key=name)
        have = dict(kw.get(name, {}))
        for k, v in raw.items():
            have[k] = _record(cls, v, f"{name}.{k}", source, have.get(k))
        kw[name] = MappingProxyType(have)
    for sec, keys in _SECTIONS.items():
        raw = data.get(sec, {} if base is not None else None)
        if not isinstance(raw, dict):
            raise InputError("must be a table", source=source, key=sec)
        for k, v in raw.items():
            if k not in keys:
                raise InputError(f"unknown key; allowed: {', '.join(keys)}", source=source, key=f"{sec}.{k}")
            if k == "source":
                _text(v, f"{sec}.{k}", source)
            elif k.endswith("_fraction"):
                kw[_FIELD[sec, k]] = _number(v, f"{sec}.{k}", source, _MAX_FRACTION)
            else:
                kw[_FIELD[sec, k]] = _text(v, f"{sec}.{k}", source)
        for k in keys:
            if k != "source" and _FIELD[sec, k] not in kw:
                raise InputError("missing", source=source, key=f"{sec}.{k}")
    for key, table in (("flexure_process", "processes"), ("link_process", "processes"), ("pin_fit", "fits")):
        if kw[key] not in kw[table]:
            raise InputError(f"{kw[key]!r} is not among [{table}]: {', '.join(kw[table])}", source=source,
                             key=f"parts.{key}")
    return Tolerances(**kw)


_DEFAULT_SOURCE = "tolerances.toml"


@lru_cache(maxsize=1)
def default_tolerances() -> Tolerances:
    """The embedded tolerances (``build/data/tolerances.toml``): typical supplier values."""
    text = resources.files("flapmech.build").joinpath("data/tolerances.toml").read_text()
    return tolerances_from_dict(tomllib.loads(text), source=_DEFAULT_SOURCE)


def load_tolerances(path) -> Tolerances:
    """A tolerance file's keys over the embedded defaults (one-line InputError naming the file and key)."""
    from flapmech.files import read_toml

    data, _ = read_toml(Path(path), "a tolerance TOML file")
    return tolerances_from_dict(data, source=str(path))


# ----------------------------------------------------------------------------- the built quantities

@dataclass(frozen=True)
class Variable:
    """One made dimension within its tolerance band: ``quantity`` = nominal x (1 + half_width u)^exponent
    for u in [-1, 1] (times the factors of the other variables of the same quantity).

    ``key`` names the dimension (``flapping_spring.thickness``); ``quantity`` the model quantity it
    sets (``springs.K_f1_Nm_per_rad``, ``linkage.right_crank_m``, ``motor.resistance_ohm``, ...);
    ``half_width`` is a fraction of the dimension; ``note`` says where it comes from.
    """

    key: str
    quantity: str
    half_width: float
    exponent: float
    note: str = ""

    def factor(self, u: float) -> float:
        """The factor on the quantity at ``u`` in [-1, 1] of the band."""
        return (1.0 + self.half_width * u) ** self.exponent

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "quantity": self.quantity, "half_width": self.half_width,
                "exponent": self.exponent, "note": self.note}


def _material_keys() -> dict:
    from flapmech.build.materials import catalogue

    return {m.name: m.key for m in catalogue().values()}


def _spring_variables(spring, tol: Tolerances) -> list[Variable]:
    q = SPRING_QUANTITY[spring.name]
    name = f"{spring.name}_spring"
    mat = spring.material
    mt = tol.material(mat.key)
    e_mod = Variable(f"{name}.youngs_modulus", q, mt.youngs_modulus_fraction, 1.0, f"{mat.key} modulus spread")
    if spring.kind == "flexure":
        proc = tol.processes[tol.flexure_process]
        t, w, L = spring.thickness_m, spring.width_m, spring.length_m
        e_t = mt.size_fraction("strip", t)
        return [Variable(f"{name}.thickness", q, e_t, 3.0, f"{1e3 * t:.4g} mm {mat.key} stock, +-{100 * e_t:.3g} %"),
                Variable(f"{name}.width", q, 2.0 * proc.kerf_residual_m / w, 1.0,
                         f"{1e3 * w:.4g} mm wide, +-{1e3 * proc.kerf_residual_m:.3g} mm kerf residual on each edge "
                         f"({tol.flexure_process})"),
                Variable(f"{name}.length", q, proc.position_m / L, -1.0,
                         f"{1e3 * L:.4g} mm free length, +-{1e3 * proc.position_m:.3g} mm ({tol.flexure_process})"),
                e_mod]
    d = spring.wire_diameter_m
    e_d = mt.size_fraction("wire", d)
    return [Variable(f"{name}.wire_diameter", q, e_d, 4.0, f"{1e3 * d:.4g} mm {mat.key} wire, +-{100 * e_d:.3g} %"),
            Variable(f"{name}.coil_diameter", q, tol.coil_diameter_fraction, -1.0,
                     f"{1e3 * spring.mean_coil_diameter_m:.4g} mm mean coil diameter"),
            e_mod]


def built_variables(vehicle, package, tolerances: Tolerances | None = None) -> tuple[Variable, ...]:
    """The made dimensions of ``vehicle`` built as ``package`` (a :class:`~flapmech.build.package.BuildPackage`
    of it), each with its tolerance as a fraction (:class:`Variable`).

    Springs (the package's, each flexure: thickness, width, free length, modulus; each torsion
    spring: wire diameter, coil diameter, modulus), the holder's inertia J_h, the six link lengths
    (the pin-centre distance: the link process's position tolerance plus the fit's largest
    clearance, half of it at each pin), the motor's resistance, torque constant and friction, and
    the masses: the built parts' (one lot: their density spreads, weighted by mass) and a holder's.
    A spring that could not be made is left out (nothing to cut).
    """
    tol = default_tolerances() if tolerances is None else tolerances
    out: list[Variable] = []
    for s in package.springs:
        if s.kind in ("flexure", "torsion") and s.material is not None:
            out += _spring_variables(s, tol)
    out.append(Variable("holder.inertia", "wing.holder_inertia_kg_m2", tol.holder_inertia_fraction, 1.0,
                        "the wing holder about the flap axis"))
    proc, fit = tol.processes[tol.link_process], tol.fits[tol.pin_fit]
    for side in _SIDES:
        for link in _LINKS:
            L = getattr(vehicle.linkage, f"{side}_{link}_m")
            dev = proc.position_m + fit.max_clearance_m
            out.append(Variable(f"linkage.{side}_{link}", f"linkage.{side}_{link}_m", dev / L, 1.0,
                                f"{1e3 * L:.4g} mm between pin centres, +-{1e3 * proc.position_m:.3g} mm "
                                f"({tol.link_process}) + {1e3 * fit.max_clearance_m:.3g} mm clearance ({tol.pin_fit})"))
    out += [Variable("motor.resistance", "motor.resistance_ohm", tol.resistance_fraction, 1.0, "terminal resistance"),
            Variable("motor.torque_constant", "motor.torque_constant_Nm_per_A", tol.torque_constant_fraction, 1.0,
                     "torque constant, and the back-EMF constant with it"),
            Variable("motor.friction", "motor.motor_friction_Nms_per_rad", tol.friction_fraction, 1.0,
                     "the motor's viscous friction")]
    built, holder = _built_masses(package)
    keys = _material_keys()
    if built > 0:
        spread = math.fsum(i.mass_kg * tol.material(keys.get(i.material, "")).density_fraction
                           for i in package.budget.items if i.source == "build" and "holder" not in i.part) / built
        out.append(Variable("mass.built_parts", "built_parts_mass_kg", spread, 1.0,
                            f"{1e3 * built:.4g} g of built parts, their materials' density spreads"))
    if holder > 0:
        out.append(Variable("holder.mass", "holder_mass_kg", tol.holder_mass_fraction, 1.0,
                            f"{1e3 * holder:.4g} g of wing holders"))
    return tuple(out)


def _built_masses(package) -> tuple[float, float]:
    """(built parts without holders, holders) in kg, of the package's budget."""
    items = [i for i in package.budget.items if i.source == "build"]
    holder = math.fsum(i.mass_kg for i in items if "holder" in i.part)
    return math.fsum(i.mass_kg for i in items if "holder" not in i.part), holder


def nominal_quantities(vehicle, package) -> dict[str, float]:
    """The nominal value (SI) of each quantity :func:`built_variables` may set."""
    s, m = vehicle.springs, vehicle.motor_gearbox()
    built, holder = _built_masses(package)
    out = {q: getattr(s, q.split(".")[1]) for q in SPRING_QUANTITY.values()}
    out["wing.holder_inertia_kg_m2"] = vehicle.wing.holder_inertia_kg_m2
    for side in _SIDES:
        for link in _LINKS:
            out[f"linkage.{side}_{link}_m"] = getattr(vehicle.linkage, f"{side}_{link}_m")
    out.update({"motor.resistance_ohm": m.resistance_ohm, "motor.torque_constant_Nm_per_A": m.torque_constant_Nm_per_A,
                "motor.motor_friction_Nms_per_rad": m.motor_friction_Nms_per_rad, "built_parts_mass_kg": built,
                "holder_mass_kg": holder})
    return out


def quantity_intervals(variables, nominal: Mapping[str, float]) -> dict[str, tuple[float, float, float]]:
    """Each quantity the variables set: (nominal, low, high), the product of its factors' extremes
    at u = -1 and +1 (each factor is monotone in its own variable, so these are the interval's ends)."""
    lo: dict[str, float] = {}
    hi: dict[str, float] = {}
    for v in variables:
        a, b = v.factor(-1.0), v.factor(1.0)
        lo[v.quantity] = lo.get(v.quantity, 1.0) * min(a, b)
        hi[v.quantity] = hi.get(v.quantity, 1.0) * max(a, b)
    return {q: (nominal[q], nominal[q] * lo[q], nominal[q] * hi[q]) for q in lo}


def quantity_factors(variables, u) -> dict[str, float]:
    """Each quantity's factor at the sample ``u`` (one value in [-1, 1] per variable, in order)."""
    out: dict[str, float] = {}
    for v, x in zip(variables, u):
        out[v.quantity] = out.get(v.quantity, 1.0) * v.factor(float(x))
    return out


def perturbed_vehicle(vehicle, factors: Mapping[str, float]):
    """``vehicle`` with its springs, holder inertia and link lengths scaled by ``factors``
    (:func:`quantity_factors`); an InputError where a link length makes a four-bar that cannot
    be assembled or whose crank does not turn."""
    changes: dict[str, dict] = {}
    for q, f in factors.items():
        sec, _, key = q.partition(".")
        if sec in ("springs", "wing", "linkage"):
            changes.setdefault(sec, {})[key] = getattr(getattr(vehicle, sec), key) * f
    return vehicle.replace(**changes) if changes else vehicle


def perturbed_motor(motor, factors: Mapping[str, float]):
    """The :class:`~flapmech.actuator.motor.MotorGearbox` ``motor`` with its resistance, torque and
    back-EMF constants (one physical constant in SI: scaled together) and friction scaled."""
    kt = factors.get("motor.torque_constant_Nm_per_A", 1.0)
    return replace(motor, resistance_ohm=motor.resistance_ohm * factors.get("motor.resistance_ohm", 1.0),
                   torque_constant_Nm_per_A=motor.torque_constant_Nm_per_A * kt,
                   back_emf_constant_V_s_per_rad=motor.back_emf_constant_V_s_per_rad * kt,
                   motor_friction_Nms_per_rad=motor.motor_friction_Nms_per_rad
                   * factors.get("motor.motor_friction_Nms_per_rad", 1.0))
