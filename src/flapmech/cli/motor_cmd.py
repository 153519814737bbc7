"""``flapmech motor``: steady-state operating points of a motor + gearbox (paper Sec. IV, Fig. 9), and
``flapmech motor export``: a motor file to start your own from."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer
from typer.core import TyperGroup

from flapmech.cli.app import app, emit_json
from flapmech.errors import InputError, check_range


class _MotorGroup(TyperGroup):
    """``flapmech motor [PRESET|FILE] [OPTIONS]`` is ``flapmech motor points ...``: the operating
    points stay one word away while ``export`` sits beside them."""

    def parse_args(self, ctx, args):
        if not args or (args[0] not in self.commands and args[0] not in ("--help", "-h")):
            args = ["points", *args]
        return super().parse_args(ctx, args)


motor_app = typer.Typer(
    cls=_MotorGroup,
    help="Motor + gearbox: the operating points of Fig. 9 (`flapmech motor [PRESET|FILE]` is "
         "`flapmech motor points ...`) and a motor file to start your own from (`flapmech motor export`).")
app.add_typer(motor_app, name="motor")


def _parse_voltage(text: str) -> float:
    """A voltage in V from ``"3.3"`` or a string with units (``"3300 mV"``)."""
    try:
        value = float(text)
    except ValueError:
        try:
            import pint

            value = float(pint.UnitRegistry().Quantity(text).to("V").magnitude)
        except Exception:
            raise InputError(f"{text!r} is not a voltage; give volts, e.g. 3.3 or '3.3 V'", key="--voltage") from None
    return check_range(value, "--voltage", 0.0, float("inf"), lo_open=True, hi_open=True, unit="V")


@motor_app.command("points")
def motor_command(
    motor: Annotated[str, typer.Argument(
        metavar="[PRESET|FILE]",
        help="Motor preset name (kp00) or path to a motor TOML file (electrical or catalogue form).")] = "kp00",
    voltage: Annotated[Optional[str], typer.Option(
        "--voltage", metavar="V",
        help="Supply voltage in volts (a number or a string with units, e.g. '3.3 V'); must be > 0. "
             "Default: the voltage in the preset or file (3.3 V for kp00).")] = None,
    as_json: Annotated[bool, typer.Option(
        "--json",
        help="Print one JSON object (operating points in W, Hz, N m; parameters in SI) instead of a table. "
             "Default: off.")] = False,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar="FILE.png",
        help="Also write the Fig. 9 figure (output power and efficiency against crank speed, with and "
             "without transmission friction) to this image file. Default: no figure.")] = None,
) -> None:
    """Peak power and peak efficiency operating points of a DC motor and two-stage gearbox (Fig. 9).

    Speeds are crank speeds in Hz (cycles/s); torques are at the crank in N m.
    """
    from flapmech.actuator.motor import load_motor, motor_curves
    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.files import check_output_file

    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    model = load_motor(motor)
    if voltage is not None:
        model = model.with_voltage(_parse_voltage(voltage))
    curves = motor_curves(model)
    op = curves.operating_points
    params = {
        "voltage_V": model.voltage_V,
        "resistance_ohm": model.resistance_ohm,
        "torque_constant_Nm_per_A": model.torque_constant_Nm_per_A,
        "back_emf_constant_V_s_per_rad": model.back_emf_constant_V_s_per_rad,
        "gear_ratio": model.gear_ratio,
        "friction_crank_Nms_per_rad": model.crank_friction_Nms_per_rad,
    }
    if plot is not None:
        _write_plot(curves, plot)
    if as_json:
        payload = {"motor": model.name, **op.to_dict(),
                   "peak_power_without_transmission_friction_W": curves.operating_points_frictionless.peak_power_W,
                   "parameters": params}
        if plot is not None:
            payload["plot"] = str(plot)
        emit_json(payload)
        return
    _print_table(model, op, curves.operating_points_frictionless.peak_power_W, params, plot)


def _write_plot(curves, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from flapmech.files import save_figure

    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    FigureCanvasAgg(fig)
    curves.plot(fig.add_subplot())
    save_figure(fig, path, "--plot", dpi=150)


def _print_table(model, op, frictionless_peak_W, params, plot) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{model.name} at {model.voltage_V:g} V (crank side)")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("unit")
    rows = [
        ("peak output power P_o*", f"{op.peak_power_W:.4g}", "W"),
        ("  at crank speed", f"{op.peak_power_crank_hz:.4g}", "Hz"),
        ("peak efficiency eta*", f"{op.peak_efficiency:.4g}", "-"),
        ("  at crank speed", f"{op.peak_efficiency_crank_hz:.4g}", "Hz"),
        ("  output power there", f"{op.power_at_peak_efficiency_W:.4g}", "W"),
        ("peak power, B_i = B_s = 0", f"{frictionless_peak_W:.4g}", "W"),
        ("no-load crank speed", f"{op.no_load_crank_hz:.4g}", "Hz"),
        ("stall torque at crank", f"{op.stall_torque_Nm:.4g}", "N m"),
        ("resistance R_m", f"{params['resistance_ohm']:.4g}", "ohm"),
        ("torque constant K_m", f"{params['torque_constant_Nm_per_A']:.4g}", "N m/A"),
        ("back-EMF constant K_b", f"{params['back_emf_constant_V_s_per_rad']:.4g}", "V s/rad"),
        ("gear ratio n", f"{params['gear_ratio']:.4g}", "-"),
        ("crank friction B_1 (Eq. 27)", f"{params['friction_crank_Nms_per_rad']:.4g}", "N m s/rad"),
    ]
    for row in rows:
        table.add_row(*row)
    console = Console(file=sys.stdout)
    console.print(table)
    if plot is not None:
        console.print(f"wrote {plot}")


FORMS = ("electrical", "datasheet")


@motor_app.command("export")
def motor_export(
    motor: Annotated[str, typer.Argument(
        metavar="[PRESET|FILE]", help="Motor preset name (kp00) or motor TOML file to write out.")] = "kp00",
    form: Annotated[str, typer.Option(
        "--form", metavar="FORM",
        help="electrical: every key of the model (R_m, K_m, K_b, the frictions, inertias, masses), each with "
             "its unit and meaning, loading back to the same motor; datasheet: the six keys a datasheet "
             "gives (voltage, no-load speed, resistance, stall torque, motor mass, gear ratio) filled in "
             "from this motor, and every default the form takes for the rest. Default: electrical.")] = "electrical",
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="FILE.toml", help="Write the file here. Default: print it on stdout.")] = None,
) -> None:
    """Write a motor file: every key with its unit and meaning (a comment per key)."""
    from flapmech.actuator.motor import load_motor
    from flapmech.actuator.motor.motor_file import datasheet_toml, motor_toml
    from flapmech.files import check_output_file, write_text

    if form not in FORMS:
        raise InputError(f"{form!r} is not a form; allowed: {', '.join(FORMS)}", key="--form")
    if out is not None:
        check_output_file(out, "--out", (".toml",))
    model = load_motor(motor)
    header = (f"# Motor file of {model.name}: flapmech motor export, {form} form.\n"
              "# Numbers are SI in the unit the key names; strings with units (\"5 g\") are converted at\n"
              "# load. Use it with `flapmech motor FILE` or as a mission's actuator.motor.\n")
    text = header + (motor_toml(model) if form == "electrical" else datasheet_toml(model))
    if out is None:
        sys.stdout.write(text)
        return
    write_text(out, text, "--out")
    typer.echo(f"wrote {out}")
