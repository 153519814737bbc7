"""The mission: what the optimized wing must do, on which vehicle, with which actuator.

A :class:`Mission` is frozen and validated on construction, and reads from and writes to TOML
exactly like a design (:mod:`flapmech.design`): numbers are SI, strings with units (``"5 g"``,
``"90 deg"``, ``"50 mA*h"``) are converted at load by :func:`flapmech.units.to_si`, and every
field declares its unit, range and meaning once, in its metadata (``design._spec``), which both
the validation and the TOML writer read. A bad file gets one line naming the file and the key.

Sections: ``[vehicle]`` (mass budget, Sec. IV-A), ``[actuator]`` (motor preset, voltage, the
operating point of Fig. 9), ``[battery]`` (the cell, :class:`MissionBattery`), ``[requirements]`` (Sec. IV-A: the peak at the crank
speed, P = P_o, L >= m g, the lock reached), ``[search]`` (optimizer settings) and ``[bounds]``
(the range of every design variable, or its fixed value).

How the wing mass is counted: the paper's 5.0 g "wings + frame + four-bar" already holds two
wings. ``wing_mass_allowance_kg`` is the mass per wing that the 5.0 g allows for (by default the
0.22 g hand-estimated wing, 130 mm x 45 mm, 1 g/m spar, 15 g/m^2 membrane;
docs/default-design.md). A design's vehicle mass is the sum of the components plus
``n_wings x (M_w - allowance)``, with M_w the design's wing mass (``wing.geometry.mass_properties``):
a heavier wing adds its excess, a lighter one saves the difference. A wing of exactly the
allowance gives the paper's 22.1 g; the embedded default's 0.31 g wings give 22.29 g.

The battery's mass is the cell's (``[battery]``: a preset of ``actuator/data/batteries.toml``,
default the 3.6 g one-cell LiPo ``lipo-1s-50mah``, with any of its keys replaced), counted once:
``vehicle.battery_mass_kg`` mirrors it. A file may give ``vehicle.battery_mass_kg`` instead of
``battery.mass_kg`` (it then replaces the preset's mass), not both.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

from flapmech.actuator.battery import battery_toml
from flapmech.design import Drive, Springs, Wing
from flapmech.document import Document
from flapmech.optimize.mission_cell import (NOMINAL_VOLTAGE, MissionBattery, battery_field_table,
                                            mission_battery_from_table, replace_mission_battery)
from flapmech.errors import InputError
from flapmech.spec import (TEXT, Section, check_value, error_message,
                           spec, toml_value)
from flapmech.spec import field_table as _field_table
from flapmech.units import to_si
from flapmech.vehicle import FLYWHEEL_MATERIALS

OPERATING_POINTS = ("peak-power", "peak-efficiency")
POWER_MATCHES = ("equal", "at-most")
OBJECTIVES = ("max-lift-margin", "min-power", "max-flight-time")
METHODS = ("simultaneous", "iterative")
DRIVES = ("ideal", "coupled")
CODESIGN_STARTUPS = ("rest", "ramp")
POWER_SOURCES = ("battery", "supply")

@dataclass(frozen=True)
class VehicleMasses(Section):
    """Mass budget of the vehicle (Sec. IV-A) and its number of wings."""

    n_wings: int = spec("1", 1, 16, default=2, integer=True, doc="wings driven by the one actuator")
    motor_mass_kg: float = spec("kg", 0, 10, default=0.005, toml_unit="g",
                                doc="the motor (KP-00, Sec. IV-A); a file that names actuator.motor but not this "
                                    "takes the motor file's motor_mass_kg; given, it overrides the motor file's")
    gearbox_mass_kg: float = spec("kg", 0, 10, default=0.003, toml_unit="g",
                                  doc="the two-stage gearbox (Sec. IV-A); from the motor file like motor_mass_kg")
    battery_mass_kg: float | None = spec("kg", 0, 10, default=None, toml_unit="g",
                                         doc="the cell's mass: [battery] mass_kg (its preset's, 3.6 g: Sec. IV-A); "
                                             "given here it replaces that, and [battery] may then give neither "
                                             "mass_kg nor preset")
    control_mass_kg: float = spec("kg", 0, 10, default=0.0055, doc="control system (Sec. IV-A)", toml_unit="g")
    wings_frame_linkage_mass_kg: float = spec("kg", 0, 10, default=0.005,
                                               doc="wings + frame + four-bar (Sec. IV-A)", toml_unit="g")
    wing_mass_allowance_kg: float = spec("kg", 0, 1, default=2.1775e-4,
                                          doc="mass of each wing already inside wings_frame_linkage_mass_kg",
                                          toml_unit="g")
    payload_mass_kg: float = spec("kg", 0, 10, default=0.0, doc="extra mass to carry", toml_unit="g")

    def __post_init__(self):
        super().__post_init__()
        # the allowance is part of wings_frame_linkage_mass_kg: more than all of it leaves the frame and
        # four-bar a negative mass (and the vehicle, with light wings, a negative weight)
        wings = self.n_wings * self.wing_mass_allowance_kg
        if wings > self.wings_frame_linkage_mass_kg * (1 + 1e-12):
            raise InputError(f"n_wings x wing_mass_allowance_kg = {self.n_wings} x {1e3 * self.wing_mass_allowance_kg:g} g "
                             f"= {1e3 * wings:g} g is more than wings_frame_linkage_mass_kg "
                             f"{1e3 * self.wings_frame_linkage_mass_kg:g} g, which holds the wings: the frame and "
                             f"four-bar would weigh {1e3 * (self.wings_frame_linkage_mass_kg - wings):g} g",
                             key="wing_mass_allowance_kg")

    @property
    def fixed_mass_kg(self) -> float:
        """The components' sum (kg): the vehicle mass with wings of exactly the allowance (the
        battery's is the mission's cell, :class:`Mission` sets it)."""
        return (self.motor_mass_kg + self.gearbox_mass_kg + (self.battery_mass_kg or 0.0) + self.control_mass_kg
                + self.wings_frame_linkage_mass_kg + self.payload_mass_kg)

    def mass_kg(self, wing_mass_kg: float) -> float:
        """Vehicle mass (kg) with wings of ``wing_mass_kg`` each (see the module docstring)."""
        return self.fixed_mass_kg + self.n_wings * (wing_mass_kg - self.wing_mass_allowance_kg)


@dataclass(frozen=True)
class Actuator(Section):
    """The motor and gearbox (Sec. IV, Fig. 9) and where on its curves the wings run it."""

    motor: str = spec(TEXT, default="kp00", doc="motor preset name (flapmech motor) or motor TOML file")
    voltage_V: float = spec("V", 0, 100, lo_open=True, default=3.3, doc="supply voltage (Fig. 9)")
    operating_point: str = spec("", choices=OPERATING_POINTS, default="peak-power",
                                 doc="crank speed and output power of Fig. 9 to design for")
    power_match: str = spec("", choices=POWER_MATCHES, default="equal",
                             doc="the wings absorb exactly the actuator power (the paper's P = P_o) or at most it")
    drive: str = spec("", choices=DRIVES, default="ideal",
                      doc="ideal: the paper's constant-speed sinusoid (design the wing); coupled: the motor, gearbox, "
                          "flywheel and double four-bar as they run (design the vehicle, [codesign])")


@dataclass(frozen=True)
class Requirements(Section):
    """Sec. IV-A's requirements on the optimized design, and the objective."""

    objective: str = spec("", choices=OBJECTIVES, default="max-lift-margin",
                           doc="maximise total lift / (margin m g), or minimise power at L = margin m g (ideal drive), "
                               "or the longest flight at L = margin m g on a throttled voltage (coupled drive)")
    lift_margin: float = spec("1", 0, 100, default=1.0, doc="required total lift / weight (1: L >= m g)")
    peak_tolerance: float = spec("1", 0, 0.5, lo_open=True, default=0.005,
                                  doc="allowed |f_peak / f_crank - 1| of the amplitude peak")
    power_tolerance: float = spec("1", 0, 0.5, lo_open=True, default=0.005,
                                   doc="allowed |P_wing / P_share - 1| when power_match is 'equal'")
    rotation_tolerance_rad: float = spec("rad", 0, 0.5, default=math.radians(1.0),
                                          doc="the wing must rotate to within this of the lock angle",
                                          toml_unit="deg")
    min_lock_fraction: float = spec("1", 0, 0.9, default=0.1,
                                     doc="least fraction of each period the wing rests on the lock (2 deg soft edge)")
    max_flap_amplitude_rad: float = spec("rad", 0, math.pi, lo_open=True, default=math.radians(90.0),
                                          doc="largest flap amplitude (the two wings meet beyond 90 deg)",
                                          toml_unit="deg")
    min_yield: float = spec("1", 0, 1, default=0.0,
                            doc="coupled drive: the fraction of vehicles built within the build's tolerances that "
                                "must still lift margin x weight (0: off; 1: at the worst tolerance corner; between: "
                                "at the first-order reliability point of that yield)")
    verify_cycles: int = spec("1", 10, 10000, default=60, integer=True,
                               doc="drive periods of the transient that re-checks each optimum")
    verify_tolerance: float = spec("1", 0, 1, lo_open=True, default=1e-3,
                                    doc="allowed relative difference of transient and steady lift and power")


