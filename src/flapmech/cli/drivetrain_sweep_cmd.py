"""``flapmech drivetrain-sweep``: the drive train's operating points against supply voltage (or any parameter)."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json
from flapmech.cli.options import quantity
from flapmech.units import to_si
from flapmech.errors import InputError

_HELP = (
    "Periodic operating points of the coupled drive train (motor, crank, double four-bar, both wings) "
    "against the supply voltage, or another motor parameter, by pseudo-arclength continuation through "
    "folds, each point labelled stable or unstable from its Floquet multipliers.\n\n"
    "It starts from the resonant operating point and from the one a start from rest reaches, at the motor's "
    "own voltage, and follows each up and down until it leaves the range. Where two stable points exist at "
    "one voltage (between the folds), which one the vehicle runs on depends on how it was started."
)


@app.command("drivetrain-sweep", help=_HELP)
def drivetrain_sweep_command(
    design: Annotated[Optional[Path], typer.Argument(
        metavar="[DESIGN]", show_default=False,
        help="Design TOML file of one wing. Default: the embedded paper vehicle.")] = None,
    motor: Annotated[str, typer.Option(
        "--motor", metavar="PRESET|FILE", help="Motor + gearbox preset or TOML file. Default: kp00.")] = "kp00",
    voltage_min: Annotated[Optional[float], typer.Option(
        "--voltage-min", metavar="V", parser=quantity("V", "--voltage-min"),
        help="Lowest supply voltage, e.g. 2 or '2 V', > 0, at most the motor's. "
             "Default: 0.6 x the motor's voltage.")] = None,
    voltage_max: Annotated[Optional[float], typer.Option(
        "--voltage-max", metavar="V", parser=quantity("V", "--voltage-max"),
        help="Highest supply voltage, e.g. 4.5 or '4.5 V', at least the motor's. "
             "Default: 1.4 x the motor's voltage.")] = None,
    parameter: Annotated[str, typer.Option(
        "--parameter", metavar="NAME",
        help="Continue in this motor field (e.g. gear_ratio), flywheel_inertia_kg_m2 or design key as "
             "section.key (e.g. springs.K_f1_Nm_per_rad) instead of the voltage, with --min/--max.")]
        = "voltage_V",
    value_min: Annotated[Optional[str], typer.Option(
        "--min", metavar="X",
        help="With --parameter: the lowest value, in the field's SI unit or with units. "
             "Default: 0.6 x the motor's.")]
        = None,
    value_max: Annotated[Optional[str], typer.Option(
        "--max", metavar="X",
        help="With --parameter: the highest value, in the field's SI unit or with units. "
             "Default: 1.4 x the motor's.")] = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="FILE.csv|FILE.nc", help="Write the points (one row each) as CSV or NetCDF.")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar="FILE.png", help="Write crank speed, lift and electrical power against the "
                                           "parameter; unstable points dashed, folds marked.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the points as one JSON object (SI).")] = False,
) -> None:
    from flapmech.actuator.motor import load_motor
    from flapmech.cli.app import compile_notice, resolve_design
    from flapmech.cli.progress import stage
    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.files import atomic_output, check_output_file, save_figure
    from flapmech.solvers.drivetrain import drivetrain_continuation
    from flapmech.vehicle import VehicleParts

    if out is not None:
        check_output_file(out, "--out", (".csv", ".nc"), "points file")
    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    wing = resolve_design(design)
    model = load_motor(motor)
    base, lo_v, hi_v = _value_range(wing, model, parameter, (voltage_min, voltage_max), (value_min, value_max))
    compile_notice()
    progress = None
    if not sys.stderr.isatty():  # a log or a pipe: one stage line here and one when done
        stage(f"continuation in {parameter} from {lo_v:.4g} to {hi_v:.4g}")
    elif not as_json:
        def progress(n, value):
            sys.stderr.write(f"\rflapmech: continuation, {n} points, {parameter} = {value:.4g}   ")
            sys.stderr.flush()

    sweep = drivetrain_continuation(VehicleParts(wing, model), parameter=parameter, value_range=(lo_v, hi_v),
                                    progress=progress)
    if progress is not None:
        sys.stderr.write("\n")
    elif not sys.stderr.isatty():
        stage(f"continuation done: {len(sweep.parameter_value)} points")
    if out is not None:
        with atomic_output(out) as tmp:
            if out.suffix.lower() == ".nc":
                sweep.to_xarray().to_netcdf(tmp)
            else:
                sweep.to_xarray().to_dataframe().to_csv(tmp, index=False)
    if plot is not None:
        from flapmech.dynamics.model import Oscillator
        from flapmech.optimize.mission import default_mission

        # the default mission's vehicle with two wings of this design (the optimizer's weight)
        weight = (default_mission().vehicle.mass_kg(Oscillator.from_design(wing).mass.mass_kg)
                  * wing.environment.gravity_m_s2)
        save_figure(sweep.plot(value_range=(lo_v, hi_v), weight_N=weight, title=wing.name),
                    plot, "--plot", dpi=150)
    if as_json:
        emit_json(sweep.to_dict())
        return
    _print(wing, model, sweep, parameter, base, (lo_v, hi_v), (out, plot))


def _value_range(wing, model, parameter, voltage, value):
    """(the parameter's own value, lowest, highest): the options given, else 0.6 and 1.4 x its own
    value; --voltage-min/--voltage-max go with the voltage, --min/--max with another parameter."""
    from flapmech.solvers.drivetrain.continuation import parameter_start_value

    if parameter == "voltage_V":
        (lo_v, hi_v), other = voltage, value
        if other != (None, None):
            raise InputError("--min/--max go with --parameter; for the voltage use --voltage-min/--voltage-max",
                             key="--min")
    else:
        (lo_v, hi_v), other = value, voltage
        if other != (None, None):
            raise InputError("--voltage-min/--voltage-max go with the voltage; with --parameter use --min/--max",
                             key="--voltage-min")
    try:
        base = parameter_start_value(wing, model, 0.0, parameter)
    except InputError as err:
        raise InputError(str(err).split(": ", 1)[-1], key="--parameter") from None
    if parameter != "voltage_V":  # --min/--max: a bare number in the parameter's SI unit, or a quantity of its kind
        unit = _unit_of(wing, parameter)
        lo_v, hi_v = (None if v is None else to_si(v.strip(), unit, key=k) for v, k in zip(value, ("--min", "--max")))
    return base, 0.6 * base if lo_v is None else lo_v, 1.4 * base if hi_v is None else hi_v


#: The SI unit of a motor field, by the suffix its name carries (flapmech's naming: value_unit)
_SUFFIX_UNITS = (("_Nm_per_A", "N*m/A"), ("_V_s_per_rad", "V*s/rad"), ("_Nms_per_rad", "N*m*s/rad"),
                 ("_kg_m2", "kg*m**2"), ("_ohm", "ohm"), ("_kg", "kg"), ("_V", "V"), ("_A", "A"), ("_hz", "Hz"))


def _unit_of(wing, parameter: str) -> str:
    """The SI unit (pint syntax) of a continuation parameter: a design key's own, else its name's suffix,
    else dimensionless (a ratio)."""
    import dataclasses

    if "." in parameter:
        section, key = parameter.split(".", 1)
        fields = {f.name: f for f in dataclasses.fields(getattr(wing, section))}
        return fields[key].metadata.get("unit") or "1"
    return next((u for suffix, u in _SUFFIX_UNITS if parameter.endswith(suffix)), "1")


def _print(wing, model, sweep, parameter, base, value_range, paths) -> None:
    """The points' summary, the operating points at the parameter's own value, the message."""
    from rich.console import Console

    console = Console(file=sys.stdout)
    console.print(f"{wing.name} on {model.name}: {sweep.parameter_value.size} operating points, "
                  f"{int(sweep.stable.sum())} stable; folds at {', '.join(f'{v:.4g}' for v in sweep.fold_values)}")
    lo_v, hi_v = value_range
    for row in sweep.states_at(base) if lo_v <= base <= hi_v else []:
        console.print(f"  at {parameter} = {base:.4g}: crank {row['mean_crank_speed_hz']:.4g} Hz, lift "
                      f"{1e3 * row['total_lift_N']:.4g} mN, {row['electrical_power_W']:.3g} W, "
                      f"{'stable' if row['stable'] else 'unstable'}")
    console.print(sweep.message)
    for path in paths:
        if path is not None:
            console.print(f"wrote {path}")
