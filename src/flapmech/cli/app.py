"""The typer application, its error handling and the shared output helpers.

Commands live in ``flapmech.cli.<area>_cmd`` modules, each of which registers itself on
``app`` when imported (see ``_COMMAND_MODULES``).
"""

from __future__ import annotations

import importlib
import json
import math
import sys
from typing import Any

import typer

from flapmech.errors import ConvergenceError, InputError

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
    "flapmech.cli.animate_cmd",
    "flapmech.cli.explore_cmd",
    "flapmech.cli.optimize_cmd",
    "flapmech.cli.motor_cmd",
    "flapmech.cli.linkage_cmd",
)


def _load_commands() -> None:
    for name in _COMMAND_MODULES:
        try:
            importlib.import_module(name)
        except ModuleNotFoundError as err:  # a command module not written yet
            if err.name != name:
                raise


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating,)):
        obj = float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None  # JSON has no NaN; null says "not defined"
    return obj


def emit_json(payload: dict) -> None:
    """Print ``payload`` as one JSON object on stdout (NaN/inf become null)."""
    sys.stdout.write(json.dumps(_jsonable(payload), indent=2) + "\n")


def run(argv: list[str]) -> int:
    """Run the CLI on ``argv``; turn flapmech's errors into one line on stderr and a status."""
    _load_commands()
    try:
        app(args=argv, prog_name="flapmech", standalone_mode=False)
    except InputError as err:
        sys.stderr.write(f"flapmech: error: {err}\n")
        return 2
    except ConvergenceError as err:
        sys.stderr.write(f"flapmech: solver did not converge: {err}\n")
        return 1
    except FileNotFoundError as err:
        sys.stderr.write(f"flapmech: error: {err.filename or err}: file not found\n")
        return 2
    except typer.Exit as err:
        return int(err.exit_code or 0)
    except typer.Abort:
        sys.stderr.write("flapmech: aborted\n")
        return 1
    except Exception as err:  # usage errors of the command-line parser
        if type(err).__name__ == "NoArgsIsHelpError":
            return 0  # help was printed
        if hasattr(err, "format_message") and hasattr(err, "exit_code"):
            msg = " ".join(str(err.format_message()).split())
            sys.stderr.write(f"flapmech: error: {msg}\n")
            return 2
        raise
    return 0