@dataclass(frozen=True)
class Search(Section):
    """Optimizer settings."""

    method: str = spec("", choices=METHODS, default="simultaneous",
                        doc="SLSQP on all free variables (J_h, K_f1 kept on the equalities), or the Fig. 3 loop")
    n_strips: int = spec("1", 2, 2000, default=10, integer=True,
                          doc="blade elements during the ideal drive's search (the result is re-solved at the "
                              "design's; the coupled co-design searches at the design's own: the stability of an "
                              "operating point on the lock can change with the strips)")
    starts: int = spec("1", 1, 100, default=4, integer=True, doc="multi-start: number of starting points")
    seed: int = spec("1", 0, 2**31 - 1, default=0, integer=True, doc="random seed of the starting points")
    max_iter: int = spec("1", 1, 1000, default=40, integer=True, doc="SLSQP iterations per start")
    frequency_step: float = spec("1", 1e-4, 0.2, default=0.02,
                                  doc="relative frequency step of the amplitude-slope estimate")
    workers: int = spec("1", 1, 64, default=2, integer=True,
                         doc="processes running a batch of two starts at once (the result does not depend on it)")


@dataclass(frozen=True)
class Codesign(Section):
    """What a co-designed vehicle (``actuator.drive = "coupled"``) must also do, and how it is built.

    The gear ratio and the flywheel's radius are design variables ([bounds] ``gear_ratio``,
    ``flywheel_radius_m``); the flywheel is a solid disc of ``flywheel_material`` and
    ``flywheel_thickness_m`` on the motor shaft. The double four-bar is synthesized for the drive
    amplitude (``bounds.amplitude_rad``) with no link shorter than ``min_link_m``, and its pins must
    carry the peak coupler force of the coupled operating point within ``bearing_stress_limit_Pa``
    on plates of ``link_thickness_m`` (the build's pins and plates, ``flapmech.build``).
    """

    startup: str = spec("", choices=CODESIGN_STARTUPS, default="rest",
                        doc="the operating point must be the one a start from rest at full voltage (or a slow "
                            "voltage ramp) reaches")
    ramp_s: float = spec("s", 0, 600, lo_open=True, default=2.0,
                         doc="duration of the soft start's linear throttle ramp from 0 to full (ramp)")
    max_speed_ripple: float = spec("1", 0, 10, lo_open=True, default=0.10,
                                   doc="largest crank-speed ripple (max - min) / mean over a revolution")
    min_link_m: float = spec("m", 0, 0.05, lo_open=True, default=3e-3, toml_unit="mm",
                             doc="no link of the double four-bar shorter than this (crank, coupler, rocker, ground)")
    pin_diameter_m: float = spec("m", 0, 0.01, lo_open=True, default=0.5e-3, toml_unit="mm",
                                 doc="link pins (crank pin, rocker pin, rocker pivot)")
    shaft_diameter_m: float = spec("m", 0, 0.01, lo_open=True, default=0.8e-3, toml_unit="mm", doc="crank shaft")
    link_thickness_m: float = spec("m", 0, 0.01, lo_open=True, default=1e-3, toml_unit="mm",
                                   doc="thickness of the link plates")
    bearing_stress_limit_Pa: float = spec("Pa", 0, 1e10, lo_open=True, default=198e6, toml_unit="MPa",
                                          doc="allowable bearing stress of a pin on a link plate (the build's "
                                              "carbon-fibre plate: a third of its ASTM D5961 bearing strength)")
    flywheel_material: str = spec("", choices=tuple(FLYWHEEL_MATERIALS), default="steel",
                                  doc="the flywheel disc's material")
    flywheel_thickness_m: float = spec("m", 0, 0.05, lo_open=True, default=0.3e-3, toml_unit="mm",
                                       doc="the flywheel disc's thickness")
    transmission_angle_min_rad: float = spec("rad", 0, math.pi / 2, lo_open=True, default=math.radians(40.0),
                                             toml_unit="deg", doc="the four-bars' transmission angle stays within "
                                                                  "[this, 180 deg - this] over a turn")
    power_source: str = spec("", choices=POWER_SOURCES, default="battery",
                             doc="battery: the mission's [battery] cell behind the motor driver, checked from full "
                                 "charge to cutoff; supply: the fixed actuator.voltage_V")
    climb_margin: float | None = spec("1", 0, 100, default=None,
                                      doc="battery: least full-throttle lift / weight at every state of charge "
                                          "checked, on the branch the vehicle flies on and from a start-up at cutoff "
                                          "(default: requirements.lift_margin)")
    starts: int | None = spec("1", 1, 100, integer=True, default=2,
                              doc="starts of the co-design's search (2: about 2 min on the battery; unset: "
                                  "search.starts)")
    max_evaluations: int = spec("1", 16, 100000, integer=True, default=60,
                                doc="coupled operating points per start of the derivative-free search (at least "
                                    "the free variables + 2)")


