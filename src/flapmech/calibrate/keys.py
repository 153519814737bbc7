"""The keys a calibration fits: dotted design or vehicle keys, their start values, ranges and changes.

A design's keys are its sections' (:func:`flapmech.design.field_metadata`); a vehicle adds its
drive train's (:data:`flapmech.vehicle.SECTIONS`). A drive-train key left unset in the file is
the built motor's value (the motor's own constants behind ``[motor]``, its voltage and battery
resistance behind ``[supply]``): fitting it starts there and the calibrated file sets it.
"""

from __future__ import annotations

import numpy as np

from flapmech.design import SECTIONS as DESIGN_SECTIONS
from flapmech.design import field_metadata
from flapmech.errors import InputError
from flapmech.spec import TEXT
from flapmech.vehicle import SECTIONS as VEHICLE_SECTIONS
from flapmech.vehicle import Vehicle

#: Drive-train keys whose unset value is a field of the built motor (``Vehicle.motor_gearbox()``).
MOTOR_FIELD = {"supply.voltage_V": "voltage_V", "supply.series_resistance_ohm": "battery_resistance_ohm",
               **{f"motor.{k}": k for k in ("gear_ratio", "resistance_ohm", "torque_constant_Nm_per_A",
                                            "back_emf_constant_V_s_per_rad", "motor_friction_Nms_per_rad",
                                            "intermediate_friction_Nms_per_rad", "shaft_friction_Nms_per_rad")}}

#: The key each row of a vehicle's bench measurements sets (its supply_voltage_V column).
SUPPLY_KEY = "supply.voltage_V"


def key_metadata(key: str, document=None):
    """The :func:`flapmech.spec.spec` metadata of a dotted key of ``document`` (a design, or a
    vehicle: then its drive-train sections' keys too). InputError keyed ``key`` otherwise."""
    sec = key.split(".")[0]
    if isinstance(document, Vehicle) and sec in VEHICLE_SECTIONS and sec not in DESIGN_SECTIONS:
        parts = key.split(".")
        by_name = {f.name: f for f in VEHICLE_SECTIONS[sec].__dataclass_fields__.values()}
        if len(parts) != 2 or parts[1] not in by_name:
            raise InputError(f"unknown key; allowed keys in [{sec}]: {', '.join(sorted(by_name))}", key=key)
        return by_name[parts[1]].metadata
    if sec in VEHICLE_SECTIONS and sec not in DESIGN_SECTIONS:
        raise InputError(f"[{sec}] is a vehicle's drive train; this design has none: give a vehicle file", key=key)
    return field_metadata(key)


def is_drive_train_key(key: str) -> bool:
    """Whether ``key`` is in a vehicle's drive-train sections (the wing's steady state does not use it)."""
    sec = key.split(".")[0]
    return sec in VEHICLE_SECTIONS and sec not in DESIGN_SECTIONS


def fit_keys(keys, design=None) -> tuple[str, ...]:
    """Validated dotted keys to fit: numeric, not integer, given once, set (or a motor's constant).
    Raises InputError keyed ``--fit``."""
    keys = tuple(k.strip() for k in keys)
    if not keys or any(not k for k in keys):
        raise InputError("needs one or more dotted design keys, e.g. springs.K_f1_Nm_per_rad", key="--fit")
    seen = set()
    for k in keys:
        try:
            m = key_metadata(k, design)
        except InputError as err:
            raise InputError(f"{k}: {err.message}", key="--fit") from None
        if m.get("choices") or m.get("integer") or m.get("unit") == TEXT:
            raise InputError(f"{k} is not a continuous number; only numeric keys with a unit are fitted",
                             key="--fit")
        if k in seen:
            raise InputError(f"{k} is given twice", key="--fit")
        if k == SUPPLY_KEY:
            raise InputError(f"{k} is each measured row's supply_voltage_V, not a parameter to fit", key="--fit")
        if design is not None and start_value(design, k) is None:
            raise InputError(f"{k} is not set in this design (its mass model does not use it)", key="--fit")
        seen.add(k)
    return keys


def start_value(document, key: str):
    """The value of ``key`` in ``document`` (SI); a drive-train key left unset is the built motor's."""
    sec, name = key.split(".")
    v = getattr(getattr(document, sec), name)
    if v is None and isinstance(document, Vehicle) and key in MOTOR_FIELD:
        v = getattr(document.motor_gearbox(), MOTOR_FIELD[key])
    return v


def with_values(design, keys, values):
    """``design`` (or a vehicle) with the dotted ``keys`` set to ``values`` (SI), validated."""
    changes: dict = {}
    for k, v in zip(keys, values):
        sec, name = k.split(".")
        changes.setdefault(sec, {})[name] = float(v)
    return design.replace(**changes)


def bounds(keys, start, scale, document=None):
    """(lower, upper) arrays of the scaled keys ``value / scale`` from the keys' allowed ranges (an
    open end moved inside by 1e-9 of the start)."""
    lo, hi = [], []
    for k, v0, s in zip(keys, start, scale):
        m = key_metadata(k, document)
        a = -np.inf if m["lo"] is None else m["lo"] / s
        b = np.inf if m["hi"] is None else m["hi"] / s
        if m["lo_open"]:
            a = np.nextafter(a, np.inf) + 1e-9 * abs(v0 / s)
        if m["hi_open"]:
            b = np.nextafter(b, -np.inf) - 1e-9 * abs(v0 / s)
        lo.append(a)
        hi.append(b)
    return np.array(lo), np.array(hi)
