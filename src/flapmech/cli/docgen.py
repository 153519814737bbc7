"""Write docs/cli-reference.md from the typer application itself.

    python -m flapmech.cli.docgen > docs/cli-reference.md

Every command, argument and option comes from the click command tree that ``flapmech`` runs
(``typer.main.get_command``), so the reference cannot drift from the program;
``tests/test_cli_help.py`` checks that the committed file is what this prints.
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import Iterator

HEADER = """# flapmech command reference

Generated from the command-line program by `python -m flapmech.cli.docgen > docs/cli-reference.md`;
do not edit by hand. `flapmech COMMAND --help` prints the same text.

Exit status: 0 success, 1 a solver did not converge or a design is infeasible, 2 invalid input (a
bad design file, an unknown option, a value out of range): one line on stderr names the file, the
key and what is allowed.
Inputs accept SI numbers or strings with units (`"150 mm"`, `"30 deg"`).
"""


def command_tree():
    """The root click command with every command module registered."""
    import typer.main

    from flapmech.cli.app import _load_commands, app

    _load_commands()
    return typer.main.get_command(app)


def walk(cmd, path=("flapmech",)) -> Iterator[tuple[tuple[str, ...], object]]:
    """(path, command) for the root and every subcommand, depth first, alphabetically (so the
    reference does not depend on the order in which modules registered their commands)."""
    yield path, cmd
    for name in sorted(getattr(cmd, "commands", {})):
        if getattr(cmd.commands[name], "hidden", False):
            continue
        yield from walk(cmd.commands[name], path + (name,))


def _is_option(param) -> bool:
    return getattr(param, "param_type_name", "") == "option"


def summary_line(cmd) -> str:
    """The command's first help paragraph on one line (click's short help cuts at "Fig.")."""
    text = cmd.short_help or inspect.cleandoc(cmd.help or "").split("\n\n")[0]
    return " ".join(text.split())


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def render() -> str:
    """The whole reference as Markdown."""
    import typer._click as click  # typer vendors click

    root = command_tree()
    out = [HEADER]
    entries = list(walk(root))
    out.append("## Commands\n")
    for path, cmd in entries[1:]:
        out.append(f"- [`{' '.join(path)}`](#{'-'.join(path[1:])}): {_cell(summary_line(cmd))}")
    out.append("")
    contexts: dict[tuple, object] = {}
    for path, cmd in entries:
        ctx = click.Context(cmd, info_name=path[-1], parent=contexts.get(path[:-1]))
        contexts[path] = ctx
        anchor = "-".join(path[1:]) or "flapmech"
        out.append(f'<a id="{anchor}"></a>\n\n## `{" ".join(path)}`\n')
        out.append("```\n" + cmd.get_usage(ctx).removeprefix("Usage: ") + "\n```\n")
        if cmd.help:
            out.append(inspect.cleandoc(cmd.help).replace("\b\n", "") + "\n")
        for kind, params in (("argument", [p for p in cmd.params if not _is_option(p)]),
                             ("option", [p for p in cmd.params if _is_option(p)])):
            records = [r for r in (p.get_help_record(ctx) for p in params) if r]
            if records:
                out.append(f"| {kind} | help |\n|---|---|")
                out += [f"| `{_cell(name)}` | {_cell(help_text)} |" for name, help_text in records]
                out.append("")
        if getattr(cmd, "commands", None):
            out.append("| command | what it does |\n|---|---|")
            for name, sub in sorted(cmd.commands.items()):
                out.append(f"| [`{name}`](#{'-'.join(path[1:] + (name,))}) | "
                           f"{_cell(summary_line(sub))} |")
            out.append("")
    return "\n".join(out).rstrip() + "\n"


def main() -> int:
    sys.stdout.write(render())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