# --------------------------------------------------------------------------------------------
# Bounds on the design variables
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class VariableSpec:
    """One design variable: where it lives in a Design, and its field metadata (unit, absolute
    allowed range, meaning; see :func:`flapmech.spec.spec`)."""

    name: str
    section: str  # "wing", "springs", "drive" or "derived"
    meta: dict

    @property
    def unit(self) -> str:
        return self.meta["unit"]

    @property
    def doc(self) -> str:
        return self.meta["doc"]


def _from_design_field(cls, name: str, doc: str | None = None) -> VariableSpec:
    meta = dict({x.name: x for x in fields(cls)}[name].metadata)
    meta["doc"] = doc or meta["doc"]
    return VariableSpec(name, {Wing: "wing", Springs: "springs", Drive: "drive"}[cls], meta)


#: The design variables, in the order of the optimizer's vector. The absolute ranges are the
#: design file's own (``flapmech.design``), so a mission cannot ask for a design that will not load.
VARIABLES: tuple[VariableSpec, ...] = (
    _from_design_field(Wing, "span_m"),
    VariableSpec("aspect_ratio", "derived", spec("1", 0.0, 100.0, lo_open=True,
                                                 doc="span / mean chord of one wing (chord_m = span_m / aspect_ratio)"
                                                 ).metadata),
    _from_design_field(Wing, "spar_linear_density_kg_m"),
    _from_design_field(Wing, "membrane_areal_density_kg_m2"),
    _from_design_field(Wing, "holder_inertia_kg_m2"),
    _from_design_field(Springs, "K_f1_Nm_per_rad"),
    _from_design_field(Springs, "K_f2_Nm_per_rad3"),
    _from_design_field(Springs, "K_r1_Nm_per_rad"),
    _from_design_field(Springs, "K_r2_Nm_per_rad3"),
    _from_design_field(Springs, "K_r3_Nm_per_rad"),
    _from_design_field(Springs, "lock_angle_rad", "psi*, the lock angle ('auto': 90 deg - optimal_angle_of_attack)"),
    _from_design_field(Drive, "amplitude_rad", "Phi_o, the drive amplitude of the four-bar"),
)
VARIABLE_NAMES = tuple(v.name for v in VARIABLES)

