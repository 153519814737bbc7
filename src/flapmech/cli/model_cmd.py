"""Commands on the wing model: ``simulate``, ``design show|export|validate``, ``reproduce``."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Optional

import typer

from flapmech.cli.app import app, compile_notice, emit_json, resolve_design
from flapmech.cli.options import quantity

design_app = typer.Typer(help="Show, export or validate a design file.", no_args_is_help=True)
app.add_typer(design_app, name="design")

DESIGN_ARG = typer.Argument(None, help="Design TOML file (default: the embedded paper vehicle).",
                            show_default=False)


#: What ``--plot FILE`` may end in (matplotlib's raster and vector formats).
FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".tif", ".tiff", ".webp")


@app.command("simulate")
def simulate_cmd(
    design: Optional[Path] = DESIGN_ARG,
    freq: Optional[float] = typer.Option(None, "--freq", metavar="HZ", parser=quantity("Hz", "--freq"),
                                         help="Drive frequency, e.g. 9.2 or '9.2 Hz' (default: the design's)."),
    cycles: float = typer.Option(20, "--cycles", parser=quantity("1", "--cycles"),
                                 help="Drive periods to simulate from rest (a number; > 0)."),
    json_out: bool = typer.Option(False, "--json", help=(
        "Print one JSON object (SI) instead of a table; its warnings list the limits the last cycle passes.")),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the Fig. 6 time histories to this PNG/SVG."),
):
    """Simulate one wing from rest (Fig. 6) and report its last cycle: amplitude, rotation, lift, power; a warning
    where the wing flaps past 90 deg or draws more than the default mission's actuator share."""
    from flapmech.optimize.problem import default_power_share_W, operating_warnings
    from flapmech.solvers.simulate import simulate
    from flapmech.files import check_output_file, save_figure

    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    d = resolve_design(design)
    compile_notice()
    sim = simulate(d, freq, cycles)
    if plot is not None:
        save_figure(sim.plot(), plot, "--plot", dpi=150)
    sim = replace(sim, warnings=tuple(operating_warnings(sim.flap_amplitude_deg, sim.mean_input_power_W,
                                                         default_power_share_W())))
    if json_out:
        emit_json(sim.to_dict())
        return
    from rich.console import Console
    from rich.table import Table

    tab = Table(title=f"{d.name} at {sim.frequency_hz:g} Hz, last of {cycles:g} cycles (one wing)")
    tab.add_column("quantity")
    tab.add_column("value", justify="right")
    tab.add_row("flap amplitude", f"{sim.flap_amplitude_deg:.2f} deg")
    tab.add_row("max rotation", f"{sim.max_rotation_deg:.2f} deg")
    tab.add_row("mean lift", f"{sim.mean_lift_N*1e3:.3f} mN ({sim.mean_lift_N/9.80665*1e3:.2f} gf)")
    tab.add_row("mean input power", f"{sim.mean_input_power_W:.4f} W")
    tab.add_row("mean aero power", f"{sim.mean_aero_power_W:.4f} W")
    tab.add_row("cycle-to-cycle change", f"{sim.cycle_to_cycle_change:.2e}")
    Console().print(tab)
    for w in sim.warnings:
        typer.echo(f"flapmech: warning: {w}", err=True)
    if not sim.converged:
        typer.echo(f"warning: integrator stopped early: {sim.message}", err=True)


@design_app.command("show")
def design_show(design: Optional[Path] = DESIGN_ARG,
                json_out: bool = typer.Option(False, "--json", help=(
                    "Print one JSON object (SI): name, design (every key, by section), keys_from_file (the "
                    "keys the file gave; null for the embedded default), model (the resolved model: the derived "
                    "mass, centre of mass and inertias of Eq. 13 with the keys it uses) and "
                    "natural_frequencies_hz (linear, lock off)."))):
    """Print every key of a design in its file unit (marking those the file gave), then its derived mass,
    inertias and linear natural frequencies."""
    from flapmech.dynamics.model import Oscillator

    d = resolve_design(design)
    osc = Oscillator.from_design(d)
    f_n = osc.linear_natural_frequencies_hz()
    given = d.keys_from_file
    if json_out:
        emit_json(dict(name=d.name, design=d.to_dict(),
                       keys_from_file=None if given is None else sorted(given),
                       model=osc.model_dict(), natural_frequencies_hz=list(f_n)))
        return
    from rich.console import Console
    from rich.table import Table

    tab = Table(title=f"design {d.name}" + ("" if given is None else f" ({design})"))
    tab.add_column("key (design export says what each means)")
    tab.add_column("value", justify="right")
    tab.add_column("from")
    for key, value in design_rows(d, osc):
        src = ("derived" if key.startswith("model.") else "embedded default" if given is None
               else "file" if key in given else "default")
        tab.add_row(key, value, src)
    tab.add_row("natural frequencies (linear, lock off)", ", ".join(f"{x:.4g} Hz" for x in f_n), "derived")
    Console().print(tab)


