"""``flapmech animate``: a 3-D animation of both wings over one steady cycle (GIF or MP4)."""

# No ``from __future__ import annotations``: typer reads the annotations at runtime.
from pathlib import Path
from typing import Annotated, Optional

import typer

from flapmech.cli.app import app
from flapmech.cli.options import quantity


_HELP = (
    "Animate both wings (mirror images) flapping and rotating over one steady drive cycle.\n\n"
    "3-D view with the lift of each wing as an arrow to scale, a top-view sketch of the driving lever "
    "(the four-bar's rocker) and the wing holder, and the time histories.\n\n"
    "Example: flapmech animate my.toml --freq 9.2 --out wing.gif"
)


@app.command("animate", help=_HELP)
def animate_command(
    design: Annotated[Optional[Path], typer.Argument(
        metavar="DESIGN", show_default=False,
        help="Design TOML file (default: the embedded paper vehicle).")] = None,
    out: Annotated[Path, typer.Option(
        "--out", "-o", metavar="FILE.gif|FILE.mp4",
        help="Output file: .gif (always available) or .mp4 (needs ffmpeg). Its directory must exist.")] = ...,
    freq: Annotated[Optional[float], typer.Option(
        "--freq", metavar="HZ", parser=quantity("Hz", "--freq"),
        help="Drive frequency, e.g. 9.2 or '9.2 Hz', > 0 (default: the design's).")] = None,
    frames: Annotated[int, typer.Option(
        "--frames", help="Frames over the cycle, 2-1000 (about 0.1 s each to draw).")] = 40,
    cycles: Annotated[float, typer.Option(
        "--cycles", parser=quantity("1", "--cycles"),
        help="Drive periods simulated from rest; the last one is drawn (> 1).")] = 30,
    fps: Annotated[int, typer.Option("--fps", help="Frames per second of the file, 1-100.")] = 20,
) -> None:
    """Animate one steady cycle of both wings (see ``_HELP``)."""
    from flapmech.cli.app import resolve_design
    from flapmech.errors import check_range
    from flapmech.files import atomic_output, check_output_file
    from flapmech.viz.animate import animate, check_output_path

    # mistakes fail before the simulation runs, naming the option
    check_output_path(out, key="--out")
    check_output_file(out, "--out", (".gif", ".mp4"), "animation file")
    if freq is not None:
        check_range(freq, "--freq", 0, 1000, lo_open=True, unit="Hz")
    check_range(frames, "--frames", 2, 1000)
    check_range(cycles, "--cycles", 1, 1e4, lo_open=True)
    check_range(fps, "--fps", 1, 100)
    from flapmech.cli.app import compile_notice

    d = resolve_design(design)
    compile_notice()
    with atomic_output(out) as tmp:
        animate(d, freq, out=tmp, frames=frames, cycles=cycles, fps=fps)
    typer.echo(f"wrote {out}")
