"""``flapmech motor``: steady-state operating points of a motor + gearbox (paper Sec. IV, Fig. 9)."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json
from flapmech.errors import InputError, check_range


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


@app.command("motor")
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
