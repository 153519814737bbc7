"""The vehicle: one wing design and the drive train that flaps it.

A :class:`Vehicle` is a design (its sections ``environment``, ``wing``, ``springs``, ``drive``,
``aero``, exactly as in :mod:`flapmech.design`) plus the drive-train sections

* ``[motor]``: a motor + gearbox preset or motor file, and optionally another gear ratio or motor
  constants (resistance, torque and back-EMF constants, frictions) replacing the preset's;
* ``[supply]``: the supply voltage and the series resistance of battery and wiring;
* ``[flywheel]``: on the motor shaft, an inertia or a solid disc (radius, thickness, material);
  none is allowed;
* ``[linkage]``: the double four-bar's geometry, both sides written out;
* ``[startup]``: how the vehicle is switched on from rest, at full supply or by a linear ramp of
  it (which operating point it reaches);
* ``[driver]``: the averaged PWM motor driver between the cell and the motor
  (:class:`flapmech.actuator.battery.PwmDriver`);
* ``[battery]``: the cell, a ``preset`` (default the one-cell LiPo
  :data:`~flapmech.actuator.battery.DEFAULT_BATTERY`) with any of its fields replaced
  (:func:`flapmech.actuator.battery.battery_from_table`).

``[supply]`` is the bench supply that :meth:`Vehicle.parts` puts on the motor; :func:`vehicle_at`
puts the cell behind the driver there instead, at a state of charge and a throttle.

:func:`flapmech.drivetrain_steady_state` takes a vehicle, or its :meth:`Vehicle.parts`, with the
start its ``[startup]`` names (:mod:`flapmech.solvers.drivetrain.startup`). Files read and
write like design files: SI numbers or strings with units, every field declared once with
:func:`flapmech.spec.spec`, one-line errors naming the file and the key. A file may leave keys
out: the wing sections' come from the embedded default design, the others from the embedded
default vehicle (``data/default_vehicle.toml``). Every command that takes a design takes a
vehicle file as well (:func:`flapmech.design.load_design` returns its wing).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from importlib import resources
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any, NamedTuple

from flapmech.actuator.battery import Battery, MotorSupply, PwmDriver, battery_from_table, battery_toml
from flapmech.design import SECTIONS as DESIGN_SECTIONS
from flapmech.design import (FORCE_ACTUATOR, VEHICLE_SECTIONS, Aero, Design, Drive, Environment, Springs, Wing,
                             design_from_dict)
from flapmech.design import is_vehicle_table
from flapmech.document import Document
from flapmech.errors import InputError, check_range
from flapmech.files import read_toml
from flapmech.spec import TEXT, Section, section_from_dict, spec

#: Densities (kg/m^3) of the flywheel materials. Steel: structural carbon steel, EN 1993-1-1
#: Sec. 3.2.6 (as data/materials.toml); brass: CuZn37 / CuZn39Pb3, 8.4-8.5 g/cm^3 (Copper
#: Development Association data sheets); tungsten: the pure metal at 20 C, CRC Handbook of
#: Chemistry and Physics (machinable tungsten heavy alloys are 17.0-18.5 g/cm^3).
FLYWHEEL_MATERIALS: Mapping[str, float] = MappingProxyType({"steel": 7850.0, "brass": 8500.0, "tungsten": 19250.0})

BRANCHES = ("open", "crossed")
#: How a vehicle is switched on: at full supply (full throttle on the cell), or by a linear ramp of it.
STARTS = ("rest", "ramp")
#: The soft start's duration (s): at its 3.3 V bench supply the default vehicle reaches its resonant
#: orbit from rest by a ramp of 0.35 s or longer, not by one of 0.3 s (docs/vehicle.md, "Switching it
#: on"); some six times that, so that a vehicle near the default has a margin.
DEFAULT_RAMP_S = 2.0
SIDES = ("right", "left")


@dataclass(frozen=True)
class Motor(Section):
    """The motor and gearbox, referred to the crank (see :class:`flapmech.actuator.motor.MotorGearbox`).

    ``preset`` gives every constant; each key below it left unset keeps the preset's value, one
    set replaces it (e.g. a motor constant calibrated to a bench test, ``flapmech calibrate``).
    Speeds, torques and frictions are the motor's own shafts' (the gear ratios refer them to the crank).
    """

    preset: str = spec(TEXT, default="kp00",
                       doc="a motor preset (`flapmech motor`) or a motor TOML file, relative to this file")
    gear_ratio: float | None = spec("1", 0, 1e5, lo_open=True, default=None,
                                    doc="total reduction n replacing the motor's (its output stage n_i kept)")
    resistance_ohm: float | None = spec("ohm", 0, 1e4, lo_open=True, default=None,
                                        doc="armature resistance R_m replacing the motor's")
    torque_constant_Nm_per_A: float | None = spec("N*m/A", 0, 10, lo_open=True, default=None,
                                                  doc="torque constant K_m replacing the motor's")
    back_emf_constant_V_s_per_rad: float | None = spec("V*s/rad", 0, 10, lo_open=True, default=None,
                                                       doc="back-EMF constant K_b replacing the motor's")
    motor_friction_Nms_per_rad: float | None = spec("N*m*s/rad", 0, 1, default=None,
                                                    doc="viscous friction B_m of the rotor replacing the motor's")
    intermediate_friction_Nms_per_rad: float | None = spec("N*m*s/rad", 0, 1, default=None,
                                                           doc="viscous friction B_i of the intermediate shaft "
                                                               "replacing the gearbox's")
    shaft_friction_Nms_per_rad: float | None = spec("N*m*s/rad", 0, 1, default=None,
                                                    doc="viscous friction B_s of the crank shaft replacing the "
                                                        "gearbox's")

    def overrides(self) -> dict:
        """The :class:`~flapmech.actuator.motor.MotorGearbox` fields this section sets (SI), by field name."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name != "preset" and getattr(self, f.name) is not None}


