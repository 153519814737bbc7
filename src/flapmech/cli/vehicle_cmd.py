"""``flapmech vehicle show|export|validate``: the vehicle file (wing design plus drive train)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from flapmech.cli.app import _note_partial, all_keys, app, emit_json

vehicle_app = typer.Typer(help="Show, export or validate a vehicle file: a wing design plus its motor, supply, "
                               "flywheel, double four-bar, start-up, motor driver and battery.", no_args_is_help=True)
app.add_typer(vehicle_app, name="vehicle")

VEHICLE_ARG = typer.Argument(None, help="Vehicle TOML file (a design file is a vehicle with the default drive "
                                        "train). Default: the embedded default vehicle.", show_default=False)


def resolve_vehicle(path):
    """The vehicle at ``path`` (a note on stderr when the file leaves keys to the defaults), or the
    embedded default vehicle when ``path`` is None."""
    from flapmech.vehicle import default_vehicle, load_vehicle

    if path is None:
        return default_vehicle()
    v = load_vehicle(path)
    _note_partial(v, path, "vehicle", "vehicle show")
    return v


#: (SI unit, unit shown) of the derived quantities (:func:`_derived`) in the table.
_DERIVED_UNITS = {"voltage_V": ("V", "V"), "total_resistance_ohm": ("ohm", "ohm"),
                  "motor_gearbox_mass_kg": ("kg", "g"), "flywheel_inertia_kg_m2": ("kg*m**2", "kg*m**2"),
                  "flywheel_mass_kg": ("kg", "g"), "crank_inertia_kg_m2": ("kg*m**2", "kg*m**2"),
                  "linkage_amplitude_deg": ("deg", "deg"), "linkage_symmetry_error_deg": ("deg", "deg"),
                  "transmission_angle_min_deg": ("deg", "deg"), "transmission_angle_max_deg": ("deg", "deg")}


def _derived(v) -> dict:
    """What a vehicle's parts come to (SI; angles in deg where the key says so)."""
    _, motor, linkage, fw = v.parts()
    lo, hi = linkage.transmission_angle_range_rad
    return {
        "motor": motor.name,
        "gear_ratio": motor.gear_ratio,
        "voltage_V": motor.voltage_V,
        "total_resistance_ohm": motor.total_resistance_ohm,
        "motor_gearbox_mass_kg": motor.mass_kg,
        "flywheel_inertia_kg_m2": fw,
        "flywheel_mass_kg": v.flywheel_mass_kg,
        "crank_inertia_kg_m2": motor.crank_inertia_with_flywheel_kg_m2(fw),  # Eq. (26)
        "linkage_amplitude_deg": math.degrees(linkage.amplitude_rad),
        "linkage_harmonic_distortion": linkage.harmonic_distortion,
        "linkage_symmetry_error_deg": linkage.symmetry_error_deg,
        "linkage_pairing": linkage.pairing,
        "transmission_angle_min_deg": math.degrees(lo),
        "transmission_angle_max_deg": math.degrees(hi),
    }


def built_weight_N(vehicle, steady, mission=None) -> float:
    """The vehicle's weight (N) as built: :func:`flapmech.report.codesign.vehicle_mass_budget` (the
    parts sized for ``steady``, the mission's motor, gearbox and control, the flywheel) with its
    battery line the vehicle's ``[battery]`` cell instead of the mission's."""
    return built_budget(vehicle, steady, mission).weight_N(vehicle.environment.gravity_m_s2)


def built_budget(vehicle, steady, mission=None):
    """The :class:`~flapmech.build.mass.MassBudget` of :func:`built_weight_N`."""
    from flapmech.build.mass import MassBudget, MassItem
    from flapmech.report.codesign import vehicle_mass_budget

    budget, _ = vehicle_mass_budget(vehicle, steady, mission)
    cell = MassItem("battery", vehicle.battery.name, 1, vehicle.battery.mass_kg, "vehicle")
    return MassBudget(budget.name, tuple(cell if i.part == "battery" else i for i in budget.items))


def verdict_line(lift_N: float, weight_N: float, converged: bool, stable: bool) -> str:
    """"flies: lift 1.29 x weight", or "does not fly: ..." with the reason."""
    ratio = lift_N / weight_N
    if not converged:
        return "does not fly: no periodic operating point"
    if not stable:
        return f"does not fly: the operating point is unstable (lift {ratio:.3g} x weight)"
    if ratio <= 1.0:
        return f"does not fly: lift {ratio:.3g} x weight"
    return f"flies: lift {ratio:.3g} x weight"


def does_it_fly(v) -> dict:
    """Whether the vehicle leaves the ground (SI): switched on by its ``[startup]`` on a full cell at
    full throttle (one drive-train solve), its built mass budget sized for that operating point
    (every part, the flywheel and the ``[battery]`` cell included: :func:`built_budget`),
    the total lift over the weight and the verdict line."""
    from flapmech.errors import ConvergenceError
    from flapmech.solvers.drivetrain import drivetrain_steady_state, vehicle_start
    from flapmech.vehicle import vehicle_at

    start = vehicle_start(v, 1.0)
    out = dict(state_of_charge=1.0, throttle=1.0, startup=dict(mode=v.startup.mode, ramp_s=v.startup.ramp_s),
               mass_budget=None, vehicle_weight_N=math.nan, mean_crank_speed_hz=math.nan, total_lift_N=math.nan,
               lift_to_weight=math.nan, converged=False, stable=False, flies=False)
    try:
        steady = drivetrain_steady_state(vehicle_at(v, 1.0, 1.0), start=start)
    except ConvergenceError as err:
        return dict(out, verdict=f"does not fly: the crank does not turn ({err})")
    out.update(mean_crank_speed_hz=steady.mean_crank_speed_hz, total_lift_N=steady.total_lift_N,
               converged=bool(steady.converged), stable=bool(steady.stable))
    if steady.converged:
        budget = built_budget(v, steady)
        weight = budget.weight_N(v.environment.gravity_m_s2)
        out.update(mass_budget=[dict(part=i.part, material=i.material, mass_kg=i.mass_kg) for i in budget.items],
                   vehicle_weight_N=weight, lift_to_weight=steady.total_lift_N / weight,
                   flies=bool(steady.total_lift_N > weight and steady.stable))
    out["verdict"] = verdict_line(steady.total_lift_N, out["vehicle_weight_N"], out["converged"], out["stable"])
    return out


