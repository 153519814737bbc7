"""``flapmech drivetrain``: the coupled motor, crank, linkage and wings in periodic steady state."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import math
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json
from flapmech.cli.options import quantity
from flapmech.errors import ConvergenceError, InputError, check_range


def _parse_inertia(text: str) -> float:
    """A flywheel inertia in kg m^2 from a bare number or a string with units (``"2 g*cm**2"``)."""
    try:
        value = float(text)
    except ValueError:
        from flapmech.units import to_si

        value = to_si(text, "kg*m**2", key="--flywheel")
    return check_range(value, "--flywheel", 0.0, 1e3, unit="kg m^2")


_HELP = (
    "Periodic steady state of the coupled drive train: motor electrics (Eq. 28), crank inertia and "
    "friction (Eqs. 25-27), the double four-bar's real kinematics and both wings loading the crank.\n\n"
    "Speeds are crank speeds in Hz (revolutions/s); powers are cycle means in W; the ripple is a fraction "
    "of the mean speed. The crank drives the default 30 deg double four-bar (see `flapmech linkage`); "
    "the comparison is with the paper's ideal drive, a sinusoid at a constant crank speed equal to the "
    "coupled solution's mean."
)


@app.command("drivetrain", help=_HELP)
def drivetrain_command(
    design: Annotated[Optional[Path], typer.Argument(
        metavar="[DESIGN|VEHICLE]", show_default=False,
        help="Design TOML file of one wing (both wings are mirror images), or a vehicle file (`flapmech "
             "vehicle`), whose motor, supply, flywheel, linkage and start-up are then used (a design file's wing "
             "flies on the embedded default vehicle's). Default: the embedded paper vehicle. The drive amplitude is replaced by the linkage's rocker amplitude; the "
             "drive frequency is not used (the crank runs at whatever speed the motor settles at).")] = None,
    motor: Annotated[Optional[str], typer.Option(
        "--motor", metavar="PRESET|FILE",
        help="Motor + gearbox preset name or motor TOML file (see `flapmech motor`). Default: kp00. Not "
             "with a vehicle file (it names its motor).")] = None,
    flywheel: Annotated[Optional[str], typer.Option(
        "--flywheel", metavar="KG_M2",
        help="Flywheel inertia on the motor shaft, in kg m^2 (a bare number) or with units (e.g. "
             "'0.2 g*cm**2'); >= 0. It adds n^2 I_fw to the crank inertia (Eq. 26); the built weight counts it as a "
             "solid disc of that inertia (the vehicle file's disc material and thickness, else 0.3 mm steel). "
             "Default: 0 (no flywheel, or a vehicle file's). Not with --ripple-target.")] = None,
    ripple_target: Annotated[Optional[float], typer.Option(
        "--ripple-target", metavar="X", parser=quantity("1", "--ripple-target"),
        help="Size the flywheel so that the crank-speed ripple (max - min) / mean equals X (a fraction, "
             "e.g. 0.05 or '5 %'), in (0, 10), and report that solution, the flywheel weighed as for --flywheel. "
             "Default: no sizing. Not with --flywheel.")] = None,
    as_json: Annotated[bool, typer.Option(
        "--json",
        help="Print one JSON object (SI; keys name their units) instead of a table, with the comparison "
             "to the ideal constant-speed sinusoidal drive under 'ideal_drive'. A solve that did not "
             "converge is reported with converged=false instead of failing. Default: off.")] = False,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar="FILE.png",
        help="Also write crank speed, motor current and both wings' flapping angle over one period "
             "against crank angle to this image file. Default: no figure.")] = None,
    start: Annotated[Optional[str], typer.Option(
        "--start", metavar="rest|ramp|resonant",
        help="Which operating point to seek (the default vehicle has two stable ones at 3.3 V): 'rest', where "
             "the vehicle settles when switched on from rest at full supply (full throttle on the cell); 'ramp', "
             "where it settles when the supply (the throttle) is raised linearly from 0 over the vehicle's "
             "[startup] ramp_s (2 s for the default); 'resonant', the solver's seed near the wings' resonance "
             "(not a way to switch a vehicle on). Default: the vehicle's [startup] mode (rest for the default "
             "vehicle and a design file).")] = None,
    state_of_charge: Annotated[Optional[float], typer.Option(
        "--state-of-charge", metavar="S", parser=quantity("1", "--state-of-charge"),
        help="Fly on the vehicle's [battery] through its [driver] at this state of charge, in [0, 1] (1 full), "
             "instead of the [supply]: the motor sees the throttle times the cell's open-circuit voltage behind "
             "the driver's resistance. Default: the [supply] (1 with --throttle).")] = None,
    throttle: Annotated[Optional[float], typer.Option(
        "--throttle", metavar="D", parser=quantity("1", "--throttle"),
        help="The driver's throttle (PWM duty cycle) on the cell, in (0, 1]; a ramp start raises it from 0 to "
             "D. Default: 1 with --state-of-charge.")] = None,
) -> None:
    """Periodic steady state of the coupled drive train (see ``_HELP``)."""
    from flapmech.solvers.drivetrain import compare_with_ideal_drive, drivetrain_steady_state, size_flywheel
    from flapmech.cli.app import compile_notice
    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.files import check_output_file, save_figure
    from flapmech.vehicle import load_vehicle_or_none

    vehicle = None if design is None else load_vehicle_or_none(design)
    if vehicle is not None and motor is not None:
        raise InputError(f"{design} is a vehicle file and names its motor ([motor], [supply]); change it there",
                         key="--motor")
    if flywheel is not None and ripple_target is not None:
        raise InputError("give either --flywheel or --ripple-target, not both", key="--ripple-target")
    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    parts = _parts(design, vehicle, motor)
    whole = _cell_vehicle(design, vehicle, motor)  # the vehicle the parts belong to: its start-up, cell, weight
    on_cell = state_of_charge is not None or throttle is not None
    soc = d = None
    if on_cell:
        soc = check_range(1.0 if state_of_charge is None else state_of_charge, "--state-of-charge", 0.0, 1.0)
        d = check_range(1.0 if throttle is None else throttle, "--throttle", 0.0, 1.0, lo_open=True)
        parts = whole.parts_at(soc, d)._replace(flywheel_inertia_kg_m2=parts.flywheel_inertia_kg_m2)
    strategy = _start(start, whole, d)
    compile_notice()
    sizing = None
    if ripple_target is not None:
        target = check_range(ripple_target, "--ripple-target", 0.0, 10.0, lo_open=True, hi_open=True)
        sizing = size_flywheel(parts, target, start=strategy)
        result = sizing.result
    else:
        if flywheel is not None:
            parts = parts._replace(flywheel_inertia_kg_m2=_parse_inertia(flywheel))
        result = drivetrain_steady_state(parts, start=strategy)
    if not as_json and not result.converged:
        raise ConvergenceError(
            f"the periodic solve stopped at residual {result.residual:.2e} after {result.iterations} iterations; "
            "try a flywheel (--flywheel), or --json to see the unconverged numbers")
    ideal = compare_with_ideal_drive(result=result)
    disc = None
    if flywheel is not None or ripple_target is not None:  # weighed as a disc of that inertia
        disc = flywheel_disc(whole, result.flywheel_inertia_kg_m2)
        whole = whole.replace(flywheel=disc)
    flight = _does_it_fly(whole, result, soc, d)
    if disc is not None:
        option = "--flywheel" if flywheel is not None else "--ripple-target"
        flight["flywheel"] = dict(radius_m=disc["radius_m"], thickness_m=disc["thickness_m"],
                                  material=disc["material"], mass_kg=whole.flywheel_mass_kg,
                                  inertia_kg_m2=result.flywheel_inertia_kg_m2)
        flight["verdict"] += (f" (the {option} flywheel counted: " + _disc_text(flight["flywheel"]) + ")"
                              if disc["radius_m"] is not None else f" (no {option} flywheel)")
    if plot is not None:
        save_figure(result.plot(), plot, "--plot", dpi=150)
    if as_json:
        payload = result.to_dict()
        payload["mean_current_A"] = result.mean_current_A
        payload["motor"] = parts.motor.name
        payload["design"] = parts.design.name
        if vehicle is not None:
            payload["vehicle"] = str(design)
        payload["ideal_drive"] = ideal.to_dict()
        if sizing is not None:
            payload["flywheel_sizing"] = sizing.to_dict()
            payload["converged"] = bool(result.converged and sizing.converged)
        if plot is not None:
            payload["plot"] = str(plot)
        payload["startup"] = dict(mode=whole.startup.mode, ramp_s=whole.startup.ramp_s)
        payload.update(flight)
        emit_json(payload)
        return
    _print_table(parts.design, parts.motor, result, ideal, sizing, plot, flight, _start_text(strategy))


def flywheel_disc(vehicle, inertia_kg_m2: float) -> dict:
    """The [flywheel] of a solid disc with ``inertia_kg_m2`` about the motor shaft (rho pi t r^4 / 2),
    of the vehicle's own disc material and thickness, else the co-design's (``[codesign]``
    ``flywheel_material``, ``flywheel_thickness_m``: 0.3 mm steel); its radius follows. None for 0."""
    from flapmech.optimize.mission import Codesign
    from flapmech.vehicle import FLYWHEEL_MATERIALS

    none = dict(radius_m=None, thickness_m=None, material=None, inertia_kg_m2=None)
    if not inertia_kg_m2 > 0.0:
        return none
    own = vehicle.flywheel
    cd = Codesign()
    material = own.material if own.radius_m is not None else cd.flywheel_material
    thickness = own.thickness_m if own.radius_m is not None else cd.flywheel_thickness_m
    r = (2.0 * inertia_kg_m2 / (FLYWHEEL_MATERIALS[material] * math.pi * thickness)) ** 0.25
    return dict(radius_m=r, thickness_m=thickness, material=material, inertia_kg_m2=None)


def _disc_text(fw: dict) -> str:
    return (f"{1e3 * fw['radius_m']:.3g} mm radius {fw['material']} disc {1e3 * fw['thickness_m']:g} mm thick, "
            f"{1e3 * fw['mass_kg']:.3g} g")


def _cell_vehicle(path, vehicle, motor: str | None):
    """The vehicle whose cell flies the parts: a vehicle file's, or the default vehicle with a design
    file's wing (and ``--motor``)."""
    from flapmech.design import SECTIONS, load_design
    from flapmech.vehicle import default_vehicle

    if vehicle is not None:
        return vehicle
    v = default_vehicle()
    if path is not None:
        wing = load_design(path)
        v = v.replace(name=wing.name, **{s: getattr(wing, s) for s in SECTIONS})
    return v if motor is None else v.replace(motor=dict(preset=motor))