@dataclass(frozen=True)
class Supply(Section):
    """The supply; a key left unset keeps the motor's own value."""

    voltage_V: float | None = spec("V", 0, 1000, lo_open=True, default=None,
                                   doc="supply (open-circuit) voltage, replacing the motor's")
    series_resistance_ohm: float | None = spec("ohm", 0, 1000, default=None,
                                               doc="battery + wiring in series with the motor (its battery_resistance_ohm)")


@dataclass(frozen=True)
class Flywheel(Section):
    """A flywheel on the motor shaft: ``inertia_kg_m2``, or a solid disc (``radius_m`` +
    ``thickness_m`` + ``material``, inertia m r^2 / 2 and mass rho pi r^2 t), or none."""

    inertia_kg_m2: float | None = spec("kg*m**2", 0, 1, default=None,
                                       doc="inertia about the motor shaft (mass not known)")
    radius_m: float | None = spec("m", 0, 0.1, lo_open=True, default=None, doc="radius of a solid disc",
                                  toml_unit="mm")
    thickness_m: float | None = spec("m", 0, 0.1, lo_open=True, default=None, doc="thickness of the disc",
                                     toml_unit="mm")
    material: str | None = spec("", choices=tuple(FLYWHEEL_MATERIALS), default=None, doc="the disc's material")

    def __post_init__(self):
        super().__post_init__()
        disc = {"radius_m": self.radius_m, "thickness_m": self.thickness_m, "material": self.material}
        given = [k for k, v in disc.items() if v is not None]
        if self.inertia_kg_m2 is not None and given:
            raise InputError("give either inertia_kg_m2 or radius_m + thickness_m + material, not both",
                             key=given[0])
        missing = [k for k, v in disc.items() if v is None]
        if given and missing:
            raise InputError(f"a disc flywheel needs radius_m, thickness_m and material; {missing[0]} is missing",
                             key=missing[0])

    @property
    def mass_kg(self) -> float:
        """Mass (kg): rho pi r^2 t of a disc, 0 without a flywheel, NaN for a bare inertia."""
        if self.radius_m is not None:
            return FLYWHEEL_MATERIALS[self.material] * math.pi * self.radius_m ** 2 * self.thickness_m
        return math.nan if self.inertia_kg_m2 is not None else 0.0

    @property
    def inertia(self) -> float:
        """Inertia about the motor shaft (kg m^2): m r^2 / 2 of a solid disc, the given one, or 0."""
        if self.radius_m is not None:
            return 0.5 * self.mass_kg * self.radius_m ** 2
        return 0.0 if self.inertia_kg_m2 is None else self.inertia_kg_m2