def _shown(key: str, val, meta=None) -> str:
    """A value as the table prints it: in its file unit (mm, deg, g, ...), the cell's table and its
    sources in brief."""
    from flapmech.cli.model_cmd import _with_unit
    from flapmech.spec import to_display

    if key == "battery.ocv_table":
        return f"{len(val)} points, {val[0][1]:.6g} V empty to {val[-1][1]:.6g} V full"
    if key == "battery.source" and len(val) > 40:
        return val[:37].rstrip() + "..."
    if meta is None or not isinstance(val, float):
        return f"{val:.6g}" if isinstance(val, float) else str(val)
    return _with_unit(val, meta, to_display)


def _field_meta(obj, name: str):
    from dataclasses import fields

    return next(f.metadata for f in fields(obj) if f.name == name)


@vehicle_app.command("show")
def vehicle_show(vehicle: Optional[Path] = VEHICLE_ARG,
                 json_out: bool = typer.Option(False, "--json", help=(
                     "Print the vehicle (SI), keys_from_file (the keys the file gave; null for the embedded "
                     "default), what its parts come to (motor, flywheel, linkage) and does_it_fly (switched on "
                     "by its [startup] on a full cell: mass_budget, vehicle_weight_N, total_lift_N, "
                     "lift_to_weight, flies, verdict) as JSON."))):
    """Print a vehicle's keys in their file units (marking those the file gave), its motor, flywheel and
    linkage as built, its built weight and whether it flies on a full cell."""
    from flapmech.cli.app import compile_notice
    from flapmech.solvers.drivetrain.envelope import GF_N

    v = resolve_vehicle(vehicle)
    derived = _derived(v)
    given = v.keys_from_file
    compile_notice()
    flight = does_it_fly(v)
    if json_out:
        emit_json(dict(name=v.name, vehicle=v.to_dict(), keys_from_file=None if given is None else sorted(given),
                       derived=derived, does_it_fly=flight))
        return
    from rich.console import Console
    from rich.table import Table

    tab = Table(title=f"vehicle {v.name}" + ("" if given is None else f" ({vehicle})"))
    tab.add_column("key (vehicle export says what each means)")
    tab.add_column("value", justify="right")
    tab.add_column("from")
    for key in all_keys(v):
        sec, name = key.split(".")
        part = getattr(v, sec)
        val = getattr(part, name)
        src = "embedded default" if given is None else ("file" if key in given else "default")
        tab.add_row(key, _shown(key, val, _field_meta(part, name)), src)
    for k, val in derived.items():
        unit = _DERIVED_UNITS.get(k)
        meta = None if unit is None else {"unit": unit[0], "toml_unit": unit[1]}
        tab.add_row(k, _shown(k, val, meta), "derived")
    mode = v.startup.mode + ("" if v.startup.mode == "rest" else f" over {v.startup.ramp_s:g} s")
    src = f"switched on ({mode}) on a full cell"
    for item in flight["mass_budget"] or ():
        tab.add_row(f"mass: {item['part']}", f"{1e3 * item['mass_kg']:.4g} g", "built")
    w = flight["vehicle_weight_N"]
    tab.add_row("built weight", f"{w:.4g} N = {w / GF_N:.4g} gf", "built")
    tab.add_row("total lift", f"{flight['total_lift_N']:.4g} N = {flight['total_lift_N'] / GF_N:.4g} gf "
                f"at {flight['mean_crank_speed_hz']:.4g} Hz", src)
    tab.add_row("lift / weight", f"{flight['lift_to_weight']:.3g}", src)
    console = Console()
    console.print(tab)
    console.print(f"{v.name}: {flight['verdict']} ({src})", soft_wrap=True)


@vehicle_app.command("export")
def vehicle_export(vehicle: Optional[Path] = VEHICLE_ARG,
                   out: Optional[Path] = typer.Option(None, "--out", help="Write here instead of stdout.")):
    """Write a vehicle as TOML (every key, with units), e.g. the embedded default to start from."""
    from flapmech.files import check_output_file, write_text
    from flapmech.vehicle import vehicle_to_toml

    if out is not None:
        check_output_file(out, "--out", (".toml",), "vehicle file")
    text = vehicle_to_toml(resolve_vehicle(vehicle))
    if out is None:
        typer.echo(text, nl=False)
    else:
        write_text(out, text, "--out")


@vehicle_app.command("validate")
def vehicle_validate(vehicle: Path = typer.Argument(..., help="Vehicle TOML file to check.")):
    """Check a vehicle file (its motor and linkage built); exit status 0 if valid, 2 with a one-line reason if not."""
    v = resolve_vehicle(vehicle)
    v.parts()
    typer.echo(f"{vehicle}: valid vehicle '{v.name}'")
