"""Motor files: one motor + gearbox as top-level TOML keys, read in three forms and written in one.

* electrical: every :class:`MotorGearbox` field (R_m, K_m, K_b, B_m, the gearbox, the masses);
* catalogue: the bare motor's ``no_load_current_A``, ``stall_torque_Nm`` and ``stall_current_A``
  at ``voltage_V`` instead of R_m, K_m, K_b, B_m (``MotorGearbox.from_catalogue``);
* datasheet: the five numbers a micro-motor datasheet gives (``voltage_V``, the no-load speed,
  ``resistance_ohm`` the terminal resistance, ``stall_torque_Nm`` or ``stall_current_A``,
  ``motor_mass_kg``) and the ``gear_ratio``; every other key takes the default stated in
  ``DATASHEET_DEFAULTS`` (and printed by ``flapmech motor export --form datasheet``).

Values are numbers in the SI unit the key names, or strings with units (``"5 g"``,
``"29400 rpm"`` for ``no_load_speed_rpm`` as a bare number). Every missing, unknown or
ill-typed key of a file is reported at once, in one line. :func:`motor_toml` writes every key
with its unit and meaning, in the electrical form, which loads back to the same motor.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

from flapmech.actuator.motor.model import MotorGearbox
from flapmech.actuator.motor.torque_speed import TWO_PI
from flapmech.errors import InputError

#: key -> (SI unit in pint syntax, meaning), for every key a motor file may hold.
KEYS: dict[str, tuple[str, str]] = {
    "voltage_V": ("V", "supply voltage (the datasheet's nominal voltage)"),
    "resistance_ohm": ("ohm", "terminal (armature) resistance R_m"),
    "torque_constant_Nm_per_A": ("N*m/A", "torque constant K_m"),
    "back_emf_constant_V_s_per_rad": ("V*s/rad", "back-EMF constant K_b (equal to K_m in SI for an ideal motor)"),
    "gear_ratio": ("1", "total reduction n = motor speed / crank speed"),
    "intermediate_ratio": ("1", "n_i = intermediate-shaft speed / crank speed (the output stage)"),
    "motor_inertia_kg_m2": ("kg*m**2", "rotor inertia I_m"),
    "intermediate_inertia_kg_m2": ("kg*m**2", "intermediate gear inertia I_i"),
    "shaft_inertia_kg_m2": ("kg*m**2", "crank shaft with its gear, inertia I_s"),
    "motor_friction_Nms_per_rad": ("N*m*s/rad", "viscous friction of the motor shaft B_m"),
    "intermediate_friction_Nms_per_rad": ("N*m*s/rad", "viscous friction of the intermediate shaft B_i"),
    "shaft_friction_Nms_per_rad": ("N*m*s/rad", "viscous friction of the crank shaft B_s"),
    "battery_resistance_ohm": ("ohm", "source resistance in series with R_m"),
    "current_limit_A": ("A", "motor current clipped to +- this (omit: no limit)"),
    "motor_mass_kg": ("kg", "mass of the motor (the vehicle's mass budget)"),
    "gearbox_mass_kg": ("kg", "mass of the gearbox (the vehicle's mass budget)"),
    "no_load_speed_rad_s": ("rad/s", "motor-shaft no-load speed at voltage_V"),
    "no_load_speed_rpm": ("1", "motor-shaft no-load speed at voltage_V in rpm"),
    "no_load_current_A": ("A", "no-load current at voltage_V"),
    "stall_torque_Nm": ("N*m", "motor-shaft stall torque at voltage_V"),
    "stall_current_A": ("A", "stall current at voltage_V"),
}
_TEXT_KEYS = ("name", "notes")

_ELECTRICAL = tuple(f.name for f in fields(MotorGearbox) if f.name != "name")
_OPTIONAL = ("battery_resistance_ohm", "current_limit_A")
_SPEED = ("no_load_speed_rad_s", "no_load_speed_rpm")
#: Keys only the electrical form has (R_m is also a datasheet key).
_ELECTRICAL_ONLY = ("torque_constant_Nm_per_A", "back_emf_constant_V_s_per_rad", "motor_friction_Nms_per_rad")
_CATALOGUE = ("voltage_V", "no_load_current_A", "stall_torque_Nm", "stall_current_A", "gear_ratio",
              "intermediate_ratio", "motor_inertia_kg_m2", "intermediate_inertia_kg_m2", "shaft_inertia_kg_m2",
              "intermediate_friction_Nms_per_rad", "shaft_friction_Nms_per_rad", "motor_mass_kg", "gearbox_mass_kg")

#: What the datasheet form takes for every key it does not give: the KP-00 preset's gearbox,
#: inertias, frictions and masses (``data/motors.toml``), and its no-load current as a share of
#: the stall current (3.9 %; with none, the efficiency would peak at no load, at zero power).
DATASHEET_DEFAULTS: dict[str, tuple[Any, str]] = {
    "no_load_current_A": (None, "0.039 x the stall current V / R_m (the KP-00's share)"),
    "intermediate_ratio": (None, "sqrt(gear_ratio): two equal spur stages"),
    "motor_inertia_kg_m2": (5.0e-9, "the KP-00's rotor"),
    "intermediate_inertia_kg_m2": (2.0e-9, "the KP-00's intermediate gear"),
    "shaft_inertia_kg_m2": (1.0e-8, "the KP-00's crank shaft and gear"),
    "intermediate_friction_Nms_per_rad": (5.611331e-07, "the KP-00's gearbox"),
    "shaft_friction_Nms_per_rad": (1.402833e-05, "the KP-00's gearbox"),
    "gearbox_mass_kg": (0.003, "the KP-00's two-stage gearbox"),
}
_NO_LOAD_CURRENT_SHARE = 0.039
#: Stall current and V / R of a datasheet agree to this (rounding, a hot winding).
_STALL_CURRENT_TOLERANCE = 0.1


def motor_form(table: dict) -> str:
    """``"electrical"``, ``"catalogue"`` or ``"datasheet"``: the form a motor table is in."""
    keys = set(table)
    if keys & set(_ELECTRICAL_ONLY):
        return "electrical"
    if "resistance_ohm" in keys and keys & (set(_SPEED) | {"stall_torque_Nm", "stall_current_A"}):
        return "datasheet"
    if keys & (set(_SPEED) | {"no_load_current_A", "stall_torque_Nm", "stall_current_A"}):
        return "catalogue"
    return "electrical"


def _allowed(form: str) -> tuple[str, ...]:
    if form == "electrical":
        return _ELECTRICAL
    if form == "catalogue":
        return _CATALOGUE + _SPEED + _OPTIONAL
    return ("voltage_V", "resistance_ohm", "stall_torque_Nm", "stall_current_A", "gear_ratio", "motor_mass_kg",
            *_SPEED, *DATASHEET_DEFAULTS, *_OPTIONAL)


def _required(form: str) -> list[str]:
    if form == "electrical":
        return [k for k in _ELECTRICAL if k not in _OPTIONAL]
    if form == "catalogue":
        return list(_CATALOGUE)
    return ["voltage_V", "resistance_ohm", "gear_ratio", "motor_mass_kg"]


def _value(key: str, value, problems: list[str]):
    from flapmech.units import to_si

    if key in _TEXT_KEYS:
        if not isinstance(value, str):
            problems.append(f"{key} must be a string, got {value!r}")
        return value
    quoted_number = False
    if isinstance(value, str):
        try:
            float(value)
            quoted_number = True  # a number in quotes: the unit it was meant in is unknown
        except ValueError:
            pass
    if quoted_number or isinstance(value, bool) or not isinstance(value, (int, float, str)):
        problems.append(f"{key} must be a number in {KEYS[key][0]} or a string with units, got {value!r}")
        return None
    try:
        return to_si(value, KEYS[key][0])
    except InputError as err:
        problems.append(f"{key}: {err.message}")
        return None


def motor_from_table(table: dict[str, Any], source: str, default_name: str) -> MotorGearbox:
    """A ``MotorGearbox`` from a motor file's table in any of the three forms (module docstring).

    Raises
    ------
    InputError
        One line naming ``source`` and every missing, unknown or bad key at once.
    """
    form = motor_form(table)
    allowed = set(_allowed(form)) | set(_TEXT_KEYS)
    problems: list[str] = []
    unknown = sorted(k for k in table if k not in allowed)
    if unknown:
        mixed = [k for k in unknown if k in KEYS]
        what = (f"{', '.join(unknown)} {'is' if len(unknown) == 1 else 'are'} not "
                f"{'keys' if not mixed else 'keys of the ' + form + ' form'}")
        problems.append(f"{what} (allowed: {', '.join(sorted(allowed))})")
    missing = [k for k in _required(form) if k not in table]
    if form != "electrical" and not set(table) & set(_SPEED):
        missing.append("no_load_speed_rpm (or no_load_speed_rad_s)")
    if form == "datasheet" and not set(table) & {"stall_torque_Nm", "stall_current_A"}:
        missing.append("stall_torque_Nm (or stall_current_A)")
    if missing:
        problems.append(f"missing {', '.join(missing)}")
    if set(_SPEED) <= set(table):
        problems.append("give no_load_speed_rad_s or no_load_speed_rpm, not both")
    values = {k: _value(k, v, problems) for k, v in table.items() if k in allowed}
    if problems:
        raise InputError(f"{form}-form motor file: {'; '.join(problems)}", source=source)
    values.pop("notes", None)
    values.setdefault("name", default_name)
    if "no_load_speed_rpm" in values:
        values["no_load_speed_rad_s"] = values.pop("no_load_speed_rpm") * TWO_PI / 60.0
    try:
        if form == "electrical":
            return MotorGearbox(**values)
        if form == "catalogue":
            return MotorGearbox.from_catalogue(**values)
        return from_datasheet(**values)
    except InputError as err:
        raise InputError(str(err), source=source) from None


def from_datasheet(*, voltage_V: float, no_load_speed_rad_s: float, resistance_ohm: float, gear_ratio: float,
                   motor_mass_kg: float, stall_torque_Nm: float | None = None, stall_current_A: float | None = None,
                   name: str = "motor", **rest) -> MotorGearbox:
    """A motor from its datasheet; every key not given takes its ``DATASHEET_DEFAULTS`` value.

    K_b = (V - R_m I_nl) / w_nl (Eq. 28 at no load); K_m = tau_stall R_m / V from the stall
    torque, or K_m = K_b (an ideal SI motor) when only the stall current is given, which must
    then agree with V / R_m to 10 %; B_m = K_m I_nl / w_nl.
    """
    from flapmech.actuator.motor.torque_speed import in_range

    v = in_range(voltage_V, "voltage_V", 0.0, lo_open=True, unit="V")
    r = in_range(resistance_ohm, "resistance_ohm", 0.0, lo_open=True, unit="ohm")
    w_nl = in_range(no_load_speed_rad_s, "no_load_speed_rad_s", 0.0, lo_open=True, unit="rad/s")
    given = {k: rest.pop(k) for k in list(rest) if k in DATASHEET_DEFAULTS}
    opts = {k: given.get(k, d) for k, (d, _) in DATASHEET_DEFAULTS.items()}
    if opts["intermediate_ratio"] is None:
        opts["intermediate_ratio"] = math.sqrt(gear_ratio) if gear_ratio > 0 else gear_ratio
    i_nl = opts.pop("no_load_current_A")
    i_nl = in_range(_NO_LOAD_CURRENT_SHARE * v / r if i_nl is None else i_nl, "no_load_current_A", 0.0, v / r,
                    hi_open=True, unit="A")
    if stall_current_A is not None:
        i_s = in_range(stall_current_A, "stall_current_A", 0.0, lo_open=True, unit="A")
        if abs(i_s * r / v - 1.0) > _STALL_CURRENT_TOLERANCE:
            raise InputError(f"{i_s:g} A is not voltage_V / resistance_ohm = {v / r:.4g} A (within 10 %); "
                             "check the units or give stall_torque_Nm instead", key="stall_current_A")
    kb = (v - r * i_nl) / w_nl  # Eq. (28) at no load
    if stall_torque_Nm is not None:
        km = in_range(stall_torque_Nm, "stall_torque_Nm", 0.0, lo_open=True, unit="N m") * r / v
    else:
        km = kb
    return MotorGearbox(
        voltage_V=v, resistance_ohm=r, torque_constant_Nm_per_A=km, back_emf_constant_V_s_per_rad=kb,
        gear_ratio=gear_ratio, motor_friction_Nms_per_rad=km * i_nl / w_nl, motor_mass_kg=motor_mass_kg,
        name=name, **opts, **rest)


def tidy_number(value: float) -> str:
    """``value`` as TOML: the shortest repr that reads back exactly, at most 12 significant digits
    (a value computed in floating point, 0.30000000000000004, is written 0.3)."""
    if float(value).is_integer() and abs(value) < 1e15:
        return f"{float(value):.1f}"
    text = repr(float(value))
    mantissa = text.split("e")[0].lstrip("-").replace(".", "").lstrip("0")
    return text if len(mantissa) <= 12 else f"{value:.12g}"


def motor_toml(motor: MotorGearbox, *, key: str | None = None, notes: str | None = None) -> str:
    """``motor`` in the electrical form: every key with a comment giving its unit and meaning.

    ``key``: write it as the ``[key]`` table of ``motors.toml`` instead of top-level keys.
    """
    lines = [] if key is None else [f"[{key}]"]
    lines.append(f"name = {_string(motor.name)}")
    if notes:
        lines.append(f'notes = """{notes}"""')
    width = max(len(k) for k in _ELECTRICAL) + 3 + 14
    for f in fields(motor):
        if f.name == "name":
            continue
        value = getattr(motor, f.name)
        unit, meaning = KEYS[f.name]
        if math.isinf(value):
            lines.append(f"# {f.name} = ...".ljust(width) + f"  # {unit}: {meaning}")
            continue
        unit_text = "" if unit == "1" else f"{unit.replace('**', '^').replace('*', ' ')}: "
        lines.append(f"{f.name} = {tidy_number(value)}".ljust(width) + f"  # {unit_text}{meaning}")
    return "\n".join(lines) + "\n"


def datasheet_toml(motor: MotorGearbox) -> str:
    """A datasheet-form template for ``motor``: the six keys a user fills in, and every default
    the form takes, commented out with its value and why."""
    cat = motor.catalogue()
    rpm = cat["no_load_speed_rad_s"] * 60.0 / TWO_PI
    rows = [
        ("voltage_V", motor.voltage_V, "V: the datasheet's nominal voltage"),
        ("no_load_speed_rpm", rpm, "rpm at voltage_V (or no_load_speed_rad_s)"),
        ("resistance_ohm", motor.resistance_ohm, "ohm: terminal resistance"),
        ("stall_torque_Nm", cat["stall_torque_Nm"], "N m at voltage_V (or stall_current_A)"),
        ("motor_mass_kg", motor.motor_mass_kg, "kg (or a string with units, \"5 g\")"),
        ("gear_ratio", motor.gear_ratio, "total reduction: motor speed / crank speed"),
    ]
    lines = [f"name = {_string(motor.name)}"]
    lines += [f"{k} = {tidy_number(float(f'{v:.6g}'))}".ljust(40) + f"  # {c}" for k, v, c in rows]
    lines.append("# Defaults of every other key (uncomment to set):")
    for k, (d, why) in DATASHEET_DEFAULTS.items():
        shown = {"intermediate_ratio": "sqrt(gear_ratio)", "no_load_current_A": "0.039 V / R_m"}.get(k) \
            if d is None else tidy_number(d)
        lines.append(f"# {k} = {shown}".ljust(40) + f"  # {why}")
    return "\n".join(lines) + "\n"


def _string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
