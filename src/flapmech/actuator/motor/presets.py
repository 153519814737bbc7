"""Motor presets and motor files: the fit behind the ``kp00`` preset, and loading a motor by name or path.

The ``kp00`` preset in ``flapmech/actuator/data/motors.toml`` is fitted to the operating points the
paper reads off Fig. 9 by :func:`fit_to_operating_points` with the inputs in ``KP00_FIT_INPUTS``;
``python -m flapmech.actuator.motor`` prints the preset again. :func:`load_motor` reads a preset or
a TOML file in electrical, catalogue or datasheet form; bad files raise a one-line ``InputError`` naming the
file and the key.
"""

from __future__ import annotations

import math
import tomllib
from copy import copy
from dataclasses import fields
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from flapmech.actuator.motor.model import MotorGearbox
from flapmech.actuator.motor.motor_file import motor_from_table
from flapmech.actuator.motor.torque_speed import TWO_PI, in_range
from flapmech.errors import InputError


def fit_to_operating_points(
    *,
    voltage_V: float,
    peak_power_W: float,
    peak_power_crank_hz: float,
    peak_efficiency_crank_hz: float,
    frictionless_peak_power_W: float,
    gear_ratio: float,
    intermediate_ratio: float,
    shaft_friction_fraction: float = 0.5,
    motor_inertia_kg_m2: float,
    intermediate_inertia_kg_m2: float,
    shaft_inertia_kg_m2: float,
    motor_mass_kg: float,
    gearbox_mass_kg: float,
    name: str = "fitted",
) -> MotorGearbox:
    """Motor-gearbox parameters that reproduce given operating points exactly (K_m = K_b).

    Derivation (w: crank speed in rad/s, tau_l = a - b w, Eq. 29):

    1. Peak power P* at w* = a / (2 b) with P* = a^2 / (4 b): a = 2 P* / w*, b = P* / w*^2,
       no-load speed w_0 = 2 w*.
    2. Peak efficiency at w_eta = w_0 / (1 + s) with s = sqrt(B_1 / b) (see
       ``operating_points``): s = w_0 / w_eta - 1, so B_1 = s^2 b and the electrical damping
       b_e = n^2 K_m K_b / R = (1 - s^2) b.
    3. Peak power without transmission friction P0* = a^2 / (4 b0) with
       b0 = b_e + n^2 B_m: n^2 B_m = a^2 / (4 P0*) - b_e, and the transmission share
       n_i^2 B_i + B_s = b - b0.
    4. With K_m = K_b = K (SI, ideal motor): n K = b_e V / a and R = b_e V^2 / a^2, so R is
       fixed by the curves and only K depends on the chosen gear ratio n.
    5. The transmission friction is split as B_s = f (b - b0), B_i = (1 - f)(b - b0) / n_i^2
       with f = ``shaft_friction_fraction``; the curves depend only on the sum.

    The crank-side curves determine a, b, b0 and V / (n K_b) only: n (and with it K_m, K_b,
    B_m), n_i, the friction split and the inertias are choices, not fits.

    Raises
    ------
    InputError
        If the operating points are inconsistent: peak_efficiency_crank_hz must lie in
        (peak_power_crank_hz, 2 peak_power_crank_hz), and frictionless_peak_power_W in
        [peak_power_W, peak_power_W / (1 - s^2)].
    """
    v = in_range(voltage_V, "voltage_V", 0.0, lo_open=True, unit="V")
    p_star = in_range(peak_power_W, "peak_power_W", 0.0, lo_open=True, unit="W")
    f_p = in_range(peak_power_crank_hz, "peak_power_crank_hz", 0.0, lo_open=True, unit="Hz")
    f_eta = in_range(peak_efficiency_crank_hz, "peak_efficiency_crank_hz", f_p, 2.0 * f_p,
                        lo_open=True, hi_open=True, unit="Hz")
    n = in_range(gear_ratio, "gear_ratio", 0.0, lo_open=True)
    ni = in_range(intermediate_ratio, "intermediate_ratio", 0.0, lo_open=True)
    frac = in_range(shaft_friction_fraction, "shaft_friction_fraction", 0.0, 1.0)
    w_star = TWO_PI * f_p
    a = 2.0 * p_star / w_star
    b = p_star / w_star**2
    w0 = 2.0 * w_star
    s = w0 / (TWO_PI * f_eta) - 1.0
    b_elec = (1.0 - s * s) * b
    p0 = in_range(frictionless_peak_power_W, "frictionless_peak_power_W", p_star, p_star / (1.0 - s * s), unit="W")
    b0 = a * a / (4.0 * p0)
    k = b_elec * v / (a * n)
    r = b_elec * v * v / (a * a)
    b_m = max(b0 - b_elec, 0.0) / n**2  # max(): rounding at the upper bound of p0
    b_trans = max(b - b0, 0.0)
    return MotorGearbox(
        voltage_V=v, resistance_ohm=r, torque_constant_Nm_per_A=k, back_emf_constant_V_s_per_rad=k,
        gear_ratio=n, intermediate_ratio=ni,
        motor_inertia_kg_m2=motor_inertia_kg_m2, intermediate_inertia_kg_m2=intermediate_inertia_kg_m2,
        shaft_inertia_kg_m2=shaft_inertia_kg_m2,
        motor_friction_Nms_per_rad=b_m,
        intermediate_friction_Nms_per_rad=(1.0 - frac) * b_trans / ni**2,
        shaft_friction_Nms_per_rad=frac * b_trans,
        motor_mass_kg=motor_mass_kg, gearbox_mass_kg=gearbox_mass_kg, name=name,
    )


