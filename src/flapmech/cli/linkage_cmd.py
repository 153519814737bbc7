"""``flapmech linkage``: synthesize the double four-bar of the paper (Sec. IV, Figs. 7-8)."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
import math
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app, emit_json
from flapmech.cli.options import quantity
from flapmech.errors import InputError, check_range


def _number_or_quantity(text: str, key: str, si_unit: str, si_per_unit: float) -> float:
    """SI value from a bare number (in the option's unit, times ``si_per_unit``) or a string with
    units (``"1 cm"``); returned in SI."""
    try:
        return float(text) * si_per_unit
    except ValueError:
        pass
    from flapmech.units import to_si

    return to_si(text, si_unit, key=key)


def _length_pair_m(pair, key: str) -> tuple[float, float]:
    lo, hi = (_number_or_quantity(x, key, "m", 1e-3) for x in pair)
    lo = check_range(lo, f"{key} MIN", 0.0, lo_open=True, unit="m")
    hi = check_range(hi, f"{key} MAX", 0.0, lo_open=True, unit="m")
    if not lo < hi:
        raise InputError(f"MIN ({lo * 1e3:g} mm) must be below MAX ({hi * 1e3:g} mm)", key=key)
    return lo, hi


_BOUNDS_HELP = ("Bounds MIN MAX on the {what}, in mm (bare numbers) or with units (e.g. '1 mm' "
                "'1 cm'); MIN < MAX. Default: {lo} to {hi} mm.")


@app.command("linkage")
def linkage_command(
    amplitude_deg: Annotated[str, typer.Option(
        "--amplitude-deg", metavar="A",
        help="Driving amplitude Phi_o: half the rocker's peak-to-peak swing, in deg (a bare number) "
             "or with units (e.g. '0.5 rad'); must be in (0, 90) deg.")] = "30",
    crank_mm: Annotated[tuple[str, str], typer.Option(
        "--crank-mm", metavar="MIN MAX",
        help=_BOUNDS_HELP.format(what="crank length (shared crank shaft to crank pin)",
                                 lo=1, hi=10))] = ("1", "10"),
    coupler_mm: Annotated[tuple[str, str], typer.Option(
        "--coupler-mm", metavar="MIN MAX",
        help=_BOUNDS_HELP.format(what="coupler length", lo=2, hi=40))] = ("2", "40"),
    rocker_mm: Annotated[tuple[str, str], typer.Option(
        "--rocker-mm", metavar="MIN MAX",
        help=_BOUNDS_HELP.format(what="rocker (driving lever) length", lo=2, hi=40))] = ("2", "40"),
    ground_mm: Annotated[tuple[str, str], typer.Option(
        "--ground-mm", metavar="MIN MAX",
        help=_BOUNDS_HELP.format(what="ground length (crank shaft to rocker pivot)",
                                 lo=2, hi=40))] = ("2", "40"),
    pivot_spacing_mm: Annotated[tuple[str, str], typer.Option(
        "--pivot-half-spacing-mm", metavar="MIN MAX",
        help=_BOUNDS_HELP.format(what="horizontal distance of each rocker pivot (wing hinge) from "
                                      "the crank shaft", lo=1, hi=40))] = ("1", "40"),
    transmission_deg: Annotated[tuple[float, float], typer.Option(
        "--transmission-angle-deg", metavar="MIN MAX", parser=quantity("deg", "--transmission-angle-deg"),
        help="Allowed transmission angle (between coupler and rocker) over the whole turn, in deg (bare "
             "numbers) or with units (e.g. '0.7 rad'); "
             "0 < MIN < 90 < MAX < 180.")] = (40.0, 140.0),
    seed: Annotated[int, typer.Option(
        "--seed", help="Seed of the multi-start generator (the result is deterministic for a seed).")] = 0,
    starts: Annotated[int, typer.Option(
        "--starts", help="Number of optimizer starts, 1-1000 (~0.1-0.3 s each).")] = 6,
    as_json: Annotated[bool, typer.Option(
        "--json",
        help="Print one JSON object (lengths and positions in m, angles in deg; rocker_angle_deg at "
             "360 equally spaced crank shaft angles from 0) instead of a table. Default: off.")] = False,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", metavar="FILE.png",
        help="Also write the Fig. 8 figure (left and right rocker motion against crank angle with "
             "an ideal sinusoid, and the linkage) to this image file. Default: no figure.")] = None,
    animate: Annotated[Optional[Path], typer.Option(
        "--animate", metavar="FILE.gif",
        help="Also write a GIF of the linkage over one crank revolution to this file. "
             "Default: no animation.")] = None,
    frames: Annotated[int, typer.Option(
        "--frames", help="Frames per revolution in the --animate GIF, 2-3600 (about 0.15 s "
                         "each to render).")] = 36,
) -> None:
    """Double four-bar on one crank shaft driving both wings (Figs. 7-8).

    Minimizes the harmonic distortion of the rocker motion at the given amplitude.

    Constraints: Grashof crank-rockers, transmission angle within limits, mirror-image wings.

    Frame: x right, y up, crank shaft at the origin turning CCW; angles CCW from +x.
    """
    from flapmech.actuator.linkage import LinkageBounds, synthesize_double_fourbar

    amp_rad = _number_or_quantity(amplitude_deg, "--amplitude-deg", "rad", math.pi / 180)
    amp_deg = check_range(math.degrees(amp_rad), "--amplitude-deg", 0.0, 90.0, lo_open=True,
                          hi_open=True, unit="deg")
    bounds = LinkageBounds(
        crank_m=_length_pair_m(crank_mm, "--crank-mm"),
        coupler_m=_length_pair_m(coupler_mm, "--coupler-mm"),
        rocker_m=_length_pair_m(rocker_mm, "--rocker-mm"),
        ground_m=_length_pair_m(ground_mm, "--ground-mm"),
        pivot_half_spacing_m=_length_pair_m(pivot_spacing_mm, "--pivot-half-spacing-mm"),
    )
    mu_lo = check_range(transmission_deg[0], "--transmission-angle-deg MIN", 0.0, 90.0,
                        lo_open=True, hi_open=True, unit="deg")
    mu_hi = check_range(transmission_deg[1], "--transmission-angle-deg MAX", 90.0, 180.0,
                        lo_open=True, hi_open=True, unit="deg")
    check_range(starts, "--starts", 1, 1000)
    check_range(frames, "--frames", 2, 3600)
    check_range(seed, "--seed", 0)
    from flapmech.cli.model_cmd import FIGURE_SUFFIXES
    from flapmech.files import atomic_output, check_output_file, save_figure

    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    if animate is not None:
        check_output_file(animate, "--animate", (".gif",), "GIF file")

    design = synthesize_double_fourbar(amp_deg, bounds=bounds, seed=seed, n_starts=starts,
                                       transmission_angle_limits_deg=(mu_lo, mu_hi))
    if plot is not None:
        save_figure(design.plot(), plot, "--plot", dpi=120)
    if animate is not None:
        with atomic_output(animate) as tmp:
            design.animate(tmp, n_frames=frames)
    if as_json:
        payload = design.to_dict()
        if plot is not None:
            payload["plot"] = str(plot)
        if animate is not None:
            payload["animation"] = str(animate)
        emit_json(payload)
        return
    _print_table(design, plot, animate)


def _print_table(design, plot, animate) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"double four-bar, Phi_o = {math.degrees(design.amplitude_rad):.3g} deg")
    table.add_column("")
    table.add_column("left", justify="right")
    table.add_column("right", justify="right")
    table.add_column("unit")
    sides = (design.left, design.right)
    phases = (design.left_crank_phase_rad, design.right_crank_phase_rad)

    def mm(x):
        return f"{x * 1e3:.3f}"

    rows = [
        ("crank a", *(mm(s.crank_m) for s in sides), "mm"),
        ("coupler b", *(mm(s.coupler_m) for s in sides), "mm"),
        ("rocker c", *(mm(s.rocker_m) for s in sides), "mm"),
        ("ground d", *(mm(s.ground_m) for s in sides), "mm"),
        ("rocker pivot x", *(mm(s.ground_rocker_xy_m[0]) for s in sides), "mm"),
        ("rocker pivot y", *(mm(s.ground_rocker_xy_m[1]) for s in sides), "mm"),
        ("crank phase on shaft", *(f"{math.degrees(p):.2f}" for p in phases), "deg"),
        ("circuit", *(s.branch for s in sides), ""),
        ("half swing", *(f"{math.degrees(a):.3f}" for a in design.amplitudes_rad), "deg"),
    ]
    for row in rows:
        table.add_row(*row)
    mu_lo, mu_hi = design.transmission_angle_range_rad
    console = Console(file=sys.stdout)
    console.print(table)
    console.print(f"harmonic distortion {100 * design.harmonic_distortion:.3f} %, "
                  f"symmetry error {design.symmetry_error_deg:.3f} deg, "
                  f"transmission angle {math.degrees(mu_lo):.1f}-{math.degrees(mu_hi):.1f} deg")
    if design.synthesis is not None:
        console.print(f"{design.synthesis.message}, {design.synthesis.run_time_s:.2f} s")
    for label, path in (("figure", plot), ("animation", animate)):
        if path is not None:
            console.print(f"wrote {label} {path}")