def _coordinate(doc: str):
    return spec("m", -1, 1, toml_unit="mm", doc=f"{doc} (body frame: x right, y up, shaft at the origin)")


def _length(doc: str):
    return spec("m", 0, 1, lo_open=True, toml_unit="mm", doc=f"{doc} length")


#: How the keys of :class:`~flapmech.actuator.linkage.FourBar`'s errors read in [linkage] (after the side).
_FOURBAR_KEYS = {"ground_crank_xy_m": "crank_pivot_x_m", "ground_crank_xy_m[0]": "crank_pivot_x_m",
                 "ground_crank_xy_m[1]": "crank_pivot_y_m", "ground_rocker_xy_m": "rocker_pivot_x_m",
                 "ground_rocker_xy_m[0]": "rocker_pivot_x_m", "ground_rocker_xy_m[1]": "rocker_pivot_y_m",
                 "ground_m": "rocker_pivot_x_m"}


@dataclass(frozen=True)
class Linkage(Section):
    """The double four-bar (paper Sec. IV, Fig. 7), right and left sides written out (SI).

    Frames and signs as :mod:`flapmech.actuator.linkage`: x to the right, y up, the crank shaft
    turning counter-clockwise seen from the front; a crank pin sits at shaft angle + its phase.
    Both crank pivots are the shaft (they must coincide) and both four-bars must be crank-rockers.
    No defaults here: a file's [linkage] is filled from the embedded default vehicle's.
    """

    right_crank_pivot_x_m: float = _coordinate("right crank pivot x")
    right_crank_pivot_y_m: float = _coordinate("right crank pivot y")
    right_rocker_pivot_x_m: float = _coordinate("right rocker pivot x")
    right_rocker_pivot_y_m: float = _coordinate("right rocker pivot y")
    right_crank_m: float = _length("right crank")
    right_coupler_m: float = _length("right coupler")
    right_rocker_m: float = _length("right rocker")
    right_branch: str = spec("", choices=BRANCHES, doc="right assembly circuit")
    right_crank_phase_rad: float = spec("rad", toml_unit="deg", doc="right crank pin on the shaft at shaft angle 0")
    left_crank_pivot_x_m: float = _coordinate("left crank pivot x")
    left_crank_pivot_y_m: float = _coordinate("left crank pivot y")
    left_rocker_pivot_x_m: float = _coordinate("left rocker pivot x")
    left_rocker_pivot_y_m: float = _coordinate("left rocker pivot y")
    left_crank_m: float = _length("left crank")
    left_coupler_m: float = _length("left coupler")
    left_rocker_m: float = _length("left rocker")
    left_branch: str = spec("", choices=BRANCHES, doc="left assembly circuit")
    left_crank_phase_rad: float = spec("rad", toml_unit="deg", doc="left crank pin on the shaft at shaft angle 0")

    def __post_init__(self):
        super().__post_init__()
        self.double_fourbar()  # refuses a linkage that cannot be assembled or whose cranks do not turn

    def double_fourbar(self):
        """The :class:`~flapmech.actuator.linkage.DoubleFourBar` of this geometry (InputError keyed by field)."""
        from flapmech.actuator.linkage import DoubleFourBar, FourBar

        bars = {}
        for side in SIDES:
            g = {f.name[len(side) + 1:]: getattr(self, f.name) for f in fields(self) if f.name.startswith(side + "_")}
            try:
                bar = FourBar(ground_crank_xy_m=(g["crank_pivot_x_m"], g["crank_pivot_y_m"]),
                              ground_rocker_xy_m=(g["rocker_pivot_x_m"], g["rocker_pivot_y_m"]),
                              crank_m=g["crank_m"], coupler_m=g["coupler_m"], rocker_m=g["rocker_m"],
                              branch=g["branch"])
            except InputError as err:
                raise InputError(err.message, key=f"{side}_{_FOURBAR_KEYS.get(err.key, err.key)}") from None
            if not bar.is_crank_rocker:
                raise InputError(f"the {side} four-bar is a {bar.grashof}, not a crank-rocker: its crank does not "
                                 "turn fully", key=f"{side}_crank_m")
            bars[side] = bar
        try:
            return DoubleFourBar(left=bars["left"], right=bars["right"],
                                 left_crank_phase_rad=self.left_crank_phase_rad,
                                 right_crank_phase_rad=self.right_crank_phase_rad)
        except InputError as err:
            raise InputError(err.message, key="left_crank_pivot_x_m") from None


