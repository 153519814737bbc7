"""``flapmech flight``: hovering flight on the vehicle's cell from full charge to cutoff; the built weight."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json
from flapmech.cli.options import CellMissionOption
from flapmech.cli.vehicle_cmd import built_budget, built_weight_N, resolve_vehicle, verdict_line  # noqa: F401

_HELP = (
    "Hovering flight from full charge to cutoff on the vehicle's [battery] through its [driver]: at each "
    "state of charge the throttle that holds the total lift equal to the built weight, on the branch the "
    "vehicle is on (switched on per its [startup] at full charge and full throttle, then followed warm), "
    "the cell's current there, and the flight time, the integral of dQ / I over the charge (trapezoid rule "
    "on 1 / I between the samples). The flight ends where the terminal voltage at the hover current falls "
    "to the cell's cutoff, or where the cell is empty. Exit status 1, with one line saying where and why, "
    "when the vehicle cannot hover at some state of charge."
)


@app.command("flight", help=_HELP)
def flight_command(
    vehicle: Annotated[Optional[Path], typer.Argument(
        metavar="[VEHICLE]", show_default=False,
        help="Vehicle TOML file (`flapmech vehicle`; its [battery], [driver] and [startup] are used). "
             "Default: the embedded default vehicle.")] = None,
    samples: Annotated[int, typer.Option(
        "--samples", metavar="N", help="States of charge sampled from full charge to cutoff, >= 10.")] = 12,
    mission: CellMissionOption = None,
    as_json: Annotated[bool, typer.Option(
        "--json",
        help="Print one JSON object (SI): feasible, reason, flight_time_s, weight_N, battery (capacity_mAh, "
             "internal_resistance_ohm, cutoff_voltage_V, mass_kg) and hover, the samples (state_of_charge, "
             "open_circuit_voltage_V, throttle, mean_crank_speed_hz, total_lift_N, electrical_power_W, "
             "current_A, the cell's current).")] = False,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar="FILE.png",
        help="Also write throttle, crank speed, cell voltage and cell current against flight time to this "
             "image file. Default: no figure.")] = None,
) -> None:
    """Hovering flight from full charge to cutoff (see ``_HELP``)."""
    from flapmech.cli.app import compile_notice, resolve_mission
    from flapmech.cli.progress import stage
    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.errors import ConvergenceError, check_range
    from flapmech.files import check_output_file, save_figure
    from flapmech.solvers.drivetrain import drivetrain_steady_state, vehicle_start
    from flapmech.solvers.drivetrain.flight import hover_flight
    from flapmech.vehicle import vehicle_at

    n = int(check_range(samples, "--samples", 10, 10000))
    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    v = resolve_vehicle(vehicle)
    m = resolve_mission(mission)
    compile_notice()
    stage(f"the operating point at full charge and full throttle (from {v.startup.mode})")
    full = drivetrain_steady_state(vehicle_at(v, 1.0, 1.0), start=vehicle_start(v, 1.0))
    if not full.converged:
        raise ConvergenceError(f"at full charge and full throttle no periodic operating point ({full.message})")
    weight = built_weight_N(v, full, m)
    stage(f"flying from full charge to cutoff ({n} samples)")
    flight = hover_flight(v, weight, samples=n, initial=full)
    if plot is not None and flight.hover:
        save_figure(flight.plot(), plot, "--plot", dpi=150)
    if as_json:
        payload = flight.to_dict()
        payload["vehicle"] = v.name
        if plot is not None:
            payload["plot"] = str(plot)
        emit_json(payload)
    else:
        _print_table(v, flight, plot)
    if not flight.feasible:
        sys.stderr.write(f"flapmech: flight: {flight.message}\n")
        raise typer.Exit(1)


def _print_table(vehicle, flight, plot) -> None:
    from rich.console import Console
    from rich.table import Table

    if not flight.hover:
        return
    console = Console(file=sys.stdout)
    b = flight.battery
    table = Table(title=f"{vehicle.name}: hover on {b.name} ({b.capacity_mAh:.4g} mAh, "
                        f"{b.internal_resistance_ohm:.3g} ohm), weight {1e3 * flight.weight_N:.4g} mN")
    # SOC: state of charge; V_oc, V_t: the cell's open-circuit and terminal voltage; I: the cell's current
    for col in ("t (s)", "SOC", "V_oc (V)", "throttle", "crank (Hz)", "lift (mN)", "P (W)", "I (A)", "V_t (V)"):
        table.add_column(col, justify="right")
    for h, t in zip(flight.hover, flight.time_s):
        table.add_row(f"{t:.1f}", f"{h.state_of_charge:.4f}", f"{h.open_circuit_voltage_V:.4f}", f"{h.throttle:.4f}",
                      f"{h.mean_crank_speed_hz:.4g}", f"{1e3 * h.total_lift_N:.4g}", f"{h.electrical_power_W:.4g}",
                      f"{h.current_A:.4g}", f"{h.terminal_voltage_V:.4f}")
    console.print(table)
    if flight.feasible:
        console.print(f"flight time {flight.flight_time_s:.1f} s ({flight.flight_time_s / 60.0:.3g} min): "
                      f"{flight.message}")
    if plot is not None and flight.hover:
        console.print(f"wrote {plot}")
