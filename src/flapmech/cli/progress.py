"""What a long command is doing, on stderr: the one place the commands report progress.

Every stage of a long command (``reproduce``, ``report``, ``optimize``, ``explore``, ``envelope``,
``flight``) is one line ``flapmech: [  12.3 s] what it is doing`` on stderr, the time counted from
the start of the command, on a terminal and in a log alike: a CI log or a pipe shows that the
command is working and where the time goes. On a terminal a rich bar (:func:`stage_bar`) also
follows the steps inside a stage; it is transient and never reaches a log. stdout stays the
command's output (``--json`` clean). The first run compiles the numba kernels, which takes about
a minute once per install: :func:`compile_notice` says so before it starts.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from pathlib import Path

_CLOCK = {"t0": time.perf_counter()}


def restart_clock() -> None:
    """Count the stage times from now (the start of a command)."""
    _CLOCK["t0"] = time.perf_counter()


def elapsed_s() -> float:
    """Seconds since the command started."""
    return time.perf_counter() - _CLOCK["t0"]


def on_terminal() -> bool:
    """Whether stderr is a terminal (a bar can redraw itself there)."""
    return sys.stderr.isatty()


def stage(text: str) -> None:
    """One line ``flapmech: [  t s] text`` on stderr, with the time since the command started."""
    sys.stderr.write(f"flapmech: [{elapsed_s():6.1f} s] {text}\n")
    sys.stderr.flush()


def kernels_cached() -> bool:
    """Whether numba's on-disk cache holds the integrator kernel.

    ``@njit(cache=True)`` writes ``__pycache__/integrator.integrate-*.nbi`` beside the source (or
    under ``NUMBA_CACHE_DIR``) the first time; ``flapmech._kernel_cache`` removes the files at
    import when any kernel source changed, so a file that is there is current.
    """
    import flapmech.hybrid

    roots = [Path(flapmech.hybrid.__file__).parent / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        roots.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    return any(True for root in roots if root.is_dir() for _ in root.rglob("integrator.integrate-*.nbi"))


def compile_notice() -> None:
    """Before the first run compiles the kernels, say so (once per install)."""
    if not kernels_cached():
        stage("compiling the kernels once, about a minute (numba caches them for every later run)")


@contextlib.contextmanager
def stage_bar(title: str, *, quiet: bool = False):
    """A ``progress(message, fraction)`` callback for a solver that reports its steps.

    Each new message is a :func:`stage` line; on a terminal a transient rich bar also shows the
    fraction done. ``quiet``: a callback that prints nothing.
    """
    if quiet:
        yield lambda msg, frac=None: None
        return
    last = {"msg": None}

    def line(msg, frac=None):
        if msg != last["msg"]:
            last["msg"] = msg
            stage(msg)

    if not on_terminal():
        yield line
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    bar = Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                   console=Console(stderr=True), transient=True)
    with bar:
        task = bar.add_task(title, total=1.0)

        def update(msg, frac=None):
            if msg != last["msg"]:
                last["msg"] = msg
                bar.console.print(f"flapmech: [{elapsed_s():6.1f} s] {msg}", highlight=False)
            bar.update(task, description=msg, **({} if frac is None else {"completed": frac}))

        yield update


def counter(label: str, *, every_s: float = 10.0, quiet: bool = False):
    """A ``progress(done, total)`` callback: a line ``label: done / total`` at most every ``every_s``
    seconds and at the end (on a terminal, one line redrawn in place)."""
    last = {"t": -1e9}

    def report(done, total):
        if quiet:
            return
        now = time.perf_counter()
        if done < total and now - last["t"] < (0.5 if on_terminal() else every_s):
            return
        last["t"] = now
        end = "\n" if done >= total or not on_terminal() else "\r"
        sys.stderr.write(f"flapmech: [{elapsed_s():6.1f} s] {label}: {done} / {total}{end}")
        sys.stderr.flush()

    return report