@dataclass(frozen=True)
class Startup(Section):
    """How the vehicle is switched on, from rest: which periodic operating point it reaches."""

    mode: str = spec("", choices=STARTS, default="rest",
                     doc="rest: switched on at full supply (full throttle on the cell); ramp: supply (throttle) "
                         "raised linearly from 0 to full over ramp_s")
    ramp_s: float = spec("s", 0, 600, lo_open=True, default=DEFAULT_RAMP_S, doc="duration of the linear ramp (ramp)")

    def __post_init__(self):
        if self.mode == "resonant":
            raise InputError("'resonant' is a solver seed, not a way to switch a vehicle on: use 'rest' or 'ramp' "
                             "here and --start resonant on the command line", key="mode")
        super().__post_init__()


DRIVE_SECTIONS: Mapping[str, type] = MappingProxyType(
    {"motor": Motor, "supply": Supply, "flywheel": Flywheel, "linkage": Linkage, "startup": Startup,
     "driver": PwmDriver})
"""The drive-train sections of a vehicle file, in file order (a file with any of them, or with a
``[battery]``, is a vehicle); ``[battery]`` follows them, a table over a preset (:data:`BATTERY_SECTION`)."""

#: The cell's section: not a :class:`~flapmech.spec.Section` but a preset with keys replaced.
BATTERY_SECTION = "battery"

SECTIONS: Mapping[str, type] = MappingProxyType({**DESIGN_SECTIONS, **DRIVE_SECTIONS})
"""Every section of a vehicle, in file order: the design's, then the drive train's."""


class VehicleParts(NamedTuple):
    """A vehicle's parts, what :func:`flapmech.drivetrain_steady_state` drives (:meth:`Vehicle.parts`).

    A part left None is the drive-train solver's default: the default design, the ``kp00`` motor
    and gearbox, the 30 deg double four-bar (``synthesize_double_fourbar()``); no flywheel.
    """

    design: Design | None = None
    motor: Any = None  # MotorGearbox (or a preset name), with the vehicle's gear ratio, voltage and series resistance
    linkage: Any = None  # DoubleFourBar or SinusoidalLinkage
    flywheel_inertia_kg_m2: float = 0.0  # on the motor shaft (kg m^2); math.inf holds the crank speed


def _default_linkage() -> Linkage:
    return default_vehicle().linkage


def _default_battery() -> Battery:
    return default_vehicle().battery


