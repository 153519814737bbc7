"""The typer application, its error handling and the output functions every command shares.

Commands live in ``flapmech.cli.<area>_cmd`` modules, each of which registers itself on
``app`` when imported (see ``_COMMAND_MODULES``).
"""

from __future__ import annotations

import importlib
import json
import sys

import typer

from flapmech.cli.progress import compile_notice, kernels_cached, restart_clock, stage
from flapmech.errors import ConvergenceError, InputError

__all__ = ["app", "compile_notice", "emit_json", "kernels_cached", "note", "progress", "resolve_design",
           "resolve_mission", "run"]

app = typer.Typer(
    name="flapmech",
    help="Design resonant flapping-wing mechanisms for flapping-wing micro air vehicles.\n\n"
    "Every physical quantity, in files and options, accepts a number in the unit its help names or a "
    "string with units (\"150 mm\", \"30 deg\", --freq \"9.2 Hz\"); counts are plain integers. "
    "Outputs are SI unless the key names another unit; gf is gram-force, the weight of one gram "
    "(9.80665 mN).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

def _version(value: bool) -> None:
    if value:
        from flapmech import __version__

        typer.echo(f"flapmech {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_version,
                                        help="Print flapmech's version and exit.")) -> None:
    """Design resonant flapping-wing mechanisms for flapping-wing micro air vehicles."""


# Importing a module registers its commands on ``app``.
_COMMAND_MODULES = (
    "flapmech.cli.model_cmd",
    "flapmech.cli.steady_cmd",
    "flapmech.cli.drivetrain_cmd",
    "flapmech.cli.drivetrain_sweep_cmd",
    "flapmech.cli.flight_cmd",
    "flapmech.cli.envelope_cmd",
    "flapmech.cli.animate_cmd",
    "flapmech.cli.explore_cmd",
    "flapmech.cli.optimize_cmd",
    "flapmech.cli.motor_cmd",
    "flapmech.cli.linkage_cmd",
    "flapmech.cli.aero_cmd",
    "flapmech.cli.build_cmd",
    "flapmech.cli.vehicle_cmd",
    "flapmech.cli.calibrate_cmd",
    "flapmech.cli.tolerance_cmd",
)


def _load_commands() -> None:
    for name in _COMMAND_MODULES:
        importlib.import_module(name)


def progress(text: str) -> None:
    """One stage line on stderr (:func:`flapmech.cli.progress.stage`)."""
    stage(text)


_NOTES: list[str] = []


def note(text: str) -> None:
    """A ``flapmech: note: ...`` line for stderr (never stdout, which ``--json`` keeps clean), printed
    when the command succeeds: a command that fails prints its one error line and nothing else."""
    _NOTES.append(f"flapmech: note: {text}\n")


def _flush_notes(show: bool) -> None:
    if show:
        sys.stderr.write("".join(_NOTES))
    _NOTES.clear()


def _note_partial(obj, path, kind: str, show: str) -> None:
    keys = getattr(obj, "keys_from_file", None)
    if keys is None:
        return
    every = all_keys(obj)
    total = len(every)
    missing = [k for k in every if k not in keys]
    if missing:
        note(f"{path}: gives {total - len(missing)} of {total} {kind} keys; the other {len(missing)} are the embedded "
             f"default {kind}'s (`flapmech {show} {path}` marks which)")


def all_keys(obj) -> list[str]:
    """Every dotted key (``section.field``) of a design or a mission that has a value, in file order."""
    from dataclasses import fields

    out = []
    for f in fields(obj):
        sec = getattr(obj, f.name)
        if f.name == "bounds":
            out += [f"bounds.{k}" for k in sec.ranges]
        elif hasattr(sec, "__dataclass_fields__"):
            out += [f"{f.name}.{g.name}" for g in fields(sec) if g.init and getattr(sec, g.name) is not None]
    return out


def resolve_design(path):
    """The design at ``path`` (a note on stderr when the file leaves keys to the default), or the
    embedded default when ``path`` is None. A vehicle file gives its wing, its drive train checked."""
    from flapmech.design import default_design, load_design
    from flapmech.vehicle import load_vehicle_or_none

    if path is None:
        return default_design()
    vehicle = load_vehicle_or_none(path)
    d = load_design(path) if vehicle is None else vehicle.design
    _note_partial(d, path, "design", "design show")
    return d


def resolve_mission(path):
    """The mission at ``path`` (with the same note as :func:`resolve_design`), or the embedded default."""
    from flapmech.optimize.mission import default_mission, load_mission

    if path is None:
        return default_mission()
    m = load_mission(path)
    _note_partial(m, path, "mission", "mission show")
    return m


def emit_json(payload: dict) -> None:
    """Print ``payload`` as one JSON object on stdout (NaN/inf become null)."""
    from flapmech.results import jsonable

    sys.stdout.write(json.dumps(jsonable(payload), indent=2) + "\n")


def _one_line(text) -> str:
    return " ".join(str(text).split())


def error_line(err: BaseException) -> str | None:
    """The ``flapmech: error: ...`` line of an error the user caused, or None for a bug.

    flapmech's own :class:`InputError`; and, as a safety net behind :mod:`flapmech.files`, an
    ``OSError`` on a path (named with what the system says: not found, a folder, permission
    denied, read-only, no space).
    """
    if isinstance(err, InputError):
        return f"flapmech: error: {_one_line(err)}"
    if isinstance(err, OSError) and (err.filename or err.strerror):
        where = f"{err.filename}: " if err.filename else ""
        return f"flapmech: error: {where}{(err.strerror or str(err)).lower()}"
    return None


def run(argv: list[str]) -> int:
    """Run the CLI on ``argv``; turn flapmech's errors into one line on stderr and a status.

    Exit status 2: bad input (a file, a key, an option); 1: a solver that did not converge.
    """
    _load_commands()
    _NOTES.clear()
    restart_clock()
    try:
        status = app(args=argv, prog_name="flapmech", standalone_mode=False)
        _flush_notes(not status)
    except ConvergenceError as err:
        _flush_notes(False)
        sys.stderr.write(f"flapmech: solver did not converge: {_one_line(err)}\n")
        return 1
    except typer.Exit as err:
        _flush_notes(not err.exit_code)
        return int(err.exit_code or 0)
    except typer.Abort:
        _flush_notes(False)
        sys.stderr.write("flapmech: aborted\n")
        return 1
    except Exception as err:  # usage errors of the command-line parser
        _flush_notes(False)
        line = error_line(err)
        if line is not None:
            sys.stderr.write(line + "\n")
            return 2
        if type(err).__name__ == "NoArgsIsHelpError":
            return 0  # help was printed
        if hasattr(err, "format_message") and hasattr(err, "exit_code"):
            sys.stderr.write(f"flapmech: error: {_one_line(err.format_message())}\n")
            return 2
        raise
    return status if isinstance(status, int) else 0  # a command's typer.Exit(code) comes back as its code