#: The drive train's design variables, free only when the mission's ``actuator.drive`` is "coupled"
#: (the ideal drive runs the motor preset's gearbox and has no flywheel).
DRIVE_VARIABLES: tuple[VariableSpec, ...] = (
    VariableSpec("gear_ratio", "vehicle", spec("1", 1.0, 1e4, doc="total reduction n of the gearbox (the motor's "
                                                                   "output stage kept; Eq. 26)").metadata),
    VariableSpec("flywheel_radius_m", "vehicle", spec("m", 0.0, 0.1, toml_unit="mm",
                                                      doc="radius of the flywheel disc on the motor shaft (0: none; "
                                                          "[codesign] material, thickness)").metadata),
    VariableSpec("linkage_crank_m", "vehicle", spec("m", 0.0, 0.1, lo_open=True, toml_unit="mm",
                                                    doc="crank of both four-bars (the rest of the geometry is the one "
                                                        "synthesized for amplitude_rad)").metadata),
    VariableSpec("linkage_rocker_m", "vehicle", spec("m", 0.0, 0.1, lo_open=True, toml_unit="mm",
                                                     doc="rocker of both four-bars (with the crank it sets the flap "
                                                         "drive's amplitude and its distortion)").metadata),
)
DRIVE_VARIABLE_NAMES = tuple(v.name for v in DRIVE_VARIABLES)
ALL_VARIABLE_NAMES = VARIABLE_NAMES + DRIVE_VARIABLE_NAMES
_VAR = {v.name: v for v in VARIABLES + DRIVE_VARIABLES}