@dataclass(frozen=True)
class Vehicle(Document):
    """A wing design and its drive train, validated (SI inside; build one with
    :func:`default_vehicle`, :func:`load_vehicle` or :meth:`replace`).

    ``Vehicle()`` is the embedded default vehicle but for its name.
    """

    name: str = "vehicle"
    environment: Environment = field(default_factory=Environment)
    wing: Wing = field(default_factory=Wing)
    springs: Springs = field(default_factory=Springs)
    drive: Drive = field(default_factory=Drive)
    aero: Aero = field(default_factory=Aero)
    motor: Motor = field(default_factory=Motor)
    supply: Supply = field(default_factory=Supply)
    flywheel: Flywheel = field(default_factory=Flywheel)
    linkage: Linkage = field(default_factory=_default_linkage)
    startup: Startup = field(default_factory=Startup)
    driver: PwmDriver = field(default_factory=PwmDriver)
    battery: Battery = field(default_factory=_default_battery)
    #: The dotted keys a vehicle file gave (None when not read from a file); not part of the identity.
    keys_from_file: frozenset | None = field(default=None, compare=False, repr=False)
    #: The folder a relative motor file is looked up in (the vehicle file's); not part of the identity.
    folder: Path | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if self.drive.kind == FORCE_ACTUATOR:
            raise InputError("a vehicle's wings are driven by its motor through the four-bar (the lever): "
                             "drive.kind 'force_actuator' is a design of its own (flapmech steady, sweep, calibrate)",
                             key="drive.kind")

    @property
    def design(self) -> Design:
        """The wing part: a :class:`~flapmech.design.Design` named like the vehicle."""
        keys = None if self.keys_from_file is None else frozenset(
            k for k in self.keys_from_file if k.split(".")[0] in DESIGN_SECTIONS)
        return Design(name=self.name, keys_from_file=keys, **{s: getattr(self, s) for s in DESIGN_SECTIONS})

    def motor_gearbox(self):
        """The :class:`~flapmech.actuator.motor.MotorGearbox` of ``[motor]``'s preset with the section's
        other keys (the gear ratio, motor constants) and ``[supply]`` applied (InputError keyed
        ``motor.preset`` for an unknown preset or file, ``motor.<key>`` for a motor it refuses)."""
        from flapmech.actuator.motor import load_motor

        preset = self.motor.preset
        if self.folder is not None and (preset.endswith(".toml") or "/" in preset) and not Path(preset).is_absolute():
            preset = str(self.folder / preset)
        try:
            m = load_motor(preset)
        except InputError as err:
            raise InputError(err.message, source=err.source, key="motor.preset" if err.key == "motor" else err.key) from None
        changes = self.motor.overrides()
        changes.update({k: v for k, v in (("voltage_V", self.supply.voltage_V),
                                          ("battery_resistance_ohm", self.supply.series_resistance_ohm))
                        if v is not None})
        try:
            return replace(m, **changes)
        except InputError as err:
            key = {"voltage_V": "supply.voltage_V", "battery_resistance_ohm": "supply.series_resistance_ohm",
                   "gear_ratio": "motor.gear_ratio"}.get(err.key, f"motor.{err.key}")
            raise InputError(err.message, key=key) from None

    @property
    def flywheel_inertia_kg_m2(self) -> float:
        """The flywheel's inertia about the motor shaft (kg m^2), 0 without one."""
        return self.flywheel.inertia

    @property
    def flywheel_mass_kg(self) -> float:
        """The flywheel's mass (kg): 0 without one, NaN when only its inertia is given."""
        return self.flywheel.mass_kg

    def parts(self) -> VehicleParts:
        """(design, motor, linkage, flywheel_inertia_kg_m2) for :func:`flapmech.drivetrain_steady_state`."""
        return VehicleParts(self.design, self.motor_gearbox(), self.linkage.double_fourbar(),
                            self.flywheel_inertia_kg_m2)

    def parts_at(self, state_of_charge: float, throttle: float = 1.0) -> VehicleParts:
        """The parts with the cell behind the driver on the motor (see :func:`vehicle_at`)."""
        return vehicle_at(self, state_of_charge, throttle)

    KIND = "vehicle"
    EXTRA_KEYS = (BATTERY_SECTION,)

    def to_dict(self) -> dict:
        """Nested plain dict of SI values (``None`` fields left out), the cell's fields among them, plus
        the flywheel's inertia and mass."""
        b = self.battery
        cell = {f.name: getattr(b, f.name) for f in fields(b) if f.init and getattr(b, f.name) is not None}
        cell["ocv_table"] = [list(point) for point in b.ocv_table]
        return {"name": self.name, **self.sections_dict(), BATTERY_SECTION: cell,
                "flywheel_inertia_kg_m2": self.flywheel_inertia_kg_m2, "flywheel_mass_kg": self.flywheel_mass_kg}

    @classmethod
    def extra_from_dict(cls, data: dict, source: str | None) -> dict:
        """``[battery]``: the file's table over its preset, or the default vehicle's cell."""
        raw = data.get(BATTERY_SECTION, _default_tables().get(BATTERY_SECTION, {}))
        return {BATTERY_SECTION: battery_from_table(raw, BATTERY_SECTION, source)}

    def extra_toml(self) -> list[str]:
        """``[battery]`` with every field written out (the file does not depend on the preset)."""
        return [*battery_toml(self.battery, BATTERY_SECTION), ""]

    def replace_special(self) -> dict:
        """``battery=``: a :class:`~flapmech.actuator.battery.Battery`, or a dict of its fields to change."""
        return {BATTERY_SECTION: _replace_battery}

    @classmethod
    def sections_from_dict(cls, data: dict, source: str | None) -> dict:
        """The wing sections as a design's (their defaults the default design's), the drive train's
        with the embedded default vehicle's values for the keys left out (``[flywheel]`` as a whole:
        a file giving any flywheel key describes the whole flywheel)."""
        design = design_from_dict({k: v for k, v in data.items() if k not in VEHICLE_SECTIONS}, source=source)
        kwargs: dict[str, Any] = {s: getattr(design, s) for s in DESIGN_SECTIONS}
        base = _default_tables()
        for sec, c in DRIVE_SECTIONS.items():
            raw = data.get(sec, {})
            if isinstance(raw, dict) and sec != "flywheel":
                raw = {**base.get(sec, {}), **raw}
            kwargs[sec] = section_from_dict(c, raw, sec, source)
        return kwargs

    def validate(self, source: str | None) -> None:
        """The motor loads (a preset, or a file beside the vehicle file)."""
        try:
            self.motor_gearbox()
        except InputError as err:
            raise InputError(err.message, source=err.source or source, key=err.key) from None

    @classmethod
    def prepare_file(cls, data: dict, path: Path) -> tuple[dict, dict]:
        """A motor file is looked up beside the vehicle file, and so is a battery file (its preset)."""
        raw = data.get(BATTERY_SECTION)
        preset = raw.get("preset") if isinstance(raw, dict) else None
        if isinstance(preset, str) and (preset.endswith(".toml") or "/" in preset) and not Path(preset).is_absolute():
            data = {**data, BATTERY_SECTION: {**raw, "preset": str(path.parent / preset)}}
        return data, {"folder": path.parent}


