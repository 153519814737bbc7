"""Commands of the design optimizer: ``optimize`` and ``mission show|export|validate``."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Optional

import typer

from flapmech.cli.app import app, compile_notice, emit_json, progress, resolve_design, resolve_mission
from flapmech.cli.progress import stage_bar
from flapmech.errors import InputError

mission_app = typer.Typer(help="Show, export or validate a mission file (what the optimizer designs for).",
                          no_args_is_help=True)
app.add_typer(mission_app, name="mission")

MISSION_ARG = typer.Argument(None, metavar="[MISSION]", show_default=False,
                             help="Mission TOML file (default: the embedded paper mission, 22 g on two wings, "
                                  "KP-00 at 3.3 V; see `flapmech mission export`).")

#: Keys every ``flapmech optimize --json`` prints first (the rest of the summary follows).
OPTIMIZE_JSON_KEYS = ("feasible", "binding_constraint", "binding", "reason", "bounds_active", "relax", "warnings",
                      "total_lift_N", "vehicle_weight_N", "frequency_hz", "mean_input_power_W", "actuator_power_W",
                      "flap_amplitude_deg", "design_file")
#: Keys both drives print, after ``drive``; the co-design's ``total_lift_N`` is the coupled
#: drive train's from the mission's start-up, which ``flapmech drivetrain DESIGN_FILE --json`` reproduces
#: (on the battery with ``--state-of-charge 1``).
#: One gram-force (N): the weight of a gram at standard gravity.
GRAM_FORCE_N = 9.80665e-3

SHARED_JSON_KEYS = ("drive", "feasible", "binding_constraint", "reason", "total_lift_N", "vehicle_weight_N",
                    "mass_budget_kg", "mean_crank_speed_hz", "speed_ripple", "gear_ratio", "flywheel_inertia_kg_m2",
                    "flywheel_mass_kg", "electrical_power_W", "flight_time_s", "flap_amplitude_deg", "design_file")


@app.command("optimize")
def optimize_cmd(
    mission: Optional[Path] = MISSION_ARG,
    operating_point: Optional[str] = typer.Option(
        None, "--operating-point", metavar="peak-power|peak-efficiency",
        help="Actuator operating point of Fig. 9 to design for: the crank speed of peak output power or of "
             "peak efficiency, with the output power there shared by the wings. Default: the mission's "
             "actuator.operating_point."),
    out: Optional[Path] = typer.Option(
        None, "--out", metavar="DESIGN.toml",
        help="Write the optimized design (one wing, driven at the crank speed) here, or with --drive coupled the "
             "co-designed vehicle file; every command reads it. Default: <mission name>-<operating point>.toml "
             "(coupled: <mission name>-coupled.toml) in the current directory."),
    method: Optional[str] = typer.Option(
        None, "--method", metavar="simultaneous|iterative",
        help="simultaneous: SLSQP on all free variables with multi-start; iterative: the paper's Fig. 3 loop "
             "(size the wing for the power, tune J_h for the peak, repeat) with a search over K_f1. Default: "
             "the mission's search.method."),
    start: Optional[Path] = typer.Option(
        None, "--start", metavar="DESIGN.toml",
        help="Starting design; it also supplies everything that is not a design variable (planform, air, aero "
             "model, lock law, friction, n_strips of the result). Default: the embedded default design."),
    drive: Optional[str] = typer.Option(
        None, "--drive", metavar="ideal|coupled",
        help="ideal: the paper's optimizer, one wing for a constant-speed sinusoidal drive; coupled: co-design "
             "the vehicle (wing, springs, gear ratio, flywheel, a buildable four-bar) on the coupled drive train, "
             "judged where a start from rest takes it, on the mission's [battery] from full charge to cutoff "
             "(the mission's [codesign]); exit status 1, with the binding requirement and what would relax it, "
             "when no vehicle meets every requirement. Default: the mission's actuator.drive."),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", metavar="serial|processes|local|tcp://HOST:PORT",
        help="Where the co-design's starts run (as `flapmech explore`): this process, a process pool, a local "
             "Dask cluster or a running Dask scheduler. The result does not depend on it. Default: the mission's "
             "search.workers processes forked from this one."),
    workers: Optional[int] = typer.Option(
        None, "--workers", help="Workers of a local scheduler (default: the cores)."),
    json_out: bool = typer.Option(
        False, "--json",
        help="Print one JSON object (SI; keys name their units): drive, feasible, binding_constraint, reason, "
             "total_lift_N, vehicle_weight_N, mass_budget_kg (each item's mass), mean_crank_speed_hz, "
             "speed_ripple, gear_ratio, flywheel_inertia_kg_m2, flywheel_mass_kg, electrical_power_W, "
             "flight_time_s, flap_amplitude_deg, design_file (the ideal drive: then binding, bounds_active -- the "
             "variables at a bound --, relax and warnings), then the rest of the summary and the multi-start "
             "results."),
):
    """Optimize one wing for a mission at one actuator operating point (the paper's Fig. 3 loop, Sec. IV-A).

    Requirements: the steady amplitude peak at the crank speed, the wing absorbing the actuator power shared
    between the wings, total lift >= margin x m g (wing mass counted), the wing reaching the lock. The optimum is
    re-solved at the design's own resolution and re-checked by a transient from rest. An infeasible mission is
    reported (feasible=false; the requirement that binds, the bounds pressed against and what would relax it, on
    stderr and in --json: binding, bounds_active, relax) with exit status 1; its best design is still written.
    """
    from flapmech.files import check_output_file
    from flapmech.optimize import optimize
    from flapmech.optimize.optimizer import method_named
    from flapmech.optimize.mission import METHODS, OPERATING_POINTS

    if operating_point is not None and operating_point not in OPERATING_POINTS:
        raise InputError(f"{operating_point!r} is not allowed; use {' or '.join(OPERATING_POINTS)}",
                         key="--operating-point")
    if method is not None and method not in METHODS:
        raise InputError(f"{method!r} is not allowed; use {' or '.join(METHODS)}", key="--method")
    strategy = None if method is None else method_named(method)
    if drive is not None:
        from flapmech.optimize.mission import DRIVES

        if drive not in DRIVES:
            raise InputError(f"{drive!r} is not allowed; use {' or '.join(DRIVES)}", key="--drive")
    m = resolve_mission(mission)
    if drive is not None:
        m = m.replace(actuator=dict(drive=drive))
    if out is not None:
        check_output_file(out, "--out", (".toml",), "vehicle file" if m.actuator.drive == "coupled" else "design file")
    if m.actuator.drive == "coupled":
        for flag, value in (("--operating-point", operating_point), ("--method", method)):
            if value is not None:
                raise InputError("is the ideal drive's (the co-design finds its own operating point, by COBYLA)",
                                 key=flag)
        _codesign(m, out, start, scheduler, workers, json_out)
        return
    for flag, value in (("--scheduler", scheduler), ("--workers", workers)):
        if value is not None:
            raise InputError("is the co-design's (--drive coupled); the ideal drive runs its starts on the "
                             "mission's search.workers", key=flag)
    if m.requirements.min_yield > 0:
        raise InputError("is the co-design's (--drive coupled: a built vehicle has tolerances); the ideal drive "
                         "optimizes one wing's nominal design", source=None if mission is None else str(mission),
                         key="requirements.min_yield")
    start_design = resolve_design(start) if start is not None else None
    if out is None:  # the default name is known before the search: check it now, not after
        check_output_file(Path(f"{m.name}-{operating_point or m.actuator.operating_point}.toml"), "--out",
                          (".toml",), "design file")
    compile_notice()
    progress(f"optimizing {m.name} at {operating_point or m.actuator.operating_point} "
             f"({method or m.search.method}, {m.search.starts} starts, {m.search.workers} workers)")
    with stage_bar("optimizing") as on_progress:
        res = optimize(m, operating_point, method=strategy, start=start_design, progress=on_progress)
    progress("optimized; writing the design")
    path = out if out is not None else Path(f"{res.design.name}.toml")
    res.save(path)
    s = res.summary
    if json_out:
        d = res.to_dict()
        d["design_file"] = str(path)
        payload = {k: d[k] for k in SHARED_JSON_KEYS}
        payload.update({k: d[k] for k in OPTIMIZE_JSON_KEYS})
        payload.update({k: v for k, v in d.items() if k not in payload})
        emit_json(payload)
    else:
        _print_summary(res, path)
    _verdict(s)


def _verdict(s) -> None:
    """The summary's warnings on stderr; an infeasible design exits 1 naming what binds, the bounds
    pressed against and what would relax it."""
    for w in s.warnings:
        typer.echo(f"flapmech: warning: {w}", err=True)
    if s.feasible:
        return
    pressed = f"; pressed against {', '.join(s.bounds_active)}" if s.bounds_active else ""
    typer.echo(f"flapmech: not feasible: {s.binding_constraint} binds: {s.reason}{pressed}; to relax it: {s.relax}",
               err=True)
    raise typer.Exit(1)


def _codesign(m, out, start, scheduler: str | None, workers, json_out: bool) -> None:
    """``optimize --drive coupled``: the co-designed vehicle, written as a vehicle file."""
    from flapmech.files import check_output_file
    from flapmech.explore.schedulers import scheduler_from_text
    from flapmech.optimize.codesign import codesign

    # default: the codesign's own pool of search.workers forked processes
    where = None if scheduler is None and workers is None else scheduler_from_text(scheduler or "serial", workers)
    n = min(m.search.workers, m.codesign.starts or m.search.starts)
    on_what = (scheduler or "serial") if where is not None else ("serial" if n <= 1 else f"{n} forked processes")
    path = out if out is not None else Path(f"{m.name}-coupled.toml")
    check_output_file(path, "--out", (".toml",), "vehicle file")
    start_design = resolve_design(start) if start is not None else None
    compile_notice()
    on = "its [battery], full charge to cutoff" if m.codesign.power_source == "battery" else \
        f"{m.actuator.voltage_V:g} V"
    progress(f"co-designing {m.name} on the coupled drive train on {on} ({m.codesign.starts or m.search.starts} "
             f"starts on {on_what}, from {m.codesign.startup})")
    with stage_bar("co-designing") as on_progress:
        res = codesign(m, start=start_design, scheduler=where, progress=on_progress)
    progress("co-designed; writing the vehicle")
    res.save(path)
    d = res.to_dict()
    d["design_file"] = str(path)
    if json_out:
        payload = {k: d[k] for k in SHARED_JSON_KEYS}
        payload.update({k: v for k, v in d.items() if k not in payload})
        emit_json(payload)
        _exit_if_infeasible(res)
        return
    from rich.console import Console
    from rich.table import Table

    tab = Table(title=f"{res.vehicle.name}: co-designed on the coupled drive train ({res.elapsed_s:.1f} s, "
                      f"{res.evaluations} operating points)")
    tab.add_column("quantity")
    tab.add_column("value", justify="right")
    st = res.steady
    rows = [("feasible", "yes" if res.feasible else "NO"), ("binding constraint", res.binding_constraint),
            ("why", res.reason)]
    if st is not None and res.analysis.budget is not None:
        w = res.analysis.weight_N
        rows += [
            (f"total lift (from {m.codesign.startup})", f"{1e3 * st.total_lift_N:.1f} mN"),
            ("vehicle weight (built parts, flywheel)", f"{1e3 * w:.1f} mN = {w / GRAM_FORCE_N:.2f} gf"),
            ("lift / weight", f"{st.total_lift_N / w:.3f}"),
            ("crank speed, ripple", f"{st.mean_crank_speed_hz:.3f} Hz, {100 * st.speed_ripple:.1f} %"),
            ("gear ratio", f"{d['gear_ratio']:.2f}"),
            ("flywheel", "none" if d["flywheel_radius_m"] <= 0 else
             f"{1e3 * d['flywheel_radius_m']:.2f} mm {m.codesign.flywheel_material} disc, "
             f"{1e3 * d['flywheel_mass_kg']:.3f} g, {d['flywheel_inertia_kg_m2']:.3g} kg m^2"),
            ("flap amplitude", f"{d['flap_amplitude_deg']:.1f} deg"),
            ("electrical power, flight time", _power_and_time(d, res.analysis.cell is not None)),
            ("wing span x chord", f"{1e3 * res.vehicle.wing.span_m:.1f} x {1e3 * res.vehicle.wing.chord_m:.1f} mm"),
            ("four-bar crank / coupler / rocker, amplitude", f"{1e3 * res.vehicle.linkage.right_crank_m:.2f} / "
             f"{1e3 * res.vehicle.linkage.right_coupler_m:.2f} / {1e3 * res.vehicle.linkage.right_rocker_m:.2f} mm, "
             f"{math.degrees(d['linkage']['drive_amplitude_rad']):.1f} deg"),
        ]
    if res.analysis.cell is not None:
        rows += _cell_rows(res, d)
    rows.append(("vehicle file", str(path)))
    for k, v in rows:
        tab.add_row(k, v)
    Console().print(tab)
    _exit_if_infeasible(res)


def _power_and_time(d, on_battery: bool) -> str:
    power, t = d["electrical_power_W"], d["flight_time_s"]
    text = "no hover" if power is None else f"{power:.3f} W"
    if t is not None:
        text += f", {t / 60:.2f} min" + (" (hovering, full charge to cutoff)" if on_battery else "")
    return text


def _cell_rows(res, d) -> list:
    """The co-design on the battery: the cell, the start-ups at full charge and cutoff, the climb."""
    b, checks = d["battery"], res.analysis.cell
    rows = [("battery", f"{b['name']}: {b['capacity_mAh']:.0f} mAh, {b['internal_resistance_ohm']:g} ohm, cutoff "
                        f"{b['cutoff_voltage_V']:g} V, {1e3 * b['mass_kg']:.2f} g"),
            ("start-up at full charge / at cutoff: lift / weight",
             f"{d['full_charge_startup_lift_to_weight']:.3f} / {d['cutoff_startup_lift_to_weight']:.3f}")]
    w = checks.weight_N
    for q in checks.flown:
        st = q.steady
        rows.append((f"full throttle at state of charge {q.state_of_charge:.3g} (flown)",
                     "no operating point" if st is None else
                     f"{st.mean_crank_speed_hz:.3f} Hz, lift / weight {q.lift_N / w:.3f}"))
    rows.append(("least climb margin (full-throttle lift / weight)",
                 f"{d['min_climb_margin']:.3f} (required {d['climb_margin']:g})"))
    if d["flight"] is not None:
        rows.append(("hovering flight", d["flight"]["message"]))
    return rows


def _exit_if_infeasible(res) -> None:
    """A co-design that found no vehicle meeting every requirement exits 1 with the one-line reason."""
    if not res.feasible:
        sys.stderr.write(f"flapmech: optimize: not feasible: {res.binding_constraint}: {res.reason}\n")
        raise typer.Exit(1)


def _print_summary(res, path: Path) -> None:
    from rich.console import Console
    from rich.table import Table

    s = res.summary
    tab = Table(title=f"{res.design.name}: optimized at {s.operating_point} ({s.method}, {res.elapsed_s:.1f} s)")
    tab.add_column("quantity")
    tab.add_column("value", justify="right")
    rows = (
        ("feasible", "yes" if s.feasible else "NO"),
        ("binding constraint", s.binding_constraint),
        ("why", s.reason),
        ("bounds pressed against", ", ".join(s.bounds_active) or "none"),
        (f"total lift ({res.mission.vehicle.n_wings} wings)",
         f"{s.total_lift_N * 1e3:.1f} mN = {s.total_lift_gf:.2f} gf"),
        ("vehicle weight (wing mass counted)", f"{s.vehicle_weight_N * 1e3:.1f} mN = {s.vehicle_weight_gf:.2f} gf"),
        ("lift / weight", f"{s.lift_to_weight:.3f}"),
        ("flap frequency = crank speed", f"{s.frequency_hz:.3f} Hz (peak at {s.peak_frequency_hz:.3f} Hz)"),
        ("power per wing / actuator share", f"{s.mean_input_power_W:.4f} W / {s.power_share_W:.4f} W"),
        ("actuator output / electrical input", f"{s.actuator_power_W:.3f} W / {s.electrical_power_W:.3f} W"),
        ("flap amplitude / max rotation", f"{s.flap_amplitude_deg:.1f} deg / {s.max_rotation_deg:.2f} deg"),
        ("wing span x chord (AR), mass", f"{s.span_m * 1e3:.1f} x {s.chord_m * 1e3:.1f} mm ({s.aspect_ratio:.2f}), "
                                         f"{s.wing_mass_kg * 1e3:.3f} g"),
        ("holder inertia J_h", f"{s.holder_inertia_kg_m2:.4g} kg m^2"),
        ("K_f1, K_f2", f"{s.K_f1_Nm_per_rad:.4g} N m/rad, {s.K_f2_Nm_per_rad3:.4g} N m/rad^3"),
        ("K_r1, K_r3 (rotation, lock)", f"{s.K_r1_Nm_per_rad:.4g} N m/rad, {s.K_r3_Nm_per_rad:.4g} N m/rad"),
        ("K_r2", f"{s.K_r2_Nm_per_rad3:.4g} N m/rad^3"),
        ("endurance on the battery", f"{s.endurance_s / 60.0:.2f} min"),
        ("transient re-check", f"{'agrees' if s.verified else 'DISAGREES'} (lift {s.verify_lift_rel_diff:.1e}, "
                               f"power {s.verify_power_rel_diff:.1e})"),
        ("design file", str(path)),
    )
    for k, v in rows:
        tab.add_row(k, v)
    Console().print(tab)


@mission_app.command("show")
def mission_show(
    mission: Optional[Path] = MISSION_ARG,
    json_out: bool = typer.Option(False, "--json", help="Print the mission (SI) and what follows from it as JSON."),
):
    """Print a mission's keys (marking those the file gave), its vehicle mass and the actuator's two operating points."""
    from flapmech.design import default_design
    from flapmech.optimize.problem import operating_point

    m = resolve_mission(mission)
    ops = {name: operating_point(m, name).to_dict() for name in ("peak-power", "peak-efficiency")}
    g = default_design().environment.gravity_m_s2
    mass = m.vehicle.fixed_mass_kg
    if json_out:
        emit_json(dict(name=m.name, mission=m.to_dict(),
                       keys_from_file=None if m.keys_from_file is None else sorted(m.keys_from_file),
                       vehicle_mass_kg=mass, vehicle_weight_N=mass * g,
                       battery_energy_J=m.battery.energy_J, operating_points=ops))
        return
    from rich.console import Console
    from rich.table import Table

    tab = Table(title=f"mission {m.name}" + ("" if m.keys_from_file is None else f" ({mission})"))
    tab.add_column("key", no_wrap=True)
    tab.add_column("value", justify="right")
    tab.add_column("from")
    for key, value, src in mission_rows(m):
        tab.add_row(key, value, src)
    tab.add_row("vehicle mass (wings of the allowance)", f"{mass * 1e3:.2f} g", "derived")
    tab.add_row("vehicle weight", f"{mass * g / GRAM_FORCE_N:.2f} gf = {mass * g * 1e3:.1f} mN", "derived")
    tab.add_row("battery energy", f"{m.battery.energy_J:.0f} J", "derived")
    for name, op in ops.items():
        tab.add_row(f"{name}: crank speed", f"{op['crank_speed_hz']:.3f} Hz", "derived")
        tab.add_row(f"{name}: output, per wing", f"{op['actuator_power_W']:.3f} W, {op['power_share_W']:.3f} W",
                    "derived")
    Console().print(tab)


def mission_rows(m) -> list[tuple[str, str, str]]:
    """(key, value in its file unit, where it came from) for every key of the mission ``m``."""
    from dataclasses import fields

    from flapmech.cli.model_cmd import _with_unit
    from flapmech.optimize.mission import ALL_VARIABLE_NAMES, _VAR
    from flapmech.spec import to_display

    given = m.keys_from_file

    def source(key):
        if given is None:
            return "default"
        if key in given:
            return "file"
        if key in ("vehicle.motor_mass_kg", "vehicle.gearbox_mass_kg") and "actuator.motor" in given:
            return "motor"
        return "default"

    rows = [("name", m.name, "")]
    for sec in m.SECTIONS:
        obj = getattr(m, sec)
        for f in fields(obj):
            v, key = getattr(obj, f.name), f"{sec}.{f.name}"
            if v is None or key in ("battery.source", "battery.name"):  # the cell's label and references
                continue
            text = (f"{len(v)} points, {v[0][1]:g} to {v[-1][1]:g} V" if key == "battery.ocv_table"
                    else _with_unit(v, f.metadata, to_display))
            rows.append((key, text, source(key)))
    for name in ALL_VARIABLE_NAMES:
        r, meta = m.bounds[name], _VAR[name].meta
        if r is None:
            text = "auto"
        elif r[0] == r[1]:
            text = _with_unit(r[0], meta, to_display)
        else:
            text = f"{_with_unit(r[0], meta, to_display).split(' ')[0]} to {_with_unit(r[1], meta, to_display)}"
        rows.append((f"bounds.{name}", text, source(f"bounds.{name}")))
    return rows


@mission_app.command("export")
def mission_export(
    mission: Optional[Path] = MISSION_ARG,
    out: Optional[Path] = typer.Option(None, "--out", help="Write here instead of stdout."),
):
    """Write a mission as TOML (every key, with units and its meaning), e.g. the embedded default to start from."""
    from flapmech.files import check_output_file, write_text
    from flapmech.optimize.mission import mission_to_toml

    if out is not None:
        check_output_file(out, "--out", (".toml",), "mission file")
    text = mission_to_toml(resolve_mission(mission))
    if out is None:
        typer.echo(text, nl=False)
    else:
        write_text(out, text, "--out")


@mission_app.command("validate")
def mission_validate(mission: Path = typer.Argument(..., help="Mission TOML file to check.")):
    """Check a mission file; exit status 0 if valid, 2 with a one-line reason naming the file and key if not."""
    m = resolve_mission(mission)
    typer.echo(f"{mission}: valid mission '{m.name}'")