#: Default bounds (SI). A pair is a range, a single number a fixed value, ``"auto"`` (lock angle
#: only) psi* = 90 deg - alpha* of :func:`flapmech.aerodynamics.sectional.optimal_angle_of_attack`.
DEFAULT_BOUNDS: dict[str, Any] = {
    "span_m": (0.06, 0.16),
    "aspect_ratio": (2.5, 5.0),
    "spar_linear_density_kg_m": 1.0e-3,
    "membrane_areal_density_kg_m2": 15e-3,
    "holder_inertia_kg_m2": (1e-8, 1e-4),
    "K_f1_Nm_per_rad": (1e-3, 0.2),
    "K_f2_Nm_per_rad3": (0.0, 0.01),
    "K_r1_Nm_per_rad": (1e-4, 1e-2),
    "K_r2_Nm_per_rad3": (0.0, 1e-3),
    "K_r3_Nm_per_rad": (0.05, 1.0),
    "lock_angle_rad": "auto",
    "amplitude_rad": math.radians(30.0),
    "gear_ratio": (10.0, 80.0),
    "flywheel_radius_m": (0.0, 16e-3),
    "linkage_crank_m": (3e-3, 6e-3),
    "linkage_rocker_m": (3e-3, 15e-3),
}


@dataclass(frozen=True)
class Bounds:
    """Range ``(lo, hi)`` of every design variable (SI); ``lo == hi`` fixes it; ``None`` is 'auto'.

    In a file each key is a two-element array ``["60 mm", "160 mm"]`` (free), one value
    ``"30 deg"`` (fixed) or, for ``lock_angle_rad`` only, ``"auto"``.
    """

    ranges: dict = field(default_factory=lambda: _normalise_bounds(DEFAULT_BOUNDS))

    def __post_init__(self):
        object.__setattr__(self, "ranges", _normalise_bounds(self.ranges))

    def __getitem__(self, name: str):
        return self.ranges[name]

    def is_free(self, name: str) -> bool:
        r = self.ranges[name]
        return r is not None and r[1] > r[0]

    @property
    def free(self) -> tuple[str, ...]:
        return tuple(n for n in ALL_VARIABLE_NAMES if self.is_free(n))