def _replace_battery(vehicle: Vehicle, value) -> Battery:
    if isinstance(value, Battery):
        return value
    if not isinstance(value, dict):
        raise InputError(f"must be a Battery or a dict of its fields, got {type(value).__name__}", key=BATTERY_SECTION)
    try:
        return vehicle.battery.with_changes(**value)
    except TypeError:
        raise InputError(f"unknown key among {', '.join(sorted(value))}", key=BATTERY_SECTION) from None
    except InputError as err:
        raise InputError(err.message, key=f"{BATTERY_SECTION}.{err.key}") from None


def cell_supply(vehicle: Vehicle, state_of_charge: float, throttle: float = 1.0) -> MotorSupply:
    """(V, R) the motor sees from the vehicle's cell through its driver, wiring included.

    V = d V_oc(s) (V) and R = J(d) R_i + R_on (ohm, :meth:`PwmDriver.motor_supply`) plus
    ``[supply].series_resistance_ohm`` when set, as the wiring between driver and motor.
    ``state_of_charge`` s in [0, 1], ``throttle`` d in [0, 1].
    """
    supply = vehicle.driver.motor_supply(vehicle.battery, state_of_charge, throttle)
    wiring = vehicle.supply.series_resistance_ohm or 0.0
    return MotorSupply(supply.voltage_V, supply.series_resistance_ohm + wiring)


