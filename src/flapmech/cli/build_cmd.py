"""``flapmech build``: from a design or a vehicle to parts a builder can make (springs, loads, drawings, BOM)."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json
from flapmech.cli.options import quantity
from flapmech.errors import InputError

_HELP = (
    "Write the parts a builder makes of a design or a vehicle: springs, linkage loads, drawings, bill of "
    "materials.\n\n"
    "The package: springs realized from the material catalogue (helical torsion "
    "springs or flexures, checked for stress and fatigue at the largest deflection of the coupled steady "
    "state), the linkage's loads over one revolution (crank torque, coupler and pin forces, transmission "
    "angles, bearing stress), drawings 1:1 in mm (parts.dxf, parts.svg) and the bill of materials with "
    "masses (bom.csv), and the build page (build.html).\n\n"
    "Exit status 1 (after writing the package) when a part cannot be made; the part and the reason are printed."
)


@app.command("build", help=_HELP)
def build_command(
    design: Annotated[Optional[Path], typer.Argument(
        metavar="[DESIGN|VEHICLE]", show_default=False,
        help="Design TOML file of one wing (both wings are mirror images), on the mission's motor and the default "
             "four-bar; or a vehicle file (`flapmech vehicle`), built with its motor, gear ratio, four-bar, flywheel "
             "and start-up. Default: the embedded design. The drive amplitude is the linkage's; the frequency is "
             "where the motor settles.")] = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="DIR",
        help="Folder to write the package into (created if missing; files in it are overwritten). Required.")] = None,
    mission: Annotated[Optional[Path], typer.Option(
        "--mission", metavar="FILE",
        help="Mission TOML file for the masses the build does not make (motor, gearbox, battery, control, payload) "
             "and the motor. Default: the embedded mission.")] = None,
    spring_kind: Annotated[str, typer.Option(
        "--spring-kind", metavar="KIND",
        help="Springs to consider: auto (the lightest of torsion springs and flexures), torsion or flexure. "
             "Default: auto.")] = "auto",
    safety_factor: Annotated[float, typer.Option(
        "--safety-factor", metavar="X", parser=quantity("1", "--safety-factor"),
        help="Static and fatigue margin a chosen spring should reach, in [1, 100]; a part below it but above 1 "
             "is made and flagged, below 1 at every size it cannot be made. Default: 1.5.")] = 1.5,
    as_json: Annotated[bool, typer.Option(
        "--json",
        help="Print one JSON object (SI): feasible, problems, springs (name, stiffness_Nm_per_rad, kind, its "
             "geometry: torsion wire_diameter_m, mean_coil_diameter_m, active_turns; flexure length_m, width_m, "
             "thickness_m, leaves; material, youngs_modulus_Pa, max_stress_Pa, allowable_stress_Pa, margins, "
             "mass_kg), links (name, length_m, pin_diameter_m, max_force_N, ...), loads, bom (part, material, "
             "quantity, mass_kg), total_mass_kg, mission_total_mass_kg, lift_margin, operating_point (start, "
             "gear_ratio, voltage_V, flywheel_inertia_kg_m2, link_lengths_m), sheets, issue and files. Default: a "
             "summary table.")] = False,
) -> None:
    """Write the build package of a design or a vehicle (see ``_HELP``)."""
    from flapmech.build.package import build_vehicle, prepare_out, write_package
    from flapmech.design import default_design, load_design
    from flapmech.optimize import default_mission, load_mission
    from flapmech.vehicle import load_vehicle_or_none

    from flapmech.build.package import BuildRules
    from flapmech.build.springs import KINDS, SpringRules
    from flapmech.errors import check_range

    if out is None:
        raise InputError("--out DIR is required (the folder the package is written into)", key="--out")
    if spring_kind not in KINDS:
        raise InputError(f"must be one of {', '.join(KINDS)}, got {spring_kind!r}", key="--spring-kind")
    rules = BuildRules(springs=SpringRules(kind=spring_kind, safety_factor=check_range(
        safety_factor, "--safety-factor", 1.0, 100.0)))
    vehicle = None if design is None else load_vehicle_or_none(design)
    wing = None if vehicle is not None else default_design() if design is None else load_design(design)
    mis = default_mission() if mission is None else load_mission(mission)
    prepare_out(out)  # before the solve: a folder that cannot be written fails at once
    pkg = build_vehicle(wing, vehicle=vehicle, mission=mis, rules=rules)
    files = write_package(pkg, out)
    payload = pkg.to_dict(files)
    if as_json:
        emit_json(payload)
    else:
        _print_summary(pkg, files)
    if not pkg.feasible:
        for line in pkg.problems:
            sys.stderr.write(f"flapmech: build: cannot be made: {line}\n")
        raise typer.Exit(1)


def _print_summary(pkg, files) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(file=sys.stdout)
    t = Table(title=f"{pkg.name}: springs")
    # the part's description is a line of its own below the table: the columns fit 80 characters
    for col in ("spring", "rate (N m/rad)", "stress / allowable (MPa)", "margins static / fatigue",
                "mass each (mg)", ""):
        t.add_column(col, justify="left" if col in ("spring", "") else "right")
    parts = []
    for s in pkg.springs:
        if s.kind == "torsion":
            part = (f"torsion, {s.material.key}: d {1e3 * s.wire_diameter_m:.2f} mm, "
                    f"D {1e3 * s.mean_coil_diameter_m:.2f} "
                    f"mm, {s.active_turns:.2f} active turns")
        elif s.kind == "flexure":
            part = (f"flexure, {s.material.key}: {s.leaves} x {1e3 * s.length_m:.3g} x {1e3 * s.width_m:.3g} x "
                    f"{1e3 * s.thickness_m:.3g} mm")
        else:
            part = "none"
        parts.append(f"  {s.name}: {part}")
        t.add_row(f"{s.name} x{s.duty.quantity}", f"{s.stiffness_Nm_per_rad:.4g}",
                  f"{s.max_stress_Pa / 1e6:.4g} / {s.allowable_stress_Pa / 1e6:.4g}",
                  f"{s.stress_margin:.2f} / {s.fatigue_margin:.2f}", f"{1e6 * s.mass_kg:.4g}",
                  "ok" if s.feasible else "CANNOT BE MADE")
    console.print(t)
    for line in parts:
        console.print(line, highlight=False)
    L = pkg.loads
    mu_lo, mu_hi = L.transmission_angle_range_rad
    peak = L.max_coupler_force_N
    console.print(f"loads: peak crank torque {1e3 * L.max_crank_torque_Nm:.4g} mN m, peak coupler force "
                  f"{peak['left']:.4g} N left / {peak['right']:.4g} N right, transmission angle "
                  f"{mu_lo * 57.29577951308232:.1f}-{mu_hi * 57.29577951308232:.1f} deg")
    for link in pkg.links:
        console.print(f"  {link.name}: {1e3 * link.length_m:.3f} mm between pins, bearing margin "
                      f"{link.bearing_margin:.2f}, {link.message}")
    op = pkg.to_dict()["operating_point"]
    console.print(f"operating point ({op['start']} start): {pkg.steady.mean_crank_speed_hz:.4g} Hz crank speed, gear "
                  f"ratio {op['gear_ratio']:g}, {op['voltage_V']:.3g} V, flywheel {op['flywheel_inertia_kg_m2']:.3g} "
                  f"kg m^2")
    console.print(f"mass: built {1e3 * pkg.total_mass_kg:.3f} g "
                  f"(mission budget {1e3 * pkg.mission_budget.total_mass_kg:.3f}"
                  f" g); lift / weight {pkg.lift_margin:.3f}")
    console.print(f"drawings: {len(pkg.sheets)} sheets (issue {pkg.issue}): "
                  + "; ".join(f"{sh.paper} {sh.title}" for sh in pkg.sheets))
    console.print("wrote " + ", ".join(str(f) for f in files))