#: Inputs that produced the ``kp00`` preset. Operating points: paper Sec. IV / Fig. 9 (3.3 V,
#: 1.5 W at 9.2 Hz, efficiency peak at 14.0 Hz, about 1.6 W with B_i = B_s = 0) and Sec. IV-A
#: (motor 5 g, gearbox 3 g). Not in the paper, chosen: n = 25 as two 5:1 spur stages (n_i = 5),
#: which puts the motor's no-load speed at 29,400 rpm and stall torque at 2.1 mN m at 3.3 V, in
#: the usual range of 6-8 mm coreless micro motors; transmission friction split evenly between
#: the two shafts (at the crank); rotor 5e-9 kg m^2 (about 1 g cup rotor at 2.5 mm radius).
KP00_FIT_INPUTS: dict[str, Any] = {
    "voltage_V": 3.3,
    "peak_power_W": 1.5,
    "peak_power_crank_hz": 9.2,
    "peak_efficiency_crank_hz": 14.0,
    "frictionless_peak_power_W": 1.6,
    "gear_ratio": 25.0,
    "intermediate_ratio": 5.0,
    "shaft_friction_fraction": 0.5,
    "motor_inertia_kg_m2": 5.0e-9,
    "intermediate_inertia_kg_m2": 2.0e-9,
    "shaft_inertia_kg_m2": 1.0e-8,
    "motor_mass_kg": 0.005,
    "gearbox_mass_kg": 0.003,
    "name": "KP-00 (fitted to Fig. 9)",
}


# --------------------------------------------------------------------------------------------
# Motor files
# --------------------------------------------------------------------------------------------

@lru_cache(maxsize=1)
def _presets_file():
    """``flapmech/actuator/data/motors.toml``, found once (it is read again at every use)."""
    return resources.files("flapmech.actuator").joinpath("data/motors.toml")


@lru_cache(maxsize=4)
def _parsed_presets(text: str) -> dict[str, Any]:
    """The presets' table of ``motors.toml``'s text, parsed once per content (read here, never handed out)."""
    return tomllib.loads(text)


def _presets_text() -> str:
    return _presets_file().read_text(encoding="utf-8")


def _presets_table() -> dict[str, Any]:
    """The presets' table of ``motors.toml``, a new dict."""
    return tomllib.loads(_presets_text())


def motor_presets() -> list[str]:
    """Names of the motor presets shipped in ``flapmech/actuator/data/motors.toml``."""
    return sorted(_parsed_presets(_presets_text()))


@lru_cache(maxsize=32)
def _motor_of(text: str, source: str, preset: str | None, default_name: str) -> MotorGearbox:
    """The motor of a file's ``text`` (its ``[preset]`` table of the presets' file, or the top level of a
    motor file), read from ``source``: parsed and checked once per path and content (a vehicle asks
    for its motor several times a solve). Immutable; :func:`load_motor` hands out copies."""
    from flapmech.files import toml_table

    table = _parsed_presets(text)[preset] if preset is not None else toml_table(text, source, "a motor TOML file")
    return motor_from_table(table, source, default_name)


def load_motor(name_or_path: str | Path) -> MotorGearbox:
    """A ``MotorGearbox`` from a preset name (see ``motor_presets``) or a TOML file.

    A file holds one motor as top-level keys, in the electrical, catalogue or datasheet form
    (:mod:`flapmech.actuator.motor.motor_file`; ``flapmech motor export`` writes one).
    ``battery_resistance_ohm``, ``current_limit_A``, ``name`` and a free-text ``notes`` are
    optional. Unknown keys, missing keys and bad values raise one ``InputError`` naming the
    file and every such key. The file is read at every call (a changed file gives its new motor);
    each call returns a new object.
    """
    text_name = str(name_or_path)
    presets_text = _presets_text()
    presets = _parsed_presets(presets_text)
    looks_like_path = isinstance(name_or_path, Path) or text_name.endswith(".toml") or "/" in text_name
    if not looks_like_path and text_name.lower() in presets:
        key = text_name.lower()
        return copy(_motor_of(presets_text, f"motors.toml[{key}]", key, key))
    from flapmech.files import read_text

    path = Path(name_or_path)
    if not path.exists() and not looks_like_path:
        raise InputError(f"unknown motor preset {text_name!r}; presets: {', '.join(sorted(presets))}, "
                         "or give a path to a .toml file", key="motor")
    return copy(_motor_of(read_text(path, "a motor TOML file"), str(path), None, path.stem))


def preset_toml(motor: MotorGearbox, key: str) -> str:
    """A ``[key]`` table of ``motors.toml`` in the electrical form."""
    lines = [f"[{key}]"]
    for f in fields(motor):
        value = getattr(motor, f.name)
        if isinstance(value, str):
            lines.append(f'{f.name} = "{value}"')
        elif math.isinf(value):
            continue  # default current limit
        else:
            lines.append(f"{f.name} = {value:.7g}")
    return "\n".join(lines)
