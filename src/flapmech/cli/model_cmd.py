"""Commands on the wing model: ``simulate``, ``design show|export|validate``, ``reproduce``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from flapmech.cli.app import all_keys, app, compile_notice, emit_json, resolve_design

design_app = typer.Typer(help="Show, export or validate a design file.", no_args_is_help=True)
app.add_typer(design_app, name="design")

DESIGN_ARG = typer.Argument(None, help="Design TOML file (default: the embedded paper vehicle).",
                            show_default=False)


#: What ``--plot FILE`` may end in (matplotlib's raster and vector formats).
FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".tif", ".tiff", ".webp")


@app.command("simulate")
def simulate_cmd(
    design: Optional[Path] = DESIGN_ARG,
    freq: Optional[float] = typer.Option(None, "--freq", help="Drive frequency in Hz (default: the design's)."),
    cycles: float = typer.Option(20, "--cycles", help="Drive periods to simulate from rest."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object (SI) instead of a table."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the Fig. 6 time histories to this PNG/SVG."),
):
    """Simulate one wing from rest (Fig. 6) and report its last cycle: amplitude, rotation, lift, power."""
    from flapmech.dynamics.simulate import simulate
    from flapmech.files import check_output_file, save_figure

    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    d = resolve_design(design)
    compile_notice()
    sim = simulate(d, freq, cycles)
    if plot is not None:
        save_figure(sim.plot(), plot, "--plot", dpi=150)
    if json_out:
        emit_json(sim.to_dict())
        return
    from rich.console import Console
    from rich.table import Table

    tab = Table(title=f"{d.name} at {sim.frequency_hz:g} Hz, last of {cycles:g} cycles (one wing)")
    tab.add_column("quantity")
    tab.add_column("value", justify="right")
    tab.add_row("flap amplitude", f"{sim.flap_amplitude_deg:.2f} deg")
    tab.add_row("max rotation", f"{sim.rotation_max_deg:.2f} deg")
    tab.add_row("mean lift", f"{sim.mean_lift_N*1e3:.3f} mN ({sim.mean_lift_N/9.80665*1e3:.2f} gf)")
    tab.add_row("mean input power", f"{sim.mean_input_power_W:.4f} W")
    tab.add_row("mean aero power", f"{sim.mean_aero_power_W:.4f} W")
    tab.add_row("cycle-to-cycle change", f"{sim.cycle_to_cycle_change:.2e}")
    Console().print(tab)
    if not sim.converged:
        typer.echo(f"warning: integrator stopped early: {sim.message}", err=True)


@design_app.command("show")
def design_show(design: Optional[Path] = DESIGN_ARG,
                json_out: bool = typer.Option(False, "--json", help=(
                    "Print the design (SI), keys_from_file (the keys the file gave; null for the embedded "
                    "default), the resolved model and the natural frequencies as JSON."))):
    """Print a design's keys (marking those the file gave), its derived mass, inertias and natural frequencies."""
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
    tab.add_column("key")
    tab.add_column("value (SI)", justify="right")
    tab.add_column("from")
    for key in all_keys(d):
        sec, name = key.split(".")
        v = getattr(getattr(d, sec), name)
        src = "embedded default" if given is None else ("file" if key in given else "default")
        tab.add_row(key, f"{v:.6g}" if isinstance(v, float) else str(v), src)
    for k, v in osc.model_dict().items():
        tab.add_row(k, f"{v:.6g}" if isinstance(v, float) else str(v), "derived")
    tab.add_row("natural frequencies (lock off, linear)", ", ".join(f"{x:.3f} Hz" for x in f_n), "derived")
    Console().print(tab)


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
                  quiet: bool = typer.Option(False, "--quiet", help="No progress output.")):
    """Reproduce the paper's method on the embedded default and write figures and numbers to OUT."""
    from flapmech.files import staged_folder
    from flapmech.report.reproduce import reproduce

    # written into a staging folder beside OUT and moved in when complete: an error or Ctrl-C
    # leaves OUT as it was
    if not quiet:
        compile_notice()
    with staged_folder(out, "--out") as stage:
        reproduce(stage, progress=False if quiet else None)
    if not quiet:
        typer.echo(f"wrote {out / 'report.html'}")