def _normalise_bounds(raw: dict, source: str | None = None) -> dict:
    """Complete ``raw`` with the defaults and convert every entry to ``(lo, hi)`` SI or None."""
    if not isinstance(raw, dict):
        raise InputError("must be a table", key="bounds", source=source)
    out = {}
    for name in raw:
        if name not in _VAR:
            raise InputError(f"unknown design variable; allowed: {', '.join(ALL_VARIABLE_NAMES)}",
                             key=f"bounds.{name}", source=source)
    for name in ALL_VARIABLE_NAMES:
        spec = _VAR[name]
        v = raw.get(name, DEFAULT_BOUNDS[name])
        key = f"bounds.{name}"
        if v is None or (isinstance(v, str) and v.strip() == "auto"):
            if name != "lock_angle_rad":
                raise InputError("'auto' is allowed for lock_angle_rad only", key=key, source=source)
            out[name] = None
            continue
        if isinstance(v, (list, tuple)):
            if len(v) != 2:
                raise InputError(f"must be [lo, hi] or one fixed value, got {len(v)} values", key=key,
                                 source=source)
            try:
                lo = check_value(to_si(v[0], spec.unit or "1", key=key, source=source), spec.meta, key)
                hi = check_value(to_si(v[1], spec.unit or "1", key=key, source=source), spec.meta, key)
            except InputError as err:
                raise InputError(error_message(err), key=key, source=source) from None
            if hi < lo:
                raise InputError(f"lower bound {lo:g} above upper bound {hi:g}", key=key, source=source)
            out[name] = (float(lo), float(hi))
        else:
            try:
                x = check_value(to_si(v, spec.unit or "1", key=key, source=source), spec.meta, key)
            except InputError as err:
                raise InputError(error_message(err), key=key, source=source) from None
            out[name] = (float(x), float(x))
    return out


# --------------------------------------------------------------------------------------------
# The mission
# --------------------------------------------------------------------------------------------

_SECTIONS = {"vehicle": VehicleMasses, "actuator": Actuator, "requirements": Requirements,
             "search": Search, "codesign": Codesign}


def _replace_bounds(mission, val):
    return val if isinstance(val, Bounds) else Bounds({**mission.bounds.ranges, **val})


