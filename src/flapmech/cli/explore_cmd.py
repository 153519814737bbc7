"""``flapmech explore`` (a design-space study, resumable, on processes or Dask) and ``explore-plot``."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app
from flapmech.errors import InputError


@app.command("explore")
def explore_command(
    spec: Annotated[Path, typer.Argument(
        metavar="SPEC.toml", show_default=False,
        help="Study spec: the base design, the varied design keys with their ranges, the sampling (grid, lhs, "
             "sobol) and what to compute per point (steady or peak). See examples/explore-wing-size.toml.")],
    out: Annotated[Path, typer.Option(
        "--out", metavar="RESULTS.nc|RESULTS.zarr", show_default=False,
        help="Results file (.nc: netCDF3; .zarr needs the zarr package). Finished points are journaled in "
             "RESULTS.nc.journal as they come; rerunning the same command resumes a killed run. Required.")],
    scheduler: Annotated[str, typer.Option(
        "--scheduler", metavar="processes|local|serial|tcp://HOST:PORT",
        help="Where points run: 'processes' (local process pool), 'local' (a dask.distributed LocalCluster), "
             "'serial' (this process) or the address of a running Dask scheduler. Default: processes.")] = "processes",
    workers: Annotated[Optional[int], typer.Option(
        "--workers", metavar="N",
        help="Worker processes for 'processes' and 'local', in [1, 4096]. Default: all local cores.")] = None,
    batch_size: Annotated[Optional[int], typer.Option(
        "--batch-size", metavar="N",
        help="Most points per task, in [1, 100000] (smaller when there are few points). Default: the "
             "spec's batch_size, else 16.")] = None,
    quiet: Annotated[bool, typer.Option(
        "--quiet", help="No progress lines on stderr. Default: off.")] = False,
) -> None:
    """Run a design-space study: every point's steady state (or resonance peak), wing mass and status, as an xarray Dataset.

    Points that fail are recorded (status not_converged / invalid_design / error, with the reason) and never stop the study. A killed run resumes when the same command is run again; a spec that changed since RESULTS was started is refused.
    """
    from flapmech.explore import ExploreError, load_study, run_study
    from flapmech.explore.schedulers import scheduler_from_text

    if batch_size is not None and not 1 <= batch_size <= 100_000:
        raise InputError(f"{batch_size} is out of range; allowed [1, 100000]", key="--batch-size")
    from flapmech.cli.app import compile_notice, note
    from flapmech.cli.progress import counter

    where = scheduler_from_text(scheduler, workers)
    study = load_study(spec)
    if study.defaults_taken:
        meaning = {"base": "base = the embedded default design", "sampling": 'sampling = "grid"',
                   "compute": "compute = steady at each point's drive frequency",
                   "batch_size": f"batch_size = {study.batch_size}"}
        note(f"{spec}: not given, so " + "; ".join(meaning[k] for k in study.defaults_taken))
    if not quiet:
        compile_notice()
    try:
        run = run_study(study, out, scheduler=where, batch_size=batch_size,
                        progress=counter(f"{study.name} ({study.compute.kind} on {scheduler}): points done",
                                         quiet=quiet))
    except ExploreError as err:
        sys.stderr.write(f"flapmech: error: {err}\n")
        raise typer.Exit(1) from None
    except KeyboardInterrupt:
        sys.stderr.write(f"\nflapmech: interrupted; finished points are saved in {out.name}.journal, "
                         "rerun the same command to resume\n")
        raise typer.Exit(130) from None
    if run.journal_bad_lines:
        (first, why), more = run.journal_bad_lines[0], len(run.journal_bad_lines) - 1
        sys.stderr.write(f"flapmech: warning: {run.journal}: line {first}: {why}"
                         + (f" (and {more} more lines)" if more else "")
                         + "; not taken as finished, computed again\n")
    ds = run.dataset
    counts = ", ".join(f"{ds.attrs[f'n_{s}']} {s}" for s in ("ok", "not_converged", "invalid_design", "error")
                       if int(ds.attrs.get(f"n_{s}", 0)))
    rate = f", {run.points_per_s:.1f} points/s on {run.scheduler} ({run.workers} workers)" if run.computed else ""
    typer.echo(f"{study.name}: {study.n_points} points ({run.computed} computed, {run.resumed} already done) "
               f"in {run.elapsed_s:.1f} s{rate}; {counts or 'none'} -> {out}")


def _parse_at(items) -> dict:
    out = {}
    for item in items or ():
        if "=" not in item:
            raise InputError(f"{item!r} is not KEY=VALUE", key="--at")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


@app.command("explore-plot")
def explore_plot_command(
    results: Annotated[Path, typer.Argument(
        metavar="RESULTS", show_default=False, help="Results of `flapmech explore` (.nc or .zarr).")],
    x: Annotated[str, typer.Option(
        "--x", metavar="KEY", show_default=False,
        help="Parameter on the horizontal axis, e.g. wing.span_m. Required.")],
    y: Annotated[str, typer.Option(
        "--y", metavar="KEY", show_default=False, help="Parameter on the vertical axis. Required.")],
    out: Annotated[Optional[Path], typer.Option(
        "--out", metavar="FIG.png", help="Figure file. Default: RESULTS with the suffix .png.")] = None,
    weight: Annotated[str, typer.Option(
        "--weight", metavar="MASS",
        help="Vehicle mass the wings must lift, e.g. '22 g' (a bare number is kg). Default: 22 g.")] = "22 g",
    power: Annotated[str, typer.Option(
        "--power", metavar="POWER",
        help="Input power available per wing, e.g. '0.75 W' (a bare number is W). Default: 0.75 W.")] = "0.75 W",
    wings: Annotated[int, typer.Option(
        "--wings", metavar="N", help="Number of wings whose lift adds up, >= 1. Default: 2.")] = 2,
    variables: Annotated[Optional[list[str]], typer.Option(
        "--var", metavar="NAME",
        help="Output to map (repeat for several): total_lift_gf or any output variable. Default: total_lift_gf, "
             "mean_input_power_W, flap_amplitude_deg.")] = None,
    at: Annotated[Optional[list[str]], typer.Option(
        "--at", metavar="KEY=VALUE",
        help="Where to cut a grid of more than two parameters (SI value, nearest grid point; repeat per key). "
             "Default: the middle of each other axis.")] = None,
    top: Annotated[int, typer.Option(
        "--top", metavar="N", help="Rows of the table of best feasible designs, >= 0. Default: 10.")] = 10,
) -> None:
    """Maps of a study's outputs over two parameters with the feasible region outlined, the Pareto front of lift against power, and the best feasible designs.

    Feasible: solved and stable, total lift of the wings >= the weight, input power per wing <= the available power. The best feasible designs (least power first) are printed as a table.
    """
    import matplotlib

    matplotlib.use("Agg")
    from rich.console import Console
    from rich.table import Table

    from flapmech.explore.analysis import GF_PER_N, MAP_VARS, best_designs, display, parameter_keys, plot_study
    from flapmech.explore.results import open_results
    from flapmech.units import to_si

    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.files import check_output_file, save_figure

    fig_path = out or results.with_suffix(".png")
    check_output_file(fig_path, "--out", FIGURE_SUFFIXES)
    weight_kg = to_si(weight, "kg", key="--weight")
    power_W = to_si(power, "W", key="--power")
    if top < 0:
        raise InputError(f"{top} is out of range; allowed [0, inf)", key="--top")
    ds = open_results(results)
    at_si = {}
    for k, v in _parse_at(at).items():
        unit = ds[k].attrs.get("units", "1") if k in ds else "1"
        at_si[k] = to_si(v, unit, key="--at")
    fig = plot_study(ds, x, y, variables=tuple(variables) if variables else MAP_VARS, at=at_si,
                     weight_kg=weight_kg, power_W=power_W, wings=wings)
    save_figure(fig, fig_path, "--out", dpi=130)
    rows, feasible = best_designs(ds, weight_kg=weight_kg, power_W=power_W, wings=wings, top=top)
    keys = parameter_keys(ds)
    title = (f"best feasible designs (lift >= {weight_kg * 1e3:g} gf, power <= {power_W:g} W per wing), "
             "least power first" if feasible else "no feasible design; the closest (largest worst margin)")
    tab = Table(title=title)
    for k in keys:  # the key's last part: the table fits 80 columns (the title names the study)
        lab, _ = display(ds[k].attrs.get("units", ""))
        short = k.rsplit(".", 1)[-1]
        tab.add_column(f"{short} ({lab})" if lab else short, justify="right", overflow="fold")
    for c in ("lift, both (gf)", "power / wing (W)", "gf per W", "flap (deg)", "wing mass (g)", "f (Hz)", "point"):
        tab.add_column(c, justify="right", overflow="fold")
    for r in rows:
        cells = [f"{r[k] * display(ds[k].attrs.get('units', ''))[1]:.4g}" for k in keys]
        lift_gf = r["total_lift_N"] * GF_PER_N
        cells += [f"{lift_gf:.2f}", f"{r['mean_input_power_W']:.4f}", f"{lift_gf / (wings * r['mean_input_power_W']):.2f}",
                  f"{r['flap_amplitude_deg']:.2f}", f"{r['wing_mass_kg'] * 1e3:.3f}", f"{r['frequency_hz']:.3f}",
                  str(r["point_id"])]
        tab.add_row(*cells)
    if top:
        Console(width=None if sys.stdout.isatty() else 80).print(tab)
    typer.echo(f"wrote {fig_path}")
