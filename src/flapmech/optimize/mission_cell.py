"""A mission's ``[battery]``: the vehicle's cell, a preset with keys replaced, and the ideal drive's
nominal voltage (:class:`MissionBattery`; read and written by :mod:`flapmech.optimize.mission`)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from flapmech.actuator.battery import DEFAULT_BATTERY, battery_from_table, load_battery
from flapmech.actuator.battery import Battery as Cell
from flapmech.errors import InputError
from flapmech.spec import check_value, range_text, spec
from flapmech.units import to_si

#: The mission-only key of ``[battery]`` (the others are the cell's, :class:`flapmech.actuator.battery.Battery`).
NOMINAL_VOLTAGE_DEFAULT = 3.7
NOMINAL_VOLTAGE = spec("V", 0, 100, lo_open=True, default=NOMINAL_VOLTAGE_DEFAULT,
                       doc="the ideal drive's endurance: capacity x this voltage / electrical power (an ideal "
                           "converter to the motor's fixed voltage)").metadata


@dataclass(frozen=True)
class MissionBattery:
    """The vehicle's cell (``[battery]``) and the nominal voltage of the ideal drive's endurance.

    ``cell`` is what a co-designed vehicle flies on (``actuator.drive = "coupled"``, its
    ``[battery]``): open-circuit voltage against state of charge, internal resistance, cutoff,
    capacity, mass. The ideal drive runs the motor at the fixed ``actuator.voltage_V`` and has no
    cell model; its endurance is :attr:`energy_J` / electrical power, with ``energy_J`` =
    capacity x ``nominal_voltage_V`` (assumption, not in the paper: 50 mAh at 3.7 V, 0.185 Wh,
    51 Wh/kg, the smallest hobby cells of 3.6 g with their leads and wrapping).
    """

    cell: Cell = field(default_factory=lambda: load_battery(DEFAULT_BATTERY))
    nominal_voltage_V: float = NOMINAL_VOLTAGE_DEFAULT

    def __post_init__(self):
        if not isinstance(self.cell, Cell):
            raise InputError(f"must be a Battery, got {type(self.cell).__name__}", key="battery")
        object.__setattr__(self, "nominal_voltage_V", check_value(self.nominal_voltage_V, NOMINAL_VOLTAGE,
                                                                  "battery.nominal_voltage_V"))

    @property
    def capacity_C(self) -> float:
        """The cell's capacity (C)."""
        return self.cell.capacity_C

    @property
    def mass_kg(self) -> float:
        """The cell's mass (kg), the mass budget's battery."""
        return self.cell.mass_kg

    @property
    def energy_J(self) -> float:
        """The ideal drive's battery energy (J): capacity x nominal voltage."""
        return self.cell.capacity_C * self.nominal_voltage_V

    def to_dict(self) -> dict:
        b = self.cell
        out = {f.name: getattr(b, f.name) for f in fields(b) if f.init and getattr(b, f.name) is not None}
        out["ocv_table"] = [list(point) for point in b.ocv_table]
        return {**out, "nominal_voltage_V": self.nominal_voltage_V}


def mission_battery_from_table(data: dict, source: str | None) -> MissionBattery:
    """``[battery]`` over its preset, the mass from ``vehicle.battery_mass_kg`` when that is given instead."""
    raw = data.get("battery", {})
    if not isinstance(raw, dict):
        raise InputError("must be a table", key="battery", source=source)
    raw = dict(raw)
    nominal = raw.pop("nominal_voltage_V", NOMINAL_VOLTAGE_DEFAULT)
    nominal = check_value(to_si(nominal, "V", key="battery.nominal_voltage_V", source=source), NOMINAL_VOLTAGE,
                          "battery.nominal_voltage_V")
    allowed = ("preset", *(f.name for f in fields(Cell) if f.init))
    for key in raw:
        if key not in allowed:
            raise InputError(f"unknown key; allowed keys in [battery]: {', '.join(sorted((*allowed, 'nominal_voltage_V')))}",
                             key=f"battery.{key}", source=source)
    vehicle = data.get("vehicle", {})
    if isinstance(vehicle, dict) and "battery_mass_kg" in vehicle:
        given = [k for k in ("mass_kg", "preset") if k in raw]
        if given:
            raise InputError(f"the battery's mass is given twice: here and by battery.{given[0]}; give only "
                             "battery.mass_kg (or battery.preset)", key="vehicle.battery_mass_kg", source=source)
        raw["mass_kg"] = vehicle["battery_mass_kg"]
    try:
        cell = battery_from_table(raw, "battery", source)
    except InputError as err:  # the mass came from [vehicle]: name it there
        if err.key == "battery.mass_kg" and "mass_kg" not in data.get("battery", {}):
            raise InputError(err.message, key="vehicle.battery_mass_kg", source=source) from None
        raise
    return MissionBattery(cell, float(nominal))


def replace_mission_battery(mission, val) -> MissionBattery:
    """A MissionBattery, a cell (:class:`flapmech.actuator.battery.Battery`), or a dict of their fields."""
    if isinstance(val, MissionBattery):
        return val
    if isinstance(val, Cell):
        return MissionBattery(val, mission.battery.nominal_voltage_V)
    if not isinstance(val, dict):
        raise InputError(f"must be a Battery or a dict of its fields, got {type(val).__name__}", key="battery")
    val = dict(val)
    nominal = val.pop("nominal_voltage_V", mission.battery.nominal_voltage_V)
    try:
        cell = mission.battery.cell.with_changes(**val) if val else mission.battery.cell
    except TypeError:
        raise InputError(f"unknown key among {', '.join(sorted(val))}", key="battery") from None
    except InputError as err:
        raise InputError(err.message, key=f"battery.{err.key}") from None
    return MissionBattery(cell, nominal)


def battery_field_table() -> list[dict]:
    """Documentation of every key of a mission's ``[battery]``."""
    cell = [dict(name="preset", unit="", allowed="a battery preset or a battery TOML file",
                 default=DEFAULT_BATTERY, doc="the cell the other keys replace fields of")]
    cell += [dict(name=f.name, unit=f.metadata["unit"], allowed=range_text(f.metadata), default=None,
                  doc=f.metadata["doc"]) for f in fields(Cell) if f.init]
    return cell + [dict(name="nominal_voltage_V", unit="V", allowed=range_text(NOMINAL_VOLTAGE),
                        default=NOMINAL_VOLTAGE_DEFAULT, doc=NOMINAL_VOLTAGE["doc"])]