def _does_it_fly(vehicle, result, soc: float | None, throttle: float | None) -> dict:
    """The built weight at the operating point ``result``, lift / weight and the verdict (SI), and
    on the cell (``soc`` not None) what the cell does there."""
    from flapmech.cli.vehicle_cmd import built_weight_N, verdict_line

    weight = built_weight_N(vehicle, result) if result.converged else float("nan")
    lift = result.total_lift_N
    out = dict(vehicle_weight_N=weight, lift_to_weight=lift / weight,
               flies=bool(lift > weight and result.converged and result.stable),
               verdict=verdict_line(lift, weight, bool(result.converged), bool(result.stable)))
    if soc is not None:
        out = dict(state_of_charge=soc, throttle=throttle,
                   open_circuit_voltage_V=vehicle.battery.open_circuit_voltage_V(soc),
                   cell_current_A=vehicle.driver.cell_current_A(throttle, result.mean_current_A), **out)
    return out


def _start(mode: str | None, vehicle, throttle: float | None):
    """The start ``--start`` names, else the ``vehicle``'s ``[startup]``: on the bench supply, or on
    the cell up to ``throttle`` (a ramp over the vehicle's ``ramp_s`` either way)."""
    from flapmech.solvers.drivetrain import Resonant, vehicle_start
    from flapmech.vehicle import STARTS

    if mode is None:
        return vehicle_start(vehicle, throttle)
    if mode == "resonant":
        return Resonant()
    if mode not in STARTS:
        raise InputError(f"must be one of {', '.join(STARTS)} or resonant (the solver's seed), got {mode!r}",
                         key="--start")
    return vehicle_start(vehicle, throttle, mode)