def vehicle_at(vehicle: Vehicle, state_of_charge: float, throttle: float = 1.0) -> VehicleParts:
    """The vehicle's parts flying on its cell: the motor sees :func:`cell_supply` at
    ``state_of_charge`` (in [0, 1]) and ``throttle`` (in (0, 1]) instead of ``[supply]``'s
    voltage (its ``series_resistance_ohm`` stays, as wiring).

    The motor's ``voltage_V`` is d V_oc(s) and its ``battery_resistance_ohm`` the driver's
    resistance plus the wiring; the other parts are :meth:`Vehicle.parts`'. Raises a one-line
    :class:`InputError` keyed ``state_of_charge`` or ``throttle`` out of range.
    """
    s = check_range(state_of_charge, "state_of_charge", 0.0, 1.0)
    d = check_range(throttle, "throttle", 0.0, 1.0, lo_open=True)
    supply = cell_supply(vehicle, s, d)
    parts = vehicle.parts()
    motor = replace(parts.motor, voltage_V=supply.voltage_V, battery_resistance_ohm=supply.series_resistance_ohm)
    return parts._replace(motor=motor)


Vehicle.SECTIONS = SECTIONS


def vehicle_from_dict(data: dict, *, source: str | None = None, folder: Path | None = None) -> Vehicle:
    """A validated :class:`Vehicle` from a nested dict (e.g. parsed TOML).

    Keys left out take the embedded defaults: the wing sections' from the default design, the
    others' from the default vehicle (``[flywheel]`` as a whole: a file giving any flywheel key
    describes the whole flywheel). Unknown sections and keys are refused; errors are
    :class:`InputError` naming ``source`` and the key. The motor is loaded to check it.
    """
    return Vehicle.from_dict(data, source=source, folder=folder)


def load_vehicle(path) -> Vehicle:
    """Read a vehicle TOML file (a design file is a vehicle with the default drive train).

    Keys it leaves out are the embedded defaults'; ``keys_from_file`` lists those it gave. A file
    that gives no key at all (empty, or only a name) is refused. Raises :class:`InputError` (one
    line: file, key, allowed range), also for a missing file, a folder or a file that is not text.
    """
    return Vehicle.load(path)


def load_vehicle_or_none(path) -> Vehicle | None:
    """The vehicle in ``path`` if the file has a drive-train section (see :func:`is_vehicle_table`), else None."""
    data, _ = read_toml(Path(path), "a design or vehicle TOML file")
    return load_vehicle(path) if is_vehicle_table(data) else None


def vehicle_to_toml(vehicle: Vehicle) -> str:
    """The vehicle as TOML text that :func:`load_vehicle` reads back to an equal vehicle."""
    return vehicle.to_toml()


def save_vehicle(vehicle: Vehicle, path) -> Path:
    """Write ``vehicle`` as TOML to ``path`` (atomically) and return the path."""
    return vehicle.save(path)


def default_vehicle() -> Vehicle:
    """The embedded default (data/default_vehicle.toml): the default design on the KP-00 at its
    own voltage, no flywheel, the synthesized 30 deg double four-bar, switched on from rest, the
    default one-cell LiPo behind a driver of the default fields."""
    return _default_vehicle()


@lru_cache(maxsize=1)
def _default_tables() -> dict:
    text = resources.files("flapmech").joinpath("data/default_vehicle.toml").read_text()
    return tomllib.loads(text)


@lru_cache(maxsize=1)
def _default_vehicle() -> Vehicle:
    return vehicle_from_dict(_default_tables(), source="<default vehicle>")
