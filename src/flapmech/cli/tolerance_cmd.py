"""``flapmech tolerance``: the odds that the vehicle built from its drawings flies (Monte Carlo over the build's tolerances)."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json

_HELP = (
    "Monte Carlo over the build's tolerances: each sample is the vehicle with every made dimension drawn within "
    "its tolerance band (spring stock thickness or wire diameter, kerf, modulus; the holder's inertia; the link "
    "lengths; the motor's resistance, torque constant and friction; the built masses), switched on by its "
    "[startup] at full charge and at the cell's cutoff (or on its bench [supply] when the file gives no "
    "[battery]). A sample flies where the operating point converged, is stable and lifts more than its weight "
    "(the built mass budget with the vehicle's cell). Prints the fraction that flies with its 95 % Wilson "
    "interval, the ranked sensitivities (least-squares slopes of lift / weight on the normalized samples) and "
    "the fixed-corner worst case. Tolerances: build/data/tolerances.toml (docs/tolerance.md)."
)


@app.command("tolerance", help=_HELP)
def tolerance_command(
    vehicle: Annotated[Optional[Path], typer.Argument(
        metavar="[VEHICLE]", show_default=False,
        help="Vehicle TOML file (`flapmech vehicle`). Default: the embedded default vehicle.")] = None,
    samples: Annotated[int, typer.Option(
        "--samples", metavar="N", help="Samples, in [1, 1000000].")] = 200,
    seed: Annotated[int, typer.Option(
        "--seed", metavar="S", help="Seed of the random generator (the same seed, the same samples on every "
                                    "scheduler), >= 0.")] = 0,
    scheduler: Annotated[str, typer.Option(
        "--scheduler", metavar="serial|processes|local|tcp://HOST:PORT",
        help="Where samples run: 'serial' (this process), 'processes' (local process pool), 'local' (a "
             "dask.distributed LocalCluster) or a running Dask scheduler's address.")] = "processes",
    workers: Annotated[Optional[int], typer.Option(
        "--workers", metavar="N",
        help="Worker processes for 'processes' and 'local', in [1, 4096]. Default: all local cores.")] = None,
    worst_case: Annotated[bool, typer.Option(
        "--worst-case", help="Only the fixed-corner worst case, its directions from one-at-a-time differences "
                             "(2 operating points per dimension). Default: off.")] = False,
    tolerances: Annotated[Optional[Path], typer.Option(
        "--tolerances", metavar="FILE.toml",
        help="Tolerance file: its keys replace the embedded ones (build/data/tolerances.toml).")] = None,
    as_json: Annotated[bool, typer.Option(
        "--json",
        help="Print one JSON object (SI): samples (each: u per key, weight_N, flies, per state crank speed, lift, "
             "lift_to_weight, ripple, status), fraction_flying, fraction_flying_ci95, fraction_flying_by_state, "
             "sensitivities (key -> change of lift / weight at the tolerance limit), worst_case, nominal, "
             "intervals (each built quantity: nominal, low, high), variables.")] = False,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar="F.png",
        help="Also write the histogram of lift / weight with the weight line and the tornado chart of the "
             "sensitivities to this image file.")] = None,
) -> None:
    """The odds that the built vehicle flies (see ``_HELP``)."""
    from flapmech.build.tolerances import default_tolerances, load_tolerances
    from flapmech.cli.app import compile_notice
    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.cli.vehicle_cmd import resolve_vehicle
    from flapmech.errors import check_range
    from flapmech.explore.schedulers import scheduler_from_text
    from flapmech.explore.tolerance import tolerance_study
    from flapmech.files import check_output_file, save_figure

    n = int(check_range(samples, "--samples", 1, 1e6))
    check_range(seed, "--seed", 0)
    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    where = scheduler_from_text(scheduler, workers)
    tol = default_tolerances() if tolerances is None else load_tolerances(tolerances)
    v = resolve_vehicle(vehicle)
    compile_notice()
    study = tolerance_study(v, tol, samples=n, seed=seed, scheduler=where, worst_case_only=worst_case)
    if plot is not None:
        save_figure(study.plot(), plot, "--plot", dpi=150)
    if as_json:
        emit_json(study.to_dict())
    else:
        _print_summary(study, plot)
    if not study.converged:
        sys.stderr.write(f"flapmech: tolerance: {study.message}\n")
        raise typer.Exit(1)


def _print_summary(study, plot) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(file=sys.stdout)
    nom = study.nominal
    console.print(f"{study.vehicle_name}: weight {1e3 * nom['weight_N']:.4g} mN; nominal "
                  + "; ".join(f"{s}: lift / weight {_num(r['lift_to_weight'])} at {_num(r['mean_crank_speed_hz'])} Hz"
                              for s, r in nom["states"].items())
                  + f" ({'flies' if nom['flies'] else 'does not fly'})")
    q = Table(title="built quantities the model takes: nominal and interval (SI)")
    for col in ("quantity", "nominal", "low", "high", "range"):
        q.add_column(col, justify="left" if col == "quantity" else "right")
    for name, (n0, lo, hi) in study.intervals.items():
        q.add_row(name, f"{n0:.4g}", f"{lo:.4g}", f"{hi:.4g}",
                  f"{100 * (lo / n0 - 1):+.3g} / {100 * (hi / n0 - 1):+.3g} %" if n0 else "")
    console.print(q)
    if study.n_samples:
        lo, hi = study.fraction_flying_ci95
        console.print(f"{study.n_samples} samples ({study.distribution}, seed {study.seed}, {study.scheduler}): "
                      f"{100 * study.fraction_flying:.3g} % fly (95 %: {100 * lo:.3g}-{100 * hi:.3g} %); "
                      + ", ".join(f"{s} {100 * f:.3g} %" for s, (f, _, _) in study.fraction_flying_by_state.items()))
    t = Table(title=f"sensitivities ({study.sensitivity_method}): change of lift / weight at the tolerance limit")
    for col in ("dimension", "tolerance", "d(L/W)"):
        t.add_column(col, justify="left" if col == "dimension" else "right")
    tol = {v.key: v.half_width for v in study.variables}
    ranked = sorted(study.sensitivities.items(), key=lambda kv: -abs(kv[1]) if kv[1] == kv[1] else 0.0)
    for key, s in ranked[:12]:
        t.add_row(key, f"+-{100 * tol[key]:.3g} %", f"{s:+.3g}")
    console.print(t)
    wc = study.worst_case
    console.print(f"worst case (every dimension at its harmful limit): lift / weight {_num(wc['lift_to_weight'])}, "
                  f"{'flies' if wc['flies'] else 'does not fly'}")
    console.print(f"{study.message} ({study.run_time_s:.1f} s)")
    if plot is not None:
        console.print(f"wrote {plot}")


def _num(x) -> str:
    return "n/a" if x is None or x != x else f"{x:.3g}"