def design_rows(d, osc) -> list[tuple[str, str]]:
    """(key, value with unit) for every key of ``d``, then every key its model derives (``model.*``)."""
    from dataclasses import fields

    from flapmech.design import SECTIONS
    from flapmech.spec import to_display

    rows, names = [], set()
    for sec in SECTIONS:
        for f in fields(getattr(d, sec)):
            v = getattr(getattr(d, sec), f.name)
            if v is None:
                continue
            names.add(f.name)
            rows.append((f"{sec}.{f.name}", _with_unit(v, f.metadata, to_display)))
    units = {"wing_mass_kg": ("kg", "g"), "com_chord_offset_m": ("m", "mm")}
    for k, v in osc.model_dict().items():
        if k in names or k in ("drive_amplitude_rad", "aero_model"):
            continue  # the design's own keys, shown above
        si, shown = units.get(k, ("kg*m**2", None))
        meta = {"unit": si, "toml_unit": shown}
        rows.append((f"model.{k}", _with_unit(v, meta, to_display) if isinstance(v, float) else str(v)))
    return rows


def _with_unit(v, meta, to_display) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, (tuple, list)):  # a list-valued key (aero.terms)
        return ", ".join(str(x) for x in v)
    if meta.get("integer") or isinstance(v, int):
        return str(int(v))
    unit = meta.get("toml_unit") or meta["unit"]
    x = to_display(v, meta["unit"], unit) if meta.get("toml_unit") else v
    unit = "" if unit == "1" else " " + unit.replace("**", "^").replace("*", " ")
    return f"{x:.6g}{unit}"


@design_app.command("export")
def design_export(design: Optional[Path] = DESIGN_ARG,
                  out: Optional[Path] = typer.Option(None, "--out", help="Write here instead of stdout.")):
    """Write a design as TOML (every key, with units), e.g. the embedded default to start from."""
    from flapmech.design import design_to_toml
    from flapmech.files import check_output_file, write_text

    if out is not None:
        check_output_file(out, "--out", (".toml",), "design file")
    text = design_to_toml(resolve_design(design))
    if out is None:
        typer.echo(text, nl=False)
    else:
        write_text(out, text, "--out")


@design_app.command("validate")
def design_validate(design: Path = typer.Argument(..., help="Design TOML file to check.")):
    """Check a design file; exit status 0 if valid, 2 with a one-line reason if not."""
    d = resolve_design(design)
    typer.echo(f"{design}: valid design '{d.name}'")


@app.command("reproduce")
def reproduce_cmd(out: Path = typer.Option(Path("flapmech-report"), "--out", help="Output folder."),
                  quiet: bool = typer.Option(False, "--quiet", help="No progress lines on stderr (one a step, with the time since the start).")):
    """Reproduce the paper's method on the embedded default and write figures and numbers to OUT."""
    from flapmech.files import staged_folder
    from flapmech.report.reproduce import reproduce

    # written into a staging folder beside OUT and moved in when complete: an error or Ctrl-C
    # leaves OUT as it was
    if not quiet:
        compile_notice()
    with staged_folder(out, "--out") as stage:
        reproduce(stage, progress=not quiet)
    if not quiet:
        typer.echo(f"wrote {out / 'report.html'}")


@app.command("report")
def report_cmd(design: Path = typer.Argument(..., help="Design TOML file to report on."),
               out: Path = typer.Option(Path("flapmech-report"), "--out", help="Output folder."),
               quiet: bool = typer.Option(False, "--quiet", help="No progress lines on stderr (one a step, with the time since the start).")):
    """Write the report of any design to OUT: mass budget, aerodynamics, its steady state, frequency response,
    time simulation, motor, linkage, drive train, the design table and the paper's numbers that apply."""
    from flapmech.files import staged_folder
    from flapmech.report.design import design_report

    d = resolve_design(design)  # a bad file fails here, before anything is written
    if not quiet:
        compile_notice()
    with staged_folder(out, "--out") as stage:
        design_report(d, stage, progress=not quiet, source=str(design))
        import json

        warns = json.loads((stage / "summary.json").read_text()).get("steady_state", {}).get("warnings", [])
    for w in warns:
        typer.echo(f"flapmech: warning: {w}", err=True)
    if not quiet:
        typer.echo(f"wrote {out / 'report.html'}")