@dataclass(frozen=True)
class Mission(Document):
    """What the design optimizer works to: vehicle, actuator, battery, requirements, bounds.

    Build one with :func:`default_mission`, :func:`load_mission` or ``mission.replace(...)``.
    """

    name: str = "mission"
    vehicle: VehicleMasses = field(default_factory=VehicleMasses)
    actuator: Actuator = field(default_factory=Actuator)
    battery: MissionBattery = field(default_factory=MissionBattery)
    requirements: Requirements = field(default_factory=Requirements)
    search: Search = field(default_factory=Search)
    codesign: Codesign = field(default_factory=Codesign)
    bounds: Bounds = field(default_factory=Bounds)
    #: The dotted keys a mission file gave (``vehicle.payload_mass_kg``, ``bounds.span_m``); None
    #: when not read from a file. The other keys are the embedded default mission's.
    keys_from_file: frozenset | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.battery, MissionBattery):
            raise InputError(f"must be a MissionBattery, got {type(self.battery).__name__}", key="battery")
        if self.vehicle.battery_mass_kg != self.battery.mass_kg:  # one battery mass: the cell's
            object.__setattr__(self, "vehicle", replace(self.vehicle, battery_mass_kg=self.battery.mass_kg))
        if self.requirements.objective == "max-flight-time" and self.actuator.drive != "coupled":
            raise InputError("max-flight-time throttles the coupled drive train; with actuator.drive = 'ideal' "
                             "use min-power (the least power at L = margin m g)", key="requirements.objective")
        for name in ("linkage_crank_m", "linkage_rocker_m"):
            lo = self.bounds[name][0]
            if lo < self.codesign.min_link_m * (1 - 1e-12):
                raise InputError(f"lower bound {1e3 * lo:g} mm is below codesign.min_link_m "
                                 f"{1e3 * self.codesign.min_link_m:g} mm", key=f"bounds.{name}")
        if self.actuator.drive == "coupled" and self.requirements.objective == "min-power":
            raise InputError("min-power is the ideal drive's objective; with actuator.drive = 'coupled' use "
                             "max-flight-time (the least electrical power at L = margin m g)",
                             key="requirements.objective")

    KIND = "mission"
    EXTRA_KEYS = ("battery", "bounds")

    def replace(self, **changes) -> "Mission":
        """A copy with sections or fields changed: ``replace(vehicle=dict(payload_mass_kg=0.01))``.

        ``bounds=dict(span_m=(0.05, 0.2))`` changes only the variables given; ``battery=dict(...)``
        the cell's fields given (``nominal_voltage_V`` too); ``vehicle=dict(battery_mass_kg=m)`` is
        the cell's mass.
        """
        vehicle = changes.get("vehicle")
        if isinstance(vehicle, dict) and "battery_mass_kg" in vehicle:
            vehicle = dict(vehicle)
            mass = vehicle.pop("battery_mass_kg")
            battery = changes.get("battery", {})
            if not isinstance(battery, dict) or "mass_kg" in battery:
                raise InputError("the battery's mass is given twice: give battery=dict(mass_kg=...)",
                                 key="vehicle.battery_mass_kg")
            changes = {**changes, "vehicle": vehicle, "battery": {**battery, "mass_kg": mass}}
        return super().replace(**changes)

    def replace_special(self) -> dict:
        return {"bounds": _replace_bounds, "battery": replace_mission_battery}

    def to_dict(self) -> dict:
        """Nested plain dict of SI values; bounds as [lo, hi] (fixed: one value, auto: "auto")."""
        bounds = {k: ("auto" if r is None else (r[0] if r[0] == r[1] else list(r))) for k, r in self.bounds.ranges.items()}
        return {"name": self.name, **self.sections_dict(skip_none=False), "battery": self.battery.to_dict(),
                "bounds": bounds}

    def to_toml(self) -> str:
        """The mission as TOML; the battery's mass is written once, in ``[battery]``."""
        lines = super().to_toml().split("\n")
        return "\n".join(line for line in lines if not line.startswith("battery_mass_kg ="))

    @classmethod
    def extra_from_dict(cls, data: dict, source: str | None) -> dict:
        return {"battery": mission_battery_from_table(data, source),
                "bounds": Bounds(_normalise_bounds(data.get("bounds", {}), source))}

    def validate(self, source: str | None) -> None:
        """The actuator's motor loads."""
        _check_motor(self.actuator.motor, source)

    @classmethod
    def prepare_file(cls, data: dict, path: Path) -> tuple[dict, dict]:
        """A relative motor file, or battery file (``battery.preset``), is looked up beside the mission file."""
        for sec, key in (("actuator", "motor"), ("battery", "preset")):
            name = data.get(sec, {}).get(key) if isinstance(data.get(sec), dict) else None
            if isinstance(name, str) and (name.endswith(".toml") or "/" in name) and not Path(name).is_absolute():
                data[sec][key] = str(path.parent / name)
        return data, {}

    @classmethod
    def from_file_table(cls, data, path: Path, *, require_keys: bool = True):
        """As :meth:`Document.from_file_table`, and: the motor's and gearbox's masses left out of a file
        that names its motor are that motor file's (the one place they are kept); the keys given also
        name what they set: the cell (``battery.cell``) from any of its keys, the budget's
        ``vehicle.battery_mass_kg`` from the cell's mass."""
        doc = super().from_file_table(data, path, require_keys=require_keys)
        keys = set(doc.keys_from_file or ())
        if any(k.startswith("battery.") and k != "battery.nominal_voltage_V" for k in keys):
            keys.add("battery.cell")
        if keys & {"battery.mass_kg", "battery.preset"}:
            keys.add("vehicle.battery_mass_kg")
        doc = replace(doc, keys_from_file=frozenset(keys))
        if "actuator.motor" not in keys:
            return doc
        from flapmech.actuator.motor import load_motor

        motor = load_motor(doc.actuator.motor)
        masses = {k: getattr(motor, k) for k in ("motor_mass_kg", "gearbox_mass_kg") if f"vehicle.{k}" not in keys}
        return replace(doc, vehicle=replace(doc.vehicle, **masses)) if masses else doc

    def extra_toml(self) -> list[str]:
        cell = battery_toml(self.battery.cell, "battery")
        lines = [*cell, f"nominal_voltage_V = {toml_value(self.battery.nominal_voltage_V, NOMINAL_VOLTAGE)}  "
                        f"# {NOMINAL_VOLTAGE['doc']}", "", "[bounds]  # [lo, hi]: optimized between; one value: fixed"]
        for name in ALL_VARIABLE_NAMES:
            spec, r = _VAR[name], self.bounds[name]
            if r is None:
                text = '"auto"'
            elif r[0] == r[1]:
                text = toml_value(r[0], spec.meta)
            else:
                text = f"[{toml_value(r[0], spec.meta)}, {toml_value(r[1], spec.meta)}]"
            lines.append(f"{name} = {text}  # {spec.doc}")
        return lines + [""]


