"""``flapmech envelope``: total lift against throttle at several states of charge of the vehicle's cell."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json
from flapmech.cli.options import CellMissionOption, quantity
from flapmech.errors import InputError

_HELP = (
    "Total lift against throttle at several states of charge of the vehicle's [battery] behind its [driver]: "
    "the drive train's periodic operating points followed in the throttle (pseudo-arclength continuation) "
    "from full throttle down, through folds, from the vehicle's [startup] and from the resonant and rest "
    "starts, each point stable or not. Per state of charge: the folds (where pushing the throttle past them "
    "makes the lift collapse or jump), the throttle that hovers on the branch the start-up reaches (total "
    "lift = the built weight), the start-up's lift / weight at full throttle (the climb margin) and whether "
    "the start-up reaches a branch that hovers. Exit status 1 when a curve stops before the end of the range."
)


def parse_states_of_charge(text: str) -> tuple[float, ...]:
    """``"1,0.5,0"`` -> (1.0, 0.5, 0.0), each in [0, 1]; one-line InputErrors keyed ``--states-of-charge``."""
    from flapmech.errors import check_range

    items = [t.strip() for t in str(text).split(",") if t.strip()]
    if not items:
        raise InputError("must list at least one state of charge, e.g. 1,0.5,0", key="--states-of-charge")
    return tuple(check_range(quantity("1", "--states-of-charge")(t), "--states-of-charge", 0.0, 1.0) for t in items)


@app.command("envelope", help=_HELP)
def envelope_command(
    vehicle: Annotated[Optional[Path], typer.Argument(
        metavar="[VEHICLE]", show_default=False,
        help="Vehicle TOML file (`flapmech vehicle`; its [battery], [driver] and [startup] are used). "
             "Default: the embedded default vehicle.")] = None,
    states_of_charge: Annotated[str, typer.Option(
        "--states-of-charge", metavar="S1,S2,...",
        help="States of charge of the cell, comma-separated, each in [0, 1] (1 full, 0 empty).")] = "1,0.5,0",
    min_throttle: Annotated[float, typer.Option(
        "--throttle-min", metavar="D", parser=quantity("1", "--throttle-min"),
        help="The lowest throttle traced, in (0, 1); the curves run from full throttle down to it.")] = 0.3,
    mission: CellMissionOption = None,
    as_json: Annotated[bool, typer.Option(
        "--json",
        help="Print one JSON object (SI): weight_N, converged, message and states_of_charge, one per state of "
             "charge: branches (throttle, total_lift_N, mean_crank_speed_hz, stable per point, and the start), "
             "folds (throttle, total_lift_N, turns, kind: collapse | jump | ends), hover_throttle (null: none), "
             "max_lift_to_weight, start_reaches_hover_branch.")] = False,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar="FILE.png",
        help="Also write total lift (gf) against throttle, one curve per state of charge (solid stable, "
             "dashed unstable), the weight line and the folds, to this image file. Default: no figure.")] = None,
) -> None:
    """Total lift against throttle at several states of charge (see ``_HELP``)."""
    from flapmech.cli.app import compile_notice, resolve_mission
    from flapmech.cli.progress import stage
    from flapmech.cli.flight_cmd import built_weight_N
    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.cli.vehicle_cmd import resolve_vehicle
    from flapmech.errors import ConvergenceError, check_range
    from flapmech.files import check_output_file, save_figure
    from flapmech.solvers.drivetrain import drivetrain_steady_state, vehicle_start
    from flapmech.solvers.drivetrain.envelope import envelope
    from flapmech.vehicle import vehicle_at

    socs = parse_states_of_charge(states_of_charge)
    lo = check_range(min_throttle, "--throttle-min", 0.0, 1.0, lo_open=True, hi_open=True)
    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    v = resolve_vehicle(vehicle)
    m = resolve_mission(mission)
    compile_notice()
    t0 = time.perf_counter()
    stage("the operating point at full charge and full throttle")
    full = drivetrain_steady_state(vehicle_at(v, 1.0, 1.0), start=vehicle_start(v, 1.0))
    if not full.converged:
        raise ConvergenceError(f"at full charge and full throttle no periodic operating point ({full.message})")
    weight = built_weight_N(v, full, m)
    seen = set()

    def progress(soc, n, d):
        if soc not in seen:
            seen.add(soc)
            stage(f"state of charge {soc:.3g} ({len(seen)} of {len(socs)}): throttling down from full")

    env = envelope(v, weight, states_of_charge=socs, min_throttle=lo, progress=progress)
    if plot is not None:
        save_figure(env.plot(), plot, "--plot", dpi=150)
    if as_json:
        payload = env.to_dict()
        if plot is not None:
            payload["plot"] = str(plot)
        emit_json(payload)
    else:
        _print_tables(env, plot, time.perf_counter() - t0)
    if not env.converged:
        sys.stderr.write(f"flapmech: envelope: {env.message}\n")
        raise typer.Exit(1)


def _print_tables(env, plot, seconds: float) -> None:
    from rich.console import Console
    from rich.table import Table

    from flapmech.solvers.drivetrain.envelope import GF_N

    console = Console(file=sys.stdout)
    w = env.weight_N
    for c in env.states_of_charge:
        table = Table(title=f"{env.vehicle}, state of charge {c.state_of_charge:.3g} ({c.open_circuit_voltage_V:.4g} V "
                            f"open circuit): weight {w / GF_N:.4g} gf")
        for col in ("", "throttle", "crank (Hz)", "lift (gf)", "lift / weight", "stable"):
            table.add_column(col, justify="left" if not col else "right")
        if c.start_branch is not None:
            b = c.branches[c.start_branch]
            table.add_row(f"start-up ({b.start}), full throttle", "1", f"{b.mean_crank_speed_hz[0]:.4g}",
                          f"{c.start_total_lift_N / GF_N:.4g}", f"{c.max_lift_to_weight:.3g}",
                          "yes" if c.start_stable else "NO")
        for f in c.folds:
            what = {"collapse": "the lift collapses", "jump": "the lift jumps", "ends": "no stable point past it"}
            way = "rising" if f.turns == "up" else "falling"
            table.add_row(f"fold: {what[f.kind]} (throttle {way})", f"{f.throttle:.4g}", f"{f.mean_crank_speed_hz:.4g}",
                          f"{f.total_lift_N / GF_N:.4g}", f"{f.total_lift_N / w:.3g}", "")
        if c.hover_throttle is not None:
            table.add_row("hover (lift = weight)", f"{c.hover_throttle:.4g}", "", f"{w / GF_N:.4g}", "1", "yes")
        console.print(table)
        console.print(c.message)
    console.print(f"{env.message} ({seconds:.1f} s)")
    if plot is not None:
        console.print(f"wrote {plot}")