def _parts(path, vehicle, motor: str | None):
    """The parts to drive: a vehicle file's (with a note on keys left to the defaults), the embedded
    default vehicle's without a file or ``--motor``, else a design file's wing (the embedded default
    design without a file) on ``--motor`` (default kp00)."""
    from flapmech.actuator.motor import load_motor
    from flapmech.cli.app import _note_partial
    from flapmech.design import default_design, load_design
    from flapmech.vehicle import VehicleParts, default_vehicle

    if vehicle is not None:
        _note_partial(vehicle, path, "vehicle", "vehicle show")
        return vehicle.parts()
    if path is None and motor is None:
        return default_vehicle().parts()
    wing = default_design() if path is None else load_design(path)
    if path is not None:
        _note_partial(wing, path, "design", "design show")
    return VehicleParts(wing, load_motor(motor or "kp00"))


def _start_text(start) -> str:
    """How the start reads in the table's last lines."""
    ramp_s = getattr(start, "ramp_s", None)
    if start.label == "resonant":
        return "solver's 'resonant' seed"
    return f"'{start.label}' start" + ("" if ramp_s is None else f" ({ramp_s:g} s)")


def _print_table(wing, model, res, ideal, sizing, plot, flight, start_text) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{wing.name} on {model.name}: coupled drive train, periodic steady state")
    table.add_column("quantity")
    table.add_column("coupled", justify="right")
    table.add_column("ideal drive", justify="right")
    table.add_column("unit")
    rows = [
        ("mean crank speed", f"{res.mean_crank_speed_hz:.4g}", f"{ideal.frequency_hz:.4g}", "Hz"),
        ("crank speed min / max", f"{res.min_crank_speed_hz:.4g} / {res.max_crank_speed_hz:.4g}", "", "Hz"),
        ("speed ripple (max - min) / mean", f"{100 * res.speed_ripple:.3g}", "0", "%"),
        ("mean / peak motor current", f"{res.mean_current_A:.3g} / {res.max_current_A:.3g}", "", "A"),
        ("electrical input power", f"{res.electrical_power_W:.4g}", "", "W"),
        ("  copper loss I^2 R", f"{res.copper_loss_W:.4g}", "", "W"),
        ("  friction B_1 w^2 (Eq. 27)", f"{res.friction_loss_W:.4g}", "", "W"),
        ("  wing input power (both)", f"{res.total_input_power_W:.4g}",
         f"{ideal.ideal_total_input_power_W:.4g}", "W"),
        ("flap amplitude left / right",
         f"{res.left.flap_amplitude_deg:.2f} / {res.right.flap_amplitude_deg:.2f}",
         f"{ideal.ideal_flap_amplitude_deg:.2f}", "deg"),
        ("max rotation left / right",
         f"{res.left.max_rotation_deg:.2f} / {res.right.max_rotation_deg:.2f}",
         f"{ideal.ideal_max_rotation_deg:.2f}", "deg"),
        ("total mean lift", f"{1e3 * res.total_lift_N:.4g}",
         f"{1e3 * ideal.ideal_total_lift_N:.4g}", "mN"),
        ("flywheel on the motor shaft", f"{res.flywheel_inertia_kg_m2:.3g}", "", "kg m^2"),
        ("crank inertia I_1 (Eq. 26)", f"{res.crank_inertia_kg_m2:.3g}", "", "kg m^2"),
        ("shooting residual", f"{res.residual:.1e}", "", ""),
        ("stable (max |Floquet multiplier|)", f"{'yes' if res.stable else 'NO'} ({res.floquet_max_abs:.3g})", "", ""),
    ]
    if "state_of_charge" in flight:
        rows += [
            ("on the cell: state of charge / throttle", f"{flight['state_of_charge']:.3g} / {flight['throttle']:.3g}",
             "", ""),
            ("  open-circuit voltage", f"{flight['open_circuit_voltage_V']:.4g}", "", "V"),
            ("  cell current", f"{flight['cell_current_A']:.3g}", "", "A"),
        ]
    rows += [
        ("built weight", f"{1e3 * flight['vehicle_weight_N']:.4g}", "", "mN"),
        ("lift / weight", f"{flight['lift_to_weight']:.3g}", "", ""),
    ]
    for row in rows:
        table.add_row(*row)
    console = Console(file=sys.stdout)
    console.print(table)
    if sizing is not None:
        console.print(f"flywheel sized for {100 * sizing.ripple_target:.3g} % ripple in "
                      f"{len(sizing.evaluations)} solves")
    console.print(f"built weight {1e3 * flight['vehicle_weight_N']:.4g} mN: {flight['verdict']}", soft_wrap=True)
    console.print(f"operating point sought from the {start_text}; "
                  f"solved in {res.solve_time_s:.2f} s ({res.revolutions} revolutions); "
                  f"ideal drive: {ideal.ideal_method}")
    if plot is not None:
        console.print(f"wrote {plot}")