Mission.SECTIONS = _SECTIONS


def mission_from_dict(data: dict, *, source: str | None = None) -> Mission:
    """A validated :class:`Mission` from a nested dict (e.g. parsed TOML); errors name source and key."""
    return Mission.from_dict(data, source=source)


def _check_motor(motor: str, source: str | None) -> None:
    from flapmech.actuator.motor import load_motor

    try:
        load_motor(motor)
    except InputError as err:
        raise InputError(error_message(err), key="actuator.motor", source=source) from None


def load_mission(path) -> Mission:
    """Read a mission TOML file; keys it leaves out are the embedded default mission's.

    The result's ``keys_from_file`` lists the keys the file gave; a file that gives none is
    refused. Raises :class:`InputError` (one line: file, key, allowed range), also for a missing
    file, a folder or a file that is not text.
    """
    return Mission.load(path)


def default_mission() -> Mission:
    """The paper's mission (Sec. IV-A): hover the 22.1 g KP-00 vehicle on two wings (data/default_mission.toml)."""
    text = resources.files("flapmech").joinpath("data/default_mission.toml").read_text()
    return mission_from_dict(tomllib.loads(text), source="<default mission>")


def mission_to_toml(mission: Mission) -> str:
    """The mission as TOML text that :func:`load_mission` reads back to an equal mission."""
    return mission.to_toml()


def save_mission(mission: Mission, path) -> Path:
    """Write ``mission`` as TOML to ``path`` (atomically) and return the path."""
    return mission.save(path)


def field_table(section: str) -> list[dict]:
    """Documentation of every field of a mission section: name, unit, allowed range, default, meaning."""
    if section == "bounds":
        return [dict(name=v.name, unit=v.unit, default=DEFAULT_BOUNDS[v.name], doc=v.doc)
                for v in VARIABLES + DRIVE_VARIABLES]
    if section == "battery":
        return battery_field_table()
    return _field_table(_SECTIONS[section])
