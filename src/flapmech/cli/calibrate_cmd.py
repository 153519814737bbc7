"""``flapmech calibrate``: fit design keys to measurements of the built wing, or vehicle keys to a bench test."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Optional

import typer

from flapmech.cli.app import app, compile_notice, emit_json, resolve_design
from flapmech.cli.model_cmd import FIGURE_SUFFIXES
from flapmech.errors import ConvergenceError, InputError
from flapmech.files import check_output_file, save_figure


def _same_file(a: Path, b: Path) -> bool:
    if a.exists() and b.exists():
        return a.samefile(b)
    return a.resolve() == b.resolve()


@app.command("calibrate")
def calibrate_cmd(
    design: Path = typer.Argument(..., help="Design or vehicle TOML file to start from (its other keys are kept).",
                                  show_default=False),
    data: Path = typer.Argument(..., help=(
        "Measurement CSV: frequency_hz and measured quantities (flap_amplitude_deg, flap_amplitude_pp_deg, "
        "rotation_max_deg, mean_lift_N, total_lift_N, mean_input_power_W), each optionally with <name>_std; "
        "or, of a vehicle on its bench supply, supply_voltage_V and those quantities, frequency_hz (the crank "
        "speed) and electrical_power_W among them; or a time series t_s, theta_deg, psi_deg[, lift_N] "
        "(docs/calibration.md)."), show_default=False),
    fit: str = typer.Option(..., "--fit", metavar="KEY[,KEY...]", help=(
        "Comma-separated dotted design keys to fit, e.g. springs.K_f1_Nm_per_rad,wing.holder_inertia_kg_m2; "
        "against a vehicle's rows at supply voltages also drive-train keys, e.g. motor.resistance_ohm (unset: "
        "the motor preset's value is the start); each stays within its allowed range.")),
    out: Path = typer.Option(..., "--out", help="Write the calibrated design (or vehicle) to this TOML file; "
                                                "never the input."),
    json_out: bool = typer.Option(False, "--json", help=(
        "Print one JSON object (SI): converged, message, parameters (key -> value, std, ci95_low, ci95_high, "
        "identifiable, start; std and interval null where not identifiable), correlation (in the order of "
        "--fit), residual_rms (per quantity, in its unit), points_used, design_file (empty when not converged: "
        "nothing is written), then data_file, notes, residual_rms_start, reduced_chi_square, "
        "std_scaled_by_residuals, singular_value_ratio, values_used, evaluations, steady_solves and points "
        "(per frequency, or per supply voltage with supply_voltage_V and the predicted crank speed frequency_hz: "
        "measured, measured_std, predicted_start, predicted). Exit status 0 even when the fit "
        "did not converge (converged is false); without --json that is 1.")),
    plot: Optional[Path] = typer.Option(None, "--plot", help=(
        "Write measured (with error bars) against predicted, before and after the fit, to this PNG/SVG.")),
):
    """Calibrate design or vehicle keys to measurements: weighted least squares on periodic steady states.

    The wing's at the measured drive frequencies, or a vehicle's drive train's at the measured supply
    voltages (a supply_voltage_V column: a bench test of the built vehicle)."""
    from flapmech.calibrate import calibrate, fit_keys, load_measurements
    from flapmech.vehicle import load_vehicle_or_none

    if out.suffix.lower() != ".toml":
        raise InputError(f"unknown output type {out.suffix or '(none)'!r}; allowed .toml", source=f"--out {out}")
    for given, what in ((design, "the design file"), (data, "the measurement file")):
        if _same_file(out, given):
            raise InputError(f"is {what}; a calibration never overwrites its input: give another name",
                             source=f"--out {out}")
    check_output_file(out, "--out", (".toml",), "design file")
    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    start = resolve_design(design)
    start = load_vehicle_or_none(design) or start
    keys = fit_keys(fit.split(","), start)
    measured = load_measurements(data)
    compile_notice()
    cal = calibrate(start, measured, keys)
    cal = dataclasses.replace(cal, data_file=str(data))
    if cal.converged:
        cal.design.save(out)
        cal = dataclasses.replace(cal, design_file=str(out))
    if plot is not None:
        save_figure(cal.plot(), plot, "--plot", dpi=150)
    if json_out:
        emit_json(cal.to_dict())
        return
    _print(cal, start.name)
    if not cal.converged:
        raise ConvergenceError(f"{cal.message}; nothing written to {out}")


def _print(cal, name: str) -> None:
    from flapmech.calibrate.keys import key_metadata
    from flapmech.calibrate.result import format_value as fmt

    lines = [f"{name}: calibrated to {cal.values_used} values at {cal.points_text()} "
             f"({'converged' if cal.converged else 'NOT converged'})"]
    for i, k in enumerate(cal.keys):
        unit = key_metadata(k, cal.design)["unit"]
        if cal.identifiable[i]:
            lines.append(f"  {k} = {fmt(cal.value[i])} +- {fmt(cal.std[i])} {unit} (95 %: {fmt(cal.ci95_low[i])} "
                         f"to {fmt(cal.ci95_high[i])}; start {fmt(cal.start[i])})")
        else:
            lines.append(f"  {k} = {fmt(cal.value[i])} {unit}: NOT identifiable (start {fmt(cal.start[i])})")
    if len(cal.keys) > 1:
        lines.append("correlation: " + "; ".join(
            f"{cal.keys[i]} with {cal.keys[j]} {cal.correlation[i, j]:+.3f}"
            for i in range(len(cal.keys)) for j in range(i + 1, len(cal.keys))))
    lines.append("residuals, root mean square, before -> after the fit:")
    for q, v in cal.residual_rms.items():
        lines.append(f"  {q}: {fmt(cal.residual_rms_start[q])} -> {fmt(v)}")
    how = "scaled by the residual variance" if cal.std_scaled_by_residuals else "from the stated uncertainties"
    lines.append(f"reduced chi-square {cal.reduced_chi_square:.3g}; standard errors {how}")
    lines += [f"not identifiable: {n}" for n in cal.notes]
    if cal.design_file:
        lines.append(f"wrote {cal.design_file}")
    typer.echo("\n".join(lines))
